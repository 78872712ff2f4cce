"""Write a run directory: timeseries.csv, summary.json, scenario.toml and the figures."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Protocol

from uwsnake import __version__
from uwsnake.analysis.metrics import locomotion_metrics, tracking_metrics
from uwsnake.io.files import atomic_write, ensure_directory, write_json, write_timeseries
from uwsnake.io.png import save_figure
from uwsnake.sim.result import Result

__all__ = ["ScenarioRecord", "summarise", "write_run"]


class ScenarioRecord(Protocol):
    """What a run directory records of a scenario (``uwsnake.experiments.Scenario`` is one).

    ``record["name"]`` and ``record["description"]`` go into ``summary.json``,
    ``record.to_toml()`` becomes ``scenario.toml``.
    """

    def __getitem__(self, key: str) -> object:
        """The value of the scenario key ``key``."""
        ...

    def to_toml(self) -> str:
        """The scenario as a TOML document, every key as run."""
        ...


def summarise(
    result: Result, scenario: ScenarioRecord | None = None, **extra_metrics: float
) -> dict:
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
    scenario: ScenarioRecord | None = None,
    *,
    figures: Mapping[str, object] | None = None,
    plots: bool = True,
    extra_metrics: Mapping[str, float] | None = None,
) -> dict:
    """Write the run directory of ``result`` into ``out_dir`` (every file atomically).

    Parameters
    ----------
    result : Result
        The run.
    out_dir : str or Path
        Directory (created if needed).
    scenario : ScenarioRecord, optional
        Written as ``scenario.toml`` (every key as run); its name and description go into
        ``summary.json``.
    figures : dict of str to matplotlib.figure.Figure, optional
        The figures, each written as ``<key>.png`` (:func:`uwsnake.io.png.save_figure`); the
        standard ones are :func:`uwsnake.plots.figures.standard_figures`.
    plots : bool
        Write ``figures``; False writes none (the data files only).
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
        for name, figure in (figures or {}).items():
            save_figure(figure, out / f"{name}.png")
    return summary
