"""The simulation pipeline: components, one sampled-data loop, two executors, the planner."""

from typing import TYPE_CHECKING

from uwsnake._lazy import lazy_exports

if TYPE_CHECKING:  # what a type checker reads; at run time the names load lazily
    from uwsnake.sim.actuators import Actuators as Actuators
    from uwsnake.sim.disturbance import Disturbance as Disturbance
    from uwsnake.sim.integration import INTEGRATORS as INTEGRATORS
    from uwsnake.sim.integration import Integration as Integration
    from uwsnake.sim.planner import compiled_obstacles as compiled_obstacles
    from uwsnake.sim.planner import run_many as run_many
    from uwsnake.sim.planner import run_simulation as run_simulation
    from uwsnake.sim.planner import simulate as simulate
    from uwsnake.sim.python_loop import SampledLoop as SampledLoop
    from uwsnake.sim.result import Result as Result
    from uwsnake.sim.sensors import GaussianSensorNoise as GaussianSensorNoise
    from uwsnake.sim.sensors import JointQuantiser as JointQuantiser
    from uwsnake.sim.sensors import JointSensorNoise as JointSensorNoise
    from uwsnake.sim.simulation import Simulation as Simulation
    from uwsnake.sim.simulation import SimulationDiverged as SimulationDiverged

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
