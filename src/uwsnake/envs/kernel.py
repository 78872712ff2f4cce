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
at the end of a step into the observation, the ``info`` facts and the reward terms
(``envs/_outcome.py``, re-exported here with the ``FACT_*`` and ``SET_*`` indices); the Python
path (:class:`uwsnake.sim.SampledLoop`) calls it too, so both paths share everything but the
loop.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from uwsnake._compiled import njit
from uwsnake.envs._outcome import (
    FACT_CROSS_TRACK,
    FACT_DIVERGED,
    FACT_FOLDED,
    FACT_REWARD,
    FACT_REWARD_CROSS_TRACK,
    FACT_REWARD_CTRL,
    FACT_REWARD_FORWARD,
    FACT_VX,
    FACT_VY,
    FACTS,
    SET_GAIT,
    SET_MAX_RATE,
    SET_SINCOS,
    SET_STEP,
    SET_SUBSTEPS,
    STATE_FACTS,
    all_finite,
    conclude,
    describe,
    pack_settings,
)
from uwsnake.envs._outcome import _wrap as _wrap  # re-exported (its home before)
from uwsnake.envs._periods import (
    _diverged,
    _gait_period,
    _held_command,
    _pd_command,
    _torque_period,
    sum_squares,
)
from uwsnake.envs._views import borrowed, row_of, stack_vector
from uwsnake.models.compiled import LANES, MAX_LANE_LINKS, rk4_lanes
from uwsnake.sim.actuators import actuator_stage

__all__ = [
    "FACT_CROSS_TRACK",
    "FACT_DIVERGED",
    "FACT_FOLDED",
    "FACT_REWARD",
    "FACT_REWARD_CROSS_TRACK",
    "FACT_REWARD_CTRL",
    "FACT_REWARD_FORWARD",
    "FACT_VX",
    "FACT_VY",
    "FACTS",
    "SET_GAIT",
    "SET_SINCOS",
    "SET_STEP",
    "SET_SUBSTEPS",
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


@njit(cache=True)
def step_rows(actions, active, states, counts, torque, memory, shared, settings, obs, facts):
    """One control period of every ``active`` row: the states, counts, torques, obs and facts.

    Two rows or more advance together, their plants in vector lanes (:func:`_step_lanes`);
    each row's numbers are those of the row alone. With the polynomial sines and cosines
    (``settings[SET_SINCOS]``, which only the lanes have) a single row goes through the lanes
    too, so that it is bit-identical to a row of any batch.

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
    lanes = states.shape[0] > 1 or settings[SET_SINCOS] != 0.0  # polynomial: lanes only
    if lanes and (states.shape[1] - 4) // 2 <= MAX_LANE_LINKS:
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


@njit(cache=True, inline="always")
def _lane_diverged(x, c, max_rate):
    """``_diverged`` of lane ``c`` of ``x`` (2n + 4, B): a rate beyond ``max_rate`` or NaN."""
    n = (x.shape[0] - 4) // 2
    for i in range(n + 2, x.shape[0]):
        if not abs(x[i, c]) <= max_rate:
            return True
    return False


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
    sincos = int(settings[SET_SINCOS])  # the lanes' sines and cosines (SINCOS_MODES)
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
    # the per-robot loops take no reference to any array (envs/_views.py): borrowed views of
    # the caller's arrays and scratch on the stack
    v, command, delivered = stack_vector(4 * k), stack_vector(k), stack_vector(k)
    centre, half, gain = borrowed(centre), borrowed(half), borrowed(gain)
    settings = borrowed(settings)
    limit, rate_step, efficiency = borrowed(limit), borrowed(rate_step), borrowed(efficiency)
    for j in range(samples):
        for c in range(rows):
            if not going[c]:
                continue
            b = start + c
            if gait:
                angles, rates = row_of(row_of(ref_angles, b), j), row_of(row_of(ref_rates, b), j)
                _pd_command(row_of(states, b), gain, angles, rates, v, command)
            else:
                _held_command(row_of(actions, b), centre, half, command)
            actuator_stage(
                command,
                limit,
                rate_step,
                efficiency,
                row_of(previous, b),
                row_of(queue, b),
                counts[b] + j,
                row_of(torque, b),
                delivered,
            )
            effort[c] += sum_squares(row_of(torque, b))
            for i in range(size):
                x[i, c] = states[b, i]
            for i in range(k):
                u[i, c] = delivered[i]
        rk4_lanes(x, u, w, settings[SET_STEP], n_steps, coefs, geometry[0], going, sincos)
        for c in range(rows):
            if not going[c]:
                continue
            if _lane_diverged(x, c, max_rate):  # the state stays at the start of the step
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
            states[b] = row_of(before, c)
        mean = effort[c] / (done[c] + 1) if diverged[c] else effort[c] / samples
        counts[b] += done[c]
        after, row_obs, row_facts = row_of(states, b), row_of(obs, b), row_of(facts, b)
        conclude(row_of(before, c), after, mean, diverged[c], settings, row_obs, row_facts)
