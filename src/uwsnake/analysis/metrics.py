"""Scalar performance metrics of a run (written to summary.json).

Every metric is accumulated over windows of the run (:meth:`uwsnake.sim.Result.windows`), so
a run recorded on disk is read a window at a time; a run in memory shorter than one window
is one window, and its metrics are those of the whole-array formulas.
"""

from __future__ import annotations

import numpy as np

from uwsnake.sim.recorder import read_rows
from uwsnake.sim.result import Result

__all__ = ["locomotion_metrics", "tracking_metrics"]


class _Moments:
    """Running sum of squares, count and largest magnitude of the values it is given."""

    def __init__(self) -> None:
        self.squares, self.count, self.largest = 0.0, 0, -np.inf

    def add(self, values: np.ndarray) -> None:
        if values.size:
            self.squares += float(np.sum(values**2))
            self.count += values.size
            self.largest = max(self.largest, float(np.max(np.abs(values))))

    @property
    def rms(self) -> float:
        return float(np.sqrt(self.squares / self.count)) if self.count else float("nan")


def _first_last(array: np.ndarray) -> tuple[float, float]:
    """The first and the last value of a 1-D array (a memory map is not read whole)."""
    return float(read_rows(array, 0, 1)[0]), float(read_rows(array, len(array) - 1, len(array))[0])


@np.errstate(over="ignore", invalid="ignore")  # a diverged run's metrics are inf, quietly
def tracking_metrics(result: Result, transient: float) -> dict[str, float]:
    """Joint tracking and actuation metrics after ``transient`` seconds.

    Parameters
    ----------
    result : Result
        The run.
    transient : float
        Samples before ``time[0] + transient`` [s] are left out of the error and torque metrics
        (at most the first half of a short run is left out).

    Returns
    -------
    dict
        ``rms_tracking_error``, ``max_tracking_error`` [rad] (all joints, phi - phi_ref);
        ``rms_torque`` [N m]; ``torque_total_variation`` [N m] (sum over joints of
        ``sum_k |u_{k+1} - u_k|``, a measure of chattering); ``energy`` [J] (``int sum_i
        |u_i dphi_i| dt``, the work the actuators do, counted positive both ways); where the
        ideal signals of paper eq. (12) are logged, ``rms_y_minus_y_id``,
        ``max_y_minus_y_id`` [rad] and ``rms_u_minus_u_id`` [N m].
    """
    first, last = _first_last(result.time)
    transient = min(transient, 0.5 * (last - first))
    tracking, ideal, ideal_torque, torque = _Moments(), _Moments(), _Moments(), _Moments()
    variation, work, previous = 0.0, 0.0, None
    rows = len(result.time)
    for start, part in result.windows():
        mask = part.after(first + transient)
        if result.joint_references is not None:
            tracking.add((part.joint_angles - part.joint_references)[mask])
        if "y_id" in part.signals:  # paper eq. (12): distance to the ideal response
            ideal.add((part.joint_angles - part.signals["y_id"])[mask])
        if "u_id" in part.signals:
            ideal_torque.add((part.torques - part.signals["u_id"])[mask])
        kept = part.torques[mask]
        torque.add(kept)
        steps = kept if previous is None else np.vstack([previous, kept])
        variation += float(np.sum(np.abs(np.diff(steps, axis=0))))
        previous = steps[-1:] if len(steps) else previous
        # torque held on [t_k, t_k+1): the work uses the joint rate at the interval's start
        power = np.sum(np.abs(part.torques * part.joint_rates), axis=1)
        work += float(np.sum(power[: rows - 1 - start]))
    metrics: dict[str, float] = {"transient": float(transient)}
    if result.joint_references is not None:
        metrics["rms_tracking_error"] = tracking.rms
        metrics["max_tracking_error"] = tracking.largest
    if "y_id" in result.signals:
        metrics["rms_y_minus_y_id"] = ideal.rms
        metrics["max_y_minus_y_id"] = ideal.largest
    if "u_id" in result.signals:
        metrics["rms_u_minus_u_id"] = ideal_torque.rms
    metrics["rms_torque"] = torque.rms
    metrics["torque_total_variation"] = variation
    metrics["energy"] = work * result.sample_time
    return metrics


def locomotion_metrics(result: Result, t_start: float | None = None) -> dict[str, float]:
    """CM motion over ``[t_start, t_end]`` (default: the second half of the run).

    Parameters
    ----------
    result : ~uwsnake.sim.result.Result
        The run.
    t_start : float, optional
        Start of the averaging window [s]; default None, the run's midpoint.

    Returns
    -------
    dict
        ``mean_forward_speed`` [m/s] (net CM displacement over the window divided by its
        length), ``mean_velocity_x``, ``mean_velocity_y`` [m/s], ``mean_heading`` [rad],
        ``distance_travelled`` [m] (whole run, along the CM path).
    """
    first, last = _first_last(result.time)
    if t_start is None:
        t_start = 0.5 * (first + last)
    ends, velocity, heading, count, distance, previous = [], np.zeros(2), 0.0, 0, 0.0, None
    for _start, part in result.windows():
        mask = part.after(t_start)
        position = part.cm_position
        if mask.any():
            ends += [
                (part.time[mask][0], position[mask][0]),
                (part.time[mask][-1], position[mask][-1]),
            ]
            moving = part.cm_velocity[mask]
            velocity += [np.sum(moving[:, 0]), np.sum(moving[:, 1])]
            heading += float(np.sum(part.heading[mask]))
            count += int(mask.sum())
        path = position if previous is None else np.vstack([previous, position])
        steps = np.diff(path, axis=0)
        distance += float(np.sum(np.hypot(steps[:, 0], steps[:, 1])))
        previous = position[-1:]
    (start_time, start_position), (end_time, end_position) = ends[0], ends[-1]
    metrics = {"window_start": float(start_time), "window_end": float(end_time)}
    span = end_time - start_time
    displacement = end_position - start_position
    metrics["mean_forward_speed"] = float(np.hypot(*displacement) / span) if span > 0 else 0.0
    metrics["mean_velocity_x"] = float(velocity[0] / count)
    metrics["mean_velocity_y"] = float(velocity[1] / count)
    metrics["mean_heading"] = float(heading / count)
    metrics["distance_travelled"] = distance
    return metrics
