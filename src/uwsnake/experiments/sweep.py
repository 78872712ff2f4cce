"""Monte Carlo robustness sweeps of a scenario, and the parallel executor behind them.

A sweep runs ``N`` perturbed copies of one scenario and reports the spread of the metrics
of :data:`METRICS`. Sample ``i`` depends only on ``(seed, i)`` and on the distribution,
never on ``N``, on the number of workers or on where it runs, so a sweep gives identical
results on one core, on all cores (:class:`concurrent.futures.ProcessPoolExecutor`) and on a
Dask distributed cluster (``scheduler="tcp://host:port"``).

The distribution
----------------
Sample ``i`` of a sweep with seed ``S`` draws from
``numpy.random.default_rng(numpy.random.SeedSequence(S, spawn_key=(i,)))`` (the same stream
as ``numpy.random.SeedSequence(S).spawn(N)[i]`` for every ``N > i``), always in this order
and whatever is enabled:

1. ``z_d, z_a ~ N(0, 1)``: the plant's drag family (``c_t``, ``c_n``, ``c_t2``, ``c_n2``,
   ``lambda2``, ``lambda3``) is scaled by the log-normal factor ``exp(drag_sigma z_d)``,
   applied as ``plant.drag_scale`` (times the scenario's own value); the plant's added
   mass (``mu_t``, ``mu_n``, ``lambda1``) by ``exp(added_mass_sigma z_a)`` as
   ``plant.added_mass_scale``. Median 1, ``sigma = 0.1`` by default: about +-10 % at one
   standard deviation. The design model (the ``robot`` table) is not perturbed.
2. ``u_s, u_d ~ U[0, 1)``: with ``current_speed > 0`` an ocean current of speed
   ``current_speed u_s`` [m/s] towards the direction ``2 pi u_d`` [rad] replaces
   ``robot.current`` (off by default).
3. The run's ``seed`` (sensor noise, paper-case disturbances): an integer in ``[0, 2**32)``.

Every finished sample is appended to ``journal.jsonl`` in the output directory (one line,
one ``write``, then ``fsync``); a sweep interrupted by Ctrl-C or a crash keeps them, and
running it again into the same directory (``resume``) runs only the missing samples.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import math
import multiprocessing
import os
import sys
import threading
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from uwsnake.io import atomic_write, ensure_directory, write_json
from uwsnake.experiments.batch import run_scenarios
from uwsnake.experiments.scenario import Scenario, load_scenario
from uwsnake.analysis.metrics import locomotion_metrics, tracking_metrics
from uwsnake.sim.simulator import SimulationDiverged

__all__ = [
    "DEFAULT_BATCH_SIZE",
    "DEFAULT_CONNECT_TIMEOUT",
    "JOURNAL",
    "METRICS",
    "METRIC_UNITS",
    "PERCENTILES",
    "Distribution",
    "SchedulerError",
    "SweepInterrupted",
    "SweepResult",
    "add_cli",
    "draw_sample",
    "evaluate",
    "run_parallel",
    "run_sweep",
    "sample_scenario",
    "summarise_samples",
    "write_csv",
    "write_sweep",
]

#: Samples per task: a task runs its samples in one compiled batch where the scenario
#: allows it (:func:`uwsnake.experiments.batch.run_scenarios`); the results do not depend on it.
DEFAULT_BATCH_SIZE = 10

#: The metrics of every run (see :func:`evaluate`).
METRICS = (
    "rms_tracking_error",
    "max_tracking_error",
    "rms_torque",
    "torque_total_variation",
    "energy",
    "mean_forward_speed",
)
#: Units of :data:`METRICS`.
METRIC_UNITS = {
    "rms_tracking_error": "rad",
    "max_tracking_error": "rad",
    "rms_torque": "N m",
    "torque_total_variation": "N m",
    "energy": "J",
    "mean_forward_speed": "m/s",
}
#: Percentiles reported by :func:`summarise_samples` (linear interpolation, numpy's default).
PERCENTILES = (5, 25, 50, 75, 95)
#: The journal of finished samples in a sweep's output directory.
JOURNAL = "journal.jsonl"
#: Seconds to wait for a Dask scheduler before giving up.
DEFAULT_CONNECT_TIMEOUT = 10.0

_ADDED_MASS_KEY = "plant.added_mass_scale"
_JOURNAL_FORMAT = 1


class SchedulerError(ValueError):
    """The Dask scheduler cannot be reached (the message names its address)."""


class SweepInterrupted(RuntimeError):
    """A sweep stopped before its last sample; the finished ones are in the journal.

    Attributes
    ----------
    done, total : int
        Samples finished (journalled) and asked for.
    journal : Path or None
        The journal holding them.
    """

    def __init__(
        self, done: int, total: int, journal: Path | None, cause: BaseException | None = None
    ) -> None:
        self.done, self.total, self.journal = done, total, journal
        why = (
            ""
            if cause is None or isinstance(cause, KeyboardInterrupt)
            else (f" by {type(cause).__name__}: {cause}")
        )
        where = (
            f"; the finished samples are kept in {str(journal)!r}: run the same command again "
            "(or with --resume) to complete it"
            if journal is not None
            else ""
        )
        super().__init__(f"sweep interrupted{why} after {done} of {total} samples{where}")


# -- one run ------------------------------------------------------------------------------


def evaluate(scenario: Scenario) -> dict:
    """Run ``scenario`` and return its metrics.

    Parameters
    ----------
    scenario : Scenario
        The run.

    Returns
    -------
    dict
        ``diverged`` (bool), ``diverged_at`` [s] (NaN unless diverged), ``simulated`` [s]
        (simulated time reached) and every entry of :data:`METRICS`: from
        :func:`uwsnake.analysis.metrics.tracking_metrics` after ``simulation.transient`` and
        :func:`uwsnake.analysis.metrics.locomotion_metrics` (second half of the run). A diverged
        run has NaN metrics.
    """
    return _metrics(scenario, run_scenarios([scenario])[0])


def _metrics(scenario: Scenario, outcome) -> dict:
    if isinstance(outcome, SimulationDiverged):
        return {
            "diverged": True,
            "diverged_at": float(outcome.time),
            "simulated": float(outcome.time),
            **dict.fromkeys(METRICS, math.nan),
        }
    metrics = {
        **tracking_metrics(outcome, scenario["simulation.transient"]),
        **locomotion_metrics(outcome),
    }
    return {
        "diverged": False,
        "diverged_at": math.nan,
        "simulated": float(outcome.time[-1] - outcome.time[0]),
        **{name: float(metrics.get(name, math.nan)) for name in METRICS},
    }


# -- the parallel executor ----------------------------------------------------------------


def _context():
    # fork (Linux, no other Python thread): workers start at once with uwsnake imported and
    # the kernel loaded. Otherwise forkserver: workers fork from a clean server that imported
    # uwsnake once, safe when this process runs threads (a Dask client, ...); else spawn.
    methods = multiprocessing.get_all_start_methods()
    if sys.platform == "linux" and "fork" in methods and threading.active_count() == 1:
        return multiprocessing.get_context("fork")
    if "forkserver" in methods:
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(["uwsnake.experiments.sweep"])
        return context
    return multiprocessing.get_context("spawn")


_BLAS_LIMITED = False


def _limit_blas_threads() -> None:
    # One worker per core: OpenBLAS's own threads would only spin against the other workers
    # (measured: twice the CPU time of a run for no gain in wall time).
    global _BLAS_LIMITED
    if not _BLAS_LIMITED:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
        _BLAS_LIMITED = True


def _in_worker(function: Callable, task: object) -> object:
    _limit_blas_threads()
    return function(task)


def _check_workers(workers: int | None) -> int:
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers={workers!r} must be an integer >= 1")
    return workers


def _connect(scheduler: str, timeout: float):
    try:
        from distributed import Client
    except ImportError:
        raise SchedulerError(
            f"--scheduler {scheduler!r} needs dask.distributed: pip install 'uwsnake[distributed]'"
        ) from None
    try:
        return Client(scheduler, timeout=timeout, set_as_default=False)
    except Exception as error:  # OSError, TimeoutError, ValueError of a bad address, ...
        raise SchedulerError(
            f"cannot connect to the Dask scheduler {scheduler!r} within {timeout:g} s: "
            f"{type(error).__name__}: {error}"
        ) from None


def run_parallel(
    function: Callable,
    tasks: Sequence,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    on_result: Callable[[int, object], None] | None = None,
    connect_timeout: float = DEFAULT_CONNECT_TIMEOUT,
) -> list:
    """Return ``[function(task) for task in tasks]``, computed in parallel.

    Parameters
    ----------
    function : callable
        A module-level function (it is pickled by reference).
    tasks : sequence
        Its arguments (picklable).
    workers : int, optional
        Local worker processes; default :func:`os.cpu_count`. With 1, the tasks run in this
        process, one after the other.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:port``); the tasks then run on
        its cluster and ``workers`` is ignored.
    on_result : callable, optional
        ``on_result(position, value)``, called in this process as each task finishes (in
        completion order). If it raises, the remaining tasks are cancelled and the
        exception propagates.
    connect_timeout : float
        Seconds to wait for the scheduler.

    Returns
    -------
    list
        The values in the order of ``tasks``.

    Raises
    ------
    ValueError
        For bad ``workers``.
    SchedulerError
        For a scheduler that cannot be reached (naming its address).

    Notes
    -----
    Every worker (and this process while it runs the tasks itself) limits BLAS to one thread
    (:mod:`threadpoolctl`): the workers are the parallelism. Local workers are forked
    (Linux, when this process runs no other thread), else started by a fork server or
    spawned; in the latter cases a script that calls this must guard its entry point with
    ``if __name__ == "__main__":``, as for any process pool.
    """
    tasks = list(tasks)
    values: list = [None] * len(tasks)

    def finished(position: int, value: object) -> None:
        values[position] = value
        if on_result is not None:
            on_result(position, value)

    if not tasks:
        return values
    if scheduler is not None:
        _run_dask(function, tasks, scheduler, connect_timeout, finished)
        return values
    workers = min(_check_workers(workers), max(len(tasks), 1))
    if workers == 1:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(1):
            for position, task in enumerate(tasks):
                finished(position, function(task))
        return values
    pool = concurrent.futures.ProcessPoolExecutor(
        max_workers=workers, mp_context=_context(), initializer=_limit_blas_threads
    )
    try:
        futures = {pool.submit(function, task): position for position, task in enumerate(tasks)}
        for future in concurrent.futures.as_completed(futures):
            finished(futures[future], future.result())
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return values


def _run_dask(function, tasks, scheduler, timeout, finished) -> None:
    from distributed import as_completed

    client = _connect(scheduler, timeout)
    futures = []
    try:
        futures = [client.submit(_in_worker, function, task, pure=False) for task in tasks]
        positions = {future.key: position for position, future in enumerate(futures)}
        for future in as_completed(futures, loop=client.loop):
            finished(positions[future.key], future.result())
    finally:
        if futures:
            client.cancel(futures)
        client.close()


# -- the distribution ---------------------------------------------------------------------


@dataclass(frozen=True)
class Distribution:
    """The perturbations of a sweep (see the module's documentation for the draws).

    Parameters
    ----------
    drag_sigma : float
        Standard deviation of the log of the plant's drag factor (``plant.drag_scale``).
    added_mass_sigma : float
        Standard deviation of the log of the plant's added-mass factor
        (``plant.added_mass_scale``).
    current_speed : float
        Largest ocean-current speed [m/s]; the speed is uniform on ``[0, current_speed)``
        and the direction uniform; 0 leaves ``robot.current`` as the scenario sets it.
    """

    drag_sigma: float = 0.1
    added_mass_sigma: float = 0.1
    current_speed: float = 0.0

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
                or value < 0
            ):
                raise ValueError(f"{name}={value!r} must be a finite number >= 0")

    @property
    def perturbs_added_mass(self) -> bool:
        """Whether the added mass is perturbed (sigma > 0)."""
        return self.added_mass_sigma > 0

    def describe(self) -> list[str]:
        """Return the distribution as Markdown bullet lines."""
        lines = [
            f"- plant drag family (c_t, c_n, c_t2, c_n2, lambda2, lambda3) scaled by "
            f"exp({self.drag_sigma:g} z), z ~ N(0, 1) (`plant.drag_scale`)",
        ]
        if self.perturbs_added_mass:
            lines.append(
                f"- plant added mass (mu_t, mu_n, lambda1) scaled by exp({self.added_mass_sigma:g}"
                f" z'), z' ~ N(0, 1) (`{_ADDED_MASS_KEY}`)"
            )
        if self.current_speed > 0:
            lines.append(
                f"- ocean current: speed ~ U[0, {self.current_speed:g}) m/s, direction ~ "
                "U[0, 2 pi) (`robot.current`)"
            )
        lines.append("- run seed (sensor noise, disturbances) ~ U{0, ..., 2^32 - 1} (`seed`)")
        lines.append(
            "- sample i draws from SeedSequence(seed, spawn_key=(i,)) (= SeedSequence(seed)"
            ".spawn(N)[i]); the design model is not perturbed"
        )
        return lines


def draw_sample(distribution: Distribution, seed: int, index: int) -> dict:
    """Draw sample ``index`` of a sweep with ``seed``.

    Parameters
    ----------
    distribution : Distribution
        What is perturbed.
    seed : int
        The sweep's seed (>= 0).
    index : int
        The sample (>= 0).

    Returns
    -------
    dict
        ``drag_factor``, ``added_mass_factor`` (1.0 when not perturbed), ``current``
        (``[V_x, V_y]`` [m/s], or None when not perturbed) and ``seed`` (of the run).
    """
    for name, value in (("seed", seed), ("index", index)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
            raise ValueError(f"{name}={value!r} must be an integer >= 0")
    rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(index),)))
    z = rng.standard_normal(2)
    u = rng.random(2)
    run_seed = int(rng.integers(0, 2**32))
    current = None
    if distribution.current_speed > 0:
        speed, direction = distribution.current_speed * u[0], 2.0 * math.pi * u[1]
        current = [float(speed * math.cos(direction)), float(speed * math.sin(direction))]
    return {
        "drag_factor": float(math.exp(distribution.drag_sigma * z[0])),
        "added_mass_factor": (
            float(math.exp(distribution.added_mass_sigma * z[1]))
            if distribution.perturbs_added_mass
            else 1.0
        ),
        "current": current,
        "seed": run_seed,
    }


def sample_scenario(scenario: Scenario, sample: dict) -> Scenario:
    """Return ``scenario`` with the perturbations of ``sample`` (from :func:`draw_sample`)."""
    overrides = {
        "seed": sample["seed"],
        "plant.drag_scale": scenario["plant.drag_scale"] * sample["drag_factor"],
    }
    if sample["added_mass_factor"] != 1.0:
        overrides[_ADDED_MASS_KEY] = scenario[_ADDED_MASS_KEY] * sample["added_mass_factor"]
    if sample["current"] is not None:
        overrides["robot.current"] = list(sample["current"])
    return scenario.with_overrides(overrides)


# -- statistics ---------------------------------------------------------------------------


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
        stats = {"count": int(values.size)}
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


# -- the sweep ----------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep.

    Attributes
    ----------
    rows : list of dict
        One per sample, by index: ``index``, ``seed``, ``drag_scale``,
        ``added_mass_scale``, ``current_x``, ``current_y`` (what the plant ran with),
        ``diverged``, ``diverged_at``, ``simulated`` and :data:`METRICS`.
    summary : dict
        :func:`summarise_samples` of the rows.
    config : dict
        Scenario (as run, TOML), seed and distribution: what identifies the sweep.
    resumed : int
        Samples taken from an earlier run's journal.
    out_dir : Path or None
        Where the files went.
    """

    rows: list
    summary: dict
    config: dict
    resumed: int = 0
    out_dir: Path | None = field(default=None)


def _task(chunk: list[tuple[int, Scenario]]) -> list[tuple[int, dict]]:
    outcomes = run_scenarios([scenario for _, scenario in chunk])
    return [
        (index, _metrics(scenario, outcome))
        for (index, scenario), outcome in zip(chunk, outcomes, strict=True)
    ]


def _row(index: int, scenario: Scenario, metrics: dict) -> dict:
    current = scenario["robot.current"]
    added = scenario[_ADDED_MASS_KEY]
    return {
        "index": index,
        "seed": scenario["seed"],
        "drag_scale": scenario["plant.drag_scale"],
        "added_mass_scale": added,
        "current_x": current[0],
        "current_y": current[1],
        **metrics,
    }


class _Journal:
    """Append-only JSON-lines file: a header with the config, then one line per sample."""

    def __init__(self, path: Path, config: dict) -> None:
        self.path = path
        self.rows: dict[int, dict] = {}
        existed = path.exists()
        if existed:
            self._load(config)
        self._fd = self._open()
        if not existed:
            self._append({"format": _JOURNAL_FORMAT, "config": config})

    def _open(self) -> int:
        try:
            return os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        except OSError as error:
            raise ValueError(f"journal {str(self.path)!r} cannot be written: {error}") from None

    def _load(self, config: dict) -> None:
        data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1
        if end < len(data):  # a crash mid-line: drop the partial line
            os.truncate(self.path, end)
        lines = data[:end].splitlines()
        try:
            header = json.loads(lines[0]) if lines else None
        except json.JSONDecodeError:
            header = None
        if not isinstance(header, dict) or header.get("format") != _JOURNAL_FORMAT:
            raise ValueError(
                f"{str(self.path)!r} is not a uwsnake sweep journal; use another --out "
                "directory or --fresh"
            )
        if header["config"] != config:
            changed = sorted(
                key
                for key in set(config) | set(header["config"])
                if config.get(key) != header["config"].get(key)
            )
            raise ValueError(
                f"{str(self.path.parent)!r} holds a different sweep (differs in {changed}); "
                "use another --out directory, or --fresh to discard it"
            )
        for line in lines[1:]:
            row = json.loads(line)
            self.rows.setdefault(row["index"], row)

    def _append(self, record: dict) -> None:
        data = (json.dumps(record, allow_nan=True) + "\n").encode()
        written = os.write(self._fd, data)  # one write: O_APPEND puts it whole at the end
        while written < len(data):  # only on a full disk or a signal
            written += os.write(self._fd, data[written:])
        os.fsync(self._fd)

    def add(self, row: dict) -> None:
        self._append(row)
        self.rows[row["index"]] = row

    def close(self) -> None:
        os.close(self._fd)


def _config(scenario: Scenario, seed: int, distribution: Distribution) -> dict:
    return {
        "scenario": scenario.to_toml(),
        "seed": seed,
        "distribution": asdict(distribution),
        "added_mass_perturbed": distribution.perturbs_added_mass,
        "metrics": list(METRICS),
    }


def run_sweep(
    scenario: Scenario | str,
    samples: int,
    *,
    seed: int = 0,
    distribution: Distribution | None = None,
    out_dir: str | os.PathLike | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool | None = None,
    fresh: bool = False,
    plots: bool = True,
    on_sample: Callable[[dict, int, int], None] | None = None,
    connect_timeout: float = DEFAULT_CONNECT_TIMEOUT,
    batch_size: int = DEFAULT_BATCH_SIZE,
) -> SweepResult:
    """Run a Monte Carlo sweep of ``scenario``.

    Parameters
    ----------
    scenario : Scenario or str
        The scenario (or a built-in name / TOML path), overrides applied.
    samples : int
        Number of samples N (>= 1).
    seed : int
        The sweep's seed (>= 0); the runs' seeds are drawn from it.
    distribution : Distribution, optional
        Default ``Distribution()`` (log-normal sigma 0.1 on drag and added mass).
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
        ``on_sample(row, done, samples)`` after each new sample is journalled; if it raises,
        the sweep stops (the journal keeps what finished).
    connect_timeout : float
        Seconds to wait for the scheduler.
    batch_size : int
        Samples per parallel task (run as one compiled batch where possible; >= 1).

    Returns
    -------
    SweepResult

    Raises
    ------
    ValueError
        For bad arguments, an unknown scenario, an unwritable ``out_dir`` or a journal of a
        different sweep; :class:`SchedulerError` for a scheduler that cannot be reached.
    SweepInterrupted
        On Ctrl-C (``KeyboardInterrupt``) or when ``on_sample`` raises; chained to the cause.
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ValueError(f"samples={samples!r} must be an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed={seed!r} must be an integer >= 0")
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    distribution = Distribution() if distribution is None else distribution
    if workers is not None:
        _check_workers(workers)
    config = _config(scenario, seed, distribution)
    journal = None
    if out_dir is not None:
        out = ensure_directory(out_dir)
        path = out / JOURNAL
        if fresh and path.exists():
            path.unlink()
        if resume is True and not path.exists():
            raise ValueError(f"--resume: {str(out)!r} has no {JOURNAL} to resume")
        if resume is False and path.exists():
            raise ValueError(f"{str(out)!r} already holds a sweep; use --resume or --fresh")
        journal = _Journal(path, config)
    try:
        done = {i: row for i, row in (journal.rows if journal else {}).items() if i < samples}
        resumed = len(done)
        tasks = [
            (i, sample_scenario(scenario, draw_sample(distribution, seed, i)))
            for i in range(samples)
            if i not in done
        ]
        scenarios = dict(tasks)
        if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
            raise ValueError(f"batch_size={batch_size!r} must be an int >= 1")
        chunks = [tasks[i : i + batch_size] for i in range(0, len(tasks), batch_size)]

        def finished(_position: int, values: list[tuple[int, dict]]) -> None:
            for index, metrics in values:
                row = _row(index, scenarios[index], metrics)
                if journal is not None:
                    journal.add(row)
                done[index] = row
                if on_sample is not None:
                    on_sample(row, len(done), samples)

        try:
            run_parallel(
                _task,
                chunks,
                workers=workers,
                scheduler=scheduler,
                on_result=finished,
                connect_timeout=connect_timeout,
            )
        except SchedulerError:
            raise
        except (KeyboardInterrupt, Exception) as error:
            where = journal.path if journal else None
            raise SweepInterrupted(len(done), samples, where, error) from error
    finally:
        if journal is not None:
            journal.close()
    rows = [done[i] for i in range(samples)]
    result = SweepResult(
        rows=rows,
        summary=summarise_samples(rows),
        config=config,
        resumed=resumed,
        out_dir=None if out_dir is None else Path(out_dir),
    )
    if out_dir is not None:
        write_sweep(result, out_dir, distribution, plots=plots)
    return result


# -- output -------------------------------------------------------------------------------


def _cell(value) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else "nan"
    return str(value)


def _short(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}" if math.isfinite(value) else "nan"
    return str(value)


def _columns() -> list[str]:
    return [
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
    ]


def write_csv(path: Path, rows: Sequence[dict], columns: Sequence[str]) -> None:
    """Write ``rows`` as CSV atomically (floats exactly, as Python's ``repr``)."""
    with atomic_write(path) as handle:
        handle.write(",".join(columns) + "\n")
        for row in rows:
            handle.write(",".join(_cell(row.get(name)) for name in columns) + "\n")


def _histograms(result: SweepResult, title: str):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 5.6), layout="constrained")
    axes = fig.subplots(2, 3).ravel()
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
    axes[0].set_ylabel("samples")
    axes[3].set_ylabel("samples")
    fig.suptitle(title + " (red: 5th, 50th, 95th percentiles)", fontsize=10)
    return fig


def write_sweep(
    result: SweepResult,
    out_dir: str | os.PathLike,
    distribution: Distribution | None = None,
    *,
    plots: bool = True,
) -> Path:
    """Write ``samples.csv``, ``sweep.json``, ``sweep.md`` (and ``sweep.png``), atomically.

    Parameters
    ----------
    result : SweepResult
        The sweep.
    out_dir : str or PathLike
        Directory (created if needed).
    distribution : Distribution, optional
        Described in ``sweep.md``; default the one in ``result.config``.
    plots : bool
        Write the histograms.

    Returns
    -------
    Path
        The directory.
    """
    out = ensure_directory(out_dir)
    distribution = distribution or Distribution(**result.config["distribution"])
    scenario_name = _scenario_name(result.config["scenario"])
    write_csv(out / "samples.csv", result.rows, _columns())
    write_json(
        out / "sweep.json",
        {
            "scenario": scenario_name,
            "seed": result.config["seed"],
            "samples": len(result.rows),
            "distribution": {
                **result.config["distribution"],
                "added_mass_perturbed": distribution.perturbs_added_mass,
                "description": [line[2:] for line in distribution.describe()],
            },
            "percentile_method": "linear (numpy default), runs that did not diverge",
            "units": METRIC_UNITS,
            **result.summary,
        },
    )
    summary = result.summary
    lines = [
        f"# Monte Carlo sweep of {scenario_name}",
        "",
        f"{summary['samples']} samples, seed {result.config['seed']}; diverged: "
        f"{summary['diverged']} ({100 * summary['diverged_fraction']:.1f} %).",
        "",
        "Distribution:",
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
            + " | ".join(_short(v) for v in cells)
            + " |"
        )
    with atomic_write(out / "sweep.md") as handle:
        handle.write("\n".join(lines) + "\n")
    if plots:
        from uwsnake.plots.figures import save_figure

        save_figure(
            _histograms(result, f"{scenario_name}: {len(result.rows)} samples"), out / "sweep.png"
        )
    return out


def _scenario_name(toml_text: str) -> str:
    import tomllib

    return str(tomllib.loads(toml_text).get("name", "scenario"))


# -- command line -------------------------------------------------------------------------


def _cmd_sweep(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    if args.set:
        scenario = scenario.with_overrides(list(args.set))
    if args.samples < 1:
        raise ValueError(f"--samples {args.samples} must be >= 1")
    out = Path(args.out) if args.out else Path("results") / f"sweep-{scenario['name']}"
    distribution = Distribution(
        drag_sigma=args.drag_sigma,
        added_mass_sigma=args.added_mass_sigma,
        current_speed=args.current_speed,
    )
    from tqdm import tqdm

    bars = []  # made at the first sample: its monitor thread would keep workers from forking

    def progress(row: dict, done: int, total: int) -> None:
        if not bars:
            bars.append(tqdm(total=total, unit="sample", disable=None, leave=False))
        bars[0].n = done
        bars[0].refresh()

    def close() -> None:
        for bar in bars:
            bar.close()

    try:
        result = run_sweep(
            scenario,
            args.samples,
            seed=args.seed,
            distribution=distribution,
            out_dir=out,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=True if args.resume else None,
            fresh=args.fresh,
            plots=not args.no_plots,
            on_sample=progress,
            connect_timeout=args.connect_timeout,
        )
    except SweepInterrupted as error:
        close()
        print(f"error: {error}", file=sys.stderr)
        return 130 if isinstance(error.__cause__, KeyboardInterrupt) else 1
    close()
    summary = result.summary
    print(
        f"sweep of {scenario['name']!r}: {summary['samples']} samples "
        f"({result.resumed} from the journal), diverged {summary['diverged_fraction']:.1%}"
    )
    for name, stats in summary["metrics"].items():
        print(
            f"  {name:24s} p5 {_short(stats['p5']):>10s}  p50 {_short(stats['p50']):>10s}  "
            f"p95 {_short(stats['p95']):>10s} [{METRIC_UNITS[name]}]"
        )
    print(f"results written to {out.resolve()}")
    return 0


def add_cli(subparsers) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand to ``subparsers`` (of :func:`uwsnake.cli.build_parser`)."""
    sweep = subparsers.add_parser(
        "sweep",
        help="Monte Carlo robustness sweep of a scenario",
        description="Run N perturbed copies of a scenario (plant drag and added mass "
        "log-normal, sigma 0.1; run seed drawn per sample) and report the metrics' spread.",
    )
    sweep.add_argument("scenario", help="built-in scenario name or path to a .toml file")
    sweep.add_argument("--samples", type=int, required=True, help="number of samples N")
    sweep.add_argument("--seed", type=int, default=0, help="the sweep's seed (default 0)")
    sweep.add_argument("--out", help="results directory (default results/sweep-<name>)")
    sweep.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    sweep.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, tcp://host:port")
    sweep.add_argument(
        "--connect-timeout",
        type=float,
        default=DEFAULT_CONNECT_TIMEOUT,
        metavar="SECONDS",
        help=f"wait this long for the scheduler (default {DEFAULT_CONNECT_TIMEOUT:g})",
    )
    sweep.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key")
    sweep.add_argument(
        "--resume", action="store_true", help="complete the sweep journalled in --out"
    )
    sweep.add_argument("--fresh", action="store_true", help="discard a journal in --out")
    sweep.add_argument("--no-plots", action="store_true", help="skip sweep.png")
    sweep.add_argument("--drag-sigma", type=float, default=0.1, help="log-sd of the drag factor")
    sweep.add_argument(
        "--added-mass-sigma", type=float, default=0.1, help="log-sd of the added-mass factor"
    )
    sweep.add_argument(
        "--current-speed", type=float, default=0.0, help="largest random current [m/s]"
    )
    sweep.set_defaults(func=_cmd_sweep)
    return sweep
