"""The compiled step of ``uwsnake/Swim-v0``: one control period of B robots in one call.

:func:`step_rows` runs the sampled-data loop of :class:`uwsnake.sim.Simulation` for the env's
two agents, with the pipeline's own compiled pieces: the actuator stage
(:func:`uwsnake.sim.actuators.actuator_stage`), the RK4 plant
(:func:`uwsnake.models.compiled.rk4_interval`) and the divergence check
(:func:`uwsnake.models.compiled.max_abs` against ``max_rate``, as ``Simulation.diverged``).
A torque action is held over ``substeps`` RK4 steps (one sample of :class:`HeldTorque`); a
gait action runs ``substeps`` samples of the joint PD (its :class:`~uwsnake.control.LinearForm`
gain) on a reference tabulated at those samples (one robot's samples: ``envs/_periods.py``).
Two robots or more advance together, their plants in vector lanes; :func:`step_rows_threaded`
splits them into groups of whole lane blocks, one a thread. :func:`conclude` turns the state
at the end of a step into the observation, the ``info`` facts and the reward terms; the Python path
(:class:`uwsnake.sim.SampledLoop`) calls it too, so both paths share everything but the loop.

The per-row results are written into ``facts`` at the ``FACT_*`` indices; the env's scalar
settings come packed in ``settings`` at the ``SET_*`` indices (:func:`pack_settings`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from uwsnake._compiled import njit
from uwsnake.envs._periods import (
    _diverged,
    _gait_period,
    _held_command,
    _pd_command,
    _torque_period,
    sum_squares,
)
from uwsnake.envs.spaces import MAX_RATE, POSITION_BOUND
from uwsnake.models.compiled import LANES, MAX_LANE_LINKS, rk4_lanes
from uwsnake.sim.actuators import actuator_stage

__all__ = [
    "FACTS",
    "STATE_FACTS",
    "all_finite",
    "conclude",
    "describe",
    "pack_settings",
    "step_rows",
    "step_rows_threaded",
    "sum_squares",
]

#: Rows of a block of ``rk4_lanes`` (``uwsnake.models.compiled.LANES``): no thread splits one.
_BLOCK_ROWS = LANES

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
    N_SETTINGS,
) = range(15)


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


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def step_rows(actions, active, states, counts, torque, memory, shared, settings, obs, facts):
    """One control period of every ``active`` row: the states, counts, torques, obs and facts.

    Two rows or more advance together, their plants in vector lanes (:func:`_step_lanes`);
    each row's numbers are those of the row alone.

    Parameters
    ----------
    actions : ndarray, shape (B, k)
        The agent's actions (normalised; the gait's are commanded before the call).
    active : ndarray of bool, shape (B,)
        The rows to step.
    states, counts, torque : ndarray
        Each row's plant state (B, 2n + 4), samples done (B,) and last torque (B, n - 1)
        [N m]; updated.
    memory : tuple
        ``(previous, queue)``: each row's actuator memory, (B, n - 1) and (B, d, n - 1).
    shared : tuple
        ``(centre, half, limit, rate_step, efficiency, gain, ref_angles, ref_rates, coef,
        geometry)``: the action scale, the actuator stage's arrays, the PD gain and each
        row's reference table (gait), the plant's coefficients and geometry.
    settings, obs, facts : ndarray
        As in :func:`describe`, obs (B, m) and facts (B, len(FACTS)).
    """
    if states.shape[0] > 1 and (states.shape[1] - 4) // 2 <= MAX_LANE_LINKS:
        rows = states.shape[0]
        _step_lanes(
            0, rows, actions, active, states, counts, torque, memory, shared, settings, obs, facts
        )
        return
    previous, queue = memory
    centre, half, limit, rate_step, efficiency, gain, ref_angles, ref_rates, coef, geometry = (
        shared
    )
    h = settings[SET_STEP]
    substeps = int(settings[SET_SUBSTEPS])
    max_rate = settings[SET_MAX_RATE]
    gait = settings[SET_GAIT] != 0.0
    model = (np.zeros(states.shape[1]), coef, geometry)
    delivered = np.empty(torque.shape[1])
    for b in range(states.shape[0]):
        if not active[b]:
            continue
        before = states[b].copy()
        stage = (limit, rate_step, efficiency, previous[b], queue[b])
        if gait:
            x, diverged, effort, done = _gait_period(
                before,
                gain,
                ref_angles[b],
                ref_rates[b],
                stage,
                counts[b],
                torque[b],
                delivered,
                model,
                h,
                max_rate,
            )
        else:
            x, effort = _torque_period(
                before,
                actions[b],
                centre,
                half,
                stage,
                counts[b],
                torque[b],
                delivered,
                model,
                h,
                substeps,
            )
            diverged = _diverged(x, max_rate)
            done = 0 if diverged else 1
        if diverged:  # the state stays at the start of the diverging step
            x = before
        counts[b] += done
        states[b] = x
        conclude(before, states[b], effort, diverged, settings, obs[b], facts[b])


@njit(cache=True, parallel=True)
def step_rows_threaded(
    actions, active, states, counts, torque, memory, shared, settings, obs, facts, parts
):
    """:func:`step_rows` with the rows in ``parts`` groups of whole lane blocks, one a thread.

    Every group advances its rows as :func:`step_rows` advances a batch (plants in vector
    lanes), on numba's thread pool; a row's numbers are those of the row alone whatever the
    groups.

    Parameters
    ----------
    actions : ndarray, shape (B, k)
        The agent's actions (normalised; the gait's are commanded before the call).
    active : ndarray of bool, shape (B,)
        The rows to step.
    states, counts, torque : ndarray
        Each row's plant state (B, 2n + 4), samples done (B,) and last torque (B, n - 1)
        [N m]; updated.
    memory, shared : tuple
        As in :func:`step_rows`.
    settings, obs, facts : ndarray
        As in :func:`describe`, obs (B, m) and facts (B, len(FACTS)).
    parts : int
        Number of groups, >= 1, of ``ceil(B / LANES / parts)`` lane blocks (the last fewer).
    """
    rows = states.shape[0]
    blocks = (rows + _BLOCK_ROWS - 1) // _BLOCK_ROWS
    parts = min(parts, blocks)  # at most one group a block
    per = (blocks + parts - 1) // parts * _BLOCK_ROWS  # rows of a group
    for part in prange(parts):
        start = part * per
        stop = min(rows, start + per)
        if start < stop:
            _step_lanes(
                start,
                stop,
                actions,
                active,
                states,
                counts,
                torque,
                memory,
                shared,
                settings,
                obs,
                facts,
            )


@njit(cache=True)
def _step_lanes(
    start, stop, actions, active, states, counts, torque, memory, shared, settings, obs, facts
):
    """:func:`step_rows` of rows ``start:stop``, their plants integrated at once (``rk4_lanes``).

    The order of a sample and every row's arithmetic are those of ``_torque_period`` and
    ``_gait_period``; only the plants of the rows advance together, one per vector lane
    (column ``b - start`` of the lane arrays holds row ``b``).
    """
    previous, queue = memory
    centre, half, limit, rate_step, efficiency, gain, ref_angles, ref_rates, coef, geometry = (
        shared
    )
    rows, size = stop - start, states.shape[1]
    k = torque.shape[1]
    gait = settings[SET_GAIT] != 0.0
    max_rate = settings[SET_MAX_RATE]
    samples = ref_angles.shape[1] if gait else 1
    n_steps = 1 if gait else int(settings[SET_SUBSTEPS])  # a gait step: one RK4 step a sample
    before = states[start:stop].copy()
    x, u = np.empty((size, rows)), np.empty((k, rows))
    w = np.zeros((size, rows))
    coefs = np.empty((coef.shape[0], rows))
    for c in range(rows):
        coefs[:, c] = coef
    going = active[start:stop].copy()
    diverged = np.zeros(rows, dtype=np.bool_)
    done = np.zeros(rows, dtype=np.int64)
    effort = np.zeros(rows)
    v, command, delivered = np.empty(4 * k), np.empty(k), np.empty(k)
    for j in range(samples):
        for c in range(rows):
            if not going[c]:
                continue
            b = start + c
            if gait:
                _pd_command(states[b], gain, ref_angles[b, j], ref_rates[b, j], v, command)
            else:
                _held_command(actions[b], centre, half, command)
            actuator_stage(
                command,
                limit,
                rate_step,
                efficiency,
                previous[b],
                queue[b],
                counts[b] + j,
                torque[b],
                delivered,
            )
            effort[c] += sum_squares(torque[b])
            for i in range(size):
                x[i, c] = states[b, i]
            for i in range(k):
                u[i, c] = delivered[i]
        rk4_lanes(x, u, w, settings[SET_STEP], n_steps, coefs, geometry[0], going)
        for c in range(rows):
            if not going[c]:
                continue
            if _diverged(x[:, c], max_rate):  # the state stays at the start of the step
                diverged[c] = True
                going[c] = False
                continue
            for i in range(size):
                states[start + c, i] = x[i, c]
            done[c] += 1
    for c in range(rows):
        b = start + c
        if not active[b]:
            continue
        if diverged[c]:
            states[b] = before[c]
        mean = effort[c] / (done[c] + 1) if diverged[c] else effort[c] / samples
        counts[b] += done[c]
        conclude(before[c], states[b], mean, diverged[c], settings, obs[b], facts[b])
