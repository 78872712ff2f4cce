"""Direction and path-following metrics: heading windows, cross-track error, settling.

:func:`window_metrics` measures each constant-heading window of a heading schedule (paper
Sec. 4.1, Figs. 7-8), :func:`los_metrics` the cross-track error of a LOS run; both average over
one gait period (:func:`running_mean`, :func:`gait_period`) so the undulation does not count as
error, and :func:`settling_time` says when that mean enters its band for good.
"""

from __future__ import annotations

import math

import numpy as np

from uwsnake.deprecation import keyword_only_after
from uwsnake.sim.result import Result

__all__ = [
    "CROSS_TRACK_BAND",
    "SETTLING_FRACTION",
    "gait_period",
    "los_metrics",
    "running_mean",
    "settling_time",
    "window_metrics",
]

#: Default settling band: 5 % of the heading step (heading) or 0.05 m (cross-track error).
SETTLING_FRACTION = 0.05
CROSS_TRACK_BAND = 0.05


def gait_period(result: Result) -> float:
    """Return the gait period [s]: the dominant period of the first joint's reference.

    Parameters
    ----------
    result : ~uwsnake.sim.result.Result
        A run that logs oscillating joint references (at least four samples).

    Returns
    -------
    float
        The period [s] of the largest non-zero FFT peak of joint 1's reference.
    """
    ref = None if result.joint_references is None else result.joint_references[:, 0]
    if ref is None or result.time.size < 4 or np.ptp(ref) == 0:
        raise ValueError("the run has no oscillating joint reference to take a period from")
    values = ref - ref.mean()
    spectrum = np.abs(np.fft.rfft(values))
    freqs = np.fft.rfftfreq(values.size, result.sample_time)
    k = int(np.argmax(spectrum[1:])) + 1
    return float(1.0 / freqs[k])


def _largest(values: np.ndarray) -> float:
    """The largest finite-or-inf entry of ``values``, ignoring NaN; NaN if there is none.

    (``np.nanmax`` warns on an all-NaN slice: the ends of a running mean, a diverged run.)
    """
    kept = values[~np.isnan(values)]
    return float(kept.max()) if kept.size else math.nan


@keyword_only_after
@np.errstate(over="ignore", invalid="ignore")  # a diverged run's sums: inf or NaN, quietly
def running_mean(time: np.ndarray, values: np.ndarray, *, period: float) -> np.ndarray:
    """Centred moving average over ``round(period / dt)`` samples; NaN where incomplete.

    All NaN when the run is shorter than the window (or holds fewer than two samples, as a
    run that diverged in its first interval does).

    Parameters
    ----------
    time : numpy.ndarray
        Sample times [s], shape (N,), uniformly spaced (``dt`` is their median step).
    values : numpy.ndarray
        The signal, shape (N,).
    period : float
        Averaging window [s] (a gait period, :func:`gait_period`).

    Returns
    -------
    numpy.ndarray
        The running mean, shape (N,); NaN where the window does not fit.
    """
    out = np.full(values.shape, np.nan)
    if time.size < 2:
        return out
    dt = float(np.median(np.diff(time)))
    window = max(1, round(period / dt)) if dt > 0 and math.isfinite(period / dt) else 0
    if window == 0 or window > values.size:
        return out
    csum = np.concatenate([[0.0], np.cumsum(values)])
    mean = (csum[window:] - csum[:-window]) / window
    start = (window - 1) // 2
    out[start : start + mean.size] = mean
    return out


def settling_time(
    time: np.ndarray,
    values: np.ndarray,
    *,
    target: float,
    band: float,
    t_start: float,
    t_end: float,
) -> float:
    """Time after ``t_start`` [s] from which ``|values - target| <= band`` up to ``t_end``.

    NaN samples (e.g. the ends of a running mean) are ignored; ``inf`` if never settled.

    Parameters
    ----------
    time : numpy.ndarray
        Sample times [s], shape (N,).
    values : numpy.ndarray
        The signal, shape (N,), in the units of ``target``.
    target : float
        The value to settle at.
    band : float
        Half-width of the settling band, in the units of ``values``.
    t_start, t_end : float
        The window ``[t_start, t_end)`` [s] searched.

    Returns
    -------
    float
        Settling time [s] after ``t_start``: 0 if always inside, ``inf`` if outside at the
        last sample, NaN if the window holds no finite sample.
    """
    mask = (time >= t_start - 1e-9) & (time < t_end) & np.isfinite(values)
    tt, vv = time[mask], values[mask]
    if tt.size == 0:
        return math.nan
    outside = np.flatnonzero(np.abs(vv - target) > band)
    if outside.size == 0:
        return 0.0
    if outside[-1] == tt.size - 1:
        return math.inf
    return float(tt[outside[-1] + 1] - t_start)


def window_metrics(
    result: Result,
    times,
    *,
    period: float | None = None,
    fraction: float = SETTLING_FRACTION,
) -> dict[str, float]:
    """Heading metrics of each constant-``varphi_0`` window of a heading schedule.

    The windows are ``[t0, times[0]), [times[0], times[1]), ..., [times[-1], t_end]``;
    ``k = 0, 1, ...`` numbers them.

    Parameters
    ----------
    result : Result
        The run (with ``heading_references``).
    times : sequence of float
        Switching instants of ``varphi_0`` [s].
    period : float, optional
        Gait period [s] for the running mean (default :func:`gait_period`).
    fraction : float
        Settling band as a fraction of the heading step.

    Returns
    -------
    dict
        Per window k, over its second half: ``window{k}_mean_heading`` [rad],
        ``window{k}_heading_error`` (mean heading - varphi_0) [rad],
        ``window{k}_mean_forward_speed`` (net CM displacement / time) [m/s],
        ``window{k}_heading_oscillation`` (max ``|varphi - its one-period running mean|``) [rad],
        ``window{k}_rms_torque`` [N m]; and, where varphi_0 steps (for window 0: where it
        differs from the initial heading), ``window{k}_settling_time`` [s]: from the switch
        until the one-period running mean of the heading stays within ``fraction |step|`` of
        varphi_0 (``inf``: never within the window).
    """
    period = gait_period(result) if period is None else float(period)
    t, heading = result.time, result.heading
    refs = result.heading_references
    if refs is None:
        refs = np.full(t.shape, np.nan)
    mean = running_mean(t, heading, period=period)
    edges = [float(t[0]), *[float(v) for v in times], float(t[-1]) + 1e-9]
    metrics: dict[str, float] = {"heading_running_mean_period": period}
    previous = float(heading[0])  # window 0 settles from the initial heading
    for k in range(len(edges) - 1):
        start, end = edges[k], edges[k + 1]
        inside = (t >= start - 1e-9) & (t < end)
        half = inside & (t >= 0.5 * (start + end))
        if not np.any(half):
            continue
        target = float(refs[inside][0])
        position = result.cm_position[half]
        span = float(t[half][-1] - t[half][0])
        displacement = position[-1] - position[0]
        metrics[f"window{k}_heading_ref"] = target
        metrics[f"window{k}_mean_heading"] = float(heading[half].mean())
        metrics[f"window{k}_heading_error"] = float(heading[half].mean() - target)
        metrics[f"window{k}_mean_forward_speed"] = (
            float(np.hypot(*displacement) / span) if span > 0 else 0.0
        )
        deviation = np.abs(heading - mean)[half]
        metrics[f"window{k}_heading_oscillation"] = _largest(deviation)
        with np.errstate(over="ignore"):  # a diverged run's torques: inf, quietly
            metrics[f"window{k}_rms_torque"] = float(np.sqrt(np.mean(result.torques[half] ** 2)))
        if math.isfinite(target):
            band = fraction * abs(target - previous)
            if band > 0:
                metrics[f"window{k}_settling_time"] = settling_time(
                    t, mean, target=target, band=band, t_start=start, t_end=end - 0.5 * period
                )
        previous = target
    return metrics


def los_metrics(
    result: Result,
    *,
    period: float | None = None,
    band: float = CROSS_TRACK_BAND,
    steady_fraction: float = 0.25,
    path_angle: float | None = 0.0,
) -> dict[str, float]:
    """Cross-track error metrics of a LOS run (signal ``cross_track_error``).

    Parameters
    ----------
    result : Result
        The run.
    period : float, optional
        Gait period [s] for the running mean (default :func:`gait_period`).
    band : float
        Settling band [m].
    steady_fraction : float
        The steady window is the last ``steady_fraction`` of the run.
    path_angle : float, optional
        Direction of the path in the steady window [rad] (0 for the x axis); None: report the
        net speed instead of the along-path speed.

    Returns
    -------
    dict
        ``cross_track_settling_time`` [s] (the one-period running mean of the cross-track error
        stays within ``band`` of 0 from then on; ``inf`` if not within the run),
        ``cross_track_steady_mean`` and ``cross_track_steady_oscillation`` (max deviation from
        the running mean) [m] over the steady window, ``cross_track_max`` [m], and
        ``mean_along_path_speed`` (or ``mean_speed``) [m/s] over the steady window, and, for
        waypoint runs, ``waypoint{j}_time`` [s]: when the circle of acceptance of waypoint j
        (j >= 1) was reached.
    """
    if "cross_track_error" not in result.signals:
        raise ValueError("the run has no 'cross_track_error' signal (not a LOS run)")
    period = gait_period(result) if period is None else float(period)
    t = result.time
    e = result.signals["cross_track_error"][:, 0]
    mean = running_mean(t, e, period=period)
    steady = t >= t[-1] - steady_fraction * (t[-1] - t[0])
    displacement = result.cm_position[steady][-1] - result.cm_position[steady][0]
    span = float(t[steady][-1] - t[steady][0])
    metrics = {
        "cross_track_settling_time": settling_time(
            t, mean, target=0.0, band=band, t_start=float(t[0]), t_end=float(t[-1]) - 0.5 * period
        ),
        "cross_track_steady_mean": float(e[steady].mean()),
        "cross_track_steady_oscillation": _largest(np.abs(e - mean)[steady]),
        "cross_track_max": float(np.max(np.abs(e))),
    }
    if "segment" in result.signals:
        segment = result.signals["segment"][:, 0]
        for index in np.flatnonzero(np.diff(segment) > 0) + 1:
            reached = int(math.ceil(segment[index]))  # waypoint index (+0.5: the last one)
            metrics[f"waypoint{reached}_time"] = float(t[index])
    if span > 0 and path_angle is not None:
        along = displacement @ np.array([math.cos(path_angle), math.sin(path_angle)])
        metrics["mean_along_path_speed"] = float(along / span)
    elif span > 0:
        metrics["mean_speed"] = float(np.hypot(*displacement) / span)
    return metrics
