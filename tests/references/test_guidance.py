"""LOS / integral LOS guidance (Kelasidi et al. 2014) and its scenarios."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uwsnake.analysis.direction import los_metrics
from uwsnake.control.base import check_controller
from uwsnake.control.guided import GuidedController
from uwsnake.control.heading import HeadingController
from uwsnake.control.pd import JointPD
from uwsnake.experiments import load_scenario, run_scenario
from uwsnake.experiments.builders.direction import extra_metrics
from uwsnake.references.gaits import LateralUndulation
from uwsnake.references.guidance import (
    StraightLineLOS,
    WaypointLOS,
    integral_step,
    los_heading,
)

N = 9
T = 0.01


def test_los_heading_hand_values():
    assert los_heading(1.0, 0.0, lookahead=1.0, sigma=0.0) == pytest.approx(-math.pi / 4)
    assert los_heading(-1.0, 0.0, lookahead=1.0, sigma=0.0) == pytest.approx(math.pi / 4)
    # -atan((0.5 + 0.5 * 1) / 2) = -atan(0.5)
    assert los_heading(0.5, 1.0, lookahead=2.0, sigma=0.5) == pytest.approx(-0.4636476090008061)
    assert los_heading(0.0, 0.0, lookahead=1.0, sigma=0.3) == 0.0


def test_integral_step_hand_values_and_exactness():
    # sigma = 0: dy/dt = Delta e / (e^2 + Delta^2) = 1 * 1 / 2 -> 0.05 in 0.1 s
    assert integral_step(0.0, 1.0, lookahead=1.0, sigma=0.0, dt=0.1) == pytest.approx(0.05)
    assert integral_step(0.2, -2.0, lookahead=1.0, sigma=0.0, dt=0.5) == pytest.approx(
        0.2 - 0.5 * 2.0 / 5.0
    )
    # sigma > 0 against a fine RK4 integration with e held
    e, delta, sigma, y, dt = 0.8, 1.5, 0.4, -0.7, 2.0

    def rate(v):
        return delta * e / ((e + sigma * v) ** 2 + delta**2)

    v, h = y, dt / 2000
    for _ in range(2000):
        k1 = rate(v)
        k2 = rate(v + h / 2 * k1)
        k3 = rate(v + h / 2 * k2)
        k4 = rate(v + h * k3)
        v += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert integral_step(y, e, lookahead=delta, sigma=sigma, dt=dt) == pytest.approx(v, abs=1e-10)


@pytest.mark.parametrize("y, sign", [(0.7, -1.0), (-0.7, 1.0)])
def test_straight_los_steers_towards_the_path(y, sign):
    guidance = StraightLineLOS(1.0, 0.1)
    heading = guidance.step(np.array([3.0, y]), T)
    assert np.sign(heading) == sign
    assert guidance.integral == pytest.approx(T * 1.0 * y / (y * y + 1.0), rel=1e-3)


def test_waypoint_cross_track_and_switching():
    guidance = WaypointLOS(
        [[0.0, 0.0], [0.0, 10.0], [10.0, 10.0]], 1.0, sigma=0.1, acceptance_radius=1.0
    )
    # path towards +y; x = +1 is right of it: e = -1, heading = pi/2 + pi/4 (turn left)
    heading = guidance.step([1.0, 5.0], T)
    assert guidance.cross_track == pytest.approx(-1.0)
    assert heading == pytest.approx(0.75 * math.pi)
    assert guidance.integral < 0
    # inside the circle of acceptance of waypoint 1: switch, integral reset, segment along +x
    heading = guidance.step([0.3, 9.5], T)
    assert guidance.segment == 1
    assert guidance.cross_track == pytest.approx(-0.5)  # y = 9.5 is right of the +x segment
    assert heading == pytest.approx(math.atan(0.5))
    assert guidance.integral_used == 0.0
    # last waypoint: finished, keeps steering along the last segment's line beyond it
    guidance.step([9.5, 10.2], T)
    assert guidance.finished and guidance.segment == 1
    heading = guidance.step([20.0, 10.0], T)
    assert heading == pytest.approx(-math.atan(0.1 * guidance.integral_used))


def test_waypoint_validation():
    with pytest.raises(ValueError, match="shape"):
        WaypointLOS([[0.0, 0.0]], 1.0)
    with pytest.raises(ValueError, match="distinct"):
        WaypointLOS([[0.0, 0.0], [0.0, 0.0]], 1.0)
    with pytest.raises(ValueError, match="lookahead"):
        StraightLineLOS(0.0)
    with pytest.raises(ValueError, match="sigma"):
        StraightLineLOS(1.0, -0.1)


def test_guided_controller_contract():
    controller = GuidedController(HeadingController(JointPD(N, T)), StraightLineLOS(1.0, 0.1))
    check_controller(controller, N, reference=LateralUndulation(N - 1)(0.0))
    assert {"heading_ref", "cross_track_error", "los_integral", "segment", "gamma"} <= set(
        controller.signals()
    )


@pytest.mark.parametrize("y0", [1.0, -1.0])
def test_los_closed_loop_approaches_the_path_from_either_side(y0):
    scenario = load_scenario("los-straight-current").with_overrides(
        {"robot.current": [0.0, 0.0], "initial.position": [0.0, y0], "duration": 25.0}
    )
    result = run_scenario(scenario)
    y = result.cm_position[:, 1]
    assert abs(y[-1]) < 0.4 * abs(y0)
    assert np.all(np.sign(result.signals["heading_ref"][:50, 0]) == -np.sign(y0))


@pytest.mark.slow
def test_integral_term_removes_the_current_offset():
    base = load_scenario("los-straight-current").with_overrides({"duration": 120.0})
    ilos = los_metrics(run_scenario(base), period=2 / 0.6)
    los = los_metrics(run_scenario(base.with_overrides({"los.sigma": 0.0})), period=2 / 0.6)
    # plain LOS: steady offset ~ Delta tan(crab angle) (measured 0.61 m); ILOS: ~0 (measured
    # < 1e-3 m after 60 s); 0.05 m is the settling band
    assert los["cross_track_steady_mean"] > 0.4
    assert abs(ilos["cross_track_steady_mean"]) < 0.05
    assert ilos["cross_track_settling_time"] < 90.0
    assert math.isinf(los["cross_track_settling_time"])


@pytest.mark.slow
def test_waypoint_scenario_reaches_every_waypoint():
    scenario = load_scenario("los-waypoints").with_overrides({"duration": 140.0})
    result = run_scenario(scenario)
    metrics = extra_metrics(result, scenario)
    assert metrics["waypoint1_time"] < metrics["waypoint2_time"] < metrics["waypoint3_time"]
    assert metrics["cross_track_max"] < 1.0
