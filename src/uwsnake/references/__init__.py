"""Reference generators: gaits, heading schedules, line-of-sight guidance, angles."""

from typing import TYPE_CHECKING

from uwsnake._lazy import lazy_exports

if TYPE_CHECKING:  # what a type checker reads; at run time the names load lazily
    from uwsnake.references.angles import wrap_angle as wrap_angle
    from uwsnake.references.gaits import EelLike as EelLike
    from uwsnake.references.gaits import LateralUndulation as LateralUndulation
    from uwsnake.references.gaits import Reference as Reference
    from uwsnake.references.guidance import StraightLineLOS as StraightLineLOS
    from uwsnake.references.guidance import WaypointLOS as WaypointLOS
    from uwsnake.references.heading import HeadingSchedule as HeadingSchedule

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "EelLike": "uwsnake.references.gaits",
        "HeadingSchedule": "uwsnake.references.heading",
        "LateralUndulation": "uwsnake.references.gaits",
        "Reference": "uwsnake.references.gaits",
        "StraightLineLOS": "uwsnake.references.guidance",
        "WaypointLOS": "uwsnake.references.guidance",
        "wrap_angle": "uwsnake.references.angles",
    },
)
