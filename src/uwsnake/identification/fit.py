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

from uwsnake.identification.data import CHANNELS, LogError, MeasuredLog, NoiseLevels
from uwsnake.identification.problem import COEFFICIENTS, CURRENT_SCALE, FitProblem
from uwsnake.identification.solve import continuation, reduced_jacobian
from uwsnake.params import SnakeParams
from uwsnake.validation import check_integer, check_real

__all__ = [
    "DEFAULT_CURRENT_THRESHOLD",
    "DEFAULT_THRESHOLD",
    "DEFAULT_WINDOW",
    "FIRST_WINDOW",
    "Z_95",
    "Direction",
    "Estimate",
    "Identification",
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
#: Two-sided 95 % quantile of the standard normal distribution.
Z_95 = 1.959963984540054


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
        log-scale standard deviation, so it stays positive).
    half_width : float
        Relative half-width ``(high - low) / (2 value)`` of a coefficient; the absolute one
        [m/s] of a current component.
    identifiable : bool
        ``half_width`` below the threshold.
    """

    name: str
    value: float
    initial: float
    interval: tuple[float, float]
    half_width: float
    identifiable: bool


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
    time : ndarray, shape (N - 1,)
        The compared samples' times [s].
    measured, fitted : ndarray, shape (N - 1, 2n + 1)
        The compared channels ``[phi, dphi, heading, p]``: logged and replayed with the fit.
    window_starts : ndarray
        Times at which the replay restarts [s].
    source : str
        The log's file.
    current_added_mass : str
        The added-mass form the fit assumed (:class:`~uwsnake.models.FullModel`).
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

    def estimate(self, name: str) -> Estimate:
        """The estimate of ``name`` (ValueError listing the fitted names otherwise)."""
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


def _channel_rms(problem: FitProblem, errors: np.ndarray) -> dict[str, float]:
    k = problem.layout.n_joints
    columns = {
        "joint_angles": slice(0, k),
        "joint_rates": slice(k, 2 * k),
        "heading": slice(2 * k, 2 * k + 1),
        "position": slice(2 * k + 1, 2 * k + 3),
    }
    return {name: float(np.sqrt(np.mean(errors[:, columns[name]] ** 2))) for name in CHANNELS}


def identify(
    log: MeasuredLog,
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
    """Fit the fluid coefficients (and optionally the current) of ``log`` by simulation error.

    Parameters
    ----------
    log : MeasuredLog
        The checked log (:func:`~uwsnake.identification.data.load_log`).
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
        Starting point (default ``log.params``); its geometry and mass must match the log's.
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
    problems = [
        FitProblem(
            log,
            coefficients=coefficients,
            fit_current=fit_current,
            window=stage,
            noise=noise,
            initial=initial,
            current_added_mass=current_added_mass,
            substeps=substeps,
        )
        for stage in _ladder(window, log.sample_time)
    ]
    problem = problems[-1]
    if not np.all(np.isfinite(problems[0].residual(problems[0].start()))):
        raise LogError(
            f"{log.source}: the torque replay with the initial parameters diverges; "
            "give initial coefficients closer to the robot's"
        )
    clock = time.perf_counter()
    solution = continuation(problems, max_iterations=max_iterations)
    seconds = time.perf_counter() - clock
    z, jac, residual = solution.z, solution.jacobian, solution.residual
    dof = max(residual.size - problem.size, 1)
    scale = math.sqrt(float(residual @ residual) / dof)
    reduced = reduced_jacobian(problem, jac)
    _, sigma, vt = svd(reduced, full_matrices=False)
    with np.errstate(divide="ignore"):
        inverse = np.where(sigma > sigma[0] * 1e-12, 1.0 / sigma, np.inf)
    # std of each global unknown: s * sqrt(sum_k (v_ki / sigma_k)^2)
    std = scale * np.sqrt(np.sum((vt * inverse[:, None]) ** 2, axis=0))
    fitted = problem.params(z)
    estimates = []
    for i, name in enumerate(problem.global_names):
        if i < len(problem.names):
            value, initial_value = getattr(fitted, name), getattr(problem.initial, name)
            low, high = value * math.exp(-Z_95 * std[i]), value * math.exp(Z_95 * std[i])
            half = math.sinh(Z_95 * std[i]) if np.isfinite(std[i]) else math.inf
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
    rms = _channel_rms(problem, errors)
    stds = {
        "joint_angles": problem.noise.joint_angle,
        "joint_rates": problem.noise.joint_rate,
        "heading": problem.noise.heading,
        "position": problem.noise.position,
    }
    return Identification(
        estimates=tuple(estimates),
        params=fitted,
        singular_values=sigma,
        singular_vectors=vt,
        names=problem.global_names,
        poorly_determined=directions,
        residual_rms=rms,
        normalised_rms={name: rms[name] / stds[name] for name in CHANNELS},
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
        time=log.time[1:],
        measured=problem.measured,
        fitted=problem.measured + errors,
        window_starts=log.time[problem.windows.starts],
        source=log.source,
        current_added_mass=current_added_mass,
    )
