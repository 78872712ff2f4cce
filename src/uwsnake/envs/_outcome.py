"""What a step of ``uwsnake/Swim-v0`` reports: the observation, the ``info`` facts and the reward.

:func:`describe` turns a plant state into the observation (SwimEnv's Observation Space) and
the facts of the state; :func:`conclude` adds those of a step (speeds over the step, the
reward terms of SwimEnv's Rewards, divergence and the joint limit). Both the compiled step
(:mod:`uwsnake.envs.kernel`) and the Python path (:class:`uwsnake.sim.SampledLoop`) call them.
The per-row results go into ``facts`` at the ``FACT_*`` indices; the env's scalar settings come
packed in ``settings`` at the ``SET_*`` indices (:func:`pack_settings`).
"""

from __future__ import annotations

import math

import numpy as np

from uwsnake._compiled import njit
from uwsnake.envs.spaces import MAX_RATE, POSITION_BOUND
from uwsnake.models.compiled import SINCOS_MODES

__all__ = [
    "FACTS",
    "STATE_FACTS",
    "all_finite",
    "conclude",
    "describe",
    "pack_settings",
]

#: The ``info`` entries of ``facts``, in their column order.
FACTS = (
    "x_position",
    "y_position",
    "distance_from_origin",
    "forward_speed",
    "lateral_speed",
    "heading",
    "x_velocity",
    "y_velocity",
    "reward_forward",
    "reward_ctrl",
    "cross_track_error",
    "reward_cross_track",
    "reward",
    "diverged",
    "joint_limit_exceeded",
)
#: How many leading ``FACTS`` describe the state alone (the reset's ``info``).
STATE_FACTS = 6
(
    FACT_X,
    FACT_Y,
    FACT_DISTANCE,
    FACT_FORWARD,
    FACT_LATERAL,
    FACT_HEADING,
    FACT_VX,
    FACT_VY,
    FACT_REWARD_FORWARD,
    FACT_REWARD_CTRL,
    FACT_CROSS_TRACK,
    FACT_REWARD_CROSS_TRACK,
    FACT_REWARD,
    FACT_DIVERGED,
    FACT_FOLDED,
) = range(len(FACTS))

(
    SET_SAMPLE_TIME,
    SET_STEP,
    SET_SUBSTEPS,
    SET_MAX_RATE,
    SET_JOINT_LIMIT,
    SET_FORWARD_WEIGHT,
    SET_CTRL_WEIGHT,
    SET_CROSS_TRACK_WEIGHT,
    SET_DIRECTION_X,
    SET_DIRECTION_Y,
    SET_PATH,
    SET_POSITION,
    SET_POSITION_BOUND,
    SET_GAIT,
    SET_SINCOS,
    N_SETTINGS,
) = range(16)


def pack_settings(
    *,
    sample_time: float,
    substeps: int,
    joint_limit: float | None,
    reward,
    include_position: bool,
    gait: bool,
    max_rate: float = MAX_RATE,
    position_bound: float = POSITION_BOUND,
    sincos: str = "libm",
) -> np.ndarray:
    """The env's scalar settings as the ``settings`` vector of :func:`step_rows`.

    Parameters
    ----------
    sample_time : float
        The env's control period [s].
    substeps : int
        RK4 steps (torque) or PD samples (gait) per control period.
    joint_limit : float or None
        Largest joint angle magnitude [rad] before the episode ends; None: no limit.
    reward : Reward
        The env's :class:`~uwsnake.envs.rewards.Reward`.
    include_position, gait : bool
        Whether the observation ends with the CM position; whether the action is a gait.
    max_rate, position_bound : float, optional
        The divergence bound on the rates [rad/s, m/s] and the observed position's [m].
    sincos : str, optional
        The plant's sines and cosines, a key of ``uwsnake.models.compiled.SINCOS_MODES``:
        ``"libm"`` the C library's (default), ``"polynomial"`` the lanes' (every row through
        the lanes).

    Returns
    -------
    ndarray, shape (N_SETTINGS,)
        The settings at the ``SET_*`` indices.
    """
    settings = np.zeros(N_SETTINGS)
    settings[SET_SAMPLE_TIME] = sample_time
    settings[SET_STEP] = sample_time / substeps
    settings[SET_SUBSTEPS] = substeps
    settings[SET_MAX_RATE] = max_rate
    settings[SET_JOINT_LIMIT] = math.inf if joint_limit is None else joint_limit
    settings[SET_FORWARD_WEIGHT] = reward.forward_weight
    settings[SET_CTRL_WEIGHT] = reward.ctrl_weight
    settings[SET_CROSS_TRACK_WEIGHT] = reward.cross_track_weight
    settings[SET_DIRECTION_X : SET_DIRECTION_Y + 1] = reward.direction
    settings[SET_PATH] = reward.reward_type == "path"
    settings[SET_POSITION] = include_position
    settings[SET_POSITION_BOUND] = position_bound
    settings[SET_GAIT] = gait
    settings[SET_SINCOS] = SINCOS_MODES[sincos]
    return settings


@njit(cache=True)
def all_finite(values):
    """True when every entry of the 2-D array ``values`` is finite.

    Parameters
    ----------
    values : ndarray, shape (r, c)
        The array to check.
    """
    for row in range(values.shape[0]):
        for i in range(values.shape[1]):
            if not math.isfinite(values[row, i]):
                return False
    return True


@njit(cache=True, inline="always")
def _wrap(angle):
    """``angle`` [rad] in [-pi, pi) (the convention of uwsnake.references.angles.wrap_angle).

    ``(angle + pi) % 2 pi - pi`` with the remainder's bits but no division within a turn of
    [0, 2 pi): one turn added (the remainder's own last step) or taken (exact: Sterbenz).
    """
    shifted, turn = angle + math.pi, 2.0 * math.pi
    if 0.0 <= shifted < turn:
        remainder = shifted
    elif -turn <= shifted < 0.0:
        remainder = shifted + turn
    elif turn <= shifted < 2.0 * turn:
        remainder = shifted - turn
    else:
        remainder = shifted % turn
    return remainder - math.pi


@njit(cache=True, inline="always")
def describe(x, settings, obs, facts):
    """Write the observation of ``x`` (SwimEnv's Observation Space) and its state facts.

    Parameters
    ----------
    x : ndarray, shape (2n + 4,)
        The plant state.
    settings : ndarray, shape (N_SETTINGS,)
        The packed settings (:func:`pack_settings`).
    obs, facts : ndarray
        Outputs: the observation (m,) and the row of facts (len(FACTS),).
    """
    n = (x.shape[0] - 4) // 2
    k = n - 1
    heading = 0.0
    heading_rate = 0.0
    for i in range(n):  # varphi = e^T theta / n (paper, erratum 1), and its rate
        heading += x[i]
        heading_rate += x[n + 2 + i]
    heading /= n
    heading_rate /= n
    for i in range(k):  # phi = D theta, dphi = D dtheta (phi_i = theta_i - theta_{i+1})
        obs[i] = _wrap(x[i] - x[i + 1])
        obs[k + i] = x[n + 2 + i] - x[n + 3 + i]
    cos, sin = math.cos(heading), math.sin(heading)
    vx, vy = x[2 * n + 2], x[2 * n + 3]
    forward = cos * vx + sin * vy  # the CM velocity rotated by -varphi (body frame)
    lateral = -sin * vx + cos * vy
    wrapped = _wrap(heading)
    obs[2 * k] = wrapped
    obs[2 * k + 1] = heading_rate
    obs[2 * k + 2] = forward
    obs[2 * k + 3] = lateral
    px, py = x[n], x[n + 1]
    if settings[SET_POSITION] != 0.0:
        bound = settings[SET_POSITION_BOUND]
        obs[2 * k + 4] = min(max(px, -bound), bound)
        obs[2 * k + 5] = min(max(py, -bound), bound)
    facts[FACT_X] = px
    facts[FACT_Y] = py
    facts[FACT_DISTANCE] = math.hypot(px, py)
    facts[FACT_FORWARD] = forward
    facts[FACT_LATERAL] = lateral
    facts[FACT_HEADING] = wrapped


@njit(cache=True, inline="always")
def conclude(before, after, effort, diverged, settings, obs, facts):
    """Observation, facts and reward of a step from ``before`` to ``after``; True if it ended.

    The reward terms are those of SwimEnv's Rewards.

    Parameters
    ----------
    before, after : ndarray, shape (2n + 4,)
        The states at the step's start and end (after a divergence, ``after`` is ``before``).
    effort : float
        The mean ``sum(u^2)`` of the step's samples [(N m)^2].
    diverged : bool
        Whether the plant diverged in the step.
    settings, obs, facts : ndarray
        As in :func:`describe`.
    """
    n = (after.shape[0] - 4) // 2
    dt = settings[SET_SAMPLE_TIME]
    describe(after, settings, obs, facts)
    vx = (after[n] - before[n]) / dt  # CM displacement over the step / dt
    vy = (after[n + 1] - before[n + 1]) / dt
    dx, dy = settings[SET_DIRECTION_X], settings[SET_DIRECTION_Y]
    forward = settings[SET_FORWARD_WEIGHT] * (dx * vx + dy * vy)  # speed along d
    ctrl = -settings[SET_CTRL_WEIGHT] * effort
    reward = forward + ctrl
    error = 0.0
    cross_track = 0.0
    if settings[SET_PATH] != 0.0:  # signed distance from the line through 0 along d
        error = -dy * after[n] + dx * after[n + 1]
        cross_track = -settings[SET_CROSS_TRACK_WEIGHT] * abs(error)
        reward += cross_track
    largest = 0.0
    for i in range(n - 1):
        largest = max(largest, abs(after[i] - after[i + 1]))
    folded = not diverged and largest > settings[SET_JOINT_LIMIT]
    facts[FACT_VX] = vx
    facts[FACT_VY] = vy
    facts[FACT_REWARD_FORWARD] = forward
    facts[FACT_REWARD_CTRL] = ctrl
    facts[FACT_CROSS_TRACK] = error
    facts[FACT_REWARD_CROSS_TRACK] = cross_track
    facts[FACT_REWARD] = reward
    facts[FACT_DIVERGED] = diverged
    facts[FACT_FOLDED] = folded
    return diverged or folded
