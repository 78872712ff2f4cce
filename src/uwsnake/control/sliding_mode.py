"""Sliding-mode joint control with a boundary layer on the simplified model.

The sliding-mode alternative the paper names (Sec. 1, ref. [21] Utkin 1992; Sec. 4.2, the
anguilliform robotic fish of ref. [31]): the model-based equivalent control of paper
eq. (1) plus a switching term that dominates the bounded uncertainty, smoothed by a
boundary layer to avoid chattering.

References
----------
.. [1] The paper, eq. (1), Sec. 1 and Sec. 4.2.
.. [2] V. I. Utkin, *Sliding Modes in Control and Optimization*, Springer, 1992, Ch. 1-3
   (sliding surface, reaching condition, equivalent control).
.. [3] J.-J. E. Slotine and W. Li, *Applied Nonlinear Control*, Prentice Hall, 1991, Ch. 7:
   eq. (7.3) ``s = (d/dt + lambda) e``, eq. (7.5) the sliding condition
   ``(1/2) d(s^2)/dt <= -eta |s|``, Sec. 7.1.3 the switching gain, Sec. 7.2 the boundary
   layer ``sat(s / Phi)`` (here ``e = phi_ref - phi``, the opposite sign of their ``x~``).
"""

from __future__ import annotations

import numpy as np

from uwsnake.control.actuator_model import ActuatorModel, limit_command
from uwsnake.control.base import Controller
from uwsnake.control.joint_design import check_design_model
from uwsnake.models.chain import joint_state_matrix
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.references.gaits import Reference
from uwsnake.validation import check_real

__all__ = [
    "DEFAULT_BOUNDARY_LAYER",
    "DEFAULT_SLIDING_GAIN",
    "DEFAULT_SLIDING_SLOPE",
    "SlidingModeController",
]

#: Default slope lambda of the sliding surface ``s = de + lambda e`` [1/s]: 3 pi, the L1
#: reference system's bandwidth (on the surface each joint error decays as ``e^{-lambda t}``).
DEFAULT_SLIDING_SLOPE = 3.0 * np.pi
#: Default switching gain k [rad/s^2]: dominates the uncertainty seen by ``s`` on the full
#: model (paper robot, gait A = pi/10, omega = pi): max 3.0 rad/s^2 in Case 3, 7.6 in Case 2
#: and 17 (99th percentile; peaks 22) in Case 1, see :class:`SlidingModeController`.
DEFAULT_SLIDING_GAIN = 20.0
#: Default boundary-layer width phi_b of ``sat(s / phi_b)`` [rad/s], see
#: :class:`SlidingModeController`.
DEFAULT_BOUNDARY_LAYER = 0.4


class SlidingModeController(Controller):
    """Sliding-mode joint tracking with a boundary layer (Slotine & Li 1991, Ch. 7).

    With ``e = phi_ref - phi`` and the sliding variable ``s = de + lambda e``,

    ``u = J1 (ddphi_ref + lambda de + M_v1 phi + mu dphi + k sat(s / phi_b))``:

    the equivalent control of paper eq. (1) (which keeps ``ds/dt = 0`` on the nominal model)
    plus the switching term. On a plant ``ddphi = -mu dphi - M_v1 phi + J1^{-1} u + d`` this
    gives ``ds/dt = -k sat(s / phi_b) - d``: for ``|d_i| <= D < k`` every ``s_i`` reaches the
    boundary layer ``|s_i| <= phi_b`` in finite time and stays in it, where
    ``|s_i| <= phi_b D / k`` and the error is ``|e_i| <= phi_b D / (k lambda)`` after the
    transient (Slotine & Li, Sec. 7.2).

    Parameters
    ----------
    model : SimplifiedModel
        The NOMINAL design model (``J1``, ``M_v1``, ``mu``).
    sample_time : float
        Period T [s] (> 0).
    slope : float, optional
        Slope lambda [1/s] of the sliding surface, > 0. Default
        :data:`DEFAULT_SLIDING_SLOPE` = 3 pi.
    gain : float, optional
        Switching gain k [rad/s^2], > 0 (the uncertainty bound D it must exceed is an
        acceleration). Default :data:`DEFAULT_SLIDING_GAIN` = 20.
    boundary_layer : float, optional
        Boundary-layer width phi_b [rad/s], > 0. Default :data:`DEFAULT_BOUNDARY_LAYER` = 0.4.
    actuators : ActuatorModel, optional
        Keyword-only. The actuators as the controller knows them (limit, rate limit, delay):
        a torque outside the box they follow this sample is replaced by the one inside it
        with the closest joint accelerations (:func:`~uwsnake.control.actuator_model.
        allocate`, metric ``J1^-1``), the same construction as the L1 controller's.

    Raises
    ------
    ValueError
        If ``model`` is not a :class:`SimplifiedModel`, or ``sample_time``, ``slope``,
        ``gain`` or ``boundary_layer`` is not finite and > 0 (the message names it).

    Notes
    -----
    Choice of the defaults (full model, paper robot, gait A = pi/10, omega = pi, T = 0.01 s,
    20 s runs). With the paper-case noise ``[n1; n2]``, the uncertainty in ``ds/dt`` is
    ``d_s = d_m + lambda n1``: the matched part ``d_m`` (the logged ``sigma_true``, which
    includes Case 2's 3.7 + sin and Case 1's ``n2``) plus the unmatched ``n1`` (Case 1's
    noise on the joint-angle kinematics, ``de/dt = de_measured - n1``). Measured after 2 s,
    ``max |d_s|`` = 3.0 rad/s^2 (Case 3), 7.6 (Case 2), and 17 at the 99th percentile in
    Case 1 (peaks 22). ``k = 20`` dominates all but Case 1's rare peaks; ``k = 10`` does not
    dominate Case 1, where the saturated switching term then cannot hold the joints and the
    run loses tracking (RMS error 3 rad): unlike a linear law the corrective effort is capped
    at ``k``. ``lambda = 3 pi`` matches the L1 reference system's bandwidth. Inside the
    layer the loop is linear, ``ds/dt = -(k / phi_b) s - d_s``; sampled at T this inner loop
    is stable for ``(k / phi_b) T < 2`` and chatters (limit cycle, the torque's total
    variation x50) from about 2 on (measured: ``k / phi_b`` = 100 1/s smooth, 200 chatters).
    ``phi_b = 0.4`` rad/s gives ``k / phi_b = 50`` 1/s, ``(k / phi_b) T = 0.5``: a margin
    of 4. The guaranteed bounds ``|s| <= phi_b D / k`` (0.059 rad/s in Case 3, 0.15 in Case
    2) are met on the full model, where ``s`` enters the layer within 0.16 s; the RMS
    tracking errors are 0.0027 rad (Case 3), 0.0083 (Case 2) and 0.066 (Case 1, whose mean
    ``n1 = 0.5`` rad/s leaves the offset ``n1 / lambda``). Narrower layers reduce the error
    and increase the torque's total variation (``tests/control/test_baselines.py``).

    Measurements: ``phi = D theta``, ``dphi = D dtheta`` from the measured full state.
    Logged signals: ``sliding_variable`` (``s``, n - 1), ``error`` (``e``), and
    ``switching`` (``k sat(s / phi_b)``, rad/s^2).
    """

    def __init__(
        self,
        model: SimplifiedModel,
        sample_time: float,
        *,
        slope: float = DEFAULT_SLIDING_SLOPE,
        gain: float = DEFAULT_SLIDING_GAIN,
        boundary_layer: float = DEFAULT_BOUNDARY_LAYER,
        actuators: ActuatorModel | None = None,
    ) -> None:
        self.model = check_design_model(model)
        self.actuators = actuators
        self._j1_inv = np.linalg.inv(model.J1)
        self.sample_time = check_real("sample_time", sample_time, positive=True, unit="s")
        self.slope = check_real("slope", slope, positive=True, unit="1/s")
        self.gain = check_real("gain", gain, positive=True, unit="rad/s^2")
        self.boundary_layer = check_real(
            "boundary_layer", boundary_layer, positive=True, unit="rad/s"
        )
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

    def sliding_variable(self, x: np.ndarray, reference: Reference) -> np.ndarray:
        """Return ``s = de + lambda e`` for a measured full state, shape (n - 1,).

        Parameters
        ----------
        x : ndarray, shape (2n + 4,)
            A measured full state.
        reference : Reference
            The reference at the sample.

        Returns
        -------
        numpy.ndarray
            ``s`` [rad/s], shape (n - 1,).
        """
        z = self._measure @ x
        error = reference.joint_angles - z[: self._k]
        return reference.joint_rates - z[self._k :] + self.slope * error  # S&L (7.3)

    def reset(self, t0: float, x0: np.ndarray, reference: Reference) -> None:
        """Clear the logged signals and the actuator model (the law itself has no state)."""
        self._signals = {}
        if self.actuators is not None:
            self.actuators.reset()

    def update(self, t: float, x: np.ndarray, reference: Reference) -> np.ndarray:
        """Return the sliding-mode torque [N m] from the measured joint angles and rates."""
        z = self._measure @ x
        phi, dphi = z[: self._k], z[self._k :]
        error = reference.joint_angles - phi
        error_rate = reference.joint_rates - dphi
        s = error_rate + self.slope * error  # Slotine & Li (7.3): s = (d/dt + lambda) e
        # Slotine & Li Sec. 7.2: k sat(s / Phi) replaces k sgn(s) inside the boundary layer
        switching = self.gain * np.clip(s / self.boundary_layer, -1.0, 1.0)
        m = self.model
        # Slotine & Li Sec. 7.1.3 on paper eq. (1): u = J1 (u_eq + k sat(s / Phi)),
        # u_eq = ddphi_ref + lambda de + M_v1 phi + mu dphi
        u = m.J1 @ (
            reference.joint_accelerations
            + self.slope * error_rate
            + m.Mv1 @ phi
            + m.mu * dphi
            + switching
        )
        self._signals = {"sliding_variable": s, "error": error, "switching": switching}
        if self.actuators is not None:
            u = limit_command(self.actuators, u, weight=self._j1_inv)[0]
        return u

    def signals(self) -> dict[str, np.ndarray]:
        """Sliding variable, tracking error and switching term of the last update."""
        return self._signals
