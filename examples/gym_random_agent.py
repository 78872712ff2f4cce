"""
Gymnasium: a fixed gait, then random gait actions
=================================================

Drive uwsnake/Swim-v0 with a fixed gait, then with random gait actions, for 200 steps each.

The fixed gait is the paper's (A = pi/8, omega = 0.3 pi rad/s = 0.15 Hz, no offset), tracked
by the environment's internal joint PD controller. Actions are normalised to [-1, 1]: the
environment's ``normalised_action`` turns the physical gait into one, and ``info["gait"]``
reports the physical gait of each step. Needs the ``rl`` extra
(``pip install "uwsnake[rl]"``); runs headless in a few seconds.

    python examples/gym_random_agent.py
"""

from __future__ import annotations

import math

import gymnasium

STEPS = 200
PAPER_GAIT = (math.pi / 8, 0.15, 0.0)  # A [rad], f [Hz], gamma [rad]


def run(env: gymnasium.Env, policy, seed: int = 0) -> tuple[float, dict]:
    """Run ``STEPS`` steps of ``policy(observation)``; return the total reward and last info."""
    observation, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    total = 0.0
    for _ in range(STEPS):
        observation, reward, terminated, truncated, info = env.step(policy(observation))
        total += reward
        if terminated or truncated:
            break
    return total, info


def main() -> None:
    env = gymnasium.make("uwsnake.envs:uwsnake/Swim-v0", action_type="gait")
    duration = STEPS * env.unwrapped.dt
    paper = env.unwrapped.normalised_action(PAPER_GAIT)  # (0, -0.7, 0)
    print(f"paper gait A = {PAPER_GAIT[0]:.4f} rad, f = {PAPER_GAIT[1]} Hz: action {paper}")
    for name, policy in (
        ("fixed paper gait", lambda _obs: paper),
        ("random gait actions", lambda _obs: env.action_space.sample()),
    ):
        total, info = run(env, policy)
        print(
            f"{name:>20}: total reward {total:8.3f} over {duration:g} s; "
            f"CM at ({info['x_position']:.3f}, {info['y_position']:.3f}) m, "
            f"mean speed along +x {info['x_position'] / duration:.3f} m/s; last gait "
            f"A = {info['gait'][0]:.3f} rad, f = {info['gait'][1]:.3f} Hz"
        )
    env.close()


if __name__ == "__main__":
    main()
