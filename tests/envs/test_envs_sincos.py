"""uwsnake/Swim-v0 with ``sincos="polynomial"``: one env and each row of a batch, the same bits."""

from __future__ import annotations

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import uwsnake.envs  # noqa: E402, F401  (registers the environment)
from uwsnake.envs.swim import SwimEnv  # noqa: E402
from uwsnake.envs.vector import SwimVectorEnv  # noqa: E402

ENV_ID = "uwsnake/Swim-v0"
ROWS = (0, 15, 16)  #: first and last lane of the first block, the lone robot of the second


def _singles(action_type, seed):
    """Single envs made by gymnasium.make, one per row of ROWS, seeded as the batch's rows."""
    envs = {}
    for row in ROWS:
        env = gymnasium.make(ENV_ID, action_type=action_type, sincos="polynomial")
        env.reset(seed=seed + row)
        envs[row] = env
    return envs


@pytest.mark.parametrize(("action_type", "steps"), [("torque", 12), ("gait", 4)])
@pytest.mark.parametrize("threads", [1, 2])
def test_a_single_env_is_each_row_of_a_batch_bit_for_bit(action_type, steps, threads):
    """17 robots (a block of 16 and a padded one), 1 or 2 threads: rows are single envs."""
    envs = gymnasium.make_vec(
        ENV_ID,
        num_envs=17,
        vectorization_mode="vector_entry_point",
        action_type=action_type,
        sincos="polynomial",
    )
    envs.unwrapped._batch.threads = threads  # groups of whole blocks whatever the machine
    envs.reset(seed=7)
    singles = _singles(action_type, 7)
    rng = np.random.default_rng(1)
    for _ in range(steps):
        actions = rng.uniform(-1.0, 1.0, envs.action_space.shape).astype(np.float32)
        obs, rewards, terminated, _, infos = envs.step(actions)
        for row, env in singles.items():
            single_obs, reward, single_terminated, _, info = env.step(actions[row])
            np.testing.assert_array_equal(obs[row], single_obs)
            assert rewards[row] == reward
            assert terminated[row] == single_terminated
            for key in ("x_position", "forward_speed", "reward_ctrl", "torque"):
                np.testing.assert_array_equal(infos[key][row], info[key], err_msg=key)


def test_the_polynomial_rounds_differently_but_within_round_off():
    """Same seed and actions: the options' trajectories differ in their last bits only."""
    libm, polynomial = SwimEnv(), SwimEnv(sincos="polynomial")
    rng = np.random.default_rng(2)
    obs_a, _ = libm.reset(seed=3)
    obs_b, _ = polynomial.reset(seed=3)
    differs = False
    for _ in range(10):
        action = rng.uniform(-1.0, 1.0, libm.action_space.shape)
        obs_a = libm.step(action)[0]
        obs_b = polynomial.step(action)[0]
        np.testing.assert_allclose(obs_b, obs_a, rtol=1e-9, atol=1e-12)
        differs = differs or not np.array_equal(obs_a, obs_b)
    assert differs  # the polynomial is the one in use


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"sincos": "fast"}, r"sincos='fast'; valid: \['libm', 'polynomial'\]"),
        ({"sincos": 1}, "sincos=1; valid"),
        ({"sincos": "polynomial", "compiled": False}, "sincos='polynomial' with compiled=False"),
    ],
)
def test_bad_sincos_names_the_parameter(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SwimEnv(**kwargs)
    if "compiled" not in kwargs:  # the vector env refuses compiled=False by itself
        with pytest.raises(ValueError, match=match):
            SwimVectorEnv(2, **kwargs)
