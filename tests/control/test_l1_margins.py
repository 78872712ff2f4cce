"""Design margins of the L1 joint design: L1 norms, the L1-norm condition, loop margins."""

import json
import math

import control
import numpy as np
import pytest

from uwsnake import LateralUndulation, SimplifiedModel, SnakeParams
from uwsnake.cli import main
from uwsnake.control.actuator_model import ActuatorModel
from uwsnake.control.input_gain import InputGainDesign, integrator_filter
from uwsnake.control.joint_l1 import JointL1Controller
from uwsnake.control.l1 import L1AdaptiveController
from uwsnake.control.l1_bandwidth import propose_bandwidth, scaled_filters
from uwsnake.control.l1_condition import (
    FixedFilter,
    InputGainFilter,
    UncertaintySet,
    design_filter,
    l1_condition,
)
from uwsnake.control.l1_margins import (
    delayed_loop,
    joint_loop,
    joint_margins,
    linear_regime,
    loop_margins,
    redesign,
)
from uwsnake.control.l1_norm import l1_norm
from uwsnake.experiments import load_scenario, setup_run
from uwsnake.experiments.margin_studies import input_gain_study


@pytest.fixture(scope="module")
def design():
    return JointL1Controller(SimplifiedModel(SnakeParams.paper(), v_ref=0.2), 0.01)


@pytest.fixture(scope="module")
def margins(design):
    return joint_margins(design)


def _crossing_norm(a, w):
    """L1 norm of s / ((s + a)(s + w)): impulse (w e^-wt - a e^-at)/(w - a), zero mean."""
    t = math.log(w / a) / (w - a)
    return 2.0 * abs(math.exp(-a * t) - math.exp(-w * t)) / abs(w - a)


@pytest.mark.parametrize("a", [0.5, 40.0])
def test_first_order_low_pass_has_l1_norm_one(a):
    result = l1_norm(control.tf([a], [1.0, a]))
    assert result.value == pytest.approx(1.0, abs=1e-9)
    assert result.truncation_bound <= 1e-10


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.7])
def test_underdamped_second_order_against_closed_form(zeta):
    # int |w^2/w_d e^{-zeta w t} sin(w_d t)| dt = coth(pi zeta / (2 sqrt(1 - zeta^2)))
    w = 3.0
    exact = 1.0 / math.tanh(math.pi * zeta / (2.0 * math.sqrt(1.0 - zeta**2)))
    assert l1_norm(control.tf([w * w], [1.0, 2 * zeta * w, w * w])).value == pytest.approx(
        exact, rel=1e-9
    )


def test_sign_change_mimo_rows_and_feedthrough():
    crossing = control.tf([1.0, 0.0], np.polymul([1.0, 2.0], [1.0, 5.0]))
    assert l1_norm(crossing).value == pytest.approx(_crossing_norm(2.0, 5.0), rel=1e-9)
    # rows: |D| + integrals; the norm is the largest row sum
    a = np.diag([-1.0, -3.0])
    result = l1_norm((a, np.array([[1.0, 0.0], [2.0, 3.0]]), np.eye(2), np.diag([0.5, 0.0])))
    np.testing.assert_allclose(result.rows, [1.5, 2.0 / 3.0 + 1.0], rtol=1e-9)
    assert result.value == pytest.approx(5.0 / 3.0, rel=1e-9)


def test_condition_of_a_scalar_design_matches_the_closed_form():
    # x' = -a x + u + f(x): G_m = (1/(s + a)) (1 - C), C = w/(s + w) -> s/((s + a)(s + w))
    a, w, lipschitz = 2.0, 30.0, 1.5
    l1 = L1AdaptiveController([[-a]], [1.0], c=[1.0], sample_time=0.01, C1=([w], [1, w]), C2=None)
    result = l1_condition(l1, UncertaintySet(lipschitz, 0.0))
    # the truncated tail is below tol = 1e-9 (absolute for norms < 1)
    assert result.norm_matched == pytest.approx(_crossing_norm(a, w), abs=1e-9)
    assert result.value == pytest.approx(lipschitz * _crossing_norm(a, w), abs=2e-9)
    assert result.holds == (result.value < 1.0) and result.margin == pytest.approx(
        1 - result.value
    )
    # unknown input gain: C = omega k / (s + omega k), D = 1/s; worst case = slowest filter
    gain = InputGainFilter(K=10.0, D=([1.0], [1.0, 0.0]), omega_lower=0.5, omega_upper=2.0)
    worst = l1_condition(l1, UncertaintySet(lipschitz, 0.0), filter=gain)
    assert worst.value == pytest.approx(lipschitz * _crossing_norm(a, 5.0), abs=2e-9)
    assert len(worst.cases) == 5  # the uniform grid; the two vertices are its ends


def test_condition_improves_with_the_filter_bandwidth(design):
    # G_m = H_xm (I - C): a faster filter leaves less of the uncertainty through
    bounds = UncertaintySet.around(design, v_ref=(0.1, 0.3), drag_scale=(0.8, 1.2))
    assert bounds.matched > 0 and bounds.unmatched == pytest.approx(0.0, abs=1e-9)
    values = [l1_condition(scaled_filters(design, s), bounds).value for s in (1.0, 4.0, 16.0)]
    assert values[0] > values[1] > values[2]


def test_gain_and_delay_margins_of_a_hand_solvable_loop():
    # L(z) = g/(z - a), a = 1.5 (unstable): closed-loop pole a - k g, stable for
    # (a - 1)/g < k < (a + 1)/g; crossover |e^{j theta} - a| = g
    a, g, period = 1.5, 1.2, 0.1
    result = loop_margins(control.tf([g], [1.0, -a], period))
    assert result.stable
    assert result.gain_lower == pytest.approx((a - 1) / g, rel=1e-8)
    assert result.gain_upper == pytest.approx((a + 1) / g, rel=1e-8)
    theta = math.acos((1 + a * a - g * g) / (2 * a))
    phase = 180.0 - math.degrees(np.angle(np.exp(1j * theta) - a))
    assert result.crossover == pytest.approx(theta / period, rel=1e-9)
    assert result.phase_margin == pytest.approx(phase, rel=1e-9)
    assert result.delay_margin == pytest.approx(math.radians(phase) * period / theta, rel=1e-9)
    assert not loop_margins(control.tf([3.0], [1.0, -a], period)).stable  # pole a - g = -1.5


@pytest.mark.slow
def test_margins_agree_with_python_control_frequency_data(design, margins):
    loop = joint_loop(design, joint=8)
    omega = np.logspace(-2, math.log10(math.pi / design.sample_time), 3000)[:-1]
    data = control.FrequencyResponseData(loop(np.exp(1j * omega * design.sample_time)), omega)
    gm, pm, _, _, wgc, _ = control.stability_margins(data, returnall=True, method="frd")
    assert margins[8].phase_margin == pytest.approx(float(np.atleast_1d(pm)[0]), rel=1e-6)
    assert margins[8].crossover == pytest.approx(float(np.atleast_1d(wgc)[0]), rel=1e-6)


def _grows(matrix, steps=20000):
    """Simulate the loop from a random state; compare with the spectral radius (exact)."""
    x = np.random.default_rng(0).standard_normal(matrix.shape[0])
    start = np.linalg.norm(x)
    for _ in range(steps):
        x = matrix @ x
    grows = np.linalg.norm(x) > start
    assert grows == (np.abs(np.linalg.eigvals(matrix)).max() > 1.0)
    return grows


def test_delay_margin_predicts_instability(design, margins):
    # joint 8 has the smallest margin; whole-period delays (exact) and fractional ones
    worst = min(margins, key=lambda j: margins[j].delay_margin)
    tau = margins[worst].delay_margin
    assert 0.05 < tau < 0.1 and worst == 8
    period = design.sample_time
    below, above = math.floor(tau / period) * period, math.ceil(tau / period) * period
    for delay, unstable in (
        (below, False),
        (above, True),
        (0.97 * tau, False),
        (1.03 * tau, True),
    ):
        assert _grows(delayed_loop(design, joint=worst, delay=delay)) == unstable, delay
    # the uniform-efficiency limit: below gain_lower the joint's loop is unstable
    lower = margins[worst].gain_lower
    efficiency = np.ones(8)
    efficiency[worst - 1] = 0.9 * lower
    assert _grows(delayed_loop(design, joint=worst, delay=0.0, efficiency=efficiency))


@pytest.mark.slow
def test_proposed_bandwidth_meets_its_target(design):
    bounds = UncertaintySet(1.0, 0.0)
    proposal = propose_bandwidth(design, 0.04, rtol=2e-2, scales=(0.5, 8.0), uncertainty=bounds)
    assert proposal.delay_margin >= 0.04
    faster = scaled_filters(design, proposal.scale * 1.04)
    assert min(m.delay_margin for m in joint_margins(faster, gains=False).values()) < 0.04
    assert proposal.condition is not None and proposal.condition.value > 0
    with pytest.raises(ValueError, match="target=1 s is not reachable"):
        propose_bandwidth(design, 1.0, scales=(0.5, 8.0))


def test_bad_input_is_a_clear_error(design):
    with pytest.raises(ValueError, match="C1 must be stable"):
        l1_condition(design, UncertaintySet(1, 0), filter=FixedFilter(([1.0], [1.0, -1.0])))
    with pytest.raises(ValueError, match="system must be stable"):
        l1_norm(control.tf([1.0], [1.0, -1.0]))
    with pytest.raises(ValueError, match="must be finite"):
        l1_norm(([[np.nan]], [[1.0]], [[1.0]], [[0.0]]))
    with pytest.raises(ValueError, match="inconsistent shapes"):
        l1_norm(([[-1.0]], [[1.0], [1.0]], [[1.0]], [[0.0]]))
    with pytest.raises(ValueError, match="matched=-1"):
        UncertaintySet(-1, 0)
    with pytest.raises(ValueError, match="joint=9 is out of range"):
        joint_loop(design, joint=9)
    with pytest.raises(ValueError, match="efficiency"):
        joint_margins(design, efficiency=[1.0, -1.0])
    with pytest.raises(ValueError, match="delay=-0.1"):
        delayed_loop(design, joint=1, delay=-0.1)
    with pytest.raises(ValueError, match="omega_lower"):
        InputGainFilter(1.0, ([1.0], [1.0, 0.0]), omega_lower=0.0, omega_upper=1.0).points(2)
    with pytest.raises(ValueError, match="discrete-time SISO"):
        loop_margins(control.tf([1.0], [1.0, 1.0]))


# -- the gait-tracking design (input-gain architecture, controller = "l1_tracking") --------


@pytest.fixture(scope="module")
def tracking():
    scenario = load_scenario("paper-case3").with_overrides({"controller": "l1_tracking"})
    return setup_run(scenario).simulation.controller


@pytest.mark.slow
def test_condition_reads_the_input_gain_filter_from_the_design(tracking):
    chosen = design_filter(tracking)
    assert isinstance(chosen, InputGainFilter) and chosen.unmatched
    assert (chosen.K, chosen.omega_lower, chosen.omega_upper) == (150.0, 0.5, 1.0)
    bounds = UncertaintySet.around(tracking, v_ref=(0.15, 0.25), drag_scale=(0.9, 1.1))
    result = l1_condition(tracking, bounds)
    assert result.worst == "uniform 0" and len(result.cases) == 5 + 16
    # at omega = 1 the set's filter is the controller's own nominal filter C_0
    nominal = l1_condition(tracking, bounds, filter=FixedFilter(tracking.l1.C1, tracking.l1.C2))
    cases = {label: value for label, _, _, value in result.cases}
    assert cases["uniform 1"] == pytest.approx(nominal.value, rel=1e-9)
    assert result.value > nominal.value  # omega_l = 0.5 halves the filter's bandwidth


def test_scaling_the_input_gain_filter_scales_c_at_every_gain(tracking):
    arch = InputGainDesign(150.0, D=integrator_filter([-300.0]), gain_set=(0.5, 1.0))
    base = JointL1Controller(tracking.model, 0.01, input_gain=arch, C2=None)
    scaled = scaled_filters(base, 2.0)
    assert scaled.l1.C2 is None and scaled.input_gain.gain == 300.0
    for omega in (0.5, 0.75, 1.0):
        np.testing.assert_allclose(
            np.sort_complex(scaled.input_gain.filter(omega).poles),
            np.sort_complex(2.0 * arch.filter(omega).poles),
            rtol=1e-10,
        )
        assert scaled.input_gain.filter(omega).dc_gain == pytest.approx(1.0)


@pytest.mark.slow
def test_margins_of_the_tracking_design_predict_its_delay_limit(tracking):
    margins = joint_margins(tracking)
    worst = min(margins, key=lambda j: margins[j].delay_margin)
    tau = margins[worst].delay_margin
    assert 0.003 < tau < 0.006  # 4.2 ms: less than half a period of T = 0.01 s
    assert all(1.4 < m.gain_upper < 1.7 and m.gain_lower < 0.05 for m in margins.values())
    for delay, unstable in ((0.95 * tau, False), (1.05 * tau, True)):
        loop = delayed_loop(tracking, joint=worst, delay=delay)  # radius 0.988, 1.023
        assert _grows(loop, steps=2000) == unstable, delay


def test_margins_of_a_limited_design_are_those_of_its_linear_regime(tracking):
    limited = redesign(tracking, actuators=ActuatorModel(8, 0.01, torque_limit=1e3))
    assert limited.nonlinear and linear_regime(limited)[1] == "below the actuator limits"
    linear = joint_margins(tracking, joints=[8])[8]
    below = joint_margins(limited, joints=[8])[8]
    assert below.regime == "below the actuator limits" and linear.regime == "linear"
    assert below[:-1] == linear[:-1]  # the same design rebuilt: the same numbers
    # below the limits the limited controller sends what its linear regime sends
    rng = np.random.default_rng(2)
    regime = linear_regime(limited)[0]
    reference = LateralUndulation(8)
    for controller in (limited, regime):
        controller.reset(0.0, np.zeros(22), reference(0.0))
    for k in range(50):
        x = rng.normal(scale=0.1, size=22)
        u = limited.update(0.01 * k, x, reference(0.01 * k))
        np.testing.assert_allclose(u, regime.update(0.01 * k, x, reference(0.01 * k)), atol=1e-9)
    delayed = redesign(tracking, actuators=ActuatorModel(8, 0.01, delay=0.01))
    with pytest.raises(ValueError, match="delay the torque"):
        joint_margins(delayed)


@pytest.mark.slow
def test_studies_accept_the_tracking_controller(tmp_path, capsys):
    out = tmp_path / "bandwidth"
    argv = ["study", "filter-bandwidth", "paper-case3", "--out", str(out), "--values", "0.5", "1"]
    assert main([*argv, "--set", "controller=l1_tracking", "--set", "duration=1"]) == 0
    slow, fast = json.loads((out / "study.json").read_text())["rows"]
    assert fast["bandwidth"] == pytest.approx(2 * slow["bandwidth"], rel=1e-9)
    assert fast["delay_margin"] < slow["delay_margin"]
    assert fast["l1_condition"] < slow["l1_condition"] and fast["regime"] == "linear"
    scenario = load_scenario("paper-case3").with_overrides(
        {"controller": "l1_tracking", "duration": 1.0}
    )
    (row,) = input_gain_study(scenario, (0.6,))
    assert np.isfinite(row["l1_condition"]) and row["rms_tracking_error"] < 0.01
    with pytest.raises(ValueError, match="controller='pd'"):
        input_gain_study(scenario.with_overrides({"controller": "pd"}), (0.6,))
