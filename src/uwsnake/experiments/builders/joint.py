"""Builders of the PD and joint L1 controllers (``pd.*``, ``l1.*``) and of the disturbances.

Each builder is a pure function of the scenario and the
:class:`~uwsnake.experiments.parts.BuildContext`: a controller builder returns
:class:`~uwsnake.experiments.parts.ControllerParts`, a disturbance builder
``build(scenario, nominal) -> Disturbance | None``. Every model-based builder designs on the
NOMINAL simplified model (:func:`design_model`: the ``robot`` table at ``design.v_ref``),
never on the simulated plant, which may depart from it.
"""

from __future__ import annotations

import dataclasses
import re
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from functools import partial

from uwsnake.control.actuator_model import ActuatorModel
from uwsnake.control.input_gain import InputGainDesign, integrator_filter
from uwsnake.control.joint_design import (
    DEFAULT_BANDWIDTH,
    DEFAULT_DAMPING,
    decoupled_gain,
    pole_placement_gain,
)
from uwsnake.control.joint_l1 import (
    GAIT_TRACKING_GAIN,
    REFERENCE_MODES,
    JointL1Controller,
    low_pass_from_poles,
)
from uwsnake.control.pd import DEFAULT_PD_GAINS, JointPD
from uwsnake.experiments.parts import BuildContext, ControllerParts
from uwsnake.experiments.settings import ScenarioError, attributes_doc, setting
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.params import SnakeParams
from uwsnake.sim.paper_cases import PaperCaseDisturbance, ideal_signals
from uwsnake.validation import MAX_SCALE

__all__ = [
    "L1Config",
    "L1TrackingConfig",
    "PDConfig",
    "actuator_model",
    "actuator_model_setting",
    "build_l1",
    "build_pd",
    "component_error",
    "design_model",
    "no_disturbance",
    "paper_case_disturbance",
]


@dataclass(frozen=True)
class PDConfig:
    """``pd.*``: decentralised PD joint control (:class:`~uwsnake.control.pd.JointPD`).

    Attributes
    ----------
    proportional_gain : float
        PD gain k_p [N m/rad]; default 1.5.
    derivative_gain : float
        PD gain k_d [N m s/rad]; default 0.05.
    """

    proportional_gain: float = setting(
        DEFAULT_PD_GAINS[0], "N m/rad", doc="PD gain k_p", minimum=0.0
    )
    derivative_gain: float = setting(
        DEFAULT_PD_GAINS[1], "N m s/rad", doc="PD gain k_d", minimum=0.0
    )


def actuator_model_setting(effect: str):
    """The ``<section>.actuator_model`` field: the controller knows its actuators (``effect``).

    Parameters
    ----------
    effect : str
        What the design does with the actuators, the end of the key's doc.

    Returns
    -------
    dataclasses.Field
        A :func:`~uwsnake.experiments.settings.setting` of a bool, default True.
    """
    return setting(
        True,
        "-",
        doc=f"design with the actuators of simulation.torque_limit, torque_rate_limit and "
        f"actuator_delay: commands allocated into their box; {effect}",
    )


#: ``l1.architecture``: the paper's fixed filters, or the unknown input-gain form.
ARCHITECTURES = ("filter", "input_gain")


@dataclass(frozen=True)
class L1Config:
    """``l1.*``: the joint L1 adaptive controller (paper Sec. 3.1)."""

    bandwidth: float = setting(
        DEFAULT_BANDWIDTH, "rad/s", doc="reference-system natural frequency w", positive=True
    )
    damping: float = setting(
        DEFAULT_DAMPING,
        "-",
        doc="reference-system damping ratio zeta",
        positive=True,
        maximum=MAX_SCALE,
    )
    poles: tuple[float, ...] | None = setting(
        None, "rad/s", doc="real closed-loop poles (2n - 2), instead of w, zeta"
    )
    c1_poles: tuple[float, ...] = setting(
        (-5.0, -15.0), "rad/s", doc="poles of C1(s) (unit DC gain); paper: -5, -15"
    )
    c2_poles: tuple[float, ...] = setting(
        (-5.0, -15.0), "rad/s", doc="poles of C2(s) (unit DC gain); paper: -5, -15"
    )
    unmatched: bool = setting(True, "-", doc="compensate the unmatched uncertainty (C2 on)")
    law: str = setting("exact", "-", doc="adaptation law", choices=("exact", "euler"))
    reference: str = setting("gait", "-", doc="r fed to K_g", choices=REFERENCE_MODES)
    architecture: str = setting(
        "filter",
        "-",
        doc="filter: the paper's fixed C1, C2; input_gain: u = -K D(s) eta_hat, "
        "C = omega K D / (1 + omega K D) for the unknown input gain omega",
        choices=ARCHITECTURES,
    )
    filter_gain: float = setting(
        GAIT_TRACKING_GAIN, "rad/s", doc="K of u = -K D(s) eta_hat (input_gain)", positive=True
    )
    d_poles: tuple[float, ...] = setting(
        (), "rad/s", doc="poles of D(s) besides its integrator (input_gain; none: D = 1/s)"
    )
    input_gain_set: tuple[float, ...] = setting(
        (0.5, 1.0),
        "-",
        doc="[omega_l, omega_u] of each joint's input gain (input_gain; nominal 1)",
        size=2,
    )
    actuator_model: bool = actuator_model_setting(
        "the predictor sees the torque the actuators deliver"
    )


L1Config.__doc__ = (L1Config.__doc__ or "") + attributes_doc(L1Config)


def _with_defaults(config: type, name: str, doc: str, **defaults: object) -> type:
    """``config`` as a new frozen dataclass ``name`` whose fields have other ``defaults``."""
    hints = typing.get_type_hints(config)
    fields = [
        (
            item.name,
            hints[item.name],
            dataclasses.field(
                default=defaults.pop(item.name, item.default), metadata=item.metadata
            ),
        )
        for item in dataclasses.fields(config)
    ]
    if defaults:
        raise ValueError(f"{sorted(defaults)} are not fields of {config.__name__}")
    made = dataclasses.make_dataclass(name, fields, frozen=True)
    made.__module__ = __name__
    made.__doc__ = doc + attributes_doc(made)
    return made


#: ``l1_tracking.*``: the joint L1 controller in its gait-tracking configuration (the
#: ``l1.*`` keys with other defaults, chosen in docs/controllers.md).
L1TrackingConfig = _with_defaults(
    L1Config,
    "L1TrackingConfig",
    "``l1_tracking.*``: the joint L1 controller configured to track the gait itself.",
    architecture="input_gain",
    reference="inverse_hold",
)


#: The keys every model-based design depends on (prefixes of dotted paths).
DESIGN_KEYS = ("robot.", "design.", "sample_time")


def component_error(
    scenario,
    error: ValueError,
    *,
    section: str,
    keys: Mapping[str, str] | None = None,
    feeds: tuple[str, ...] = (),
) -> ScenarioError:
    """Return ``error`` of a component built from ``scenario`` in the scenario's terms.

    A message that starts with a constructor argument (``"poles=..."`` or ``"poles has
    ..."``, the format of :mod:`uwsnake.validation`) that ``keys`` maps to a scenario key
    starts with that key instead (``"l1.c1_poles=..."``). Any other message (a derived
    constraint) is prefixed with ``section`` and followed by the keys the scenario sets
    among ``feeds`` (dotted-path prefixes), the candidates for its cause.

    Parameters
    ----------
    scenario : Scenario
        The scenario the component was built from.
    error : ValueError
        What the constructor raised.
    section : str
        The table (or key) the component is configured by, e.g. ``"l1"``.
    keys : mapping of str to str, optional
        Constructor argument -> scenario key (e.g. ``{"poles": "l1.c1_poles"}``).
    feeds : tuple of str
        Prefixes of the keys the component depends on, e.g. ``("l1.", "robot.")``.

    Returns
    -------
    ScenarioError
        The error to raise (``from None``), its message in scenario keys.
    """
    text = str(error)
    name = re.match(r"[A-Za-z_]\w*", text)
    after = text[name.end() : name.end() + 1] if name else ""
    if keys and name and name.group() in keys and after in ("=", " "):
        return ScenarioError(keys[name.group()] + text[name.end() :])
    given = [
        f"{path}={scenario[path]!r}"
        for path in sorted(scenario.explicit)
        if path.startswith(feeds)
    ]
    cause = f" (it depends on the scenario's {', '.join(given)})" if given else ""
    return ScenarioError(f"{section}: {text}{cause}")


def design_model(scenario, nominal: SnakeParams) -> SimplifiedModel:
    """Return the simplified design model: the nominal robot at ``design.v_ref``.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    nominal : SnakeParams
        The design robot.

    Returns
    -------
    SimplifiedModel
        The :class:`~uwsnake.models.simplified.SimplifiedModel` every design uses.

    Raises
    ------
    ScenarioError
        If the model refuses the robot or ``design.v_ref``.
    """
    try:
        return SimplifiedModel(nominal, v_ref=scenario.design.v_ref)
    except ValueError as error:
        raise component_error(
            scenario, error, section="design", keys={"v_ref": "design.v_ref"}, feeds=DESIGN_KEYS
        ) from None


def build_pd(scenario, context: BuildContext) -> ControllerParts:
    """Build ``controller = "pd"`` from ``pd.*``.

    Parameters
    ----------
    scenario : Scenario
        The scenario; the builder reads its own table.
    context : BuildContext
        The plant, the design robot, the gait and the disturbance built before it.

    Returns
    -------
    ControllerParts
        The controller (:class:`~uwsnake.control.pd.JointPD`); no other part.
    """
    config = scenario.pd
    try:
        controller = JointPD(
            context.nominal.n_links,
            scenario.sample_time,
            proportional_gain=config.proportional_gain,
            derivative_gain=config.derivative_gain,
        )
    except ValueError as error:
        keys = {name: f"pd.{name}" for name in ("proportional_gain", "derivative_gain")}
        raise component_error(
            scenario, error, section="pd", keys={**keys, "sample_time": "sample_time"}
        ) from None
    return ControllerParts(controller)


def _low_pass(scenario, key: str, section: str):
    try:
        return low_pass_from_poles(scenario[key])
    except ValueError as error:
        raise component_error(scenario, error, section=section, keys={"poles": key}) from None


def _filters(scenario, section: str) -> dict:
    """The filter arguments of :class:`JointL1Controller` for ``<section>.architecture``."""
    config = getattr(scenario, section)
    if config.architecture == "filter":
        c1 = _low_pass(scenario, f"{section}.c1_poles", section)
        c2 = _low_pass(scenario, f"{section}.c2_poles", section) if config.unmatched else None
        return {"C1": c1, "C2": c2}
    try:
        design = InputGainDesign(
            config.filter_gain,
            D=integrator_filter(config.d_poles),
            gain_set=config.input_gain_set,
        )
    except ValueError as error:
        keys = {"gain": f"{section}.filter_gain", "poles": f"{section}.d_poles"}
        raise component_error(
            scenario, error, section=section, keys=keys, feeds=(f"{section}.",)
        ) from None
    return {"input_gain": design} if config.unmatched else {"input_gain": design, "C2": None}


def actuator_model(scenario, n_joints: int, *, enabled: bool = True) -> ActuatorModel | None:
    """The actuators of the ``simulation`` table as a controller's design input.

    None when not ``enabled`` (``<section>.actuator_model = false``) or when they change
    nothing (no limit, no delay).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    n_joints : int
        Number of joints n - 1.
    enabled : bool
        Keyword-only. The section's ``actuator_model`` key.

    Returns
    -------
    ActuatorModel or None
        The :class:`~uwsnake.control.actuator_model.ActuatorModel` of the limits and delay.
    """
    simulation = scenario.simulation
    limits = (simulation.torque_limit, simulation.torque_rate_limit, simulation.actuator_delay)
    if not enabled or limits == (None, None, 0.0):
        return None
    return ActuatorModel(
        n_joints,
        scenario.sample_time,
        torque_limit=simulation.torque_limit,
        rate_limit=simulation.torque_rate_limit,
        delay=simulation.actuator_delay,
    )


def build_l1(scenario, context: BuildContext, *, section: str = "l1") -> ControllerParts:
    """Build ``controller = "l1"`` from ``l1.*`` (or another ``section`` of the same keys).

    A paper-case run adds eq. (12)'s signals.

    Parameters
    ----------
    scenario : Scenario
        The scenario; the builder reads its own table.
    context : BuildContext
        The plant, the design robot, the gait and the disturbance built before it.
    section : str
        Keyword-only. The table of the keys (``l1`` or ``l1_tracking``).

    Returns
    -------
    ControllerParts
        The :class:`~uwsnake.control.joint_l1.JointL1Controller`, with the ideal signals of
        eq. (12) as post-processing on a paper-case run.
    """
    config = getattr(scenario, section)
    model = design_model(scenario, context.nominal)
    filters = _filters(scenario, section)
    try:
        if config.poles is None:
            feedback = decoupled_gain(model, config.bandwidth, damping=config.damping)
        else:
            feedback = pole_placement_gain(model, config.poles)
        controller = JointL1Controller(
            model,
            scenario.sample_time,
            feedback=feedback,
            law=config.law,
            reference_mode=config.reference,
            actuators=actuator_model(scenario, model.n - 1, enabled=config.actuator_model),
            **filters,
        )
    except ValueError as error:
        keys = {name: f"{section}.{name}" for name in ("bandwidth", "damping", "poles", "law")}
        keys.update(reference_mode=f"{section}.reference", sample_time="sample_time")
        raise component_error(
            scenario, error, section=section, keys=keys, feeds=(f"{section}.", *DESIGN_KEYS)
        ) from None
    if isinstance(context.disturbance, PaperCaseDisturbance):
        return ControllerParts(controller, post=(partial(ideal_signals, controller),))
    return ControllerParts(controller)


def no_disturbance(scenario, nominal: SnakeParams) -> None:
    """``disturbance.kind = "none"``.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    nominal : SnakeParams
        The design robot (unused).
    """
    return None


def paper_case_disturbance(scenario, nominal: SnakeParams, *, case: int) -> PaperCaseDisturbance:
    """``disturbance.kind = "paper_case<case>"``: the paper's Sec. 4.1 Case 1, 2 or 3.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    nominal : SnakeParams
        The design robot, whose simplified model the disturbance is written in.
    case : int
        Keyword-only. 1, 2 or 3.

    Returns
    -------
    PaperCaseDisturbance
        The :class:`~uwsnake.sim.paper_cases.PaperCaseDisturbance` of ``case``.
    """
    return PaperCaseDisturbance(case, design_model(scenario, nominal))
