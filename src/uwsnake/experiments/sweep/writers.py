"""A sweep's files: ``samples.csv``, ``sweep.json``, ``sweep.md`` and ``sweep.png``."""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from uwsnake.experiments.sweep.design import Design
from uwsnake.experiments.sweep.distributions import Distribution
from uwsnake.experiments.sweep.evaluation import METRIC_UNITS, METRICS
from uwsnake.experiments.sweep.result import SweepResult
from uwsnake.experiments.sweep.statistics import PERCENTILES
from uwsnake.io import atomic_path, atomic_write, ensure_directory, write_json

__all__ = ["SAMPLE_COLUMNS", "format_number", "sample_columns", "write_csv", "write_sweep"]

#: The columns of ``samples.csv`` (the keys of :attr:`SweepResult.rows`).
SAMPLE_COLUMNS = (
    "index",
    "seed",
    "drag_scale",
    "added_mass_scale",
    "current_x",
    "current_y",
    "diverged",
    "diverged_at",
    "simulated",
    *METRICS,
)


def sample_columns(result: SweepResult) -> list[str]:
    """The columns of ``samples.csv``: :data:`SAMPLE_COLUMNS`, or a design's.

    A design's: ``index``, ``seed``, a column per varied key (``key[i]`` per entry of a
    list), ``diverged``, ``diverged_at``, ``simulated`` and the metrics.

    Parameters
    ----------
    result : SweepResult
        The sweep.

    Returns
    -------
    list of str
        The column names, in order.
    """
    if "design" not in result.config or not result.rows:
        return list(SAMPLE_COLUMNS)
    return list(result.rows[0])


def _write_parquet(path: Path, rows: Sequence[dict], columns: Sequence[str]) -> bool:
    """Write ``rows`` as Parquet atomically where pyarrow is installed; whether it was."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return False
    table = pa.table({name: [row.get(name) for row in rows] for name in columns})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)
    return True


def _cell(value) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else "nan"
    return str(value)


def format_number(value) -> str:
    """Return ``value`` for a report: floats to 4 significant digits (``nan`` if not finite).

    Parameters
    ----------
    value : object
        A cell of a row (float, int, bool or str).

    Returns
    -------
    str
        The text of the cell.
    """
    if isinstance(value, float):
        return f"{value:.4g}" if math.isfinite(value) else "nan"
    return str(value)


def write_csv(path: Path, rows: Sequence[dict], *, columns: Sequence[str]) -> None:
    """Write ``rows`` as CSV atomically (floats exactly, as Python's ``repr``).

    Parameters
    ----------
    path : Path
        The file to write.
    rows : sequence of dict
        The rows; a column a row lacks is written ``None``.
    columns : sequence of str
        The header, in order.
    """
    with atomic_write(path) as handle:
        handle.write(",".join(columns) + "\n")
        for row in rows:
            handle.write(",".join(_cell(row.get(name)) for name in columns) + "\n")


def _histograms(result: SweepResult, title: str):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 8.0), layout="constrained")
    axes = fig.subplots(3, 3).ravel()
    for ax, name in zip(axes, METRICS, strict=True):
        values = np.array([row[name] for row in result.rows if not row["diverged"]], dtype=float)
        values = values[np.isfinite(values)]
        stats = result.summary["metrics"][name]
        if values.size:
            ax.hist(values, bins=max(5, min(40, int(np.sqrt(values.size)) * 2)), color="C0")
            for p, style in (("p5", ":"), ("p50", "-"), ("p95", ":")):
                ax.axvline(stats[p], color="C3", linestyle=style, linewidth=1.2)
        else:
            ax.text(0.5, 0.5, "no finite values", ha="center", transform=ax.transAxes)
        ax.set_xlabel(f"{name} [{METRIC_UNITS[name]}]", fontsize=9)
        ax.tick_params(labelsize=8)
        ax.grid(True, alpha=0.3)
    for ax in axes[::3]:
        ax.set_ylabel("samples")
    fig.suptitle(title + " (red: 5th, 50th, 95th percentiles)", fontsize=10)
    return fig


def _report(
    result: SweepResult, scenario_name: str, distribution: Distribution | Design
) -> list[str]:
    summary = result.summary
    lines = [
        f"# Monte Carlo sweep of {scenario_name}",
        "",
        f"{summary['samples']} samples, seed {result.config['seed']}; diverged: "
        f"{summary['diverged']} ({100 * summary['diverged_fraction']:.1f} %).",
        "",
        "Design:" if isinstance(distribution, Design) else "Distribution:",
        "",
        *distribution.describe(),
        "",
        "Statistics over the runs that did not diverge (percentiles: linear interpolation):",
        "",
        "| metric | unit | n | mean | std | p5 | p25 | p50 | p75 | p95 |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, stats in summary["metrics"].items():
        cells = [stats[k] for k in ("mean", "std", *(f"p{p}" for p in PERCENTILES))]
        lines.append(
            f"| {name} | {METRIC_UNITS[name]} | {stats['count']} | "
            + " | ".join(format_number(v) for v in cells)
            + " |"
        )
    sensitivity = result.summary.get("sensitivity")
    if sensitivity:
        lines += ["", *sensitivity_lines(sensitivity)]
    return lines


def sensitivity_lines(sensitivity: dict) -> list[str]:
    """The Sobol' indices of ``sweep.json``'s ``sensitivity`` as a Markdown table."""
    lines = [
        f"Sobol' indices (Saltelli 2010 first order, Jansen total; "
        f"{100 * sensitivity['confidence']:g} % bootstrap intervals):",
        "",
        "| metric | key | first order | interval | total | interval |",
        "|---|---|---|---|---|---|",
    ]
    for metric, table in sensitivity["metrics"].items():
        for key, entry in table.items():
            low, high = entry["first_interval"]
            total_low, total_high = entry["total_interval"]
            lines.append(
                f"| {metric} | {key} | {entry['first']:.3f} | [{low:.3f}, {high:.3f}] | "
                f"{entry['total']:.3f} | [{total_low:.3f}, {total_high:.3f}] |"
            )
    return lines


def write_sweep(
    result: SweepResult,
    out_dir: str | os.PathLike,
    *,
    distribution: Distribution | Design | None = None,
    plots: bool = True,
) -> Path:
    """Write ``samples.csv``, ``sweep.json``, ``sweep.md`` (and ``sweep.png``), atomically.

    Also ``samples.parquet`` (the same table) where pyarrow is installed.

    Parameters
    ----------
    result : SweepResult
        The sweep.
    out_dir : str or PathLike
        Directory (created if needed).
    distribution : Distribution or Design, optional
        Described in ``sweep.md``; default the one in ``result.config``.
    plots : bool
        Write the histograms.

    Returns
    -------
    Path
        The directory.
    """
    out = ensure_directory(out_dir)
    if distribution is None:
        distribution = (
            Design.from_json(result.config["design"])
            if "design" in result.config
            else Distribution(**result.config["distribution"])
        )
    scenario_name = str(tomllib.loads(result.config["scenario"]).get("name", "scenario"))
    columns = sample_columns(result)
    write_csv(out / "samples.csv", result.rows, columns=columns)
    _write_parquet(out / "samples.parquet", result.rows, columns)
    if isinstance(distribution, Design):
        drawn = {
            "design": {
                **distribution.to_json(),
                "description": [line[2:] for line in distribution.describe()],
            }
        }
    else:
        drawn = {
            "distribution": {
                **result.config["distribution"],
                "added_mass_perturbed": distribution.perturbs_added_mass,
                "description": [line[2:] for line in distribution.describe()],
            }
        }
    write_json(
        out / "sweep.json",
        {
            "scenario": scenario_name,
            "seed": result.config["seed"],
            "samples": len(result.rows),
            **drawn,
            **({"columns": columns} if isinstance(distribution, Design) else {}),
            "percentile_method": "linear (numpy default), runs that did not diverge",
            "units": METRIC_UNITS,
            **result.summary,
        },
    )
    with atomic_write(out / "sweep.md") as handle:
        handle.write("\n".join(_report(result, scenario_name, distribution)) + "\n")
    if plots:
        from uwsnake.plots.figures import save_figure

        save_figure(
            _histograms(result, f"{scenario_name}: {len(result.rows)} samples"), out / "sweep.png"
        )
    return out
