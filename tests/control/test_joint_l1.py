"""The snake's L1 joint controller on the full nonlinear model (paper Sec. 3.1, 4.1).

Bounds are about twice the values measured on 6 s runs (docs/results.md explains them).
"""

import numpy as np
import pytest

from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
from uwsnake.analysis.metrics import tracking_metrics
from uwsnake.control.joint_l1 import JointL1Controller, low_pass_from_poles
from uwsnake.experiments import load_scenario, run_scenario, setup_run
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.sim.paper_cases import PaperCaseDisturbance, ideal_signals

DURATION = 6.0


def metrics(name, **overrides):
    scenario = load_scenario(name).with_overrides({"duration": DURATION, **overrides})
    return tracking_metrics(run_scenario(scenario), 2.0)


@pytest.fixture(scope="module")
def case_runs():
    return {case: metrics(f"paper-case{case}") for case in (1, 2, 3)}


@pytest.mark.parametrize(
    ("case", "rms_bound", "max_bound"), [(1, 0.04, 0.11), (2, 0.02, 0.05), (3, 0.02, 0.04)]
)
def test_output_follows_the_ideal_response(case_runs, case, rms_bound, max_bound):
    m = case_runs[case]
    assert m["rms_y_minus_y_id"] < rms_bound
    assert m["max_y_minus_y_id"] < max_bound


def test_unmatched_compensation_matters_in_case1(case_runs):
    ablated = metrics("paper-case1", **{"l1.unmatched": False})
    assert ablated["rms_y_minus_y_id"] > 3 * case_runs[1]["rms_y_minus_y_id"]


def test_l1_beats_pd_under_case1_noise(case_runs):
    pd = metrics("paper-case1", controller="pd")
    assert case_runs[1]["rms_tracking_error"] < 0.3 * pd["rms_tracking_error"]


def test_reference_inversion_tracks_the_gait_itself(case_runs):
    inverse = metrics("paper-case3", **{"l1.reference": "inverse"})
    assert inverse["rms_tracking_error"] < 0.02
    # feeding the gait itself (the paper) lags and attenuates at omega = pi
    assert case_runs[3]["rms_tracking_error"] > 5 * inverse["rms_tracking_error"]


@pytest.mark.parametrize(("case", "relative"), [(2, 0.25), (3, 0.25)])
def test_matched_estimate_tracks_the_true_uncertainty(case, relative):
    scenario = load_scenario(f"paper-case{case}").with_overrides({"duration": DURATION})
    setup = setup_run(scenario)
    result = simulate(
        setup.model,
        setup.controller,
        setup.reference,
        duration=DURATION,
        x0=setup.x0,
        disturbance=setup.disturbance,
    )
    l1 = setup.controller.l1
    delta = np.linalg.solve(np.hstack([l1.b_m, l1.b_um]), result.signals["sigma_true"].T).T
    late = result.time >= 2.0
    truth = delta[late, :8]
    # the estimate at sample k is built from the prediction error over the previous period
    error = result.signals["sigma_hat_m"][late][1:] - truth[:-1]
    assert np.sqrt(np.mean(error**2)) < relative * np.sqrt(np.mean(truth**2))


def test_ideal_response_with_inversion_is_the_gait():
    params = SnakeParams.paper()
    design = SimplifiedModel(params)
    controller = JointL1Controller(design, 0.01, reference_mode="inverse")
    gait = LateralUndulation(8, amplitude=np.pi / 10, frequency=np.pi, phase_shift=np.pi / 4)
    result = simulate(
        FullModel(params),
        controller,
        gait,
        duration=4.0,
        disturbance=PaperCaseDisturbance(3, design),
    )
    ideal = ideal_signals(controller, result)
    late = result.time >= 2.0
    # exact ZOH of a smooth r: y_id = phi_ref up to O(T) (hold) after the initial transient
    np.testing.assert_allclose(ideal["y_id"][late], result.joint_references[late], atol=0.02)


def test_case_noise_matches_the_paper():
    design = SimplifiedModel(SnakeParams.paper())
    case2 = PaperCaseDisturbance(2, design)
    case2.reset(FullModel(SnakeParams.paper()), np.random.default_rng(0))
    noise = case2.noise(0.3)
    np.testing.assert_allclose(noise[:8], 0.0)
    np.testing.assert_allclose(noise[8:], np.sin(5 * np.pi * 0.3 + np.pi / 4) + 3.7)
    case1 = PaperCaseDisturbance(1, design)
    case1.reset(FullModel(SnakeParams.paper()), np.random.default_rng(0))
    draws = np.array([case1.noise(0.0) for _ in range(2000)])
    assert draws.min() >= 0.0 and draws.max() < 1.0
    assert abs(draws.mean() - 0.5) < 0.01
    with pytest.raises(ValueError, match="case"):
        PaperCaseDisturbance(4, design)


def test_filter_from_poles_has_unit_dc_gain():
    num, den = low_pass_from_poles([-5.0, -15.0])
    assert num == (75.0,) and den == (1.0, 20.0, 75.0)  # the paper's C(s)
    with pytest.raises(ValueError, match="poles"):
        low_pass_from_poles([-5.0, 1.0])
