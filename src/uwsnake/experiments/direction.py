"""Scenario builders, keys, metrics and figures of the direction controllers and LOS guidance.

Controllers (scenario key ``controller``):

* ``"orientation_l1"``: :class:`~uwsnake.control.orientation.OrientationL1Controller` (paper
  Sec. 3.2) around the joint L1 controller built from the ``l1.*`` keys, with the heading
  schedule ``orientation.schedule_times`` / ``orientation.schedule_headings`` (Figs. 7-8);
* ``"heading_p"``: :class:`~uwsnake.control.heading.HeadingController` (Sec. 4.2) around the
  joint controller ``heading.joint`` (``"pd"`` or ``"l1"``), same schedule;
* ``"los"``: :class:`~uwsnake.references.guidance.GuidedController`, (I)LOS guidance (``los.*``) giving
  the heading reference of the direction controller ``los.direction``.

Metrics (:func:`window_metrics`, :func:`los_metrics`) and figures (:func:`direction_figures`)
for the run directory; :func:`extra_metrics` and :func:`direction_figures` dispatch on the
scenario.

LOS defaults (``los.lookahead = 1.0`` m, ``los.sigma = 0.05``), chosen on the full model in the
``los-straight-current`` set-up (gait A = pi/8, omega = 0.6 pi: 0.20 m/s through the water;
0.1 m/s current along y; start 1 m off the path; orientation L1 direction control): the
cross-track error's one-period running mean settles into +-0.05 m in 51 s (Delta = 1,
sigma = 0.05, no overshoot), 59 s (sigma = 0.1, 0.11 m overshoot), 63 s (0.2, 0.27 m), 70 s
(0.3); Delta = 1.5 / 2 m: 80-93 s / 105-138 s. Plain LOS (sigma = 0) keeps a steady offset of
0.61 m (Delta = 1), 0.91 m (1.5), 1.22 m (2), i.e. ~ Delta tan(crab angle).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from uwsnake.control.heading import DEFAULT_GAMMA_MAX, DEFAULT_HEADING_GAIN, HeadingController
from uwsnake.control.joint_l1 import JointL1Controller
from uwsnake.control.orientation import (
    BIAS_FORMS,
    DEFAULT_ETA1,
    DEFAULT_ETA2,
    INJECTIONS,
    HeadingSchedule,
    OrientationL1Controller,
)
from uwsnake.references.guidance import GuidedController, StraightLineLOS, WaypointLOS
from uwsnake.experiments.builders import CONTROLLERS, RunSetup, register_controller
from uwsnake.experiments.schema import Key, ScenarioError, register
from uwsnake.sim.result import Result

__all__ = [
    "direction_figures",
    "extra_metrics",
    "gait_period",
    "los_metrics",
    "running_mean",
    "settling_time",
    "window_metrics",
]

#: Default settling band: 5 % of the heading step (heading) or 0.05 m (cross-track error).
SETTLING_FRACTION = 0.05
CROSS_TRACK_BAND = 0.05


# -- builders ---------------------------------------------------------------------------------


def _schedule(scenario, setup: RunSetup) -> None:
    try:
        schedule = HeadingSchedule(
            setup.reference,
            scenario["orientation.schedule_times"],
            scenario["orientation.schedule_headings"],
        )
    except ValueError as error:
        raise ScenarioError(f"orientation.schedule_*: {error}") from None
    # The simulator copies a tabulated reference's ``heading`` as one value for the whole run
    # (it does not index it per sample), so hand it the per-call generator until it does; the
    # schedule's own ``tabulate`` gives one heading per sample.
    setup.reference = schedule


def _orientation(scenario, setup: RunSetup) -> OrientationL1Controller:
    joint = CONTROLLERS["l1"](scenario, setup)
    if not isinstance(joint, JointL1Controller):  # pragma: no cover - registry misuse
        raise ScenarioError("orientation_l1 needs the joint L1 controller 'l1'")
    num, den = scenario["orientation.kappa_num"], scenario["orientation.kappa_den"]
    if (num is None) != (den is None):
        raise ScenarioError("orientation.kappa_num and orientation.kappa_den go together")
    kappa = None if num is None else (num, den)
    if kappa is not None and scenario.explicit & {"orientation.eta1", "orientation.eta2"}:
        raise ScenarioError("give orientation.kappa_* or orientation.eta1/eta2, not both")
    try:
        return OrientationL1Controller(
            joint,
            eta1=None if kappa is not None else scenario["orientation.eta1"],
            eta2=None if kappa is not None else scenario["orientation.eta2"],
            beta=scenario["orientation.beta"],
            kappa=kappa,
            bias_form=scenario["orientation.bias_form"],
            injection=scenario["orientation.injection"],
            nu_max=scenario["orientation.nu_max"],
        )
    except ValueError as error:
        raise ScenarioError(f"orientation: {error}") from None


def _heading(scenario, setup: RunSetup) -> HeadingController:
    joint = CONTROLLERS[scenario["heading.joint"]](scenario, setup)
    try:
        return HeadingController(
            joint, gain=scenario["heading.gain"], gamma_max=scenario["heading.gamma_max"]
        )
    except ValueError as error:
        raise ScenarioError(f"heading: {error}") from None


def _add_hooks(scenario, setup: RunSetup) -> None:
    # per-scenario figures and metrics for the run directory
    setup.figures.append(lambda result: direction_figures(result, scenario))
    setup.metrics.append(lambda result: extra_metrics(result, scenario))


def _build_orientation(scenario, setup: RunSetup) -> OrientationL1Controller:
    controller = _orientation(scenario, setup)
    _schedule(scenario, setup)
    _add_hooks(scenario, setup)
    return controller


def _build_heading(scenario, setup: RunSetup) -> HeadingController:
    controller = _heading(scenario, setup)
    _schedule(scenario, setup)
    _add_hooks(scenario, setup)
    return controller


def _build_los(scenario, setup: RunSetup) -> GuidedController:
    build = {"orientation_l1": _orientation, "heading_p": _heading}[scenario["los.direction"]]
    direction = build(scenario, setup)
    try:
        if scenario["los.path"] == "straight":
            guidance = StraightLineLOS(scenario["los.lookahead"], scenario["los.sigma"])
        else:
            xs, ys = scenario["los.waypoints_x"], scenario["los.waypoints_y"]
            if xs is None or ys is None or len(xs) != len(ys):
                raise ValueError("los.waypoints_x and los.waypoints_y must have equal lengths")
            guidance = WaypointLOS(
                np.column_stack([xs, ys]),
                scenario["los.lookahead"],
                scenario["los.sigma"],
                scenario["los.acceptance_radius"],
            )
    except ValueError as error:
        raise ScenarioError(f"los: {error}") from None
    _add_hooks(scenario, setup)
    return GuidedController(direction, guidance)


register_controller("orientation_l1", _build_orientation, joint=False)
register_controller("heading_p", _build_heading, joint=False)
register_controller("los", _build_los, joint=False)

register(
    Key("orientation.eta1", "float", DEFAULT_ETA1, "1/s^2", "nu-dynamics gain eta1 (Sec. 3.2)",
        positive=True),
    Key("orientation.eta2", "float", DEFAULT_ETA2, "s", "heading filter time constant eta2",
        positive=True),
    Key("orientation.beta", "vector", None, "-", "bias direction beta (n - 1); default e"),
    Key("orientation.kappa_num", "vector", None, "-", "numerator of kappa(s) (instead of eta)"),
    Key("orientation.kappa_den", "vector", None, "-", "denominator of kappa(s)"),
    Key("orientation.bias_form", "str", "dynamic", "-", "nu-law: dynamic (Sec. 3.2) or static "
        "(eq. 10)", choices=BIAS_FORMS),
    Key("orientation.injection", "str", "closed_loop", "-", "bias torque: closed_loop "
        "(J1 H_m^-1 beta nu) or paper (eq. 8/9)", choices=INJECTIONS),
    Key("orientation.nu_max", "float", None, "rad", "clip |nu| (default: none)", positive=True),
    Key("orientation.schedule_times", "vector", [], "s", "instants where varphi_0 switches"),
    Key("orientation.schedule_headings", "vector", [0.0], "rad",
        "varphi_0 before, between and after the switching instants"),
    Key("heading.gain", "float", DEFAULT_HEADING_GAIN, "rad/rad", "K_phi of gamma = K_phi "
        "(varphi - varphi_ref) (Sec. 4.2)", positive=True),
    Key("heading.gamma_max", "float", DEFAULT_GAMMA_MAX, "rad", "clip |gamma|", positive=True),
    Key("heading.joint", "str", "pd", "-", "joint controller under the heading law",
        choices=("pd", "l1")),
    Key("los.direction", "str", "orientation_l1", "-", "direction controller under LOS",
        choices=("orientation_l1", "heading_p")),
    Key("los.path", "str", "straight", "-", "straight: the x axis; waypoints: los.waypoints_*",
        choices=("straight", "waypoints")),
    Key("los.lookahead", "float", 1.0, "m", "look-ahead distance Delta", positive=True),
    Key("los.sigma", "float", 0.05, "-", "integral gain sigma (0: plain LOS)", minimum=0.0),
    Key("los.acceptance_radius", "float", 1.0, "m", "circle of acceptance R", positive=True),
    Key("los.waypoints_x", "vector", None, "m", "waypoint x coordinates"),
    Key("los.waypoints_y", "vector", None, "m", "waypoint y coordinates"),
)  # fmt: skip


# -- metrics ----------------------------------------------------------------------------------


def gait_period(result: Result) -> float:
    """Return the gait period [s]: the dominant period of the first joint's reference."""
    ref = None if result.joint_references is None else result.joint_references[:, 0]
    if ref is None or result.time.size < 4 or np.ptp(ref) == 0:
        raise ValueError("the run has no oscillating joint reference to take a period from")
    values = ref - ref.mean()
    spectrum = np.abs(np.fft.rfft(values))
    freqs = np.fft.rfftfreq(values.size, result.sample_time)
    k = int(np.argmax(spectrum[1:])) + 1
    return float(1.0 / freqs[k])


def running_mean(time: np.ndarray, values: np.ndarray, period: float) -> np.ndarray:
    """Centred moving average over ``round(period / dt)`` samples; NaN where incomplete."""
    dt = float(np.median(np.diff(time)))
    window = max(1, round(period / dt))
    out = np.full(values.shape, np.nan)
    if window > values.size:
        return out
    csum = np.concatenate([[0.0], np.cumsum(values)])
    mean = (csum[window:] - csum[:-window]) / window
    start = (window - 1) // 2
    out[start : start + mean.size] = mean
    return out


def settling_time(
    time: np.ndarray, values: np.ndarray, target: float, band: float, t_start: float, t_end: float
) -> float:
    """Time after ``t_start`` [s] from which ``|values - target| <= band`` up to ``t_end``.

    NaN samples (e.g. the ends of a running mean) are ignored; ``inf`` if never settled.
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
        ``window{k}_heading_oscillation`` (max |varphi - its one-period running mean|) [rad],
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
    mean = running_mean(t, heading, period)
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
        metrics[f"window{k}_heading_oscillation"] = float(np.nanmax(deviation))
        metrics[f"window{k}_rms_torque"] = float(np.sqrt(np.mean(result.torques[half] ** 2)))
        if math.isfinite(target):
            band = fraction * abs(target - previous)
            if band > 0:
                metrics[f"window{k}_settling_time"] = settling_time(
                    t, mean, target, band, start, end - 0.5 * period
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
    mean = running_mean(t, e, period)
    steady = t >= t[-1] - steady_fraction * (t[-1] - t[0])
    displacement = result.cm_position[steady][-1] - result.cm_position[steady][0]
    span = float(t[steady][-1] - t[steady][0])
    metrics = {
        "cross_track_settling_time": settling_time(
            t, mean, 0.0, band, float(t[0]), float(t[-1]) - 0.5 * period
        ),
        "cross_track_steady_mean": float(e[steady].mean()),
        "cross_track_steady_oscillation": float(np.nanmax(np.abs(e - mean)[steady])),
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


def extra_metrics(result: Result, scenario) -> dict[str, float]:
    """The scenario-specific metrics for ``summary.json`` (see the module docstring)."""
    period = 2.0 * math.pi / scenario["gait.frequency"]
    if scenario["controller"] == "los":
        angle = 0.0 if scenario["los.path"] == "straight" else None
        return los_metrics(result, period=period, path_angle=angle)
    if scenario["controller"] in ("orientation_l1", "heading_p"):
        return window_metrics(result, scenario["orientation.schedule_times"], period=period)
    return {}


# -- figures ----------------------------------------------------------------------------------


def direction_figures(result: Result, scenario) -> dict:
    """Figures for the run directory of a direction-control or LOS scenario.

    Returns
    -------
    dict of str to Figure
        ``"trajectory"`` (CM path, body every 23 s, head marked; the path and waypoints for
        LOS), ``"heading"`` (heading, varphi_0 or the LOS heading reference, running mean over
        one gait period) and ``"cm_velocity"``; LOS runs add ``"cross_track_error"``. Empty
        for other controllers.
    """
    from uwsnake.plots import figures as plots

    if scenario["controller"] not in ("orientation_l1", "heading_p", "los"):
        return {}
    period = 2.0 * math.pi / scenario["gait.frequency"]
    shown = result
    if "heading_ref" in result.signals:
        shown = dataclasses.replace(
            result, heading_references=result.signals["heading_ref"][:, 0].copy()
        )
    figures = {
        "trajectory": plots.plot_trajectory(result, body_every=23.0),
        "heading": plots.plot_heading(shown, running_mean_period=period),
        "cm_velocity": plots.plot_cm_velocity(result),
    }
    if scenario["controller"] == "los":
        ax = figures["trajectory"].axes[0]
        if scenario["los.path"] == "straight":
            ax.axhline(0.0, color="k", linestyle="--", linewidth=1.0, label="path", gid="path")
        else:
            xs, ys = scenario["los.waypoints_x"], scenario["los.waypoints_y"]
            ax.plot(xs, ys, "k--s", linewidth=1.0, markersize=4, label="path", gid="path")
        figures["cross_track_error"] = _cross_track_figure(result, period)
    return figures


def _cross_track_figure(result: Result, period: float):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.2, 3.0), layout="constrained")
    ax = fig.subplots()
    e = result.signals["cross_track_error"][:, 0]
    ax.plot(result.time, e, color="C0", linewidth=1.2, label="cross-track error")
    ax.plot(
        result.time,
        running_mean(result.time, e, period),
        color="C2",
        linewidth=1.6,
        label=f"running mean ({period:.3g} s)",
    )
    ax.axhline(0.0, color="k", linestyle="--", linewidth=1.0)
    ax.set_xlabel("time $t$ [s]")
    ax.set_ylabel("$e$ [m]")
    ax.set_title("Cross-track error", fontsize=11, loc="left")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.legend(fontsize=9, frameon=False)
    return fig
