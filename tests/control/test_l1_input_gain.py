"""The unknown input-gain L1 architecture, the actuator model and its allocation.

Linear-plant tests integrate ``dx = A_p x + b (Lambda sat(u) + d)`` of the simplified model
exactly (ZOH, matrix exponential); full-model bounds are about twice the values measured on
6 s runs (first 2 s left out), quoted next to each bound.
"""

import numpy as np
import pytest

from uwsnake import chain_matrices
from uwsnake.analysis.metrics import tracking_metrics
from uwsnake.control import check_controller
from uwsnake.control.actuator_model import ActuatorModel, allocate
from uwsnake.control.filters import zoh_discretize
from uwsnake.control.input_gain import InputGainDesign, integrator_filter
from uwsnake.control.joint_l1 import PAPER_FILTER, JointL1Controller
from uwsnake.control.l1 import L1AdaptiveController
from uwsnake.experiments import run_scenario, setup_run
from uwsnake.experiments.benchmark import benchmark_scenario
from uwsnake.sim.actuators import Actuators

GAIN = 150.0


def full_state(z, n):
    """A full state whose measured joint state ``[D theta; D dtheta]`` is ``z``."""
    t = np.asarray(chain_matrices(n).T)
    x = np.zeros(2 * n + 4)
    x[:n] = t @ z[: n - 1]
    x[n + 2 : 2 * n + 2] = t @ z[n - 1 :]
    return x


def linear_run(design, controller, gait, duration, *, efficiency=1.0, limit=None, torque=0.0):
    """Sampled loop on the simplified model; returns time, joint states, commands, signals."""
    period = controller.sample_time
    a_d, b_d = zoh_discretize(np.asarray(design.A_p), np.asarray(design.b), sample_time=period)
    n = design.n
    z = np.zeros(2 * n - 2)
    controller.reset(0.0, full_state(z, n), gait(0.0))
    states, commands, signals = [], [], []
    for i in range(round(duration / period) + 1):
        t = i * period
        u = controller.update(t, full_state(z, n), gait(t))
        states.append(z.copy())
        commands.append(u)
        signals.append(controller.signals())
        applied = u if limit is None else np.clip(u, -limit, limit)
        z = a_d @ z + b_d @ (efficiency * applied + torque)
    stacked = {name: np.array([s[name] for s in signals]) for name in signals[0]}
    return period * np.arange(len(states)), np.array(states), np.array(commands), stacked


# -- the design object -------------------------------------------------------------------


def test_closed_loop_filter_depends_on_the_true_gain():
    first = InputGainDesign(GAIN, gain_set=(0.5, 1.0))
    for omega in (0.5, 0.8, 1.0):  # D = 1/s: C = omega K / (s + omega K)
        np.testing.assert_allclose(first.filter(omega).poles, [-omega * GAIN])
        assert first.filter(omega).dc_gain == pytest.approx(1.0)
    # D = 75 / (s (s + 20)), K = 1: the paper's C(s) = 75 / ((s + 5)(s + 15)) at omega = 1
    paper = InputGainDesign(1.0, D=((75.0,), (1.0, 20.0, 0.0)))
    np.testing.assert_allclose(paper.filter().den, PAPER_FILTER[1])
    np.testing.assert_allclose(paper.filter().num, PAPER_FILTER[0])


@pytest.mark.parametrize(("high", "stable"), [(19.0, True), (21.0, False)])
def test_stability_over_the_gain_set_agrees_with_a_dense_root_scan(high, stable):
    # D = 100 / (s (s + 10)^2): 1 + omega D = 0 crosses the imaginary axis at s = 10j when
    # omega = 20; the exact crossing test and a scan of the roots over the set must agree
    d = integrator_filter([-10.0, -10.0])
    scan = all(
        np.roots(np.polyadd(d[1], omega * np.r_[0.0, 0.0, 0.0, d[0]])).real.max() < 0
        for omega in np.linspace(0.5, high, 2001)
    )
    assert scan is stable
    if stable:
        InputGainDesign(1.0, D=d, gain_set=(0.5, high))
    else:
        with pytest.raises(ValueError, match="imaginary axis.*omega = 20"):
            InputGainDesign(1.0, D=d, gain_set=(0.5, high))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"gain": -1.0}, "gain"),
        ({"gain_set": (1.5, 2.0)}, "gain_set"),
        ({"D": ((1.0,), (1.0, 2.0))}, "pole at s = 0"),
        ({"D": ((1.0, 0.0), (1.0, 0.0))}, "strictly proper"),
    ],
)
def test_bad_designs_raise_naming_the_parameter(kwargs, match):
    with pytest.raises(ValueError, match=match):
        InputGainDesign(**{"gain": 1.0, **kwargs})


def test_nominal_gain_one_is_the_paper_law_with_that_filter(design, gait):
    # the unknown-gain form with omega_0 = 1 and no actuator limits is the fixed-filter L1
    # with C1 = C2 = C_0: the same fused step, so bit-identical torques
    arch = InputGainDesign(GAIN, gain_set=(0.5, 1.0))
    first = JointL1Controller(design, 0.01, input_gain=arch, reference_mode="inverse")
    c0 = arch.filter()
    second = JointL1Controller(design, 0.01, C1=c0, C2=c0, reference_mode="inverse")
    a = linear_run(design, first, gait, 1.0, efficiency=0.7)[2]
    b = linear_run(design, second, gait, 1.0, efficiency=0.7)[2]
    assert np.array_equal(a, b)
    assert first.linear_form() is not None


def test_predictor_scaling_by_the_nominal_gain():
    # with omega_0 the control is divided by omega_0 and the predictor multiplies it: on a
    # plant with input gain omega_0 the prediction error vanishes after the first step
    a = np.array([[0.0, 1.0], [-4.0, -4.0]])
    b = np.array([0.0, 1.0])
    ctrl = L1AdaptiveController(
        a, b, c=[1.0, 0.0], sample_time=0.01, C1=([50.0], [1.0, 50.0]), C2=None, input_gain=2.0
    )
    a_d, b_d = zoh_discretize(a, b[:, None], sample_time=0.01)
    x = np.zeros(2)
    ctrl.reset(x)
    for _ in range(400):
        u = ctrl.update(x, np.array([0.3]))
        x = a_d @ x + b_d[:, 0] * 2.0 * u[0]
    np.testing.assert_allclose(ctrl.x_hat, x, atol=1e-12)
    assert x[0] == pytest.approx(0.3, rel=0.02)  # y -> r


def test_weak_joint_error_falls_as_one_over_the_filter_gain(design, gait):
    # joint 4 at half efficiency (omega = 0.5, inside the set): the residual (1 - C) sigma
    # with C = omega K / (s + omega K) falls as 1 / K while omega K T is small; at T = 0.01 s
    # the sampled law limits K (measured rms: 0.095 / 0.049 / 0.025 rad at T = 2.5 ms for
    # K = 75 / 150 / 300; 0.034 at K = 150 and 0.055 at K = 300 for T = 10 ms)
    efficiency = np.ones(8)
    efficiency[3] = 0.5

    def rms(period, gain):
        arch = InputGainDesign(gain, gain_set=(0.5, 1.0))
        ctrl = JointL1Controller(design, period, input_gain=arch, reference_mode="inverse")
        time, z, _, _ = linear_run(design, ctrl, gait, 4.0, efficiency=efficiency)
        late = time >= 2.0
        return np.sqrt(np.mean((z[late, :8] - gait.tabulate(time[late]).joint_angles) ** 2))

    fine = {gain: rms(0.0025, gain) for gain in (75.0, 150.0, 300.0)}
    assert 0.4 < fine[150.0] / fine[75.0] < 0.65
    assert 0.4 < fine[300.0] / fine[150.0] < 0.65
    assert rms(0.01, 300.0) > rms(0.01, 150.0)


# -- saturation --------------------------------------------------------------------------


def test_predictor_does_not_take_the_saturation_for_an_uncertainty(design, gait):
    # on the exact design model the only "uncertainty" at a torque limit is the actuators'
    # shortfall: told the limit, the estimate stays at the O(T) level; not told, it learns
    # the shortfall and winds the loop up
    limit = 0.25
    arch = InputGainDesign(GAIN, gain_set=(0.5, 1.0))
    runs = {}
    for told in (True, False):
        actuators = ActuatorModel(8, 0.01, torque_limit=limit) if told else None
        ctrl = JointL1Controller(
            design, 0.01, input_gain=arch, reference_mode="inverse_hold", actuators=actuators
        )
        time, z, u, sig = linear_run(design, ctrl, gait, 6.0, limit=limit)
        late = time >= 2.0
        error = z[late, :8] - gait.tabulate(time[late]).joint_angles
        runs[told] = (np.sqrt(np.mean(error**2)), np.abs(sig["sigma_hat_m"][late]).max(), u)
    assert np.abs(runs[True][2]).max() <= limit + 1e-12  # allocated into the box
    assert runs[True][1] < 0.05 * runs[False][1]
    assert runs[True][0] < 0.1 < runs[False][0]


def test_allocation_is_the_closest_achievable_acceleration(design):
    rng = np.random.default_rng(3)
    weight = np.linalg.inv(design.J1)
    low, high = np.full(8, -0.25), np.full(8, 0.25)
    for _ in range(20):
        command = rng.normal(scale=0.5, size=8)
        best = allocate(command, low, high, weight)
        assert np.all(best >= low) and np.all(best <= high)
        # no other point of the box (the clip, random points) comes closer in J1^-1 u
        cost = np.linalg.norm(weight @ (best - command))
        assert cost <= np.linalg.norm(weight @ (np.clip(command, low, high) - command)) + 1e-12
        for point in rng.uniform(low, high, size=(200, 8)):
            assert cost <= np.linalg.norm(weight @ (point - command)) + 1e-12
        clipped = np.clip(command, low, high)
        np.testing.assert_allclose(allocate(command, low, high, np.eye(8)), clipped, atol=1e-15)


def test_actuator_model_replays_the_simulators_stage():
    rng = np.random.default_rng(5)
    stage = Actuators(torque_limit=0.3, rate_limit=5.0, delay=0.02).bind(4, 0.01)
    model = ActuatorModel(4, 0.01, torque_limit=0.3, rate_limit=5.0, delay=0.02)
    for k in range(200):
        command = rng.normal(scale=0.4, size=4)
        _, delivered = stage.step(k, command)
        np.testing.assert_array_equal(model.apply(command), delivered)
    with pytest.raises(ValueError, match="delay"):
        ActuatorModel(4, 0.01, delay=0.015)
    with pytest.raises(ValueError, match="torque_limit"):
        ActuatorModel(4, 0.01, torque_limit=-1.0)


def test_the_actuator_aware_controller_keeps_the_contract(design, gait):
    arch = InputGainDesign(GAIN, gain_set=(0.5, 1.0))
    ctrl = JointL1Controller(
        design,
        0.01,
        input_gain=arch,
        reference_mode="inverse_hold",
        actuators=ActuatorModel(8, 0.01, torque_limit=0.25, rate_limit=1.0),
    )
    check_controller(ctrl, 9, reference=gait(0.3))
    assert ctrl.linear_form() is None and ctrl.nonlinear
    with pytest.raises(ValueError, match="linear time-invariant"):
        ctrl.as_state_space()
    with pytest.raises(ValueError, match="C1"):
        JointL1Controller(design, 0.01, input_gain=arch, C1=PAPER_FILTER[::-1])


# -- the gait-tracking configuration on the full model -------------------------------------


@pytest.mark.parametrize(
    ("case", "bound"),
    [("torque-limit", 0.08), ("weak-joint4", 0.05), ("paper-case3", 0.002)],
)  # measured 0.0346, 0.0240, 0.0005 rad (brief's targets 0.10 and 0.05 rad)
def test_gait_tracking_configuration_on_the_full_model(case, bound):
    scenario = benchmark_scenario(case, "l1_tracking", duration=6.0)
    metrics = tracking_metrics(run_scenario(scenario), 2.0)
    assert metrics["rms_tracking_error"] < bound


def test_scenario_keys_reach_the_design():
    scenario = benchmark_scenario(
        "torque-limit",
        "l1_tracking",
        duration=1.0,
        overrides={"l1_tracking.filter_gain": 80.0, "l1_tracking.input_gain_set": [0.4, 1.2]},
    )
    ctrl = setup_run(scenario).controller
    assert (ctrl.input_gain.gain, ctrl.input_gain.gain_set) == (80.0, (0.4, 1.2))
    np.testing.assert_array_equal(ctrl.actuators.torque_limit, np.full(8, 0.25))
    off = setup_run(scenario.with_overrides({"l1_tracking.actuator_model": False})).controller
    assert off.actuators is None and off.linear_form() is not None
    paper = setup_run(benchmark_scenario("paper-case3", "l1", duration=1.0)).controller
    assert paper.input_gain is None and paper.reference_mode == "gait"
