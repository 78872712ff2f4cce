"""Declarative scenarios: the schema, the registry, built-in scenarios, and running them."""

from uwsnake._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "BuildContext": "uwsnake.experiments.parts",
        "CONTROLLERS": "uwsnake.experiments.registry",
        "Design": "uwsnake.experiments.sweep.design",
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
        "load_sweep": "uwsnake.experiments.sweep.table",
        "parse_factor": "uwsnake.experiments.sweep.design",
        "register_controller": "uwsnake.experiments.registry",
        "run_scenario": "uwsnake.experiments.scenario",
        "run_sweep": "uwsnake.experiments.sweep.run",
        "setting": "uwsnake.experiments.settings",
        "setup_run": "uwsnake.experiments.scenario",
        "simulate_setup": "uwsnake.experiments.scenario",
        "unregister_controller": "uwsnake.experiments.registry",
    },
)
