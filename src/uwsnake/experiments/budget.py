"""The memory and wall time a run will take, estimated from its scenario before it starts.

:func:`estimate_run` reads only the sizes of a scenario, so it is cheap even when building the
run would not be (the design alone takes O(n^2) memory). :func:`check_budget` refuses a run
beyond a budget with a :class:`ScenarioError` naming the keys to change; the command line calls
it before every run (``uwsnake run``, each sample of ``uwsnake sweep``, each run of ``uwsnake
benchmark``), the limits from ``--max-memory`` / ``--max-time`` or :data:`MEMORY_ENV` /
:data:`TIME_ENV`. The cost model and the measurements behind it: docs/cli.md (Budget). The
machine probes and the units of memory and time as text are in
:mod:`uwsnake.experiments.resources` (importable from here as well).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

# moved to resources; importable here as before (MEMORY_FRACTION was never in __all__)
from uwsnake.experiments.resources import MEMORY_FRACTION as MEMORY_FRACTION
from uwsnake.experiments.resources import (
    default_memory_budget,
    format_bytes,
    format_seconds,
    free_bytes,
    parse_memory,
    parse_seconds,
    peak_resident_bytes,
)
from uwsnake.experiments.settings import ScenarioError

if TYPE_CHECKING:  # the scenario layer is not imported at run time (a light CLI start)
    from uwsnake.experiments.scenario import Scenario

__all__ = [
    "DEFAULT_MAX_TIME",
    "MEMORY_ENV",
    "STREAM_BYTES",
    "TIME_ENV",
    "RunEstimate",
    "check_budget",
    "check_samples",
    "default_memory_budget",
    "estimate_run",
    "fitting_batch",
    "format_bytes",
    "format_seconds",
    "free_bytes",
    "parse_memory",
    "parse_seconds",
    "peak_resident_bytes",
    "resolve_limits",
    "rk4_step_seconds",
]

#: Default wall-time budget of one run [s].
DEFAULT_MAX_TIME = 3600.0
#: Environment variable holding the memory budget (e.g. ``8G``; ``none``: no limit).
MEMORY_ENV = "UWSNAKE_MAX_MEMORY"
#: Environment variable holding the wall-time budget of one run (seconds, or ``none``).
TIME_ENV = "UWSNAKE_MAX_TIME"

_RK4_SECONDS = (0.3e-6, 0.105e-6)  # a + b n (docs/cli.md)
_CONTROL_SECONDS = (50e-6, 0.1e-6)  # a + b n^2 per sample
_ADAPTIVE_STEPS = 2.0  # RK4 steps' worth of work per sample
_SOLVE_IVP_SECONDS, _SOLVE_IVP_STEPS = 1.5e-3, 60.0
_DESIGN_SECONDS = 0.16e-3  # times n^2
_FLOATS_PER_ROW = 82.0  # times n
_MODEL_FLOATS = 450.0  # times n^2
_DISK_FLOATS_PER_ROW = 16.0  # times n, a run recorded on disk (docs/cli.md)
_SAMPLE_BYTES = 4096.0  # a sweep's sample in memory: its row of metrics and parameters
#: ``uwsnake run`` records a run on disk when its rows would take more memory than this [B].
STREAM_BYTES = float(2**30)


@dataclass(frozen=True)
class RunEstimate:
    """What a run will take.

    Attributes
    ----------
    rows : float
        Recorded samples, ``duration / sample_time + 1`` (``inf`` when that overflows).
    n_links : int
        Links of the robot.
    row_bytes, disk_row_bytes : float
        Memory per recorded sample, and disk space per sample of a run recorded on disk [B].
    model_bytes : float
        Memory of the model and the controller design [B].
    step_seconds, design_seconds : float
        Wall time of one sample period, and of building the run [s].
    streamed : bool
        The run is recorded on disk (:class:`uwsnake.sim.recorder.DiskStore`).
    resident_rows : float
        Rows held in memory at once (``inf``: all of them).
    """

    rows: float
    n_links: int
    row_bytes: float
    model_bytes: float
    step_seconds: float
    design_seconds: float
    streamed: bool = False
    resident_rows: float = math.inf
    disk_row_bytes: float = 0.0

    @property
    def memory_bytes(self) -> float:
        """Memory of the run [B]: model and design plus the rows held at once."""
        return self.model_bytes + min(self.rows, self.resident_rows) * self.row_bytes

    @property
    def disk_bytes(self) -> float:
        """Disk space of a run recorded on disk [B] (0 for a run in memory)."""
        return self.rows * self.disk_row_bytes if self.streamed else 0.0

    @property
    def seconds(self) -> float:
        """Wall time of the run [s]: design plus every sample period."""
        return self.design_seconds + self.rows * self.step_seconds


def estimate_run(scenario: Scenario, *, stream: bool | None = False) -> RunEstimate:
    """Estimate the memory and wall time of ``scenario`` from its sizes (docs/cli.md).

    Parameters
    ----------
    scenario : Scenario
        The run, overrides applied (only its sizes are read).
    stream : bool or None, optional
        On disk (True), in memory (False, default), or on disk past :data:`STREAM_BYTES` (None).

    Returns
    -------
    RunEstimate
        Its rows, memory [B] and wall time [s].
    """
    from uwsnake.experiments.assembly import robot_params  # loaded with the scenario, not the CLI
    from uwsnake.sim.result import WINDOW_ROWS
    from uwsnake.sim.streaming import POST_WARMUP_ROWS

    n = robot_params(scenario).n_links
    rows = scenario.duration / scenario.sample_time + 1.0  # inf when it overflows
    rk4 = rk4_step_seconds(n)
    integrator = scenario.simulation.integrator
    if integrator == "solve_ivp":
        plant = _SOLVE_IVP_SECONDS + _SOLVE_IVP_STEPS * rk4
    elif integrator == "rk4":
        plant = scenario.simulation.substeps * rk4
    else:
        plant = _ADAPTIVE_STEPS * rk4
    step = plant + _CONTROL_SECONDS[0] + _CONTROL_SECONDS[1] * n**2
    row_bytes = 8.0 * _FLOATS_PER_ROW * n
    if stream is None:
        stream = rows * row_bytes > STREAM_BYTES
    return RunEstimate(
        rows=rows,
        n_links=n,
        row_bytes=row_bytes,
        model_bytes=8.0 * _MODEL_FLOATS * n**2,
        step_seconds=step,
        design_seconds=_DESIGN_SECONDS * n**2,
        streamed=stream,
        resident_rows=float(WINDOW_ROWS + POST_WARMUP_ROWS) if stream else math.inf,
        disk_row_bytes=8.0 * _DISK_FLOATS_PER_ROW * n,
    )


def rk4_step_seconds(n_links: int) -> float:
    """Modelled wall time of one RK4 step of the compiled model, ``a + b n`` (docs/cli.md).

    Parameters
    ----------
    n_links : int
        Links of the robot, ``n``.

    Returns
    -------
    float
        The wall time [s] of one step (four right-hand sides), as measured on the reference
        machine (``benchmarks/bench_simulation.py`` reports it beside the measurement).
    """
    a, b = _RK4_SECONDS
    return a + b * n_links


def check_budget(
    scenario: Scenario,
    *,
    memory_bytes: float | None = None,
    seconds: float | None = None,
    copies: int = 1,
    stream: bool | None = False,
    out_dir: str | os.PathLike | None = None,
) -> RunEstimate:
    """Raise :class:`ScenarioError` if ``scenario`` would exceed the memory, disk or time budget.

    Parameters
    ----------
    scenario : Scenario
        The run, overrides applied.
    memory_bytes : float, optional
        Memory budget [B]; default
        :func:`~uwsnake.experiments.resources.default_memory_budget`; ``math.inf``: none.
    seconds : float, optional
        Wall-time budget of the run [s]; default :data:`DEFAULT_MAX_TIME`; ``math.inf``: none.
    copies : int
        Runs held in memory at once (a sweep's workers times its batch size).
    stream : bool or None
        On disk (True), in memory (False), or by size (None), as in :func:`estimate_run`.
    out_dir : str or PathLike, optional
        Where a run recorded on disk is written: its file system must have room for it.

    Returns
    -------
    RunEstimate
        The estimate of one run.

    Raises
    ------
    ScenarioError
        Naming the estimate, the budget and the scenario keys that set it
        (``duration``, ``sample_time``, ``robot.n_links``, ``simulation.substeps``).
    """
    memory_bytes = default_memory_budget() if memory_bytes is None else memory_bytes
    seconds = DEFAULT_MAX_TIME if seconds is None else seconds
    estimate = estimate_run(scenario, stream=stream)
    n, rows = estimate.n_links, estimate.rows
    samples = (
        f"duration={scenario.duration:g} s / sample_time={scenario.sample_time:g} s gives "
        f"{rows:.3g} samples"
    )
    memory = copies * estimate.memory_bytes
    if not memory <= memory_bytes:
        held = f" for the {copies} runs held at once" if copies > 1 else ""
        if copies * estimate.model_bytes > memory / 2:
            cause = f"robot.n_links={n} needs {format_bytes(estimate.model_bytes)} for the model"
            advice = "lower robot.n_links"
        else:
            each = format_bytes(estimate.row_bytes)
            cause = f"{samples}, {each} each at robot.n_links={n}"
            advice = "shorten duration or raise sample_time"
        raise ScenarioError(
            f"the run needs about {format_bytes(memory)} of memory{held} ({cause}), more than "
            f"the budget of {format_bytes(memory_bytes)} (--max-memory or {MEMORY_ENV}); "
            f"{advice}"
        )
    if estimate.streamed and out_dir is not None:
        _check_disk(estimate, out_dir, samples)
    if not estimate.seconds <= seconds:
        if estimate.design_seconds > estimate.seconds / 2:
            cause = f"robot.n_links={n}: the controller design alone takes that long"
        else:
            per = format_seconds(estimate.step_seconds)
            integrator = scenario.simulation.integrator
            if integrator == "rk4":
                integrator += f", simulation.substeps={scenario.simulation.substeps}"
            cause = (
                f"{samples}, {per} each at robot.n_links={n} (simulation.integrator={integrator})"
            )
        raise ScenarioError(
            f"the run would take about {format_seconds(estimate.seconds)} ({cause}), more "
            f"than the budget of {format_seconds(seconds)} (--max-time or {TIME_ENV}); "
            "shorten duration, raise sample_time or lower robot.n_links"
        )
    return estimate


def fitting_batch(
    estimate: RunEstimate, most: int, *, workers: int = 1, memory_bytes: float | None = None
) -> int:
    """The runs each of ``workers`` can hold at once within the memory budget: 1 to ``most``.

    Parameters
    ----------
    estimate : RunEstimate
        One run's estimate.
    most : int
        The batch size asked for.
    workers : int, optional
        Workers holding a batch each; default 1.
    memory_bytes : float, optional
        As in :func:`check_budget`.

    Returns
    -------
    int
        The batch a worker holds (a budget :func:`check_budget` passed fits 1 per worker).
    """
    memory_bytes = default_memory_budget() if memory_bytes is None else memory_bytes
    if not math.isfinite(memory_bytes):
        return most
    return int(max(1, min(most, memory_bytes // (workers * estimate.memory_bytes))))


def check_samples(
    samples: int,
    estimate: RunEstimate,
    *,
    workers: int = 1,
    memory_bytes: float | None = None,
    seconds: float | None = None,
) -> None:
    """Refuse a sweep of ``samples`` runs of ``estimate`` before its samples are drawn.

    Parameters
    ----------
    samples : int
        The sweep's runs, each a row of about 4 KiB in memory.
    estimate : RunEstimate
        One run's estimate (:func:`check_budget`).
    workers : int, optional
        Workers running them; default 1.
    memory_bytes, seconds : float, optional
        As in :func:`check_budget`, the time for the whole sweep.

    Raises
    ------
    ScenarioError
        Naming ``--samples``, the estimate and the budget.
    """
    memory_bytes = default_memory_budget() if memory_bytes is None else memory_bytes
    seconds = DEFAULT_MAX_TIME if seconds is None else seconds
    memory = samples * _SAMPLE_BYTES
    if not memory <= memory_bytes:
        raise ScenarioError(
            f"--samples {samples} needs about {format_bytes(memory)} of memory for the sweep's "
            f"table ({format_bytes(_SAMPLE_BYTES)} a sample), more than the budget of "
            f"{format_bytes(memory_bytes)} (--max-memory or {MEMORY_ENV}); lower --samples"
        )
    total = samples * estimate.seconds / max(1, workers)
    if not total <= seconds:
        raise ScenarioError(
            f"--samples {samples} would take about {format_seconds(total)} "
            f"({format_seconds(estimate.seconds)} a run on {workers} worker(s)), more than the "
            f"budget of {format_seconds(seconds)} (--max-time or {TIME_ENV}); lower --samples "
            "or raise --max-time"
        )


def _check_disk(estimate: RunEstimate, out_dir: str | os.PathLike, samples: str) -> None:
    free, where = free_bytes(out_dir)
    if not estimate.disk_bytes <= free:
        each = format_bytes(estimate.disk_row_bytes)
        in_memory = format_bytes(estimate.rows * estimate.row_bytes)
        raise ScenarioError(
            f"the run writes about {format_bytes(estimate.disk_bytes)} to disk ({samples}, "
            f"{each} each at robot.n_links={estimate.n_links}; recorded on disk because in "
            f"memory it would need {in_memory}), more than the {format_bytes(free)} free under "
            f"{str(where)!r}; shorten duration, raise sample_time or write the run elsewhere "
            "(--out)"
        )


def resolve_limits(max_memory: str | None = None, max_time: str | None = None) -> dict:
    """The budgets: the arguments, else :data:`MEMORY_ENV` / :data:`TIME_ENV`, else defaults.

    Parameters
    ----------
    max_memory, max_time : str, optional
        ``--max-memory`` and ``--max-time`` as given (None: not given).

    Returns
    -------
    dict
        ``memory_bytes`` and ``seconds``, the keywords of :func:`check_budget`.
    """
    if max_memory is None and os.environ.get(MEMORY_ENV):
        max_memory, memory_name = os.environ[MEMORY_ENV], MEMORY_ENV
    else:
        memory_name = "--max-memory"
    if max_time is None and os.environ.get(TIME_ENV):
        max_time, time_name = os.environ[TIME_ENV], TIME_ENV
    else:
        time_name = "--max-time"
    return {
        "memory_bytes": None if max_memory is None else parse_memory(max_memory, name=memory_name),
        "seconds": None if max_time is None else parse_seconds(max_time, name=time_name),
    }
