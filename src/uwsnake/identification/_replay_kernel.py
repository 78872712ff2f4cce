"""The compiled replays of :func:`uwsnake.identification.replay.replay_batch`, in vector lanes.

A batch is B runs (coefficient vectors) times the plan's windows: every (run, window) pair is
an independent RK4 replay of the window's torques from its own start state. Pairs that share
a time step advance together, :data:`~uwsnake.models.compiled.LANES` of them in the vector
lanes of :func:`~uwsnake.models.compiled.rk4_lanes` (a chunk), one sample per call, a pair
whose window has ended idling; the chunks are shared out among the threads. Each pair's
states are those of the pair replayed alone (``rk4_interval`` sample by sample), bit for
bit, since a lane computes what the single-run kernel computes: its chunk, its lane and B
do not enter (``tests/identification/test_replay_lanes.py``). A chunk of fewer than
``fewest`` pairs, and a robot of more than ``MAX_LANE_LINKS`` links, is replayed pair by
pair (idle lanes would cost more than they save).
"""

from __future__ import annotations

import numpy as np
from numba import prange

from uwsnake._compiled import njit
from uwsnake.models.compiled import LANES, MAX_LANE_LINKS, N_COEF, rk4_interval, rk4_lanes

__all__ = ["FEWEST_IN_LANES", "chunk_pairs", "replay_pairs"]

#: Fewest pairs of a chunk replayed in lanes (below it, pair by pair): a chunk costs the
#: arithmetic of all its lanes, and at n = 9 that of 16 lanes is about two runs alone.
FEWEST_IN_LANES = 4


def chunk_pairs(
    steps: np.ndarray, lengths: np.ndarray, *, runs: int
) -> tuple[np.ndarray, np.ndarray]:
    """The (run, window) pairs in chunks of at most ``LANES`` that share a time step.

    Within a step, the longest windows first, so that a chunk's windows end close together.

    Parameters
    ----------
    steps : ndarray, shape (n_windows,)
        Each window's RK4 step [s].
    lengths : ndarray of int, shape (n_windows,)
        Each window's samples.
    runs : int
        B, the runs of the batch (keyword-only).

    Returns
    -------
    pairs : ndarray of int, shape (B * n_windows,)
        Pair ``b * n_windows + j`` of run b and window j, in chunk order.
    edges : ndarray of int, shape (n_chunks + 1,)
        Chunk c holds ``pairs[edges[c] : edges[c + 1]]``.
    """
    n_windows = steps.shape[0]
    windows = np.tile(np.arange(n_windows), runs)
    pairs = np.lexsort((-lengths[windows], steps[windows]))
    ordered = steps[windows[pairs]]
    edges = [0]
    for start in np.flatnonzero(np.r_[True, ordered[1:] != ordered[:-1], True]):
        while edges[-1] + LANES < start:
            edges.append(edges[-1] + LANES)
        if start > edges[-1]:
            edges.append(int(start))
    return pairs.astype(np.int64), np.asarray(edges, dtype=np.int64)


@njit(cache=True, parallel=True)
def replay_pairs(
    coefficients, starts, first, last, rows, steps, torques, substeps, geometry, chunks, out
):
    """Replay every pair of ``chunks`` (:func:`chunk_pairs`) into ``out[b, rows[j] + s]``.

    Parameters
    ----------
    coefficients : ndarray, shape (B, N_COEF)
        Each run's packed coefficients.
    starts : ndarray, shape (B, n_windows, 2n + 4)
        Each pair's start state.
    first, last : ndarray of int, shape (n_windows,)
        Each window's first and end sample (torque rows ``first .. last - 1``).
    rows : ndarray of int, shape (n_windows,)
        Each window's first row of ``out``.
    steps : ndarray, shape (n_windows,)
        Each window's RK4 step [s].
    torques : ndarray, shape (N, n - 1)
        The torque of every sample [N m].
    substeps : int
        RK4 steps per sample.
    geometry : ndarray, shape (n,)
        The links' half-lengths [m].
    chunks : tuple of (ndarray, ndarray, int)
        ``(pairs, edges, fewest)``: :func:`chunk_pairs`'s pairs and edges, and the fewest
        pairs of a chunk run in lanes (:data:`FEWEST_IN_LANES`; more than ``LANES``: every
        pair alone, today's path before the lanes).
    out : ndarray, shape (B, R, 2n + 4)
        Output: the state after every sample of every pair.
    """
    pairs, edges, fewest = chunks
    n_windows = first.shape[0]
    size = starts.shape[2]
    in_lanes = (size - 4) // 2 <= MAX_LANE_LINKS
    for c in prange(edges.shape[0] - 1):
        lo = edges[c]
        count = edges[c + 1] - lo
        if count < fewest or not in_lanes:
            for q in range(count):
                b, j = pairs[lo + q] // n_windows, pairs[lo + q] % n_windows
                x = starts[b, j].copy()
                rate = np.zeros(size)
                for k in range(first[j], last[j]):
                    x = rk4_interval(
                        x, torques[k], rate, steps[j], substeps, coefficients[b], geometry
                    )
                    out[b, rows[j] + k - first[j]] = x
            continue
        x = np.empty((size, count))
        coef = np.empty((N_COEF, count))
        u = np.zeros((torques.shape[1], count))
        rate = np.zeros((size, count))
        active = np.zeros(count, dtype=np.bool_)
        longest = 0
        for q in range(count):
            b, j = pairs[lo + q] // n_windows, pairs[lo + q] % n_windows
            x[:, q] = starts[b, j]
            coef[:, q] = coefficients[b]
            longest = max(longest, last[j] - first[j])
        h = steps[pairs[lo] % n_windows]
        for s in range(longest):
            for q in range(count):
                j = pairs[lo + q] % n_windows
                active[q] = s < last[j] - first[j]
                if active[q]:
                    u[:, q] = torques[first[j] + s]
            rk4_lanes(x, u, rate, h, substeps, coef, geometry[0], active)
            for q in range(count):
                if active[q]:
                    b, j = pairs[lo + q] // n_windows, pairs[lo + q] % n_windows
                    out[b, rows[j] + s] = x[:, q]
