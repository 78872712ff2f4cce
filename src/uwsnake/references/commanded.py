"""A lateral undulation commanded at run time: amplitude, frequency and offset change, phase stays.

For an agent or an operator that sets the gait while the robot swims (the Gymnasium
environment's ``action_type="gait"``): joint i follows ``A sin(psi(t) + i delta) + gamma`` with
the phase ``psi`` continuous across commands, ``psi(t) = psi_k + omega_k (t - t_k)`` after the
command ``k`` at ``t_k`` (Kelasidi et al. 2014, lateral undulation).
"""

from __future__ import annotations

import math

import numpy as np

from uwsnake.references.gaits import Reference
from uwsnake.validation import check_integer, check_real

__all__ = ["CommandedUndulation"]


class CommandedUndulation:
    """Lateral undulation whose parameters are set by :meth:`command`.

    Parameters
    ----------
    n_joints : int
        Number of joints n - 1.
    phase_shift : float
        Phase shift delta between consecutive joints [rad].
    """

    def __init__(self, n_joints: int, phase_shift: float) -> None:
        self.n_joints = check_integer("n_joints", n_joints, minimum=1)
        self.phase_shift = check_real("phase_shift", phase_shift, unit="rad")
        self._phases = np.arange(self.n_joints) * self.phase_shift
        self.reset()

    def reset(self) -> None:
        """Still (zero amplitude and frequency), phase 0 at t = 0."""
        self.amplitude = self.frequency = self.offset = 0.0
        self._phase, self._since = 0.0, 0.0

    def command(self, t: float, *, amplitude: float, frequency: float, offset: float) -> None:
        """From time ``t`` [s] on, follow amplitude [rad], frequency [rad/s] >= 0, offset [rad].

        Parameters
        ----------
        t : float
            The time the new gait starts [s].
        amplitude : float
            Keyword-only. Joint amplitude [rad].
        frequency : float
            Keyword-only. Angular frequency [rad/s] (>= 0).
        offset : float
            Keyword-only. Joint offset [rad].
        """
        frequency = check_real("frequency", frequency, minimum=0.0, unit="rad/s")
        if frequency != self.frequency:  # keep the phase continuous at t
            self._phase += self.frequency * (t - self._since)
            self._since = t
            self.frequency = frequency
        self.amplitude = check_real("amplitude", amplitude, minimum=0.0, unit="rad")
        self.offset = check_real("offset", offset, unit="rad")

    def __call__(self, t: float) -> Reference:
        """Return the reference at time ``t`` [s] with analytic derivatives."""
        w, a = self.frequency, self.amplitude
        arg = self._phase + w * (t - self._since) + self._phases
        sin, cos = np.sin(arg), np.cos(arg)
        return Reference(a * sin + self.offset, a * w * cos, -a * w * w * sin, math.nan)
