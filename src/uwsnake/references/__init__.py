"""Reference generators: gaits, heading schedules, line-of-sight guidance, angles."""

from uwsnake._lazy import lazy_exports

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
