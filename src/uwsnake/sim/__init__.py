"""The simulation pipeline: components, one sampled-data loop, two executors, the planner."""

from uwsnake._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "Actuators": "uwsnake.sim.actuators",
        "Disturbance": "uwsnake.sim.disturbance",
        "GaussianSensorNoise": "uwsnake.sim.sensors",
        "INTEGRATORS": "uwsnake.sim.integration",
        "Integration": "uwsnake.sim.integration",
        "JointQuantiser": "uwsnake.sim.sensors",
        "JointSensorNoise": "uwsnake.sim.sensors",
        "Result": "uwsnake.sim.result",
        "SampledLoop": "uwsnake.sim.python_loop",
        "Simulation": "uwsnake.sim.simulation",
        "SimulationDiverged": "uwsnake.sim.simulation",
        "compiled_obstacles": "uwsnake.sim.planner",
        "run_many": "uwsnake.sim.planner",
        "run_simulation": "uwsnake.sim.planner",
        "simulate": "uwsnake.sim.planner",
    },
)
