"""Per log of a fit of several: residuals, and what each log contributed to each interval.

The reduced Jacobian's rows belong to the windows, and every window to one log, so the
information about the global unknowns is the sum of the logs' parts ``I_L = J_r,L^T
J_r,L`` (their window starts are separate: the Schur complements add). A log's half-width
*alone* comes from ``I_L``, the joint fit's *without it* from ``I - I_L`` (both at the joint
optimum, with its noise scale).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uwsnake.identification.data import CHANNELS, NoiseLevels
from uwsnake.identification.problem import CURRENT_SCALE, FitProblem
from uwsnake.identification.statistics import Z_95, log_interval, stds_from_information

__all__ = ["LogFit", "channel_rms", "log_fits", "noise_stds", "overall_rms"]


@dataclass(frozen=True)
class LogFit:
    """One log's part of a fit of several logs.

    Attributes
    ----------
    source : str
        The log.
    n_samples, n_windows : int
    has_pose : bool
        Whether it measured the heading and the CM position.
    normalised_rms : dict of str to float
        Its residual RMS per channel group divided by the noise std (nan: not measured).
    alone : dict of str to float
        The half-width (relative, or [m/s] for the current) each global unknown would have
        from this log alone, at the joint fit (inf: this log alone does not bound it).
    narrowing : dict of str to float
        Half-width of the joint fit without this log divided by the joint fit's: how much
        this log narrowed each interval (1: not at all; inf: without it unbounded).
    """

    source: str
    n_samples: int
    n_windows: int
    has_pose: bool
    normalised_rms: dict
    alone: dict
    narrowing: dict


def channel_rms(problem: FitProblem, errors: np.ndarray) -> dict[str, float]:
    """RMS of simulated minus measured channels per channel group, in its unit.

    Parameters
    ----------
    problem : FitProblem
        The problem the errors belong to (its number of joints).
    errors : ndarray, shape (R, 2n + 1)
        Simulated minus measured ``[phi, dphi, heading, p]``
        (:meth:`~uwsnake.identification.problem.FitProblem.errors`).

    Returns
    -------
    dict of str to float
        Per name of :data:`~uwsnake.identification.data.CHANNELS`: the RMS [rad, rad/s, rad, m].
    """
    k = problem.layout.n_joints
    columns = {
        "joint_angles": slice(0, k),
        "joint_rates": slice(k, 2 * k),
        "heading": slice(2 * k, 2 * k + 1),
        "position": slice(2 * k + 1, 2 * k + 3),
    }
    return {name: float(np.sqrt(np.mean(errors[:, columns[name]] ** 2))) for name in CHANNELS}


def overall_rms(problem: FitProblem, errors: np.ndarray) -> dict[str, float]:
    """RMS per channel group over every log (the pose channels over the logs with a pose).

    Parameters
    ----------
    problem : FitProblem
        The problem the errors belong to (its logs and ``row_log``).
    errors : ndarray, shape (R, 2n + 1)
        Simulated minus measured channels of all its compared samples.

    Returns
    -------
    dict of str to float
        As :func:`channel_rms`; nan for the pose channels if no log has the pose.
    """
    rms = channel_rms(problem, errors)
    with_pose = np.array([log.has_pose for log in problem.logs])[problem.row_log]
    if not with_pose.all():
        pose = channel_rms(problem, errors[with_pose]) if with_pose.any() else None
        for name in ("heading", "position"):
            rms[name] = math.nan if pose is None else pose[name]
    return rms


def noise_stds(noise: NoiseLevels) -> dict[str, float]:
    """The noise std of each channel group (:data:`CHANNELS`).

    Parameters
    ----------
    noise : NoiseLevels
        The sensor noise levels.

    Returns
    -------
    dict of str to float
        Per name of :data:`~uwsnake.identification.data.CHANNELS`: the std [rad, rad/s, rad, m].
    """
    return {
        "joint_angles": noise.joint_angle,
        "joint_rates": noise.joint_rate,
        "heading": noise.heading,
        "position": noise.position,
    }


def _half_widths(problem: FitProblem, values: np.ndarray, std: np.ndarray) -> np.ndarray:
    """The half-width of each global unknown's interval (relative; [m/s] for the current)."""
    out = np.empty(len(std))
    for i in range(len(std)):
        if i < len(problem.names):
            out[i] = log_interval(values[i], std[i])[2]
        else:
            out[i] = Z_95 * std[i] * CURRENT_SCALE
    return out


def log_fits(problem, reduced, *, errors, values, scale, joint_half) -> tuple[LogFit, ...]:
    """Per log: residuals, and its information alone and left out (module docstring).

    Parameters
    ----------
    problem : FitProblem
        The joint problem.
    reduced : ndarray, shape (m, g)
        Its reduced Jacobian at the optimum.
    errors : ndarray, shape (R, 2n + 1)
        Simulated minus measured channels at the optimum.
    values : ndarray, shape (g,)
        The fitted global unknowns (coefficients [SI], current [m/s]).
    scale : float
        The noise scale ``s``.
    joint_half : ndarray, shape (g,)
        The joint fit's half-widths.

    Returns
    -------
    tuple of LogFit
        One per log of ``problem``, in its order.
    """
    names = problem.global_names
    stds = noise_stds(problem.noise)
    informations = []
    for index in range(len(problem.logs)):
        rows = reduced[problem.log_rows(index)]
        informations.append(rows.T @ rows)
    total = sum(informations)
    fits = []
    for index, log in enumerate(problem.logs):
        mine = problem.row_log == index
        rms = channel_rms(problem, errors[mine])
        if not log.has_pose:
            rms["heading"] = rms["position"] = math.nan
        alone = _half_widths(problem, values, stds_from_information(informations[index], scale))
        without = _half_widths(
            problem, values, stds_from_information(total - informations[index], scale)
        )
        with np.errstate(divide="ignore", invalid="ignore"):
            narrowing = np.where(np.isinf(without), np.inf, without / joint_half)
        fits.append(
            LogFit(
                source=log.source,
                n_samples=log.n_samples,
                n_windows=int(np.count_nonzero(problem.window_log == index)),
                has_pose=log.has_pose,
                normalised_rms={name: rms[name] / stds[name] for name in CHANNELS},
                alone=dict(zip(names, alone.tolist(), strict=True)),
                narrowing=dict(zip(names, narrowing.tolist(), strict=True)),
            )
        )
    return tuple(fits)
