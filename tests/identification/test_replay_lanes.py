"""replay_batch's (run, window) pairs in vector lanes against each pair replayed alone.

Every pair's states must be those of the pair replayed by itself, sample by sample with the
single-run RK4 kernel, bit for bit: whatever chunk or lane it lands in, whatever the other
runs of the batch, for windows of different lengths and time steps and for a pair that
blows up (its window NaN, the others untouched).
"""

from __future__ import annotations

import numpy as np
import pytest

from uwsnake import FullModel, SnakeParams
from uwsnake.identification._replay_kernel import FEWEST_IN_LANES, chunk_pairs
from uwsnake.identification.replay import ReplayPlan, Windows, replay_batch
from uwsnake.models.compiled import LANES, rk4_interval


def _problem(runs, seed):
    """A 5-link robot, windows of 7, 7, 4, 6 and 3 samples (two time steps), B = ``runs``."""
    rng = np.random.default_rng(seed)
    base = SnakeParams.paper().replace(n_links=5)
    model = FullModel(base)
    windows = Windows(np.array([0, 7, 14, 18, 24]), np.array([7, 14, 18, 24, 27]))
    plan = ReplayPlan(
        windows=windows,
        steps=np.array([0.01, 0.01, 0.01, 0.005, 0.005]),  # two logs' sample times
        torques=rng.normal(0.0, 0.5, (27, 4)),
        substeps=2,
    )
    coefficients = np.array(
        [
            model.coefficients(base.replace(c_n=base.c_n * rng.uniform(0.8, 1.2)))
            for _ in range(runs)
        ]
    )
    starts = np.concatenate(
        [rng.uniform(-0.5, 0.5, (runs, 5, 7)), rng.normal(0.0, 0.3, (runs, 5, 7))], axis=2
    )
    return model, plan, coefficients, starts


def _alone(model, plan, coefficients, starts):
    """Each pair replayed by itself (the single-run kernel), with replay_batch's NaN rule."""
    windows = plan.windows
    edges = np.concatenate([[0], np.cumsum(windows.lengths)])
    out = np.empty((len(coefficients), edges[-1], model.state_size))
    for b, coef in enumerate(coefficients):
        for j in range(windows.count):
            x = starts[b, j].copy()
            for s, k in enumerate(range(windows.starts[j], windows.ends[j])):
                x = rk4_interval(
                    x, plan.torques[k], np.zeros(model.state_size), plan.steps[j],
                    plan.substeps, coef, model.geometry,
                )  # fmt: skip
                out[b, edges[j] + s] = x
            if not np.all(np.isfinite(out[b, edges[j] : edges[j + 1]])):
                out[b, edges[j] : edges[j + 1]] = np.nan
    return out


@pytest.mark.parametrize("runs", [1, 6])  # 1: chunks below FEWEST_IN_LANES; 6: lanes
def test_each_pair_is_its_replay_alone_bit_for_bit(runs):
    model, plan, coefficients, starts = _problem(runs, seed=runs)
    if runs > 1:
        starts[2, 1, 7:] *= 1e80  # one pair's rates (entries 7..13) overflow: its window NaN
    replayed = replay_batch(model, coefficients, starts=starts, plan=plan)
    expected = _alone(model, plan, coefficients, starts)
    assert np.array_equal(replayed, expected, equal_nan=True)
    if runs > 1:
        assert np.isnan(replayed[2, 7:14]).all() and np.isfinite(replayed[[0, 1, 3]]).all()


def test_chunks_hold_each_pair_once_with_one_time_step():
    steps = np.array([0.01, 0.02, 0.01, 0.02, 0.01])
    lengths = np.array([5, 5, 3, 4, 5])
    pairs, edges = chunk_pairs(steps, lengths, runs=7)
    assert np.array_equal(np.sort(pairs), np.arange(35))
    assert edges[0] == 0 and edges[-1] == 35 and np.all(np.diff(edges) >= 1)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        assert hi - lo <= LANES
        assert len(set(steps[pairs[lo:hi] % 5])) == 1
    assert FEWEST_IN_LANES <= LANES
