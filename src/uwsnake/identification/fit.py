"""The fit and its statistics: intervals and the identifiability report.

:func:`identify` builds the problem (:mod:`uwsnake.identification.problem`) for the
continuation's windows, minimises it (:mod:`uwsnake.identification.solve`) and, at the
optimum ``z*`` with Jacobian ``J = [J_g, J_s]`` (global unknowns, window starts) and
``s^2 = |r|^2 / (m - size)``, takes the covariance of the global unknowns as the ``g x g``
block of ``s^2 (J^T J)^{-1}`` (Gauss-Newton; Bates & Watts 1988, ch. 2), the inverse of the
Schur complement ``J_r^T J_r`` with ``J_r`` the reduced Jacobian
(:func:`~uwsnake.identification.solve.reduced_jacobian`). The singular values ``sigma_k``
and right singular vectors ``v_k`` of ``J_r`` are the identifiability report: the
combination ``v_k . z`` has standard deviation ``s / sigma_k``; a coefficient is
*identifiable* when the relative half-width of its 95 % interval is at most ``threshold``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.linalg import svd

from uwsnake.blas import one_blas_thread
from uwsnake.identification.coefficients import COEFFICIENTS
from uwsnake.identification.data import CHANNELS, LogError, MeasuredLog, NoiseLevels
from uwsnake.identification.per_log import LogFit, log_fits, noise_stds, overall_rms
from uwsnake.identification.problem import CURRENT_SCALE, FitProblem
from uwsnake.identification.solve import continuation
from uwsnake.identification.statistics import (
    Z_95,
    log_interval,
    stds_from_singular,
)
from uwsnake.params import SnakeParams
from uwsnake.validation import check_integer, check_real

__all__ = [
    "DEFAULT_CURRENT_THRESHOLD",
    "DEFAULT_THRESHOLD",
    "DEFAULT_WINDOW",
    "FIRST_WINDOW",
    "ROUND_OFF",
    "Z_95",
    "Direction",
    "Estimate",
    "Identification",
    "LogFit",
    "identify",
]

#: Default multiple-shooting window [s] (docs/identification.md: longer windows see the slow
#: tangential dynamics better but converge more slowly; a quarter of it is fitted first).
DEFAULT_WINDOW = 2.0
#: Largest relative half-width of the 95 % interval of an identifiable coefficient.
DEFAULT_THRESHOLD = 0.02
#: Largest half-width of the 95 % interval of an identifiable current component [m/s].
DEFAULT_CURRENT_THRESHOLD = 0.005
#: A first stage of the continuation (:func:`uwsnake.identification.solve.continuation`) is run
#: when its window, a quarter of the final one, is at least half of this [s].
FIRST_WINDOW = 0.5
#: A noise scale ``s`` below this is round-off level: the log is this very model's output.
ROUND_OFF = 1e-3


@dataclass(frozen=True)
class Estimate:
    """One fitted quantity with its 95 % interval.

    Attributes
    ----------
    name : str
        ``c_t`` ... ``lambda3``, or ``V_x``, ``V_y``.
    value, initial : float
        Fitted and starting value (SI units).
    interval : (float, float)
        95 % confidence interval (for coefficients ``value * exp(+-1.96 std)``, from the
        log-scale standard deviation, so it stays positive; ``(0, inf)`` when unbounded).
    half_width : float
        Relative half-width ``(high - low) / (2 value)`` of a coefficient; the absolute one
        [m/s] of a current component; inf when unbounded.
    identifiable : bool
        ``half_width`` below the threshold.
    """

    name: str
    value: float
    initial: float
    interval: tuple[float, float]
    half_width: float
    identifiable: bool

    @property
    def unbounded(self) -> bool:
        """The data do not bound this quantity (its interval is infinite)."""
        return not math.isfinite(self.half_width)


@dataclass(frozen=True)
class Direction:
    """A combination of the global unknowns that the data pins down poorly.

    Attributes
    ----------
    singular_value : float
        sigma_k of the reduced Jacobian.
    half_width : float
        1.96 s / sigma_k: the 95 % half-width of the combination (log units).
    weights : dict of str to float
        The right singular vector ``v_k`` (unit length) by unknown name: the combination is
        ``sum_i v_ki log(c_i / c_i0)`` (the current in units of ``CURRENT_SCALE``).
    """

    singular_value: float
    half_width: float
    weights: dict


@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify`.

    Attributes
    ----------
    estimates : tuple of Estimate
        The fitted coefficients, then V_x, V_y if fitted.
    params : SnakeParams
        The fitted robot (every coefficient explicit).
    singular_values : ndarray
        Of the reduced Jacobian (largest first).
    singular_vectors : ndarray, shape (g, g)
        Rows: the right singular vectors, in the order of ``singular_values``.
    names : tuple of str
        The global unknowns, the columns of ``singular_vectors``.
    poorly_determined : tuple of Direction
        The directions whose 95 % half-width exceeds the threshold.
    residual_rms : dict of str to float
        RMS of simulated minus measured per channel group (:data:`CHANNELS`), in its unit.
    normalised_rms : dict of str to float
        The same divided by the noise standard deviation (about 1 for a good fit).
    noise_scale : float
        ``s``: the RMS weighted residual corrected for the degrees of freedom.
    threshold, current_threshold : float
        The identifiability thresholds used.
    window : float
        The multiple-shooting window [s].
    n_windows, n_residuals : int
    iterations : int
        Iterations of the optimiser (Jacobians computed).
    replays : int
        Torque replays it ran.
    converged : bool
        The optimiser met its tolerances.
    seconds : float
        Wall time of the fit.
    message : str
        The optimiser's status message.
    time : ndarray, shape (R,)
        The compared samples' times [s] (several logs one after another on one axis).
    measured, fitted : ndarray, shape (R, 2n + 1)
        The compared channels ``[phi, dphi, heading, p]``: logged and replayed with the fit.
    window_starts : ndarray
        Times at which the replay restarts [s].
    source : str
        The log's file (the logs', joined by ``+``).
    current_added_mass : str
        The added-mass form the fit assumed (:class:`~uwsnake.models.FullModel`).
    logs : tuple of LogFit
        Per log: residuals and what it contributed.
    note : str
        One line on what the fit cannot show, or empty: a round-off-level residual (the log
        is noise-free output of this very model), coefficients that need the pose.
    needs_pose : tuple of str
        Fitted from joint data alone (no log has the pose) and not identifiable.
    """

    estimates: tuple
    params: SnakeParams
    singular_values: np.ndarray
    singular_vectors: np.ndarray
    names: tuple
    poorly_determined: tuple
    residual_rms: dict
    normalised_rms: dict
    noise_scale: float
    threshold: float
    current_threshold: float
    window: float
    n_windows: int
    n_residuals: int
    iterations: int
    replays: int
    converged: bool
    seconds: float
    message: str
    time: np.ndarray
    measured: np.ndarray
    fitted: np.ndarray
    window_starts: np.ndarray
    source: str
    current_added_mass: str = "kelasidi"
    logs: tuple = ()
    note: str = ""
    needs_pose: tuple = ()

    def estimate(self, name: str) -> Estimate:
        """The estimate of one fitted quantity.

        Parameters
        ----------
        name : str
            A name of ``names`` (``c_t`` ... ``lambda3``, ``V_x``, ``V_y``).

        Returns
        -------
        Estimate
            Its value and 95 % interval.

        Raises
        ------
        ValueError
            If ``name`` was not fitted (the message lists the fitted names).
        """
        for item in self.estimates:
            if item.name == name:
                return item
        raise ValueError(f"{name!r} was not fitted; fitted: {[e.name for e in self.estimates]}")


def _ladder(window: float, sample_time: float) -> list[float]:
    """The windows of the continuation: ``window / 4``, then ``window``.

    The first stage runs when its window is at least :data:`FIRST_WINDOW` / 2 and two
    samples long.
    """
    first = window / 4.0
    if first >= max(FIRST_WINDOW / 2.0, 2.0 * sample_time) - 1e-12:
        return [first, window]
    return [window]


def _estimates(problem, fitted, std, threshold, current_threshold) -> list[Estimate]:
    estimates = []
    for i, name in enumerate(problem.global_names):
        if i < len(problem.names):
            value, initial_value = getattr(fitted, name), getattr(problem.initial, name)
            low, high, half = log_interval(value, std[i])
            ok = half <= threshold
        else:
            axis = i - len(problem.names)
            value = fitted.current[axis]
            initial_value = problem.initial.current[axis]
            half = float(Z_95 * std[i] * CURRENT_SCALE)
            low, high = value - half, value + half
            ok = half <= current_threshold
        estimates.append(
            Estimate(name, value, initial_value, (float(low), float(high)), half, bool(ok))
        )
    return estimates


def _note(scale: float, problem: FitProblem, estimates: list[Estimate]) -> tuple[str, tuple]:
    needs_pose: tuple = ()
    if not any(log.has_pose for log in problem.logs):
        needs_pose = tuple(e.name for e in estimates if not e.identifiable)
    if scale < ROUND_OFF:
        return (
            f"the residual is {scale:.1e} of the sensor noise: round-off level, so the log is "
            "the noise-free output of this very model (a simulated run?) and the intervals "
            "measure the replay's integration error, not measurement noise",
            needs_pose,
        )
    if needs_pose:
        return (
            "no log has the pose (heading, CM position): the joint data alone do not "
            f"determine {', '.join(needs_pose)}; they need the pose (e.g. motion capture)",
            needs_pose,
        )
    return "", needs_pose


def identify(
    log,
    *,
    coefficients=COEFFICIENTS,
    fit_current: bool = False,
    window: float = DEFAULT_WINDOW,
    noise: NoiseLevels | None = None,
    initial: SnakeParams | None = None,
    threshold: float = DEFAULT_THRESHOLD,
    current_threshold: float = DEFAULT_CURRENT_THRESHOLD,
    current_added_mass: str = "kelasidi",
    substeps: int = 1,
    max_iterations: int = 30,
) -> Identification:
    """Fit the fluid coefficients (and optionally the current) of logs by simulation error.

    Parameters
    ----------
    log : MeasuredLog or sequence of MeasuredLog
        The checked log (:func:`~uwsnake.identification.data.load_log`), or several logs of
        one robot: one set of coefficients fitted to all, each log with its own windows.
    coefficients : sequence of str, optional
        Keyword-only, as the rest. Which of :data:`~uwsnake.identification.COEFFICIENTS` to
        fit (default all); the others stay at their values in ``initial``.
    fit_current : bool, optional
        Also fit a constant current (V_x, V_y) [m/s] (default False).
    window : float, optional
        Multiple-shooting window W [s] (at least two samples, at most half the log; default
        :data:`DEFAULT_WINDOW`).
    noise : NoiseLevels, optional
        Sensor noise; the residual weights are its inverse (default ``NoiseLevels()``).
    initial : SnakeParams, optional
        Starting point (default the first log's ``params``); its geometry and mass must match
        every log's.
    threshold : float, optional
        Largest relative 95 % half-width of an identifiable coefficient (0 < threshold < 1;
        default :data:`DEFAULT_THRESHOLD`).
    current_threshold : float, optional
        Largest 95 % half-width of an identifiable current component [m/s] (default
        :data:`DEFAULT_CURRENT_THRESHOLD`).
    current_added_mass : {"kelasidi", "invariant"}, optional
        The plant's added-mass form in a current (:class:`~uwsnake.models.FullModel`).
    substeps : int, optional
        RK4 steps per sample of the replay (default 1).
    max_iterations : int, optional
        Most iterations of the optimiser (:func:`~uwsnake.identification.solve.solve`;
        default 30).

    Returns
    -------
    Identification
        The estimates with their intervals, the fitted parameters, the residuals and the
        directions the data do not determine.

    Raises
    ------
    LogError
        If the replay from the starting point is not finite (the log and the initial
        parameters do not belong together).
    """
    threshold = check_real("threshold", threshold, positive=True, maximum=1.0)
    current_threshold = check_real(
        "current_threshold", current_threshold, positive=True, unit="m/s"
    )
    max_iterations = check_integer("max_iterations", max_iterations, minimum=1)
    window = check_real("window", window, positive=True, unit="s")
    logs = (log,) if isinstance(log, MeasuredLog) else tuple(log)
    if not logs:
        raise ValueError("log is empty; valid: a MeasuredLog or a sequence of them")
    shortest = min(logs, key=lambda item: item.sample_time)
    problems = [
        FitProblem(
            logs,
            coefficients=coefficients,
            fit_current=fit_current,
            window=stage,
            noise=noise,
            initial=initial,
            current_added_mass=current_added_mass,
            substeps=substeps,
        )
        for stage in _ladder(window, max(item.sample_time for item in logs))
    ]
    problem = problems[-1]
    if not np.all(np.isfinite(problems[0].residual(problems[0].start()))):
        raise LogError(
            f"{shortest.source}: the torque replay with the initial parameters diverges; "
            "give initial coefficients closer to the robot's"
        )
    clock = time.perf_counter()
    # the per-window blocks are small: BLAS threads only spin on them (uwsnake.blas)
    with one_blas_thread():
        solution = continuation(problems, max_iterations=max_iterations)
        reduced = solution.reduced
    seconds = time.perf_counter() - clock
    z, residual = solution.z, solution.residual
    if not np.all(np.isfinite(residual)):
        raise LogError(f"{shortest.source}: the fit left a replay that diverges")
    scale = math.sqrt(float(residual @ residual) / problem.dof())
    _, sigma, vt = svd(reduced, full_matrices=False)
    std = stds_from_singular(sigma, vt, scale=scale)
    fitted = problem.params(z)
    estimates = _estimates(problem, fitted, std, threshold, current_threshold)
    with np.errstate(divide="ignore"):
        inverse = np.where(sigma > 0, 1.0 / np.where(sigma > 0, sigma, 1.0), np.inf)
    directions = tuple(
        Direction(
            float(sigma[k]),
            float(Z_95 * scale * inverse[k]),
            {n: float(v) for n, v in zip(problem.global_names, vt[k], strict=True)},
        )
        for k in range(sigma.size)
        if Z_95 * scale * inverse[k] > threshold
    )
    errors = problem.errors(z)
    values = np.array([e.value for e in estimates])
    joint_half = np.array([e.half_width for e in estimates])
    rms = overall_rms(problem, errors)
    note, needs_pose = _note(scale, problem, estimates)
    first = problem.windows.starts
    return Identification(
        estimates=tuple(estimates),
        params=fitted,
        singular_values=sigma,
        singular_vectors=vt,
        names=problem.global_names,
        poorly_determined=directions,
        residual_rms=rms,
        normalised_rms={name: rms[name] / noise_stds(problem.noise)[name] for name in CHANNELS},
        noise_scale=scale,
        threshold=threshold,
        current_threshold=current_threshold,
        window=problem.window,
        n_windows=problem.windows.count,
        n_residuals=int(residual.size),
        iterations=solution.iterations,
        replays=solution.replays,
        converged=solution.converged,
        seconds=seconds,
        message=solution.message,
        time=_sample_times(problem),
        measured=problem.measured,
        fitted=problem.measured + errors,
        window_starts=_sample_times(problem, first),
        source=" + ".join(item.source for item in logs),
        current_added_mass=current_added_mass,
        logs=log_fits(
            problem, reduced, errors=errors, values=values, scale=scale, joint_half=joint_half
        ),
        note=note,
        needs_pose=needs_pose,
    )


def _sample_times(problem: FitProblem, samples: np.ndarray | None = None) -> np.ndarray:
    """Times [s] of the compared samples (or of ``samples``) on one axis.

    One log keeps its own times; several follow one another, each starting where the one
    before ended (its time from its first sample plus the durations before it).
    """
    logs = problem.logs
    if len(logs) == 1:
        times = logs[0].time
    else:
        starts = np.concatenate([[0.0], np.cumsum([log.duration for log in logs])[:-1]])
        times = np.concatenate(
            [log.time - log.time[0] + start for log, start in zip(logs, starts, strict=True)]
        )
    if samples is None:
        samples = np.flatnonzero(problem.sample_rows() >= 0)
    return times[samples]
