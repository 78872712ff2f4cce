"""Sobol' sensitivity indices of a sweep's metrics (Saltelli's design and estimators).

With base matrices A and B (``N`` points each of ``d`` independent inputs) and ``AB_i``, A with
column ``i`` taken from B, the first-order and total indices of an output ``f`` are

- ``S_i = mean(f(B) (f(AB_i) - f(A))) / V`` (Saltelli et al. 2010, *Comput. Phys. Commun.*
  181, 259-270, Table 2 (b)),
- ``ST_i = mean((f(A) - f(AB_i))^2) / (2 V)`` (Jansen 1999, the same Table 2 (f)),

``V`` the variance of ``f`` over the runs of A and B together (the estimators of SALib's
``sobol.analyze``). Their confidence intervals come from ``bootstrap`` resamplings of the
``N`` base points (the percentile interval of the resampled estimates).
"""

from __future__ import annotations

import numpy as np

from uwsnake.validation import check_integer, check_real

__all__ = ["CONFIDENCE", "saltelli_points", "sobol_indices", "sweep_sensitivity"]

#: Level of the bootstrap intervals a sweep reports.
CONFIDENCE = 0.95


def saltelli_points(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The runs of Saltelli's design: per base point ``k``, A_k, AB_1,k .. AB_d,k and B_k.

    Parameters
    ----------
    a, b : numpy.ndarray
        Shape ``(N, d)``: the base matrices (independent points of the unit cube).

    Returns
    -------
    numpy.ndarray
        Shape ``(N (d + 2), d)``, the row of base point ``k`` and block ``m`` at
        ``k (d + 2) + m`` (block 0: A, 1 .. d: AB_i, d + 1: B), as SALib lays them out.
    """
    count, width = a.shape
    blocks = np.empty((count, width + 2, width))
    blocks[:, 0] = a
    for i in range(width):
        blocks[:, 1 + i] = a
        blocks[:, 1 + i, i] = b[:, i]
    blocks[:, width + 1] = b
    return blocks.reshape(count * (width + 2), width)


def _estimates(f_a: np.ndarray, f_b: np.ndarray, f_ab: np.ndarray) -> tuple:
    """First-order and total indices for outputs ``f_a``, ``f_b`` (N,), ``f_ab`` (N, d)."""
    variance = np.var(np.concatenate([f_a, f_b]))
    first = np.mean(f_b[:, None] * (f_ab - f_a[:, None]), axis=0) / variance  # Saltelli 2010
    total = 0.5 * np.mean((f_a[:, None] - f_ab) ** 2, axis=0) / variance  # Jansen 1999
    return first, total


def sobol_indices(
    outputs: np.ndarray,
    factors: int,
    *,
    bootstrap: int = 200,
    confidence: float = 0.95,
    seed: int = 0,
) -> dict:
    """First-order and total Sobol' indices of ``outputs`` of :func:`saltelli_points` runs.

    Parameters
    ----------
    outputs : numpy.ndarray
        Shape ``(N (d + 2),)``: one output per run, in the order of :func:`saltelli_points`.
        Non-finite outputs (diverged runs) drop their base point from every estimate.
    factors : int
        ``d``, the number of inputs.
    bootstrap : int
        Resamplings of the base points for the intervals (>= 10).
    confidence : float
        Level of the intervals, in (0, 1).
    seed : int
        Seed of the resampling.

    Returns
    -------
    dict
        ``first``, ``total`` (arrays ``(d,)``), ``first_interval``, ``total_interval``
        (arrays ``(d, 2)``: the percentile bootstrap interval), ``base_points`` (used) and
        ``variance`` of the output.
    """
    factors = check_integer("factors", factors, minimum=1)
    bootstrap = check_integer("bootstrap", bootstrap, minimum=10)
    confidence = check_real("confidence", confidence, positive=True, maximum=0.999)
    outputs = np.asarray(outputs, dtype=float)
    if outputs.ndim != 1 or outputs.size % (factors + 2):
        raise ValueError(
            f"outputs of shape {outputs.shape} are not N (d + 2) = N x {factors + 2} runs"
        )
    blocks = outputs.reshape(-1, factors + 2)
    blocks = blocks[np.all(np.isfinite(blocks), axis=1)]
    if len(blocks) < 2 or not np.ptp(blocks) > 0:
        raise ValueError("fewer than two base points with finite, varying outputs: no indices")
    variance = float(np.var(np.concatenate([blocks[:, 0], blocks[:, -1]])))
    # centred and scaled (as SALib does): the first-order estimator is not shift-invariant
    blocks = (blocks - blocks.mean()) / blocks.std()
    f_a, f_ab, f_b = blocks[:, 0], blocks[:, 1:-1], blocks[:, -1]
    first, total = _estimates(f_a, f_b, f_ab)
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    draws = rng.integers(0, len(blocks), size=(bootstrap, len(blocks)))
    resampled = [_estimates(f_a[d], f_b[d], f_ab[d]) for d in draws]
    tails = 100 * np.array([(1 - confidence) / 2, (1 + confidence) / 2])
    return {
        "first": first,
        "total": total,
        "first_interval": np.percentile([r[0] for r in resampled], tails, axis=0).T,
        "total_interval": np.percentile([r[1] for r in resampled], tails, axis=0).T,
        "base_points": len(blocks),
        "variance": variance,
    }


def sweep_sensitivity(rows: list[dict], keys: list[str], *, metrics, seed: int = 0) -> dict:
    """The Sobol' indices of every metric of a sensitivity sweep to each of its keys.

    Parameters
    ----------
    rows : list of dict
        The sweep's rows, in the order of :func:`saltelli_points` (a diverged run has NaN
        metrics and drops its base point).
    keys : list of str
        The varied keys (the drawn factors, in order).
    metrics : sequence of str
        Keyword-only. The metrics to analyse.
    seed : int
        Seed of the bootstrap.

    Returns
    -------
    dict
        ``confidence`` and ``metrics``: per metric, per key, ``first``, ``total`` and their
        ``first_interval``, ``total_interval`` (lists of two); a metric without enough finite
        varying values is left out and named in ``skipped``.
    """
    table: dict = {"confidence": CONFIDENCE, "metrics": {}, "skipped": []}
    for metric in metrics:
        outputs = np.array([row[metric] for row in rows], dtype=float)
        try:
            found = sobol_indices(outputs, len(keys), confidence=CONFIDENCE, seed=seed)
        except ValueError:
            table["skipped"].append(metric)
            continue
        table["metrics"][metric] = {
            key: {
                "first": float(found["first"][k]),
                "first_interval": [float(v) for v in found["first_interval"][k]],
                "total": float(found["total"][k]),
                "total_interval": [float(v) for v in found["total_interval"][k]],
            }
            for k, key in enumerate(keys)
        }
    return table
