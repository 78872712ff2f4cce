"""Gait reference generators: joint-angle references with analytic derivatives.

A reference generator is any callable ``reference(t) -> Reference``. Joints are numbered
from the tail (joint i connects links i and i + 1; docs/conventions.md).
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass, field
from typing import NamedTuple

import numpy as np

from uwsnake.validation import check_integer, check_real

__all__ = ["EelLike", "LateralUndulation", "Reference"]


class Reference(NamedTuple):
    """Joint reference at one instant (or, from ``tabulate``, at many: arrays (N, n - 1)).

    Attributes
    ----------
    joint_angles, joint_rates, joint_accelerations : ndarray, shape (n - 1,)
        phi_ref [rad], dphi_ref [rad/s], ddphi_ref [rad/s^2].
    heading : float or ndarray
        Desired heading varphi_0 [rad]; NaN when the reference has none (from ``tabulate``:
        a float for all instants, or an array (N,)).
    """

    joint_angles: np.ndarray
    joint_rates: np.ndarray
    joint_accelerations: np.ndarray
    heading: float | np.ndarray = math.nan


@dataclass(frozen=True)
class LateralUndulation:
    """Lateral undulation ``phi_ref,i = A g_i sin(omega t + (i - 1) delta) + gamma``.

    Paper Sec. 3.2 / 4.1 (serpentine locomotion) with ``g_i = 1``; subclasses change the
    amplitude profile ``g_i``.

    Parameters
    ----------
    n_joints : int
        Number of joints n - 1.
    amplitude : float
        A [rad] (>= 0).
    frequency : float
        Angular frequency omega [rad/s] (> 0). This and the following are keyword-only.
    phase_shift : float
        Phase shift delta between consecutive joints [rad] (the paper's beta_ref).
    offset : float
        Joint offset gamma [rad] (turns the robot; see ``docs/conventions.md``).

    Examples
    --------
    >>> import numpy as np
    >>> from uwsnake import LateralUndulation
    >>> gait = LateralUndulation(8, amplitude=np.pi / 8, frequency=0.3 * np.pi)
    >>> ref = gait(0.0)  # a Reference: angle, rate and acceleration of each joint
    >>> ref.joint_angles.shape, round(float(ref.joint_angles[1]), 4)  # A sin(beta), beta = pi/4
    ((8,), 0.2777)
    """

    n_joints: int
    amplitude: float = math.pi / 8
    _: KW_ONLY
    frequency: float = 0.3 * math.pi
    phase_shift: float = math.pi / 4
    offset: float = 0.0
    _profile: np.ndarray = field(init=False, repr=False, compare=False)
    _phases: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_joints", check_integer("n_joints", self.n_joints, minimum=1))
        checked = {
            "amplitude": check_real("amplitude", self.amplitude, minimum=0.0, unit="rad"),
            "frequency": check_real("frequency", self.frequency, positive=True, unit="rad/s"),
            "phase_shift": check_real("phase_shift", self.phase_shift, unit="rad"),
            "offset": check_real("offset", self.offset, unit="rad"),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)
        peak = self.amplitude * self.frequency * self.frequency  # ddphi_ref = -A w^2 sin
        if not math.isfinite(peak):
            raise ValueError(
                f"frequency={self.frequency!r} rad/s with amplitude={self.amplitude!r} rad gives "
                "joint accelerations amplitude * frequency^2 beyond floating point; valid: a "
                "finite product [rad/s^2]"
            )
        object.__setattr__(self, "_profile", self.amplitude * self.amplitude_profile())
        object.__setattr__(self, "_phases", np.arange(self.n_joints) * self.phase_shift)

    def amplitude_profile(self) -> np.ndarray:
        """Relative amplitude ``g_i`` of joint i, shape (n - 1,); 1 for lateral undulation.

        Returns
        -------
        numpy.ndarray
            ``g_i`` for every joint, shape (n - 1,), multiplying ``amplitude``.
        """
        return np.ones(self.n_joints)

    @property
    def period(self) -> float:
        """Gait period ``2 pi / omega`` [s]."""
        return 2.0 * math.pi / self.frequency

    def __call__(self, t: float) -> Reference:
        """Return the reference at time ``t`` [s] with analytic derivatives."""
        return self.tabulate(t)

    def tabulate(self, times: float | np.ndarray) -> Reference:
        """Return the reference at every time in ``times``, arrays of shape (len(times), n - 1).

        Vectorised form of ``__call__`` that the simulator uses to precompute a run's
        references (a scalar ``times`` gives shape (n - 1,)).

        Parameters
        ----------
        times : float or numpy.ndarray
            Time(s) [s], shape (len(times),) or a scalar.

        Returns
        -------
        Reference
            Joint angles [rad], rates [rad/s] and accelerations [rad/s^2], each of shape
            (len(times), n - 1); ``heading`` left at its default.
        """
        times = np.asarray(times, dtype=float)
        arg = self.frequency * times[..., None] + self._phases
        sin, cos = np.sin(arg), np.cos(arg)
        w = self.frequency
        return Reference(
            joint_angles=self._profile * sin + self.offset,
            joint_rates=self._profile * w * cos,
            joint_accelerations=-self._profile * w * w * sin,
        )


@dataclass(frozen=True)
class EelLike(LateralUndulation):
    """Eel-like motion: the amplitude grows from head to tail, ``g_i = (n - i) / (n + 1)``.

    Kelasidi et al. (2014), eel-like gait pattern, with ``n = n_joints + 1`` links and joint 1
    at the tail.

    Parameters
    ----------
    n_joints : int
        Number of joints n - 1.
    amplitude : float, optional
        Amplitude A [rad], scaled per joint by g_i (default pi/8).
    frequency : float, optional
        Angular frequency omega [rad/s] (default 0.3 pi).
    phase_shift : float, optional
        Keyword-only, as the rest. Phase shift delta [rad] between consecutive joints
        (default pi/4).
    offset : float, optional
        Joint offset gamma [rad] (default 0), which turns the robot.

    Examples
    --------
    >>> from uwsnake import EelLike
    >>> gait = EelLike(8)
    >>> ref = gait(0.0)
    >>> ref.joint_angles.shape, ref.joint_rates.shape
    ((8,), (8,))
    """

    def amplitude_profile(self) -> np.ndarray:
        """Relative amplitude ``(n - i) / (n + 1)`` of joint i (largest at the tail).

        Returns
        -------
        numpy.ndarray
            ``g_i`` for every joint, shape (n - 1,).
        """
        n = self.n_joints + 1
        i = np.arange(1, n)
        return (n - i) / (n + 1)
