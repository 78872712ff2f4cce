"""Scenario builders and keys of the baseline joint controllers (paper Sec. 1 and 4.2).

``controller = "computed_torque" | "mrac" | "sliding_mode"`` with the tables
``computed_torque.*``, ``mrac.*`` and ``sliding_mode.*``. Every builder designs on the
NOMINAL simplified model (:func:`uwsnake.experiments.builders.design_model`: the ``robot``
table at ``design.v_ref``), never on the simulated plant, which may depart from it
(``plant.*``, ``sensor.*``, ``disturbance.*``).
"""

from __future__ import annotations

from uwsnake.control.base import Controller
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
from uwsnake.experiments.builders import RunSetup, design_model, register_controller
from uwsnake.experiments.schema import Key, ScenarioError, register

__all__ = ["BASELINE_CONTROLLERS"]

#: The controller names this module registers.
BASELINE_CONTROLLERS = ("computed_torque", "mrac", "sliding_mode")


def _build_computed_torque(scenario, setup: RunSetup) -> Controller:
    model = design_model(scenario, setup)
    try:
        return ComputedTorqueController(
            model,
            scenario["sample_time"],
            bandwidth=scenario["computed_torque.bandwidth"],
            damping=scenario["computed_torque.damping"],
        )
    except ValueError as error:
        raise ScenarioError(f"computed_torque: {error}") from None


def _build_mrac(scenario, setup: RunSetup) -> Controller:
    model = design_model(scenario, setup)
    try:
        return ModelReferenceAdaptiveController(
            model,
            scenario["sample_time"],
            bandwidth=scenario["mrac.bandwidth"],
            damping=scenario["mrac.damping"],
            state_rate=scenario["mrac.state_rate"],
            reference_rate=scenario["mrac.reference_rate"],
            regressor_rate=scenario["mrac.regressor_rate"],
            q_scale=scenario["mrac.q_scale"],
            leakage=scenario["mrac.leakage"],
            reference_mode=scenario["mrac.reference"],
        )
    except ValueError as error:
        raise ScenarioError(f"mrac: {error}") from None


def _build_sliding_mode(scenario, setup: RunSetup) -> Controller:
    model = design_model(scenario, setup)
    try:
        return SlidingModeController(
            model,
            scenario["sample_time"],
            slope=scenario["sliding_mode.lambda"],
            gain=scenario["sliding_mode.gain"],
            boundary_layer=scenario["sliding_mode.boundary_layer"],
        )
    except ValueError as error:
        raise ScenarioError(f"sliding_mode: {error}") from None


register_controller("computed_torque", _build_computed_torque)
register_controller("mrac", _build_mrac)
register_controller("sliding_mode", _build_sliding_mode)

register(
    Key(
        "computed_torque.bandwidth",
        "float",
        DEFAULT_BANDWIDTH,
        "rad/s",
        "natural frequency w of the imposed error dynamics (K_p = w^2)",
        positive=True,
    ),
    Key(
        "computed_torque.damping",
        "float",
        DEFAULT_DAMPING,
        "-",
        "damping ratio zeta of the imposed error dynamics (K_d = 2 zeta w)",
        positive=True,
    ),
    Key(
        "mrac.bandwidth",
        "float",
        DEFAULT_BANDWIDTH,
        "rad/s",
        "reference-model natural frequency w (the L1's A_m)",
        positive=True,
    ),
    Key(
        "mrac.damping",
        "float",
        DEFAULT_DAMPING,
        "-",
        "reference-model damping ratio zeta",
        positive=True,
    ),
    Key(
        "mrac.state_rate",
        "float",
        DEFAULT_MRAC_RATES[0],
        "SI",
        "adaptation rate gamma_x of K_x (0 freezes it)",
        minimum=0.0,
    ),
    Key(
        "mrac.reference_rate",
        "float",
        DEFAULT_MRAC_RATES[1],
        "SI",
        "adaptation rate gamma_r of K_r (0 freezes it)",
        minimum=0.0,
    ),
    Key(
        "mrac.regressor_rate",
        "float",
        DEFAULT_MRAC_RATES[2],
        "1/s^3",
        "adaptation rate gamma_theta of Theta (bias, quadratic drag; 0 freezes it)",
        minimum=0.0,
    ),
    Key(
        "mrac.q_scale",
        "float",
        1.0,
        "-",
        "q of the Lyapunov weight Q = q blkdiag(w^2 J1^2, J1^2)",
        positive=True,
    ),
    Key(
        "mrac.leakage",
        "float",
        DEFAULT_LEAKAGE,
        "1/s",
        "sigma-modification rate towards the nominal gains (0: none)",
        minimum=0.0,
    ),
    Key(
        "mrac.reference",
        "str",
        "inverse",
        "-",
        "r fed to the reference model (inverse: x_m follows the gait; gait: the L1's)",
        choices=MRAC_REFERENCE_MODES,
    ),
    Key(
        "sliding_mode.lambda",
        "float",
        DEFAULT_SLIDING_SLOPE,
        "1/s",
        "slope lambda of the sliding surface s = de + lambda e",
        positive=True,
    ),
    Key(
        "sliding_mode.gain",
        "float",
        DEFAULT_SLIDING_GAIN,
        "rad/s^2",
        "switching gain k (must exceed the matched uncertainty bound)",
        positive=True,
    ),
    Key(
        "sliding_mode.boundary_layer",
        "float",
        DEFAULT_BOUNDARY_LAYER,
        "rad/s",
        "boundary-layer width phi_b of sat(s / phi_b)",
        positive=True,
    ),
)
