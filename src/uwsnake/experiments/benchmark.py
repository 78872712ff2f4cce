"""The joint-controller benchmark: every controller on every tracking case.

The cases (:data:`CASES`) are the paper's Sec. 4.1 Cases 1-3 and harder variants of Case 3
(unmodelled dynamics only) whose plant departs from the design model in one way each:

========================  ================================================================
``paper-case1..3``        the built-in scenarios ``paper-case1``, ``paper-case2``,
                          ``paper-case3``
``drag+30%``              plant drag 30 % above the design values (``plant.drag_scale =
                          1.3``)
``drag-oscillating``      plant normal drag ``c_n (1 + 0.2 sin 2 pi 0.1 t)``
                          (``plant.normal_drag_oscillation = 0.2``)
``current``               ocean current 0.1 m/s across the initial heading
                          (``robot.current = [0, 0.1]``; the design model, simplified,
                          ignores it)
``rate-noise``            joint-rate sensor noise, std :data:`RATE_NOISE` = 0.05 rad/s per
                          sample (``sensor.joint_rate_noise``; white, fresh each T)
``torque-limit``          actuators saturate at :data:`TORQUE_LIMIT` = 0.25 N m
                          (``simulation.torque_limit``): 3/4 of the PD's peak torque on
                          Case 3 after the transient (0.33 N m)
``weak-joint4``           joint 4 (from the tail) delivers half the commanded torque
                          (``plant.actuator_efficiency``)
``rate-limit``            actuator torque rate limited to :data:`RATE_LIMIT` = 0.8 N m/s
                          (``simulation.torque_rate_limit``): 3/4 of the PD's peak torque
                          rate on Case 3 after the transient (1.06 N m/s)
``delay-10ms``            actuator transport delay :data:`ACTUATOR_DELAY` = 10 ms, one
                          sample period (``simulation.actuator_delay``)
========================  ================================================================

Each (controller, case) run is independent and goes through
:func:`uwsnake.experiments.parallel.run_parallel`, locally or on a Dask cluster. The metrics
are those of :func:`uwsnake.experiments.sweep.evaluate`
(:data:`uwsnake.experiments.sweep.METRICS`); a diverged run is marked and its metrics are NaN.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from uwsnake.deprecation import keyword_only_after
from uwsnake.experiments.assembly import robot_params
from uwsnake.experiments.parallel import DEFAULT_CONNECT_TIMEOUT, run_parallel
from uwsnake.experiments.registry import CONTROLLERS, JOINT_CONTROLLERS
from uwsnake.experiments.scenario import Scenario, load_scenario
from uwsnake.experiments.schema import ScenarioError
from uwsnake.experiments.sweep.evaluation import METRIC_UNITS, METRICS, evaluate
from uwsnake.experiments.sweep.writers import format_number, write_csv
from uwsnake.io import atomic_write, ensure_directory
from uwsnake.validation import check_real

__all__ = [
    "ACTUATOR_DELAY",
    "CASES",
    "RATE_LIMIT",
    "RATE_NOISE",
    "TORQUE_LIMIT",
    "WEAK_JOINT",
    "Case",
    "benchmark_scenario",
    "controller_label",
    "run_benchmark",
    "write_benchmark",
]

#: Actuator saturation of the ``torque-limit`` case [N m].
TORQUE_LIMIT = 0.25
#: Standard deviation of the joint-rate readings in the ``rate-noise`` case [rad/s].
RATE_NOISE = 0.05
#: The joint (1-based, from the tail) at half efficiency in the ``weak-joint4`` case.
WEAK_JOINT = 4
#: Largest actuator torque rate of the ``rate-limit`` case [N m/s].
RATE_LIMIT = 0.8
#: Actuator transport delay of the ``delay-10ms`` case [s].
ACTUATOR_DELAY = 0.01


@dataclass(frozen=True)
class Case:
    """One tracking case of the benchmark.

    Attributes
    ----------
    name : str
        Row label.
    base : str
        The built-in scenario it starts from.
    description : str
        One line for the report.
    overrides : dict or callable
        Scenario overrides, or ``overrides(scenario) -> dict`` of the base scenario (for
        values that depend on the robot, such as one entry per joint).
    """

    name: str
    base: str
    description: str
    overrides: dict | Callable = field(default_factory=dict)

    def resolve(self, scenario: Scenario) -> dict:
        """Return the overrides for ``scenario`` (the base with the user's overrides).

        Parameters
        ----------
        scenario : Scenario
            The base scenario, the user's overrides applied.

        Returns
        -------
        dict
            ``key -> value`` overrides of the case.
        """
        return self.overrides(scenario) if callable(self.overrides) else dict(self.overrides)


def _weak_joint(scenario: Scenario) -> dict:
    n_joints = robot_params(scenario).n_links - 1
    if n_joints < WEAK_JOINT:
        raise ScenarioError(f"weak-joint{WEAK_JOINT}: the robot has only {n_joints} joints")
    efficiency = [1.0] * n_joints
    efficiency[WEAK_JOINT - 1] = 0.5
    return {"plant.actuator_efficiency": efficiency}


#: The benchmark's cases by name, in report order.
CASES: dict[str, Case] = {
    case.name: case
    for case in (
        Case("paper-case1", "paper-case1", "paper Case 1: white noise and unmodelled dynamics"),
        Case("paper-case2", "paper-case2", "paper Case 2: constant + sinusoid, unmodelled"),
        Case("paper-case3", "paper-case3", "paper Case 3: unmodelled dynamics only"),
        Case(
            "drag+30%",
            "paper-case3",
            "Case 3, plant drag 1.3x the design values",
            {"plant.drag_scale": 1.3},
        ),
        Case(
            "drag-oscillating",
            "paper-case3",
            "Case 3, c_n oscillating +-20 % at 0.1 Hz",
            {"plant.normal_drag_oscillation": 0.2},
        ),
        Case(
            "current",
            "paper-case3",
            "Case 3, ocean current 0.1 m/s along y",
            {"robot.current": [0.0, 0.1]},
        ),
        Case(
            "rate-noise",
            "paper-case3",
            f"Case 3, joint-rate noise std {RATE_NOISE} rad/s",
            {"sensor.joint_rate_noise": RATE_NOISE},
        ),
        Case(
            "torque-limit",
            "paper-case3",
            f"Case 3, torque saturation at {TORQUE_LIMIT} N m",
            {"simulation.torque_limit": TORQUE_LIMIT},
        ),
        Case(
            f"weak-joint{WEAK_JOINT}",
            "paper-case3",
            f"Case 3, joint {WEAK_JOINT} at half efficiency",
            _weak_joint,
        ),
        Case(
            "rate-limit",
            "paper-case3",
            f"Case 3, torque rate limited to {RATE_LIMIT} N m/s",
            {"simulation.torque_rate_limit": RATE_LIMIT},
        ),
        Case(
            "delay-10ms",
            "paper-case3",
            f"Case 3, actuator delay {ACTUATOR_DELAY * 1000:g} ms",
            {"simulation.actuator_delay": ACTUATOR_DELAY},
        ),
    )
}


@keyword_only_after
def benchmark_scenario(
    case: Case | str,
    controller: str,
    *,
    duration: float = 20.0,
    overrides: Sequence[str] | dict | None = None,
) -> Scenario:
    """Return the scenario of ``controller`` on ``case``.

    Parameters
    ----------
    case : Case or str
        A case or the name of one in :data:`CASES`.
    controller : str
        A name in :data:`uwsnake.experiments.CONTROLLERS`.
    duration : float
        Simulated time [s].
    overrides : list of str or dict, optional
        ``key=value`` overrides applied to every case (after the case's own, so they win).

    Returns
    -------
    Scenario
        The base scenario with the case's overrides, then ``overrides``; ``controller``,
        ``duration`` and ``name`` (``benchmark-CASE-CONTROLLER``) set.
    """
    if not isinstance(case, Case):
        if case not in CASES:
            raise ValueError(f"unknown benchmark case {case!r}; valid: {list(CASES)}")
        case = CASES[case]
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; registered: {list(CONTROLLERS)}")
    base = load_scenario(case.base)
    if overrides:
        base = base.with_overrides(overrides)
    scenario = base.with_overrides(case.resolve(base))
    if overrides:
        scenario = scenario.with_overrides(overrides)
    return scenario.with_overrides(
        {
            "controller": controller,
            "duration": float(duration),
            "name": f"benchmark-{case.name}-{controller}",
        }
    )


def controller_label(scenario: Scenario) -> str:
    """The column label of ``scenario``'s controller in the benchmark tables and chart.

    The controller's name; for ``l1`` with its reference choice (``l1.reference``), since the
    two answer different questions: ``"l1 (r = gait, paper)"`` tracks the gait through the
    lagging ideal response y_id, ``"l1 (r = inverse)"`` the gait itself
    (:mod:`uwsnake.analysis.descriptions`).

    Parameters
    ----------
    scenario : Scenario
        A benchmark scenario (:func:`benchmark_scenario`).

    Returns
    -------
    str
        The label, e.g. ``"pd"`` or ``"l1 (r = inverse)"``.
    """
    if scenario.controller == "l1":
        reference = scenario.l1.reference
        return f"l1 (r = {reference}{', paper' if reference == 'gait' else ''})"
    return scenario.controller


def _task(task: tuple[str, str, Scenario]) -> dict:
    case, controller, scenario = task
    try:
        metrics = evaluate(scenario)
    except Exception as error:
        raise RuntimeError(f"benchmark {controller!r} on {case!r}: {error}") from error
    return {"case": case, "controller": controller, "label": controller_label(scenario), **metrics}


def run_benchmark(
    controllers: Sequence[str] | None = None,
    cases: Sequence[str] | None = None,
    *,
    duration: float = 20.0,
    overrides: Sequence[str] | dict | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[dict], None] | None = None,
    connect_timeout: float = DEFAULT_CONNECT_TIMEOUT,
) -> list[dict]:
    """Run every controller on every case.

    Parameters
    ----------
    controllers : sequence of str, optional
        Default: every registered joint controller
        (:data:`uwsnake.experiments.registry.JOINT_CONTROLLERS`).
    cases : sequence of str, optional
        Names in :data:`CASES`; default all.
    duration : float
        Simulated time of each run [s].
    overrides : list of str or dict, optional
        Applied to every run (see :func:`benchmark_scenario`).
    workers : int, optional
        Local worker processes (default: all cores).
    scheduler : str, optional
        Dask distributed scheduler address.
    progress : callable, optional
        ``progress(row)`` as each run finishes.
    connect_timeout : float
        Seconds to wait for the scheduler.

    Returns
    -------
    list of dict
        One row per (case, controller), cases outer, in the order asked: ``case``,
        ``controller``, ``label`` (:func:`controller_label`), ``diverged``, ``diverged_at``,
        ``simulated`` and :data:`uwsnake.experiments.sweep.METRICS`.
    """
    controllers = list(JOINT_CONTROLLERS) if controllers is None else list(controllers)
    cases = list(CASES) if cases is None else list(cases)
    for label, chosen in (("controllers", controllers), ("cases", cases)):
        if not chosen:
            raise ValueError(f"{label} is empty")
        if len(set(chosen)) != len(chosen):
            raise ValueError(f"{label} has duplicates: {chosen}")
    check_real("duration", duration, positive=True, unit="s")
    tasks = [
        (
            case,
            controller,
            benchmark_scenario(case, controller, duration=duration, overrides=overrides),
        )
        for case in cases
        for controller in controllers
    ]
    return run_parallel(
        _task,
        tasks,
        workers=workers,
        scheduler=scheduler,
        on_result=None if progress is None else (lambda _position, row: progress(row)),
        connect_timeout=connect_timeout,
    )


def _label(row: dict) -> str:
    """A row's column label (rows of an older run have none: the controller's name)."""
    return row.get("label") or row["controller"]


def _figure(rows: list[dict], cases: list[str], controllers: list[str]):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(max(7.2, 0.9 * len(cases) + 2.5), 4.4), layout="constrained")
    ax = fig.subplots()
    width = 0.8 / len(controllers)
    table = {(row["case"], _label(row)): row for row in rows}
    finite = [
        row["rms_tracking_error"]
        for row in rows
        if not row["diverged"] and np.isfinite(row["rms_tracking_error"])
    ]
    top = max(finite) * 3 if finite else 1.0
    for j, controller in enumerate(controllers):
        x = np.arange(len(cases)) + (j - (len(controllers) - 1) / 2) * width
        values = np.array([table[case, controller]["rms_tracking_error"] for case in cases])
        diverged = np.array([table[case, controller]["diverged"] for case in cases])
        ax.bar(x[~diverged], values[~diverged], width, label=controller, color=f"C{j}")
        if diverged.any():
            ax.plot(x[diverged], np.full(diverged.sum(), top), "x", color=f"C{j}", ms=8)
    ax.set_yscale("log")
    ax.set_xticks(np.arange(len(cases)), cases, rotation=30, ha="right", fontsize=9)
    ax.set_ylabel("RMS joint tracking error [rad]")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.legend(title="controller (x: diverged)", fontsize=8)
    ax.set_title("Joint-controller benchmark", fontsize=10)
    return fig


def write_benchmark(
    rows: list[dict],
    out_dir: str | os.PathLike,
    *,
    duration: float | None = None,
    plots: bool = True,
) -> Path:
    """Write ``benchmark.csv``, ``benchmark.md`` and ``benchmark.png``, atomically.

    Parameters
    ----------
    rows : list of dict
        From :func:`run_benchmark`.
    out_dir : str or PathLike
        Directory (created if needed).
    duration : float, optional
        Stated in the report.
    plots : bool
        Write the bar chart.

    Returns
    -------
    Path
        The directory.
    """
    out = ensure_directory(out_dir)
    cases = list(dict.fromkeys(row["case"] for row in rows))
    controllers = list(dict.fromkeys(_label(row) for row in rows))  # columns, by label
    columns = ["case", "controller", "diverged", "diverged_at", "simulated", *METRICS]
    write_csv(out / "benchmark.csv", rows, columns=columns)
    table = {(row["case"], _label(row)): row for row in rows}

    def rms(case: str, controller: str) -> str:
        row = table.get((case, controller))
        if row is None:
            return ""
        if row["diverged"]:
            return f"diverged at {row['diverged_at']:.3g} s"
        return format_number(row["rms_tracking_error"])

    lines = ["# Joint-controller benchmark", ""]
    if duration is not None:
        lines += [f"Each run: {duration:g} s simulated; metrics after the transient.", ""]
    lines += ["Cases:", ""]
    lines += [
        f"- `{name}`: {CASES[name].description}" if name in CASES else f"- `{name}`"
        for name in cases
    ]
    lines += [
        "",
        "## RMS joint tracking error [rad]",
        "",
        "| case | " + " | ".join(controllers) + " |",
        "|---|" + "---|" * len(controllers),
    ]
    lines += [
        f"| {case} | " + " | ".join(rms(case, c) for c in controllers) + " |" for case in cases
    ]
    long_columns = ["case", "controller", "diverged", *METRICS]
    lines += [
        "",
        "## All metrics",
        "",
        "Units: " + ", ".join(f"{name} [{METRIC_UNITS[name]}]" for name in METRICS) + ".",
        "",
        "| " + " | ".join(long_columns) + " |",
        "|" + "---|" * len(long_columns),
    ]
    lines += [
        "| "
        + " | ".join(
            format_number(_label(row) if c == "controller" else row[c]) for c in long_columns
        )
        + " |"
        for row in rows
    ]
    with atomic_write(out / "benchmark.md") as handle:
        handle.write("\n".join(lines) + "\n")
    if plots:
        from uwsnake.plots.figures import save_figure

        save_figure(_figure(rows, cases, controllers), out / "benchmark.png")
    return out
