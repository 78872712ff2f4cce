"""A direction controller steered by line-of-sight guidance.

The guidance law (:mod:`uwsnake.references.guidance`, Kelasidi et al. 2014 (I)LOS) turns the
measured CM position into the heading reference ``reference.heading`` of a direction
controller (:class:`~uwsnake.control.orientation.OrientationL1Controller` or
:class:`~uwsnake.control.heading.HeadingController`).
"""

from __future__ import annotations

import numpy as np

from uwsnake.control.base import Controller
from uwsnake.models.layout import StateLayout
from uwsnake.references.gaits import Reference
from uwsnake.references.guidance import WaypointLOS

__all__ = ["GuidedController"]


class GuidedController(Controller):
    """A direction controller whose heading reference comes from LOS guidance.

    Parameters
    ----------
    direction : Controller
        Uses ``reference.heading`` (e.g. OrientationL1Controller or HeadingController).
    guidance : WaypointLOS or StraightLineLOS
        The guidance law; stepped once per sample with the measured CM position.

    Notes
    -----
    Logged signals: the direction controller's, plus ``heading_ref`` (1,) [rad] (the LOS
    heading passed on), ``cross_track_error`` (1,) [m], ``los_integral`` (1,) [m] and
    ``segment`` (1,) (active segment index; ``+0.5`` once the last waypoint is reached).
    """

    def __init__(self, direction: Controller, guidance: WaypointLOS) -> None:
        if not isinstance(direction, Controller):
            raise ValueError(f"direction={direction!r} is not a Controller; valid: a Controller")
        if not isinstance(guidance, WaypointLOS):
            raise ValueError(
                f"guidance={guidance!r} is not a guidance law; valid: WaypointLOS, StraightLineLOS"
            )
        self.direction = direction
        self.guidance = guidance
        self.sample_time = direction.sample_time
        self._signals: dict[str, np.ndarray] = {}
        self._heading = 0.0

    @staticmethod
    def _position(x: np.ndarray) -> np.ndarray:
        layout = StateLayout((np.size(x) - 4) // 2)
        return np.asarray(x[layout.position], dtype=float)  # measured CM position (a sensor)

    def _peek(self, x: np.ndarray) -> float:
        """LOS heading at ``x`` without advancing the guidance state."""
        saved = (self.guidance.segment, self.guidance.integral, self.guidance.finished)
        heading = self.guidance.step(self._position(x), 0.0)
        self.guidance.segment, self.guidance.integral, self.guidance.finished = saved
        return heading

    def reset(self, t0: float, x0: np.ndarray, reference: Reference) -> None:
        """Reset the guidance and the direction controller (at the initial LOS heading)."""
        self.guidance.reset(self._position(x0))
        self.direction.reset(t0, x0, reference._replace(heading=self._peek(x0)))
        self._signals = {}

    def update(self, t: float, x: np.ndarray, reference: Reference) -> np.ndarray:
        """Return the direction controller's torques for the LOS heading [N m]."""
        heading = self.guidance.step(self._position(x), self.sample_time)
        u = self.direction.update(t, x, reference._replace(heading=heading))
        g = self.guidance
        self._signals = {
            **self.direction.signals(),
            "heading_ref": np.array([heading]),
            "cross_track_error": np.array([g.cross_track]),
            "los_integral": np.array([g.integral_used]),
            "segment": np.array([g.segment + (0.5 if g.finished else 0.0)]),
        }
        return u

    def signals(self) -> dict[str, np.ndarray]:
        """The direction controller's signals plus the guidance signals."""
        return self._signals
