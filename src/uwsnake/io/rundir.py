"""Write a run directory: timeseries.csv, summary.json, scenario.toml and the figures."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from uwsnake import __version__
from uwsnake.io import atomic_write, ensure_directory, write_json, write_timeseries
from uwsnake.experiments.scenario import Scenario
from uwsnake.analysis.metrics import locomotion_metrics, tracking_metrics
from uwsnake.sim.result import Result

__all__ = ["summarise", "write_run"]


def summarise(result: Result, scenario: Scenario | None = None, **extra_metrics: float) -> dict:
    """Return the content of ``summary.json``: scenario, parameters, seed, version, metrics."""
    transient = result.metadata.get("transient", 2.0)
    metrics = {
        **tracking_metrics(result, transient),
        **locomotion_metrics(result),
        **extra_metrics,
    }
    return {
        "scenario": None if scenario is None else scenario["name"],
        "description": None if scenario is None else scenario["description"],
        "seed": result.metadata.get("seed"),
        "uwsnake_version": __version__,
        "parameters": dataclasses.asdict(result.params)
        | {"derived": sorted(result.params.derived)},
        "sample_time": result.sample_time,
        "duration": float(result.time[-1] - result.time[0]),
        "integrator": result.metadata.get("integrator"),
        "substeps": result.metadata.get("substeps"),
        "diverged": result.metadata.get("diverged"),
        "metrics": metrics,
    }


def write_run(
    result: Result,
    out_dir: str | Path,
    scenario: Scenario | None = None,
    *,
    figures: dict | None = None,
    plots: bool = True,
    extra_metrics: dict | None = None,
) -> dict:
    """Write the run directory of ``result`` into ``out_dir`` (every file atomically).

    Parameters
    ----------
    result : Result
        The run.
    out_dir : str or Path
        Directory (created if needed).
    scenario : Scenario, optional
        Written as ``scenario.toml`` (every key as run).
    figures : dict of str to Figure, optional
        Figures to write in addition to the standard ones, as ``<key>.png``.
    plots : bool
        Write the PNG figures.
    extra_metrics : dict, optional
        Added to ``summary.json``'s metrics.

    Returns
    -------
    dict
        The summary written to ``summary.json``.
    """
    out = ensure_directory(out_dir)
    write_timeseries(out / "timeseries.csv", result)
    summary = summarise(result, scenario, **(extra_metrics or {}))
    write_json(out / "summary.json", summary)
    if scenario is not None:
        with atomic_write(out / "scenario.toml") as handle:
            handle.write(scenario.to_toml())
    if plots:
        from uwsnake.plots import figures as plotting

        all_figures = {**plotting.standard_figures(result), **(figures or {})}
        for name, figure in all_figures.items():
            plotting.save_figure(figure, out / f"{name}.png")
    return summary
