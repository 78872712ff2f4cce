"""The compiled step of uwsnake/Swim-v0 against the pipeline's SampledLoop (``compiled=False``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from uwsnake.envs.kernel import _wrap  # noqa: E402
from uwsnake.envs.swim import SwimEnv  # noqa: E402


def _episode(env, actions, seed):
    """Observations, rewards, terminations and infos of ``env`` under ``actions``."""
    obs, info = env.reset(seed=seed)
    rows = [(obs, 0.0, False, info)]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        assert not truncated
        rows.append((obs, reward, terminated, info))
        if terminated:
            break
    return rows


def _assert_same_episode(compiled, python, *, atol):
    assert len(compiled) == len(python)
    for (obs_c, rew_c, term_c, info_c), (obs_p, rew_p, term_p, info_p) in zip(
        compiled, python, strict=True
    ):
        np.testing.assert_allclose(obs_c, obs_p, rtol=0, atol=atol)
        assert rew_c == pytest.approx(rew_p, rel=0, abs=atol)
        assert term_c == term_p
        assert info_c.keys() == info_p.keys()
        for key, value in info_c.items():
            np.testing.assert_allclose(value, info_p[key], rtol=0, atol=atol, err_msg=key)


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"sample_time": 0.02, "torque_limit": 0.3, "target_heading": 0.7},
        {"reward_type": "path", "include_position": True, "current": (0.05, -0.02)},
    ],
)
def test_torque_episodes_are_bit_identical(kwargs):
    """Held torques: the same actuator stage and RK4 kernel, so the same bits, 600 steps."""
    actions = np.random.default_rng(1).uniform(-1.3, 1.3, (600, 8))  # some entries clipped
    compiled = _episode(SwimEnv(**kwargs), actions, seed=5)
    python = _episode(SwimEnv(compiled=False, **kwargs), actions, seed=5)
    assert len(compiled) == 601
    _assert_same_episode(compiled, python, atol=0.0)
    assert abs(compiled[-1][3]["x_position"]) + abs(compiled[-1][3]["y_position"]) > 1e-3


@pytest.mark.parametrize("reward_type", ["forward", "path"])
def test_gait_episodes_agree_to_round_off(reward_type):
    """The PD through its linear form (another summation order): round-off over 400 steps."""
    rng = np.random.default_rng(2)
    actions = np.clip(rng.normal(0.0, 0.5, (400, 3)), -1, 1)
    compiled = _episode(SwimEnv(action_type="gait", reward_type=reward_type), actions, seed=1)
    python = _episode(
        SwimEnv(action_type="gait", reward_type=reward_type, compiled=False), actions, seed=1
    )
    assert len(compiled) == 401
    _assert_same_episode(compiled, python, atol=1e-11)
    assert compiled[-1][3]["x_position"] > 0.5  # it swam


@pytest.mark.parametrize(
    ("kwargs", "action"),
    [
        ({"torque_limit": 100.0}, np.array([1.0, -1.0] * 4)),  # diverges in the first step
        ({"joint_limit": math.pi / 2}, np.array([1.0, -1.0] * 4)),  # folds after a few
    ],
)
def test_terminations_agree(kwargs, action):
    actions = np.tile(action, (50, 1))
    compiled = _episode(SwimEnv(**kwargs), actions, seed=0)
    python = _episode(SwimEnv(compiled=False, **kwargs), actions, seed=0)
    assert compiled[-1][2] and len(compiled) < 51
    _assert_same_episode(compiled, python, atol=0.0)


@pytest.mark.parametrize("compiled", [True, False])
def test_gait_divergence_keeps_the_state_and_charges_the_effort(compiled):
    """A diverging PD step: state at its start, forward reward 0, the control cost charged."""
    env = SwimEnv(action_type="gait", torque_limit=500.0, compiled=compiled)
    env.reset(seed=0)
    env._state[env.model.n_links + 2 :] = 900.0  # rates just inside the divergence bound
    if not compiled:
        env._loop.state = env.state
    start = env.state
    _, reward, terminated, _, info = env.step(np.ones(3))
    assert terminated and info["diverged"]
    np.testing.assert_array_equal(env.state, start)
    assert info["reward_forward"] == 0.0 and info["reward_ctrl"] < 0.0
    assert reward == info["reward_ctrl"]


def test_compiled_must_be_a_bool():
    with pytest.raises(ValueError, match="compiled=1"):
        SwimEnv(compiled=1)


def test_the_observed_angle_wrap_is_the_remainder_formula_bit_for_bit():
    """The kernel's wrap skips the remainder within a turn of [0, 2 pi): the same bits."""
    rng = np.random.default_rng(4)
    edges = np.array([m * math.pi for m in range(-7, 8)] + [0.0, -0.0, 5e-324, -5e-324])
    near = (edges[:, None] + rng.uniform(-1e-15, 1e-15, (edges.size, 200))).ravel()
    near = np.concatenate([near, np.nextafter(edges, math.inf), np.nextafter(edges, -math.inf)])
    angles = np.concatenate([edges, near, rng.uniform(-30.0, 30.0, 4000), [1e300, -1e300]])
    for angle in angles.tolist() + [math.inf, -math.inf, math.nan]:
        expected = (angle + math.pi) % (2.0 * math.pi) - math.pi  # Python's float remainder
        got = _wrap(angle)
        assert (got == expected and math.copysign(1, got) == math.copysign(1, expected)) or (
            math.isnan(got) and math.isnan(expected)
        ), angle
