"""Parameter studies over scenarios: the paper's claim that performance improves as T shrinks.

Paper Sec. 4.1: "the tracking error ... can achieve arbitrary closeness by reducing T".
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from uwsnake.analysis.metrics import tracking_metrics
from uwsnake.experiments.presets import run_preset
from uwsnake.experiments.scenario import Scenario
from uwsnake.experiments.sweep.design import Design, Factor
from uwsnake.experiments.sweep.evaluation import METRICS
from uwsnake.io import atomic_write, ensure_directory, write_json
from uwsnake.plots.figures import save_figure
from uwsnake.sim import SimulationDiverged
from uwsnake.sim.result import Result

__all__ = [
    "SAMPLE_TIMES",
    "STUDY_METRICS",
    "TrackingColumns",
    "sample_time_design",
    "sample_time_study",
    "write_study",
]

#: The sample times of the study [s] (issue: T = 0.02 ... 0.001).
SAMPLE_TIMES = (0.02, 0.01, 0.005, 0.002, 0.001)
#: The metrics tabulated (see :func:`uwsnake.analysis.metrics.tracking_metrics`).
STUDY_METRICS = ("rms_y_minus_y_id", "max_y_minus_y_id", "rms_u_minus_u_id", "rms_tracking_error")


@dataclass(frozen=True)
class TrackingColumns:
    """The sample-time preset's extra columns: :data:`STUDY_METRICS` of the ideal response.

    ``TrackingColumns()(sample, outcome)``: the entries of :data:`STUDY_METRICS` that the
    sweep's metrics lack (:func:`uwsnake.analysis.metrics.tracking_metrics` after
    ``simulation.transient``, against the ideal response of paper eq. (12), hence
    ``post_process``), NaN for a diverged run.
    """

    post_process = True

    def __call__(self, sample: Scenario, outcome: Result | SimulationDiverged) -> dict:
        """The columns of one sample (``outcome``: its Result or SimulationDiverged)."""
        extra = [name for name in STUDY_METRICS if name not in METRICS]
        if isinstance(outcome, SimulationDiverged):
            return dict.fromkeys(extra, float("nan"))
        metrics = tracking_metrics(outcome, sample.simulation.transient)
        return {name: metrics.get(name, float("nan")) for name in extra}


def sample_time_design(
    sample_times: Sequence[float] = SAMPLE_TIMES, laws: Sequence[str] = ("exact", "euler")
) -> Design:
    """The sample-time preset's design: ``l1.law`` over ``laws`` crossed with ``sample_time``.

    Parameters
    ----------
    sample_times : sequence of float
        Periods T [s] (the faster-varying key).
    laws : sequence of {"exact", "euler"}
        Adaptation laws.

    Returns
    -------
    Design
        The grid, law by law, ``sample_times`` within each law.
    """
    return Design(
        (
            Factor("l1.law", "grid", tuple(laws)),
            Factor("sample_time", "grid", tuple(float(period) for period in sample_times)),
        )
    )


def _study_row(row: dict) -> dict:
    """The sample-time study's row of a sweep row."""
    study = {"law": row["l1.law"], "sample_time": row["sample_time"], "diverged": row["diverged"]}
    if row["diverged"]:
        study["diverged_at"] = row["diverged_at"]
    return study | {name: row[name] for name in STUDY_METRICS}


def sample_time_study(
    scenario: Scenario,
    sample_times: Sequence[float] = SAMPLE_TIMES,
    *,
    laws: Sequence[str] = ("exact", "euler"),
    progress: Callable[[dict], None] | None = None,
    engine: dict | None = None,
) -> list[dict]:
    """Run ``scenario`` at every sample time and adaptation law.

    Parameters
    ----------
    scenario : Scenario
        An L1 scenario (``controller = "l1"``), typically ``paper-case1``.
    sample_times : sequence of float
        Periods T [s]; the scenario's duration must be a multiple of each.
    laws : sequence of {"exact", "euler"}
        Adaptation laws compared side by side.
    progress : callable, optional
        ``progress(row)`` after each run (in the order of the rows).
    engine : dict, optional
        Keyword-only. Keyword arguments of the sweep (``out_dir`` for its journal and files,
        ``workers``, ``scheduler``, ...; :func:`uwsnake.experiments.presets.run_preset`).

    Returns
    -------
    list of dict
        One row per (law, T): ``law``, ``sample_time``, ``diverged`` (and ``diverged_at``
        [s] where it diverged) and :data:`STUDY_METRICS` (NaN where the run diverged); the
        runs are the sweep of :func:`sample_time_design`.
    """
    if scenario["controller"] != "l1":
        raise ValueError(
            f"the sample-time study needs controller = 'l1'; got {scenario['controller']!r}"
        )
    design = sample_time_design(sample_times, laws)
    return run_preset(
        scenario,
        design,
        columns=TrackingColumns(),
        study_row=_study_row,
        progress=progress,
        engine=engine,
    )


def _figure(rows: list[dict], title: str) -> Figure:
    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    axes = fig.subplots(1, 2)
    for law in dict.fromkeys(row["law"] for row in rows):
        subset = [row for row in rows if row["law"] == law]
        periods = [row["sample_time"] for row in subset]
        axes[0].loglog(periods, [row["max_y_minus_y_id"] for row in subset], "o-", label=law)
        axes[1].loglog(periods, [row["rms_u_minus_u_id"] for row in subset], "o-", label=law)
    axes[0].set_ylabel(r"max $|y - y_{id}|$ [rad]")
    axes[1].set_ylabel(r"RMS $u - u_{id}$ [N m]")
    for ax in axes:
        ax.set_xlabel("sample time T [s]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(title="law")
    fig.suptitle(title)
    return fig


def write_study(
    rows: list[dict],
    out_dir: str | Path,
    *,
    title: str,
    columns: Sequence[str] | None = None,
    figure: Figure | None = None,
) -> Path:
    """Write ``study.csv``, ``study.md``, ``study.json`` and ``study.png`` into ``out_dir``.

    Parameters
    ----------
    rows : list of dict
        The study's rows.
    out_dir : str or Path
        The results directory (created if needed); every file is written atomically.
    title : str
        Title of the table and the figure.
    columns : sequence of str, optional
        Keyword-only. The table's columns (default: the sample-time study's).
    figure : matplotlib.figure.Figure, optional
        Keyword-only. The figure (default: the sample-time study's figure of ``rows``).

    Returns
    -------
    Path
        The results directory.
    """
    out = ensure_directory(out_dir)
    columns = ["law", "sample_time", "diverged", *STUDY_METRICS] if columns is None else columns
    with atomic_write(out / "study.csv") as handle:
        handle.write(",".join(columns) + "\n")
        for row in rows:
            handle.write(",".join(_cell(row[name]) for name in columns) + "\n")
    with atomic_write(out / "study.md") as handle:
        handle.write(f"# {title}\n\n| " + " | ".join(columns) + " |\n")
        handle.write("|" + "---|" * len(columns) + "\n")
        for row in rows:
            handle.write("| " + " | ".join(_cell(row[name]) for name in columns) + " |\n")
    write_json(out / "study.json", {"title": title, "rows": rows})
    save_figure(_figure(rows, title) if figure is None else figure, out / "study.png")
    return out


def _cell(value: object) -> str:
    if isinstance(value, float):
        return "nan" if not np.isfinite(value) else f"{value:.4g}"
    return str(value)
