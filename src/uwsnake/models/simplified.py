"""Simplified (linearised) model of a planar underwater snake robot (paper Sec. 2.2, App. A).

The model is the paper's linearisation about straight swimming along x at the reference speed
``v_ref = dp_x0``, with the corrections of docs/errata.md (errata 1-4). In link
angles ``theta`` (n,) it reads (App. A)::

    J ddtheta + mu J dtheta + M_v theta = D^T u,

and in joint angles ``phi = D theta`` (n-1,) and heading ``varphi = e^T theta / n``::

    ddphi    + mu dphi    + M_v1 phi = J1^{-1} u                 (eq. 1)
    ddvarphi + mu dvarphi + M_v2 phi = q_v^T J1^{-1} u           (eq. 2, erratum 4)

Derivation (checked numerically in ``tests/models/test_simplified.py``). Substitute
``theta = W [phi; varphi]`` with ``W = [T, e]`` and multiply by ``W^T`` from the left:

* ``W^T D^T = (D W)^T = [D T, D e]^T = [I; 0]`` because ``D T = I`` and ``D e = 0``, so the
  input term becomes ``[u; 0]``;
* multiplying by ``U = [[I, -J12 J22^{-1}], [-J21 J11^{-1}, 1]]`` (erratum 2) gives
  ``U W^T J W = diag(J1, J2)`` and ``U [u; 0] = [u; -J21 J11^{-1} u]``;
* the damping term ``mu J`` is proportional to ``J`` and becomes ``mu diag(J1, J2)``;
* ``M_v e = 0`` (``K e = 0``), so ``W^T M_v W = [[T^T M_v T, 0], [e^T M_v T, 0]]``: the
  stiffness acts on ``phi`` only, in both rows (erratum 4).

Dividing the joint rows by ``J1`` gives exactly ``J1^{-1} u`` on the right of eq. (1) -- no
extra factor, since ``T^T D^T = (D T)^T = I``; the heading row gives
``-J2^{-1} J21 J11^{-1} u = q_v^T J1^{-1} u`` with ``q_v^T = -J2^{-1} J21 J11^{-1} J1``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from uwsnake.models.chain import chain_matrices
from uwsnake.params import SnakeParams
from uwsnake.validation import check_real

if TYPE_CHECKING:
    import control

__all__ = ["OrientationRows", "SimplifiedModel"]


class OrientationRows(NamedTuple):
    """Coefficients of the heading equation used by the orientation controller (Sec. 3.2).

    Attributes
    ----------
    q_v : ndarray, shape (n - 1,)
        ``q_v^T = -J2^{-1} J21 J11^{-1} J1`` (eq. 6, erratum 4).
    p_v : ndarray, shape (n - 1,)
        ``p_v = M_v2`` as a vector (Sec. 3.2).
    b_v : ndarray, shape (n - 1,)
        ``b = M_v1^T q_v - p_v^T`` (Sec. 3.2), the paper's ``b`` (renamed: ``b`` is the input
        matrix of the joint state-space form).
    mu : float
        Damping coefficient ``mu`` [1/s].
    """

    q_v: np.ndarray
    p_v: np.ndarray
    b_v: np.ndarray
    mu: float


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.flags.writeable = False
    return array


class SimplifiedModel:
    """Linearised joint and heading dynamics of paper eqs. (1)-(2) and Sec. 3.1.

    Parameters
    ----------
    params : SnakeParams
        Robot and fluid parameters; uses ``n_links``, ``mass``, ``half_length`` (l), ``c_t``,
        ``c_n`` and ``mu_n``.
    v_ref : float, optional
        Reference forward speed ``dp_x0`` [m/s], finite and >= 0 (paper Sec. 4: 0.2).

    Attributes
    ----------
    params : SnakeParams
    v_ref : float
    n : int
        Number of links.
    T, W : ndarray, shapes (n, n - 1), (n, n)
        Chain matrices (:func:`uwsnake.models.chain.chain_matrices`).
    J : ndarray, shape (n, n)
        ``(m + mu_n) l^2 (I/3 + K K^T)`` [kg m^2].
    mu : float
        ``(c_t + c_n) / (m + mu_n)`` [1/s].
    Mv : ndarray, shape (n, n)
        ``v_ref (c_n - c_t) l K`` [N m] (erratum 3).
    J11, J12, J21, J22 : ndarray, shapes (n-1, n-1), (n-1, 1), (1, n-1), (1, 1)
        Blocks of ``W^T J W``.
    U : ndarray, shape (n, n)
        ``[[I, -J12 J22^{-1}], [-J21 J11^{-1}, 1]]`` (erratum 2).
    J1, J2 : ndarray, shapes (n-1, n-1), (1, 1)
        ``J11 - J12 J22^{-1} J21`` (symmetric positive definite) and
        ``J22 - J21 J11^{-1} J12``.
    J1_inv : ndarray, shape (n-1, n-1)
        ``J1^{-1}``.
    Mv1 : ndarray, shape (n-1, n-1)
        ``J1^{-1} (T^T M_v T - J12 J22^{-1} e^T M_v T)`` [1/s^2] (erratum 3).
    Mv2 : ndarray, shape (1, n-1)
        ``J2^{-1} (e^T M_v T - J21 J11^{-1} T^T M_v T)`` [1/s^2] (erratum 3).
    qv : ndarray, shape (n-1,)
        ``q_v`` with ``q_v^T = -J2^{-1} J21 J11^{-1} J1`` (erratum 4).
    p_v : ndarray, shape (n-1,)
        ``M_v2`` as a vector (Sec. 3.2).
    b_v : ndarray, shape (n-1,)
        ``M_v1^T q_v - p_v^T`` (Sec. 3.2), see :meth:`bias_gain`.
    A_p, b, c : ndarray, shapes (2n-2, 2n-2), (2n-2, n-1), (n-1, 2n-2)
        Joint state-space form ``dx = A_p x + b u``, ``y = c x``, ``x = [phi; dphi]``
        (Sec. 3.1): ``A_p = [[0, I], [-M_v1, -mu I]]``, ``b = [0; J1^{-1}]``, ``c = [I, 0]``.

    Notes
    -----
    All arrays are read-only. See the module docstring for the derivation of eqs. (1)-(2).

    Examples
    --------
    >>> from uwsnake import SimplifiedModel, SnakeParams
    >>> design = SimplifiedModel(SnakeParams.paper(), v_ref=0.2)
    >>> design.n, design.state_space().nstates  # 8 joints: 16 joint states
    (9, 16)
    """

    # set by __init__ through one loop (read-only arrays; the Attributes above)
    J1: np.ndarray
    J2: np.ndarray
    J1_inv: np.ndarray
    Mv1: np.ndarray
    Mv2: np.ndarray
    qv: np.ndarray
    p_v: np.ndarray
    b_v: np.ndarray
    A_p: np.ndarray
    b: np.ndarray
    c: np.ndarray

    def __init__(self, params: SnakeParams, v_ref: float = 0.2) -> None:
        if not isinstance(params, SnakeParams):
            raise ValueError(f"params={params!r} is not a SnakeParams; valid: a SnakeParams")
        self.params = params
        self.v_ref = check_real("v_ref", v_ref, minimum=0.0, unit="m/s")
        n = params.n_links
        self.n = n
        chain = chain_matrices(n)
        T, W, K, e = chain.T, chain.W, chain.K, chain.e
        l = params.half_length  # noqa: E741 -- the paper's symbol (half link length)
        m_eff = params.mass + params.mu_n
        self.T = T
        self.W = W
        J = m_eff * l**2 * (np.eye(n) / 3.0 + K @ K.T)  # App. A: J = (m + mu_n) l^2 (I/3 + K K^T)
        mu = (params.c_t + params.c_n) / m_eff  # App. A: mu = (c_t + c_n) / (m + mu_n)
        Mv = self.v_ref * (params.c_n - params.c_t) * l * K  # App. A, erratum 3 (docs/errata.md)
        WJW = W.T @ J @ W  # App. A: W^T J W = [[J11, J12], [J21, J22]], W = [T, e] (erratum 1)
        WJW = 0.5 * (WJW + WJW.T)
        J11, J12 = WJW[:-1, :-1], WJW[:-1, -1:]
        J21, J22 = WJW[-1:, :-1], WJW[-1:, -1:]
        J11_inv_J12 = np.linalg.solve(J11, J12)
        J12_J22inv = J12 / J22[0, 0]
        U = np.block([[np.eye(n - 1), -J12_J22inv], [-J11_inv_J12.T, np.ones((1, 1))]])
        # App. A, erratum 2 (docs/errata.md): U = [[I, -J12 J22^-1], [-J21 J11^-1, 1]], J11 sym.
        J1 = J11 - J12_J22inv @ J21  # App. A, erratum 2: J1 = J11 - J12 J22^-1 J21
        J1 = 0.5 * (J1 + J1.T)  # symmetric in exact arithmetic (Schur complement of W^T J W)
        J2 = J22 - J21 @ J11_inv_J12  # App. A, erratum 2: J2 = J22 - J21 J11^-1 J12
        J1_inv = np.linalg.inv(J1)
        J1_inv = 0.5 * (J1_inv + J1_inv.T)
        TMT = T.T @ Mv @ T
        eMT = e[None, :] @ Mv @ T
        Mv1 = J1_inv @ (TMT - J12_J22inv @ eMT)  # App. A, erratum 3: Mv1
        Mv2 = (eMT - J11_inv_J12.T @ TMT) / J2[0, 0]  # App. A, erratum 3: Mv2 (1 x (n-1))
        qv = -(J1 @ J11_inv_J12)[:, 0] / J2[0, 0]  # erratum 4: q_v^T = -J2^-1 J21 J11^-1 J1
        p_v = Mv2[0]  # Sec. 3.2: p_v = M_v2(dp_x0)
        b_v = Mv1.T @ qv - p_v  # Sec. 3.2: b = M_v1^T q_v - p_v^T
        zero = np.zeros((n - 1, n - 1))
        eye = np.eye(n - 1)
        A_p = np.block([[zero, eye], [-Mv1, -mu * eye]])  # Sec. 3.1: A_p
        b = np.vstack([zero, J1_inv])  # Sec. 3.1: b = [0; J1^-1]
        c = np.hstack([eye, zero])  # Sec. 3.1: y = phi, c = [I, 0]
        self.mu = float(mu)
        for name, value in {
            "J": J, "Mv": Mv, "J11": J11, "J12": J12, "J21": J21, "J22": J22, "U": U,
            "J1": J1, "J2": J2, "J1_inv": J1_inv, "Mv1": Mv1, "Mv2": Mv2, "qv": qv,
            "p_v": p_v, "b_v": b_v, "A_p": A_p, "b": b, "c": c,
        }.items():  # fmt: skip
            setattr(self, name, _read_only(value))

    def __repr__(self) -> str:
        return f"SimplifiedModel({self.params!r}, v_ref={self.v_ref!r})"

    @property
    def n_joints(self) -> int:
        """Number of joints n - 1."""
        return self.n - 1

    def rhs(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Return ``dx = A_p x + b u`` of the joint state (Sec. 3.1).

        Parameters
        ----------
        t : float
            Time [s] (unused; the model is time invariant).
        x : ndarray, shape (2n - 2,)
            ``[phi; dphi]`` [rad, rad/s].
        u : ndarray, shape (n - 1,)
            Joint torques [N m].

        Returns
        -------
        ndarray, shape (2n - 2,)
            ``[dphi; ddphi]`` [rad/s, rad/s^2].
        """
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        if x.shape != (2 * self.n - 2,):
            raise ValueError(f"x has shape {x.shape}; expected ({2 * self.n - 2},)")
        if u.shape != (self.n - 1,):
            raise ValueError(f"u has shape {u.shape}; expected ({self.n - 1},)")
        dx: np.ndarray = self.A_p @ x + self.b @ u  # Sec. 3.1: dx = A_p x + b u
        return dx

    def heading_acceleration(self, phi: np.ndarray, dvarphi: float, u: np.ndarray) -> float:
        """Return ``ddvarphi`` of eq. (2) (erratum 4).

        Parameters
        ----------
        phi : ndarray, shape (n - 1,)
            Joint angles [rad].
        dvarphi : float
            Heading rate [rad/s].
        u : ndarray, shape (n - 1,)
            Joint torques [N m].

        Returns
        -------
        float
            ``-mu dvarphi - M_v2 phi + q_v^T J1^{-1} u`` [rad/s^2].
        """
        phi = np.asarray(phi, dtype=float)
        u = np.asarray(u, dtype=float)
        for name, value in (("phi", phi), ("u", u)):
            if value.shape != (self.n - 1,):
                raise ValueError(f"{name} has shape {value.shape}; expected ({self.n - 1},)")
        # eq. (2), erratum 4 (docs/errata.md): ddvarphi + mu dvarphi + M_v2 phi = q_v^T J1^-1 u
        return float(-self.mu * dvarphi - self.p_v @ phi + self.qv @ (self.J1_inv @ u))

    def state_space(self) -> control.StateSpace:
        """Return the joint state-space form (Sec. 3.1) as a python-control system.

        Its outputs are the whole joint state, what the joint encoders measure and what the
        joint controllers' ``as_state_space()`` take, so ``control.interconnect`` closes the
        loop by signal name (docs/interop.md). The paper's output ``y = c x = phi`` is the
        first ``n - 1`` outputs: ``state_space()[:n - 1, :]``.

        Returns
        -------
        control.StateSpace
            ``(A_p, b, I, 0)``, named ``"snake_joints"``, with python-control's vector-signal
            names (index ``i`` is joint ``i + 1``): inputs ``u[i]`` (the joint torques
            [N m]), states and outputs ``phi[i]``, ``dphi[i]`` [rad, rad/s].
        """
        k = self.n - 1
        joint_state = [f"phi[{i}]" for i in range(k)] + [f"dphi[{i}]" for i in range(k)]
        import control  # python-control loads only when a system is asked for

        return control.ss(
            np.array(self.A_p),
            np.array(self.b),
            np.eye(2 * k),  # y = [phi; dphi]; the paper's c = [I, 0] is the first k rows
            np.zeros((2 * k, k)),
            inputs=[f"u[{i}]" for i in range(k)],
            states=joint_state,
            outputs=joint_state,
            name="snake_joints",
        )

    def orientation_rows(self) -> OrientationRows:
        """Return the heading-equation coefficients for the orientation controller (Sec. 3.2).

        Returns
        -------
        OrientationRows
            ``q_v``, ``p_v = M_v2``, ``b_v = M_v1^T q_v - p_v^T`` and ``mu``.
        """
        return OrientationRows(self.qv, self.p_v, self.b_v, self.mu)

    def bias_gain(self, beta: np.ndarray) -> float:
        """Return ``b^T beta`` with ``b = M_v1^T q_v - p_v^T`` (Sec. 3.2, eq. 10 denominator).

        Sign convention: eliminating ``u`` between eqs. (1) and (2) gives, for
        ``xi = q_v^T (phi - vartheta) - (varphi - varphi_0)``,
        ``ddxi + mu dxi + b^T phi + q_v^T (ddvartheta + mu dvartheta) = 0``, hence with
        ``phi = vartheta + beta nu`` the paper's ``ddxi + mu dxi + b^T beta nu + h = 0``. In
        particular, if the joints are held at ``phi = beta nu`` (``u = J1 M_v1 beta nu``), the
        heading accelerates as ``ddvarphi + mu dvarphi = (b^T beta) nu``: a positive
        ``b^T beta`` turns the robot towards positive varphi for ``nu > 0``.

        Parameters
        ----------
        beta : ndarray, shape (n - 1,)
            Direction of the auxiliary bias ``nu`` in joint space (docs/errata.md, erratum 8).

        Returns
        -------
        float
            ``b^T beta`` [1/s^2].
        """
        beta = np.asarray(beta, dtype=float)
        if beta.shape != (self.n - 1,) or not np.all(np.isfinite(beta)):
            raise ValueError(
                f"beta has shape {beta.shape} or non-finite entries; expected finite "
                f"({self.n - 1},)"
            )
        return float(self.b_v @ beta)  # Sec. 3.2: b^T beta, b = M_v1^T q_v - p_v^T
