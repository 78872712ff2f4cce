"""The metrics of one run of a sweep or of the benchmark."""

from __future__ import annotations

import math

from uwsnake.analysis.descriptions import METRIC_DESCRIPTIONS
from uwsnake.analysis.metrics import locomotion_metrics, tracking_metrics
from uwsnake.analysis.transport import transport_metrics
from uwsnake.experiments.assembly import robot_params
from uwsnake.experiments.batch import run_scenarios
from uwsnake.experiments.scenario import Scenario
from uwsnake.sim import SimulationDiverged
from uwsnake.sim.result import Result

__all__ = ["METRICS", "METRIC_UNITS", "evaluate", "outcome_metrics"]

#: The metrics of every run (see :func:`evaluate`).
METRICS = (
    "rms_tracking_error",
    "max_tracking_error",
    "rms_torque",
    "torque_total_variation",
    "energy",
    "mean_forward_speed",
    "mean_power",
    "energy_per_metre",
    "cost_of_transport",
)
#: Units of :data:`METRICS` (from :data:`~uwsnake.analysis.descriptions.METRIC_DESCRIPTIONS`).
METRIC_UNITS = {name: METRIC_DESCRIPTIONS[name].unit for name in METRICS}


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
        :func:`uwsnake.analysis.metrics.locomotion_metrics` (second half of the run), and
        :func:`uwsnake.analysis.transport.transport_metrics` of the whole run. A diverged run
        has NaN metrics.
    """
    return outcome_metrics(scenario, run_scenarios([scenario], post_process=False)[0])


def outcome_metrics(scenario: Scenario, outcome: Result | SimulationDiverged) -> dict:
    """Return the metrics of :func:`evaluate` of ``scenario``'s finished run ``outcome``.

    Parameters
    ----------
    scenario : Scenario
        The run (for ``simulation.transient``).
    outcome : Result or SimulationDiverged
        What :func:`uwsnake.experiments.batch.run_scenarios` returned for it.

    Returns
    -------
    dict
        As :func:`evaluate`.
    """
    if isinstance(outcome, SimulationDiverged):
        return {
            "diverged": True,
            "diverged_at": float(outcome.time),
            "simulated": float(outcome.time),
            **dict.fromkeys(METRICS, math.nan),
        }
    metrics = {
        **tracking_metrics(outcome, scenario.simulation.transient),
        **locomotion_metrics(outcome),
    }
    simulated = float(outcome.time[-1] - outcome.time[0])
    robot = robot_params(scenario)
    metrics |= transport_metrics(
        metrics["energy"],
        metrics["distance_travelled"],
        duration=simulated,
        mass=robot.n_links * robot.mass,
    )
    return {
        "diverged": False,
        "diverged_at": math.nan,
        "simulated": simulated,
        **{name: float(metrics.get(name, math.nan)) for name in METRICS},
    }
