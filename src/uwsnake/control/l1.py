"""Generic L1 adaptive controller with piecewise-constant adaptation (matched + unmatched).

Nothing here knows about snakes: the controller works for any LTI reference system
``(A_m, b_m, c)`` that meets the conditions listed in :class:`L1AdaptiveController`.

References
----------
.. [1] The paper, Sec. 3.1: state predictor, adaptive law, control law.
.. [2] N. Hovakimyan and C. Cao, *L1 Adaptive Control Theory*, SIAM, 2010, Sec. 3.3
   (piecewise-constant adaptive law for systems with unmatched uncertainties).
.. [3] A. Isidori, *Nonlinear Control Systems*, 3rd ed., Springer, 1995, Sec. 5.1 (normal
   form and zero dynamics, uniform vector relative degree; Byrnes and Isidori 1991).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uwsnake._deprecation import legacy_positionals
from uwsnake.control.filters import LowPassFilter, TransferFunctionLike, zoh_discretize
from uwsnake.control.l1_reference import check_reference_system
from uwsnake.control.normal_form import unmatched_filter
from uwsnake.validation import check_real

if TYPE_CHECKING:
    import control

__all__ = ["L1AdaptiveController"]

_LAWS = ("exact", "euler")


class L1AdaptiveController:
    r"""L1 adaptive controller with piecewise-constant adaptation for an LTI reference system.

    The plant, written around the (already stabilised) reference system, is

    .. math:: \dot x = A_m x + b_m u + b_m \sigma_m + b_{um} \sigma_{um}, \quad y = c x

    with ``x`` in R^N and ``u``, ``y`` in R^M. The controller (paper Sec. 3.1;
    Hovakimyan & Cao 2010, Sec. 3.3) consists of the state predictor

    .. math:: \dot{\hat x} = A_m \hat x + b_m (\omega_0 u_a + \hat\sigma_m)
              + b_{um} \hat\sigma_{um}, \quad \hat x(0) = x_0,

    (``u_a`` the input actually applied, ``u`` unless ``update`` is given an actuator model;
    ``omega_0`` the nominal input gain, 1 in the paper),

    the piecewise-constant adaptive law at ``t = i T`` (``law="exact"``)

    .. math:: [\hat\sigma_m; \hat\sigma_{um}](iT) = -[b_m, b_{um}]^{-1} \Phi(T)^{-1}
              e^{A_m T} \tilde x(iT), \quad \Phi(T) = A_m^{-1}(e^{A_m T} - I),
              \quad \tilde x = \hat x - x,

    or the paper's Euler form ``-(1/T) [b_m, b_um]^-1 (I + A_m T) xtilde(iT)``
    (``law="euler"``), and the control law

    .. math:: u(s) = \omega_0^{-1} (K_g r(s) - C_1(s) \hat\sigma_m(s)
              - C_2(s) H_m^{-1}(s) H_{um}(s) \hat\sigma_{um}(s)),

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
    sample_time : float
        Sample time T [s] of the adaptive law and of the held control, finite and > 0.
        This and the following parameters are keyword-only. The 0.1.0 form
        ``L1AdaptiveController(A_m, b_m, c, Ts, C1, C2, b_um, law)`` still works for one
        release with a DeprecationWarning.
    C1 : control.TransferFunction or tuple of (array_like, array_like) or LowPassFilter
        SISO low-pass filter applied to each matched estimate (stable, strictly proper,
        C1(0) = 1).
    C2 : control.TransferFunction or tuple of (array_like, array_like) or LowPassFilter or None
        Per-channel SISO low-pass filter of the unmatched compensation, of a relative degree
        making ``C2 H_m^-1 H_um`` proper; ``None`` switches that compensation off (ablation).
    b_um : array_like, shape (N, N - M), optional
        Unmatched input directions with ``b_m^T b_um = 0`` and ``[b_m, b_um]`` invertible.
        Default: an orthonormal basis of the null space of ``b_m^T``.
    law : {"exact", "euler"}, optional
        Piecewise-constant adaptive law (default ``"exact"``, see docs/open-choices.md).
    input_gain : float, optional
        Nominal input gain ``omega_0`` > 0 of ``x' = A_m x + b_m (omega u + ...)`` (default 1,
        the paper). With ``C1 = C2 = omega_0 k D / (1 + omega_0 k D)`` this is the unknown
        input-gain architecture of :mod:`uwsnake.control.input_gain`.

    Attributes
    ----------
    A_m, b_m, c, b_um : ndarray
        The validated matrices, shapes (N, N), (N, M), (M, N), (N, N - M). Read-only: the
        step matrices are computed from them once, at construction.
    sample_time : float
        Sample time T [s].
    law : str
        ``"exact"`` or ``"euler"``.
    input_gain : float
        Nominal input gain ``omega_0``.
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
        is not square, has no uniform vector relative degree or is not minimum phase, ``b_um``
        is not orthogonal to ``b_m`` or ``[b_m, b_um]`` singular, a filter invalid
        (:class:`~uwsnake.control.filters.LowPassFilter`), C2's relative degree too low,
        ``sample_time`` not finite and > 0, or ``law`` unknown.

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
    >>> C = ([100.0], [1.0, 20.0, 100.0])
    >>> ctrl = L1AdaptiveController(A, [0.0, 1.0], c=[1.0, 0.0], sample_time=0.01, C1=C, C2=C)
    >>> ctrl.reset(np.zeros(2))
    >>> u = ctrl.update(np.zeros(2), np.array([0.1]))
    """

    @legacy_positionals("A_m, b_m, c, Ts, C1, C2, b_um, law", renamed={"Ts": "sample_time"})
    def __init__(
        self,
        A_m: ArrayLike,
        b_m: ArrayLike,
        *,
        c: ArrayLike,
        sample_time: float,
        C1: LowPassFilter | TransferFunctionLike,
        C2: LowPassFilter | TransferFunctionLike | None,
        b_um: ArrayLike | None = None,
        law: str = "exact",
        input_gain: float = 1.0,
    ) -> None:
        ts = check_real("sample_time", sample_time, positive=True, unit="s")
        omega_0 = check_real("input_gain", input_gain, positive=True)
        if law not in _LAWS:
            raise ValueError(f"law={law!r} is not valid; valid: {_LAWS}")
        ref = check_reference_system(A_m, b_m, c=c, b_um=b_um)
        a, b_m, c, b_um, big_b = ref.A_m, ref.b_m, ref.c, ref.b_um, ref.input_directions
        nf, zeros = ref.form, ref.zeros
        n, m = b_m.shape
        c1 = LowPassFilter(C1, name="C1")
        c2 = None if C2 is None else LowPassFilter(C2, name="C2")

        self.A_m, self.b_m, self.c, self.b_um = a, b_m, c, b_um
        self.sample_time, self.law, self.input_gain = ts, law, omega_0
        self.C1, self.C2 = c1, c2
        self.zeros, self.relative_degree = zeros, nf.rho
        # paper Sec. 3.1: K_g = -(c A_m^-1 b_m)^-1
        self.K_g = -np.linalg.inv(c @ np.linalg.solve(a, b_m))

        # predictor step matrices e^{A_m T}, Phi(T) = int_0^T e^{A_m s} ds (Van Loan, one expm)
        a_d, phi = zoh_discretize(a, np.eye(n), sample_time=ts)
        if law == "exact":
            # Hovakimyan & Cao 2010, Sec. 3.3: sigma_hat = -B^-1 Phi(T)^-1 e^{A_m T} xtilde
            gain = np.linalg.solve(big_b, np.linalg.solve(phi, a_d))
        else:
            # paper Sec. 3.1, adaptation law (Euler form): -(1/T) (I + A_m T) xtilde, split by B^-1
            gain = np.linalg.solve(big_b, (np.eye(n) + a * ts) / ts)
        self.adaptation_gain = gain
        a1, b1, c1d, d1 = c1.discretize_zoh(ts, m)
        self._unmatched = (
            None if c2 is None or n <= m else unmatched_filter(a, b_um, form=nf, c2=c2)
        )
        if self._unmatched is not None:
            a2, b2 = zoh_discretize(self._unmatched[0], self._unmatched[1], sample_time=ts)
            c2d, d2 = self._unmatched[2], self._unmatched[3]
        else:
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
        # (3) paper Sec. 3.1 control law over omega_0 (Xargay et al. 2010), filters sampled at
        # kT+ (ZOH-exact, see Notes)
        u = (self.K_g @ s_r - (c1d @ s_q1 + d1 @ sig_m) - (c2d @ s_q2 + d2 @ sig_um)) / omega_0
        q1_next = a1 @ s_q1 + b1 @ sig_m
        q2_next = a2 @ s_q2 + b2 @ sig_um
        # (4) predictor over [kT, (k+1)T] with u and sigma held (ZOH-exact)
        xhat_next = a_d @ s_xhat + phi @ (omega_0 * b_m @ u + big_b @ sigma)
        # the predictor's response to the applied input's departure from u (update(applied=))
        self._applied_gain = omega_0 * phi @ b_m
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
    def reset(self, x0: ArrayLike) -> None:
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

    def update(
        self,
        x: ArrayLike,
        r: ArrayLike,
        *,
        applied: Callable[[NDArray[np.float64]], ArrayLike] | None = None,
    ) -> NDArray[np.float64]:
        """Run one sample period at ``t = kT`` and return the control to hold until ``(k+1)T``.

        The order of operations:

        1. ``xtilde = xhat(kT) - x``  (prediction error);
        2. ``[sigma_hat_m; sigma_hat_um] = -gain @ xtilde`` (adaptive law, ``law``);
        3. ``u_k = (K_g r - y_C1 - y_C2) / omega_0`` with ``y_C1``, ``y_C2`` the outputs at
           ``kT+`` of ``C1`` (on sigma_hat_m) and ``C2 H_m^-1 H_um`` (on sigma_hat_um): the
           response to earlier held estimates plus the feedthrough of the current one; then the
           filter states advance to ``(k+1)T`` with the current estimates held;
        4. ``xhat((k+1)T) = e^{A_m T} xhat + Phi(T) (b_m (omega_0 u_a + sigma_hat_m)
           + b_um sigma_hat_um)`` with ``u_a = applied(u_k)``, the input the plant receives
           over the period (``u_k`` by default).

        Parameters
        ----------
        x : array_like, shape (N,)
            Measured state at ``t = kT``.
        r : array_like, shape (M,)
            Reference at ``t = kT``.
        applied : callable, optional
            Keyword-only. ``applied(u_k) -> u_a``, shape (M,): the model of the actuators
            between ``u`` and the plant (saturation, rate limit, delay). The predictor is
            driven by ``u_a``, so the estimates do not take the actuators' shortfall for an
            uncertainty (no windup through the adaptive law; the pseudo-control hedging of
            Johnson & Calise 2003 applied to the L1 predictor); the filters see only the
            estimates and stay linear and bounded.

        Returns
        -------
        ndarray, shape (M,)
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
        u = self._u.copy()
        if applied is not None:
            u_a = self._vector("applied(u)", applied(u), self._m)
            self._z_next[: self._n] += self._applied_gain @ (u_a - u)  # step (4) with u_a
        self._z[...] = self._z_next
        return u

    @staticmethod
    def _vector(name: str, value: ArrayLike, size: int) -> NDArray[np.float64]:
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
        import control  # python-control loads only when a system is asked for

        return control.ss(self.A_m, self.b_m, self.c, np.zeros((self._m, self._m)))

    @cached_property
    def H_um(self) -> control.StateSpace | None:
        """Unmatched channel ``H_um(s) = c (sI - A_m)^-1 b_um`` (None if N = M)."""
        if self._n == self._m:
            return None
        import control  # python-control loads only when a system is asked for

        return control.ss(self.A_m, self.b_um, self.c, np.zeros((self._m, self._n - self._m)))

    @cached_property
    def filter_unmatched(self) -> control.StateSpace | None:
        """The realised ``C2(s) H_m^-1(s) H_um(s)``.

        M outputs x (N - M) inputs; its poles are C2's poles (per unmatched channel) and the
        zeros of ``H_m``. None if ``C2`` is None or ``N = M``.
        """
        if self._unmatched is None:
            return None
        import control  # python-control loads only when a system is asked for

        return control.ss(*self._unmatched)

    def as_state_space(self, with_estimates: bool = False) -> control.StateSpace:
        """The whole controller as a discrete-time LTI system (``dt = sample_time``).

        The predictor, the adaptive law and the filters are linear, so one update is
        ``z+ = A z + B [x; r]``, ``u = C z + D [x; r]`` with ``z`` = (predictor state, filter
        states): loop transfer functions, margins and Bode plots with python-control.

        Parameters
        ----------
        with_estimates : bool
            Also output the estimates ``sigma_hat_m`` (M) and ``sigma_hat_um`` (N - M).

        Returns
        -------
        control.StateSpace
            Inputs ``x[0..N-1]``, ``r[0..M-1]``, outputs ``u[0..M-1]`` (then the estimates),
            python-control's vector-signal names; ``dt = sample_time``; from the zero state
            it reproduces :meth:`update` after ``reset(0)``.
        """
        n, m = self._n, self._m
        outputs = [f"u[{i}]" for i in range(m)]
        if with_estimates:
            outputs += [f"sigma_hat_m[{i}]" for i in range(m)]
            outputs += [f"sigma_hat_um[{i}]" for i in range(n - m)]
        import control  # python-control loads only when a system is asked for

        return control.ss(
            *self.state_space_matrices(with_estimates),
            self.sample_time,
            inputs=[f"x[{i}]" for i in range(n)] + [f"r[{i}]" for i in range(m)],
            outputs=outputs,
            name="l1_controller",
        )

    def state_space_matrices(
        self, with_estimates: bool = False
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` of :meth:`as_state_space`, as numpy arrays (no python-control).

        Parameters
        ----------
        with_estimates : bool, optional
            As in :meth:`as_state_space`; default False.

        Returns
        -------
        tuple of numpy.ndarray
            ``(A, B, C, D)``: ``z+ = A z + B [x; r]``, ``[u (; estimates)] = C z + D [x; r]``.
        """
        n, m = self._n, self._m
        nz = self._work.size - n - m
        big = self._big
        on_z = big[:, :nz].copy()
        on_z[:, :n] += big[:, nz : nz + n]  # xtilde = xhat - x, xhat = z[:n]
        on_inputs = np.hstack([-big[:, nz : nz + n], big[:, nz + n :]])
        rows = np.r_[0:m, m + nz : m + nz + n] if with_estimates else np.r_[0:m]
        return on_z[m : m + nz], on_inputs[m : m + nz], on_z[rows], on_inputs[rows]

    def __repr__(self) -> str:
        return (
            f"L1AdaptiveController(N={self._n}, M={self._m}, sample_time={self.sample_time!r}, "
            f"law={self.law!r}, relative_degree={self.relative_degree}, C1={self.C1!r}, "
            f"C2={self.C2!r})"
        )
