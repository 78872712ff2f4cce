"""A study of any keys: every metric of a sweep against each varied key (``uwsnake study --vary``).

The sweep (:func:`uwsnake.experiments.sweep.run_sweep` with a
:class:`~uwsnake.experiments.sweep.Design`) runs the samples; here each metric is summarised
against each key over the samples that did not diverge: its median and the spread between the
25th and 75th percentiles over the other keys' values, at each value of a listed key, or in
:data:`BINS` bins of equal counts of a drawn one. With two keys, a heat map of the median
over the two.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from uwsnake.experiments.sweep.evaluation import METRIC_UNITS, METRICS

__all__ = ["BINS", "key_profile", "study_figure", "study_lines"]

#: Bins of equal sample counts for a drawn (continuous) key.
BINS = 8


def _levels(values: list) -> tuple[np.ndarray, list]:
    """Per sample, its level of the key, and the levels' labels (values or bin centres)."""
    distinct = sorted(set(values), key=lambda v: (isinstance(v, str), v))
    if len(distinct) <= BINS or any(isinstance(v, str | bool) for v in values):
        position = {value: k for k, value in enumerate(distinct)}
        return np.array([position[v] for v in values]), distinct
    numbers = np.asarray(values, dtype=float)
    edges = np.quantile(numbers, np.linspace(0.0, 1.0, BINS + 1))
    level = np.clip(np.searchsorted(edges, numbers, side="right") - 1, 0, BINS - 1)
    centres = [float(np.median(numbers[level == k])) for k in range(BINS)]
    return level, centres


def key_profile(rows: list[dict], key: str, *, metric: str) -> dict:
    """``metric`` against ``key``: the median and the quartiles at each level of the key.

    Parameters
    ----------
    rows : list of dict
        The sweep's rows (with the key's column and the metric).
    key : str
        The varied key (its column).
    metric : str
        Keyword-only. The metric.

    Returns
    -------
    dict
        ``levels`` (the key's values, or the median value in each bin of a drawn key),
        ``median``, ``p25``, ``p75`` and ``count`` per level (NaN where no sample of the level
        has a finite value).
    """
    level, labels = _levels([row[key] for row in rows])
    values = np.array([np.nan if row["diverged"] else row[metric] for row in rows], dtype=float)
    profile: dict = {"levels": labels, "median": [], "p25": [], "p75": [], "count": []}
    for k in range(len(labels)):
        kept = values[(level == k) & np.isfinite(values)]
        stats = np.percentile(kept, [50, 25, 75]) if kept.size else [np.nan] * 3
        for name, value in zip(("median", "p25", "p75"), stats, strict=True):
            profile[name].append(float(value))
        profile["count"].append(int(kept.size))
    return profile


def _heat(ax, rows: list[dict], keys: list[str], metric: str, fig: Figure) -> None:
    (level_x, labels_x), (level_y, labels_y) = (_levels([row[k] for row in rows]) for k in keys)
    values = np.array([np.nan if row["diverged"] else row[metric] for row in rows], dtype=float)
    grid = np.full((len(labels_y), len(labels_x)), np.nan)
    for i in range(len(labels_y)):
        for j in range(len(labels_x)):
            kept = values[(level_y == i) & (level_x == j) & np.isfinite(values)]
            if kept.size:
                grid[i, j] = np.median(kept)
    image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(labels_x)), [_label(v) for v in labels_x], fontsize=7, rotation=45)
    ax.set_yticks(range(len(labels_y)), [_label(v) for v in labels_y], fontsize=7)
    ax.set_xlabel(keys[0], fontsize=8)
    ax.set_ylabel(keys[1], fontsize=8)
    ax.set_title(f"{metric} [{METRIC_UNITS[metric]}]", fontsize=8)
    fig.colorbar(image, ax=ax, shrink=0.8).ax.tick_params(labelsize=7)


def _label(value: object) -> str:
    return f"{value:.3g}" if isinstance(value, float) else str(value)


def study_figure(rows: list[dict], keys: list[str], *, title: str, metrics=METRICS) -> Figure:
    """Every metric against each key (median, 25-75 % band); heat maps for two keys.

    Parameters
    ----------
    rows : list of dict
        The sweep's rows.
    keys : list of str
        The varied keys' columns (a list-valued key: one of its ``key[i]`` columns).
    title : str
        Keyword-only. The figure's title.
    metrics : sequence of str
        The metrics (default every sweep metric).

    Returns
    -------
    matplotlib.figure.Figure
        A panel per metric and key (rows metrics, columns keys); for two keys a heat map per
        metric.
    """
    metrics = list(metrics)
    if len(keys) == 2:
        fig = Figure(figsize=(11.0, 9.0), layout="constrained")
        axes = fig.subplots(3, -(-len(metrics) // 3)).ravel()
        for ax, metric in zip(axes, metrics, strict=False):  # the spare panels stay empty
            _heat(ax, rows, keys, metric, fig)
        for ax in axes[len(metrics) :]:
            ax.set_visible(False)
        fig.suptitle(f"{title} (median over the samples of each cell)", fontsize=10)
        return fig
    fig = Figure(figsize=(3.2 * len(keys) + 1.0, 1.9 * len(metrics)), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(metrics), len(keys), squeeze=False))
    for column, key in enumerate(keys):
        for line, metric in enumerate(metrics):
            ax, profile = axes[line, column], key_profile(rows, key, metric=metric)
            numeric = all(isinstance(v, int | float) for v in profile["levels"])
            x = profile["levels"] if numeric else list(range(len(profile["levels"])))
            ax.fill_between(x, profile["p25"], profile["p75"], color="C0", alpha=0.25)
            ax.plot(x, profile["median"], "o-", color="C0", markersize=3)
            if not numeric:
                ax.set_xticks(x, [str(v) for v in profile["levels"]], fontsize=7)
            ax.set_ylabel(f"{metric}\n[{METRIC_UNITS[metric]}]", fontsize=7)
            ax.tick_params(labelsize=7)
            ax.grid(True, alpha=0.3)
        axes[-1, column].set_xlabel(key, fontsize=8)
    fig.suptitle(f"{title} (median, 25-75 % over the other keys)", fontsize=10)
    return fig


def study_lines(rows: list[dict], keys: list[str], *, metrics=METRICS) -> list[str]:
    """The profiles of :func:`key_profile` as Markdown tables, a table per key.

    Parameters
    ----------
    rows : list of dict
        The sweep's rows.
    keys : list of str
        The varied keys' columns.
    metrics : sequence of str
        The metrics.

    Returns
    -------
    list of str
        Markdown lines: per key a heading and a table with a row per level, a column per
        metric (median [p25, p75]).
    """
    lines: list[str] = []
    for key in keys:
        profiles = {metric: key_profile(rows, key, metric=metric) for metric in metrics}
        levels = next(iter(profiles.values()))["levels"]
        lines += [
            f"## Against {key} (median [p25, p75])",
            "",
            "| " + key + " | " + " | ".join(metrics) + " |",
            "|---|" + "---|" * len(metrics),
        ]
        for k, level in enumerate(levels):
            cells = [
                f"{p['median'][k]:.4g} [{p['p25'][k]:.3g}, {p['p75'][k]:.3g}]"
                for p in profiles.values()
            ]
            lines.append(f"| {_label(level)} | " + " | ".join(cells) + " |")
        lines.append("")
    return lines
