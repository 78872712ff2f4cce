"""The order of one sample period (SAMPLE_PERIOD), held by all three loops that run it.

docs/sample-period.md: the Python loop against an independent replay of the seven steps, the
compiled loop against the Python loop, and the env's kernel against the replay of a held torque.
"""

from collections import deque

import numpy as np
import pytest

from uwsnake import FullModel, LateralUndulation, SnakeParams
from uwsnake.control import JointPD
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.sim import Actuators, Disturbance, Integration, JointQuantiser, Simulation
from uwsnake.sim.paper_cases import PaperCaseDisturbance
from uwsnake.sim.planner import run_simulation
from uwsnake.sim.simulation import SAMPLE_PERIOD

N = 4
PARAMS = SnakeParams(n_links=N)
MODEL = FullModel(PARAMS)
GAIT = LateralUndulation(N - 1, np.pi / 8, frequency=0.6 * np.pi, phase_shift=np.pi / 4)
T = 0.01
LIMIT, RATE, DELAY, EFFICIENCY = 0.3, 15.0, 0.02, np.array([0.7, 0.85, 1.0])
STAGE = Actuators(torque_limit=LIMIT, rate_limit=RATE, delay=DELAY, efficiency=EFFICIENCY)
RK4 = Integration(integrator="rk4", substeps=1)


class ReadsTheDeliveredTorque(Disturbance):
    """A disturbance whose torque and state rate depend on step 4's output and the true state."""

    def reset(self, model, rng):
        self.layout = model.layout

    def sample(self, t, x, u):
        rate = np.zeros_like(x)
        rate[self.layout.velocity] = 0.05 * np.sum(u) * np.array([1.0, -0.5])
        return 0.2 * u + 0.01 * np.sin(x[: N - 1]), rate


def replay(controller, sensor, disturbance, x, samples):
    """The seven steps of SAMPLE_PERIOD written out, with an actuator stage of its own."""
    previous, transit = np.zeros(N - 1), deque([np.zeros(N - 1)] * round(DELAY / T))
    disturbance.reset(MODEL, None)
    states, recorded = [], []
    for k in range(samples + 1):
        t = k * T
        reference = GAIT(t)  # 1
        measured = sensor(t, x, None)  # 2
        if k == 0:
            controller.reset(t, measured, reference)
        command = controller.update(t, measured, reference)  # 3
        limited = np.clip(
            np.clip(command, -LIMIT, LIMIT), previous - RATE * T, previous + RATE * T
        )
        previous = limited  # 4: saturation, then rate limit, then delay, then efficiency
        transit.append(limited)
        delivered = EFFICIENCY * transit.popleft()
        torque, rate = disturbance.sample(t, x, delivered)  # 5
        states.append(x)  # 6
        recorded.append(limited)
        if k < samples:
            x = MODEL.advance(x, delivered + torque, step=T, state_rate=rate)  # 7
    return np.array(states), np.array(recorded)


def test_the_written_order_has_seven_steps_from_reference_to_plant():
    assert SAMPLE_PERIOD == (
        "reference",
        "sensors",
        "controller",
        "actuators",
        "disturbance",
        "record",
        "plant",
    )


def test_the_python_loop_takes_the_seven_steps_in_order():
    x0 = MODEL.layout.straight(0.1)
    sensor = JointQuantiser(N, 2e-3)
    simulation = Simulation(
        model=MODEL,
        controller=JointPD(N, T),
        reference=GAIT,
        duration=1.0,
        x0=x0,
        actuators=STAGE,
        sensors=(sensor,),
        disturbance=ReadsTheDeliveredTorque(),
        integration=RK4,
    )
    result = run_simulation(simulation)
    states, torques = replay(JointPD(N, T), sensor, ReadsTheDeliveredTorque(), x0, 100)
    assert np.max(np.abs(torques)) == pytest.approx(LIMIT)  # the saturation is active
    np.testing.assert_allclose(result.states, states, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.torques, torques, rtol=0, atol=1e-12)


def test_the_compiled_loop_takes_the_python_loops_steps():
    def run(compiled):
        simulation = Simulation(
            model=MODEL,
            controller=JointPD(N, T),
            reference=GAIT,
            duration=1.0,
            actuators=STAGE,
            disturbance=PaperCaseDisturbance(1, SimplifiedModel(PARAMS)),
            integration=RK4,
            seed=4,
        )
        return run_simulation(simulation, compiled=compiled)

    python, compiled = run(False), run(True)
    assert compiled.metadata["loop"] == "compiled"
    np.testing.assert_allclose(compiled.states, python.states, rtol=0, atol=1e-10)
    np.testing.assert_allclose(compiled.torques, python.torques, rtol=0, atol=1e-10)


def test_the_env_kernel_takes_steps_three_four_and_seven_of_a_held_torque():
    pytest.importorskip("gymnasium")
    from uwsnake.envs.swim import SwimEnv

    env = SwimEnv(SnakeParams(n_links=N), 0.05, torque_limit=0.4)
    env.reset(seed=3)
    x = env._state.copy()
    actions = np.random.default_rng(0).uniform(-1.2, 1.2, (5, N - 1))  # some beyond the limit
    for action in actions:
        env.step(action.astype(np.float32))
        torque = 0.4 * np.clip(action.astype(np.float32).astype(float), -1.0, 1.0)  # 3, 4
        x = MODEL.advance(x, torque, step=0.05 / env.substeps, n_steps=env.substeps)  # 7
        np.testing.assert_allclose(env._state, x, rtol=0, atol=1e-12)
