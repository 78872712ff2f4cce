"""The vector env of uwsnake/Swim-v0 against Gymnasium's SyncVectorEnv of single envs."""

from __future__ import annotations

import math
import pathlib
import warnings

import numba
import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.vector import AutoresetMode  # noqa: E402

import uwsnake.envs  # noqa: E402, F401  (registers the environment)
from uwsnake.envs.batch import SwimBatch  # noqa: E402
from uwsnake.envs.spaces import GAIT_PHASE_SHIFT  # noqa: E402
from uwsnake.envs.swim import SwimEnv  # noqa: E402
from uwsnake.envs.vector import SwimVectorEnv  # noqa: E402
from uwsnake.references.commanded import CommandedUndulation  # noqa: E402

ENV_ID = "uwsnake/Swim-v0"


def vector(num_envs, **kwargs):
    return gymnasium.make_vec(
        ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs
    )


def sync(num_envs, autoreset_mode=AutoresetMode.NEXT_STEP, **kwargs):
    """N independent single envs on the SampledLoop path, Gymnasium's own autoreset."""
    return gymnasium.make_vec(
        ENV_ID,
        num_envs=num_envs,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": autoreset_mode},
        compiled=False,
        **kwargs,
    )


def _assert_same_info(ours, theirs, *, atol):
    assert ours.keys() == theirs.keys()
    for key, value in theirs.items():
        if key == "final_obs":
            for mine, other in zip(ours[key], value, strict=True):
                assert (mine is None) == (other is None)
                if other is not None:
                    np.testing.assert_allclose(mine, other, rtol=0, atol=atol)
        elif key == "final_info":
            _assert_same_info(ours[key], value, atol=atol)
        elif value.dtype == object:  # the gait tuples; ours is an (N, 3) array
            rows = [row if row is not None else (0.0, 0.0, 0.0) for row in value]
            np.testing.assert_allclose(ours[key], np.array(rows), rtol=0, atol=atol)
        else:
            assert ours[key].dtype == value.dtype, key
            np.testing.assert_allclose(ours[key], value, rtol=0, atol=atol, err_msg=key)


def _run_both(ours, theirs, *, steps, seed, atol):
    """Step both with the same random actions; return how many episodes ended."""
    obs_a, info_a = ours.reset(seed=seed)
    obs_b, info_b = theirs.reset(seed=seed)
    np.testing.assert_array_equal(obs_a, obs_b)
    _assert_same_info(info_a, info_b, atol=0.0)
    ours.action_space.seed(seed)
    ended = 0
    for _ in range(steps):
        actions = ours.action_space.sample()
        obs_a, rew_a, term_a, trunc_a, info_a = ours.step(actions)
        obs_b, rew_b, term_b, trunc_b, info_b = theirs.step(actions)
        np.testing.assert_allclose(obs_a, obs_b, rtol=0, atol=atol)
        np.testing.assert_allclose(rew_a, rew_b, rtol=0, atol=atol)
        np.testing.assert_array_equal(term_a, term_b)
        np.testing.assert_array_equal(trunc_a, trunc_b)
        _assert_same_info(info_a, info_b, atol=atol)
        ended += int(np.sum(term_a | trunc_a))
    return ended


@pytest.mark.parametrize(
    "mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP], ids=lambda m: m.value
)
def test_torque_batch_is_n_single_envs_with_their_autoreset(mode):
    """Terminations (joint limit) and truncations (6 steps) in the middle of the batch."""
    kwargs = {"joint_limit": 0.6, "max_episode_steps": 6, "torque_limit": 1.0}
    ours = vector(5, autoreset_mode=mode, **kwargs)
    assert ours.metadata["autoreset_mode"] == mode
    ended = _run_both(ours, sync(5, mode, **kwargs), steps=40, seed=11, atol=0.0)
    assert ended > 15


def test_gait_path_batch_is_n_single_envs():
    kwargs = {"action_type": "gait", "reward_type": "path", "max_episode_steps": 25}
    ours = vector(3, **kwargs)
    assert _run_both(ours, sync(3, **kwargs), steps=60, seed=4, atol=1e-11) == 6


def test_seeding_is_per_robot_and_reproducible():
    first, _ = vector(4).reset(seed=9)
    again, _ = vector(4).reset(seed=9)
    np.testing.assert_array_equal(first, again)
    listed, _ = vector(2).reset(seed=[11, 12])
    np.testing.assert_array_equal(listed, first[2:])  # robot i is seeded with seed + i
    assert len({tuple(row) for row in first}) == 4  # different starting states


def test_disabled_autoreset_needs_a_masked_reset():
    envs = vector(2, autoreset_mode="Disabled", joint_limit=0.3)
    envs.reset(seed=0)
    kick = np.array([[1.0, -1.0] * 4, [0.0] * 8], dtype=np.float32)
    terminated = np.zeros(2, dtype=bool)
    while not terminated[0]:
        _, _, terminated, _, _ = envs.step(kick)
    assert not terminated[1]
    with pytest.raises(gymnasium.error.ResetNeeded, match=r"robots \[0\]"):
        envs.step(kick)
    obs, info = envs.reset(options={"reset_mask": np.array([True, False])})
    assert info["_x_position"].tolist() == [True, False]
    assert np.max(np.abs(obs[0, 8:16])) == 0.0  # robot 0 at rest again
    _, _, terminated, _, _ = envs.step(np.zeros((2, 8), dtype=np.float32))
    assert not terminated.any()


def test_each_row_is_bit_identical_to_a_compiled_single_env():
    envs = vector(3)
    envs.reset(seed=2)
    singles = [gymnasium.make(ENV_ID) for _ in range(3)]
    for i, env in enumerate(singles):
        env.reset(seed=2 + i)
    rng = np.random.default_rng(0)
    for _ in range(30):
        actions = rng.uniform(-1, 1, (3, 8))
        obs, rewards, *_ = envs.step(actions)
        for i, env in enumerate(singles):
            single_obs, reward, *_ = env.step(actions[i])
            np.testing.assert_array_equal(obs[i], single_obs)
            assert rewards[i] == reward


@pytest.mark.parametrize("action_type", ["torque", "gait"])
def test_threads_change_no_number(action_type):
    """20 robots in 3 groups of whole lane blocks (8, 8, 4), each on a thread: the same bits."""
    kwargs = {"action_type": action_type, "joint_limit": 0.8, "max_episode_steps": 12}
    serial, threaded = vector(20, **kwargs), vector(20, **kwargs)
    threaded.unwrapped._batch.threads = 3  # more groups than this machine may have threads
    for envs in (serial, threaded):
        envs.reset(seed=5)
    rng = np.random.default_rng(3)
    ended = 0
    for _ in range(30):
        actions = rng.uniform(-1, 1, serial.action_space.shape)
        ours, theirs = threaded.step(actions), serial.step(actions)
        for mine, other in zip(ours[:4], theirs[:4], strict=True):
            np.testing.assert_array_equal(mine, other)
        assert ours[4].keys() == theirs[4].keys()
        for key, value in theirs[4].items():
            np.testing.assert_array_equal(ours[4][key], value, err_msg=key)
        ended += int(np.sum(theirs[2] | theirs[3]))
    assert ended > 20  # terminations and truncations in every group


def test_num_threads_reaches_the_batch():
    most = numba.config.NUMBA_NUM_THREADS
    envs = vector(2, num_threads=most)
    assert envs.unwrapped.num_threads == envs.unwrapped._batch.threads == most


def test_a_gait_batch_needs_the_pd_linear_form():
    torque, gait = SwimEnv(), SwimEnv(action_type="gait")
    with pytest.raises(ValueError, match="simulation.controller=.* has no linear form"):
        SwimBatch(
            2,
            torque._simulation,  # a HeldTorque agent
            scale=gait._scale,
            settings=gait._batch.settings,
            observation_size=gait.observation_space.shape[0],
        )


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"num_envs": 0}, "num_envs=0"),
        ({"autoreset_mode": "sometimes"}, "autoreset_mode='sometimes'"),
        ({"render_mode": "rgb_array"}, "render_mode='rgb_array'"),
        ({"compiled": False}, "compiled=False"),
        ({"max_episode_steps": 0}, "max_episode_steps=0"),
        ({"num_threads": 0}, "num_threads=0"),
        ({"num_threads": 10**6}, "num_threads=1000000"),
        ({"torque_limit": -1.0}, "torque_limit"),
    ],
)
def test_bad_arguments_name_the_parameter(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SwimVectorEnv(**{"num_envs": 2, **kwargs})


def test_bad_actions_and_step_before_reset():
    envs = vector(2)
    with pytest.raises(gymnasium.error.ResetNeeded, match="reset"):
        envs.step(np.zeros((2, 8)))
    envs.reset(seed=0)
    for actions in (np.zeros((3, 8)), np.zeros(8), np.full((2, 8), math.nan), "abc"):
        with pytest.raises(ValueError, match="action="):
            envs.step(actions)
    with pytest.raises(ValueError, match="reset_mask"):
        envs.reset(options={"reset_mask": np.zeros(2, dtype=bool)})
    with pytest.raises(ValueError, match="seed"):
        envs.reset(seed=[1, 2, 3])


def test_the_documented_snippet_runs():
    """The make_vec code block of docs/interop.md, with warnings as errors."""
    text = (pathlib.Path(__file__).resolve().parents[2] / "docs" / "interop.md").read_text()
    marker = "<!-- executed by tests/envs/test_envs_vector.py: make_vec -->\n```python\n"
    assert marker in text, "docs/interop.md lost the make_vec snippet"
    code = text.split(marker, 1)[1].split("\n```", 1)[0]
    namespace: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        exec(compile(code, "docs/interop.md:make_vec", "exec"), namespace)  # noqa: S102
    envs = namespace["envs"]
    assert isinstance(envs.unwrapped, SwimVectorEnv)
    assert namespace["observations"].shape == (16, 20)
    assert namespace["infos"]["torque"].shape == (16, 8)
    assert namespace["infos"]["time"].min() < 50 * 0.05  # joint_limit=1.5 ended episodes


def test_batched_gaits_are_commanded_undulations_bit_for_bit():
    """The batch's gait tables are CommandedUndulation's, through repeated and new commands."""
    env = SwimEnv(action_type="gait")
    batch = env.new_batch(3)
    batch.reset_rows(np.arange(3), np.zeros((3, env.model.state_size)))
    gaits = [CommandedUndulation(8, GAIT_PHASE_SHIFT) for _ in range(3)]
    rng = np.random.default_rng(8)
    offsets = np.arange(env.substeps)
    for step in range(12):
        actions = rng.uniform(-1.2, 1.2, (3, 3))
        actions[step % 3] = actions[(step + 1) % 3]  # some frequencies repeat, some clip
        active = np.array([True, step % 4 != 0, step % 3 != 1])
        counts = batch.counts.copy()
        batch.step(actions, active)
        for row in np.flatnonzero(active):
            amplitude, frequency_hz, offset = env.physical_action(actions[row]).tolist()
            t = counts[row] * env.physics_step
            gait = gaits[row]
            gait.command(
                t, amplitude=amplitude, frequency=2 * math.pi * frequency_hz, offset=offset
            )
            reference = gait(((counts[row] + offsets) * env.physics_step)[:, None])
            np.testing.assert_array_equal(batch._angles[row], reference.joint_angles)
            np.testing.assert_array_equal(batch._rates[row], reference.joint_rates)
