"""Builders of the PD and joint L1 controllers (``pd.*``, ``l1.*``) and of the disturbances.

Each builder is a pure function of the scenario and the
:class:`~uwsnake.experiments.parts.BuildContext`: a controller builder returns
:class:`~uwsnake.experiments.parts.ControllerParts`, a disturbance builder
``build(scenario, nominal) -> Disturbance | None``. Every model-based builder designs on the
NOMINAL simplified model (:func:`design_model`: the ``robot`` table at ``design.v_ref``),
never on the simulated plant, which may depart from it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

from uwsnake.control.joint_design import (
    DEFAULT_BANDWIDTH,
    DEFAULT_DAMPING,
    decoupled_gain,
    pole_placement_gain,
)
from uwsnake.control.joint_l1 import REFERENCE_MODES, JointL1Controller, low_pass_from_poles
from uwsnake.control.pd import DEFAULT_PD_GAINS, JointPD
from uwsnake.experiments.parts import BuildContext, ControllerParts
from uwsnake.experiments.settings import ScenarioError, setting
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.params import SnakeParams
from uwsnake.sim.paper_cases import PaperCaseDisturbance, ideal_signals

__all__ = [
    "L1Config",
    "PDConfig",
    "build_l1",
    "build_pd",
    "design_model",
    "no_disturbance",
    "paper_case_disturbance",
]


@dataclass(frozen=True)
class PDConfig:
    """``pd.*``: decentralised PD joint control (:class:`~uwsnake.control.pd.JointPD`)."""

    proportional_gain: float = setting(DEFAULT_PD_GAINS[0], "N m/rad", "PD gain k_p", minimum=0.0)
    derivative_gain: float = setting(DEFAULT_PD_GAINS[1], "N m s/rad", "PD gain k_d", minimum=0.0)


@dataclass(frozen=True)
class L1Config:
    """``l1.*``: the joint L1 adaptive controller (paper Sec. 3.1)."""

    bandwidth: float = setting(
        DEFAULT_BANDWIDTH, "rad/s", "reference-system natural frequency w", positive=True
    )
    damping: float = setting(
        DEFAULT_DAMPING, "-", "reference-system damping ratio zeta", positive=True
    )
    poles: tuple[float, ...] | None = setting(
        None, "rad/s", "real closed-loop poles (2n - 2), instead of w, zeta"
    )
    c1_poles: tuple[float, ...] = setting(
        (-5.0, -15.0), "rad/s", "poles of C1(s) (unit DC gain); paper: -5, -15"
    )
    c2_poles: tuple[float, ...] = setting(
        (-5.0, -15.0), "rad/s", "poles of C2(s) (unit DC gain); paper: -5, -15"
    )
    unmatched: bool = setting(True, "-", "compensate the unmatched uncertainty (C2 on)")
    law: str = setting("exact", "-", "adaptation law", choices=("exact", "euler"))
    reference: str = setting("gait", "-", "r fed to K_g", choices=REFERENCE_MODES)


def design_model(scenario, nominal: SnakeParams) -> SimplifiedModel:
    """Return the simplified design model: the nominal robot at ``design.v_ref``."""
    try:
        return SimplifiedModel(nominal, v_ref=scenario.design.v_ref)
    except ValueError as error:
        raise ScenarioError(f"design: {error}") from None


def build_pd(scenario, context: BuildContext) -> ControllerParts:
    """Build ``controller = "pd"`` from ``pd.*``."""
    config = scenario.pd
    controller = JointPD(
        context.nominal.n_links,
        scenario.sample_time,
        proportional_gain=config.proportional_gain,
        derivative_gain=config.derivative_gain,
    )
    return ControllerParts(controller)


def build_l1(scenario, context: BuildContext) -> ControllerParts:
    """Build ``controller = "l1"`` from ``l1.*``; a paper-case run adds eq. (12)'s signals."""
    config = scenario.l1
    model = design_model(scenario, context.nominal)
    try:
        if config.poles is None:
            feedback = decoupled_gain(model, config.bandwidth, damping=config.damping)
        else:
            feedback = pole_placement_gain(model, config.poles)
        c2 = low_pass_from_poles(config.c2_poles) if config.unmatched else None
        controller = JointL1Controller(
            model,
            scenario.sample_time,
            feedback=feedback,
            C1=low_pass_from_poles(config.c1_poles),
            C2=c2,
            law=config.law,
            reference_mode=config.reference,
        )
    except ValueError as error:
        raise ScenarioError(f"l1: {error}") from None
    if isinstance(context.disturbance, PaperCaseDisturbance):
        return ControllerParts(controller, post=(partial(ideal_signals, controller),))
    return ControllerParts(controller)


def no_disturbance(scenario, nominal: SnakeParams) -> None:
    """``disturbance.kind = "none"``."""
    return None


def paper_case_disturbance(scenario, nominal: SnakeParams, *, case: int) -> PaperCaseDisturbance:
    """``disturbance.kind = "paper_case<case>"``: the paper's Sec. 4.1 Case 1, 2 or 3."""
    return PaperCaseDisturbance(case, design_model(scenario, nominal))
