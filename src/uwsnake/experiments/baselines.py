"""Deprecated: the builders moved to :mod:`uwsnake.experiments.builders.baselines`.

Each name loads from here, with a DeprecationWarning, for one release.
"""

from uwsnake._lazy import moved_exports

__getattr__, __dir__ = moved_exports(
    __name__,
    dict.fromkeys(
        (
            "ComputedTorqueConfig",
            "MRACConfig",
            "SlidingModeConfig",
            "build_computed_torque",
            "build_mrac",
            "build_sliding_mode",
        ),
        "uwsnake.experiments.builders.baselines",
    ),
)
__all__: list[str] = []
