"""The simulation pipeline: components, one sampled-data loop, two executors, the planner."""

from uwsnake.sim.actuators import Actuators
from uwsnake.sim.disturbance import Disturbance
from uwsnake.sim.planner import compiled_obstacles, run_many, run_simulation, simulate
from uwsnake.sim.python_loop import SampledLoop
from uwsnake.sim.result import Result
from uwsnake.sim.sensors import GaussianSensorNoise, JointQuantiser, JointSensorNoise
from uwsnake.sim.simulation import INTEGRATORS, Simulation, SimulationDiverged

__all__ = [
    "INTEGRATORS",
    "Actuators",
    "Disturbance",
    "GaussianSensorNoise",
    "JointQuantiser",
    "JointSensorNoise",
    "Result",
    "SampledLoop",
    "Simulation",
    "SimulationDiverged",
    "compiled_obstacles",
    "run_many",
    "run_simulation",
    "simulate",
]
