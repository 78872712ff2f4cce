"""Declarative scenarios: the schema, the registry, built-in scenarios, and running them."""

from uwsnake.experiments.parts import BuildContext, ControllerParts, RunSetup
from uwsnake.experiments.registry import (
    CONTROLLERS,
    DISTURBANCES,
    GAITS,
    JOINT_CONTROLLERS,
    register_controller,
    unregister_controller,
)
from uwsnake.experiments.scenario import (
    Scenario,
    builtin_names,
    load_scenario,
    run_scenario,
    setup_run,
    simulate_setup,
)
from uwsnake.experiments.schema import SCHEMA, Key, ScenarioError
from uwsnake.experiments.settings import setting

__all__ = [
    "CONTROLLERS",
    "DISTURBANCES",
    "GAITS",
    "JOINT_CONTROLLERS",
    "SCHEMA",
    "BuildContext",
    "ControllerParts",
    "Key",
    "RunSetup",
    "Scenario",
    "ScenarioError",
    "builtin_names",
    "load_scenario",
    "register_controller",
    "run_scenario",
    "setting",
    "setup_run",
    "simulate_setup",
    "unregister_controller",
]
