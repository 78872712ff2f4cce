"""Controllers behind one interface: generic pieces and snake-specific wiring.

Generic (know nothing about snakes): :class:`L1AdaptiveController`, :class:`LowPassFilter`.
Snake joint controllers: :class:`JointPD`, :class:`JointL1Controller`,
:class:`ComputedTorqueController`, :class:`ModelReferenceAdaptiveController`,
:class:`SlidingModeController`. Direction of locomotion: :class:`OrientationL1Controller`,
:class:`HeadingController`, and :class:`GuidedController`, which steers either by the
line-of-sight guidance of :mod:`uwsnake.references.guidance`.
"""

from uwsnake._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "ComputedTorqueController": "uwsnake.control.computed_torque",
        "Controller": "uwsnake.control.base",
        "DEFAULT_PD_GAINS": "uwsnake.control.pd",
        "GuidedController": "uwsnake.control.guided",
        "HeadingController": "uwsnake.control.heading",
        "JointL1Controller": "uwsnake.control.joint_l1",
        "JointPD": "uwsnake.control.pd",
        "L1AdaptiveController": "uwsnake.control.l1",
        "LinearForm": "uwsnake.control.base",
        "LowPassFilter": "uwsnake.control.filters",
        "ModelReferenceAdaptiveController": "uwsnake.control.mrac",
        "OrientationL1Controller": "uwsnake.control.orientation",
        "SlidingModeController": "uwsnake.control.sliding_mode",
        "check_controller": "uwsnake.control.base",
    },
)
