"""Controllers behind one interface: generic pieces and snake-specific wiring.

Generic (know nothing about snakes): :class:`L1AdaptiveController`, :class:`LowPassFilter`.
Snake joint controllers: :class:`JointPD`, :class:`JointL1Controller`,
:class:`ComputedTorqueController`, :class:`ModelReferenceAdaptiveController`,
:class:`SlidingModeController`. Direction of locomotion: :class:`OrientationL1Controller`,
:class:`HeadingController`, and :class:`GuidedController`, which steers either by the
line-of-sight guidance of :mod:`uwsnake.references.guidance`.
"""

from uwsnake.control.base import Controller, LinearForm, check_controller
from uwsnake.control.computed_torque import ComputedTorqueController
from uwsnake.control.filters import LowPassFilter
from uwsnake.control.guided import GuidedController
from uwsnake.control.heading import HeadingController
from uwsnake.control.joint_l1 import JointL1Controller
from uwsnake.control.l1 import L1AdaptiveController
from uwsnake.control.mrac import ModelReferenceAdaptiveController
from uwsnake.control.orientation import OrientationL1Controller
from uwsnake.control.pd import DEFAULT_PD_GAINS, JointPD
from uwsnake.control.sliding_mode import SlidingModeController

__all__ = [
    "DEFAULT_PD_GAINS",
    "ComputedTorqueController",
    "Controller",
    "GuidedController",
    "HeadingController",
    "JointL1Controller",
    "JointPD",
    "L1AdaptiveController",
    "LinearForm",
    "LowPassFilter",
    "ModelReferenceAdaptiveController",
    "OrientationL1Controller",
    "SlidingModeController",
    "check_controller",
]
