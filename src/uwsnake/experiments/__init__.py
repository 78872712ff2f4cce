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

from uwsnake._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "BuildContext": "uwsnake.experiments.parts",
        "CONTROLLERS": "uwsnake.experiments.registry",
        "ControllerParts": "uwsnake.experiments.parts",
        "DISTURBANCES": "uwsnake.experiments.registry",
        "GAITS": "uwsnake.experiments.registry",
        "JOINT_CONTROLLERS": "uwsnake.experiments.registry",
        "Key": "uwsnake.experiments.schema",
        "RunSetup": "uwsnake.experiments.parts",
        "SCHEMA": "uwsnake.experiments.schema",
        "Scenario": "uwsnake.experiments.scenario",
        "ScenarioError": "uwsnake.experiments.schema",
        "builtin_names": "uwsnake.experiments.builtin",
        "load_scenario": "uwsnake.experiments.scenario",
        "register_controller": "uwsnake.experiments.registry",
        "run_scenario": "uwsnake.experiments.scenario",
        "setting": "uwsnake.experiments.settings",
        "setup_run": "uwsnake.experiments.scenario",
        "simulate_setup": "uwsnake.experiments.scenario",
        "unregister_controller": "uwsnake.experiments.registry",
    },
)
