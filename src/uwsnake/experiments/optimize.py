"""Optimising scenario keys: ``uwsnake optimize SCENARIO --vary KEY=uniform(lo,hi) --minimize M``.

scipy's differential evolution (Storn and Price 1997, *J. Global Optim.* 11, 341-359;
:func:`scipy.optimize.differential_evolution`) searches the unit cube of the varied keys, each
coordinate mapped to its key's value as a sweep maps it (``uniform``: linearly,
``loguniform``: on a log scale; :meth:`~uwsnake.experiments.sweep.design.Factor.transform`).
Each generation's population is one call of the batch engine
(:func:`uwsnake.experiments.sweep.run.evaluate_points`: local workers or a Dask cluster), the
runs all with the scenario's own seed, so the objective is deterministic. Constraints
``METRIC>=VALUE`` / ``METRIC<=VALUE`` go to the evolution as nonlinear constraints (a trial
that violates one loses to any that does not, Lampinen 2002); a run that diverges violates
them all and has an infinite objective.

Every evaluation is journalled (``optimize.jsonl``); the evolution is seeded, so running the
same command again replays it, taking the journalled runs instead of running them again, and
continues where it stopped.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from uwsnake.experiments.parallel import DEFAULT_CONNECT_TIMEOUT
from uwsnake.experiments.scenario import Scenario
from uwsnake.experiments.sweep.design import Factor
from uwsnake.experiments.sweep.evaluation import METRICS
from uwsnake.experiments.sweep.run import evaluate_points
from uwsnake.io import ensure_directory
from uwsnake.io.journal import Journal, JournalMismatch
from uwsnake.validation import check_integer

__all__ = [
    "BOUNDED",
    "Constraint",
    "OptimizationResult",
    "optimize_scenario",
    "parse_constraint",
]

#: The distributions that bound a key for the optimiser.
BOUNDED = ("uniform", "loguniform")
#: The journal of evaluations in an optimisation's output directory.
JOURNAL = "optimize.jsonl"
_CONSTRAINT = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(>=|<=)\s*(\S+)\s*$")


@dataclass(frozen=True)
class Constraint:
    """``metric >= value`` or ``metric <= value`` on a run's metrics.

    Parameters
    ----------
    metric : str
        One of :data:`~uwsnake.experiments.sweep.evaluation.METRICS`.
    relation : str
        ``">="`` or ``"<="``.
    value : float
        The bound (in the metric's unit).
    """

    metric: str
    relation: str
    value: float

    def text(self) -> str:
        """The constraint as ``--constraint`` spells it.

        Returns
        -------
        str
            E.g. ``"rms_tracking_error<=0.05"``.
        """
        return f"{self.metric}{self.relation}{self.value:g}"

    def holds(self, metrics: dict) -> bool:
        """Whether ``metrics`` (a run's) satisfy it (a NaN never does).

        Parameters
        ----------
        metrics : dict
            A run's row: metric values by name.

        Returns
        -------
        bool
            True if the metric meets the bound.
        """
        got = metrics[self.metric]
        return bool(got >= self.value if self.relation == ">=" else got <= self.value)


def parse_constraint(text: str) -> Constraint:
    """Parse ``METRIC>=VALUE`` or ``METRIC<=VALUE`` (``--constraint``).

    Parameters
    ----------
    text : str
        The constraint.

    Returns
    -------
    Constraint
        The metric, the relation and the bound.

    Raises
    ------
    ValueError
        Naming the text, the metrics or the relations that are valid.
    """
    match = _CONSTRAINT.match(text)
    if match is None:
        raise ValueError(f"--constraint {text!r} must look like METRIC>=VALUE or METRIC<=VALUE")
    metric, relation, raw = match.groups()
    if metric not in METRICS:
        raise ValueError(f"--constraint {text!r}: unknown metric {metric!r}; valid: {METRICS}")
    try:
        value = float(raw)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise ValueError(f"--constraint {text!r}: {raw!r} is not a finite number")
    return Constraint(metric, relation, value)


@dataclass(frozen=True)
class OptimizationResult:
    """A finished optimisation.

    Attributes
    ----------
    best : dict
        The best run's values by key.
    best_metrics : dict
        Its row (metrics, ``diverged``, ...).
    feasible : bool
        Whether it satisfies every constraint.
    history : list of dict
        Per generation: ``generation``, ``evaluations`` (distinct runs so far), ``best``
        (objective), ``feasible`` and the best values by key.
    evaluations : int
        Distinct runs the evolution asked for (journalled ones included).
    resumed : int
        Runs of the journal of an earlier call (some may not have been asked for again).
    message : str
        The optimiser's message.
    """

    best: dict
    best_metrics: dict
    feasible: bool
    history: list = field(default_factory=list)
    evaluations: int = 0
    resumed: int = 0
    message: str = ""


class _Evaluator:
    """Every run of the optimisation: cached by its point, journalled, a population at a time."""

    def __init__(self, scenario: Scenario, factors: tuple, journal: Journal | None, run: Callable):
        self.scenario, self.factors, self.journal, self.run = scenario, factors, journal, run
        self.rows: dict[tuple, dict] = {}
        self.seen: set[tuple] = set()  # the points asked for (journalled or not)
        for row in (journal.records if journal is not None else {}).values():
            self.rows[tuple(row["unit"])] = row
        self.resumed = len(self.rows)

    def values(self, unit: np.ndarray) -> dict:
        return {
            f.key: f.transform(np.array([u]))[0] for f, u in zip(self.factors, unit, strict=True)
        }

    def rows_of(self, population: np.ndarray) -> list[dict]:
        """The rows of the points of ``population`` (shape ``(d, S)``), running the new ones."""
        points = [tuple(float(u) for u in column) for column in np.atleast_2d(population.T)]
        self.seen.update(points)
        missing = list(dict.fromkeys(p for p in points if p not in self.rows))
        if missing:
            rows = self.run(
                self.scenario, [self.values(np.array(p)) for p in missing], len(self.rows)
            )
            for point, row in zip(missing, rows, strict=True):
                row["unit"] = list(point)
                self.rows[point] = row
            if self.journal is not None:
                self.journal.add(*(self.rows[p] for p in missing))
        return [self.rows[p] for p in points]


def _finite(value: float, replacement: float) -> float:
    return value if math.isfinite(value) else replacement


def optimize_scenario(
    scenario: Scenario,
    factors: tuple,
    *,
    minimize: str,
    constraints: tuple = (),
    seed: int = 0,
    population: int = 8,
    generations: int = 20,
    out_dir: str | os.PathLike | None = None,
    fresh: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    connect_timeout: float = DEFAULT_CONNECT_TIMEOUT,
    progress: Callable[[dict], None] | None = None,
) -> OptimizationResult:
    """Minimise a metric of ``scenario`` over the keys of ``factors`` (module docstring).

    Parameters
    ----------
    scenario : Scenario
        The scenario; every other key keeps its value.
    factors : tuple of Factor
        The keys, each ``uniform`` or ``loguniform`` (its bounds).
    minimize : str
        Keyword-only. A metric of :data:`~uwsnake.experiments.sweep.evaluation.METRICS`.
    constraints : tuple of Constraint
        Constraints on the runs' metrics.
    seed : int
        Seed of the evolution (>= 0).
    population : int
        Population per key (scipy's ``popsize``; the population is ``population * d``).
    generations : int
        Most generations (>= 1).
    out_dir : str or PathLike, optional
        Journal the runs here (``optimize.jsonl``); running again resumes.
    fresh : bool
        Discard the journal first.
    workers : int, optional
        Local worker processes (default: all cores), as in
        :func:`uwsnake.experiments.sweep.run_sweep`.
    scheduler : str, optional
        Dask distributed scheduler address; the runs go to its cluster.
    connect_timeout : float
        Seconds to wait for the scheduler; default 10.
    progress : callable, optional
        ``progress(entry)`` with each generation's entry of the history.

    Returns
    -------
    OptimizationResult
        The best point found, its metrics and the history per generation.

    Raises
    ------
    ValueError
        For an unbounded factor, an unknown metric, bad sizes, or a journal of another
        optimisation.
    """
    from scipy.optimize import NonlinearConstraint, differential_evolution

    if minimize not in METRICS:
        raise ValueError(f"--minimize {minimize!r} is not a metric; valid: {METRICS}")
    for factor in factors:
        if not isinstance(factor, Factor) or factor.kind not in BOUNDED:
            shown = factor.spec() if isinstance(factor, Factor) else repr(factor)
            raise ValueError(
                f"--vary {shown}: the optimiser needs bounds: "
                f"{' or '.join(f'{k}(lo,hi)' for k in BOUNDED)}"
            )
    seed = check_integer("seed", seed, minimum=0)
    population = check_integer("population", population, minimum=2)
    generations = check_integer("generations", generations, minimum=1)
    journal = _journal(out_dir, fresh, scenario, factors, minimize, constraints, seed, population)

    def run(base: Scenario, points: list[dict], first: int) -> list[dict]:
        return evaluate_points(
            base,
            points,
            first_index=first,
            workers=workers,
            scheduler=scheduler,
            connect_timeout=connect_timeout,
        )

    evaluator = _Evaluator(scenario, tuple(factors), journal, run)

    def objective(population_: np.ndarray) -> np.ndarray:
        rows = evaluator.rows_of(population_)
        return np.array([_finite(row[minimize], math.inf) for row in rows])

    def bound(constraint: Constraint) -> NonlinearConstraint:
        worst = -math.inf if constraint.relation == ">=" else math.inf

        def values(population_: np.ndarray) -> np.ndarray:
            rows = evaluator.rows_of(population_)
            return np.array([[_finite(row[constraint.metric], worst) for row in rows]])

        if constraint.relation == ">=":
            return NonlinearConstraint(values, constraint.value, math.inf)
        return NonlinearConstraint(values, -math.inf, constraint.value)

    history: list[dict] = []

    def record(intermediate_result) -> None:
        row = evaluator.rows_of(np.asarray(intermediate_result.x)[:, None])[0]
        entry = {
            "generation": len(history) + 1,
            "evaluations": len(evaluator.seen),
            "best": float(row[minimize]),
            "feasible": all(c.holds(row) for c in constraints),
            **evaluator.values(intermediate_result.x),
        }
        history.append(entry)
        if progress is not None:
            progress(entry)

    try:
        found = differential_evolution(
            objective,
            [(0.0, 1.0)] * len(factors),
            popsize=population,
            maxiter=generations,
            rng=np.random.default_rng(np.random.SeedSequence(seed)),
            constraints=[bound(c) for c in constraints],
            vectorized=True,
            updating="deferred",
            polish=False,  # the metrics of a simulation are not smooth enough for L-BFGS-B
            callback=record,
        )
    finally:
        if journal is not None:
            journal.close()
    best_row = evaluator.rows_of(np.asarray(found.x)[:, None])[0]
    return OptimizationResult(
        best=evaluator.values(found.x),
        best_metrics=best_row,
        feasible=all(c.holds(best_row) for c in constraints),
        history=history,
        evaluations=len(evaluator.seen),
        resumed=min(evaluator.resumed, len(evaluator.seen)),
        message=str(found.message),
    )


def _journal(out_dir, fresh, scenario, factors, minimize, constraints, seed, population):
    """The journal of the optimisation in ``out_dir`` (None without one)."""
    if out_dir is None:
        return None
    path = Path(ensure_directory(out_dir)) / JOURNAL
    if fresh and path.exists():
        path.unlink()
    config = {
        "scenario": scenario.to_toml(every_section=True),
        "factors": [factor.spec() for factor in factors],
        "minimize": minimize,
        "constraints": [c.text() for c in constraints],
        "seed": seed,
        "population": population,
        "metrics": list(METRICS),
    }
    try:
        return Journal(path, config)
    except JournalMismatch as error:
        raise ValueError(
            f"{str(out_dir)!r} holds another optimisation (differs in {error.differs}); "
            "use another --out directory, or --fresh to discard it"
        ) from None
