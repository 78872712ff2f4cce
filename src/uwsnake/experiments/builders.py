"""Controller and disturbance builders behind the scenario keys ``controller`` and ``disturbance``.

A builder reads its own table of the scenario (``pd.*``, ``l1.*``, ...) and returns the
controller; it may also set the run's disturbance and add post-processing of the result
(e.g. the ideal signals of paper eq. (12)).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from uwsnake.control.base import Controller
from uwsnake.control.joint_design import (
    DEFAULT_BANDWIDTH,
    DEFAULT_DAMPING,
    decoupled_gain,
    pole_placement_gain,
)
from uwsnake.control.joint_l1 import REFERENCE_MODES, JointL1Controller, low_pass_from_poles
from uwsnake.control.pd import DEFAULT_PD_GAINS, JointPD
from uwsnake.models.full import FullModel
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.params import SnakeParams
from uwsnake.experiments.schema import Key, ScenarioError, register
from uwsnake.sim.paper_cases import PaperCaseDisturbance, ideal_signals
from uwsnake.sim.result import Result
from uwsnake.sim.simulator import Disturbance

__all__ = ["CONTROLLERS", "DISTURBANCES", "JOINT_CONTROLLERS", "RunSetup", "register_controller"]


@dataclass
class RunSetup:
    """Everything :func:`uwsnake.sim.simulate` needs for one scenario.

    Attributes
    ----------
    nominal : SnakeParams
        The robot the controllers are designed with (the plant may depart from it).
    post : list of callable
        ``post(result) -> dict`` of extra signals (N, k) added to the result after the run.
    figures : list of callable
        ``figure(result) -> dict`` of extra figures (name -> Figure) for the run directory.
    metrics : list of callable
        ``metric(result) -> dict`` of extra scalar metrics for ``summary.json``.
    """

    scenario: object
    model: FullModel
    controller: Controller | None
    reference: Callable
    x0: np.ndarray
    disturbance: Disturbance | None = None
    transient: float = 2.0
    nominal: SnakeParams | None = None
    sensor: Callable | None = None
    actuator_efficiency: np.ndarray | None = None
    plant_schedule: Callable | None = None
    post: list = field(default_factory=list)
    figures: list = field(default_factory=list)
    metrics: list = field(default_factory=list)

    def finish(self, result: Result) -> Result:
        """Return ``result`` with the post-processed signals added."""
        signals = dict(result.signals)
        for function in self.post:
            signals.update(function(result))
        return dataclasses.replace(result, signals=signals)


#: Controller builders by scenario name: ``builder(scenario, setup) -> Controller``.
CONTROLLERS: dict[str, Callable] = {}
#: The names in :data:`CONTROLLERS` that are joint (gait-tracking) controllers.
JOINT_CONTROLLERS: list[str] = []
#: Disturbance builders by ``disturbance.kind``: ``builder(scenario, setup) -> Disturbance``.
DISTURBANCES: dict[str, Callable] = {"none": lambda scenario, setup: None}


def register_controller(name: str, builder: Callable, *, joint: bool = True) -> None:
    """Make ``controller = "<name>"`` available in scenarios.

    ``joint=True`` marks a joint (gait-tracking) controller, the family ``uwsnake benchmark``
    compares; direction and guidance controllers that wrap one pass ``joint=False``.
    """
    if name in CONTROLLERS:
        raise ValueError(f"controller {name!r} is registered twice")
    CONTROLLERS[name] = builder
    if joint:
        JOINT_CONTROLLERS.append(name)


def design_model(scenario, setup: RunSetup) -> SimplifiedModel:
    """The simplified design model: the nominal robot at ``design.v_ref``."""
    try:
        return SimplifiedModel(setup.nominal, v_ref=scenario["design.v_ref"])
    except ValueError as error:
        raise ScenarioError(f"design: {error}") from None


def _build_pd(scenario, setup: RunSetup) -> Controller:
    return JointPD(
        setup.model.n_links,
        scenario["sample_time"],
        proportional_gain=scenario["pd.proportional_gain"],
        derivative_gain=scenario["pd.derivative_gain"],
    )


def _build_l1(scenario, setup: RunSetup) -> Controller:
    model = design_model(scenario, setup)
    try:
        poles = scenario["l1.poles"]
        if poles is None:
            feedback = decoupled_gain(model, scenario["l1.bandwidth"], scenario["l1.damping"])
        else:
            feedback = pole_placement_gain(model, poles)
        c2 = low_pass_from_poles(scenario["l1.c2_poles"]) if scenario["l1.unmatched"] else None
        controller = JointL1Controller(
            model,
            scenario["sample_time"],
            feedback=feedback,
            C1=low_pass_from_poles(scenario["l1.c1_poles"]),
            C2=c2,
            law=scenario["l1.law"],
            reference_mode=scenario["l1.reference"],
        )
    except ValueError as error:
        raise ScenarioError(f"l1: {error}") from None
    if isinstance(setup.disturbance, PaperCaseDisturbance):
        setup.post.append(lambda result: ideal_signals(controller, result))
    return controller


def _paper_case(case: int) -> Callable:
    def build(scenario, setup: RunSetup) -> Disturbance:
        return PaperCaseDisturbance(case, design_model(scenario, setup))

    return build


for _case in (1, 2, 3):
    DISTURBANCES[f"paper_case{_case}"] = _paper_case(_case)
register_controller("pd", _build_pd)
register_controller("l1", _build_l1)

register(
    Key(
        "pd.proportional_gain", "float", DEFAULT_PD_GAINS[0], "N m/rad", "PD gain k_p", minimum=0.0
    ),
    Key(
        "pd.derivative_gain", "float", DEFAULT_PD_GAINS[1], "N m s/rad", "PD gain k_d", minimum=0.0
    ),
    Key(
        "disturbance.kind",
        "str",
        "none",
        "-",
        "plant disturbance: none, or the paper's Sec. 4.1 Case 1/2/3 noise on the joints",
        choices=tuple(DISTURBANCES),
    ),
    Key(
        "design.v_ref",
        "float",
        0.2,
        "m/s",
        "forward speed of the simplified design model",
        minimum=0.0,
    ),
    Key(
        "l1.bandwidth",
        "float",
        DEFAULT_BANDWIDTH,
        "rad/s",
        "reference-system natural frequency w",
        positive=True,
    ),
    Key(
        "l1.damping",
        "float",
        DEFAULT_DAMPING,
        "-",
        "reference-system damping ratio zeta",
        positive=True,
    ),
    Key(
        "l1.poles", "vector", None, "rad/s", "real closed-loop poles (2n - 2), instead of w, zeta"
    ),
    Key(
        "l1.c1_poles",
        "vector",
        [-5.0, -15.0],
        "rad/s",
        "poles of C1(s) (unit DC gain); paper: -5, -15",
    ),
    Key(
        "l1.c2_poles",
        "vector",
        [-5.0, -15.0],
        "rad/s",
        "poles of C2(s) (unit DC gain); paper: -5, -15",
    ),
    Key("l1.unmatched", "bool", True, "-", "compensate the unmatched uncertainty (C2 on)"),
    Key("l1.law", "str", "exact", "-", "adaptation law", choices=("exact", "euler")),
    Key("l1.reference", "str", "gait", "-", "r fed to K_g", choices=REFERENCE_MODES),
)

from uwsnake.experiments import baselines as _baselines  # noqa: E402,F401
from uwsnake.experiments import direction as _direction  # noqa: E402,F401
