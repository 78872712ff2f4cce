"""The spread of a sweep's metrics: counts, mean, standard deviation and percentiles."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from uwsnake.experiments.sweep.evaluation import METRICS

__all__ = ["PERCENTILES", "summarise_samples"]

#: Percentiles reported by :func:`summarise_samples` (linear interpolation, numpy's default).
PERCENTILES = (5, 25, 50, 75, 95)


def summarise_samples(rows: Sequence[dict], metrics: Sequence[str] = METRICS) -> dict:
    """Spread of the metrics over the samples that did not diverge.

    Parameters
    ----------
    rows : sequence of dict
        One per sample, with ``diverged`` and the ``metrics``.
    metrics : sequence of str
        The metrics to summarise.

    Returns
    -------
    dict
        ``samples``, ``diverged`` (count), ``diverged_fraction`` and ``metrics``: for each,
        ``count`` (finite values of runs that did not diverge), ``mean``, ``std`` (``ddof =
        1``), ``min``, ``max`` and ``p5``, ``p25``, ``p50``, ``p75``, ``p95`` (numpy's
        linear interpolation); NaN where there is no value (``std``: fewer than two).
    """
    diverged = sum(bool(row["diverged"]) for row in rows)
    summary: dict = {
        "samples": len(rows),
        "diverged": diverged,
        "diverged_fraction": diverged / len(rows) if rows else math.nan,
        "metrics": {},
    }
    for name in metrics:
        values = np.array([row[name] for row in rows if not row["diverged"]], dtype=float).reshape(
            -1
        )
        values = values[np.isfinite(values)]
        stats: dict[str, float] = {"count": int(values.size)}
        if values.size:
            stats |= {
                "mean": float(values.mean()),
                "std": float(values.std(ddof=1)) if values.size > 1 else math.nan,
                "min": float(values.min()),
                "max": float(values.max()),
            }
            percentiles = np.percentile(values, PERCENTILES)
            stats |= {f"p{p}": float(v) for p, v in zip(PERCENTILES, percentiles, strict=True)}
        else:
            stats |= dict.fromkeys(["mean", "std", "min", "max"], math.nan)
            stats |= {f"p{p}": math.nan for p in PERCENTILES}
        summary["metrics"][name] = stats
    return summary
