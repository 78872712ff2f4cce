import numpy as np
import pytest

from uwsnake import FullModel, LateralUndulation, SimulationDiverged, SnakeParams, simulate
from uwsnake.control import Controller, JointPD, check_controller
from uwsnake.sim import Disturbance, GaussianSensorNoise, Integration

PARAMS = SnakeParams.paper()
MODEL = FullModel(PARAMS)
GAIT = LateralUndulation(8, amplitude=np.pi / 8, frequency=0.3 * np.pi, phase_shift=np.pi / 4)


def run(**kwargs):
    controller = kwargs.pop("controller", JointPD(9, 0.01))
    return simulate(MODEL, controller, GAIT, **{"duration": 2.0, **kwargs})


def test_rk4_agrees_with_tight_solve_ivp():
    fast = run(duration=3.0)
    reference = run(
        duration=3.0, integration=Integration(integrator="solve_ivp", rtol=1e-11, atol=1e-13)
    )
    error = np.max(np.abs(fast.joint_angles - reference.joint_angles))
    assert error < 1e-6


def test_substeps_converge_with_fourth_order():
    # |v| v drag is only C^1 (RK4's order drops to ~3.3 where velocities cross zero), so the
    # clean order-4 check uses linear drag; the sampled loop is the same.
    model = FullModel(PARAMS.replace(c_t2=0.0, c_n2=0.0, lambda3=0.0))
    exact = simulate(
        model,
        JointPD(9, 0.01),
        GAIT,
        duration=1.0,
        integration=Integration(integrator="solve_ivp", rtol=1e-12, atol=1e-14),
    )
    errors = np.array(
        [
            np.max(
                np.abs(
                    simulate(
                        model,
                        JointPD(9, 0.01),
                        GAIT,
                        duration=1.0,
                        integration=Integration(integrator="rk4", substeps=s),
                    ).states
                    - exact.states
                )
            )
            for s in (1, 2, 4)
        ]
    )
    orders = np.log2(errors[:-1] / errors[1:])
    np.testing.assert_allclose(orders, 4.0, atol=0.15)


def test_pd_tracks_the_gait_and_swims_forward():
    result = run(duration=20.0)
    late = result.after(10.0)
    error = result.joint_angles[late] - result.joint_references[late]
    assert np.sqrt(np.mean(error**2)) < 0.05
    assert result.cm_velocity[late, 0].mean() > 0.05  # it swims along +x


def test_same_seed_bit_identical_and_seed_matters():
    sensor = GaussianSensorNoise(1e-3)
    a = run(sensor=sensor, seed=3)
    b = run(sensor=sensor, seed=3)
    c = run(sensor=sensor, seed=4)
    assert np.array_equal(a.states, b.states) and np.array_equal(a.torques, b.torques)
    assert not np.array_equal(a.torques, c.torques)


class _HandSaturatedPD(Controller):
    """Joint PD whose torque the test itself clips: what a saturating actuator must deliver."""

    sample_time = 0.01

    def __init__(self, limit):
        self.pd, self.limit = JointPD(9, 0.01), limit

    def reset(self, t0, x0, reference):
        self.pd.reset(t0, x0, reference)

    def update(self, t, x, reference):
        return np.clip(self.pd.update(t, x, reference), -self.limit, self.limit)


def test_torque_saturation_is_applied_and_recorded():
    result = run(torque_limit=0.01)
    # the plant receives the saturated torque: the trajectory is the one of a PD clipped by
    # hand (run through the Python loop, the limited PD through the compiled one); measured
    # difference 1.2e-15 over 2 s, while the limit (active 69 % of the time) changes the
    # trajectory by 2.1 against the unlimited PD
    by_hand = run(controller=_HandSaturatedPD(0.01))
    np.testing.assert_allclose(result.states, by_hand.states, rtol=0, atol=1e-12)
    assert np.max(np.abs(run().states - result.states)) > 0.5
    assert np.max(np.abs(result.torques)) <= 0.01 + 1e-15
    assert np.isclose(np.max(np.abs(result.torques)), 0.01)


class _Explosive(Controller):
    sample_time = 0.01

    def reset(self, t0, x0, reference):
        pass

    def update(self, t, x, reference):
        return np.full(8, 1e3 if t >= 0.5 else 0.0)


def test_divergence_reports_time_state_and_partial_result():
    with pytest.raises(SimulationDiverged) as info:
        run(controller=_Explosive(), integration=Integration(max_rate=50.0))
    error = info.value
    assert 0.5 <= error.time < 2.0
    assert error.result.time[-1] == pytest.approx(error.time)
    assert np.array_equal(error.result.states[-1], error.state)
    assert "t = " in str(error) and "x = " in str(error)


class _ConstantPush(Disturbance):
    def reset(self, model, rng):
        self.rng = rng

    def sample(self, t, x, u):
        return np.full(8, 0.01), np.zeros(22)


def test_disturbance_torque_adds_to_the_actuators():
    idle = JointPD(9, 0.01, proportional_gain=0.0, derivative_gain=0.0)
    pd = run(controller=idle, disturbance=_ConstantPush())
    direct = simulate(MODEL, _ConstantTorque(np.full(8, 0.01)), GAIT, duration=2.0)
    np.testing.assert_allclose(pd.states, direct.states, rtol=0, atol=1e-14)
    assert np.all(pd.torques == 0.0)  # the record is the actuators' torque, not the disturbance


class _ConstantTorque(Controller):
    sample_time = 0.01

    def __init__(self, u):
        self.u = u

    def reset(self, t0, x0, reference):
        pass

    def update(self, t, x, reference):
        return self.u


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"duration": 1.005}, "whole number"),
        ({"duration": -1.0}, "duration"),
        ({"integration": {"substeps": 0}}, "substeps"),
        ({"integration": {"integrator": "euler"}}, "integrator"),
        ({"x0": np.zeros(3)}, "x0"),
        ({"x0": np.full(22, np.nan)}, "x0"),
        ({"torque_limit": -1.0}, "torque_limit"),
    ],
)
def test_bad_simulation_inputs(kwargs, match):
    with pytest.raises(ValueError, match=match):
        if "integration" in kwargs:  # the settings object refuses them itself
            kwargs = {**kwargs, "integration": Integration(**kwargs["integration"])}
        run(**kwargs)


def test_bad_controller_output_is_reported():
    with pytest.raises(ValueError, match="controller returned torque"):
        run(controller=_ConstantTorque(np.zeros(3)))


def test_check_controller_accepts_pd_and_rejects_broken():
    check_controller(JointPD(9, 0.01), 9, reference=GAIT(0.0))
    with pytest.raises(ValueError, match="rule 3"):
        check_controller(_ConstantTorque(np.zeros(2)), 9, reference=GAIT(0.0))


def test_actuator_efficiency_scales_the_delivered_torque():
    half = np.full(8, 0.5)
    weak = simulate(
        MODEL, _ConstantTorque(np.full(8, 0.02)), GAIT, duration=1.0, actuator_efficiency=half
    )
    direct = simulate(MODEL, _ConstantTorque(np.full(8, 0.01)), GAIT, duration=1.0)
    np.testing.assert_array_equal(weak.states, direct.states)
    assert np.all(weak.torques == 0.02)  # the record is the commanded torque
    with pytest.raises(ValueError, match="actuator_efficiency"):
        run(actuator_efficiency=np.zeros(8))


def test_plant_schedule_switches_the_coefficients():
    stiff = PARAMS.replace(c_n=2 * PARAMS.c_n)
    switched = run(duration=1.0, plant_schedule=lambda t: PARAMS if t < 0.5 else stiff)
    first = run(duration=0.5, compiled=False)  # the schedule runs in the Python loop
    np.testing.assert_array_equal(switched.states[:51], first.states)
    later = simulate(
        FullModel(stiff),
        JointPD(9, 0.01),
        GAIT,
        duration=0.5,
        t0=0.5,
        x0=first.states[-1],
        compiled=False,
    )
    np.testing.assert_allclose(switched.states[50:], later.states, rtol=0, atol=1e-12)


def test_joint_sensor_noise_leaves_the_heading_exact():
    from uwsnake.sim import JointSensorNoise

    sensor = JointSensorNoise(9, angle_std=0.01, rate_std=0.1)
    x = np.random.default_rng(1).normal(size=22)
    measured = sensor(0.0, x, np.random.default_rng(2))
    assert np.isclose(measured[:9].mean(), x[:9].mean())
    assert np.isclose(measured[11:20].mean(), x[11:20].mean())
    assert not np.allclose(MODEL.joint_rates(measured), MODEL.joint_rates(x))
