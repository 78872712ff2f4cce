"""The simulation pipeline: one specification of the sampled-data loop; executors kept to it."""

import numpy as np
import pytest

from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
from uwsnake.control import JointL1Controller, JointPD
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.sim import (
    Actuators,
    Integration,
    JointQuantiser,
    SampledLoop,
    Simulation,
    compiled_obstacles,
    run_many,
)
from uwsnake.sim._batch_runs import simulate_batch

PARAMS = SnakeParams.paper()
MODEL = FullModel(PARAMS)
GAIT = LateralUndulation(8, np.pi / 8, frequency=0.6 * np.pi, phase_shift=np.pi / 4)
STAGE = Actuators(torque_limit=0.4, rate_limit=20.0, delay=0.02, efficiency=np.linspace(0.6, 1, 8))


def independent_replay(result, actuators: Actuators, sample_time: float) -> np.ndarray:
    """The specification, written out: the plant receives efficiency * (torque d samples ago)."""
    delay = round(actuators.delay / sample_time)
    x = result.states[0]
    states = [x]
    for k in range(len(result.time) - 1):
        delivered = result.torques[k - delay] if k >= delay else np.zeros(8)
        x = MODEL.advance(x, actuators.efficiency * delivered, step=sample_time)
        states.append(x)
    return np.array(states)


@pytest.mark.parametrize("compiled", [False, True])
def test_each_executor_keeps_the_actuator_specification(compiled):
    result = simulate(
        MODEL,
        JointPD(9, 0.01),
        GAIT,
        duration=2.0,
        actuators=STAGE,
        integration=Integration(integrator="rk4"),
        compiled=compiled,
    )
    assert result.metadata["loop"] == ("compiled" if compiled else "python")
    u = result.torques
    assert np.max(np.abs(u)) <= 0.4 + 1e-15  # saturation
    assert np.isclose(np.max(np.abs(u)), 0.4)  # and it is active
    steps = np.abs(np.diff(np.vstack([np.zeros(8), u]), axis=0))
    assert np.max(steps) <= 20.0 * 0.01 + 1e-12  # rate limit, from rest
    assert np.isclose(np.max(steps), 0.2)  # active too
    # the plant received efficiency * (the torque two samples earlier): replayed independently
    np.testing.assert_allclose(
        result.states, independent_replay(result, STAGE, 0.01), rtol=0, atol=1e-12
    )


def test_compiled_and_python_executors_agree_with_every_actuator_feature():
    design = SimplifiedModel(PARAMS)
    runs = [
        simulate(
            MODEL, JointL1Controller(design, 0.01), GAIT, duration=2.0, actuators=STAGE, compiled=c
        )
        for c in (False, True)
    ]
    np.testing.assert_allclose(runs[0].states, runs[1].states, rtol=0, atol=1e-10)
    np.testing.assert_allclose(runs[0].torques, runs[1].torques, rtol=0, atol=1e-10)


MISMATCHES = {
    "reference": dict(controller=JointPD(9, 0.01), reference=LateralUndulation(3)),
    "controller": dict(controller=JointPD(5, 0.01), reference=GAIT),
}


@pytest.mark.parametrize("case", list(MISMATCHES))
@pytest.mark.parametrize("compiled", [False, True, None])
def test_mismatched_sizes_are_a_value_error_naming_both_sides(case, compiled):
    parts = MISMATCHES[case]
    with pytest.raises(ValueError, match=r"n_links=9") as info:
        simulate(MODEL, parts["controller"], parts["reference"], duration=1.0, compiled=compiled)
    assert ("3" if case == "reference" else "n_links=5") in str(info.value)


def test_mismatched_sizes_in_the_batch_executor_and_run_many():
    with pytest.raises(ValueError, match="n_links=9 has 8 joints"):
        simulate_batch(
            MODEL, JointPD(9, 0.01), LateralUndulation(3), duration=1.0, x0=np.zeros(22)
        )
    with pytest.raises(ValueError, match="n_links=5"):
        run_many(
            [Simulation(model=MODEL, controller=JointPD(5, 0.01), reference=GAIT, duration=1)]
        )
    with pytest.raises(ValueError, match="torque_limit"):
        Simulation(
            model=MODEL,
            controller=JointPD(9, 0.01),
            reference=GAIT,
            duration=1.0,
            actuators=Actuators(torque_limit=np.ones(3)),
        )
    with pytest.raises(ValueError, match="delay=0.015"):
        simulate(MODEL, JointPD(9, 0.01), GAIT, duration=1.0, actuators=Actuators(delay=0.015))


def test_mismatched_action_in_the_gymnasium_executor():
    pytest.importorskip("gymnasium")
    from uwsnake.envs.swim import SwimEnv

    env = SwimEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))


def test_run_many_batches_what_it_can_and_matches_one_by_one():
    def make(seed, **kwargs):
        return Simulation(
            model=FullModel(PARAMS.replace(c_n=PARAMS.c_n * (1 + 0.1 * seed))),
            controller=JointPD(9, 0.01),
            reference=GAIT,
            duration=1.0,
            seed=seed,
            **kwargs,
        )

    quantised = make(2, sensors=(JointQuantiser(9, 1e-3),))
    simulations = [make(0), make(1), quantised]
    assert compiled_obstacles(make(0)) == []
    assert compiled_obstacles(quantised) == ["sensors are set"]
    outcomes = run_many(simulations)
    assert [r.metadata["loop"] for r in outcomes] == ["compiled", "compiled", "python"]
    for simulation, outcome in zip(simulations, outcomes, strict=True):
        single = simulate(
            simulation.model,
            JointPD(9, 0.01),
            GAIT,
            duration=1.0,
            seed=simulation.seed,
            sensor=simulation.sensors,
            compiled=False,
        )
        np.testing.assert_allclose(outcome.states, single.states, rtol=0, atol=1e-12)


def test_quantised_encoders_read_multiples_of_the_step_and_the_exact_heading():
    sensor = JointQuantiser(9, angle_step=2 * np.pi / 4096, rate_step=0.01)
    x = np.random.default_rng(1).normal(size=22)
    measured = sensor(0.0, x, np.random.default_rng(0))
    steps = MODEL.joint_angles(measured) / (2 * np.pi / 4096)
    np.testing.assert_allclose(steps, np.round(steps), rtol=0, atol=1e-9)
    assert np.max(np.abs(MODEL.joint_angles(measured) - MODEL.joint_angles(x))) <= np.pi / 4096
    assert np.isclose(MODEL.heading(measured), MODEL.heading(x), rtol=0, atol=1e-15)
    rates = MODEL.joint_rates(measured) / 0.01
    np.testing.assert_allclose(rates, np.round(rates), rtol=0, atol=1e-9)


def test_the_stepped_loop_is_the_executors_loop():
    simulation = Simulation(model=MODEL, controller=JointPD(9, 0.01), reference=GAIT, duration=1.0)
    loop = SampledLoop(simulation, record=False)
    for _ in range(simulation.n_samples):
        assert loop.step() is None
    whole = simulate(MODEL, JointPD(9, 0.01), GAIT, duration=1.0, compiled=False)
    np.testing.assert_array_equal(loop.state, whole.states[-1])


def test_the_compiled_executor_gives_the_same_numbers_in_any_chunking(monkeypatch):
    import uwsnake.sim.compiled_loop as compiled_loop

    design = SimplifiedModel(PARAMS)
    whole = simulate(MODEL, JointL1Controller(design, 0.01), GAIT, duration=1.0, actuators=STAGE)
    monkeypatch.setattr(compiled_loop, "CHUNK_WORK", 7)  # 7 rows per compiled call
    assert compiled_loop.chunk_rows(9, 1, substeps=1) == 7
    with pytest.warns(DeprecationWarning, match="passing substeps by position"):
        assert compiled_loop.chunk_rows(9, 1, 1) == 7  # the former form, for one release
    chunked = simulate(MODEL, JointL1Controller(design, 0.01), GAIT, duration=1.0, actuators=STAGE)
    np.testing.assert_array_equal(chunked.states, whole.states)
    np.testing.assert_array_equal(chunked.torques, whole.torques)
    for name, values in whole.signals.items():
        np.testing.assert_array_equal(chunked.signals[name], values)


@pytest.mark.parametrize("compiled", [False, True])
def test_progress_is_shown_on_request_and_quiet_otherwise(compiled, capsys):
    simulate(MODEL, JointPD(9, 0.01), GAIT, duration=1.0, compiled=compiled, progress=True)
    assert "/100 [" in capsys.readouterr().err  # a tqdm bar over the 100 sample periods
    simulate(MODEL, JointPD(9, 0.01), GAIT, duration=1.0, compiled=compiled)
    assert capsys.readouterr().err == ""  # not a terminal: quiet
