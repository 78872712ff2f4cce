"""Declarative scenarios: the schema, the registry, built-in scenarios, and running them.

Examples
--------
A scenario is loaded by name (or from a TOML file), changed key by key (each key checked
against the schema) and run:

>>> from uwsnake.experiments import load_scenario, run_scenario
>>> scenario = load_scenario("paper-case3").with_overrides(["duration=1.0", "seed=3"])
>>> scenario.controller, scenario.duration, scenario.seed
('l1', 1.0, 3)
>>> result = run_scenario(scenario)
>>> {"y_id", "sigma_hat_m", "sigma_hat_um"} <= set(result.signals)  # eq. (12), the estimates
True
>>> scenario.with_overrides({"l1.no_such_key": 1.0})
Traceback (most recent call last):
    ...
uwsnake.experiments.settings.ScenarioError: ...
"""

from typing import TYPE_CHECKING

from uwsnake._lazy import lazy_exports

if TYPE_CHECKING:  # what a type checker reads; at run time the names load lazily
    from uwsnake.experiments.assembly import plant_parts as plant_parts
    from uwsnake.experiments.assembly import setup_run as setup_run
    from uwsnake.experiments.builtin import builtin_names as builtin_names
    from uwsnake.experiments.parts import BuildContext as BuildContext
    from uwsnake.experiments.parts import ControllerParts as ControllerParts
    from uwsnake.experiments.parts import PlantParts as PlantParts
    from uwsnake.experiments.parts import RunSetup as RunSetup
    from uwsnake.experiments.registry import CONTROLLERS as CONTROLLERS
    from uwsnake.experiments.registry import DISTURBANCES as DISTURBANCES
    from uwsnake.experiments.registry import GAITS as GAITS
    from uwsnake.experiments.registry import JOINT_CONTROLLERS as JOINT_CONTROLLERS
    from uwsnake.experiments.registry import register_controller as register_controller
    from uwsnake.experiments.registry import unregister_controller as unregister_controller
    from uwsnake.experiments.running import run_scenario as run_scenario
    from uwsnake.experiments.running import simulate_setup as simulate_setup
    from uwsnake.experiments.scenario import Scenario as Scenario
    from uwsnake.experiments.scenario import load_scenario as load_scenario
    from uwsnake.experiments.schema import SCHEMA as SCHEMA
    from uwsnake.experiments.schema import Key as Key
    from uwsnake.experiments.schema import ScenarioError as ScenarioError
    from uwsnake.experiments.settings import setting as setting
    from uwsnake.experiments.sweep.design import Design as Design
    from uwsnake.experiments.sweep.design import parse_factor as parse_factor
    from uwsnake.experiments.sweep.run import run_sweep as run_sweep
    from uwsnake.experiments.sweep.table import load_sweep as load_sweep

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "BuildContext": "uwsnake.experiments.parts",
        "CONTROLLERS": "uwsnake.experiments.registry",
        "Design": "uwsnake.experiments.sweep.design",
        "ControllerParts": "uwsnake.experiments.parts",
        "DISTURBANCES": "uwsnake.experiments.registry",
        "GAITS": "uwsnake.experiments.registry",
        "PlantParts": "uwsnake.experiments.parts",
        "JOINT_CONTROLLERS": "uwsnake.experiments.registry",
        "Key": "uwsnake.experiments.schema",
        "RunSetup": "uwsnake.experiments.parts",
        "SCHEMA": "uwsnake.experiments.schema",
        "Scenario": "uwsnake.experiments.scenario",
        "ScenarioError": "uwsnake.experiments.schema",
        "builtin_names": "uwsnake.experiments.builtin",
        "load_scenario": "uwsnake.experiments.scenario",
        "load_sweep": "uwsnake.experiments.sweep.table",
        "parse_factor": "uwsnake.experiments.sweep.design",
        "plant_parts": "uwsnake.experiments.assembly",
        "register_controller": "uwsnake.experiments.registry",
        "run_scenario": "uwsnake.experiments.running",
        "run_sweep": "uwsnake.experiments.sweep.run",
        "setting": "uwsnake.experiments.settings",
        "setup_run": "uwsnake.experiments.assembly",
        "simulate_setup": "uwsnake.experiments.running",
        "unregister_controller": "uwsnake.experiments.registry",
    },
)
