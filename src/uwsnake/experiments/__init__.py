"""Declarative scenarios: the schema, the registry, built-in scenarios, and running them."""

from uwsnake._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "BuildContext": "uwsnake.experiments.parts",
        "CONTROLLERS": "uwsnake.experiments.registry",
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
        "plant_parts": "uwsnake.experiments.assembly",
        "register_controller": "uwsnake.experiments.registry",
        "run_scenario": "uwsnake.experiments.running",
        "setting": "uwsnake.experiments.settings",
        "setup_run": "uwsnake.experiments.assembly",
        "simulate_setup": "uwsnake.experiments.running",
        "unregister_controller": "uwsnake.experiments.registry",
    },
)
