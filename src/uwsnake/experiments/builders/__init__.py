"""The scenario builders: one module per family of controllers.

- :mod:`~uwsnake.experiments.builders.joint`: PD and joint L1 (``pd.*``, ``l1.*``,
  ``l1_tracking.*``), the disturbances, and the design model they share;
- :mod:`~uwsnake.experiments.builders.baselines`: computed torque, MRAC, sliding mode;
- :mod:`~uwsnake.experiments.builders.direction`: orientation, heading and LOS controllers,
  which wrap a joint controller (not :mod:`uwsnake.analysis.direction`, the metrics).

Each builder is ``build(scenario, context) -> ControllerParts``; the registry
(:mod:`uwsnake.experiments.registry`) lists them. The names this package held when it was one
module (``uwsnake.experiments.builders.PDConfig``) still load, with a DeprecationWarning.
"""

from uwsnake._lazy import moved_exports

_JOINT = "uwsnake.experiments.builders.joint"
__getattr__, __dir__ = moved_exports(
    __name__,
    dict.fromkeys(
        (
            "ARCHITECTURES",
            "DESIGN_KEYS",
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
        ),
        _JOINT,
    ),
)
__all__: list[str] = []
