import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uwsnake import EelLike, LateralUndulation


@settings(max_examples=30, deadline=None)
@given(
    t=st.floats(0, 100),
    amplitude=st.floats(0, 1),
    frequency=st.floats(0.1, 10),
    shift=st.floats(-3, 3),
    kind=st.sampled_from([LateralUndulation, EelLike]),
)
def test_derivatives_match_finite_differences(t, amplitude, frequency, shift, kind):
    gait = kind(8, amplitude=amplitude, frequency=frequency, phase_shift=shift, offset=0.1)
    h = 1e-5
    ref = gait(t)
    d_angle = (gait(t + h).joint_angles - gait(t - h).joint_angles) / (2 * h)
    d_rate = (gait(t + h).joint_rates - gait(t - h).joint_rates) / (2 * h)
    # central-difference truncation ~ h^2 A w^3 / 6, round-off ~ eps (1 + A w t) / h
    tol = 1e-8 + 1e-6 * amplitude * (1 + frequency) ** 4
    np.testing.assert_allclose(ref.joint_rates, d_angle, atol=tol)
    np.testing.assert_allclose(ref.joint_accelerations, d_rate, atol=tol * (1 + frequency))


def test_lateral_undulation_formula_and_tabulate():
    gait = LateralUndulation(4, amplitude=0.3, frequency=2.0, phase_shift=0.5, offset=0.05)
    t = 1.7
    expected = 0.3 * np.sin(2.0 * t + np.arange(4) * 0.5) + 0.05
    np.testing.assert_allclose(gait(t).joint_angles, expected)
    table = gait.tabulate(np.array([0.0, t]))
    np.testing.assert_allclose(table.joint_angles[1], expected)
    assert gait.period == pytest.approx(np.pi)


def test_eel_like_amplitude_grows_towards_tail():
    gait = EelLike(8, amplitude=1.0)
    profile = gait.amplitude_profile()
    np.testing.assert_allclose(profile, (9 - np.arange(1, 9)) / 10)
    assert np.all(np.diff(profile) < 0)  # joint 1 is at the tail


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"amplitude": -0.1}, "amplitude"),
        ({"frequency": 0.0}, "frequency"),
        ({"phase_shift": np.nan}, "phase_shift"),
        ({"offset": "x"}, "offset"),
    ],
)
def test_bad_gait_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        LateralUndulation(8, **kwargs)
    with pytest.raises(ValueError, match="n_joints"):
        LateralUndulation(0)
