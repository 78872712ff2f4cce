"""The measured channels of a logged run, loaded and checked before a fit.

A log gives, at every sample ``t_k = t_0 + k T``: the joint angles and rates (encoders), the
applied joint torques (held over ``[t_k, t_{k+1})``), the heading and the CM position. The CM
velocity and the heading rate are not used: they are estimated (``uwsnake.identification
.replay``). The checks catch what makes a fit meaningless, each as a :class:`LogError`
naming the file and the problem: too few samples, non-finite rows, a torque that never
moves the robot, non-uniform time, and values in the wrong unit (a factor of 1000).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uwsnake.io.load import load_run
from uwsnake.models.layout import StateLayout
from uwsnake.params import SnakeParams
from uwsnake.sim.result import Result
from uwsnake.validation import check_real

__all__ = [
    "CHANNELS",
    "LIMITS",
    "LogError",
    "MeasuredLog",
    "NoiseLevels",
    "checked_log",
    "load_log",
    "log_from_result",
]

#: The channel groups compared by the fit, in the order of the residual vector.
CHANNELS = ("joint_angles", "joint_rates", "heading", "position")


@dataclass(frozen=True)
class _Limits:
    """The plausibility bounds of :func:`_check_units` (SI units, a snake robot's scale)."""

    #: Largest joint angle [rad]: two neighbouring links cannot fold through each other.
    joint_angle: float = math.pi
    #: Largest joint rate [rad/s].
    joint_rate: float = 50.0
    #: Largest CM speed from the logged positions [m/s].
    speed: float = 5.0
    #: Largest heading rate from the logged heading [rad/s].
    heading_rate: float = 20.0
    #: Largest joint torque [N m].
    torque: float = 200.0
    #: The logged joint rates and the derivative of the logged angles agree within this factor.
    rate_ratio: float = 5.0
    #: Below this RMS joint torque [N m] the log holds no excitation.
    excitation: float = 1e-3


#: The bounds the checks use (:class:`_Limits`).
LIMITS = _Limits()


class LogError(ValueError):
    """A log cannot be identified from; the message names the file (or source) and the problem."""


@dataclass(frozen=True)
class NoiseLevels:
    """Standard deviations of the sensor noise; the fit weights each channel by their inverse.

    Parameters
    ----------
    joint_angle : float
        Joint-angle encoders [rad].
    joint_rate : float
        Joint-rate readings [rad/s].
    heading : float
        Heading (compass or IMU) [rad].
    position : float
        CM position, each axis [m].
    """

    joint_angle: float = 0.005
    joint_rate: float = 0.05
    heading: float = 0.01
    position: float = 0.005

    def __post_init__(self) -> None:
        units = {"joint_angle": "rad", "joint_rate": "rad/s", "heading": "rad", "position": "m"}
        for name, unit in units.items():
            value = check_real(f"noise.{name}", getattr(self, name), positive=True, unit=unit)
            object.__setattr__(self, name, value)

    def channel_weights(self, n_joints: int) -> np.ndarray:
        """Weights ``1 / std`` of one sample's residual ``[phi, dphi, heading, p_x, p_y]``.

        Parameters
        ----------
        n_joints : int
            Number of joints n - 1.

        Returns
        -------
        ndarray, shape (2n + 1,)
            Per channel [1/rad, s/rad, 1/rad, 1/m, 1/m].
        """
        return np.concatenate(
            [
                np.full(n_joints, 1.0 / self.joint_angle),
                np.full(n_joints, 1.0 / self.joint_rate),
                [1.0 / self.heading],
                np.full(2, 1.0 / self.position),
            ]
        )


@dataclass(frozen=True)
class MeasuredLog:
    """The channels of one logged run that the fit uses (validated by :func:`log_from_result`).

    Attributes
    ----------
    time : ndarray, shape (N,)
        Sample instants [s], uniform.
    sample_time : float
        T [s].
    joint_angles, joint_rates : ndarray, shape (N, n - 1)
        [rad], [rad/s].
    heading : ndarray, shape (N,)
        [rad], continuous (not wrapped).
    position : ndarray, shape (N, 2)
        CM position [m].
    torques : ndarray, shape (N, n - 1)
        Joint torques held from ``t_k`` to ``t_{k+1}`` [N m].
    params : SnakeParams
        The parameters the log records: the robot's geometry and mass (known) and the nominal
        coefficients (the fit's default starting point).
    source : str
        Where the log came from (a file name), for messages.
    has_pose : bool
        Whether the heading and the CM position were measured. Without them (encoders and
        torques only) ``heading`` and ``position`` are zeros and the fit compares the joint
        channels alone.
    """

    time: np.ndarray
    sample_time: float
    joint_angles: np.ndarray
    joint_rates: np.ndarray
    heading: np.ndarray
    position: np.ndarray
    torques: np.ndarray
    params: SnakeParams
    source: str
    has_pose: bool = True

    @property
    def n_links(self) -> int:
        """Number of links n."""
        return self.params.n_links

    @property
    def n_samples(self) -> int:
        """Number of samples N."""
        return self.time.size

    @property
    def duration(self) -> float:
        """``t_{N-1} - t_0`` [s]."""
        return float(self.time[-1] - self.time[0])

    def measurements(self) -> np.ndarray:
        """The measured channels per sample, ``[phi, dphi, heading, p_x, p_y]``.

        Returns
        -------
        ndarray, shape (N, 2n + 1)
            [rad, rad/s, rad, m, m]; a new array.
        """
        return np.hstack(
            [self.joint_angles, self.joint_rates, self.heading[:, None], self.position]
        )


def _fail(source: str, problem: str) -> None:
    raise LogError(f"{source}: {problem}")


def _check_finite(source: str, time: np.ndarray, named: dict[str, np.ndarray]) -> None:
    for name, values in named.items():
        rows = np.flatnonzero(~np.all(np.isfinite(values.reshape(len(values), -1)), axis=1))
        if rows.size:
            shown = ", ".join(f"{time[r]:.6g}" for r in rows[:5]) + (
                " ..." if rows.size > 5 else ""
            )
            _fail(
                source,
                f"{rows.size} row(s) with NaN or infinite {name} (at t = {shown} s); "
                "remove or repair them before identifying",
            )


def _check_time(source: str, time: np.ndarray, sample_time: float, min_duration: float) -> None:
    if time.size < 3:
        _fail(source, f"only {time.size} sample(s); identification needs at least 3")
    steps = np.diff(time)
    if not np.allclose(steps, sample_time, rtol=1e-6, atol=1e-9 * sample_time):
        worst = steps[np.argmax(np.abs(steps - sample_time))]
        _fail(
            source,
            f"time column is not sampled uniformly at sample_time={sample_time:.6g} s "
            f"(a step of {worst:.6g} s; times in ms, or dropped samples?)",
        )
    duration = float(time[-1] - time[0])
    if duration < min_duration:
        _fail(
            source,
            f"log too short: {time.size} samples, {duration:.6g} s; identification needs at "
            f"least {min_duration:.6g} s (two fitting windows)",
        )


def _check_units(
    source: str,
    sample_time: float,
    angles: np.ndarray,
    rates: np.ndarray,
    heading: np.ndarray,
    position: np.ndarray,
    torques: np.ndarray,
) -> None:
    """Implausible ranges: a channel logged in mrad, mm or mN m instead of SI units."""
    limit = LIMITS
    largest = float(np.max(np.abs(angles)))
    if largest > limit.joint_angle:
        _fail(
            source,
            f"joint angles reach {largest:.6g} rad; valid: |phi| <= pi "
            "(angles in mrad or degrees instead of rad?)",
        )
    largest = float(np.max(np.abs(rates)))
    if largest > limit.joint_rate:
        _fail(
            source,
            f"joint rates reach {largest:.6g} rad/s; valid: <= {limit.joint_rate:g} rad/s "
            "(rates in mrad/s or deg/s instead of rad/s?)",
        )
    lag = min(max(1, round(0.1 / sample_time)), len(angles) - 1)  # 0.1 s: averages the noise
    derivative = np.sqrt(np.mean((angles[lag:] - angles[:-lag]) ** 2)) / (lag * sample_time)
    logged = np.sqrt(np.mean(rates**2))
    if derivative > 0 and logged > 0:
        ratio = logged / derivative
        if not 1.0 / limit.rate_ratio <= ratio <= limit.rate_ratio:
            _fail(
                source,
                f"the joint rates are {ratio:.3g} times the rate of change of the joint angles "
                f"(RMS {logged:.4g} vs {derivative:.4g} rad/s); valid: within a factor "
                f"{limit.rate_ratio:g} (a channel in the wrong unit?)",
            )
    speed = float(np.max(np.linalg.norm(np.diff(position, axis=0), axis=1))) / sample_time
    if speed > limit.speed:
        _fail(
            source,
            f"the CM position moves at up to {speed:.6g} m/s between samples; valid: <= "
            f"{limit.speed:g} m/s (positions in mm instead of m?)",
        )
    turn = float(np.max(np.abs(np.diff(heading)))) / sample_time
    if turn > limit.heading_rate:
        _fail(
            source,
            f"the heading changes at up to {turn:.6g} rad/s between samples; valid: <= "
            f"{limit.heading_rate:g} rad/s (heading in mrad or degrees, or wrapped?)",
        )
    largest = float(np.max(np.abs(torques)))
    if largest > limit.torque:
        _fail(
            source,
            f"joint torques reach {largest:.6g} N m; valid: <= {limit.torque:g} N m "
            "(torques in mN m instead of N m?)",
        )
    rms = float(np.sqrt(np.mean(torques**2)))
    if rms < limit.excitation:
        _fail(
            source,
            f"no excitation: the RMS joint torque is {rms:.3g} N m (< {limit.excitation:g}); "
            "the fluid coefficients cannot be identified from a robot that is not driven",
        )


def checked_log(
    source: str,
    *,
    time: np.ndarray,
    sample_time: float,
    joint_angles: np.ndarray,
    joint_rates: np.ndarray,
    heading: np.ndarray | None,
    position: np.ndarray | None,
    torques: np.ndarray,
    params: SnakeParams,
    min_duration: float = 2.0,
) -> MeasuredLog:
    """Check measured channels (shapes, finiteness, timing, units) and hold them as a log.

    Every reader (a run directory, a ROS 2 log) ends here, so each log meets the same checks.

    Parameters
    ----------
    source : str
        Named in the error messages (the file).
    time : array_like, shape (N,)
        Keyword-only, as the rest. Sample instants [s], uniform.
    sample_time : float
        T [s], the spacing of ``time``.
    joint_angles, joint_rates : array_like, shape (N, n - 1)
        Measured joint angles [rad] and rates [rad/s].
    heading : array_like, shape (N,) or None
        Heading [rad], continuous (not wrapped).
    position : array_like, shape (N, 2) or None
        CM position [m]. ``heading`` and ``position`` both None: a log without the pose
        (``has_pose`` False).
    torques : array_like, shape (N, n - 1)
        Joint torques held from ``t_k`` to ``t_{k+1}`` [N m].
    params : SnakeParams
        The robot's geometry and mass (known) and the nominal coefficients (the fit's
        default starting point).
    min_duration : float, optional
        Shortest log accepted [s] (default 2).

    Returns
    -------
    MeasuredLog
        The checked channels, ``has_pose`` False if neither pose channel is given.

    Raises
    ------
    LogError
        A ValueError naming ``source`` and the problem.
    """
    time = np.asarray(time, dtype=float)
    has_pose = heading is not None or position is not None
    if has_pose and (heading is None or position is None):
        _fail(source, "the pose needs both the heading and the CM position (or neither)")
    if not has_pose:
        heading, position = np.zeros(time.shape), np.zeros(time.shape + (2,))
    channels = {
        "joint angles": np.asarray(joint_angles, dtype=float),
        "joint rates": np.asarray(joint_rates, dtype=float),
        "heading": np.asarray(heading, dtype=float),
        "CM position": np.asarray(position, dtype=float),
        "torques": np.asarray(torques, dtype=float),
    }
    joints = params.n_links - 1
    widths = {"heading": None, "CM position": 2}
    for name, values in channels.items():
        width = widths.get(name, joints)
        shape = (time.size,) if width is None else (time.size, width)
        if values.shape != shape:
            _fail(
                source,
                f"{name}: shape {values.shape}; valid: {shape} (samples, joints of "
                f"n_links={joints + 1})",
            )
    _check_finite(source, time, {"time": time} | channels)
    _check_time(source, time, sample_time, min_duration)
    angles, rates, heading, position, torques = channels.values()
    _check_units(source, sample_time, angles, rates, heading, position, torques)
    return MeasuredLog(
        time=time,
        sample_time=float(sample_time),
        joint_angles=angles,
        joint_rates=rates,
        heading=heading,
        position=position.copy(),
        torques=torques.copy(),
        params=params,
        source=source,
        has_pose=has_pose,
    )


def _check_undisturbed(source: str, result: Result) -> None:
    """Refuse a run whose plant was driven by a disturbance it logs (``noise_*``)."""
    noise = result.signals.get("noise")
    if noise is None:
        return
    noise = np.asarray(noise, dtype=float)
    finite = noise[np.isfinite(noise)]
    if finite.size and np.max(np.abs(finite)) > 0.0:
        _fail(
            source,
            f"the joints are driven by a disturbance the model does not have (the logged "
            f"noise_* columns reach {np.max(np.abs(finite)):.3g}); a torque replay cannot "
            "reproduce them: identify from a run without it (disturbance.kind = none)",
        )


def log_from_result(
    result: Result, source: str = "result", *, min_duration: float = 2.0
) -> MeasuredLog:
    """Take the measured channels of a :class:`~uwsnake.sim.Result` and check them.

    Parameters
    ----------
    result : Result
        A run (simulated, or loaded by :func:`uwsnake.io.load.load_run`).
    source : str
        Named in the error messages (the file).
    min_duration : float
        Shortest log accepted [s] (keyword-only).

    Returns
    -------
    MeasuredLog
        The run's joint angles and rates, heading, CM position and torques, checked.

    Raises
    ------
    LogError
        A ValueError naming ``source`` and the problem.
    """
    layout = StateLayout(result.n_links)
    states = np.asarray(result.states, dtype=float)
    _check_undisturbed(source, result)
    return checked_log(
        source,
        time=result.time,
        sample_time=float(result.sample_time),
        joint_angles=layout.joint_angles(states),
        joint_rates=layout.joint_rates(states),
        heading=np.asarray(layout.heading(states)),  # (N,) for the (N, 2n + 4) states
        position=states[:, layout.position],
        torques=result.torques,
        params=result.params,
        min_duration=min_duration,
    )


def load_log(path: str | os.PathLike, *, min_duration: float = 2.0) -> MeasuredLog:
    """Load and check the run directory (or its ``timeseries.csv``) at ``path``.

    Parameters
    ----------
    path : str or PathLike
        A run directory written by ``uwsnake run`` (``timeseries.csv`` and ``summary.json``;
        columns in ``docs/results.md``), or the ``timeseries.csv`` inside one.
    min_duration : float
        Shortest log accepted [s] (keyword-only).

    Returns
    -------
    MeasuredLog
        The run's checked log, its source the ``timeseries.csv``.

    Raises
    ------
    LogError
        Naming the file and the problem (a missing or malformed file included).
    """
    path = Path(path)
    directory = path.parent if path.name == "timeseries.csv" else path
    csv = str(directory / "timeseries.csv")
    try:
        result = load_run(directory)
    except ValueError as error:
        raise LogError(str(error)) from None
    return log_from_result(result, csv, min_duration=min_duration)
