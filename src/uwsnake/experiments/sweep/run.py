"""Running a sweep: the samples in parallel batches, journalled, resumable."""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import asdict
from pathlib import Path

from uwsnake.experiments.batch import run_scenarios, setups
from uwsnake.experiments.parallel import (
    DEFAULT_CONNECT_TIMEOUT,
    SchedulerError,
    Usage,
    check_connect_timeout,
    check_workers,
    run_parallel,
)
from uwsnake.experiments.scenario import Scenario, load_scenario
from uwsnake.experiments.sweep.design import Design, check_design_values
from uwsnake.experiments.sweep.distributions import (
    ADDED_MASS_KEY,
    Distribution,
    draw_sample,
    sample_scenario,
)
from uwsnake.experiments.sweep.evaluation import METRICS, outcome_metrics
from uwsnake.experiments.sweep.lock import DirectoryLock
from uwsnake.experiments.sweep.result import SweepInterrupted, SweepResult
from uwsnake.experiments.sweep.sensitivity import sweep_sensitivity
from uwsnake.experiments.sweep.statistics import summarise_samples
from uwsnake.experiments.sweep.writers import write_sweep
from uwsnake.io import ensure_directory
from uwsnake.io.journal import Journal, JournalMismatch
from uwsnake.models.compiled import LANES
from uwsnake.sim import run_many
from uwsnake.validation import check_integer

__all__ = [
    "DEFAULT_BATCH_SIZE",
    "JOURNAL",
    "balanced_chunks",
    "evaluate_points",
    "key_columns",
    "run_sweep",
]

#: Most samples per task: a task draws its samples and runs them in one compiled batch where
#: the scenario allows it (:func:`uwsnake.experiments.batch.run_scenarios`), sharing one design;
#: the tasks are balanced over the workers (:func:`balanced_chunks`), in whole blocks of
#: ``LANE_BLOCK`` runs where they can. The results do not depend on it, nor on the number
#: of workers. 32: whole blocks (paper-case1, 10 s, one worker, CPU per sample: 3.85-3.9 ms in
#: batches of 24 or 32, 4.05 at 31, 4.3-4.4 at 20, 23 or 25, whose last block is part
#: empty); ``uwsnake sweep`` lowers it to what the memory budget holds.
DEFAULT_BATCH_SIZE = 32
#: The runs the plant's lane kernels integrate together (``uwsnake.models.compiled.LANES``,
#: one block of ``rk4_lanes`` and ``dopri_lanes``); a part-empty block costs what a full one
#: does, so the tasks come in multiples of it.
LANE_BLOCK = LANES
#: The journal of finished samples in a sweep's output directory.
JOURNAL = "journal.jsonl"


#: The designs this process made for its sweep tasks: a worker designs once, not per task.
_DESIGNS: dict = {}


def _task(task: tuple) -> list[dict]:
    """The rows of samples ``indices`` of the sweep of ``scenario``, drawn and run here.

    ``task``: ``(scenario, distribution, seed, indices)`` (the default perturbations, drawn
    here) or ``(scenario, None, seed, indices, values, columns)`` (a design's validated values
    per sample, drawn by the parent, and the extra columns of each row, or None).
    """
    scenario, distribution, seed, indices, *design = task
    columns = design[1] if design else None
    samples = _samples(task)
    # the metrics read the states, torques and references only: no post-processing and no
    # logged signal unless the extra columns read them
    derived = columns is not None and columns.post_process
    outcomes = run_scenarios(
        samples, post_process=derived, designs=_DESIGNS, signals=columns is not None
    )
    if distribution is not None:
        return [
            _row(index, sample, outcome_metrics(sample, outcome))
            for index, sample, outcome in zip(indices, samples, outcomes, strict=True)
        ]
    return [
        _design_row(index, sample, outcome_metrics(sample, outcome), values)
        | ({} if columns is None else columns(sample, outcome))
        for index, sample, outcome, values in zip(
            indices, samples, outcomes, design[0], strict=True
        )
    ]


def _samples(task: tuple) -> list[Scenario]:
    """The scenarios of the samples of ``task`` (:func:`_task`)."""
    scenario, distribution, seed, indices, *design = task
    if distribution is not None:
        return [
            sample_scenario(scenario, draw_sample(distribution, seed, index=i)) for i in indices
        ]
    return [scenario.with_values(v) for v in design[0]]


def _prepare_workers(task: tuple) -> None:
    """Before the workers fork, what each would otherwise do in its first task (about 0.3 s).

    The design of ``task``'s samples (kept in :data:`_DESIGNS`, which the forked workers
    inherit) and numba's start-up: its typing and target contexts and the compiled loop
    loaded from the cache, by running two of the samples over one sample period. Done once
    here instead of once in every worker; a task's results do not depend on it.
    """
    try:
        short = []
        for setup in setups(_samples(task)[:2], _DESIGNS):
            simulation = setup.simulation
            disturbance = simulation.disturbance
            short.append(
                dataclasses.replace(
                    simulation,
                    duration=simulation.sample_time,
                    disturbance=None if disturbance is None else disturbance.fresh(),
                )
            )
        run_many(short, derived=False, signals=False)
    except Exception:  # noqa: BLE001 - only a head start: the task itself reports what fails
        return


def key_columns(key: str, value: object) -> dict:
    """The ``samples.csv`` columns of a varied key: ``key``, or ``key[i]`` for a list.

    Parameters
    ----------
    key : str
        The varied key's dotted path.
    value : object
        Its value in one sample (a list for a vector key).

    Returns
    -------
    dict
        The column names and their values.
    """
    if isinstance(value, list | tuple):
        return {f"{key}[{i}]": entry for i, entry in enumerate(value)}
    return {key: value}


def _design_row(index: int, scenario: Scenario, metrics: dict, values: dict) -> dict:
    row = {"index": index, "seed": scenario["seed"]}
    for key in values:
        row.update(key_columns(key, scenario[key]))
    return {**row, **metrics}


def _row(index: int, scenario: Scenario, metrics: dict) -> dict:
    current = scenario.robot.current
    return {
        "index": index,
        "seed": scenario["seed"],
        "drag_scale": scenario["plant.drag_scale"],
        "added_mass_scale": scenario[ADDED_MASS_KEY],
        "current_x": current[0],
        "current_y": current[1],
        **metrics,
    }


def balanced_chunks(
    indices: list[int], batch_size: int, *, workers: int, block: int = 1
) -> list[list[int]]:
    """Split ``indices`` into consecutive chunks of at most ``batch_size``, as even as can be.

    The number of chunks is the least multiple of ``workers`` that keeps them within
    ``batch_size`` (or one per index, if fewer), so every worker gets as many chunks of
    about the same size and each chunk is one compiled batch. With ``block`` > 1, when
    ``batch_size`` is at least ``block`` and there are at least four blocks of ``block``
    indices per worker (fewer would leave the workers unevenly loaded), the same is done with
    whole blocks, the last chunk taking the remainder: the chunks are multiples of ``block``.

    Parameters
    ----------
    indices : list of int
        The sample indices to run, in order.
    batch_size : int
        Most indices per chunk (>= 1).
    workers : int
        Worker processes (>= 1).
    block : int, optional
        Keyword-only. Chunk sizes in multiples of it (``LANE_BLOCK`` for compiled
        batches); default 1.

    Returns
    -------
    list of list of int
        The chunks, in order; their sizes differ by at most one (at most one ``block``, and
        the last by less, with ``block`` > 1).
    """
    blocks = list(range(-(-len(indices) // block)))
    if block > 1 and batch_size >= block and len(blocks) >= 4 * workers:
        chunks = balanced_chunks(blocks, batch_size // block, workers=workers)
        return [indices[chunk[0] * block : (chunk[-1] + 1) * block] for chunk in chunks]
    count = -(-len(indices) // batch_size)
    count = min(len(indices), -(-count // workers) * workers)
    size, extra = divmod(len(indices), max(count, 1))
    bounds = [i * size + min(i, extra) for i in range(count + 1)]
    return [indices[a:b] for a, b in zip(bounds, bounds[1:], strict=False)]


def evaluate_points(
    scenario: Scenario,
    points: list[dict],
    *,
    first_index: int = 0,
    workers: int | None = None,
    scheduler: str | None = None,
    connect_timeout: float = DEFAULT_CONNECT_TIMEOUT,
    batch_size: int = DEFAULT_BATCH_SIZE,
    columns: Callable | None = None,
) -> list[dict]:
    """The sweep rows of ``scenario`` at each of ``points``, run as a sweep's tasks are.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    points : list of dict
        Per run, its values by key (validated here by the schema first).
    first_index : int
        The ``index`` of the first row.
    workers : int, optional
        Keyword-only. Local worker processes (default: all cores).
    scheduler : str, optional
        Keyword-only. Dask distributed scheduler address; the runs go to its cluster.
    connect_timeout : float
        Keyword-only. Seconds to wait for the scheduler; default 10.
    batch_size : int
        Keyword-only. Most runs per parallel task (>= 1), as in :func:`run_sweep`;
        default 25.
    columns : callable, optional
        Keyword-only. As :func:`run_sweep`.

    Returns
    -------
    list of dict
        The rows, in the order of ``points``.
    """
    values = check_design_values(points)
    indices = list(range(first_index, first_index + len(values)))
    local = 1 if scheduler is not None else check_workers(workers)
    offsets = balanced_chunks(
        list(range(len(values))), batch_size, workers=local, block=LANE_BLOCK
    )
    tasks = [
        (scenario, None, 0, [indices[k] for k in chunk], [values[k] for k in chunk], columns)
        for chunk in offsets
    ]
    chunks = run_parallel(
        _task, tasks, workers=workers, scheduler=scheduler, connect_timeout=connect_timeout
    )
    return [row for chunk in chunks for row in chunk]


def _config(
    scenario: Scenario, seed: int, plan: Distribution | Design, columns: Callable | None
) -> dict:
    if isinstance(plan, Design):
        return {
            "scenario": scenario.to_toml(every_section=True),
            "seed": seed,
            "design": plan.to_json(),
            "metrics": list(METRICS),
            **({} if columns is None else {"columns": repr(columns)}),
        }
    return {
        "scenario": scenario.to_toml(every_section=True),
        "seed": seed,
        "distribution": asdict(plan),
        "added_mass_perturbed": plan.perturbs_added_mass,
        "metrics": list(METRICS),
    }


def _open_journal(out: Path, config: dict, resume: bool | None, fresh: bool) -> Journal:
    path = out / JOURNAL
    if fresh and path.exists():
        path.unlink()
    if resume is True and not path.exists():
        raise ValueError(f"--resume: {str(out)!r} has no {JOURNAL} to resume")
    if resume is False and path.exists():
        raise ValueError(f"{str(out)!r} already holds a sweep; use --resume or --fresh")
    try:
        return Journal(path, config)
    except JournalMismatch as error:
        raise ValueError(
            f"{str(out)!r} holds a different sweep (differs in {error.differs}); "
            "use another --out directory, or --fresh to discard it"
        ) from None


def run_sweep(
    scenario: Scenario | str,
    samples: int | None = None,
    *,
    seed: int = 0,
    distribution: Distribution | None = None,
    design: Design | None = None,
    out_dir: str | os.PathLike | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool | None = None,
    fresh: bool = False,
    plots: bool = True,
    on_sample: Callable[[dict, int, int], None] | None = None,
    connect_timeout: float = DEFAULT_CONNECT_TIMEOUT,
    batch_size: int = DEFAULT_BATCH_SIZE,
    columns: Callable | None = None,
) -> SweepResult:
    """Run a Monte Carlo sweep of ``scenario``.

    Parameters
    ----------
    scenario : Scenario or str
        The scenario (or a built-in name / TOML path), overrides applied.
    samples : int, optional
        Number of samples N (>= 1); with ``design``, None or ``design.size``.
    seed : int
        The sweep's seed (>= 0); the default perturbations draw the runs' seeds from it.
    distribution : Distribution, optional
        The default perturbations: ``Distribution()`` (log-normal sigma 0.1 on drag and
        added mass). Not with ``design``.
    design : Design, optional
        The keys to vary instead (:mod:`~uwsnake.experiments.sweep.design`): only they vary,
        every other key (the run's seed too) keeps the scenario's value. Every value is
        validated before the first run.
    out_dir : str or PathLike, optional
        Write the journal, ``samples.csv``, ``sweep.json``, ``sweep.md`` and ``sweep.png``
        here; without it nothing is written and nothing resumed.
    workers : int, optional
        Local worker processes (default: all cores).
    scheduler : str, optional
        Dask distributed scheduler address; the runs go to its cluster.
    resume : bool, optional
        None (default): take the finished samples of a journal in ``out_dir`` if there is
        one; True: require one; False: refuse to run into a directory that has one.
    fresh : bool
        Discard a journal in ``out_dir`` first.
    plots : bool
        Write ``sweep.png``.
    on_sample : callable, optional
        ``on_sample(row, done, samples)`` after each new sample is journalled (the samples of
        a task are journalled together, then reported one by one); if it raises, the sweep
        stops (the journal keeps what finished).
    connect_timeout : float
        Seconds to wait for the scheduler.
    batch_size : int
        Most samples per parallel task (run as one compiled batch where possible; >= 1).
    columns : callable, optional
        With ``design`` only: ``columns(sample, outcome) -> dict``, more columns of each row
        from the sample's scenario and its :class:`~uwsnake.sim.Result` (or
        :class:`~uwsnake.sim.SimulationDiverged`), computed where the sample runs (picklable,
        e.g. a frozen dataclass; its ``repr`` identifies it in the journal); its attribute
        ``post_process`` (bool) asks for the derived signals (the presets of
        :mod:`uwsnake.experiments.presets`).

    Returns
    -------
    SweepResult
        The rows by sample index, their summary and where they were written.

    Raises
    ------
    ValueError
        For bad arguments, an unknown scenario, an unwritable ``out_dir`` or a journal of a
        different sweep; :class:`~uwsnake.experiments.parallel.SchedulerError` for a
        scheduler that cannot be reached; :class:`~uwsnake.experiments.sweep.lock.DirectoryBusy`
        when another running sweep writes into ``out_dir`` (its lock file ``sweep.lock``).
    SweepInterrupted
        On Ctrl-C (``KeyboardInterrupt``) or when ``on_sample`` raises; chained to the cause.
    """
    seed = check_integer("seed", seed, minimum=0)
    batch_size = check_integer("batch_size", batch_size, minimum=1)
    check_connect_timeout(connect_timeout)
    values = None
    if columns is not None and design is None:
        raise ValueError("columns= needs a design (the default perturbations have fixed columns)")
    if design is not None:
        if distribution is not None:
            raise ValueError(
                "give a distribution (the default perturbations) or a design, not both"
            )
        if samples is not None and samples != design.size:
            raise ValueError(f"samples={samples!r}: the design has {design.size} samples")
        samples = design.size
        values = check_design_values(design.points(seed))  # before anything runs
    samples = check_integer("samples", samples, minimum=1)
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    plan = design if design is not None else distribution or Distribution()
    distribution = None if isinstance(plan, Design) else plan
    if workers is not None:
        check_workers(workers)
    config = _config(scenario, seed, plan, columns)
    usage, cpu_start = Usage(), time.process_time()
    # one sweep per directory, from before the journal is opened to the last file written
    lock = nullcontext() if out_dir is None else DirectoryLock(ensure_directory(out_dir))
    with lock:
        journal = None
        if out_dir is not None:
            journal = _open_journal(Path(out_dir), config, resume, fresh)
        try:
            journalled = journal.records if journal is not None else {}
            done = {i: row for i, row in journalled.items() if i < samples}
            resumed = len(done)
            missing = [i for i in range(samples) if i not in done]
            local = 1 if scheduler is not None else check_workers(workers)
            tasks = [
                (scenario, distribution, seed, chunk)
                if values is None
                else (scenario, None, seed, chunk, [values[i] for i in chunk], columns)
                for chunk in balanced_chunks(missing, batch_size, workers=local, block=LANE_BLOCK)
            ]

            def finished(_position: int, rows: list[dict]) -> None:
                if journal is not None:  # a task's samples in one write
                    journal.add(*rows)
                first = len(done)
                done.update((row["index"], row) for row in rows)
                if on_sample is not None:
                    for count, row in enumerate(rows, start=first + 1):
                        on_sample(row, count, samples)

            try:
                run_parallel(
                    _task,
                    tasks,
                    workers=workers,
                    scheduler=scheduler,
                    on_result=finished,
                    connect_timeout=connect_timeout,
                    usage=usage,
                    prepare=(lambda: _prepare_workers(tasks[0])) if tasks else None,
                )
            except SchedulerError:
                raise
            except (KeyboardInterrupt, Exception) as error:
                where = journal.path if journal is not None else None
                raise SweepInterrupted(len(done), samples, where, error) from error
        finally:
            if journal is not None:
                journal.close()
        rows = [done[i] for i in range(samples)]
        summary = summarise_samples(rows)
        if design is not None and design.sensitivity:
            keys = [factor.key for factor in design.drawn_factors]
            summary["sensitivity"] = sweep_sensitivity(rows, keys, metrics=METRICS, seed=seed)
        result = SweepResult(
            rows=rows,
            summary=summary,
            config=config,
            resumed=resumed,
            out_dir=None if out_dir is None else Path(out_dir),
            usage=usage,
        )
        if out_dir is not None:
            write_sweep(result, out_dir, distribution=plan, plots=plots)
        cpu = time.process_time() - cpu_start + usage.remote_cpu_s
        return dataclasses.replace(result, cpu_s=cpu)
