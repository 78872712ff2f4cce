"""Reference generators: gaits, heading schedules, line-of-sight guidance, angles."""

from uwsnake.references.angles import wrap_angle
from uwsnake.references.gaits import EelLike, LateralUndulation, Reference
from uwsnake.references.guidance import StraightLineLOS, WaypointLOS
from uwsnake.references.heading import HeadingSchedule

__all__ = [
    "EelLike",
    "HeadingSchedule",
    "LateralUndulation",
    "Reference",
    "StraightLineLOS",
    "WaypointLOS",
    "wrap_angle",
]
