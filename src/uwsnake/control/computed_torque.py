"""Computed-torque (input-output linearising) joint control on the simplified model.

The baseline the paper names in Sec. 4.2 ("input-output linearization was commonly adopted
to finish tracking control for snake robot joints [32]", Transeth et al. 2007): invert the
simplified joint dynamics of paper eq. (1), ``ddphi + mu dphi + M_v1 phi = J1^{-1} u``, and
impose linear decoupled error dynamics.

References
----------
.. [1] The paper, eq. (1) and Sec. 4.2.
.. [2] A. A. Transeth, N. van de Wouw, A. Pavlov, J. P. Hespanha, K. Y. Pettersen, "Tracking
   control for snake robot joints", Proc. IEEE/RSJ IROS, San Diego, 2007, pp. 3539-3546
   (the paper's ref. [32]; input-output linearisation of the joint angles).
.. [3] M. W. Spong, S. Hutchinson, M. Vidyasagar, *Robot Modeling and Control*, Wiley, 2006,
   Sec. 8.3 (inverse dynamics: ``u = M(q) a_q + h``, ``a_q = ddq_d + K_d de + K_p e``).
"""

from __future__ import annotations

import numpy as np

from uwsnake.control.actuator_model import ActuatorModel, limit_command
from uwsnake.control.base import Controller, LinearForm
from uwsnake.control.joint_design import (
    DEFAULT_BANDWIDTH,
    DEFAULT_DAMPING,
    MAX_BANDWIDTH,
    check_design_model,
)
from uwsnake.models.chain import joint_state_matrix
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.references.gaits import Reference
from uwsnake.validation import check_real

__all__ = ["ComputedTorqueController"]


class ComputedTorqueController(Controller):
    """Computed torque: exact linearisation of paper eq. (1) plus decoupled PD error dynamics.

    ``u = J1 (ddphi_ref + K_d (dphi_ref - dphi) + K_p (phi_ref - phi) + M_v1 phi + mu dphi)``
    with ``K_p = w^2``, ``K_d = 2 zeta w``, so that on the simplified model every joint error
    ``e = phi_ref - phi`` obeys ``e'' + 2 zeta w e' + w^2 e = 0``.

    Parameters
    ----------
    model : SimplifiedModel
        The NOMINAL design model (``J1``, ``M_v1``, ``mu``); the plant may differ.
    sample_time : float
        Period T [s] (> 0); the torque is held over each period.
    bandwidth : float, optional
        Natural frequency ``w`` of the error dynamics [rad/s], > 0. Default
        :data:`~uwsnake.control.joint_design.DEFAULT_BANDWIDTH` = 3 pi.
    damping : float, optional
        Damping ratio ``zeta`` [-], > 0. Default
        :data:`~uwsnake.control.joint_design.DEFAULT_DAMPING` = 0.9.
    actuators : ActuatorModel, optional
        Keyword-only. The actuators as the controller knows them (limit, rate limit, delay):
        a torque outside the box they follow this sample is replaced by the one inside it
        with the closest joint accelerations (:func:`~uwsnake.control.actuator_model.
        allocate`, metric ``J1^-1``), the same construction as the L1 controller's.

    Raises
    ------
    ValueError
        If ``model`` is not a :class:`SimplifiedModel`, or ``sample_time``, ``bandwidth`` or
        ``damping`` is not finite and > 0 (the message names the parameter).

    Notes
    -----
    Defaults: the L1 reference system's ``w = 3 pi``, ``zeta = 0.9`` (see
    :func:`~uwsnake.control.joint_design.decoupled_gain`), so that the comparison with the L1
    controller differs only in the adaptation: written as a state feedback the law is
    ``u = -K [phi; dphi] + J1 (ddphi_ref + 2 zeta w dphi_ref + w^2 phi_ref)``, the L1's
    ``K`` plus the reference-model inversion, without any uncertainty estimate. It has no
    integral action, so a constant matched disturbance ``d`` [rad/s^2] leaves the offset
    ``d / w^2`` (Case 2: 3.7 / (3 pi)^2 = 0.042 rad) -- the "poor robustness" the paper
    ascribes to input-output linearisation (Sec. 4.2). Measured on the full model (paper
    robot, gait A = pi/10, omega = pi, T = 0.01 s, 20 s runs, first 2 s left out): RMS
    tracking error 0.015 rad in Case 3 (unmodeled dynamics only; ``w = 2 pi`` gives 0.036,
    ``5 pi`` 0.0055), 0.044 in Case 2 (mostly the offset above) and 0.116 in Case 1 (its
    unmatched noise of mean 0.5 rad/s on ``d phi / dt`` leaves ``0.5 K_d / K_p`` = 0.095
    rad; ``w = 2 pi`` loses the gait, 1.06 rad).

    Measurements: ``phi = D theta``, ``dphi = D dtheta`` from the measured full state.
    Logged signals: ``error`` (``phi_ref - phi``), ``error_rate`` (``dphi_ref - dphi``) and
    ``acceleration_command`` (the ``v`` of ``ddphi = v`` the linearisation imposes).
    """

    reference_signals = ("phi_ref", "dphi_ref", "ddphi_ref")  # as_state_space input names
    system_name = "computed_torque"

    def __init__(
        self,
        model: SimplifiedModel,
        sample_time: float,
        *,
        bandwidth: float = DEFAULT_BANDWIDTH,
        damping: float = DEFAULT_DAMPING,
        actuators: ActuatorModel | None = None,
    ) -> None:
        self.model = check_design_model(model)
        self.actuators = actuators
        self._j1_inv = np.linalg.inv(model.J1)
        self.sample_time = check_real("sample_time", sample_time, positive=True, unit="s")
        self.bandwidth = check_real(
            "bandwidth", bandwidth, positive=True, maximum=MAX_BANDWIDTH, unit="rad/s"
        )
        self.damping = check_real("damping", damping, positive=True)
        self.proportional_gain = self.bandwidth**2  # Spong et al. 2006, Sec. 8.3: K_p = w^2
        self.derivative_gain = 2.0 * self.damping * self.bandwidth  # Sec. 8.3: K_d = 2 zeta w
        self._measure = joint_state_matrix(model.n)
        self._k = model.n - 1
        self._signals: dict[str, np.ndarray] = {}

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

    def reset(self, t0: float, x0: np.ndarray, reference: Reference) -> None:
        """Clear the logged signals and the actuator model (the law itself has no state)."""
        self._signals = {}
        if self.actuators is not None:
            self.actuators.reset()

    def linear_form(self) -> LinearForm | None:
        """Static gain on ``[phi; dphi; phi_ref; dphi_ref; ddphi_ref]`` (rule 6 of Controller).

        None when the actuator model limits or delays the torque.
        """
        if self.actuators is not None and not self.actuators.passes_through:
            return None
        m, k = self.model, self.model.n - 1
        eye = np.eye(k)
        kp, kd = self.proportional_gain, self.derivative_gain
        zero = np.zeros((k, k))
        error = np.hstack([-eye, zero, eye, zero, zero])
        error_rate = np.hstack([zero, -eye, zero, eye, zero])
        command = kp * error + kd * error_rate + np.hstack([zero, zero, zero, zero, eye])
        # u = J1 (v + M_v1 phi + mu dphi) (paper eq. (1) inverted)
        torque = m.J1 @ (command + np.hstack([m.Mv1, m.mu * eye, zero, zero, zero]))
        return LinearForm(
            np.zeros((0, 0)),
            np.zeros((0, 5 * k)),
            np.zeros((4 * k, 0)),
            np.vstack([torque, error, error_rate, command]),
            lambda ref: np.concatenate(
                [ref.joint_angles, ref.joint_rates, ref.joint_accelerations], axis=-1
            ),
            {
                "error": slice(0, k),
                "error_rate": slice(k, 2 * k),
                "acceleration_command": slice(2 * k, 3 * k),
            },
            lambda y0: np.zeros(0),
        )

    def update(self, t: float, x: np.ndarray, reference: Reference) -> np.ndarray:
        """Return the computed torque [N m] from the measured joint angles and rates."""
        z = self._measure @ x
        phi, dphi = z[: self._k], z[self._k :]
        error = reference.joint_angles - phi
        error_rate = reference.joint_rates - dphi
        # Spong et al. 2006, Sec. 8.3: v = ddq_d + K_d (dq_d - dq) + K_p (q_d - q)
        v = (
            reference.joint_accelerations
            + self.derivative_gain * error_rate
            + self.proportional_gain * error
        )
        m = self.model
        # paper eq. (1) inverted: u = J1 (v + M_v1 phi + mu dphi)  =>  ddphi = v
        u = m.J1 @ (v + m.Mv1 @ phi + m.mu * dphi)
        self._signals = {"error": error, "error_rate": error_rate, "acceleration_command": v}
        if self.actuators is not None:
            u = limit_command(self.actuators, u, weight=self._j1_inv)[0]
        return u

    def signals(self) -> dict[str, np.ndarray]:
        """Tracking error, its rate and the commanded acceleration of the last update."""
        return self._signals
