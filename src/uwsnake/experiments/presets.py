"""The preset studies on the sweep engine: a named design, extra columns, the preset's rows.

A preset (``uwsnake study sample-time|filter-bandwidth|input-gain SCENARIO``) is a
:class:`~uwsnake.experiments.sweep.Design` over the keys it varies, run by
:func:`~uwsnake.experiments.sweep.run_sweep` (the batch engine, the journal, resume, local
workers or a Dask scheduler) with the preset's extra columns computed beside each sample's
metrics (``columns=``), then each sweep row turned into the preset's own row. The rows are
reported and returned in the design's order whatever order the samples finish in.
"""

from __future__ import annotations

from collections.abc import Callable

from uwsnake.experiments.scenario import Scenario
from uwsnake.experiments.sweep.design import Design
from uwsnake.experiments.sweep.run import run_sweep

__all__ = ["run_preset"]


def run_preset(
    scenario: Scenario,
    design: Design,
    *,
    columns: Callable,
    study_row: Callable[[dict], dict],
    progress: Callable[[dict], None] | None = None,
    engine: dict | None = None,
) -> list[dict]:
    """The rows of a preset: ``design`` swept with ``columns``, each row made by ``study_row``.

    Parameters
    ----------
    scenario : Scenario
        The studied scenario.
    design : Design
        The preset's keys and values (a grid, crossed or zipped).
    columns : callable
        Keyword-only. ``columns(sample, outcome) -> dict``, the preset's extra columns of each
        sample (see ``columns`` of :func:`~uwsnake.experiments.sweep.run_sweep`).
    study_row : callable
        Keyword-only. ``study_row(row) -> dict``: the preset's row of a sweep row (which holds
        ``index``, the varied keys' columns, the metrics and the extra columns).
    progress : callable, optional
        Keyword-only. ``progress(row)`` for each preset row, in the design's order, as soon as
        it and every row before it are done.
    engine : dict, optional
        Keyword-only. Keyword arguments of :func:`~uwsnake.experiments.sweep.run_sweep`
        (``out_dir``, ``workers``, ``scheduler``, ``connect_timeout``, ``resume``,
        ``fresh``); without ``out_dir`` nothing is written.

    Returns
    -------
    list of dict
        The preset's rows, in the design's order.
    """
    reported: list[dict] = []
    finished: dict[int, dict] = {}

    def report_ready() -> None:
        while len(reported) in finished:
            reported.append(study_row(finished.pop(len(reported))))
            if progress is not None:
                progress(reported[-1])

    def on_sample(row: dict, _done: int, _samples: int) -> None:
        finished[row["index"]] = row
        report_ready()

    result = run_sweep(
        scenario,
        design=design,
        columns=columns,
        on_sample=on_sample,
        plots=False,
        **(engine or {}),
    )
    finished.update((row["index"], row) for row in result.rows[len(reported) :])
    report_ready()  # the samples of a resumed journal, which on_sample does not see
    return reported
