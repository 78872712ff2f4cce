"""The full nonlinear model of a planar underwater snake robot (paper Sec. 2, App. A).

Kelasidi et al. (2014), "Modeling of underwater snake robots", ICRA, with the conventions of
``docs/conventions.md``: state ``x = [theta_1..theta_n, p_x, p_y, dtheta_1..dtheta_n, dp_x,
dp_y]``, joint torques ``u`` (n - 1), link 1 the tail, link n the head.
"""

from __future__ import annotations

import numpy as np

from uwsnake.models import _full_integrators as integrators
from uwsnake.models import _full_kernel as kernel
from uwsnake.models.chain import chain_matrices
from uwsnake.models.layout import StateLayout
from uwsnake.params import SnakeParams

__all__ = ["CURRENT_ADDED_MASS_FORMS", "FullModel"]

#: Forms of the added-mass force in a current (docs/model.md, fluid model).
CURRENT_ADDED_MASS_FORMS = ("kelasidi", "invariant")


def _as_vector(name: str, value: object, size: int) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{name} has shape {array.shape}; expected ({size},)")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} has non-finite entries at {np.flatnonzero(~np.isfinite(array))}")
    return array


class FullModel:
    """Equations of motion of the full nonlinear underwater snake model.

    Parameters
    ----------
    params : SnakeParams
        Robot and fluid parameters.
    current_added_mass : {"kelasidi", "invariant"}
        ``"kelasidi"`` (default, the published model) keeps the added-mass term
        ``dtheta_i (mu_t (n_i . V_c) t_i - mu_n (t_i . V_c) n_i)`` of a current seen rotating in
        the link frame; ``"invariant"`` drops it, which makes the model Galilean invariant.
        Without current the two coincide.

    Notes
    -----
    The equations of motion are solved link by link in O(n): Newton-Euler per link with the
    joint forces from a block tridiagonal system, the added mass and added inertia on the left
    (see :mod:`uwsnake.models._full_kernel` and docs/model.md). All methods taking a state
    accept shape ``(2n + 4,)``; the kinematic helpers also accept a stack ``(N, 2n + 4)``.

    Examples
    --------
    >>> import numpy as np
    >>> from uwsnake import FullModel, SnakeParams
    >>> model = FullModel(SnakeParams.paper())
    >>> model.n_links, model.state_size  # x = [theta (n), p (2), dtheta (n), dp (2)]
    (9, 22)
    >>> dx = model.rhs(0.0, np.zeros(model.state_size), np.zeros(8))
    >>> bool(np.all(dx == 0.0))  # at rest, straight, no torque: nothing moves
    True
    """

    def __init__(self, params: SnakeParams, *, current_added_mass: str = "kelasidi") -> None:
        if not isinstance(params, SnakeParams):
            raise ValueError(f"params={params!r} is not a SnakeParams")
        if current_added_mass not in CURRENT_ADDED_MASS_FORMS:
            raise ValueError(
                f"current_added_mass={current_added_mass!r}; valid: {CURRENT_ADDED_MASS_FORMS}"
            )
        self.params = params
        self.current_added_mass = current_added_mass
        n = params.n_links
        self.n_links = n
        self.state_size = 2 * n + 4
        chain = chain_matrices(n)
        self.layout = StateLayout(n)
        self._D = chain.D
        self._lkt = np.ascontiguousarray(params.half_length * chain.K.T)
        self._half_lengths = np.full(n, params.half_length)
        self._coef = self.coefficients(params)
        self._no_disturbance = np.zeros(self.state_size)

    @property
    def coefficient_vector(self) -> np.ndarray:
        """The plant's packed coefficients for :mod:`uwsnake.models.compiled` (a copy)."""
        return self._coef.copy()

    @property
    def geometry(self) -> np.ndarray:
        """The geometry the compiled kernel takes: each link's half-length ``l``, (n,) (a copy)."""
        return self._half_lengths.copy()

    def advance(
        self,
        x: np.ndarray,
        torque: np.ndarray,
        *,
        step: float,
        n_steps: int = 1,
        state_rate: np.ndarray | None = None,
        coefficients: np.ndarray | None = None,
    ) -> np.ndarray:
        """Integrate ``n_steps`` classical RK4 steps of size ``step`` with the inputs held.

        Parameters
        ----------
        x : ndarray, shape (2n + 4,)
            State.
        torque : ndarray, shape (n - 1,)
            Joint torques [N m], held.
        step : float
            RK4 step [s].
        n_steps : int
            Number of steps.
        state_rate : ndarray, shape (2n + 4,), optional
            Term added to ``dx/dt`` (a disturbance), held.
        coefficients : ndarray, shape (N_COEF,), optional
            Packed coefficients of another parameter set (:meth:`coefficients`).

        Returns
        -------
        ndarray, shape (2n + 4,)
            The new state (non-finite entries if the integration blew up).
        """
        rate = self._no_disturbance if state_rate is None else state_rate
        coef = self._coef if coefficients is None else coefficients
        return integrators.rk4_interval(x, torque, rate, step, n_steps, coef, self._half_lengths)

    def advance_adaptive(
        self,
        x: np.ndarray,
        torque: np.ndarray,
        *,
        duration: float,
        step: float,
        rtol: float,
        atol: float,
        state_rate: np.ndarray | None = None,
        coefficients: np.ndarray | None = None,
    ) -> tuple[np.ndarray, float, int]:
        """Integrate over ``duration`` [s] by Dormand-Prince 5(4) with error control.

        Parameters are those of :meth:`advance`, with ``step`` the first trial step [s] and
        ``rtol``, ``atol`` the local error tolerances
        (:func:`uwsnake.models.compiled.dopri_interval`).

        Parameters
        ----------
        x : ndarray, shape (2n + 4,)
            The state.
        torque : ndarray, shape (n - 1,)
            Joint torques held over the interval [N m].
        duration : float
            Keyword-only. The interval [s].
        step : float
            Keyword-only. The first trial step [s].
        rtol, atol : float
            Keyword-only. Local error tolerances.
        state_rate, coefficients : ndarray, optional
            Keyword-only. As in :meth:`advance`.

        Returns
        -------
        x : ndarray, shape (2n + 4,)
            The new state (NaN when the integration failed).
        next_step : float
            The step to try first over the next interval [s].
        steps : int
            Accepted steps; -1 when more than ``MAX_ADAPTIVE_STEPS`` were needed (stiff).
        """
        rate = self._no_disturbance if state_rate is None else state_rate
        coef = self._coef if coefficients is None else coefficients
        return integrators.dopri_interval(
            x, torque, rate, duration, step, rtol, atol, coef, self._half_lengths
        )

    def coefficients(self, params: SnakeParams) -> np.ndarray:
        """Pack ``params``' coefficients for the compiled kernel (same n and link length).

        Used by the simulator for a plant whose coefficients vary in time.

        Parameters
        ----------
        params : SnakeParams
            The plant's parameters, with this model's ``n_links`` and ``link_length``.

        Returns
        -------
        ndarray, shape (kernel.N_COEF,)
            The packed coefficients, as :attr:`~uwsnake.models.FullModel.coefficient_vector`.
        """
        if params.n_links != self.params.n_links or params.link_length != self.params.link_length:
            raise ValueError(
                "a varying plant must keep n_links and link_length: got "
                f"{params.n_links}, {params.link_length} for a model with "
                f"{self.params.n_links}, {self.params.link_length}"
            )
        coef = np.zeros(kernel.N_COEF)
        coef[kernel.COEF_MASS] = params.mass
        coef[kernel.COEF_INERTIA] = params.inertia + params.lambda1
        coef[kernel.COEF_CT] = params.c_t
        coef[kernel.COEF_CN] = params.c_n
        coef[kernel.COEF_CT2] = params.c_t2
        coef[kernel.COEF_CN2] = params.c_n2
        coef[kernel.COEF_MUT] = params.mu_t
        coef[kernel.COEF_MUN] = params.mu_n
        coef[kernel.COEF_LAMBDA2] = params.lambda2
        coef[kernel.COEF_LAMBDA3] = params.lambda3
        coef[kernel.COEF_VX], coef[kernel.COEF_VY] = params.current
        coef[kernel.COEF_CURRENT_ADDED_MASS] = (
            1.0 if self.current_added_mass == "kelasidi" else 0.0
        )
        return coef

    def __repr__(self) -> str:
        return f"FullModel({self.params!r}, current_added_mass={self.current_added_mass!r})"

    # -- dynamics ---------------------------------------------------------------------------

    def rhs(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Return the state derivative ``dx/dt``.

        Parameters
        ----------
        t : float
            Time [s] (the model is time invariant; kept for ODE-solver signatures).
        x : ndarray, shape (2n + 4,)
            State ``[theta (rad), p (m), dtheta (rad/s), dp (m/s)]``.
        u : ndarray, shape (n - 1,)
            Joint torques [N m].

        Returns
        -------
        ndarray, shape (2n + 4,)
            ``[dtheta, dp, ddtheta, ddp]``.
        """
        x = _as_vector("x", x, self.state_size)
        u = _as_vector("u", u, self.n_links - 1)
        out = np.empty(self.state_size)
        kernel.state_derivative(x, u, self._no_disturbance, self._coef, self._half_lengths, out)
        return out

    def accelerations(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the link angular accelerations and the CM acceleration.

        Parameters
        ----------
        x : ndarray, shape (2n + 4,)
            State.
        u : ndarray, shape (n - 1,)
            Joint torques [N m].

        Returns
        -------
        ddtheta : ndarray, shape (n,)
            [rad/s^2].
        ddp : ndarray, shape (2,)
            [m/s^2].
        """
        dx = self.rhs(0.0, x, u)
        n = self.n_links
        return dx[n + 2 : 2 * n + 2], dx[2 * n + 2 :]

    # -- kinematics -------------------------------------------------------------------------

    def _split(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        x = np.asarray(x, dtype=float)
        if x.shape[-1] != self.state_size or x.ndim not in (1, 2):
            raise ValueError(
                f"x has shape {x.shape}; expected ({self.state_size},) or (N, {self.state_size})"
            )
        n = self.n_links
        return x[..., :n], x[..., n : n + 2], x[..., n + 2 : 2 * n + 2], x[..., 2 * n + 2 :]

    def joint_angles(self, x: np.ndarray) -> np.ndarray:
        """Joint angles ``phi = D theta`` [rad], shape (n - 1,) or (N, n - 1).

        Parameters
        ----------
        x : ndarray, shape (2n + 4,) or (N, 2n + 4)
            State ``[theta, p, dtheta, dp]`` (one, or one per row).

        Returns
        -------
        ndarray, shape (n - 1,) or (N, n - 1)
            ``phi`` [rad], joint i between links i and i + 1.
        """
        phi: np.ndarray = self._split(x)[0] @ self._D.T
        return phi

    def joint_rates(self, x: np.ndarray) -> np.ndarray:
        """Joint angular rates ``dphi = D dtheta`` [rad/s], shape (n - 1,) or (N, n - 1).

        Parameters
        ----------
        x : ndarray, shape (2n + 4,) or (N, 2n + 4)
            State ``[theta, p, dtheta, dp]`` (one, or one per row).

        Returns
        -------
        ndarray, shape (n - 1,) or (N, n - 1)
            ``dphi`` [rad/s].
        """
        dphi: np.ndarray = self._split(x)[2] @ self._D.T
        return dphi

    def heading(self, x: np.ndarray) -> np.ndarray | float:
        """Heading ``varphi = mean(theta)`` [rad] (docs/conventions.md).

        Parameters
        ----------
        x : ndarray, shape (2n + 4,) or (N, 2n + 4)
            State ``[theta, p, dtheta, dp]`` (one, or one per row).

        Returns
        -------
        float or ndarray, shape (N,)
            ``varphi`` [rad], not wrapped.
        """
        varphi: np.ndarray | float = self._split(x)[0].mean(axis=-1)
        return varphi

    def link_positions(self, x: np.ndarray) -> np.ndarray:
        """Link CM positions ``X = -l K^T cos(theta) + e p_x`` (App. A) [m], shape (..., n, 2).

        Parameters
        ----------
        x : ndarray, shape (2n + 4,) or (N, 2n + 4)
            State ``[theta, p, dtheta, dp]`` (one, or one per row).

        Returns
        -------
        ndarray, shape (..., n, 2)
            The (x, y) position of each link's centre [m], link 1 (the tail) first.
        """
        theta, p, _, _ = self._split(x)
        px = -np.cos(theta) @ self._lkt.T + p[..., :1]
        py = -np.sin(theta) @ self._lkt.T + p[..., 1:]
        return np.stack([px, py], axis=-1)

    def link_velocities(self, x: np.ndarray) -> np.ndarray:
        """Link CM velocities ``dX = l K^T S dtheta + e dp_x`` (App. A) [m/s], (..., n, 2).

        Parameters
        ----------
        x : ndarray, shape (2n + 4,) or (N, 2n + 4)
            State ``[theta, p, dtheta, dp]`` (one, or one per row).

        Returns
        -------
        ndarray, shape (..., n, 2)
            The (x, y) velocity of each link's centre [m/s].
        """
        theta, _, dtheta, dp = self._split(x)
        vx = (np.sin(theta) * dtheta) @ self._lkt.T + dp[..., :1]
        vy = -(np.cos(theta) * dtheta) @ self._lkt.T + dp[..., 1:]
        return np.stack([vx, vy], axis=-1)

    def link_endpoints(self, x: np.ndarray) -> np.ndarray:
        """Joint and end positions from the tail end of link 1 to the head end of link n.

        Parameters
        ----------
        x : ndarray, shape (2n + 4,) or (N, 2n + 4)
            State ``[theta, p, dtheta, dp]`` (one, or one per row).

        Returns
        -------
        ndarray, shape (..., n + 1, 2)
            [m]; point i + 1 is the front end of link i (``X_i + l t_i``).
        """
        theta = self._split(x)[0]
        centres = self.link_positions(x)
        half = self.params.half_length
        tangent = np.stack([np.cos(theta), np.sin(theta)], axis=-1) * half
        tail = centres[..., :1, :] - tangent[..., :1, :]
        return np.concatenate([tail, centres + tangent], axis=-2)

    def cm_velocity(self, x: np.ndarray) -> np.ndarray:
        """CM velocity ``dp`` [m/s], shape (..., 2).

        Parameters
        ----------
        x : ndarray, shape (2n + 4,) or (N, 2n + 4)
            State ``[theta, p, dtheta, dp]`` (one, or one per row).

        Returns
        -------
        ndarray, shape (..., 2)
            ``dp`` [m/s].
        """
        return self._split(x)[3]

    # -- energy -----------------------------------------------------------------------------

    def kinetic_energy(self, x: np.ndarray, include_added_mass: bool = True) -> np.ndarray | float:
        """Kinetic energy of the links [J], optionally with the added-mass energy.

        ``sum_i m |v_i|^2 / 2 + (m l^2/3) dtheta_i^2 / 2``, plus, with ``include_added_mass``,
        ``v_ri^T M_i v_ri / 2 + lambda1 dtheta_i^2 / 2`` with ``M_i = mu_t t t^T + mu_n n n^T``
        and ``v_ri = v_i - V_c`` (Kelasidi et al. 2014 added mass).

        Parameters
        ----------
        x : ndarray, shape (2n + 4,) or (N, 2n + 4)
            State ``[theta, p, dtheta, dp]`` (one, or one per row).
        include_added_mass : bool, optional
            Add the added-mass energy (default True).

        Returns
        -------
        float or ndarray, shape (N,)
            The kinetic energy [J].
        """
        p = self.params
        theta, _, dtheta, _ = self._split(x)
        v = self.link_velocities(x)
        energy = 0.5 * p.mass * np.sum(v**2, axis=(-1, -2)) + 0.5 * p.inertia * np.sum(
            dtheta**2, axis=-1
        )
        if include_added_mass:
            vr = v - np.asarray(p.current)
            v_t = np.cos(theta) * vr[..., 0] + np.sin(theta) * vr[..., 1]
            v_n = -np.sin(theta) * vr[..., 0] + np.cos(theta) * vr[..., 1]
            energy = energy + 0.5 * np.sum(p.mu_t * v_t**2 + p.mu_n * v_n**2, axis=-1)
            energy = energy + 0.5 * p.lambda1 * np.sum(dtheta**2, axis=-1)
        total: np.ndarray | float = energy  # numpy's stubs type the sums as Any
        return total

    def hydrodynamic_power(self, x: np.ndarray) -> np.ndarray | float:
        """Power of the drag forces and drag torques on the robot [W] (<= 0 without current).

        ``sum_i v_i . f_drag,i - lambda2 dtheta_i^2 - lambda3 |dtheta_i| dtheta_i^2``; the
        added-mass force is not included (Kelasidi et al. 2014 fluid model).

        Parameters
        ----------
        x : ndarray, shape (2n + 4,) or (N, 2n + 4)
            State ``[theta, p, dtheta, dp]`` (one, or one per row).

        Returns
        -------
        float or ndarray, shape (N,)
            The power [W].
        """
        p = self.params
        theta, _, dtheta, _ = self._split(x)
        v = self.link_velocities(x)
        vr = v - np.asarray(p.current)
        cos, sin = np.cos(theta), np.sin(theta)
        v_t = cos * vr[..., 0] + sin * vr[..., 1]
        v_n = -sin * vr[..., 0] + cos * vr[..., 1]
        f_t = -(p.c_t * v_t + p.c_t2 * np.abs(v_t) * v_t)
        f_n = -(p.c_n * v_n + p.c_n2 * np.abs(v_n) * v_n)
        # power with the absolute link velocity: v . f = (t . v) f_t + (n . v) f_n
        vt_abs = cos * v[..., 0] + sin * v[..., 1]
        vn_abs = -sin * v[..., 0] + cos * v[..., 1]
        torque_power = -(p.lambda2 * dtheta**2 + p.lambda3 * np.abs(dtheta) * dtheta**2)
        power: np.ndarray | float = np.sum(vt_abs * f_t + vn_abs * f_n + torque_power, axis=-1)
        return power
