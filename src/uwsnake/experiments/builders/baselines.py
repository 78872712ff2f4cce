"""Sections and builders of the baseline joint controllers (paper Sec. 1 and 4.2).

``controller = "computed_torque" | "mrac" | "sliding_mode"`` with the tables
``computed_torque.*``, ``mrac.*`` and ``sliding_mode.*``. Every builder designs on the
NOMINAL simplified model (:func:`uwsnake.experiments.builders.joint.design_model`: the ``robot``
table at ``design.v_ref``), never on the simulated plant, which may depart from it
(``plant.*``, ``sensor.*``, ``disturbance.*``).
"""

from __future__ import annotations

from dataclasses import dataclass

from uwsnake.control.computed_torque import ComputedTorqueController
from uwsnake.control.joint_design import DEFAULT_BANDWIDTH, DEFAULT_DAMPING
from uwsnake.control.mrac import (
    DEFAULT_LEAKAGE,
    DEFAULT_MRAC_RATES,
    MRAC_REFERENCE_MODES,
    ModelReferenceAdaptiveController,
)
from uwsnake.control.sliding_mode import (
    DEFAULT_BOUNDARY_LAYER,
    DEFAULT_SLIDING_GAIN,
    DEFAULT_SLIDING_SLOPE,
    SlidingModeController,
)
from uwsnake.experiments.builders.joint import (
    DESIGN_KEYS,
    actuator_model,
    actuator_model_setting,
    component_error,
    design_model,
)
from uwsnake.experiments.parts import BuildContext, ControllerParts
from uwsnake.experiments.settings import attributes_doc, setting
from uwsnake.validation import MAX_SCALE

__all__ = [
    "ComputedTorqueConfig",
    "MRACConfig",
    "SlidingModeConfig",
    "build_computed_torque",
    "build_mrac",
    "build_sliding_mode",
]


@dataclass(frozen=True)
class ComputedTorqueConfig:
    """``computed_torque.*``: feedback linearisation of the design model."""

    bandwidth: float = setting(
        DEFAULT_BANDWIDTH,
        "rad/s",
        doc="natural frequency w of the imposed error dynamics (K_p = w^2)",
        positive=True,
    )
    damping: float = setting(
        DEFAULT_DAMPING,
        "-",
        doc="damping ratio zeta of the imposed error dynamics (K_d = 2 zeta w)",
        positive=True,
        maximum=MAX_SCALE,  # K_d = 2 zeta w stays finite
    )
    actuator_model: bool = actuator_model_setting("the law itself is static")


ComputedTorqueConfig.__doc__ = (ComputedTorqueConfig.__doc__ or "") + attributes_doc(
    ComputedTorqueConfig
)


@dataclass(frozen=True)
class MRACConfig:
    """``mrac.*``: the Lyapunov model-reference adaptive controller."""

    bandwidth: float = setting(
        DEFAULT_BANDWIDTH,
        "rad/s",
        doc="reference-model natural frequency w (the L1's A_m)",
        positive=True,
    )
    damping: float = setting(
        DEFAULT_DAMPING,
        "-",
        doc="reference-model damping ratio zeta",
        positive=True,
        maximum=MAX_SCALE,
    )
    state_rate: float = setting(
        DEFAULT_MRAC_RATES[0],
        "SI",
        doc="adaptation rate gamma_x of K_x (0 freezes it)",
        minimum=0.0,
    )
    reference_rate: float = setting(
        DEFAULT_MRAC_RATES[1],
        "SI",
        doc="adaptation rate gamma_r of K_r (0 freezes it)",
        minimum=0.0,
    )
    regressor_rate: float = setting(
        DEFAULT_MRAC_RATES[2],
        "1/s^3",
        doc="adaptation rate gamma_theta of Theta (bias, quadratic drag; 0 freezes it)",
        minimum=0.0,
    )
    q_scale: float = setting(
        1.0,
        "-",
        doc="q of the Lyapunov weight Q = q blkdiag(w^2 J1^2, J1^2)",
        positive=True,
        maximum=MAX_SCALE,
    )
    leakage: float = setting(
        DEFAULT_LEAKAGE,
        "1/s",
        doc="sigma-modification rate towards the nominal gains (0: none)",
        minimum=0.0,
    )
    reference: str = setting(
        "inverse",
        "-",
        doc="r fed to the reference model (inverse: x_m follows the gait; gait: the L1's)",
        choices=MRAC_REFERENCE_MODES,
    )
    actuator_model: bool = actuator_model_setting(
        "the reference model is driven by the deficit (no windup of the gains)"
    )


MRACConfig.__doc__ = (MRACConfig.__doc__ or "") + attributes_doc(MRACConfig)


@dataclass(frozen=True)
class SlidingModeConfig:
    """``sliding_mode.*``: boundary-layer sliding-mode control."""

    slope: float = setting(
        DEFAULT_SLIDING_SLOPE,
        "1/s",
        doc="slope lambda of the sliding surface s = de + lambda e",
        key="lambda",
        positive=True,
    )
    gain: float = setting(
        DEFAULT_SLIDING_GAIN,
        "rad/s^2",
        doc="switching gain k (must exceed the matched uncertainty bound)",
        positive=True,
    )
    boundary_layer: float = setting(
        DEFAULT_BOUNDARY_LAYER,
        "rad/s",
        doc="boundary-layer width phi_b of sat(s / phi_b)",
        positive=True,
    )
    actuator_model: bool = actuator_model_setting("the law itself is static")


SlidingModeConfig.__doc__ = (SlidingModeConfig.__doc__ or "") + attributes_doc(SlidingModeConfig)


#: Constructor arguments whose scenario key is not ``<table>.<argument>``.
_KEYS = {"slope": "lambda", "reference_mode": "reference"}


def _build_joint_controller(
    name: str, controller_class: type, scenario, context: BuildContext, **options: object
) -> ControllerParts:
    """``controller_class(model, sample_time, **options)`` on the design model, errors named."""
    model = design_model(scenario, context.nominal)
    enabled = getattr(scenario, name).actuator_model
    try:
        controller = controller_class(
            model,
            scenario.sample_time,
            actuators=actuator_model(scenario, model.n - 1, enabled=enabled),
            **options,
        )
    except ValueError as error:
        keys = {option: f"{name}.{_KEYS.get(option, option)}" for option in options}
        raise component_error(
            scenario,
            error,
            section=name,
            keys={**keys, "sample_time": "sample_time"},
            feeds=(f"{name}.", *DESIGN_KEYS),
        ) from None
    return ControllerParts(controller)


def build_computed_torque(scenario, context: BuildContext) -> ControllerParts:
    """Build ``controller = "computed_torque"`` from ``computed_torque.*``.

    Parameters
    ----------
    scenario : Scenario
        The scenario; the builder reads its own table.
    context : BuildContext
        The plant, the design robot, the gait and the disturbance built before it.

    Returns
    -------
    ControllerParts
        The controller, designed on the nominal simplified model; no other part.
    """
    config = scenario.computed_torque
    return _build_joint_controller(
        "computed_torque",
        ComputedTorqueController,
        scenario,
        context,
        bandwidth=config.bandwidth,
        damping=config.damping,
    )


def build_mrac(scenario, context: BuildContext) -> ControllerParts:
    """Build ``controller = "mrac"`` from ``mrac.*``.

    Parameters
    ----------
    scenario : Scenario
        The scenario; the builder reads its own table.
    context : BuildContext
        The plant, the design robot, the gait and the disturbance built before it.

    Returns
    -------
    ControllerParts
        The controller, designed on the nominal simplified model; no other part.
    """
    config = scenario.mrac
    return _build_joint_controller(
        "mrac",
        ModelReferenceAdaptiveController,
        scenario,
        context,
        bandwidth=config.bandwidth,
        damping=config.damping,
        state_rate=config.state_rate,
        reference_rate=config.reference_rate,
        regressor_rate=config.regressor_rate,
        q_scale=config.q_scale,
        leakage=config.leakage,
        reference_mode=config.reference,
    )


def build_sliding_mode(scenario, context: BuildContext) -> ControllerParts:
    """Build ``controller = "sliding_mode"`` from ``sliding_mode.*``.

    Parameters
    ----------
    scenario : Scenario
        The scenario; the builder reads its own table.
    context : BuildContext
        The plant, the design robot, the gait and the disturbance built before it.

    Returns
    -------
    ControllerParts
        The controller, designed on the nominal simplified model; no other part.
    """
    config = scenario.sliding_mode
    return _build_joint_controller(
        "sliding_mode",
        SlidingModeController,
        scenario,
        context,
        slope=config.slope,
        gain=config.gain,
        boundary_layer=config.boundary_layer,
    )
