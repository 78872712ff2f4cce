"""
Training PPO on Swim-v0 (not run when the site is built)
========================================================

Train stable-baselines3 PPO on uwsnake/Swim-v0 on the CPU and show its return rise.

The agent chooses the gait (``action_type="gait"``, the default: amplitude, frequency and
offset of the lateral undulation that the environment's joint PD tracks, normalised to
[-1, 1]). Before and after training, the deterministic policy (the mean action) swims
``--eval-episodes`` episodes of the registered length (1000 steps, 50 s); the script prints
their mean return and mean speed. A fresh policy's mean action is about 0, the middle gait
A = pi/8, f = 0.5 Hz; PPO learns a faster one within 100k steps (docs/interop.md has the
measured numbers). ``--action-type torque`` trains on the joint torques instead, a much
harder problem that 100k steps of default PPO do not solve.

Needs the ``rl`` extra, ``pip install "uwsnake[rl]"`` (gymnasium and stable-baselines3, which
brings PyTorch: install a CPU build of torch first to keep the download small). 100k steps
take two to three minutes on one CPU core.

    python examples/train_ppo.py                 # 100k steps
    python examples/train_ppo.py --steps 2048    # a quick smoke run
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.monitor import Monitor

import uwsnake.envs  # noqa: F401  (registers the environment)

ENV_ID = "uwsnake/Swim-v0"


def evaluate(model: PPO, env: gymnasium.Env, *, episodes: int, seed: int) -> dict:
    """Mean return, speed along +x [m/s] and gait (A, f, |gamma|) of the policy's episodes."""
    returns, speeds, gaits = [], [], []
    for episode in range(episodes):
        observation, info = env.reset(seed=seed + episode)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(observation, deterministic=True)
            observation, reward, terminated, truncated, info = env.step(action)
            total += reward
            done = terminated or truncated
            if "gait" in info:
                gaits.append(np.abs(info["gait"]))
        returns.append(total)
        speeds.append(info["x_position"] / info["time"])
    mean_gait = tuple(np.mean(gaits, axis=0)) if gaits else None
    return {"return": np.mean(returns), "speed": np.mean(speeds), "gait": mean_gait}


def report(when: str, result: dict, episodes: int) -> None:
    """Print the mean return and speed, and the mean gait the policy chose (gait actions)."""
    line = f"mean episode return {when}: {result['return']:.3f} (mean speed "
    line += f"{result['speed']:.3f} m/s"
    if result["gait"] is not None:
        amplitude, frequency, offset = result["gait"]
        line += (
            f"; mean A = {amplitude:.3f} rad, f = {frequency:.3f} Hz, |gamma| = {offset:.3f} rad"
        )
    print(f"{line}; {episodes} episodes)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000, help="training steps")
    parser.add_argument("--eval-episodes", type=int, default=3, help="evaluation episodes")
    parser.add_argument("--action-type", choices=("gait", "torque"), default="gait")
    parser.add_argument(
        "--ctrl-cost-weight", type=float, help="control-cost weight (default: the env's)"
    )
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.steps < 1 or args.eval_episodes < 1:
        parser.error("--steps and --eval-episodes must be >= 1")
    torch.set_num_threads(1)  # a small MLP: one thread is fastest and leaves the others free

    options = {"action_type": args.action_type}
    if args.ctrl_cost_weight is not None:
        options["ctrl_cost_weight"] = args.ctrl_cost_weight
    env = Monitor(gymnasium.make(ENV_ID, **options))
    evaluation = gymnasium.make(ENV_ID, **options)
    model = PPO("MlpPolicy", env, seed=args.seed, device="cpu", verbose=0)
    episodes, seed = args.eval_episodes, 1000 + args.seed
    report("before training", evaluate(model, evaluation, episodes=episodes, seed=seed), episodes)
    start = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    elapsed = time.perf_counter() - start
    after = evaluate(model, evaluation, episodes=episodes, seed=seed)
    report(f"after {args.steps} steps", after, episodes)
    training = env.get_episode_rewards()  # the exploring (stochastic) policy's episodes
    if training:
        k = max(1, min(10, len(training) // 2))
        print(
            f"training episodes: {len(training)} in {elapsed:.0f} s; mean return of the first "
            f"{k} {np.mean(training[:k]):.3f}, of the last {k} {np.mean(training[-k:]):.3f}"
        )
    env.close()
    evaluation.close()


if __name__ == "__main__":
    main()
