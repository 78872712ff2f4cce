"""Baseline joint controllers: computed torque, MRAC and sliding mode (paper Sec. 1, 4.2).

Full-model bounds are about twice the values measured on 6 s runs of the paper's Case 3
(gait A = pi/10, omega = pi, T = 0.01 s, first 2 s left out); the measured values are
quoted next to each bound. The linear-plant tests integrate ``dx = A_p x + b u`` of the
simplified model exactly (ZOH, matrix exponential).
"""

import math

import numpy as np
import pytest
import scipy.linalg

from uwsnake import SnakeParams, chain_matrices
from uwsnake.analysis.metrics import tracking_metrics
from uwsnake.control import check_controller
from uwsnake.control.computed_torque import ComputedTorqueController
from uwsnake.control.filters import zoh_discretize
from uwsnake.control.mrac import ModelReferenceAdaptiveController
from uwsnake.control.sliding_mode import SlidingModeController
from uwsnake.experiments import ScenarioError, load_scenario, run_scenario, setup_run
from uwsnake.sim import SimulationDiverged

DURATION = 6.0
CONTROLLERS = {
    "computed_torque": ComputedTorqueController,
    "mrac": ModelReferenceAdaptiveController,
    "sliding_mode": SlidingModeController,
}


def case_run(case, controller, duration=DURATION, **overrides):
    scenario = load_scenario(f"paper-case{case}").with_overrides(
        {"controller": controller, "duration": duration, **overrides}
    )
    result = run_scenario(scenario)
    return tracking_metrics(result, 2.0), result


@pytest.fixture(scope="module")
def runs():
    return {(c, case): case_run(case, c)[0] for c in CONTROLLERS for case in (2, 3)}


def full_state(z, n):
    """A full state whose measured joint state ``[D theta; D dtheta]`` is ``z``."""
    t = np.asarray(chain_matrices(n).T)
    x = np.zeros(2 * n + 4)
    x[:n] = t @ z[: n - 1]
    x[n + 2 : 2 * n + 2] = t @ z[n - 1 :]
    return x


def linear_run(design, controller, gait, duration, disturbance=None, efficiency=None):
    """Sampled-data loop on ``dx = A_p x + b (eff * u + d)``, integrated exactly (ZOH)."""
    period = controller.sample_time
    a_d, b_d = zoh_discretize(np.asarray(design.A_p), np.asarray(design.b), sample_time=period)
    n, k = design.n, design.n - 1
    z = np.zeros(2 * k)
    controller.reset(0.0, full_state(z, n), gait(0.0))
    states, torques, signals = [], [], []
    for i in range(round(duration / period) + 1):
        t = i * period
        u = controller.update(t, full_state(z, n), gait(t))
        states.append(z.copy())
        torques.append(u)
        signals.append(controller.signals())
        applied = u if efficiency is None else efficiency * u
        if disturbance is not None:
            applied = applied + disturbance(t)
        z = a_d @ z + b_d @ applied
    time = period * np.arange(len(states))
    stacked = {name: np.array([s[name] for s in signals]) for name in signals[0]}
    return time, np.array(states), np.array(torques), stacked


# -- all three on the full model ---------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "bound"),
    [("computed_torque", 0.03), ("mrac", 0.011), ("sliding_mode", 0.0055)],
)  # measured 0.0146, 0.0055, 0.0026 rad
def test_tracks_the_gait_on_the_full_model(runs, name, bound):
    assert runs[(name, 3)]["rms_tracking_error"] < bound


def test_adaptation_and_switching_beat_computed_torque(runs):
    # Case 2 (constant 3.7 + sin on the matched channel): computed torque keeps the offset
    # d / w^2 (measured 0.044 rad); MRAC learns the bias (0.0115), SMC dominates it (0.0083)
    ct = runs[("computed_torque", 2)]["rms_tracking_error"]
    assert ct > 0.03
    assert runs[("mrac", 2)]["rms_tracking_error"] < 0.4 * ct
    assert runs[("sliding_mode", 2)]["rms_tracking_error"] < 0.4 * ct
    # Case 3 (unmodeled dynamics only): measured ratio 0.38 for MRAC
    assert (
        runs[("mrac", 3)]["rms_tracking_error"]
        < 0.6 * runs[("computed_torque", 3)]["rms_tracking_error"]
    )


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_keeps_the_controller_contract(design, gait, name):
    check_controller(CONTROLLERS[name](design, 0.01), 9, reference=gait(0.3))


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_uses_only_the_measured_joint_state(design, gait, name):
    # position, CM velocity and heading do not enter the joint laws
    rng = np.random.default_rng(1)
    x = rng.normal(size=22)
    y = x.copy()
    y[:9] += 0.7  # common rotation: same joint angles, other heading
    y[9:11] += [3.0, -2.0]
    y[20:] += [0.5, 0.1]
    first, second = CONTROLLERS[name](design, 0.01), CONTROLLERS[name](design, 0.01)
    for controller in (first, second):
        controller.reset(0.0, np.zeros(22), gait(0.0))
    np.testing.assert_allclose(first.update(0.0, x, gait(0.0)), second.update(0.0, y, gait(0.0)))


# -- computed torque: the designed error dynamics ----------------------------------------


def test_computed_torque_imposes_the_error_dynamics_exactly(design, gait):
    controller = ComputedTorqueController(design, 0.01)
    time, z, u, _ = linear_run(design, controller, gait, 2.0)
    ref = gait.tabulate(time)
    k = design.n - 1
    # plant acceleration at each sample instant, dx = A_p x + b u (paper Sec. 3.1)
    acc = (np.asarray(design.A_p) @ z.T + np.asarray(design.b) @ u.T).T[:, k:]
    e, de, dde = (
        ref.joint_angles - z[:, :k],
        ref.joint_rates - z[:, k:],
        ref.joint_accelerations - acc,
    )
    assert controller.proportional_gain == pytest.approx((3 * math.pi) ** 2)
    assert controller.derivative_gain == pytest.approx(2 * 0.9 * 3 * math.pi)
    residual = dde + controller.derivative_gain * de + controller.proportional_gain * e
    assert np.abs(residual).max() < 1e-9  # measured 7e-13


@pytest.mark.slow
def test_computed_torque_error_decays_like_the_chosen_poles(design, gait):
    # between samples the torque is held, so the sampled loop follows e'' + K_d e' + K_p e = 0
    # to first order in T: the deviation shrinks tenfold with T
    deviation = {}
    for period in (1e-2, 1e-3):
        controller = ComputedTorqueController(design, period)
        time, z, _, _ = linear_run(design, controller, gait, 1.5)
        ref = gait.tabulate(time)
        k = design.n - 1
        e = ref.joint_angles - z[:, :k]
        de = ref.joint_rates - z[:, k:]
        a_err = np.array(
            [[0.0, 1.0], [-controller.proportional_gain, -controller.derivative_gain]]
        )
        designed = np.array([(scipy.linalg.expm(a_err * t) @ [e[0], de[0]])[0] for t in time])
        deviation[period] = np.abs(designed - e).max()
        assert np.abs(e[0]).max() > 0.3  # a real initial error (0.314 rad)
    assert deviation[1e-3] < 1e-3  # measured 5.2e-4 (e0 = 0.31 rad)
    assert 7.0 < deviation[1e-2] / deviation[1e-3] < 13.0  # measured 10.1


# -- MRAC ------------------------------------------------------------------------------------


def test_mrac_adapts_to_a_constant_matched_disturbance(design, gait):
    k = design.n - 1
    efficiency = np.linspace(0.6, 1.0, k)  # Lambda
    torque = np.asarray(design.J1) @ np.full(k, 3.7)  # Case 2's constant, as a torque
    errors = {}
    for rate in (0.0, 100.0):
        controller = ModelReferenceAdaptiveController(
            design, 0.01, state_rate=rate, reference_rate=rate, regressor_rate=rate
        )
        time, _, _, sig = linear_run(design, controller, gait, 20.0, lambda t: torque, efficiency)
        early, late = time < 2.0, time >= 15.0
        rms = [np.sqrt(np.mean(sig["model_error"][w] ** 2)) for w in (early, late)]
        errors[rate] = rms
        if rate:
            norms = sig["gain_norms"]
            assert np.all(np.isfinite(norms)) and norms.max() < 5.0  # measured 3.0
            # b Lambda (u + d): the bias learns d / Lambda (leakage pulls it a little to 0)
            np.testing.assert_allclose(sig["bias"][-1], torque / efficiency, rtol=0.1)
    assert errors[100.0][1] < 0.1 * errors[100.0][0]  # measured 0.09 -> 0.0026
    assert errors[100.0][1] < 0.1 * errors[0.0][1]  # without adaptation: 0.087 throughout


def test_mrac_nominal_gains_reproduce_the_reference_model(design, gait):
    # no uncertainty and zero rates: u = -K x + K_g r is the reference model's loop, so the
    # sampled plant follows x_m up to the hold's first-order error in T
    worst = {}
    for period in (1e-2, 1e-3):
        controller = ModelReferenceAdaptiveController(
            design, period, state_rate=0.0, reference_rate=0.0, regressor_rate=0.0
        )
        _, _, _, sig = linear_run(design, controller, gait, 1.5)
        worst[period] = np.abs(sig["model_error"][:, :8]).max()
    assert worst[1e-3] < 1e-3  # measured 5e-4 rad
    assert 7.0 < worst[1e-2] / worst[1e-3] < 13.0


def test_mrac_fast_adaptation_oscillates():
    # paper Sec. 4.2: fast adaptation turns the torque oscillatory (Case 1's white noise goes
    # straight into the gains; 6 s runs: total variation 71 -> 1257 N m) ...
    slow, _ = case_run(1, "mrac")
    fast_rates = {f"mrac.{name}_rate": 1e4 for name in ("state", "reference", "regressor")}
    fast, _ = case_run(1, "mrac", **fast_rates)
    assert fast["torque_total_variation"] > 5 * slow["torque_total_variation"]
    # ... for no gain in tracking: 100x faster adaptation improves the RMS error by 1.5 %
    # (measured 0.0604 -> 0.0595 rad); the bound allows at most 5 %
    assert fast["rms_tracking_error"] > 0.95 * slow["rms_tracking_error"]
    # ... and beyond about 4e4 the Euler-discretised adaptive loop is unstable (0.12 s)
    with pytest.raises(SimulationDiverged):
        case_run(3, "mrac", 1.0, **{key: 1e5 for key in fast_rates})


# -- sliding mode ----------------------------------------------------------------------------


def test_sliding_variable_enters_and_stays_in_the_boundary_layer(design, gait):
    controller = SlidingModeController(design, 0.01)  # k = 20, phi_b = 0.4
    k = design.n - 1
    bound = 14.0  # |d| <= 8 + 6 < k [rad/s^2]
    j1 = np.asarray(design.J1)

    def torque(t):
        return j1 @ (8.0 + 6.0 * np.sin(5 * math.pi * t + np.arange(k)))

    time, _, _, sig = linear_run(design, controller, gait, 4.0, torque)
    s = sig["sliding_variable"]
    phi_b, gain = controller.boundary_layer, controller.gain
    inside = np.all(np.abs(s) <= phi_b, axis=1)
    first = int(np.argmax(inside))
    assert inside[first:].all()
    # reaching time <= |s(0)| / (k - D) (measured 0.27 s of at most 0.49 s)
    assert time[first] <= np.abs(s[0]).max() / (gain - bound) + 0.01
    # in the layer: |s| <= phi_b D / k (0.28; measured 0.279 after 0.5 s)
    assert np.abs(s[time >= 1.0]).max() <= 1.05 * phi_b * bound / gain


def test_narrower_boundary_layer_chatters_but_tracks_better():
    wide, _ = case_run(3, "sliding_mode")  # phi_b = 0.4: k / phi_b = 50 1/s
    narrow, _ = case_run(3, "sliding_mode", **{"sliding_mode.boundary_layer": 0.1})
    # measured: RMS error 0.0026 -> 0.0009 rad, total variation 21 -> 2269 N m
    assert narrow["rms_tracking_error"] < 0.6 * wide["rms_tracking_error"]
    assert narrow["torque_total_variation"] > 10 * wide["torque_total_variation"]


# -- parameters and scenarios ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "parameter", "value"),
    [
        ("computed_torque", "sample_time", 0.0),
        ("computed_torque", "bandwidth", -1.0),
        ("computed_torque", "damping", math.nan),
        ("mrac", "state_rate", -1.0),
        ("mrac", "reference_rate", math.inf),
        ("mrac", "regressor_rate", "fast"),
        ("mrac", "q_scale", 0.0),
        ("mrac", "leakage", -0.1),
        ("mrac", "reference_mode", "ideal"),
        ("sliding_mode", "slope", 0.0),
        ("sliding_mode", "gain", -5.0),
        ("sliding_mode", "boundary_layer", 0.0),
    ],
)
def test_bad_parameters_raise_naming_them(design, name, parameter, value):
    kwargs = {parameter: value}
    period = kwargs.pop("sample_time", 0.01)
    with pytest.raises(ValueError, match=parameter):
        CONTROLLERS[name](design, period, **kwargs)


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_rejects_a_model_that_is_not_simplified(name):
    with pytest.raises(ValueError, match="model"):
        CONTROLLERS[name](SnakeParams.paper(), 0.01)


def test_scenario_keys_reach_the_controllers():
    scenario = load_scenario("paper-case3").with_overrides(
        {
            "controller": "sliding_mode",
            "sliding_mode.lambda": 5.0,
            "sliding_mode.gain": 30.0,
            "sliding_mode.boundary_layer": 0.6,
            "plant.drag_scale": 1.5,
        }
    )
    smc = setup_run(scenario).controller
    assert isinstance(smc, SlidingModeController)
    assert (smc.slope, smc.gain, smc.boundary_layer) == (5.0, 30.0, 0.6)
    # designed on the nominal robot, not the plant with 1.5 x drag
    assert smc.model.params.c_n == SnakeParams.paper().c_n
    ct = setup_run(
        scenario.with_overrides(
            {
                "controller": "computed_torque",
                "computed_torque.bandwidth": 12.0,
                "computed_torque.damping": 0.7,
            }
        )
    ).controller
    assert (ct.bandwidth, ct.damping) == (12.0, 0.7)
    mrac = setup_run(
        scenario.with_overrides(
            {
                "controller": "mrac",
                "mrac.state_rate": 1.0,
                "mrac.reference_rate": 2.0,
                "mrac.regressor_rate": 3.0,
                "mrac.q_scale": 2.0,
                "mrac.leakage": 0.0,
                "mrac.reference": "gait",
                "mrac.bandwidth": 10.0,
                "mrac.damping": 1.0,
            }
        )
    ).controller
    assert (mrac.state_rate, mrac.reference_rate, mrac.regressor_rate) == (1.0, 2.0, 3.0)
    assert (mrac.q_scale, mrac.leakage, mrac.reference_mode) == (2.0, 0.0, "gait")
    np.testing.assert_allclose(
        mrac.feedback.A_m[8:], np.hstack([-100 * np.eye(8), -20 * np.eye(8)]), atol=1e-9
    )


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("sliding_mode.gain", -1.0),
        ("sliding_mode.boundary_layer", 0.0),
        ("mrac.leakage", -1.0),
        ("mrac.reference", "ideal"),
        ("computed_torque.bandwidth", 0.0),
    ],
)
def test_scenario_rejects_bad_values(key, value):
    with pytest.raises(ScenarioError, match=key):
        load_scenario("paper-case3").with_overrides({"controller": "mrac", key: value})


def test_cli_runs_each_baseline(tmp_path):
    from uwsnake.cli import main

    for name in CONTROLLERS:
        out = tmp_path / name
        args = ["run", "paper-case2", "--set", f"controller='{name}'", "--set", "duration=1.0"]
        assert main([*args, "--no-plots", "--out", str(out)]) == 0
        assert (out / "summary.json").exists()
