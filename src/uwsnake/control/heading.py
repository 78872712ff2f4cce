"""Heading control by a joint offset: the proportional baseline of paper Sec. 4.2.

``gamma = K_phi (varphi - varphi_ref)`` (paper Sec. 4.2; Kelasidi et al. 2014, "Integral
line-of-sight for path following of underwater snake robots", heading controller), added to
every joint of the gait reference (``phi_ref,i = A sin(...) + gamma``). A positive offset
turns the robot clockwise (see :mod:`uwsnake.control.orientation`), so ``K_phi > 0`` is
negative feedback.
"""

from __future__ import annotations

import math

import numpy as np

from uwsnake.control.base import Controller
from uwsnake.models.layout import StateLayout
from uwsnake.references.angles import wrap_angle
from uwsnake.references.gaits import Reference
from uwsnake.validation import check_real

__all__ = ["DEFAULT_GAMMA_MAX", "DEFAULT_HEADING_GAIN", "HeadingController", "finite_heading"]

#: Default ``K_phi`` [rad/rad], chosen on the full model with the paper's Fig. 7 set-up
#: (A = pi/8, omega = 0.3 pi, varphi_0 = 0 -> pi/6 -> 0, T = 0.01 s): the turn rate is about
#: -0.87 rad/s per rad of offset, so the loop's time constant is ~1.1 / K_phi s. Settling of
#: the one-period running mean into +-5 % of the pi/6 steps (+ / - step), under joint PD:
#: K_phi = 0.2: 15.1 / 17.0 s; 0.3: 8.1 / 11.8 s; 0.4: 5.2 / 10.0 s (overshoot 0.006 rad);
#: 0.5: 4.4 / 9.2 s (0.021 rad); 0.8: 5.8 / 8.2 s (0.034 rad, clip active); under joint L1:
#: 0.3: 10.6 / 11.7 s; 0.4: 7.9 / 9.1 s (no overshoot); 0.5: 6.6 / 8.0 s (clip active). 0.4 is
#: the largest gain with < 1.5 % overshoot under both that keeps the clip inactive at a pi/6
#: step (largest offset 0.26 rad).
DEFAULT_HEADING_GAIN = 0.4
#: Default clip ``|gamma| <= gamma_max`` [rad]: ~the gait amplitude pi/8. Larger offsets curl the
#: robot (8 joints x 0.4 rad is more than a half circle), the turn rate saturates near 0.8 rad
#: and the forward speed drops (0.10 m/s at 0, 0.035 m/s at 0.5 rad under PD).
DEFAULT_GAMMA_MAX = 0.4


def finite_heading(reference: Reference, *, controller: str) -> float:
    """Return ``reference.heading`` [rad] as a float, checked to be finite.

    Parameters
    ----------
    reference : Reference
        The reference sample.
    controller : str
        Name of the heading controller asking, for the error message.

    Returns
    -------
    float
        The heading reference ``varphi_0`` [rad].

    Raises
    ------
    ValueError
        If the heading is not finite (a gait without a heading schedule or guidance).
    """
    heading = float(reference.heading)
    if not math.isfinite(heading):
        raise ValueError(
            f"reference.heading={reference.heading!r}: {controller} needs a finite heading "
            "reference varphi_0; wrap the gait in HeadingSchedule or use LOS guidance"
        )
    return heading


class HeadingController(Controller):
    """Joint-offset heading control around a joint controller (paper Sec. 4.2).

    Each update measures the heading ``varphi = mean(theta)`` from the measured state, takes
    ``varphi_ref = reference.heading``, and passes the reference with its joint angles shifted
    by ``gamma = clip(K_phi wrap(varphi - varphi_ref), -gamma_max, gamma_max)`` to the joint
    controller (the rates and accelerations of the reference are left as they are: ``gamma``
    is held over each sample). The error is wrapped to ``[-pi, pi)``.

    Parameters
    ----------
    joint : Controller
        Joint controller tracking ``reference.joint_angles`` (e.g.
        :class:`~uwsnake.control.pd.JointPD` or
        :class:`~uwsnake.control.joint_l1.JointL1Controller`).
    gain : float
        ``K_phi`` [rad/rad], finite and > 0; default :data:`DEFAULT_HEADING_GAIN`.
    gamma_max : float
        Offset clip [rad], finite and > 0; default :data:`DEFAULT_GAMMA_MAX`.

    Notes
    -----
    Logged signals: the joint controller's, plus ``gamma`` (1,) [rad].
    """

    def __init__(
        self,
        joint: Controller,
        *,
        gain: float = DEFAULT_HEADING_GAIN,
        gamma_max: float = DEFAULT_GAMMA_MAX,
    ) -> None:
        if not isinstance(joint, Controller):
            raise ValueError(f"joint={joint!r} is not a Controller")
        self.joint = joint
        self.gain = check_real("gain", gain, positive=True, unit="rad/rad")
        self.gamma_max = check_real("gamma_max", gamma_max, positive=True, unit="rad")
        self.sample_time = joint.sample_time
        self._signals: dict[str, np.ndarray] = {}

    @staticmethod
    def _target(reference: Reference) -> float:
        return finite_heading(reference, controller="HeadingController")

    def offset(self, x: np.ndarray, reference: Reference) -> float:
        """Return ``gamma`` [rad] for the measured state ``x`` and ``reference.heading``.

        Parameters
        ----------
        x : ndarray, shape (2n + 4,)
            The measured state.
        reference : Reference
            The reference; its ``heading`` is the target [rad].

        Returns
        -------
        float
            The gait offset ``gamma`` [rad], limited to ``[-gamma_max, gamma_max]``.
        """
        varphi = float(StateLayout((np.size(x) - 4) // 2).heading(x))  # e^T theta / n, measured
        gamma = self.gain * wrap_angle(varphi - self._target(reference))  # Sec. 4.2
        return min(max(gamma, -self.gamma_max), self.gamma_max)

    def reset(self, t0: float, x0: np.ndarray, reference: Reference) -> None:
        """Reset the joint controller (the law itself has no state)."""
        self._target(reference)
        self.joint.reset(t0, x0, reference)
        self._signals = {}

    def update(self, t: float, x: np.ndarray, reference: Reference) -> np.ndarray:
        """Return the joint controller's torques [N m] for the offset gait reference."""
        gamma = self.offset(x, reference)
        shifted = reference._replace(joint_angles=reference.joint_angles + gamma)  # Sec. 4.2
        u = self.joint.update(t, x, shifted)
        self._signals = {**self.joint.signals(), "gamma": np.array([gamma])}
        return u

    def signals(self) -> dict[str, np.ndarray]:
        """The joint controller's signals plus ``gamma``."""
        return self._signals
