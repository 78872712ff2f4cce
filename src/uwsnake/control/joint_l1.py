"""The snake's joint controller: state feedback plus L1 adaptive control (paper Sec. 3.1).

``u_bar = -K x + u`` with ``x = [phi; dphi]`` measured from the full state and ``u`` from a
generic :class:`~uwsnake.control.l1.L1AdaptiveController` designed on
``A_m = A_p - b K`` of the simplified model (paper eq. (4)).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from uwsnake.control.actuator_model import ActuatorModel, limit_command
from uwsnake.control.base import Controller, LinearForm, linear_form_system
from uwsnake.control.input_gain import InputGainDesign
from uwsnake.control.joint_design import JointStateFeedback, check_design_model, decoupled_gain
from uwsnake.control.l1 import L1AdaptiveController
from uwsnake.models.chain import joint_state_matrix
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.references.gaits import Reference

if TYPE_CHECKING:
    import control

    from uwsnake.control.filters import LowPassFilter, TransferFunctionLike

__all__ = [
    "GAIT_TRACKING_GAIN",
    "PAPER_FILTER",
    "REFERENCE_MODES",
    "JointL1Controller",
    "low_pass_from_poles",
]

#: The paper's low-pass filter C(s) = 75 / ((s + 5)(s + 15)) (Sec. 4), as (num, den).
PAPER_FILTER = ((75.0,), (1.0, 20.0, 75.0))

#: Default K [rad/s] of the unknown input-gain architecture with D = 1/s for gait tracking:
#: C(s) = omega K / (s + omega K) (docs/controllers.md explains the choice).
GAIT_TRACKING_GAIN = 150.0

#: How the gait becomes the L1 reference r: ``"gait"`` feeds the gait itself (the paper's
#: choice, so y_id = H_m K_g phi_ref lags); ``"inverse"`` inverts the reference model so that
#: y_id = phi_ref exactly (docs/open-choices.md); ``"inverse_hold"`` inverts it at the middle
#: of the hold period, ``t + T/2``, so that the held torque does not lag the gait by T/2.
REFERENCE_MODES = ("gait", "inverse", "inverse_hold")


def low_pass_from_poles(poles: ArrayLike) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Return ``C(s) = prod(-p_i) / prod(s - p_i)`` (unit DC gain) as ``(num, den)``.

    Parameters
    ----------
    poles : sequence of float
        Real poles [rad/s], each < 0.

    Returns
    -------
    tuple
        Numerator and denominator coefficients, highest power first.
    """
    values = np.asarray(poles, dtype=float)
    if values.ndim != 1 or values.size == 0 or not np.all(values < 0):  # NaN fails too
        raise ValueError(
            f"poles={poles!r} is out of range; valid: a non-empty list of finite reals < 0 [rad/s]"
        )
    den = np.poly(values)
    return (float(den[-1]),), tuple(float(v) for v in den)


class JointL1Controller(Controller):
    """L1 adaptive joint-angle tracking for the snake (paper Sec. 3.1, eqs. (4) and (11)).

    Parameters
    ----------
    model : SimplifiedModel
        The design model (paper eqs. (1)-(2)).
    sample_time : float
        Period T [s] of the adaptation law and of the held torque.
    feedback : JointStateFeedback, optional
        The state feedback ``K`` and ``A_m``; default
        :func:`~uwsnake.control.joint_design.decoupled_gain` of ``model``.
    C1, C2 : filter or None
        Low-pass filters of the matched and unmatched compensation (see
        :class:`~uwsnake.control.l1.L1AdaptiveController`); default :data:`PAPER_FILTER`.
        ``C2=None`` switches the unmatched compensation off.
    law : {"exact", "euler"}
        Piecewise-constant adaptation law.
    reference_mode : {"gait", "inverse", "inverse_hold"}
        See :data:`REFERENCE_MODES`.
    b_um : ndarray, shape (2n - 2, n - 1), optional
        Unmatched directions (default: orthonormal basis of the null space of ``b^T``).
    input_gain : InputGainDesign, optional
        Keyword-only. The unknown input-gain architecture (``u = -K D(s) eta_hat``,
        :mod:`uwsnake.control.input_gain`): ``C1 = C2`` = its nominal filter (``C2=None``
        still switches the unmatched part off) and the predictor's gain ``omega_0``; ``C1``
        must then be left at its default.
    actuators : ActuatorModel, optional
        Keyword-only. The actuators as the controller knows them (limit, rate limit, delay).
        A torque outside the box they can follow this sample is replaced by the one inside
        it with the closest joint accelerations (:func:`~uwsnake.control.actuator_model.
        allocate`, metric ``J1^-1``), and the predictor is driven by the torque they then
        deliver, ``u_a = delivered + K x``
        (:meth:`~uwsnake.control.l1.L1AdaptiveController.update`); the controller is then
        nonlinear (:meth:`linear_form` is None) unless the model passes everything through.

    Notes
    -----
    Measurements: ``phi = D theta`` and ``dphi = D dtheta`` from the measured full state, the
    joint encoders' view. Logged signals: ``sigma_hat_m``, ``sigma_hat_um`` (the estimates
    used over the period), ``r`` (the reference fed to ``K_g``) and ``u_l1`` (the L1 part
    ``u`` of the torque ``u_bar = -K x + u``); with an actuator model also ``u_applied``,
    the torque it predicts the joints receive.

    Examples
    --------
    >>> from uwsnake import SimplifiedModel, SnakeParams
    >>> from uwsnake.control import JointL1Controller
    >>> design = SimplifiedModel(SnakeParams.paper(), v_ref=0.2)
    >>> l1 = JointL1Controller(design, sample_time=0.01)  # the paper's C1 = C2 = 75/((s+5)(s+15))
    >>> l1.l1.C1.as_transfer_function().poles().real.round(6).tolist()
    [-15.0, -5.0]
    """

    system_name = "joint_l1"

    def __init__(
        self,
        model: SimplifiedModel,
        sample_time: float,
        *,
        feedback: JointStateFeedback | None = None,
        C1: LowPassFilter | TransferFunctionLike = PAPER_FILTER,
        C2: LowPassFilter | TransferFunctionLike | None = PAPER_FILTER,
        law: str = "exact",
        reference_mode: str = "gait",
        b_um: np.ndarray | None = None,
        input_gain: InputGainDesign | None = None,
        actuators: ActuatorModel | None = None,
    ) -> None:
        self.model = check_design_model(model)
        if reference_mode not in REFERENCE_MODES:
            raise ValueError(
                f"reference_mode={reference_mode!r} is not valid; valid: {REFERENCE_MODES}"
            )
        self.input_gain = input_gain
        omega_0 = 1.0
        if input_gain is not None:
            if C1 is not PAPER_FILTER:
                raise ValueError(
                    f"C1={C1!r} and input_gain={input_gain!r} both set the filter; valid: one"
                )
            C1 = input_gain.filter()  # C_0 = omega_0 K D (1 + omega_0 K D)^-1
            C2 = None if C2 is None else C1
            omega_0 = input_gain.nominal
        if actuators is not None and actuators.n_joints != model.n - 1:
            raise ValueError(
                f"actuators has {actuators.n_joints} joints; valid: the model's n - 1 = "
                f"{model.n - 1}"
            )
        self.actuators = actuators
        self.feedback = decoupled_gain(model) if feedback is None else feedback
        self.l1 = L1AdaptiveController(
            self.feedback.A_m,
            self.feedback.b_m,
            c=self.feedback.c,
            sample_time=sample_time,
            C1=C1,
            C2=C2,
            b_um=b_um,
            law=law,
            input_gain=omega_0,
        )
        self.sample_time = self.l1.sample_time
        self.reference_mode = reference_mode
        n = model.n
        # measured joint state x = [phi; dphi] = S x_full (joint encoders)
        self._measure = joint_state_matrix(n)
        k = n - 1
        a_m = self.feedback.A_m
        # A_m = [[0, I], [-A21, -A22]], b_m = [0; B2] for any K (Sec. 3.1 structure)
        self._a21, self._a22 = -a_m[k:, :k], -a_m[k:, k:]
        # reference-model inversion: H_m K_g r = phi_ref  <=>
        # r = K_g^-1 B2^-1 (ddphi_ref + A22 dphi_ref + A21 phi_ref)
        self._inverse = np.linalg.solve(self.l1.K_g, np.linalg.inv(self.feedback.b_m[k:]))
        # a torque tau added to u is the reference shift omega_0 K_g^-1 tau (u = K_g r / omega_0)
        self._kg_inverse = omega_0 * np.linalg.inv(self.l1.K_g)
        self._j1_inv = np.linalg.inv(model.J1)  # eq. (1): ddphi = ... + J1^-1 u
        self._signals: dict[str, np.ndarray] = {}

    @property
    def nonlinear(self) -> bool:
        """True when the actuator model limits or delays the torque (no linear form)."""
        return self.actuators is not None and not self.actuators.passes_through

    @property
    def K(self) -> np.ndarray:
        """State-feedback gain ``K``, shape (n - 1, 2n - 2)."""
        return self.feedback.K

    def as_state_space(self, *, name: str | None = None) -> control.StateSpace:
        """The joint controller ``u_bar = -K x + u_L1`` as a discrete LTI system (its linear form).

        Parameters
        ----------
        name : str, optional
            Keyword-only. The system's name (default ``"joint_l1"``).

        Returns
        -------
        control.StateSpace
            ``dt = sample_time``; inputs ``phi[i]``, ``dphi[i]`` (the measured joint state),
            then the reference: ``phi_ref[i]`` for ``reference_mode="gait"`` (``r =
            phi_ref``), ``phi_ref[i]``, ``dphi_ref[i]``, ``ddphi_ref[i]`` for ``"inverse"``
            and ``"inverse_hold"`` (``r`` of :meth:`l1_reference` folded in); outputs
            ``u[i]``, the total joint torque. Around the design model the static gain from
            ``phi_ref`` to ``phi`` is the identity in every mode (``K_g`` in ``"gait"``;
            ``K_g^-1 B2^-1 A21 = I`` otherwise).

        Raises
        ------
        ValueError
            If the actuator model makes the controller nonlinear.
        """
        name = name or self.system_name
        form = self.linear_form()
        if form is None:  # self.nonlinear
            raise ValueError(
                f"actuators={self.actuators!r} limit or delay the torque: the controller is not "
                "linear time-invariant and has no state-space form; valid: actuators=None"
            )
        if self.reference_mode == "gait":
            return linear_form_system(
                form, self.sample_time, reference_signals=("phi_ref",), name=name
            )
        k = self.model.n - 1
        h = self._hold_lead
        # r = K_g^-1 B2^-1 (A21 phi_ref + A22 dphi_ref + ddphi_ref) at t + h, as l1_reference
        taylor = [self._a21, h * self._a21 + self._a22, h * h / 2 * self._a21 + h * self._a22]
        taylor[2] = taylor[2] + np.eye(k)
        reference_map = self._inverse @ np.hstack(taylor)
        return linear_form_system(
            form,
            self.sample_time,
            reference_signals=("phi_ref", "dphi_ref", "ddphi_ref"),
            reference_map=reference_map,
            name=name,
        )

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

    def l1_reference(self, reference: Reference) -> np.ndarray:
        """The reference ``r`` fed to ``K_g`` (see ``reference_mode``), (n - 1,) or (N, n - 1).

        Parameters
        ----------
        reference : Reference
            The joint reference (one sample, or N samples stacked).

        Returns
        -------
        numpy.ndarray
            ``r`` [rad], shape (n - 1,) or (N, n - 1) as ``reference``.
        """
        if self.reference_mode == "gait":
            return reference.joint_angles
        angles, rates = reference.joint_angles, reference.joint_rates
        accelerations = reference.joint_accelerations
        h = self._hold_lead
        if h:  # Taylor expansion of the gait to t + h
            angles = angles + h * rates + (h * h / 2) * accelerations
            rates = rates + h * accelerations
        return (accelerations + rates @ self._a22.T + angles @ self._a21.T) @ self._inverse.T

    @property
    def _hold_lead(self) -> float:
        """How far ahead [s] the reference is inverted: T/2 for ``"inverse_hold"``, else 0.

        A torque held over ``[kT, (k+1)T)`` acts on average at the middle of the period: the
        zero-order hold is, to first order, a delay of T/2 (Astrom & Wittenmark,
        *Computer-Controlled Systems*, 3rd ed., 1997, Ch. 8).
        """
        return self.sample_time / 2 if self.reference_mode == "inverse_hold" else 0.0

    def linear_form(self) -> LinearForm | None:
        """The controller as ``[phi; dphi; r] -> u_bar`` and its signals (rule 6; exact).

        None when the actuator model limits or delays the torque (:attr:`nonlinear`).
        """
        if self.nonlinear:
            return None
        a, b, c, d = self.l1.state_space_matrices(with_estimates=True)
        k = self.model.n - 1  # rows of c, d: u_L1 (k), sigma_hat_m (k), sigma_hat_um (k)
        torque_d = d[:k].copy()
        torque_d[:, : 2 * k] -= self.feedback.K  # u_bar = -K x + u_L1
        select_r = np.hstack([np.zeros((k, 2 * k)), np.eye(k)])
        return LinearForm(
            a,
            b,
            np.vstack([c[:k], c[k:], np.zeros((k, c.shape[1])), c[:k]]),
            np.vstack([torque_d, d[k:], select_r, d[:k]]),
            self.l1_reference,
            {
                "sigma_hat_m": slice(0, k),
                "sigma_hat_um": slice(k, 2 * k),
                "r": slice(2 * k, 3 * k),
                "u_l1": slice(3 * k, 4 * k),
            },
            # reset: predictor at the measured joint state, filters at rest (Sec. 3.1)
            lambda y0: np.concatenate([y0, np.zeros(a.shape[0] - y0.size)]),
        )

    def reset(self, t0: float, x0: np.ndarray, reference: Reference) -> None:
        """Start the predictor at the measured joint state (paper Sec. 3.1, xhat(0) = x0)."""
        self.l1.reset(self.joint_state(x0))
        if self.actuators is not None:
            self.actuators.reset()
        self._signals = {}

    def update(
        self,
        t: float,
        x: np.ndarray,
        reference: Reference,
        *,
        feedforward: np.ndarray | None = None,
    ) -> np.ndarray:
        """Return ``u_bar = -K x + u_L1`` [N m] (paper Sec. 3.1).

        Parameters
        ----------
        t : float
            Sample time [s].
        x : ndarray, shape (2n + 4,)
            Measured full state.
        reference : Reference
            Joint reference.
        feedforward : ndarray, shape (n - 1,), optional
            Keyword-only. An extra torque added to the L1 input ``u`` and seen by the state
            predictor, as ``J1 M_v1 beta nu`` in paper eq. (11); realised exactly as the
            reference shift ``r + K_g^-1 feedforward`` (``u = K_g r - ...`` is linear in ``r``).

        Returns
        -------
        numpy.ndarray
            The torque command ``u_bar`` [N m], shape (n - 1,).
        """
        z = self._measure @ x
        r = self.l1_reference(reference)
        if feedforward is not None:
            r = r + self._kg_inverse @ feedforward
        if not self.nonlinear:
            u = self.l1.update(z, r)
            sigma_m, sigma_um = self.l1.sigma_hat
            self._signals = {"sigma_hat_m": sigma_m, "sigma_hat_um": sigma_um, "r": r, "u_l1": u}
            return u - self.feedback.K @ z
        feedback = self.feedback.K @ z
        command, delivered = [], []
        actuators = self.actuators
        assert actuators is not None  # self.nonlinear

        def applied(u_l1: np.ndarray) -> np.ndarray:
            # u_bar = u - K x, moved into the actuators' box (closest joint accelerations,
            # J1^-1 of eq. (1)); u_a = (what the actuators deliver) + K x
            sent, received = limit_command(actuators, u_l1 - feedback, weight=self._j1_inv)
            command.append(sent)
            delivered.append(received)
            return received + feedback

        u = self.l1.update(z, r, applied=applied)
        sigma_m, sigma_um = self.l1.sigma_hat
        self._signals = {
            "sigma_hat_m": sigma_m,
            "sigma_hat_um": sigma_um,
            "r": r,
            "u_l1": u,
            "u_applied": delivered[0],
        }
        return command[0]

    def signals(self) -> dict[str, np.ndarray]:
        """Estimates, L1 reference, L1 input (and the modelled applied torque): last update."""
        return self._signals
