"""Standard (Lyapunov-based) MIMO model reference adaptive control of the snake's joints.

The "normal MRAC" the paper compares the L1 controller with (Sec. 1, ref. [17] Narendra &
Valavani 1979; Sec. 4.2: "Normal MRAC integral controller obviously loses its phase margin
and even causes high-frequency oscillation in the presence of fast adaptation"), built on
the same reference model ``A_m`` as the L1 controller so that the two differ only in the
adaptation.

References
----------
.. [1] The paper, Sec. 1, 3.1 (``A_m = A_p - b K``, ``K_g``) and 4.2.
.. [2] K. S. Narendra and L. S. Valavani, "Direct and indirect model reference adaptive
   control", Automatica 15, 1979, 653-664 (the paper's ref. [17]).
.. [3] P. A. Ioannou and J. Sun, *Robust Adaptive Control*, Prentice Hall, 1996, Ch. 6
   (MRAC, Lyapunov design) and Ch. 8 (robust adaptive laws: fixed sigma-modification).
.. [4] E. Lavretsky and K. A. Wise, *Robust and Adaptive Control*, Springer, 2013, Ch. 9
   (MIMO state-feedback MRAC with matched uncertainty ``B Lambda (u + Theta^T Phi(x))``).
.. [5] E. Lavretsky and N. Hovakimyan, "Stable adaptation in the presence of input
   constraints", Systems & Control Letters 56, 2007, 722-729 (the reference model driven by
   the control deficit, so that the adaptive laws do not see the saturation); E. N. Johnson
   and A. J. Calise, J. Guidance, Control, and Dynamics 26, 2003, 906-913 (pseudo-control
   hedging).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import scipy.linalg

from uwsnake.control.actuator_model import ActuatorModel, limit_command
from uwsnake.control.base import Controller
from uwsnake.control.filters import zoh_discretize
from uwsnake.control.joint_design import (
    DEFAULT_BANDWIDTH,
    DEFAULT_DAMPING,
    check_design_model,
    decoupled_gain,
)
from uwsnake.models.chain import joint_state_matrix
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.references.gaits import Reference
from uwsnake.validation import check_real

__all__ = [
    "DEFAULT_LEAKAGE",
    "DEFAULT_MRAC_RATES",
    "MRAC_REFERENCE_MODES",
    "ModelReferenceAdaptiveController",
]

#: Default adaptation rates ``(gamma_x, gamma_r, gamma_theta)`` of K_x, K_r and Theta
#: (``Gamma = gamma I``), see :class:`ModelReferenceAdaptiveController` for their choice.
DEFAULT_MRAC_RATES = (100.0, 100.0, 100.0)
#: Default sigma-modification (leakage towards the nominal gains) rate [1/s].
DEFAULT_LEAKAGE = 0.02
#: The reference r fed to the reference model: ``"inverse"`` inverts it so that
#: ``x_m -> [phi_ref; dphi_ref]`` (as the computed-torque and sliding-mode baselines track the
#: gait itself); ``"gait"`` feeds the gait, the L1 controller's (paper's) choice, so x_m lags.
MRAC_REFERENCE_MODES = ("inverse", "gait")


class ModelReferenceAdaptiveController(Controller):
    """Direct MIMO MRAC on the L1's reference model, with quadratic-drag and bias regressor.

    Plant (design model, paper eq. (1) in Sec. 3.1 form, with matched uncertainty)::

        x' = A_p x + b Lambda (u + Theta^T Phi(x)),    x = [phi; dphi],

    ``Lambda`` unknown positive diagonal. Reference model, integrated exactly (ZOH, ``r``
    held over each period) from the measured initial state::

        x_m' = A_m x_m + b K_g r,    A_m = A_p - b K,  K_g = -(c A_m^{-1} b)^{-1}.

    Control law and adaptive laws, ``e = x - x_m`` and ``A_m^T P + P A_m = -Q``::

        u = K_x^T x + K_r^T r - Theta^T Phi(x)
        K_x'   = -Gamma_x x e^T P b - sigma (K_x - K_x0)
        K_r'   = -Gamma_r r e^T P b - sigma (K_r - K_r0)
        Theta' =  Gamma_theta Phi(x) e^T P b - sigma Theta

    started at the nominal ``K_x0 = -K^T`` (the L1's state feedback), ``K_r0 = K_g^T``,
    ``Theta = 0``; with them and no uncertainty the continuous loop is the reference model
    (the sampled one follows it to first order in T).

    Parameters
    ----------
    model : SimplifiedModel
        The NOMINAL design model (``A_p``, ``b``, ``J1``).
    sample_time : float
        Period T [s] (> 0) of the held torque and of the discretised laws.
    bandwidth, damping : float, optional
        ``w`` [rad/s] and ``zeta`` [-] of the reference model ``A_m`` of
        :func:`~uwsnake.control.joint_design.decoupled_gain` (the L1's); defaults 3 pi, 0.9.
    state_rate, reference_rate, regressor_rate : float, optional
        ``gamma_x``, ``gamma_r``, ``gamma_theta`` >= 0 (``Gamma = gamma I``) in the SI units
        of the law above; default :data:`DEFAULT_MRAC_RATES`. 0 freezes that gain.
    q_scale : float, optional
        ``q`` > 0 of ``Q = q blkdiag(w^2 J1^2, J1^2)`` [-]; default 1.
    leakage : float, optional
        Leakage sigma >= 0 [1/s] of the sigma-modification; default :data:`DEFAULT_LEAKAGE`.
    reference_mode : {"inverse", "gait"}, optional
        See :data:`MRAC_REFERENCE_MODES`; default ``"inverse"``.
    actuators : ActuatorModel, optional
        Keyword-only. The actuators as the controller knows them. A torque outside the box
        they follow this sample is replaced by the one inside it with the closest joint
        accelerations (:func:`~uwsnake.control.actuator_model.allocate`, metric ``J1^-1``),
        and the reference model is driven by the deficit, ``x_m' = A_m x_m + b (K_g r +
        u_delivered - u)`` ([5]): the error ``e`` and so the adaptive laws do not see the
        actuators' shortfall (no windup of the gains).

    Raises
    ------
    ValueError
        If ``model`` is not a :class:`SimplifiedModel`, a rate or ``leakage`` is negative or
        not finite, ``sample_time``, ``bandwidth``, ``damping`` or ``q_scale`` is not finite
        and > 0, or ``reference_mode`` is unknown (the message names the parameter).

    Notes
    -----
    *Regressor.* ``Phi(x) = [1; dphi_1 |dphi_1|; ...; dphi_{n-1} |dphi_{n-1}|]`` (n entries):
    a bias per joint (constant matched disturbance, e.g. Case 2's 3.7 rad/s^2) and a
    joint-space stand-in for the quadratic drag the simplified model leaves out
    (``lambda3 |dtheta| dtheta`` on the link rates and the nonlinear normal drag, coupled
    through ``J1^{-1}``), so ``Theta`` is n x (n - 1), all entries adapted.

    *Weighting.* ``Q = q blkdiag(w^2 J1^2, J1^2)`` makes ``P = P_s (x) J1^2`` with the scalar
    Lyapunov solution ``P_s`` of one joint (``A_m = A_s (x) I``), so
    ``b^T P e = J1 s_bar`` with ``s_bar = (q/2) (e_phi + e_dphi / (zeta w))`` per joint: the
    torque correction the laws produce acts through ``J1^{-1} J1 = I`` on the joint
    accelerations, uniformly for all modes of ``J1`` (whose eigenvalues span 5e-4..0.27
    kg m^2 on the paper's robot). With a weight that leaves ``J1^{-1}`` in the loop (e.g.
    ``Q = q blkdiag(w^2 J1, J1)``, ``b^T P e = s_bar``), the lightest mode of ``J1`` sets the
    stability limit of the rates and the heavy modes adapt hundreds of times slower.
    ``P`` is symmetric positive definite, so the Lyapunov proof (Lavretsky & Wise, Ch. 9)
    holds as is: ``sigma = 0`` gives ``V' = -e^T Q e`` for
    ``V = e^T P e + tr(dK_x^T Gamma_x^{-1} dK_x Lambda) + ...``. The rates are SI values of
    the laws above (e.g. ``gamma_theta`` [1/s^3]: the bias, divided by ``J1``, is
    ``gamma_theta`` times the integral of ``s_bar``); ``q`` only scales them.

    *Discretisation.* The laws are integrated by forward Euler at T: at sample k the gains
    are advanced with ``x_k``, ``r_k`` and ``e_k``, the torque uses the new gains, and
    ``x_m`` is advanced exactly to ``t_{k+1}``. ``P`` is computed with
    :func:`scipy.linalg.solve_continuous_lyapunov`.

    *Defaults* (full model, paper robot, paper gait A = pi/10, omega = pi, T = 0.01 s, 20 s
    runs, first 2 s left out). With all three rates ``gamma``, RMS gait-tracking error in
    Cases 3 / 2 / 1 and the torque's total variation in Case 1 [N m]:

    ======  ======  ======  ======  ========
    gamma   Case 3  Case 2  Case 1  TV (C1)
    ======  ======  ======  ======  ========
    0       0.0151  0.0442  0.116   290
    10      0.0055  0.0268  0.068   285
    100     0.0048  0.0073  0.061   317
    1e3     0.0037  0.0044  0.060   871
    1e4     0.0036  0.0036  0.060   5400
    ======  ======  ======  ======  ========

    (``gamma = 0`` is the computed-torque baseline.) Above ``gamma = 100`` the tracking gains
    little (the floor 0.0035 rad is the lag of the ZOH reference model, ``A omega T / 2``;
    Case 1's 0.06 rad is its unmatched noise, ``n1 / (zeta w)`` with mean ``n1 = 0.5``
    rad/s, which no matched law removes), while the torque turns noisy: fast adaptation
    feeds Case 1's white noise straight into the torque (total variation x2.7 at 1e3, x17 at
    1e4) and, beyond ``gamma`` about 4e4, the Euler-discretised adaptive loop is unstable
    and the run diverges -- the paper's remark of Sec. 4.2. Default ``gamma = 100``
    (``DEFAULT_MRAC_RATES``) for all three laws. The sigma-modification ``sigma = 0.02`` 1/s
    (time constant 50 s) bounds the gains under persistent excitation at a small cost
    (Case 2: 0.0071 rad with ``sigma = 0``, 0.0073 with 0.02, 0.0096 with 0.1, 0.022 with
    1). ``reference_mode="gait"`` (the L1's) gives 0.13 rad, the lag of ``x_m``.

    Measurements: ``phi = D theta``, ``dphi = D dtheta`` from the measured full state.
    Logged signals: ``model_error`` (``e = x - x_m``, 2n - 2), ``x_m`` (2n - 2),
    ``e_Pb`` (``b^T P e``, n - 1), ``bias`` (the first row of ``Theta``, n - 1) and
    ``gain_norms`` (Frobenius norms of ``K_x - K_x0``, ``K_r - K_r0``, ``Theta``).
    """

    def __init__(
        self,
        model: SimplifiedModel,
        sample_time: float,
        *,
        bandwidth: float = DEFAULT_BANDWIDTH,
        damping: float = DEFAULT_DAMPING,
        state_rate: float = DEFAULT_MRAC_RATES[0],
        reference_rate: float = DEFAULT_MRAC_RATES[1],
        regressor_rate: float = DEFAULT_MRAC_RATES[2],
        q_scale: float = 1.0,
        leakage: float = DEFAULT_LEAKAGE,
        reference_mode: str = "inverse",
        actuators: ActuatorModel | None = None,
    ) -> None:
        self.model = check_design_model(model)
        self.actuators = actuators
        self._j1_inv = np.linalg.inv(model.J1)
        self.sample_time = check_real("sample_time", sample_time, positive=True, unit="s")
        w = check_real("bandwidth", bandwidth, positive=True, unit="rad/s")
        zeta = check_real("damping", damping, positive=True)
        self.state_rate = check_real("state_rate", state_rate, minimum=0.0, unit="SI")
        self.reference_rate = check_real("reference_rate", reference_rate, minimum=0.0, unit="SI")
        self.regressor_rate = check_real("regressor_rate", regressor_rate, minimum=0.0, unit="SI")
        self.q_scale = check_real("q_scale", q_scale, positive=True)
        self.leakage = check_real("leakage", leakage, minimum=0.0, unit="1/s")
        if reference_mode not in MRAC_REFERENCE_MODES:
            raise ValueError(
                f"reference_mode={reference_mode!r} is not valid; valid: "
                f"{list(MRAC_REFERENCE_MODES)}"
            )
        self.reference_mode = reference_mode
        self.feedback = decoupled_gain(model, w, damping=zeta)
        k = model.n - 1
        self._k = k
        a_m, b = np.array(self.feedback.A_m), np.array(model.b)
        self.K_g = self.feedback.reference_gain()  # Sec. 3.1: K_g = -(c A_m^{-1} b)^{-1}
        j1_sq = np.array(model.J1) @ np.array(model.J1)
        # Q = q blkdiag(w^2 J1^2, J1^2) (class Notes): P = P_s (x) J1^2, b^T P e = J1 s_bar
        q = self.q_scale * scipy.linalg.block_diag(w**2 * j1_sq, j1_sq)
        # Ioannou & Sun Ch. 6: P = P^T > 0 solving A_m^T P + P A_m = -Q
        self.P = _lyapunov_solution(a_m, q, bandwidth=w, damping=zeta)
        self.P = 0.5 * (self.P + self.P.T)
        self._pb = self.P @ b  # (2k, k): e^T P b = (P b)^T e
        self.K_x0 = -np.array(self.feedback.K).T  # nominal K_x = -K^T: u = -K x
        self.K_r0 = self.K_g.T.copy()  # nominal K_r = K_g^T: u = K_g r
        self._a_d, self._b_d = zoh_discretize(a_m, b @ self.K_g, sample_time=self.sample_time)
        # the deficit u_delivered - u enters x_m through b ([5]), held over the period
        self._hedge = zoh_discretize(a_m, b, sample_time=self.sample_time)[1]
        self._a21, self._a22 = -a_m[k:, :k], -a_m[k:, k:]
        # reference-model inversion: ddphi + A22 dphi + A21 phi = B2 K_g r (A_m = [[0, I], ...])
        self._inverse = np.linalg.inv(np.array(model.b)[k:] @ self.K_g)
        self._measure = joint_state_matrix(model.n)
        self.reset(0.0, np.zeros(2 * model.n + 4), None)

    def joint_state(self, x: np.ndarray) -> np.ndarray:
        """Measured joint state ``[phi; dphi]`` from a full state, shape (2n - 2,).

        Parameters
        ----------
        x : numpy.ndarray
            A measured full state, shape (2n + 4,).

        Returns
        -------
        numpy.ndarray
            ``[phi; dphi]`` [rad, rad/s], shape (2n - 2,).
        """
        return self._measure @ x

    def regressor(self, z: np.ndarray) -> np.ndarray:
        """Return ``Phi(x) = [1; dphi |dphi|]`` for a joint state ``z``, shape (n,).

        Parameters
        ----------
        z : numpy.ndarray
            The joint state ``[phi; dphi]``, shape (2n - 2,).

        Returns
        -------
        numpy.ndarray
            The regressor, shape (n,).
        """
        dphi = z[self._k :]
        return np.concatenate([[1.0], dphi * np.abs(dphi)])

    def model_reference(self, reference: Reference) -> np.ndarray:
        """The reference ``r`` fed to the reference model (see ``reference_mode``).

        Parameters
        ----------
        reference : Reference
            The joint reference at the sample.

        Returns
        -------
        numpy.ndarray
            ``r`` [rad], shape (n - 1,).
        """
        if self.reference_mode == "gait":
            return np.asarray(reference.joint_angles, dtype=float)
        return self._inverse @ (
            reference.joint_accelerations
            + self._a22 @ reference.joint_rates
            + self._a21 @ reference.joint_angles
        )

    def reset(self, t0: float, x0: np.ndarray, reference: Reference | None) -> None:
        """Nominal gains, ``Theta = 0``, and the reference model at the measured state."""
        self.K_x = self.K_x0.copy()
        self.K_r = self.K_r0.copy()
        self.Theta = np.zeros((self._k + 1, self._k))
        self.x_m = self._measure @ np.asarray(x0, dtype=float)
        self._signals: dict[str, np.ndarray] = {}
        if self.actuators is not None:
            self.actuators.reset()

    def update(self, t: float, x: np.ndarray, reference: Reference) -> np.ndarray:
        """Advance the adaptive laws and return the MRAC torque [N m]."""
        z = self._measure @ x
        r = self.model_reference(reference)
        phi_reg = self.regressor(z)
        e = z - self.x_m
        w = self._pb.T @ e  # (e^T P b)^T, (k,)
        step, leak = self.sample_time, self.leakage
        # Lavretsky & Wise Ch. 9, forward Euler at T, with sigma-mod (Ioannou & Sun Ch. 8):
        # K_x' = -Gamma_x x e^T P b - sigma (K_x - K_x0)
        self.K_x += step * (-self.state_rate * np.outer(z, w) - leak * (self.K_x - self.K_x0))
        # K_r' = -Gamma_r r e^T P b - sigma (K_r - K_r0)
        self.K_r += step * (-self.reference_rate * np.outer(r, w) - leak * (self.K_r - self.K_r0))
        # Theta' = Gamma_theta Phi(x) e^T P b - sigma Theta
        self.Theta += step * (self.regressor_rate * np.outer(phi_reg, w) - leak * self.Theta)
        # Lavretsky & Wise Ch. 9: u = K_x^T x + K_r^T r - Theta^T Phi(x)
        u = self.K_x.T @ z + self.K_r.T @ r - self.Theta.T @ phi_reg
        self._signals = {
            "model_error": e,
            "x_m": self.x_m.copy(),
            "e_Pb": w,
            "bias": self.Theta[0].copy(),
            "gain_norms": np.array(
                [
                    np.linalg.norm(self.K_x - self.K_x0),
                    np.linalg.norm(self.K_r - self.K_r0),
                    np.linalg.norm(self.Theta),
                ]
            ),
        }
        # reference model x_m' = A_m x_m + b K_g r, exact for r held over [t, t + T)
        self.x_m = self._a_d @ self.x_m + self._b_d @ r
        if self.actuators is not None:
            sent, delivered = limit_command(self.actuators, u, weight=self._j1_inv)
            self.x_m += self._hedge @ (delivered - u)  # [5]: x_m sees the deficit
            u = sent
        return u

    def signals(self) -> dict[str, np.ndarray]:
        """Model-following error, reference-model state, filtered error and gains."""
        return self._signals


#: Largest condition number of the Lyapunov operator ``P -> A_m^T P + P A_m`` accepted.
MAX_LYAPUNOV_CONDITION = 1e12


def _lyapunov_solution(a_m: np.ndarray, q: np.ndarray, *, bandwidth: float, damping: float):
    """``P`` solving ``A_m^T P + P A_m = -Q``; refused when the equation is numerically singular.

    The operator ``P -> A_m^T P + P A_m`` has the eigenvalues ``lambda_i + lambda_j`` of
    A_m's eigenvalues (Horn & Johnson, *Topics in Matrix Analysis*, Thm. 4.4.5); against the
    size of A_m, sums this close to zero (poles near the imaginary axis, or a bandwidth so low
    that they sit at the origin) give a ``P`` (and adaptive laws) dominated by rounding.
    LAPACK's solver (``trsyl``) perturbs such an equation and scipy warns; both are refused.
    """
    poles = np.linalg.eigvals(a_m)
    sums = np.abs(poles[:, None] + poles[None, :])
    scale = max(float(sums.max()), float(np.linalg.norm(a_m, 2)))
    condition = scale / float(sums.min()) if sums.min() > 0.0 else math.inf
    solution = None
    if condition <= MAX_LYAPUNOV_CONDITION:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)  # trsyl perturbed the equation
            try:
                solution = scipy.linalg.solve_continuous_lyapunov(a_m.T, -q)
            except RuntimeWarning:
                pass
    if solution is not None:
        return solution
    slow = float(np.abs(poles).min()) < 1e-6 * scale  # poles at the origin: the bandwidth
    first, second = (
        (f"bandwidth={bandwidth:g} rad/s", f"damping={damping:g}")
        if slow
        else (f"damping={damping:g}", f"bandwidth={bandwidth:g} rad/s")
    )
    raise ValueError(
        f"{first} (with {second}) puts the reference model's poles "
        f"{float(np.abs(poles.real).min()):.3g} 1/s from the imaginary axis: "
        f"A_m^T P + P A_m = -Q is numerically singular (condition {condition:.1e}); "
        f"raise {first.partition('=')[0]}"
    )
