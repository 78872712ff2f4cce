"""Controllers behind one interface: generic pieces and snake-specific wiring.

Generic (know nothing about snakes): :class:`L1AdaptiveController`, :class:`LowPassFilter`.
Snake joint controllers: :class:`JointPD`, :class:`JointL1Controller`,
:class:`ComputedTorqueController`, :class:`ModelReferenceAdaptiveController`,
:class:`SlidingModeController`. Direction of locomotion: :class:`OrientationL1Controller`,
:class:`HeadingController`, and :class:`GuidedController`, which steers either by the
line-of-sight guidance of :mod:`uwsnake.references.guidance`.
"""

from typing import TYPE_CHECKING

from uwsnake._lazy import lazy_exports

if TYPE_CHECKING:  # what a type checker reads; at run time the names load lazily
    from uwsnake.control.base import Controller as Controller
    from uwsnake.control.base import LinearForm as LinearForm
    from uwsnake.control.base import check_controller as check_controller
    from uwsnake.control.computed_torque import (
        ComputedTorqueController as ComputedTorqueController,
    )
    from uwsnake.control.filters import LowPassFilter as LowPassFilter
    from uwsnake.control.guided import GuidedController as GuidedController
    from uwsnake.control.heading import HeadingController as HeadingController
    from uwsnake.control.joint_l1 import JointL1Controller as JointL1Controller
    from uwsnake.control.l1 import L1AdaptiveController as L1AdaptiveController
    from uwsnake.control.mrac import (
        ModelReferenceAdaptiveController as ModelReferenceAdaptiveController,
    )
    from uwsnake.control.orientation import OrientationL1Controller as OrientationL1Controller
    from uwsnake.control.pd import DEFAULT_PD_GAINS as DEFAULT_PD_GAINS
    from uwsnake.control.pd import JointPD as JointPD
    from uwsnake.control.sliding_mode import SlidingModeController as SlidingModeController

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
