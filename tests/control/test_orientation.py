"""Orientation control (paper Sec. 3.2) and the heading P baseline (Sec. 4.2) on the full model."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from uwsnake.analysis.direction import running_mean, window_metrics
from uwsnake.control.base import check_controller
from uwsnake.control.heading import HeadingController
from uwsnake.control.joint_l1 import JointL1Controller
from uwsnake.control.orientation import OrientationL1Controller
from uwsnake.control.orientation_design import closed_loop_polynomial
from uwsnake.control.pd import JointPD
from uwsnake.experiments import load_scenario, run_scenario, setup_run
from uwsnake.models.full import FullModel
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.params import SnakeParams
from uwsnake.references import HeadingSchedule, LateralUndulation, Reference, wrap_angle
from uwsnake.sim import simulate

T = 0.01
N = 9
OMEGA = 0.3 * math.pi
PERIOD = 2 * math.pi / OMEGA
# Tolerance on the mean heading over the last two gait periods of a 40 s run after a pi/6 step:
# 0.02 rad = 4 % of the step. Measured error with the defaults: < 1e-3 rad (the loop settles
# in ~6 s); the failure modes this must catch are far outside it: the paper's literal torque
# (eq. 8) leaves the heading 0.47 rad away, a sign slip in b^T beta turns the robot away.
HEADING_TOL = 0.02


@pytest.fixture(scope="module")
def design() -> SimplifiedModel:
    return SimplifiedModel(SnakeParams(), v_ref=0.2)


@pytest.fixture(scope="module")
def plant() -> FullModel:
    return FullModel(SnakeParams())


def orientation(design, **kwargs) -> OrientationL1Controller:
    return OrientationL1Controller(JointL1Controller(design, T), **kwargs)


def reference_with(heading: float) -> Reference:
    return LateralUndulation(N - 1)(0.0)._replace(heading=heading)


def tail_mean_heading(result, periods: float = 2.0) -> float:
    return float(result.heading[result.after(result.time[-1] - periods * PERIOD)].mean())


def first_bias(controller, heading_error: float = 0.2) -> tuple[float, float, float]:
    """``(nu, dnu, ddnu)`` at the first sample after reset, straight robot, given error."""
    x = np.zeros(2 * N + 4)  # measured heading 0
    reference = reference_with(-heading_error)
    controller.reset(0.0, x, reference)
    return controller.bias(x, reference)


# -- sign conventions -------------------------------------------------------------------------


def test_bias_gain_sign_and_symmetry(design):
    e = np.ones(N - 1)
    assert design.bias_gain(e) == pytest.approx(-11.1087, abs=1e-3)
    assert abs(design.qv @ e) < 1e-12  # head/tail symmetry: reduced form applies
    # M_v1 e is antisymmetric, so the paper's literal torque J1 M_v1 e nu, held by the
    # reference system at phi = A21^-1 M_v1 e nu, has no first-order turning effect
    joint = JointL1Controller(design, T)
    k = N - 1
    a21 = -joint.feedback.A_m[k:, :k]
    held = np.linalg.solve(a21, design.Mv1 @ e)
    np.testing.assert_allclose(held, -held[::-1], atol=1e-12)
    assert abs(design.b_v @ held) < 1e-12


@pytest.mark.parametrize("offset", [0.1, -0.1])
def test_positive_joint_offset_turns_clockwise_on_the_full_model(plant, offset):
    # b^T e < 0: a positive common offset decreases the heading (about -0.086 rad/s at 0.1)
    gait = LateralUndulation(N - 1, offset=offset)
    result = simulate(plant, JointPD(N, T), gait, duration=20.0)
    late = result.after(8.0)
    rate = np.polyfit(result.time[late], result.heading[late], 1)[0]
    assert np.sign(rate) == -np.sign(offset)
    assert 0.05 < abs(rate) < 0.15


# -- closed loop on the full model ------------------------------------------------------------


def run_step(design, plant, controller, duration=40.0, target=math.pi / 6):
    schedule = HeadingSchedule(LateralUndulation(N - 1), (), headings=(target,))
    return simulate(plant, controller, schedule.__call__, duration=duration)


@pytest.mark.parametrize(
    "kwargs",
    [
        {},  # defaults: dynamic, closed-loop injection
        {"bias_form": "static"},
        {"eta1": 4.0, "eta2": 1.0, "beta": np.ones(N - 1) - 0.5 * np.repeat([1.0, -1.0], 4)},
    ],
    ids=["dynamic", "static", "second-order-beta"],
)
def test_heading_average_converges_to_varphi0(design, plant, kwargs):
    controller = orientation(design, **kwargs)
    if "beta" in kwargs:
        # q_v^T beta != 0: the second-order nu generator starts at rest (nu = dnu = 0) and is
        # driven by the error, where the reduced law would jump to -eta1 error / b^T beta
        nu, dnu, ddnu = first_bias(controller)
        assert nu == dnu == 0.0 and ddnu != 0.0
    result = run_step(design, plant, controller)
    assert abs(tail_mean_heading(result) - math.pi / 6) < HEADING_TOL


def test_user_kappa_equivalent_to_the_eta_law(design, plant):
    bb = design.bias_gain(np.ones(N - 1))
    kappa = control.tf([4.0 / bb], [1.0, 1.0])  # eta1 / (b^T beta (1 + eta2 s))
    controller = orientation(design, kappa=kappa)
    np.testing.assert_allclose(
        np.sort_complex(controller.closed_loop_roots),
        np.sort_complex(orientation(design, eta1=4.0, eta2=1.0).closed_loop_roots),
    )
    result = run_step(design, plant, controller)
    assert abs(tail_mean_heading(result) - math.pi / 6) < HEADING_TOL


def test_paper_injection_does_not_steer(design, plant):
    # measured finding (docs): eq. (8) behind the state feedback holds phi at A21^-1 M_v1 e nu,
    # antisymmetric, so the bias has no turning effect. For the whole 40 s after the pi/6 step
    # the heading stays with the un-steered robot's (joint L1 alone, same gait): measured
    # deviation at most 0.0039 rad (< 1 % of the step; the closed-loop injection turns the
    # full 0.52 rad), although the bias is applied (|nu| up to 0.19 rad). HEADING_TOL
    # (0.02 rad, 4 % of the step) leaves a 5x margin.
    steered = run_step(design, plant, orientation(design, injection="paper"))
    unsteered = simulate(
        plant, JointL1Controller(design, T), LateralUndulation(N - 1), duration=40.0
    )
    assert np.abs(steered.signals["nu"]).max() > 0.1
    assert np.abs(steered.heading - unsteered.heading).max() < HEADING_TOL


@pytest.mark.parametrize("joint", ["pd", "l1"])
def test_heading_p_baseline_converges(design, plant, joint):
    inner = JointPD(N, T) if joint == "pd" else JointL1Controller(design, T)
    result = run_step(design, plant, HeadingController(inner))
    assert abs(tail_mean_heading(result) - math.pi / 6) < HEADING_TOL
    assert np.max(np.abs(result.signals["gamma"])) <= 0.4 + 1e-12


def test_heading_p_offset_sign_and_clip():
    controller = HeadingController(JointPD(N, T), gain=0.5, gamma_max=0.2)
    x = np.zeros(2 * N + 4)
    x[:N] = 0.1
    assert controller.offset(x, reference_with(0.0)) == pytest.approx(0.05)
    x[:N] = -3.0
    assert controller.offset(x, reference_with(0.0)) == pytest.approx(-0.2)
    x[:N] = 3.0  # error 6.0 rad wraps to 6.0 - 2 pi = -0.283 rad: turn the short way
    assert controller.offset(x, reference_with(-3.0)) == pytest.approx(0.5 * (6.0 - 2 * math.pi))
    assert wrap_angle(6.0) == pytest.approx(6.0 - 2 * math.pi)


def test_paper_orientation_scenario_reproduces_fig7():
    scenario = load_scenario("paper-orientation")
    result = run_scenario(scenario)
    metrics = window_metrics(result, scenario["orientation.schedule_times"], period=PERIOD)
    for k in range(3):
        assert abs(metrics[f"window{k}_heading_error"]) < HEADING_TOL
        assert 0.08 < metrics[f"window{k}_mean_forward_speed"] < 0.12  # paper: ~0.1 m/s
    assert metrics["window1_settling_time"] < 15.0
    assert metrics["window2_settling_time"] < 15.0
    assert result.heading_references is not None
    assert {"nu", "heading_filtered", "bias_torque"} <= set(result.signals)


@pytest.mark.parametrize("h0", [-math.pi / 4, math.pi / 3])
def test_converges_from_other_initial_headings_in_a_current(h0):
    scenario = load_scenario("paper-orientation").with_overrides(
        {"initial.heading": h0, "robot.current": [0.0, 0.05], "duration": 40.0,
         "orientation.schedule_times": [], "orientation.schedule_headings": ["pi/6"]}
    )  # fmt: skip
    result = run_scenario(scenario)
    assert abs(tail_mean_heading(result) - math.pi / 6) < HEADING_TOL


# -- discrete law details ---------------------------------------------------------------------


def test_reduced_law_derivatives_match_the_filtered_heading(design):
    controller = orientation(design, eta1=4.0, eta2=1.0)
    ref = reference_with(0.2)
    times = np.arange(0.0, 6.0, T)
    x = np.zeros(2 * N + 4)
    controller.reset(0.0, x, ref)
    out = []
    for t in times:
        x[:N] = 0.3 * math.sin(1.3 * t)
        x[N + 2 : 2 * N + 2] = 0.3 * 1.3 * math.cos(1.3 * t)
        out.append(controller.bias(x, ref))
    nu, dnu, ddnu = np.array(out).T
    # central differences of the sampled nu against the analytic rates (O(T^2) + hold O(T))
    np.testing.assert_allclose(np.gradient(nu, T)[5:-5], dnu[5:-5], atol=5e-3)
    np.testing.assert_allclose(np.gradient(dnu, T)[5:-5], ddnu[5:-5], atol=5e-2)


def test_closed_loop_injection_static_gain_is_the_reference_shift(design):
    controller = orientation(design)
    joint = controller.joint
    # J1 A21 beta = K_g beta: the static analogue of eq. (9) shifts the L1 reference by beta nu
    np.testing.assert_allclose(controller._g0, joint.l1.K_g @ np.ones(N - 1), rtol=1e-9)


def test_heading_schedule_values_and_tabulate():
    schedule = HeadingSchedule(
        LateralUndulation(N - 1), (40.0, 80.0), headings=(0.0, math.pi / 6, 0.0)
    )
    assert schedule(39.99).heading == 0.0
    assert schedule(40.0).heading == pytest.approx(math.pi / 6)
    assert schedule(80.0).heading == 0.0
    times = np.array([0.0, 40.0, 79.0, 100.0])
    table = schedule.tabulate(times)
    np.testing.assert_allclose(table.heading, [0.0, math.pi / 6, math.pi / 6, 0.0])
    np.testing.assert_allclose(table.joint_angles[2], schedule(79.0).joint_angles)
    with pytest.raises(ValueError, match="strictly increasing"):
        HeadingSchedule(LateralUndulation(N - 1), (40.0, 40.0), headings=(0.0, 1.0, 0.0))
    with pytest.raises(ValueError, match="3 finite angles"):
        HeadingSchedule(LateralUndulation(N - 1), (40.0, 80.0), headings=(0.0, 1.0))


def test_nan_heading_is_refused(design):
    controller = orientation(design)
    x = np.zeros(2 * N + 4)
    with pytest.raises(ValueError, match="heading reference"):
        controller.reset(0.0, x, LateralUndulation(N - 1)(0.0))
    with pytest.raises(ValueError, match="heading reference"):
        HeadingController(JointPD(N, T)).reset(0.0, x, LateralUndulation(N - 1)(0.0))


@pytest.mark.parametrize("mode", ["dynamic", "static", "kappa", "second", "heading"])
def test_controller_contract(design, mode):
    a = np.repeat([1.0, -1.0], 4)
    if mode == "heading":
        controller = HeadingController(JointL1Controller(design, T))
    elif mode == "kappa":
        controller = orientation(design, kappa=([-0.3], [1.0, 1.0]))
    elif mode == "second":
        controller = orientation(design, beta=np.ones(N - 1) - a)
    else:
        controller = orientation(design, bias_form=mode)
    check_controller(controller, N, reference=reference_with(0.3))


# -- ill-posed parameters are refused at construction -----------------------------------------


def test_refuses_eta1_out_of_range(design):
    mu2 = design.mu**2
    with pytest.raises(ValueError, match="mu\\^2 >= eta1"):
        orientation(design, eta1=mu2 * 1.01)
    with pytest.raises(ValueError, match="mu\\^2 >= eta1"):
        orientation(design, eta1=-1.0)
    with pytest.raises(ValueError, match="root s = 0"):
        orientation(design, eta1=0.0)
    with pytest.raises(ValueError, match="eta2"):
        orientation(design, eta2=0.0)


@pytest.mark.parametrize(
    "beta, message",
    [
        (np.ones(N), "shape"),
        (np.ones((N - 1, 1)), "shape"),
        (np.r_[np.ones(N - 2), np.nan], r"beta=.* out of range at \[7\]; valid: finite"),
        (np.repeat([1.0, -1.0], 4), "no turning authority"),  # b symmetric: b^T beta = 0
        (np.ones(N - 1) + 0.5 * np.repeat([1.0, -1.0], 4), "nu generator .* unstable"),
        (np.ones(N - 1) - 1e-4 * np.repeat([1.0, -1.0], 4), "too stiff"),
    ],
    ids=["long", "column", "nan", "antisymmetric", "unstable-generator", "stiff"],
)
def test_refuses_bad_beta(design, beta, message):
    with pytest.raises(ValueError, match=message):
        orientation(design, beta=beta)


def test_tiny_qv_beta_uses_the_reduced_form(design):
    beta = np.ones(N - 1) - 1e-12 * np.repeat([1.0, -1.0], 4)
    controller = orientation(design, beta=beta)
    # reduced law: nu = -eta1 (varphi_hat - varphi_0) / b^T beta at once, as for beta = e
    # (a second-order generator would start at nu = 0)
    nu, _, _ = first_bias(controller)
    assert nu == pytest.approx(-controller.eta1 * 0.2 / controller.bias_gain, rel=1e-12)
    np.testing.assert_allclose(first_bias(controller), first_bias(orientation(design)), rtol=1e-9)


def test_refuses_unstable_or_improper_kappa(design):
    with pytest.raises(ValueError, match="kappa must be stable"):
        orientation(design, kappa=([-0.3], [1.0, -1.0]))
    with pytest.raises(ValueError, match="proper"):
        orientation(design, kappa=([1.0, 0.0, 0.0], [1.0, 1.0]))
    with pytest.raises(ValueError, match="not both"):
        orientation(design, kappa=([-0.3], [1.0, 1.0]), eta1=4.0)
    with pytest.raises(ValueError, match="continuous-time"):
        orientation(design, kappa=control.tf([-0.3], [1.0, 0.5], 0.01))


def test_closed_loop_polynomial_names_a_missing_gain(design):
    with pytest.raises(ValueError, match="eta1=None"):
        closed_loop_polynomial(design.mu, 1.0, eta2=1.0)
    with pytest.raises(ValueError, match="eta2=None"):
        closed_loop_polynomial(design.mu, 1.0, eta1=4.0)
    static = closed_loop_polynomial(design.mu, 1.0, eta1=4.0, bias_form="static")
    np.testing.assert_array_equal(static, [1.0, design.mu, 4.0])  # eq. (10): no eta2 needed


def test_refuses_routh_violating_gains(design):
    mu = design.mu
    bb = design.bias_gain(np.ones(N - 1))
    # Routh for eta2 s^3 + (1 + mu eta2) s^2 + mu s + eta1: (1 + mu eta2) mu > eta2 eta1
    for eta1, eta2 in [(10.0, 1.0), (60.0, 1.0), (100.0, 1.0), (100.0, 0.1), (20.0, 10.0)]:
        roots = np.roots(closed_loop_polynomial(mu, bb, eta1=eta1, eta2=eta2))
        routh = (1 + mu * eta2) * mu > eta2 * eta1
        assert routh == bool(np.all(roots.real < 0))
    # beyond mu^2 the eta-law is refused by the bound; as kappa the same law is refused by
    # the closed-loop check (Routh: (1 + mu) mu = 61.7 < 100)
    with pytest.raises(ValueError, match="closed-loop root"):
        orientation(design, kappa=([100.0 / bb], [1.0, 1.0]))
    # a positive kappa with b^T beta < 0 is positive feedback
    with pytest.raises(ValueError, match="closed-loop root"):
        orientation(design, kappa=([1.0], [1.0, 1.0]))


def test_scenario_keys_build_and_refuse():
    setup = setup_run(load_scenario("paper-orientation"))
    assert isinstance(setup.controller, OrientationL1Controller)
    assert setup.reference(50.0).heading == pytest.approx(math.pi / 6)
    with pytest.raises(ValueError, match="orientation"):
        setup_run(load_scenario("paper-orientation").with_overrides({"orientation.eta1": 100.0}))
    step = setup_run(load_scenario("heading-step").with_overrides({"heading.joint": "l1"}))
    assert isinstance(step.controller.joint, JointL1Controller)


def test_running_mean_removes_a_sine():
    t = np.arange(0.0, 30.0, T)
    y = 0.3 + 0.1 * np.sin(OMEGA * t)
    mean = running_mean(t, y, period=PERIOD)
    assert np.nanmax(np.abs(mean - 0.3)) < 2e-3
