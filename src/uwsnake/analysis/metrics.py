"""Scalar performance metrics of a run (written to summary.json)."""

from __future__ import annotations

import numpy as np

from uwsnake.sim.result import Result

__all__ = ["locomotion_metrics", "tracking_metrics"]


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
        sum_k |u_{k+1} - u_k|, a measure of chattering); ``energy`` [J] (``int sum_i
        |u_i dphi_i| dt``, the work the actuators do, counted positive both ways); where the
        ideal signals of paper eq. (12) are logged, ``rms_y_minus_y_id``,
        ``max_y_minus_y_id`` [rad] and ``rms_u_minus_u_id`` [N m].
    """
    transient = min(transient, 0.5 * (result.time[-1] - result.time[0]))
    mask = result.after(result.time[0] + transient)
    metrics: dict[str, float] = {"transient": float(transient)}
    if result.joint_references is not None:
        error = (result.joint_angles - result.joint_references)[mask]
        metrics["rms_tracking_error"] = float(np.sqrt(np.mean(error**2)))
        metrics["max_tracking_error"] = float(np.max(np.abs(error)))
    if "y_id" in result.signals:  # paper eq. (12): distance to the ideal response
        gap = (result.joint_angles - result.signals["y_id"])[mask]
        metrics["rms_y_minus_y_id"] = float(np.sqrt(np.mean(gap**2)))
        metrics["max_y_minus_y_id"] = float(np.max(np.abs(gap)))
    if "u_id" in result.signals:
        gap = (result.torques - result.signals["u_id"])[mask]
        metrics["rms_u_minus_u_id"] = float(np.sqrt(np.mean(gap**2)))
    torque = result.torques[mask]
    metrics["rms_torque"] = float(np.sqrt(np.mean(torque**2)))
    metrics["torque_total_variation"] = float(np.sum(np.abs(np.diff(torque, axis=0))))
    # torque held on [t_k, t_k+1): the work uses the joint rate at the interval's start
    power = np.sum(np.abs(result.torques * result.joint_rates), axis=1)
    metrics["energy"] = float(np.sum(power[:-1]) * result.sample_time)
    return metrics


def locomotion_metrics(result: Result, t_start: float | None = None) -> dict[str, float]:
    """CM motion over ``[t_start, t_end]`` (default: the second half of the run).

    Returns
    -------
    dict
        ``mean_forward_speed`` [m/s] (net CM displacement over the window divided by its
        length), ``mean_velocity_x``, ``mean_velocity_y`` [m/s], ``mean_heading`` [rad],
        ``distance_travelled`` [m] (whole run, along the CM path).
    """
    time = result.time
    if t_start is None:
        t_start = 0.5 * (time[0] + time[-1])
    mask = result.after(t_start)
    position = result.cm_position
    window = time[mask]
    metrics = {"window_start": float(window[0]), "window_end": float(window[-1])}
    span = window[-1] - window[0]
    displacement = position[mask][-1] - position[mask][0]
    metrics["mean_forward_speed"] = float(np.hypot(*displacement) / span) if span > 0 else 0.0
    velocity = result.cm_velocity[mask]
    metrics["mean_velocity_x"] = float(velocity[:, 0].mean())
    metrics["mean_velocity_y"] = float(velocity[:, 1].mean())
    metrics["mean_heading"] = float(result.heading[mask].mean())
    steps = np.diff(position, axis=0)
    metrics["distance_travelled"] = float(np.sum(np.hypot(steps[:, 0], steps[:, 1])))
    return metrics
