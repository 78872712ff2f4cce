"""An optimisation's files: ``best.toml``, ``history.csv``, ``optimize.json`` and its plot."""

from __future__ import annotations

import os
from pathlib import Path

from matplotlib.figure import Figure

from uwsnake.experiments.optimize import OptimizationResult
from uwsnake.experiments.scenario import Scenario
from uwsnake.experiments.sweep.evaluation import METRIC_UNITS
from uwsnake.experiments.sweep.writers import write_csv
from uwsnake.io import atomic_write, ensure_directory, write_json

__all__ = ["convergence_figure", "write_optimization"]


def convergence_figure(
    result: OptimizationResult, minimize: str, *, baseline: dict | None = None
) -> Figure:
    """The best objective per generation (filled markers: feasible), with the baseline's.

    Parameters
    ----------
    result : OptimizationResult
        The optimisation.
    minimize : str
        The objective metric.
    baseline : dict, optional
        Keyword-only. The unchanged scenario's row (a dashed line at its objective).

    Returns
    -------
    matplotlib.figure.Figure
        One axes: the best objective against the generation.
    """
    fig = Figure(figsize=(6.0, 3.6), layout="constrained")
    ax = fig.subplots()
    generations = [entry["generation"] for entry in result.history]
    best = [entry["best"] for entry in result.history]
    ax.plot(generations, best, "-", color="C0")
    for feasible, style in ((True, "o"), (False, "x")):
        kept = [
            (g, b)
            for g, b, e in zip(generations, best, result.history, strict=True)
            if e["feasible"] == feasible
        ]
        if kept:
            ax.plot(
                *zip(*kept, strict=True),
                style,
                color="C0",
                label="feasible" if feasible else "infeasible",
            )
    if baseline is not None:
        ax.axhline(baseline[minimize], color="C3", linestyle="--", label="the scenario as given")
    ax.set_xlabel("generation")
    ax.set_ylabel(f"best {minimize} [{METRIC_UNITS[minimize]}]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def write_optimization(
    result: OptimizationResult,
    out_dir: str | os.PathLike,
    *,
    scenario: Scenario,
    minimize: str,
    constraints: tuple = (),
    baseline: dict | None = None,
    plots: bool = True,
) -> Path:
    """Write the best scenario, the convergence history and its plot, atomically.

    Parameters
    ----------
    result : OptimizationResult
        The optimisation.
    out_dir : str or PathLike
        The directory (created if needed).
    scenario : Scenario
        Keyword-only. The scenario optimised (``best.toml`` is it with the best values).
    minimize : str
        The objective metric.
    constraints : tuple of Constraint
        The constraints.
    baseline : dict, optional
        The unchanged scenario's row, for comparison.
    plots : bool
        Write ``convergence.png``.

    Returns
    -------
    Path
        The directory.
    """
    out = ensure_directory(out_dir)
    best = scenario.with_overrides(dict(result.best))
    with atomic_write(out / "best.toml") as handle:
        handle.write(best.to_toml())
    columns = list(result.history[0]) if result.history else ["generation"]
    write_csv(out / "history.csv", result.history, columns=columns)
    write_json(
        out / "optimize.json",
        {
            "scenario": scenario["name"],
            "minimize": minimize,
            "constraints": [c.text() for c in constraints],
            "best": result.best,
            "best_metrics": result.best_metrics,
            "feasible": result.feasible,
            "baseline_metrics": baseline,
            "evaluations": result.evaluations,
            "resumed": result.resumed,
            "generations": len(result.history),
            "message": result.message,
            "units": METRIC_UNITS,
        },
    )
    if plots:
        from uwsnake.plots.figures import save_figure

        save_figure(
            convergence_figure(result, minimize, baseline=baseline), out / "convergence.png"
        )
    return out
