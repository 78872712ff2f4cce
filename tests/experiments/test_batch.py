"""The compiled batch simulator agrees with the sampled-data loop it replaces."""

import numpy as np
import pytest

from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
from uwsnake.control import (
    ComputedTorqueController,
    JointL1Controller,
    JointPD,
    ModelReferenceAdaptiveController,
)
from uwsnake.experiments import load_scenario, run_scenario
from uwsnake.experiments.batch import run_scenarios
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.sim import Integration
from uwsnake.sim._batch_runs import simulate_batch
from uwsnake.sim.disturbance import Disturbance
from uwsnake.sim.paper_cases import PaperCaseDisturbance

PARAMS = SnakeParams.paper()
MODEL = FullModel(PARAMS)
DESIGN = SimplifiedModel(PARAMS)
GAIT = LateralUndulation(8, amplitude=np.pi / 10, frequency=np.pi, phase_shift=np.pi / 4)
CONTROLLERS = {
    "pd": lambda: JointPD(9, 0.01),
    "l1": lambda: JointL1Controller(DESIGN, 0.01),
    "l1-inverse": lambda: JointL1Controller(DESIGN, 0.01, reference_mode="inverse"),
    "computed-torque": lambda: ComputedTorqueController(DESIGN, 0.01),
}


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_batch_reproduces_simulate_with_noise_and_perturbed_plants(name):
    plants = [PARAMS, PARAMS.replace(c_n=1.3 * PARAMS.c_n), PARAMS.replace(current=(0.0, 0.1))]
    x0 = np.zeros((3, 22))
    x0[1, :9] = 0.4
    x0[2, -2] = 0.1
    noise, torque_d, rate_d, singles = [], [], [], []
    time = 0.01 * np.arange(301)
    for j, params in enumerate(plants):
        model = FullModel(params)
        single = simulate(
            model,
            CONTROLLERS[name](),
            GAIT,
            duration=3.0,
            x0=x0[j],
            seed=j,
            disturbance=PaperCaseDisturbance(1, DESIGN),
            compiled=False,
        )
        singles.append(single)
        tabulated = PaperCaseDisturbance(1, DESIGN)
        tabulated.reset(model, np.random.default_rng(j))
        torque, rate, signals = tabulated.tabulate(time)
        noise.append(signals["noise"])
        torque_d.append(torque)
        rate_d.append(rate)
    batch = simulate_batch(
        MODEL,
        CONTROLLERS[name](),
        GAIT,
        duration=3.0,
        x0=x0,
        coefficients=np.stack([MODEL.coefficients(p) for p in plants]),
        torque_disturbance=np.stack(torque_d),
        rate_disturbance=np.stack(rate_d),
    )
    for j, single in enumerate(singles):
        np.testing.assert_array_equal(noise[j], single.signals["noise"])  # same draws
        np.testing.assert_allclose(batch.states[j], single.states, rtol=0, atol=1e-11)
        np.testing.assert_allclose(batch.torques[j], single.torques, rtol=0, atol=1e-11)
    assert np.all(np.isnan(batch.diverged_at))


def test_a_diverging_run_is_reported_and_the_others_finish():
    x0 = np.zeros((2, 22))
    x0[1, 20] = 5e3  # beyond the divergence bound on the rates after one RK4 step
    batch = simulate_batch(
        MODEL, JointPD(9, 0.01), GAIT, duration=1.0, x0=x0, max_rate=1e3, integrator="rk4"
    )
    assert np.isnan(batch.diverged_at[0]) and batch.diverged_at[1] == 0.0
    assert np.all(np.isfinite(batch.states[0])) and np.all(np.isnan(batch.states[1, 1:]))


def test_nonlinear_controllers_are_refused():
    with pytest.raises(ValueError, match="linear form"):
        simulate_batch(
            MODEL,
            ModelReferenceAdaptiveController(DESIGN, 0.01),
            GAIT,
            duration=1.0,
            x0=np.zeros((1, 22)),
        )


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_compiled_loop_matches_the_python_loop_signals_included(name):
    # fixed steps: the two loops do the same arithmetic in another order (round-off only)
    kwargs = {
        "duration": 3.0,
        "seed": 4,
        "torque_limit": 0.3,
        "integration": Integration(integrator="rk4"),
    }
    python = simulate(
        MODEL,
        CONTROLLERS[name](),
        GAIT,
        compiled=False,
        disturbance=PaperCaseDisturbance(1, DESIGN),
        **kwargs,
    )
    fast = simulate(
        MODEL,
        CONTROLLERS[name](),
        GAIT,
        compiled=True,
        disturbance=PaperCaseDisturbance(1, DESIGN),
        **kwargs,
    )
    assert python.metadata["loop"] == "python" and fast.metadata["loop"] == "compiled"
    # Same arithmetic in a different order (numpy's matrix products against the compiled
    # loop's sums): the round-off grows over 300 samples, most with L1's fast adaptation;
    # measured up to 1.1e-11 (L1, on one machine), 4e-12 (L1) and 2e-14 (PD) on another.
    np.testing.assert_allclose(fast.states, python.states, rtol=0, atol=1e-10)
    np.testing.assert_allclose(fast.torques, python.torques, rtol=0, atol=1e-10)
    assert list(fast.signals) == list(python.signals)  # same columns, same order
    for signal, values in python.signals.items():
        np.testing.assert_allclose(fast.signals[signal], values, rtol=1e-9, atol=1e-9)


def test_compiled_true_refuses_what_it_cannot_run():
    with pytest.raises(ValueError, match="compiled=True"):
        simulate(
            MODEL,
            ModelReferenceAdaptiveController(DESIGN, 0.01),
            GAIT,
            duration=1.0,
            compiled=True,
        )


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("paper-case1", {}),
        ("paper-case2", {"l1.reference": "inverse"}),
        ("paper-case3", {"controller": "mrac"}),  # not linear: run one by one
        ("paper-case3", {"plant.normal_drag_oscillation": 0.2}),
    ],  # time-varying plant: same
)
def test_run_scenarios_matches_run_scenario(name, overrides):
    base = load_scenario(name).with_overrides({"duration": 2.0, **overrides})
    scenarios = [
        base.with_overrides({"seed": s, "plant.drag_scale": 1 + 0.1 * s}) for s in range(3)
    ]
    for scenario, batched in zip(scenarios, run_scenarios(scenarios), strict=True):
        single = run_scenario(scenario)
        np.testing.assert_allclose(batched.states, single.states, rtol=0, atol=1e-11)
        for signal in ("y_id", "u_id", "sigma_true"):
            if signal in single.signals:
                np.testing.assert_allclose(
                    batched.signals[signal], single.signals[signal], rtol=0, atol=1e-9
                )


def test_compiled_divergence_raises_with_the_partial_result():
    from uwsnake import SimulationDiverged

    x0 = np.zeros(22)
    x0[20] = 5e3
    with pytest.raises(SimulationDiverged) as info:
        simulate(
            MODEL,
            JointPD(9, 0.01),
            GAIT,
            duration=1.0,
            x0=x0,
            compiled=True,
            integration=Integration(integrator="rk4"),
        )
    assert info.value.time == 0.0 and len(info.value.result.time) == 1


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_compiled_and_python_loops_agree_with_the_adaptive_integrator(name):
    # The step sequence is decided by comparing an error norm with 1, so round-off can flip
    # one acceptance and the loops then agree to the integration tolerance, not to round-off:
    # measured up to 1.6e-9 in the signals (L1) with rtol = 1e-9.
    kwargs = {"duration": 3.0, "seed": 4, "torque_limit": 0.3}
    runs = [
        simulate(
            MODEL,
            CONTROLLERS[name](),
            GAIT,
            compiled=compiled,
            disturbance=PaperCaseDisturbance(1, DESIGN),
            **kwargs,
        )
        for compiled in (False, True)
    ]
    np.testing.assert_allclose(runs[1].states, runs[0].states, rtol=0, atol=1e-8)
    np.testing.assert_allclose(runs[1].torques, runs[0].torques, rtol=0, atol=1e-8)
    for signal, values in runs[0].signals.items():
        np.testing.assert_allclose(runs[1].signals[signal], values, rtol=1e-8, atol=1e-8)


def test_a_fresh_disturbance_draws_as_a_new_one_and_shares_the_design():
    time = 0.01 * np.arange(101)
    used = PaperCaseDisturbance(1, DESIGN)
    used.reset(MODEL, np.random.default_rng(5))
    used.tabulate(time)  # a run's state, which a fresh one must not carry
    fresh, new = used.fresh(), PaperCaseDisturbance(1, DESIGN)
    assert fresh is not used and fresh.design is used.design and fresh.case == 1
    draws = []
    for disturbance in (fresh, new):
        disturbance.reset(MODEL, np.random.default_rng(3))
        draws.append(disturbance.tabulate(time))
    for got, expected in zip(draws[0][:2], draws[1][:2], strict=True):
        np.testing.assert_array_equal(got, expected)
    np.testing.assert_array_equal(draws[0][2]["noise"], draws[1][2]["noise"])


def test_the_default_fresh_disturbance_is_an_independent_copy():
    class Counting(Disturbance):
        def __init__(self):
            self.calls = []

        def reset(self, model, rng):
            self.calls.clear()

        def sample(self, t, x, u):
            self.calls.append(t)
            return np.zeros(8), np.zeros(22)

    used = Counting()
    used.sample(0.0, None, None)
    fresh = used.fresh()
    fresh.sample(0.1, None, None)
    assert used.calls == [0.0] and fresh.calls == [0.0, 0.1] and fresh.calls is not used.calls
