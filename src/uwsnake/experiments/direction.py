"""Deprecated: the builders moved to :mod:`uwsnake.experiments.builders.direction`.

Each name loads from here, with a DeprecationWarning, for one release.
"""

from uwsnake._lazy import moved_exports

__getattr__, __dir__ = moved_exports(
    __name__,
    dict.fromkeys(
        (
            "HeadingConfig",
            "LOSConfig",
            "OrientationConfig",
            "build_heading",
            "build_los",
            "build_orientation",
            "direction_figures",
            "extra_metrics",
        ),
        "uwsnake.experiments.builders.direction",
    ),
)
__all__: list[str] = []
