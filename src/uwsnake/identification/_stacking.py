"""How :class:`~uwsnake.identification.problem.FitProblem` lays out its logs.

The constructor's steps: its arguments checked, every log's windows on the samples of all
logs laid end to end (the replay plan, the measured channels and their weights), and the
estimated window starts with which of their entries are unknowns.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from uwsnake.identification.coefficients import COEFFICIENTS
from uwsnake.identification.data import LogError, MeasuredLog, NoiseLevels
from uwsnake.identification.replay import (
    ReplayPlan,
    Windows,
    dead_reckoned_poses,
    initial_poses,
    make_windows,
)
from uwsnake.models.full import CURRENT_ADDED_MASS_FORMS, FullModel
from uwsnake.params import SnakeParams

#: The geometry and mass every log of one fit shares.
_GEOMETRY = ("n_links", "link_length", "mass")


def checked_arguments(
    logs, coefficients, fit_current: bool, initial, current_added_mass: str
) -> tuple[tuple, tuple, SnakeParams]:
    """The logs (a tuple), the fitted names and the initial parameters, checked.

    Parameters
    ----------
    logs, coefficients, fit_current, initial, current_added_mass
        As :class:`~uwsnake.identification.problem.FitProblem` takes them.

    Returns
    -------
    logs : tuple of MeasuredLog
        At least one.
    names : tuple of str
        Distinct names of :data:`COEFFICIENTS`.
    initial : SnakeParams
        ``initial``, or the first log's parameters; of the logs' geometry and mass.

    Raises
    ------
    ValueError
        One line naming the argument, its value and what is valid (a LogError for a log).
    """
    logs = (logs,) if isinstance(logs, MeasuredLog) else tuple(logs)
    if not logs:
        raise ValueError("logs is empty; valid: at least one MeasuredLog")
    names = tuple(coefficients)
    unknown = sorted(set(names) - set(COEFFICIENTS))
    if unknown or len(set(names)) != len(names):
        raise ValueError(
            f"coefficients={list(names)!r} has unknown or repeated names {unknown}; "
            f"valid: distinct names among {list(COEFFICIENTS)}"
        )
    if not names and not fit_current:
        raise ValueError("nothing to fit: give at least one coefficient or fit_current")
    if current_added_mass not in CURRENT_ADDED_MASS_FORMS:
        raise ValueError(
            f"current_added_mass={current_added_mass!r}; valid: {CURRENT_ADDED_MASS_FORMS}"
        )
    initial = logs[0].params if initial is None else initial
    _check_initial(initial, logs, names)
    if fit_current:
        for log in logs:
            if not log.has_pose:
                raise LogError(
                    f"{log.source}: a current can only be fitted from logs with the pose "
                    "(heading and CM position); this log has joint data only"
                )
    return logs, names, initial


def _check_initial(initial, logs: tuple, names: tuple) -> None:
    if not isinstance(initial, SnakeParams):
        raise ValueError(f"initial={initial!r} is not a SnakeParams")
    for log in logs:
        if any(getattr(initial, g) != getattr(log.params, g) for g in _GEOMETRY):
            raise ValueError(
                f"{log.source}: the robot's geometry and mass (n_links, link_length, mass) = "
                f"{tuple(getattr(log.params, g) for g in _GEOMETRY)} differ from the initial "
                f"parameters' {tuple(getattr(initial, g) for g in _GEOMETRY)}; valid: logs "
                "of one robot"
            )
    for name in names:
        if getattr(initial, name) <= 0.0:
            raise ValueError(
                f"initial {name}={getattr(initial, name)!r} is not positive; the fit works "
                "on log(coefficient), so give a positive starting value"
            )


class Stacked(NamedTuple):
    """Every log's windows on the samples of all logs laid end to end.

    Attributes
    ----------
    window : float
        The window [s], a whole number of the first log's samples.
    windows : Windows
        Every log's windows, in the logs' order.
    window_log : ndarray of int, shape (n_windows,)
        The log of each window.
    plan : ReplayPlan
        The windows, RK4 steps and torques every replay shares.
    measured : ndarray, shape (R, 2n + 1)
        The measured channels at every compared sample.
    weights : ndarray, shape (2n + 1,) or (R, 2n + 1)
        ``1 / std`` of each residual (0 for the pose of a log without it).
    row_log : ndarray of int, shape (R,)
        The log of every compared sample.
    """

    window: float
    windows: Windows
    window_log: np.ndarray
    plan: ReplayPlan
    measured: np.ndarray
    weights: np.ndarray
    row_log: np.ndarray


def stack_logs(logs: tuple, window: float, *, substeps: int, noise: NoiseLevels) -> Stacked:
    """Every log's windows, on the samples of all logs laid end to end.

    Parameters
    ----------
    logs : tuple of MeasuredLog
        The logs of one robot.
    window : float
        The multiple-shooting window W [s].
    substeps : int
        RK4 steps per sample.
    noise : NoiseLevels
        The sensor noise (the weights).

    Returns
    -------
    Stacked
        The windows, replay plan, measured channels and weights.

    Raises
    ------
    LogError
        If ``window`` is under two samples or over half of a log.
    """
    starts, ends, steps, owner, measured, torques = [], [], [], [], [], []
    offset = 0
    for index, log in enumerate(logs):
        T = log.sample_time
        count = int(round(window / T))
        if count < 2 or window > log.duration / 2 + 1e-9:
            raise LogError(
                f"{log.source}: window={window:g} s does not fit a {log.duration:.6g} s "
                f"log sampled at {T:g} s; valid: {2 * T:g} s <= window <= "
                f"{log.duration / 2:.6g} s"
            )
        local = make_windows(log.n_samples, count)
        starts.append(local.starts + offset)
        ends.append(local.ends + offset)
        steps.append(np.full(local.count, T / substeps))
        owner.append(np.full(local.count, index))
        measured.append(log.measurements()[1 : local.ends[-1] + 1])
        torques.append(log.torques)
        offset += log.n_samples
    windows = Windows(np.concatenate(starts), np.concatenate(ends))
    window_log = np.concatenate(owner)
    plan = ReplayPlan(
        windows=windows,
        steps=np.concatenate(steps),
        torques=np.ascontiguousarray(np.vstack(torques)),
        substeps=substeps,
    )
    k = logs[0].n_links - 1
    weights = noise.channel_weights(k)
    no_pose = weights.copy()
    no_pose[2 * k :] = 0.0
    row_log = np.repeat(window_log, windows.lengths)
    poses = np.array([log.has_pose for log in logs])
    if not poses.all():
        weights = np.where(poses[row_log][:, None], weights, no_pose)
    return Stacked(
        window=int(round(window / logs[0].sample_time)) * logs[0].sample_time,
        windows=windows,
        window_log=window_log,
        plan=plan,
        measured=np.vstack(measured),
        weights=weights,
        row_log=row_log,
    )


def start_estimates(
    model: FullModel, initial: SnakeParams, logs: tuple, stacked: Stacked
) -> tuple[np.ndarray, np.ndarray]:
    """The estimated window starts and which of their entries are unknowns.

    A log with the pose: :func:`~uwsnake.identification.replay.initial_poses`; without it the
    pose is dead-reckoned with ``model`` and its heading and position are not unknowns.

    Parameters
    ----------
    model : FullModel
        The plant at the initial parameters.
    initial : SnakeParams
        The initial parameters.
    logs : tuple of MeasuredLog
        The logs.
    stacked : Stacked
        Their windows (:func:`stack_logs`).

    Returns
    -------
    estimates : ndarray, shape (n_windows, 2n + 4)
        Window starts in window coordinates ``[phi, dphi, pose]``.
    free : ndarray of bool, shape (n_windows, 2n + 4)
        Which entries are unknowns.
    """
    k = logs[0].n_links - 1
    estimates, free = [], []
    width = 2 * k + 6
    for index, log in enumerate(logs):
        mine = stacked.window_log == index
        first = int(np.flatnonzero(mine)[0])
        local = Windows(
            stacked.windows.starts[mine] - stacked.windows.starts[first],
            stacked.windows.ends[mine] - stacked.windows.starts[first],
        )
        mask = np.ones((local.count, width), dtype=bool)
        if log.has_pose:
            joints, poses = initial_poses(log, local)
        else:
            joints = np.hstack([log.joint_angles[local.starts], log.joint_rates[local.starts]])
            poses = dead_reckoned_poses(model, initial, log=log, windows=local, joints=joints)
            mask[:, 2 * k : 2 * k + 3] = False  # heading and position: not observed
        estimates.append(np.hstack([joints, poses]))
        free.append(mask)
    return np.vstack(estimates), np.vstack(free)
