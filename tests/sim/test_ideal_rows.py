"""The ideal signals of eq. (12): against an independent discretisation, in row ranges."""

import dataclasses

import numpy as np
import pytest
import scipy.signal

from uwsnake.experiments import load_scenario, run_scenario, setup_run
from uwsnake.sim.paper_cases import ideal_rows, ideal_signals


@pytest.fixture(scope="module")
def run():
    scenario = load_scenario("paper-case1").with_overrides({"duration": 2.0, "seed": 5})
    return setup_run(scenario).controller, run_scenario(scenario)


def test_ideal_output_is_the_reference_system_driven_by_r(run):
    # independent: scipy's ZOH discretisation (not Van Loan's block exponential) and its
    # own recursion (dlsim) of H_m K_g r from the measured initial joint state
    controller, result = run
    l1 = controller.l1
    k = l1.b_m.shape[1]
    system = (l1.A_m, l1.b_m @ l1.K_g, np.eye(2 * k), np.zeros((2 * k, k)))
    a_d, b_d, c_d, d_d, _ = scipy.signal.cont2discrete(system, result.sample_time, method="zoh")
    x0 = controller.joint_state(result.states[0])
    _, _, x = scipy.signal.dlsim(
        (a_d, b_d, c_d, d_d, result.sample_time), result.signals["r"], x0=x0
    )
    ideal = ideal_signals(controller, result)
    assert np.ptp(ideal["y_id"]) > 0.1  # a moving gait, not a trivial zero
    np.testing.assert_allclose(ideal["y_id"], x[:, :k], rtol=0, atol=1e-13)
    delta = np.linalg.solve(np.hstack([l1.b_m, l1.b_um]), result.signals["sigma_true"].T).T
    np.testing.assert_allclose(ideal["sigma_true_m"], delta[:, :k], rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(ideal["sigma_true_um"], delta[:, k:], rtol=1e-12, atol=1e-13)
    # eq. (12) term by term: u_id = K_g r - delta_m - B2^-1 (A22 R) delta_um, less K x_id
    # with the unmatched part R delta_um taken out of the rate state
    big_r, b2, a22 = l1.b_um[:k], l1.b_m[k:], -l1.A_m[k:, k:]
    r, delta_m, delta_um = result.signals["r"], delta[:, :k], delta[:, k:]
    matched = np.linalg.solve(b2, (a22 @ big_r @ delta_um.T)).T
    state = x.copy()
    state[:, k:] -= delta_um @ big_r.T
    u_id = r @ l1.K_g.T - delta_m - matched - state @ controller.K.T
    np.testing.assert_allclose(ideal["u_id"], u_id, rtol=0, atol=1e-13)


@pytest.mark.parametrize("cuts", [(1,), (7, 8, 150), (33, 34, 35, 199)])
def test_rows_in_chunks_give_the_same_bits_as_the_whole_run(run, cuts):
    controller, result = run
    whole = ideal_signals(controller, result)
    x_first = controller.joint_state(result.states[0])
    parts = []
    for start, stop in zip((0, *cuts), (*cuts, len(result.time)), strict=True):
        rows = slice(start, stop)
        signals, x_first = ideal_rows(
            controller,
            result.signals["r"][rows],
            sigma_true=result.signals["sigma_true"][rows],
            x_first=x_first,
            sample_time=result.sample_time,
        )
        parts.append(signals)
    for name, values in whole.items():
        assert np.array_equal(np.concatenate([part[name] for part in parts]), values), name


def test_bad_rows_are_refused_naming_the_shapes(run):
    controller, result = run
    with pytest.raises(ValueError, match=r"r and sigma_true must have shapes \(N, 8\)"):
        ideal_rows(
            controller,
            result.signals["r"][:, :3],
            sigma_true=result.signals["sigma_true"],
            x_first=np.zeros(16),
            sample_time=0.01,
        )
    with pytest.raises(ValueError, match=r"x_first has shape \(8,\); valid: \(16,\)"):
        ideal_rows(
            controller,
            result.signals["r"],
            sigma_true=result.signals["sigma_true"],
            x_first=np.zeros(8),
            sample_time=0.01,
        )
    signals = {name: value for name, value in result.signals.items() if name != "sigma_true"}
    with pytest.raises(ValueError, match="no signal 'sigma_true'"):
        ideal_signals(controller, dataclasses.replace(result, signals=signals))
