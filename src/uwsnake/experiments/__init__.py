"""Declarative scenarios: the schema, built-in scenarios, and running them."""

from uwsnake.experiments.builders import (
    CONTROLLERS,
    DISTURBANCES,
    JOINT_CONTROLLERS,
    RunSetup,
    register_controller,
)
from uwsnake.experiments.scenario import (
    Scenario,
    builtin_names,
    load_scenario,
    run_scenario,
    setup_run,
    simulate_setup,
)
from uwsnake.experiments.schema import SCHEMA, Key, ScenarioError, register

__all__ = [
    "CONTROLLERS",
    "DISTURBANCES",
    "JOINT_CONTROLLERS",
    "SCHEMA",
    "Key",
    "RunSetup",
    "Scenario",
    "ScenarioError",
    "builtin_names",
    "load_scenario",
    "register",
    "register_controller",
    "run_scenario",
    "setup_run",
    "simulate_setup",
]
