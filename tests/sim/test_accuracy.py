"""Accurate by default: the adaptive integrator against DOP853, on stiff plants, and its limits."""

import numpy as np
import pytest

from uwsnake import FullModel, LateralUndulation, SimulationDiverged, SnakeParams, simulate
from uwsnake.control import JointPD
from uwsnake.sim import Integration

PARAMS = SnakeParams.paper()
GAIT = LateralUndulation(8, np.pi / 8, frequency=0.3 * np.pi, phase_shift=np.pi / 4)
STIFF_PD = {"proportional_gain": 10.0, "derivative_gain": 0.07}


def joint_error(model, gains, duration, **kwargs):
    """Max joint-angle error [rad] of a run against DOP853 at rtol 1e-10."""
    run = simulate(model, JointPD(9, 0.01, **gains), GAIT, duration=duration, **kwargs)
    exact = simulate(
        model,
        JointPD(9, 0.01, **gains),
        GAIT,
        duration=duration,
        integration=Integration(integrator="solve_ivp", rtol=1e-10, atol=1e-12),
    )
    return float(np.max(np.abs(run.joint_angles - exact.joint_angles)))


@pytest.mark.slow
@pytest.mark.parametrize("gains", [{}, STIFF_PD], ids=["default-pd", "kp10-kd0.07"])
def test_the_default_is_as_accurate_as_the_naive_way(gains):
    # the naive way (solve_ivp RK45 at rtol 1e-6 restarted every sample) is 7.5e-9 (default
    # PD) and 2.9e-7 rad (Kp = 10) off over 120 s; the default integrator measured 2.5e-9, 8.4e-9
    model = FullModel(PARAMS)
    assert joint_error(model, gains, 20.0) <= 5e-8
    # fixed-step RK4 with one step per sample is the explicit fast option, and it is not
    assert joint_error(model, STIFF_PD, 20.0, integration=Integration(integrator="rk4")) > 1e-6


@pytest.mark.slow
def test_stiff_fluid_torque_gives_the_right_speed_not_a_silent_wrong_one():
    model = FullModel(PARAMS.replace(lambda2=0.5))

    def speed(**kwargs):
        result = simulate(model, JointPD(9, 0.01), GAIT, duration=30.0, **kwargs)
        return result.cm_velocity[result.after(15.0), 0].mean()

    exact = speed(integration=Integration(integrator="solve_ivp"))
    assert speed() == pytest.approx(exact, rel=1e-6)
    assert (
        abs(speed(integration=Integration(integrator="rk4")) - exact) > 0.2 * exact
    )  # what rk4 reported: 0.0255


def test_the_error_follows_the_tolerance():
    model = FullModel(PARAMS)
    loose = joint_error(model, STIFF_PD, 10.0, integration=Integration(rtol=1e-5, atol=1e-7))
    tight = joint_error(model, STIFF_PD, 10.0, integration=Integration(rtol=1e-10, atol=1e-12))
    assert tight < loose / 100


@pytest.mark.parametrize("compiled", [False, True])
def test_an_integration_it_cannot_do_stops_and_names_what_to_change(compiled):
    model = FullModel(PARAMS)
    x0 = np.zeros(22)
    x0[11:20] = 1.0
    with pytest.raises(SimulationDiverged, match="stiff.*rtol/atol") as info:
        simulate(
            model,
            JointPD(9, 0.01),
            GAIT,
            duration=0.1,
            x0=x0,
            # rtol at round-off (below machine precision is refused): no step meets it
            integration=Integration(rtol=3e-16, atol=1e-300),
            compiled=compiled,
        )
    assert info.value.time == 0.0


def test_substeps_belong_to_rk4():
    with pytest.raises(ValueError, match="substeps=4 is for integrator='rk4'"):
        simulate(
            FullModel(PARAMS),
            JointPD(9, 0.01),
            GAIT,
            duration=1.0,
            integration=Integration(substeps=4),
        )


@pytest.mark.slow
def test_the_default_is_accurate_on_the_paper_l1_case():
    from uwsnake.experiments import load_scenario, run_scenario

    base = load_scenario("paper-case1").with_overrides({"duration": 10.0})
    exact = run_scenario(
        base.with_overrides(
            {
                "simulation.integrator": "solve_ivp",
                "simulation.rtol": 1e-10,
                "simulation.atol": 1e-12,
            }
        )
    )
    default = run_scenario(base)
    # measured 1.2e-8 rad over 20 s (RK4 with one step per sample: 7.9e-8)
    assert np.max(np.abs(default.joint_angles - exact.joint_angles)) <= 5e-8
