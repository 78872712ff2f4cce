"""Generic L1 adaptive controller with piecewise-constant adaptation (matched + unmatched).

Nothing here knows about snakes: the controller works for any LTI reference system
``(A_m, b_m, c)`` that meets the conditions listed in :class:`L1AdaptiveController`.

References
----------
.. [1] The paper, Sec. 3.1: state predictor, adaptive law, control law.
.. [2] N. Hovakimyan and C. Cao, *L1 Adaptive Control Theory*, SIAM, 2010, Sec. 3.3
   (piecewise-constant adaptive law for systems with unmatched uncertainties).
.. [3] A. Isidori, *Nonlinear Control Systems*, 3rd ed., Springer, 1995, Sec. 5.1
   (normal form and zero dynamics of a square system with uniform vector relative degree;
   Byrnes and Isidori 1991).
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import NamedTuple

import control
import numpy as np
import scipy.linalg

from uwsnake.control.filters import LowPassFilter, zoh_discretize

__all__ = ["L1AdaptiveController"]

_LAWS = ("exact", "euler")
#: A Markov-type coefficient whose norm is below this fraction of its natural scale counts as 0.
_ZERO_RTOL = 1e-10
#: Relative tolerance of the orthogonality b_m^T b_um = 0.
_ORTHO_RTOL = 1e-9
#: Largest accepted condition number of [b_m, b_um] (and of c A^{rho-1} b_m).
_COND_MAX = 1e12


def _matrix(
    name: str, value, shape: tuple[int | None, int | None], hint: str, vector: str = ""
) -> np.ndarray:
    """Return ``value`` as a finite float matrix of ``shape`` (None = any), or raise.

    A 1-d ``value`` is taken as one column (``vector="column"``) or one row (``"row"``).
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real matrix ({hint}): {exc}") from None
    if arr.ndim == 1 and vector:
        arr = arr.reshape((-1, 1) if vector == "column" else (1, -1))
    if arr.ndim != 2 or any(
        s is not None and s != n for s, n in zip(shape, arr.shape, strict=True)
    ):
        want = " x ".join("any" if s is None else str(s) for s in shape)
        raise ValueError(f"{name} has shape {arr.shape}; expected ({want}) ({hint})")
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        i, j = bad[0]
        raise ValueError(f"{name} must be finite; {name}[{i}, {j}] = {arr[i, j]}")
    return arr


class _NormalForm(NamedTuple):
    """Byrnes-Isidori normal form data of (A, b_m, c) with uniform vector relative degree."""

    rho: int  # vector relative degree
    gamma: np.ndarray  # (M, M) high-frequency gain c A^{rho-1} b_m
    c_powers: list[np.ndarray]  # [c, c A, ..., c A^rho], each (M, N)
    zero_basis: np.ndarray  # (N - rho M, N) orthonormal rows L with L b_m = 0
    x_from_xi: np.ndarray  # (N, rho M) columns of T^{-1} for xi = [c; ...; c A^{rho-1}] x
    x_from_eta: np.ndarray  # (N, N - rho M) columns of T^{-1} for eta = L x
    zero_dynamics: np.ndarray  # (N - rho M, N - rho M) L A T^{-1}[:, eta]; eig = zeros of H_m


def _normal_form(a: np.ndarray, b_m: np.ndarray, c: np.ndarray) -> _NormalForm:
    """Compute the normal form of the square system (a, b_m, c); raise if not applicable."""
    n, m = b_m.shape
    norm_a, norm_b, norm_c = (np.linalg.norm(v, 2) for v in (a, b_m, c))
    c_powers = [c]
    rho = None
    for k in range(1, n + 1):
        markov = c_powers[-1] @ b_m  # c A^{k-1} b_m
        scale = norm_c * norm_a ** (k - 1) * norm_b
        if np.linalg.norm(markov, 2) > _ZERO_RTOL * scale:
            if np.linalg.cond(markov) > _COND_MAX:
                raise ValueError(
                    f"H_m = c (sI - A_m)^-1 b_m has no uniform vector relative degree: the first "
                    f"nonzero Markov parameter c A_m^{k - 1} b_m is singular (rank "
                    f"{np.linalg.matrix_rank(markov)} < {m}); it must be invertible"
                )
            rho = k
            break
        c_powers.append(c_powers[-1] @ a)
    if rho is None:
        raise ValueError("H_m = c (sI - A_m)^-1 b_m is identically zero; it must be invertible")
    c_powers.append(c_powers[-1] @ a)  # now c A^0 .. c A^rho
    gamma = c_powers[rho - 1] @ b_m
    # Isidori (1995) Sec. 5.1: eta = L x with L b_m = 0, L orthogonal to c A^j (j < rho - 1)
    left_null = scipy.linalg.null_space(b_m.T)  # (N, N - M), orthonormal, b_m^T . = 0
    if rho > 1:
        lower = np.vstack(c_powers[: rho - 1])  # rows already in the left null space of b_m
        zero_basis = (left_null @ scipy.linalg.null_space(lower @ left_null)).T
    else:
        zero_basis = left_null.T
    n_eta = n - rho * m
    if zero_basis.shape[0] != n_eta:
        raise ValueError(
            f"normal form of (A_m, b_m, c) failed: expected {n_eta} zero-dynamics states, found "
            f"{zero_basis.shape[0]} (rows of [c; c A_m; ...] are linearly dependent)"
        )
    t = np.vstack([*c_powers[:rho], zero_basis])  # x -> [xi; eta]
    t_inv = np.linalg.inv(t)
    x_from_xi, x_from_eta = t_inv[:, : rho * m], t_inv[:, rho * m :]
    # Isidori (1995) Sec. 5.1: eta' = L A_m x (L b_m = 0); on xi = 0: eta' = L A_m T^-1 eta
    zero_dynamics = zero_basis @ a @ x_from_eta
    return _NormalForm(rho, gamma, c_powers, zero_basis, x_from_xi, x_from_eta, zero_dynamics)


def _unmatched_filter(
    a: np.ndarray, b_um: np.ndarray, nf: _NormalForm, c2: LowPassFilter
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Realise ``C2(s) H_m^{-1}(s) H_um(s)`` in state space without any cancellation.

    ``z = H_m^-1 H_um v`` is the input that keeps the output of
    ``x' = A x + b_m z - b_um v`` at zero. Since ``C2`` is scalar it commutes with the
    transfer matrix, so the inverse system is driven by ``v_f = C2 v`` whose derivatives up to
    C2's relative degree are read off C2's controllable canonical state. The realisation has
    the states ``[q (C2 per channel); eta (zero dynamics)]`` and poles = C2 poles and zeros of
    ``H_m``, by construction. Without zero dynamics (``N = rho M``) it reduces to the
    polynomial ``sum_j P_j s^j C2(s)`` read off the states of C2 (Markov-type identities).
    """
    m = nf.gamma.shape[0]
    n_um = b_um.shape[1]
    rho, cp = nf.rho, nf.c_powers
    n_der = rho  # derivatives v_f^(0) .. v_f^(rho - 1) can appear
    # xi_k = c A^k x = sum_{j<k} c A^{k-1-j} b_um v_f^(j) on the zero-output trajectory
    xi = np.zeros((rho * m, n_der * n_um))
    for k in range(rho):
        for j in range(k):
            xi[k * m : (k + 1) * m, j * n_um : (j + 1) * n_um] = cp[k - 1 - j] @ b_um
    direct = np.hstack([cp[rho - 1 - j] @ b_um for j in range(n_der)])
    gamma_inv = np.linalg.inv(nf.gamma)
    # y^(rho) = c A^rho x + Gamma z - sum_j c A^{rho-1-j} b_um v_f^(j) = 0 -> z (Isidori 5.1)
    out_v = -gamma_inv @ (cp[rho] @ nf.x_from_xi @ xi - direct)
    out_eta = -gamma_inv @ cp[rho] @ nf.x_from_eta
    # eta' = L A x - L b_um v_f  (L b_m = 0)
    select0 = np.zeros((n_um, n_der * n_um))
    select0[:, :n_um] = np.eye(n_um)
    eta_v = nf.zero_basis @ (a @ nf.x_from_xi @ xi - b_um @ select0)
    # highest derivative of v_f that really appears -> required relative degree of C2
    coeff = np.vstack([out_v, eta_v])
    norms = [np.linalg.norm(coeff[:, j * n_um : (j + 1) * n_um]) for j in range(n_der)]
    top = max(norms)
    needed = max((j for j in range(n_der) if norms[j] > _ZERO_RTOL * top), default=0)
    if c2.relative_degree < needed:
        raise ValueError(
            f"C2 has relative degree {c2.relative_degree}, but C2 H_m^-1 H_um is proper only if "
            f"C2 has relative degree >= {needed} (H_m^-1 H_um has polynomial degree {needed})"
        )
    width = (needed + 1) * n_um
    out_v, eta_v = out_v[:, :width], eta_v[:, :width]
    # v_f^(j) = (I kron H[j]) q + d[j] v  (Markov parameters of C2, filters.py)
    h, d = c2.output_derivative_maps(needed)
    eye = np.eye(n_um)
    der_q = np.vstack([np.kron(eye, h[j]) for j in range(needed + 1)])
    der_v = np.vstack([d[j] * eye for j in range(needed + 1)])
    a_c, b_c, _, _ = c2.controllable_canonical()
    n_q = n_um * c2.order
    n_eta = nf.zero_dynamics.shape[0]
    a_f = np.zeros((n_q + n_eta, n_q + n_eta))
    a_f[:n_q, :n_q] = np.kron(eye, a_c)
    a_f[n_q:, :n_q] = eta_v @ der_q
    a_f[n_q:, n_q:] = nf.zero_dynamics
    b_f = np.vstack([np.kron(eye, b_c), eta_v @ der_v])
    c_f = np.hstack([out_v @ der_q, out_eta])
    d_f = out_v @ der_v
    return a_f, b_f, c_f, d_f


class L1AdaptiveController:
    r"""L1 adaptive controller with piecewise-constant adaptation for an LTI reference system.

    The plant, written around the (already stabilised) reference system, is

    .. math:: \dot x = A_m x + b_m u + b_m \sigma_m + b_{um} \sigma_{um}, \quad y = c x

    with ``x`` in R^N and ``u``, ``y`` in R^M. The controller (paper Sec. 3.1;
    Hovakimyan & Cao 2010, Sec. 3.3) consists of the state predictor

    .. math:: \dot{\hat x} = A_m \hat x + b_m u + b_m \hat\sigma_m + b_{um} \hat\sigma_{um},
              \quad \hat x(0) = x_0,

    the piecewise-constant adaptive law at ``t = i T`` (``law="exact"``)

    .. math:: [\hat\sigma_m; \hat\sigma_{um}](iT) = -[b_m, b_{um}]^{-1} \Phi(T)^{-1}
              e^{A_m T} \tilde x(iT), \quad \Phi(T) = A_m^{-1}(e^{A_m T} - I),
              \quad \tilde x = \hat x - x,

    or the paper's Euler form ``-(1/T) [b_m, b_um]^-1 (I + A_m T) xtilde(iT)``
    (``law="euler"``), and the control law

    .. math:: u(s) = K_g r(s) - C_1(s) \hat\sigma_m(s)
              - C_2(s) H_m^{-1}(s) H_{um}(s) \hat\sigma_{um}(s),

    ``K_g = -(c A_m^{-1} b_m)^{-1}``, ``H_m = c (sI - A_m)^{-1} b_m``,
    ``H_um = c (sI - A_m)^{-1} b_um``.

    Parameters
    ----------
    A_m : array_like, shape (N, N)
        Hurwitz state matrix of the reference system.
    b_m : array_like, shape (N, M)
        Input matrix (a 1-d array of length N is taken as one column).
    c : array_like, shape (M, N)
        Output matrix (a 1-d array of length N is taken as one row).
    Ts : float
        Sample time T [s] of the adaptive law and of the held control, finite and > 0.
    C1 : control.TransferFunction or tuple of (array_like, array_like) or LowPassFilter
        SISO low-pass filter applied to each matched estimate (stable, strictly proper,
        C1(0) = 1).
    C2 : control.TransferFunction or tuple of (array_like, array_like) or LowPassFilter or None
        SISO low-pass filter of the unmatched compensation, applied per channel; its relative
        degree must make ``C2 H_m^-1 H_um`` proper. ``None`` switches the unmatched
        compensation off (ablation).
    b_um : array_like, shape (N, N - M), optional
        Unmatched input directions with ``b_m^T b_um = 0`` and ``[b_m, b_um]`` invertible.
        Default: an orthonormal basis of the null space of ``b_m^T``.
    law : {"exact", "euler"}, optional
        Piecewise-constant adaptive law (default ``"exact"``, see docs/open-choices.md).

    Attributes
    ----------
    A_m, b_m, c, b_um : ndarray
        The validated matrices, shapes (N, N), (N, M), (M, N), (N, N - M). Read-only: the
        step matrices are computed from them once, at construction.
    Ts : float
        Sample time T [s].
    law : str
        ``"exact"`` or ``"euler"``.
    C1, C2 : LowPassFilter or None
        The validated filters (``C2`` None when switched off).
    K_g : ndarray, shape (M, M)
        Static feedforward gain ``-(c A_m^-1 b_m)^-1``.
    adaptation_gain : ndarray, shape (N, N)
        ``G`` with ``[sigma_hat_m; sigma_hat_um] = -G xtilde``.
    relative_degree : int
        Uniform vector relative degree ``rho`` of ``H_m``.
    zeros : ndarray of complex, shape (N - rho M,)
        Zeros of ``H_m`` (eigenvalues of its zero dynamics).

    Raises
    ------
    ValueError
        If a matrix has the wrong shape or a non-finite entry, ``A_m`` is not Hurwitz, ``H_m``
        is not square, has no uniform vector relative degree or is not minimum phase,
        ``b_um`` is not orthogonal to ``b_m`` or ``[b_m, b_um]`` is singular, a filter is
        invalid (see :class:`~uwsnake.control.filters.LowPassFilter`), C2's relative degree is
        too low, ``Ts`` is not finite and > 0, or ``law`` is unknown.

    Notes
    -----
    Requirements on ``H_m``: square, uniform vector relative degree ``rho`` (``c A_m^j b_m = 0``
    for ``j < rho - 1`` and ``c A_m^{rho-1} b_m`` invertible) and minimum phase (zeros in the
    open left half-plane). ``C2 H_m^-1 H_um`` is realised in state space from the normal form
    ([3] in the module references): ``H_m^-1 H_um v`` is the input that keeps the output at
    zero when ``-b_um v`` enters the reference system. Nothing is cancelled numerically: the
    realisation's poles are C2's poles (per unmatched channel) and the zeros of ``H_m``. When
    ``N = rho M`` there are no zero dynamics and ``H_m^-1 H_um`` is a polynomial matrix (e.g.
    ``B2^-1 ((sI + A22) R1 + R2)`` for ``A_m = [[0, I], [-A21, -A22]]``, ``b_m = [0; B2]``,
    ``c = [I, 0]``, ``b_um = [R1; R2]``).

    Sampled-data convention: all estimates are held over each sample period (ZOH), so the
    filters are discretised exactly. The filter output used at step k is the continuous
    filter's output at ``t = kT`` after the jump of its input to the new estimate (the
    right limit ``kT+``): the response to the estimates held on earlier periods plus the
    direct feedthrough of the current estimate. ``C1`` is strictly proper, so its output at
    ``kT`` depends on the past only (the matched estimate of step k acts from step k + 1);
    ``C2 H_m^-1 H_um`` is biproper when C2's relative degree equals the needed degree, and then
    the current unmatched estimate acts at once. This is the exact value, at the sample
    instants, of the continuous control law driven by the piecewise-constant estimates.

    With a constant disturbance and the exact law, the estimate converges in one step to
    ``[b_m, b_um]^-1 e^{A_m T} [b_m, b_um] sigma`` (an O(T) bias: the law cancels the
    prediction error, it does not estimate sigma), and ``y`` to
    ``r + c Phi(T) [b_m, b_um] sigma``; both tend to the ideal values as ``T -> 0``.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[0.0, 1.0], [-4.0, -4.0]])
    >>> ctrl = L1AdaptiveController(A, [0.0, 1.0], [1.0, 0.0], 0.01,
    ...                             ([100.0], [1.0, 20.0, 100.0]), ([100.0], [1.0, 20.0, 100.0]))
    >>> ctrl.reset(np.zeros(2))
    >>> u = ctrl.update(np.zeros(2), np.array([0.1]))
    """

    def __init__(self, A_m, b_m, c, Ts, C1, C2, b_um=None, law="exact") -> None:
        if (
            isinstance(Ts, bool)
            or not isinstance(Ts, int | float | np.floating | np.integer)
            or not math.isfinite(Ts)
            or Ts <= 0
        ):
            raise ValueError(f"Ts={Ts!r} must be a finite float > 0 (sample time in s)")
        if law not in _LAWS:
            raise ValueError(f"law={law!r} is not valid; use one of {_LAWS}")
        a = _matrix("A_m", A_m, (None, None), "square N x N")
        n = a.shape[0]
        if a.shape != (n, n) or n == 0:
            raise ValueError(f"A_m has shape {a.shape}; expected a square N x N matrix, N >= 1")
        eig = np.linalg.eigvals(a)
        worst = eig[np.argmax(eig.real)]
        if worst.real >= 0:
            raise ValueError(
                f"A_m must be Hurwitz (all eigenvalues in the open left half-plane); eigenvalue "
                f"{complex(worst):.6g} has real part {worst.real:.6g} >= 0"
            )
        b_m = _matrix("b_m", b_m, (n, None), f"N x M with N = {n} rows, like A_m", "column")
        m = b_m.shape[1]
        if not 1 <= m <= n:
            raise ValueError(f"b_m has shape {b_m.shape}; expected N x M with 1 <= M <= N = {n}")
        c = _matrix("c", c, (None, n), f"M x N with N = {n} columns, like A_m", "row")
        if c.shape[0] != m:
            raise ValueError(
                f"H_m = c (sI - A_m)^-1 b_m must be square: c has {c.shape[0]} rows (outputs) but "
                f"b_m has {m} columns (inputs); expected c of shape ({m}, {n})"
            )
        if b_um is None:
            b_um = scipy.linalg.null_space(b_m.T)  # orthonormal, b_m^T b_um = 0
        else:
            b_um = _matrix("b_um", b_um, (n, n - m), f"N x (N - M) = {n} x {n - m}")
            ortho = np.linalg.norm(b_m.T @ b_um, 2)
            if ortho > _ORTHO_RTOL * np.linalg.norm(b_m, 2) * np.linalg.norm(b_um, 2):
                raise ValueError(
                    f"b_um must be orthogonal to b_m (b_m^T b_um = 0 within relative tolerance "
                    f"{_ORTHO_RTOL:g}); got ||b_m^T b_um|| = {ortho:.3g}"
                )
        big_b = np.hstack([b_m, b_um])
        cond = np.linalg.cond(big_b)
        if not cond <= _COND_MAX:
            raise ValueError(
                f"[b_m, b_um] must be invertible; its condition number is {cond:.3g} "
                f"(> {_COND_MAX:.0e}; b_m needs full column rank and b_um full column rank)"
            )
        nf = _normal_form(a, b_m, c)
        zeros = np.linalg.eigvals(nf.zero_dynamics)
        if zeros.size and zeros.real.max() >= 0:
            z = zeros[np.argmax(zeros.real)]
            raise ValueError(
                f"H_m = c (sI - A_m)^-1 b_m must be minimum phase (zeros in the open left "
                f"half-plane); zero {complex(z):.6g} has real part {z.real:.6g} >= 0"
            )
        c1 = LowPassFilter(C1, name="C1")
        c2 = None if C2 is None else LowPassFilter(C2, name="C2")

        ts = float(Ts)
        self.A_m, self.b_m, self.c, self.b_um = a, b_m, c, b_um
        self.Ts, self.law = ts, law
        self.C1, self.C2 = c1, c2
        self.zeros = zeros
        self.relative_degree = nf.rho
        # paper Sec. 3.1: K_g = -(c A_m^-1 b_m)^-1
        self.K_g = -np.linalg.inv(c @ np.linalg.solve(a, b_m))

        # predictor step matrices e^{A_m T}, Phi(T) = int_0^T e^{A_m s} ds (Van Loan, one expm)
        a_d, phi = zoh_discretize(a, np.eye(n), ts)
        if law == "exact":
            # Hovakimyan & Cao 2010, Sec. 3.3: sigma_hat = -B^-1 Phi(T)^-1 e^{A_m T} xtilde
            gain = np.linalg.solve(big_b, np.linalg.solve(phi, a_d))
        else:
            # paper Sec. 3.1, adaptation law (Euler form): -(1/T) (I + A_m T) xtilde, split by B^-1
            gain = np.linalg.solve(big_b, (np.eye(n) + a * ts) / ts)
        self.adaptation_gain = gain
        a1, b1, c1d, d1 = c1.discretize_zoh(ts, m)
        if c2 is not None and n > m:
            self._unmatched = _unmatched_filter(a, b_um, nf, c2)
            a2, b2 = zoh_discretize(self._unmatched[0], self._unmatched[1], ts)
            c2d, d2 = self._unmatched[2], self._unmatched[3]
        else:
            self._unmatched = None
            a2, b2 = np.zeros((0, 0)), np.zeros((0, n - m))
            c2d, d2 = np.zeros((m, 0)), np.zeros((m, n - m))

        # fused step: [u; xhat+; q1+; q2+; sigma] = big @ [xhat; q1; q2; xtilde; r], built from
        # the numbered steps of update() so that one update is one matrix-vector product
        n1, n2 = a1.shape[0], a2.shape[0]
        nz = n + n1 + n2
        width = nz + n + m
        sel = np.eye(width)
        s_xhat, s_q1, s_q2 = sel[:n], sel[n : n + n1], sel[n + n1 : nz]
        s_xtilde, s_r = sel[nz : nz + n], sel[nz + n :]
        # (2) sigma = -gain xtilde (step (1), xtilde = xhat - x, is done in update())
        sigma = -gain @ s_xtilde
        sig_m, sig_um = sigma[:m], sigma[m:]
        # (3) paper Sec. 3.1 control law, filters sampled at kT+ (ZOH-exact, see Notes)
        u = self.K_g @ s_r - (c1d @ s_q1 + d1 @ sig_m) - (c2d @ s_q2 + d2 @ sig_um)
        q1_next = a1 @ s_q1 + b1 @ sig_m
        q2_next = a2 @ s_q2 + b2 @ sig_um
        # (4) predictor over [kT, (k+1)T] with u and sigma held (ZOH-exact)
        xhat_next = a_d @ s_xhat + phi @ (b_m @ u + big_b @ sigma)
        self._big = np.ascontiguousarray(np.vstack([u, xhat_next, q1_next, q2_next, sigma]))
        self._n, self._m = n, m
        self._work = np.zeros(width)
        self._out = np.zeros(m + nz + n)
        # views into the work vector [z; xtilde; r] and the result [u; z_next; sigma]
        self._z, self._xhat = self._work[:nz], self._work[:n]
        self._xtilde, self._r = self._work[nz : nz + n], self._work[nz + n :]
        self._inputs = self._work[nz:]
        self._u, self._z_next = self._out[:m], self._out[m : m + nz]
        self._sigma_m, self._sigma_um = self._out[m + nz : m + nz + m], self._out[m + nz + m :]
        self.reset(np.zeros(n))

    # ----------------------------------------------------------------------------- state
    def reset(self, x0) -> None:
        """Set the predictor state to ``x0`` and clear the estimates and filter states.

        Parameters
        ----------
        x0 : array_like, shape (N,)
            Initial predictor state (the measured initial state of the plant).
        """
        x0 = self._vector("x0", x0, self._n)
        self._work[:] = 0.0
        self._xhat[...] = x0
        self._out[:] = 0.0

    def update(self, x, r) -> np.ndarray:
        """Run one sample period at ``t = kT`` and return the control to hold until ``(k+1)T``.

        The order of operations:

        1. ``xtilde = xhat(kT) - x``  (prediction error);
        2. ``[sigma_hat_m; sigma_hat_um] = -gain @ xtilde`` (adaptive law, ``law``);
        3. ``u_k = K_g r - y_C1 - y_C2`` with ``y_C1``, ``y_C2`` the outputs at ``kT+`` of
           ``C1`` (on sigma_hat_m) and ``C2 H_m^-1 H_um`` (on sigma_hat_um): the response to
           earlier held estimates plus the feedthrough of the current one; then the filter
           states advance to ``(k+1)T`` with the current estimates held;
        4. ``xhat((k+1)T) = e^{A_m T} xhat + Phi(T) (b_m (u_k + sigma_hat_m)
           + b_um sigma_hat_um)``.

        Parameters
        ----------
        x : array_like, shape (N,)
            Measured state at ``t = kT``.
        r : array_like, shape (M,)
            Reference at ``t = kT``.

        Returns
        -------
        u : ndarray, shape (M,)
            Control ``u_k``, to be held on ``[kT, (k+1)T)``.

        Raises
        ------
        ValueError
            If ``x`` or ``r`` has the wrong shape or a non-finite entry (the state is left
            unchanged).
        """
        x = np.asarray(x, dtype=float)
        r = np.asarray(r, dtype=float)
        if x.shape != (self._n,) or r.shape != (self._m,):
            self._vector("x", x, self._n)
            self._vector("r", r, self._m)
        np.subtract(self._xhat, x, out=self._xtilde)  # (1) xtilde = xhat - x
        self._r[...] = r
        inputs = self._inputs  # view of [xtilde; r] in the work vector
        if not math.isfinite(np.dot(inputs, inputs)):  # cheap screen for NaN / inf
            self._vector("x", x, self._n)
            self._vector("r", r, self._m)
        # steps (2)-(4) fused into one product (see __init__)
        np.dot(self._big, self._work, out=self._out)
        self._z[...] = self._z_next
        return self._u.copy()

    @staticmethod
    def _vector(name: str, value, size: int) -> np.ndarray:
        """Return ``value`` as a finite float vector of length ``size``, or raise."""
        arr = np.asarray(value, dtype=float)
        if arr.shape != (size,):
            raise ValueError(f"{name} has shape {arr.shape}; expected ({size},)")
        if not np.isfinite(arr).all():
            i = int(np.argmin(np.isfinite(arr)))
            raise ValueError(f"{name} must be finite; {name}[{i}] = {arr[i]}")
        return arr

    @property
    def sigma_hat(self) -> tuple[np.ndarray, np.ndarray]:
        """Current estimates (sigma_hat_m, sigma_hat_um), ndarrays of shapes (M,), (N - M,).

        The estimates computed at the last update (held over the current period); zero after
        :meth:`reset`.
        """
        return self._sigma_m.copy(), self._sigma_um.copy()

    @property
    def x_hat(self) -> np.ndarray:
        """Predictor state xhat, ndarray of shape (N,), at the next sample instant ``(k+1)T``.

        After :meth:`reset` it is ``x0``; after an update at ``kT`` it is ``xhat((k+1)T)``.
        """
        return self._xhat.copy()

    # ---------------------------------------------------------------------- interop
    @cached_property
    def H_m(self) -> control.StateSpace:
        """Reference system ``H_m(s) = c (sI - A_m)^-1 b_m`` (M outputs x M inputs)."""
        return control.ss(self.A_m, self.b_m, self.c, np.zeros((self._m, self._m)))

    @cached_property
    def H_um(self) -> control.StateSpace | None:
        """Unmatched channel ``H_um(s) = c (sI - A_m)^-1 b_um`` (None if N = M)."""
        if self._n == self._m:
            return None
        return control.ss(self.A_m, self.b_um, self.c, np.zeros((self._m, self._n - self._m)))

    @cached_property
    def filter_unmatched(self) -> control.StateSpace | None:
        """The realised ``C2(s) H_m^-1(s) H_um(s)``.

        M outputs x (N - M) inputs; its poles are C2's poles (per unmatched channel) and the
        zeros of ``H_m``. None if ``C2`` is None or ``N = M``.
        """
        if self._unmatched is None:
            return None
        return control.ss(*self._unmatched)

    def as_state_space(self, with_estimates: bool = False) -> control.StateSpace:
        """The whole controller as a discrete-time LTI system (``dt = Ts``).

        The predictor, the adaptive law and the filters are linear, so one update is
        ``z+ = A z + B [x; r]``, ``u = C z + D [x; r]`` with ``z`` = (predictor state, filter
        states); use it for loop transfer functions, margins and Bode plots with
        python-control.

        Parameters
        ----------
        with_estimates : bool
            Also output the estimates ``sigma_hat_m`` (M) and ``sigma_hat_um`` (N - M) that
            the update uses.

        Returns
        -------
        control.StateSpace
            Inputs ``x_1..x_N, r_1..r_M``, outputs ``u_1..u_M`` (then the estimates),
            ``dt = Ts``; starting from the zero state it reproduces :meth:`update` after
            ``reset(0)``.
        """
        n, m = self._n, self._m
        nz = self._work.size - n - m
        big = self._big
        on_z = big[:, :nz].copy()
        on_z[:, :n] += big[:, nz : nz + n]  # xtilde = xhat - x, xhat = z[:n]
        on_inputs = np.hstack([-big[:, nz : nz + n], big[:, nz + n :]])
        rows = np.r_[0:m, m + nz : m + nz + n] if with_estimates else np.r_[0:m]
        outputs = [f"u_{i}" for i in range(1, m + 1)]
        if with_estimates:
            outputs += [f"sigma_hat_m_{i}" for i in range(1, m + 1)]
            outputs += [f"sigma_hat_um_{i}" for i in range(1, n - m + 1)]
        return control.ss(
            on_z[m : m + nz],
            on_inputs[m : m + nz],
            on_z[rows],
            on_inputs[rows],
            self.Ts,
            inputs=[f"x_{i}" for i in range(1, n + 1)] + [f"r_{i}" for i in range(1, m + 1)],
            outputs=outputs,
            name="l1_controller",
        )

    def __repr__(self) -> str:
        return (
            f"L1AdaptiveController(N={self._n}, M={self._m}, Ts={self.Ts!r}, law={self.law!r}, "
            f"relative_degree={self.relative_degree}, C1={self.C1!r}, C2={self.C2!r})"
        )
