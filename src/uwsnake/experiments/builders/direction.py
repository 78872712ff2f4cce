"""Sections and builders of the direction controllers and LOS guidance, and their run outputs.

Controllers (scenario key ``controller``):

* ``"orientation_l1"``: :class:`~uwsnake.control.orientation.OrientationL1Controller` (paper
  Sec. 3.2) around the joint L1 controller built from the ``l1.*`` keys, with the heading
  schedule ``orientation.schedule_times`` / ``orientation.schedule_headings`` (Figs. 7-8);
* ``"heading_p"``: :class:`~uwsnake.control.heading.HeadingController` (Sec. 4.2) around the
  joint controller ``heading.joint`` (``"pd"`` or ``"l1"``), same schedule;
* ``"los"``: :class:`~uwsnake.control.guided.GuidedController`, (I)LOS guidance (``los.*``)
  giving the heading reference of the direction controller ``los.direction``.

Each adds the metrics (:func:`extra_metrics`: :mod:`uwsnake.analysis.direction`) and figures
(:func:`direction_figures`) of its run directory.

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
import typing
from dataclasses import dataclass
from functools import partial

import numpy as np

from uwsnake.analysis.direction import los_metrics, running_mean, window_metrics
from uwsnake.control.guided import GuidedController
from uwsnake.control.heading import DEFAULT_GAMMA_MAX, DEFAULT_HEADING_GAIN, HeadingController
from uwsnake.control.joint_l1 import JointL1Controller
from uwsnake.control.orientation import (
    BIAS_FORMS,
    DEFAULT_ETA1,
    DEFAULT_ETA2,
    INJECTIONS,
    OrientationL1Controller,
)
from uwsnake.experiments.builders.joint import DESIGN_KEYS, build_l1, build_pd, component_error
from uwsnake.experiments.parts import BuildContext, ControllerParts
from uwsnake.experiments.settings import ScenarioError, attributes_doc, setting
from uwsnake.references.guidance import StraightLineLOS, WaypointLOS
from uwsnake.references.heading import HeadingSchedule
from uwsnake.sim.result import Result
from uwsnake.validation import MAX_ANGLE

__all__ = [
    "HeadingConfig",
    "LOSConfig",
    "OrientationConfig",
    "build_heading",
    "build_los",
    "build_orientation",
    "direction_figures",
    "extra_metrics",
    "heading_wraps",
    "los_wraps",
    "orientation_wraps",
]


@dataclass(frozen=True)
class OrientationConfig:
    """``orientation.*``: the modified L1 controller's bias law and the heading schedule."""

    eta1: float = setting(
        DEFAULT_ETA1, "1/s^2", doc="nu-dynamics gain eta1 (Sec. 3.2)", positive=True
    )
    eta2: float = setting(
        DEFAULT_ETA2, "s", doc="heading filter time constant eta2", positive=True
    )
    beta: tuple[float, ...] | None = setting(
        None, "-", doc="bias direction beta (n - 1); default e"
    )
    kappa_num: tuple[float, ...] | None = setting(
        None, "-", doc="numerator of kappa(s) (instead of eta)"
    )
    kappa_den: tuple[float, ...] | None = setting(None, "-", doc="denominator of kappa(s)")
    bias_form: str = setting(
        "dynamic", "-", doc="nu-law: dynamic (Sec. 3.2) or static (eq. 10)", choices=BIAS_FORMS
    )
    injection: str = setting(
        "closed_loop",
        "-",
        doc="bias torque: closed_loop (J1 H_m^-1 beta nu) or paper (eq. 8/9)",
        choices=INJECTIONS,
    )
    nu_max: float | None = setting(None, "rad", doc="clip |nu| (default: none)", positive=True)
    schedule_times: tuple[float, ...] = setting((), "s", doc="instants where varphi_0 switches")
    schedule_headings: tuple[float, ...] = setting(
        (0.0,),
        "rad",
        doc="varphi_0 before, between and after the switching instants",
        minimum=-MAX_ANGLE,  # beyond, floats are too far apart to hold an angle
        maximum=MAX_ANGLE,
    )


OrientationConfig.__doc__ = (OrientationConfig.__doc__ or "") + attributes_doc(OrientationConfig)


@dataclass(frozen=True)
class HeadingConfig:
    """``heading.*``: the proportional heading law on the gait offset (Sec. 4.2)."""

    gain: float = setting(
        DEFAULT_HEADING_GAIN,
        "rad/rad",
        doc="K_phi of gamma = K_phi (varphi - varphi_ref) (Sec. 4.2)",
        positive=True,
    )
    gamma_max: float = setting(DEFAULT_GAMMA_MAX, "rad", doc="clip |gamma|", positive=True)
    joint: str = setting(
        "pd", "-", doc="joint controller under the heading law", choices=("pd", "l1")
    )


HeadingConfig.__doc__ = (HeadingConfig.__doc__ or "") + attributes_doc(HeadingConfig)


@dataclass(frozen=True)
class LOSConfig:
    """``los.*``: (I)LOS guidance (Kelasidi et al. 2014) and its path."""

    direction: str = setting(
        "orientation_l1",
        "-",
        doc="direction controller under LOS",
        choices=("orientation_l1", "heading_p"),
    )
    path: str = setting(
        "straight",
        "-",
        doc="straight: the x axis; waypoints: los.waypoints_*",
        choices=("straight", "waypoints"),
    )
    lookahead: float = setting(1.0, "m", doc="look-ahead distance Delta", positive=True)
    sigma: float = setting(0.05, "-", doc="integral gain sigma (0: plain LOS)", minimum=0.0)
    acceptance_radius: float = setting(1.0, "m", doc="circle of acceptance R", positive=True)
    waypoints_x: tuple[float, ...] | None = setting(None, "m", doc="waypoint x coordinates")
    waypoints_y: tuple[float, ...] | None = setting(None, "m", doc="waypoint y coordinates")


LOSConfig.__doc__ = (LOSConfig.__doc__ or "") + attributes_doc(LOSConfig)


#: The joint builders ``heading.joint`` chooses from.
_HEADING_JOINTS = {"pd": build_pd, "l1": build_l1}


def _schedule(scenario, gait) -> HeadingSchedule:
    config = scenario.orientation
    try:
        return HeadingSchedule(gait, config.schedule_times, headings=config.schedule_headings)
    except ValueError as error:
        keys = {"times": "orientation.schedule_times", "headings": "orientation.schedule_headings"}
        raise component_error(scenario, error, section="orientation", keys=keys) from None


#: Arguments of the orientation controller -> scenario keys.
_ORIENTATION_KEYS = {
    **{name: f"orientation.{name}" for name in ("eta1", "eta2", "beta", "bias_form", "nu_max")},
    "injection": "orientation.injection",
    "kappa": "orientation.kappa_num/kappa_den",
}


def _check_eta1(scenario, nominal, mu: float) -> None:
    # Sec. 3.2: mu^2 >= eta1; say which keys set mu (App. A: mu = (c_t + c_n) / (m + mu_n))
    eta1 = scenario.orientation.eta1
    if eta1 <= mu * mu:
        return
    inputs = ", ".join(
        f"robot.{name}={getattr(nominal, name):g}" for name in ("c_t", "c_n", "mass", "mu_n")
    )
    raise ScenarioError(
        f"orientation.eta1={eta1:g} needs mu^2 >= eta1 (Sec. 3.2), but mu^2 = {mu * mu:.4g} "
        f"1/s^2, where mu = (c_t + c_n) / (mass + mu_n) = {mu:.4g} 1/s (App. A) comes from "
        f"the design robot's {inputs}; lower orientation.eta1 to at most {mu * mu:.4g} or "
        "raise robot.c_t / robot.c_n"
    )


def _orientation(scenario, context: BuildContext) -> ControllerParts:
    joint = build_l1(scenario, context)
    config = scenario.orientation
    num, den = config.kappa_num, config.kappa_den
    if (num is None) != (den is None):
        raise ScenarioError("orientation.kappa_num and orientation.kappa_den go together")
    kappa = None if num is None else (num, den)
    both = sorted(scenario.explicit & {"orientation.eta1", "orientation.eta2"})
    if kappa is not None and both:
        raise ScenarioError(
            f"give orientation.kappa_* or orientation.eta1/eta2, not both (the scenario sets "
            f"{' and '.join(both)} as well as orientation.kappa_num/kappa_den)"
        )
    l1 = typing.cast(JointL1Controller, joint.controller)  # build_l1's
    if kappa is None:
        _check_eta1(scenario, context.nominal, l1.model.mu)
    joints = context.model.n_links - 1
    if config.beta is not None and len(config.beta) != joints:  # as plant.actuator_efficiency
        raise ScenarioError(
            f"orientation.beta={config.beta!r} has {len(config.beta)} entries; expected n - 1 = "
            f"{joints}"
        )
    try:
        controller = OrientationL1Controller(
            l1,
            eta1=None if kappa is not None else config.eta1,
            eta2=None if kappa is not None else config.eta2,
            beta=config.beta,
            kappa=kappa,
            bias_form=config.bias_form,
            injection=config.injection,
            nu_max=config.nu_max,
        )
    except ValueError as error:
        raise component_error(
            scenario,
            error,
            section="orientation",
            keys=_ORIENTATION_KEYS,
            feeds=("orientation.", "l1.", *DESIGN_KEYS),
        ) from None
    return dataclasses.replace(joint, controller=controller)


def _heading(scenario, context: BuildContext) -> ControllerParts:
    config = scenario.heading
    joint = _HEADING_JOINTS[config.joint](scenario, context)
    try:
        controller = HeadingController(
            joint.controller, gain=config.gain, gamma_max=config.gamma_max
        )
    except ValueError as error:
        keys = {"gain": "heading.gain", "gamma_max": "heading.gamma_max"}
        raise component_error(scenario, error, section="heading", keys=keys) from None
    return dataclasses.replace(joint, controller=controller)


def _run_outputs(scenario, parts: ControllerParts, **changes) -> ControllerParts:
    # the direction runs' figures and metrics for the run directory
    return dataclasses.replace(
        parts,
        figures=(*parts.figures, partial(direction_figures, scenario=scenario)),
        metrics=(*parts.metrics, partial(extra_metrics, scenario=scenario)),
        **changes,
    )


def build_orientation(scenario, context: BuildContext) -> ControllerParts:
    """Build ``controller = "orientation_l1"``: ``l1.*``, ``orientation.*`` and the schedule.

    Parameters
    ----------
    scenario : Scenario
        The scenario; the builder reads its own table.
    context : BuildContext
        The plant, the design robot, the gait and the disturbance built before it.

    Returns
    -------
    ControllerParts
        The orientation L1 controller, the heading schedule as its reference, and the
        direction figures and metrics (:func:`extra_metrics`).
    """
    parts = _orientation(scenario, context)
    return _run_outputs(scenario, parts, reference=_schedule(scenario, context.reference))


def build_heading(scenario, context: BuildContext) -> ControllerParts:
    """Build ``controller = "heading_p"``: ``heading.*`` and the ``orientation`` schedule.

    Parameters
    ----------
    scenario : Scenario
        The scenario; the builder reads its own table.
    context : BuildContext
        The plant, the design robot, the gait and the disturbance built before it.

    Returns
    -------
    ControllerParts
        The heading controller over its joint controller, the heading schedule as its
        reference, and the direction figures and metrics (:func:`extra_metrics`).
    """
    parts = _heading(scenario, context)
    return _run_outputs(scenario, parts, reference=_schedule(scenario, context.reference))


def build_los(scenario, context: BuildContext) -> ControllerParts:
    """Build ``controller = "los"``: ``los.*`` guidance over ``los.direction``.

    Parameters
    ----------
    scenario : Scenario
        The scenario; the builder reads its own table.
    context : BuildContext
        The plant, the design robot, the gait and the disturbance built before it.

    Returns
    -------
    ControllerParts
        The LOS-guided direction controller, and the direction figures and metrics
        (:func:`extra_metrics`).
    """
    config = scenario.los
    build = {"orientation_l1": _orientation, "heading_p": _heading}[config.direction]
    direction = build(scenario, context)
    xs, ys = config.waypoints_x, config.waypoints_y
    if config.path == "waypoints" and (xs is None or ys is None or len(xs) != len(ys)):
        raise ScenarioError(
            f"los.path='waypoints' needs los.waypoints_x={xs} and los.waypoints_y={ys} "
            "of equal lengths (>= 2)"
        )
    try:
        guidance: StraightLineLOS | WaypointLOS
        if config.path == "straight":
            guidance = StraightLineLOS(config.lookahead, config.sigma)
        else:
            guidance = WaypointLOS(
                np.column_stack([xs, ys]),
                config.lookahead,
                sigma=config.sigma,
                acceptance_radius=config.acceptance_radius,
            )
    except ValueError as error:
        keys = {name: f"los.{name}" for name in ("lookahead", "sigma", "acceptance_radius")}
        keys["waypoints"] = "los.waypoints_x/waypoints_y"
        raise component_error(scenario, error, section="los", keys=keys) from None
    controller = GuidedController(direction.controller, guidance)
    return _run_outputs(scenario, direction, controller=controller)


def orientation_wraps(scenario, outermost: bool) -> tuple[str, tuple[str, ...]]:
    """``orientation_l1`` wraps the joint L1 controller and reads no further table.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    outermost : bool
        Whether this controller is the run's ``controller`` (not wrapped itself).

    Returns
    -------
    tuple
        The wrapped controller's name and the further tables read.
    """
    return "l1", ()


def heading_wraps(scenario, outermost: bool) -> tuple[str, tuple[str, ...]]:
    """``heading_p`` wraps ``heading.joint``; outermost, it reads the ``orientation`` schedule.

    Under LOS (:func:`build_los`) the heading reference is the guidance law's, so the
    schedule is not read.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    outermost : bool
        Whether this controller is the run's ``controller`` (not wrapped itself).

    Returns
    -------
    tuple
        The wrapped controller's name and the further tables read.
    """
    return scenario.heading.joint, ("orientation",) if outermost else ()


def los_wraps(scenario, outermost: bool) -> tuple[str, tuple[str, ...]]:
    """``los`` wraps ``los.direction`` and reads no further table.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    outermost : bool
        Whether this controller is the run's ``controller`` (not wrapped itself).

    Returns
    -------
    tuple
        The wrapped controller's name and the further tables read.
    """
    return scenario.los.direction, ()


def extra_metrics(result: Result, scenario) -> dict[str, float]:
    """The scenario-specific metrics for ``summary.json``.

    LOS runs: :func:`~uwsnake.analysis.direction.los_metrics`; orientation and heading runs:
    :func:`~uwsnake.analysis.direction.window_metrics` of the heading schedule; both over one
    gait period. Empty for other controllers.

    Parameters
    ----------
    result : Result
        The run.
    scenario : Scenario
        The scenario.

    Returns
    -------
    dict of str to float
        The metrics of ``los_metrics`` or ``window_metrics`` by name; empty otherwise.
    """
    period = 2.0 * math.pi / scenario.gait.frequency
    if scenario.controller == "los":
        angle = 0.0 if scenario.los.path == "straight" else None
        return los_metrics(result, period=period, path_angle=angle)
    if scenario.controller in ("orientation_l1", "heading_p"):
        return window_metrics(result, scenario.orientation.schedule_times, period=period)
    return {}


# -- figures ----------------------------------------------------------------------------------


def direction_figures(result: Result, scenario) -> dict:
    """Figures for the run directory of a direction-control or LOS scenario.

    Parameters
    ----------
    result : Result
        The run.
    scenario : Scenario
        The scenario.

    Returns
    -------
    dict of str to Figure
        ``"trajectory"`` (CM path, body every 23 s, head marked; the path and waypoints for
        LOS), ``"heading"`` (heading, varphi_0 or the LOS heading reference, running mean over
        one gait period) and ``"cm_velocity"``; LOS runs add ``"cross_track_error"``. Empty
        for other controllers.
    """
    from uwsnake.plots import figures as plots

    if scenario.controller not in ("orientation_l1", "heading_p", "los"):
        return {}
    period = 2.0 * math.pi / scenario.gait.frequency
    shown = result
    if "heading_ref" in result.signals:
        shown = dataclasses.replace(
            result, heading_references=result.signals["heading_ref"][:, 0].copy()
        )
    # a run shorter than one gait period (or diverged at once) has no running mean to draw
    fits = result.time.size > 1 and period <= float(result.time[-1] - result.time[0])
    figures = {
        "trajectory": plots.plot_trajectory(result, body_every=23.0),
        "heading": plots.plot_heading(shown, running_mean_period=period if fits else None),
        "cm_velocity": plots.plot_cm_velocity(result),
    }
    if scenario.controller == "los":
        ax = figures["trajectory"].axes[0]
        if scenario.los.path == "straight":
            ax.axhline(0.0, color="k", linestyle="--", linewidth=1.0, label="path", gid="path")
        else:
            xs, ys = scenario.los.waypoints_x, scenario.los.waypoints_y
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
        running_mean(result.time, e, period=period),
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
