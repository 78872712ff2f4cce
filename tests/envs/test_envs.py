"""Tests of the Gymnasium environment uwsnake/Swim-v0."""

from __future__ import annotations

import math
import pathlib
import subprocess
import sys
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import uwsnake.envs  # noqa: E402, F401  (registers the environment)
from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate  # noqa: E402
from uwsnake.control import JointPD  # noqa: E402
from uwsnake.envs.kernel import FACTS, describe  # noqa: E402
from uwsnake.envs.spaces import GAIT_PHASE_SHIFT  # noqa: E402
from uwsnake.envs.swim import SwimEnv  # noqa: E402
from uwsnake.sim import Integration  # noqa: E402

ENV_ID = "uwsnake.envs:uwsnake/Swim-v0"


def gait_action(amplitude, frequency_hz, offset):
    """The normalised gait action, from the docstring's table (A, f, gamma in [-1, 1])."""
    return np.array(
        [amplitude / (math.pi / 8) - 1.0, 2.0 * frequency_hz - 1.0, offset / (math.pi / 8)]
    )


PAPER_GAIT = gait_action(math.pi / 8, 0.15, 0.0)  # A = pi/8, omega = 0.3 pi rad/s (Sec. 4)


def make(**kwargs):
    return gymnasium.make(ENV_ID, **kwargs)


# -- API conformance --------------------------------------------------------------------------


@pytest.mark.parametrize("action_type", ["torque", "gait"])
@pytest.mark.parametrize("reward_type", ["forward", "path"])
def test_check_env_passes_without_warnings(action_type, reward_type):
    env = make(action_type=action_type, reward_type=reward_type)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    env.close()


def test_make_registers_once_and_dt_is_the_control_period():
    env = make()
    assert env.spec.id == "uwsnake/Swim-v0"
    assert env.spec.max_episode_steps == uwsnake.envs.MAX_EPISODE_STEPS
    assert env.unwrapped.dt == 0.05
    assert env.unwrapped.substeps == 5
    assert env.unwrapped.physics_step == pytest.approx(0.01)
    assert env.unwrapped.metadata["render_fps"] == 20
    other = make(sample_time=0.1)
    assert other.unwrapped.dt == 0.1 and other.unwrapped.substeps == 10
    assert other.unwrapped.metadata["render_fps"] == 10
    # re-running the registration code does not register twice (gymnasium would warn)
    import importlib

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        importlib.reload(uwsnake.envs)
    assert [str(w.message) for w in caught] == []


def test_spaces_have_the_documented_shapes():
    env = SwimEnv(torque_limit=0.8)
    n = env.model.n_links
    assert env.action_space.shape == (n - 1,) and env.action_space.dtype == np.float32
    assert env.observation_space.shape == (2 * n + 2,)
    assert SwimEnv(include_position=True).observation_space.shape == (2 * n + 4,)
    gait = SwimEnv(action_type="gait").action_space
    assert gait.shape == (3,) and gait.dtype == np.float32
    for space in (env.action_space, gait):  # normalised, whatever the physical range
        assert np.all(space.low == -1.0) and np.all(space.high == 1.0)


def test_torque_in_info_is_the_clipped_action_times_the_limit():
    env = SwimEnv(torque_limit=0.3)
    env.reset(seed=0)
    rng = np.random.default_rng(1)
    for _ in range(5):
        action = rng.uniform(-1.6, 1.6, 8).astype(np.float32)  # some entries are clipped
        _, _, _, _, info = env.step(action)
        expected = 0.3 * np.clip(action.astype(np.float64), -1.0, 1.0)
        np.testing.assert_array_equal(info["torque"], expected)
        np.testing.assert_array_equal(env.physical_action(action), expected)
        assert "gait" not in info
    assert np.max(np.abs(info["torque"])) == pytest.approx(0.3)
    np.testing.assert_allclose(env.normalised_action([0.3, -0.15] * 4), [1.0, -0.5] * 4)


def test_gait_in_info_is_the_documented_scaling():
    env = SwimEnv(action_type="gait")
    env.reset(seed=0)
    for action, expected in (
        ([0.0, 0.0, 0.0], (math.pi / 8, 0.5, 0.0)),
        ([-1.0, -1.0, -1.0], (0.0, 0.0, -math.pi / 8)),
        ([1.0, 1.0, 1.0], (math.pi / 4, 1.0, math.pi / 8)),
        ([3.0, -2.0, 0.5], (math.pi / 4, 0.0, math.pi / 16)),  # clipped to [-1, 1] first
        (PAPER_GAIT, (math.pi / 8, 0.15, 0.0)),
    ):
        _, _, _, _, info = env.step(np.array(action))
        np.testing.assert_allclose(info["gait"], expected, rtol=1e-12, atol=1e-15)
        assert info["torque"].shape == (8,) and np.max(np.abs(info["torque"])) <= 0.5
    np.testing.assert_allclose(
        env.normalised_action([math.pi / 8, 0.15, 0.0]), [0.0, -0.7, 0.0], atol=1e-7
    )
    assert env.normalised_action([0.0, 0.0, 0.0]).dtype == np.float32


def test_step_needs_a_reset_before_the_first_step_and_after_a_termination():
    env = SwimEnv(joint_limit=0.2)
    with pytest.raises(gymnasium.error.ResetNeeded, match="reset"):
        env.step(np.zeros(8))
    env.reset(seed=0)
    terminated, steps = False, 0
    while not terminated:
        _, _, terminated, _, _ = env.step(np.array([1.0, -1.0] * 4))
        steps += 1
    assert steps < 20
    with pytest.raises(gymnasium.error.ResetNeeded, match="reset"):
        env.step(np.zeros(8))
    env.reset(seed=0)
    assert not env.step(np.zeros(8))[2]


def test_stable_baselines3_env_checker_passes_without_warnings():
    env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    for action_type in ("torque", "gait"):
        for env in (SwimEnv(action_type=action_type), make(action_type=action_type)):
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                env_checker.check_env(env, warn=True)
            env.close()


def test_import_uwsnake_does_not_import_gymnasium():
    code = "import sys, uwsnake; assert 'gymnasium' not in sys.modules, 'gymnasium imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_missing_gymnasium_gives_an_install_hint():
    code = (
        "import sys; sys.modules['gymnasium'] = None\n"
        "try:\n    import uwsnake.envs\nexcept ImportError as e:\n    print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert 'pip install "uwsnake[rl]"' in out.stdout


# -- determinism ------------------------------------------------------------------------------


def _rollout(env, seed, steps=30):
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    observations, rewards = [obs], []
    for _ in range(steps):
        obs, reward, *_ = env.step(env.action_space.sample())
        observations.append(obs)
        rewards.append(reward)
    return np.array(observations), np.array(rewards)


@pytest.mark.parametrize("action_type", ["torque", "gait"])
def test_same_seed_gives_bit_identical_rollouts(action_type):
    obs_a, rew_a = _rollout(make(action_type=action_type), seed=7)
    obs_b, rew_b = _rollout(make(action_type=action_type), seed=7)
    assert np.array_equal(obs_a, obs_b)
    assert np.array_equal(rew_a, rew_b)


def test_different_seed_gives_a_different_initial_state():
    env = SwimEnv()
    first, _ = env.reset(seed=1)
    state_1 = env.state
    second, _ = env.reset(seed=2)
    assert not np.array_equal(first, second)
    assert not np.array_equal(state_1, env.state)


def test_starting_state_is_a_nearly_straight_robot_at_rest_at_the_origin():
    env = SwimEnv(reset_noise_scale=0.2)
    model = env.model
    n = model.n_links
    headings = []
    for seed in range(20):
        env.reset(seed=seed)
        x = env.state
        assert np.all(x[n:] == 0.0)  # CM at the origin, at rest
        assert np.all(np.abs(model.joint_angles(x)) <= 0.02 + 1e-12)
        headings.append(model.heading(x))
    assert max(np.abs(headings)) <= 0.2
    assert max(np.abs(headings)) > 0.1  # actually spread over the range


# -- physics ----------------------------------------------------------------------------------


@pytest.mark.parametrize(("sample_time", "substeps"), [(0.02, 2), (0.05, 5), (0.01, 1)])
def test_torque_steps_reproduce_simulate(sample_time, substeps):
    """The env is the simulator's plant: JointPD torques give simulate's states to 1e-12."""
    env = SwimEnv(sample_time=sample_time, substeps=substeps)
    env.reset(seed=3)
    x0 = env.state
    n = env.model.n_links
    steps = 60
    gait = LateralUndulation(n - 1, math.pi / 8, frequency=0.3 * math.pi)
    controller = JointPD(n, sample_time)
    result = simulate(
        FullModel(SnakeParams()),
        controller,
        gait,
        duration=steps * sample_time,
        x0=x0,
        integration=Integration(integrator="rk4", substeps=substeps),
        torque_limit=env.torque_limit,
        compiled=False,  # the Python loop: the same update() calls as the env's stepping
    )
    states = [x0]
    for k in range(steps):
        t = k * sample_time
        u = controller.update(t, env.state, gait(t))
        _, _, _, _, info = env.step(u / env.torque_limit)
        np.testing.assert_allclose(info["torque"], np.clip(u, -0.5, 0.5), rtol=0, atol=1e-15)
        states.append(env.state)
    states = np.array(states)
    assert np.abs(states[-1, n]) > 1e-3  # it moved
    np.testing.assert_allclose(states, result.states, rtol=0, atol=1e-12)


def test_gait_action_reproduces_simulate_with_pd_at_the_physics_rate():
    env = SwimEnv(action_type="gait")
    env.reset(seed=4)
    x0 = env.state
    n = env.model.n_links
    steps = 40
    amplitude, frequency, offset = 0.3, 0.4, 0.05
    gait = LateralUndulation(
        n - 1,
        amplitude,
        frequency=2.0 * math.pi * frequency,
        phase_shift=GAIT_PHASE_SHIFT,
        offset=offset,
    )
    result = simulate(
        FullModel(SnakeParams()),
        JointPD(n, env.physics_step),
        gait,
        duration=steps * env.dt,
        x0=x0,
        integration=Integration(integrator="rk4", substeps=1),
        torque_limit=env.torque_limit,
    )
    states = [x0]
    for _ in range(steps):
        env.step(gait_action(amplitude, frequency, offset))
        states.append(env.state)
    np.testing.assert_allclose(
        np.array(states), result.states[:: env.substeps], rtol=0, atol=1e-12
    )


def test_gait_phase_is_continuous_when_the_frequency_changes():
    from uwsnake.references.commanded import CommandedUndulation

    gait = CommandedUndulation(8, GAIT_PHASE_SHIFT)
    gait.command(0.0, amplitude=0.3, frequency=2 * math.pi * 0.5, offset=0.0)
    switch = 0.05
    before = gait(switch)
    gait.command(switch, amplitude=0.3, frequency=2 * math.pi * 0.2, offset=0.0)
    after = gait(switch)
    # the angle is continuous; the rate jumps by the frequency ratio (same phase, new omega)
    np.testing.assert_allclose(after.joint_angles, before.joint_angles, rtol=0, atol=1e-15)
    np.testing.assert_allclose(after.joint_rates, 0.4 * before.joint_rates, rtol=1e-12)
    # and the phase advanced by omega * t over the first command: psi = 2 pi 0.5 * 0.05
    expected = 0.3 * np.sin(2 * math.pi * 0.5 * switch + np.arange(8) * GAIT_PHASE_SHIFT)
    np.testing.assert_allclose(before.joint_angles, expected, rtol=0, atol=1e-15)


def test_gait_action_swims_forward_and_forward_reward_matches_its_definition():
    env = make(action_type="gait", reset_noise_scale=0.0)
    obs, info = env.reset(seed=0)
    forward_speeds = []
    for _ in range(120):
        x_before = info["x_position"]
        obs, reward, terminated, truncated, info = env.step(PAPER_GAIT)
        assert not terminated and not truncated
        forward_speeds.append(obs[-2])
        dt = env.unwrapped.dt
        expected = (info["x_position"] - x_before) / dt  # target +x, weight 1
        assert info["reward_forward"] == pytest.approx(expected, rel=1e-9, abs=1e-12)
        assert reward == pytest.approx(info["reward_forward"] + info["reward_ctrl"])
        assert info["reward_ctrl"] < 0
        assert obs[-2] == pytest.approx(info["forward_speed"])
    # after the start-up transient the robot swims head first at about the paper's 0.1 m/s
    assert np.mean(forward_speeds[40:]) > 0.05
    assert info["x_position"] > 0.3


def test_target_heading_rotates_the_forward_reward():
    heading = 0.8 * math.pi
    env = SwimEnv(
        action_type="gait", reset_noise_scale=0.0, target_heading=heading, forward_reward_weight=3
    )
    _, info = env.reset(seed=0)
    total = 0.0
    for _ in range(80):
        before = info
        _, reward, _, _, info = env.step(PAPER_GAIT)
        dx = info["x_position"] - before["x_position"]
        dy = info["y_position"] - before["y_position"]
        expected = 3 * (math.cos(heading) * dx + math.sin(heading) * dy) / env.dt
        assert info["reward_forward"] == pytest.approx(expected, rel=1e-9, abs=1e-12)
        total += reward
    assert total < 0  # swimming along +x moves away from the target direction


def test_path_reward_terms():
    env = SwimEnv(action_type="gait", reward_type="path", cross_track_weight=2.0)
    env.reset(seed=5)
    for _ in range(20):
        _, reward, _, _, info = env.step(gait_action(math.pi / 8, 0.15, 0.1))
    assert info["cross_track_error"] == info["y_position"]
    assert info["reward_cross_track"] == pytest.approx(-2.0 * abs(info["y_position"]))
    terms = info["reward_forward"] + info["reward_cross_track"] + info["reward_ctrl"]
    assert reward == pytest.approx(terms)


def test_control_cost_is_on_the_clipped_torque():
    env = SwimEnv(ctrl_cost_weight=0.3)
    env.reset(seed=0)
    action = np.full(env.action_space.shape, 2.0)  # clipped to 1, 0.5 N m
    _, _, _, _, info = env.step(action)
    assert info["reward_ctrl"] == pytest.approx(-0.3 * 8 * 0.25)
    np.testing.assert_array_equal(info["torque"], np.full(8, 0.5))


def _mean_reward_terms(env, action, steps, *, skip):
    env.reset(seed=0)
    rows = []
    for k in range(steps):
        _, reward, terminated, _, info = env.step(action)
        assert not terminated
        if k >= skip:
            rows.append((reward, info["reward_forward"], info["reward_ctrl"]))
    return np.mean(rows, axis=0)


def test_default_weights_pay_a_good_gait_and_nothing_for_doing_nothing():
    # the paper's gait, PD-tracked: measured 0.102 m/s and sum(u^2) = 0.012 (N m)^2 per step
    gait = SwimEnv(action_type="gait")
    reward, forward, ctrl = _mean_reward_terms(gait, PAPER_GAIT, 600, skip=200)
    assert forward == pytest.approx(0.102, rel=0.05)
    assert ctrl == pytest.approx(-0.01 * 0.012, rel=0.1)
    assert reward > 0.09 and -ctrl < 0.01 * forward
    # faster gaits earn more: the cost does not make the fastest gait a loss
    fast, _, _ = _mean_reward_terms(gait, gait_action(math.pi / 8, 1.0, 0.0), 400, skip=200)
    assert fast > 3 * reward
    # zero torque: the robot at rest stays at rest and earns exactly 0
    torque = SwimEnv()
    np.testing.assert_array_equal(_mean_reward_terms(torque, np.zeros(8), 100, skip=0), 0.0)
    # the straight gait (A = 0, f = 0): the PD only removes the small initial joint noise
    still = _mean_reward_terms(gait, np.array([-1.0, -1.0, 0.0]), 200, skip=0)
    np.testing.assert_allclose(still, 0.0, atol=1e-4)
    # a fresh policy's exploring torques, clip(N(0, 1), -1, 1): cost ~0.010 per step
    torque.reset(seed=0)
    rng = np.random.default_rng(0)
    costs = [torque.step(np.clip(rng.normal(size=8), -1, 1))[4]["reward_ctrl"] for _ in range(200)]
    assert np.mean(costs) == pytest.approx(-0.01 * 8 * 0.25 * 0.516, rel=0.1)


def wrap(angle):
    return (np.asarray(angle) + math.pi) % (2 * math.pi) - math.pi


@pytest.mark.parametrize("seed", range(4))
def test_observation_is_the_documented_state_function(seed):
    env = SwimEnv(include_position=True)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    for _ in range(10):  # random torques: joints may fold past +-pi (wrapped)
        obs, *_ = env.step(env.action_space.sample())
    model, x = env.model, env.state
    n = model.n_links
    heading = model.heading(x)
    c, s = math.cos(heading), math.sin(heading)
    rotation = np.array([[c, s], [-s, c]])  # global -> body frame
    np.testing.assert_allclose(wrap(obs[: n - 1] - model.joint_angles(x)), 0.0, atol=1e-12)
    assert np.all(np.abs(obs[: n - 1]) <= math.pi)
    np.testing.assert_allclose(obs[n - 1 : 2 * n - 2], model.joint_rates(x), atol=1e-14)
    assert wrap(obs[2 * n - 2] - heading) == pytest.approx(0.0, abs=1e-12)
    assert obs[2 * n - 1] == pytest.approx(np.mean(x[n + 2 : 2 * n + 2]))
    np.testing.assert_allclose(obs[2 * n : 2 * n + 2], rotation @ model.cm_velocity(x))
    np.testing.assert_array_equal(obs[2 * n + 2 :], x[n : n + 2])
    assert obs in env.observation_space


def test_heading_is_wrapped():
    env = SwimEnv(reset_noise_scale=math.pi)
    for seed in range(40):
        obs, _ = env.reset(seed=seed)
        assert -math.pi <= obs[2 * env.model.n_links - 2] <= math.pi
    env._state[: env.model.n_links] += 4 * math.pi + 0.25
    obs, facts = np.empty(env.observation_space.shape), np.empty(len(FACTS))
    describe(env._state, env._batch.settings, obs, facts)
    heading = obs[2 * env.model.n_links - 2]
    assert heading == pytest.approx(float(np.mean(env._state[:9])) - 4 * math.pi)


def test_divergence_terminates_with_info():
    env = SwimEnv(torque_limit=100.0)
    env.reset(seed=0)
    start = env.state
    obs, reward, terminated, truncated, info = env.step(
        np.array([1.0, -1.0] * 4, dtype=np.float32)
    )
    assert terminated and not truncated and info["diverged"]
    assert np.all(np.isfinite(obs)) and math.isfinite(reward)
    assert info["reward_forward"] == 0.0
    np.testing.assert_array_equal(env.state, start)


def test_step_after_a_termination_or_before_reset_raises_reset_needed():
    # Gymnasium's Env.step: at the end of an episode, reset() must be called
    env = SwimEnv(torque_limit=100.0)
    with pytest.raises(gymnasium.error.ResetNeeded, match="no episode has started"):
        env.step(np.zeros(8))
    start, _ = env.reset(seed=0)
    alternating = np.array([1.0, -1.0] * 4, dtype=np.float32)
    obs, _, terminated, _, info = env.step(env.action_space.high * alternating)  # 100 N m
    assert terminated and info["diverged"]
    before = env.state
    for _ in range(2):  # not once: every further step, and nothing moves
        with pytest.raises(gymnasium.error.ResetNeeded, match=r"t = 0.05 s \(diverged=True\)"):
            env.step(np.zeros(8))
        np.testing.assert_array_equal(env.state, before)
    again, _ = env.reset(seed=0)  # a new episode, from the start
    np.testing.assert_array_equal(again, start)
    obs, _, terminated, _, info = env.step(np.zeros(8))
    assert not terminated and info["time"] == pytest.approx(0.05)
    # a joint-limit termination ends the episode the same way
    folding = SwimEnv(joint_limit=math.pi / 2)
    folding.reset(seed=0)
    while not folding.step(folding.action_space.high * alternating)[2]:
        pass
    with pytest.raises(gymnasium.error.ResetNeeded, match="diverged=False"):
        folding.step(np.zeros(8))


def test_vector_autoreset_restarts_a_terminated_episode():
    # the vector envs' autoreset calls reset() after a termination, so they never hit the error
    envs = gymnasium.vector.SyncVectorEnv([lambda: SwimEnv(torque_limit=100.0)])
    envs.reset(seed=3)
    kick = envs.single_action_space.high * np.array([1.0, -1.0] * 4, dtype=np.float32)
    _, _, terminated, _, _ = envs.step(kick[None, :])
    assert terminated[0]
    obs, reward, terminated, truncated, _ = envs.step(np.zeros((1, 8), dtype=np.float32))
    assert not terminated[0] and not truncated[0] and reward[0] == 0.0
    assert np.all(np.isfinite(obs)) and np.max(np.abs(obs[0][8:16])) == 0.0  # at rest again
    envs.close()


def test_joint_limit_terminates_folded_robots():
    env = SwimEnv(joint_limit=math.pi / 2)
    env.reset(seed=0)
    steps = 0
    terminated = False
    while not terminated and steps < 40:
        _, _, terminated, _, info = env.step(np.array([1.0, -1.0] * 4))
        steps += 1
    assert terminated and info["joint_limit_exceeded"] and not info["diverged"]
    assert np.max(np.abs(env.model.joint_angles(env.state))) > math.pi / 2
    assert steps > 1
    # the gait action stays inside the limit, and without a limit nothing terminates
    gait = SwimEnv(action_type="gait", joint_limit=math.pi / 2)
    gait.reset(seed=0)
    for _ in range(100):
        assert not gait.step(gait.action_space.high)[2]
    free = SwimEnv()
    free.reset(seed=0)
    for _ in range(40):
        _, _, terminated, _, info = free.step(np.array([1.0, -1.0] * 4))
        assert not terminated and not info["joint_limit_exceeded"]


def test_current_overrides_params():
    env = SwimEnv(current=(0.1, -0.05))
    assert env.model.params.current == (0.1, -0.05)
    env.reset(seed=0)
    for _ in range(20):
        _, _, _, _, info = env.step(np.zeros(8))
    assert info["x_position"] > 0.0 and info["y_position"] < 0.0  # drifts with the current


# -- rendering --------------------------------------------------------------------------------


@pytest.mark.parametrize("kwargs", [{}, {"current": (0.05, 0.02), "reward_type": "path"}])
def test_rgb_array_render(kwargs):
    env = make(render_mode="rgb_array", action_type="gait", **kwargs)
    env.reset(seed=0)
    for _ in range(10):
        env.step(PAPER_GAIT)
    image = env.render()
    assert image.shape == (480, 480, 3) and image.dtype == np.uint8
    colours = np.unique(image.reshape(-1, 3), axis=0)
    assert len(colours) > 20  # not blank
    # the body (dark) and the head marker (red) are drawn
    assert np.any(np.all(image < 80, axis=-1))
    assert np.any((image[..., 0] > 180) & (image[..., 1] < 110) & (image[..., 2] < 130))
    env.close()
    env.close()


def test_render_size_is_the_width_and_height_arguments():
    env = make(render_mode="rgb_array", width=320, height=200)
    env.reset(seed=0)
    image = env.render()
    assert image.shape == (200, 320, 3) and image.dtype == np.uint8
    assert np.any(np.all(image < 80, axis=-1))  # the body is drawn
    env.close()


def test_the_documented_snippet_runs():
    """The code block of docs/interop.md's Gymnasium section, with warnings as errors."""
    text = (pathlib.Path(__file__).resolve().parents[2] / "docs" / "interop.md").read_text()
    marker = "<!-- executed by tests/envs/test_envs.py: gymnasium -->\n```python\n"
    assert marker in text, "docs/interop.md lost the Gymnasium snippet"
    code = text.split(marker, 1)[1].split("\n```", 1)[0]
    namespace: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        exec(compile(code, "docs/interop.md:gymnasium", "exec"), namespace)  # noqa: S102
    np.testing.assert_allclose(namespace["gait"], (math.pi / 8, 0.15, 0.0), rtol=1e-6)
    assert namespace["torque"].shape == (8,)
    assert namespace["env"].render().shape == (360, 640, 3)


def test_render_without_mode_returns_none():
    env = SwimEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render mode"):
        assert env.render() is None


# -- argument validation ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("params", "paper"),
        ("sample_time", 0.0),
        ("sample_time", 2.0),
        ("sample_time", float("nan")),
        ("substeps", 2),
        ("substeps", 5.0),
        ("torque_limit", -1.0),
        ("torque_limit", float("inf")),
        ("action_type", "velocity"),
        ("reward_type", "speed"),
        ("forward_reward_weight", -1.0),
        ("ctrl_cost_weight", -0.1),
        ("cross_track_weight", "1"),
        ("target_heading", float("inf")),
        ("reset_noise_scale", 4.0),
        ("include_position", 1),
        ("current", (0.1,)),
        ("joint_limit", 0.0),
        ("joint_limit", 4.0),
        ("render_mode", "human"),
        ("width", 8),
        ("width", 320.0),
        ("height", True),
    ],
)
def test_bad_arguments_raise_value_error_naming_them(name, value):
    with pytest.raises(ValueError, match=name):
        SwimEnv(**{name: value})


def test_bad_action_shape_raises():
    env = SwimEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="action"):
        env.step(np.full(8, np.nan))
