"""Figures of one simulation run: the time series, and the set a run directory holds.

Every function takes a :class:`~uwsnake.sim.Result` and returns a new
:class:`matplotlib.figure.Figure` built directly (no pyplot, nothing registered globally,
nothing shown), so figures can be made from worker threads and never leak. Write them with
:func:`save_figure` (:func:`uwsnake.io.png.save_figure`, here for convenience), which
replaces the target file atomically at :data:`DPI`. :func:`standard_figures` adds the
trajectory (:func:`uwsnake.plots.trajectory.plot_trajectory`) and, for L1 runs, the figures
of :mod:`uwsnake.plots.l1` (also importable from here). Line styles are those of
:mod:`uwsnake.plots.style`.

Torque axes show the steady torque: their y-limits come from the band it keeps to in most
stretches of the run, with a margin (:func:`uwsnake.plots.scale.robust_limits`), and the
rare peaks beyond (a heading step, the first samples) are marked at the axis edge with
their extreme value written in the panel. The heading's running mean is split at the steps
of its reference, so that no average mixes two headings (:func:`heading_switches`).

Joints are numbered 1..n-1 from the tail (joint i connects links i and i + 1); link n is the
head.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from functools import partial

import numpy as np
from matplotlib.figure import Figure

from uwsnake.deprecation import keyword_only_after
from uwsnake.io.png import DPI, save_figure
from uwsnake.plots.heading import heading_switches, plot_heading
from uwsnake.plots.l1 import l1_figure_makers, plot_ideal_deviation, plot_uncertainty_estimates
from uwsnake.plots.panels import check_overlays, joint_panels, select_joints
from uwsnake.plots.sampling import FIGURE_ROWS, figure_result
from uwsnake.plots.scale import mark_clipped, robust_limits
from uwsnake.plots.style import (
    MEAN,
    MEASURED,
    OVERLAY_STYLES,
    REFERENCE,
    Margins,
    axes_legend,
    check_result,
    take_rows,
)
from uwsnake.plots.trajectory import plot_trajectory
from uwsnake.sim.result import Result

__all__ = [
    "DPI",
    "FIGURE_ROWS",
    "PER_JOINT_FIGURES",
    "drawing_order",
    "figure_jobs",
    "figure_result",
    "note_decimation",
    "plot_cm_velocity",
    "heading_switches",
    "plot_heading",
    "plot_ideal_deviation",
    "plot_joint_angles",
    "plot_joint_detail",
    "plot_torques",
    "plot_uncertainty_estimates",
    "plot_trajectory",
    "save_figure",
    "standard_figures",
]

#: Signals shown as overlays by default: name in ``Result.signals`` -> legend label.
_DEFAULT_ANGLE_OVERLAYS = {"y_id": "ideal"}
_DEFAULT_TORQUE_OVERLAYS = {"u_id": "ideal"}


# -- public API -----------------------------------------------------------------------------


@keyword_only_after
def plot_joint_angles(
    result: Result,
    joints: int | Iterable[int] | None = None,
    *,
    overlays: Mapping[str, np.ndarray] | None = None,
) -> Figure:
    """Joint angles against their references, one panel per joint.

    Parameters
    ----------
    result : Result
        The run whose joint angles and references are shown.
    joints : int or iterable of int, optional
        1-based joint numbers to show (tail = 1); all by default.
    overlays : dict of str to ndarray, shape (N, n - 1), optional
        Further joint-angle series, by legend label, drawn over the measured angles (first in
        ``C1`` dotted). By default the signal ``y_id`` (the ideal response), if logged, as
        ``"ideal"``; pass ``{}`` for none.

    Returns
    -------
    Figure
        One axes per joint: measured ``phi_i`` [rad] (``C0``), reference (black dashed),
        overlays, against time [s].

    Raises
    ------
    ValueError
        For a joint number out of range or an overlay of the wrong shape.

    Examples
    --------
    >>> from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
    >>> from uwsnake.control import JointPD
    >>> from uwsnake.plots.figures import plot_joint_angles
    >>> result = simulate(FullModel(SnakeParams.paper()), JointPD(9, 0.01), LateralUndulation(8),
    ...                   duration=0.5)
    >>> figure = plot_joint_angles(result)
    >>> len(figure.axes)  # one panel per joint
    8
    """
    result = check_result(result)
    return joint_panels(
        result,
        result.joint_angles,
        references=result.joint_references,
        overlays=check_overlays(result, overlays, defaults=_DEFAULT_ANGLE_OVERLAYS),
        joints=select_joints(result, joints),
        title="Joint angles",
        symbol=r"joint angle $\phi_i$",
        unit="rad",
        measured_label="measured",
    )


@keyword_only_after
def plot_torques(
    result: Result,
    joints: int | Iterable[int] | None = None,
    *,
    overlays: Mapping[str, np.ndarray] | None = None,
) -> Figure:
    """Joint torques, one panel per joint.

    Parameters
    ----------
    result : Result
        The run whose torques are shown.
    joints : int or iterable of int, optional
        1-based numbers of the joints whose torque to show (tail = 1); all by default.
    overlays : dict of str to ndarray, shape (N, n - 1), optional
        Further torque series by legend label. By default the signal ``u_id`` (the ideal
        control input), if logged, as ``"ideal"``; pass ``{}`` for none.

    Returns
    -------
    Figure
        One axes per joint: applied torque ``u_i`` [N m] (``C0``) and overlays against
        time [s]. The shared y-axis covers the steady band of every series drawn; where
        the applied torque goes beyond it, a triangle (gid ``"clipped"``) marks each
        excursion at the edge and a note (gid ``"clip_note"``) gives the extreme values.

    Raises
    ------
    ValueError
        For a joint number out of range or an overlay of the wrong shape.
    """
    result = check_result(result)
    return joint_panels(
        result,
        result.torques,
        references=None,
        overlays=check_overlays(result, overlays, defaults=_DEFAULT_TORQUE_OVERLAYS),
        joints=select_joints(result, joints),
        title="Joint torques",
        symbol="joint torque $u_i$",
        unit="N m",
        measured_label="applied",
        robust=True,
    )


@keyword_only_after
def plot_joint_detail(
    result: Result,
    joint: int,
    *,
    overlays: Mapping[str, np.ndarray] | None = None,
    torque_overlays: Mapping[str, np.ndarray] | None = None,
) -> Figure:
    """One joint's angle (top) and torque (bottom), each with its overlays.

    Parameters
    ----------
    result : Result
        The run.
    joint : int
        1-based joint number (tail = 1).
    overlays : dict of str to ndarray, shape (N, n - 1), optional
        Joint-angle overlays by legend label; by default ``y_id`` as ``"ideal"`` if logged.
    torque_overlays : dict of str to ndarray, shape (N, n - 1), optional
        Torque overlays by legend label; by default ``u_id`` as ``"ideal"`` if logged.

    Returns
    -------
    Figure
        Two axes sharing time [s]: angle [rad] with reference and overlays, torque [N m]
        with torque overlays, its y-axis on the steady band as in :func:`plot_torques`.

    Raises
    ------
    ValueError
        For a joint number out of range or an overlay of the wrong shape.
    """
    result = check_result(result)
    if isinstance(joint, bool) or not isinstance(joint, int | np.integer):
        raise ValueError(f"joint={joint!r} is not a 1-based joint number")
    (j,) = select_joints(result, int(joint))
    angle_overlays = check_overlays(result, overlays, defaults=_DEFAULT_ANGLE_OVERLAYS)
    u_overlays = check_overlays(result, torque_overlays, defaults=_DEFAULT_TORQUE_OVERLAYS)
    fig, (top, bottom) = take_rows(4.6, 2)
    Margins(hspace=0.42).apply(fig, nrows=2)
    t = result.time
    top.plot(t, result.joint_angles[:, j - 1], label="measured", gid="measured", **MEASURED)
    if result.joint_references is not None:
        top.plot(
            t, result.joint_references[:, j - 1], label="reference", gid="reference", **REFERENCE
        )
    for (label, values), style in zip(angle_overlays.items(), OVERLAY_STYLES, strict=False):
        top.plot(t, values[:, j - 1], label=label, gid=f"overlay:{label}", **style)
    bottom.plot(t, result.torques[:, j - 1], label="applied", gid="measured", **MEASURED)
    for (label, values), style in zip(u_overlays.items(), OVERLAY_STYLES, strict=False):
        bottom.plot(t, values[:, j - 1], label=label, gid=f"overlay:{label}", **style)
    top.set_ylabel(rf"$\phi_{{{j}}}$ [rad]")
    bottom.set_ylabel(f"$u_{{{j}}}$ [N m]")
    bottom.set_xlabel("time $t$ [s]")
    # a fixed title height (y=1) spares matplotlib placing it above the tick labels at draw
    top.set_title(f"Joint {j}: angle", fontsize=10, loc="left", y=1.0)
    bottom.set_title(f"Joint {j}: torque", fontsize=10, loc="left", y=1.0)
    drawn = [result.torques[:, j - 1], *(values[:, j - 1] for values in u_overlays.values())]
    low, high, clipped = robust_limits(drawn)
    bottom.set_ylim(low, high)
    if clipped:
        mark_clipped(bottom, t, values=result.torques[:, j - 1], limits=(low, high), unit="N m")
    for ax in (top, bottom):
        axes_legend(ax)
    return fig


def plot_cm_velocity(result: Result) -> Figure:
    """CM velocity components with their mean over the second half of the run.

    Parameters
    ----------
    result : Result
        The run.

    Returns
    -------
    Figure
        Two axes sharing time [s]: ``dp_x`` and ``dp_y`` [m/s] (``C0``), each with its mean
        over the second half of the run drawn across that half (``C3``) and given in the
        legend.
    """
    result = check_result(result)
    fig, axes = take_rows(4.2, 2)
    Margins(hspace=0.42).apply(fig, nrows=2)
    t = result.time
    half = result.after(t[0] + 0.5 * (t[-1] - t[0]))
    t_half = t[half]
    for ax, k, name in zip(axes, (0, 1), ("x", "y"), strict=True):
        v = result.cm_velocity[:, k]
        mean = float(v[half].mean())
        ax.plot(t, v, label=rf"$\dot p_{name}$", gid="measured", **MEASURED)
        ax.plot(
            [t_half[0], t_half[-1]],
            [mean, mean],
            label=f"mean, 2nd half: {mean:.4f} m/s",
            gid="mean",
            **MEAN,
        )
        ax.set_ylabel(rf"$\dot p_{name}$ [m/s]")
        axes_legend(ax)
    axes[0].set_title("CM velocity", fontsize=11, loc="left", y=1.0)  # fixed: cheaper draw
    axes[1].set_xlabel("time $t$ [s]")
    return fig


#: A figure job: ``job(result) -> {name: Figure}`` (:func:`figure_jobs`).
FigureJob = Callable[[Result], dict[str, Figure]]


class _One:
    """The job that makes the one figure ``name`` (its ``name`` attribute)."""

    def __init__(self, name: str, make: Callable[[Result], Figure]) -> None:
        self.name, self._make = name, make

    def __call__(self, result: Result) -> dict[str, Figure]:
        return {self.name: self._make(result)}


#: The standard figures with one panel per joint: the costly ones, drawn first when the
#: figures are shared out among processes (:func:`drawing_order`).
PER_JOINT_FIGURES = frozenset(
    {"joint_angles", "torques", "ideal_deviation", "uncertainty_matched", "uncertainty_unmatched"}
)


def drawing_order(jobs: Sequence[FigureJob]) -> list[int]:
    """The numbers of ``jobs`` (:func:`figure_jobs`) in the order processes should take them.

    The per-joint figures first, then the others (each a fraction of one of those), then a
    scenario's own: processes that take the next job when done end close together.

    Parameters
    ----------
    jobs : sequence of callables
        The jobs, as :func:`figure_jobs` returns them.

    Returns
    -------
    list of int
        A permutation of ``range(len(jobs))``.
    """

    def rank(j: int) -> int:
        name = getattr(jobs[j], "name", None)
        return 0 if name in PER_JOINT_FIGURES else 1 if name is not None else 2

    return sorted(range(len(jobs)), key=rank)


def figure_jobs(
    result: Result,
    running_mean_period: float | None = None,
    *,
    extra: Sequence[FigureJob] = (),
    bodies: np.ndarray | None = None,
) -> list[FigureJob]:
    """The figures of :func:`standard_figures` as independent jobs, in its order.

    Each job makes its figures from the (decimated, :func:`figure_result`) result; merged in
    this order (a later name replacing an earlier one) they are :func:`standard_figures`.
    :func:`uwsnake.plots.render.render_figures` runs them in parallel processes.

    Parameters
    ----------
    result : Result
        The run (which figures it has signals for).
    running_mean_period : float, optional
        Passed to :func:`plot_heading`.
    extra : sequence of callables, optional
        A scenario's own figure makers, each one job.
    bodies : ndarray, shape (B, n + 1, 2), optional
        The trajectory figure's bodies (:func:`uwsnake.plots.sampling.trajectory_bodies` of
        ``result``); computed by that job if not given.

    Returns
    -------
    list of callables
        ``job(result) -> {name: Figure}``.
    """
    jobs = [
        _One("joint_angles", plot_joint_angles),
        _One("torques", plot_torques),
        _One("trajectory", partial(plot_trajectory, bodies=bodies)),
        _One("heading", lambda r: plot_heading(r, running_mean_period)),
        _One("cm_velocity", plot_cm_velocity),
    ]
    if "y_id" in result.signals and result.n_links > 2:
        jobs.append(_One("joint2_detail", lambda r: plot_joint_detail(r, 2)))
    jobs += [_One(name, make) for name, make in l1_figure_makers(result).items()]
    return jobs + list(extra)


def note_decimation(figure: Figure, step: int, *, points: int) -> None:
    """Say in ``figure``'s lower right corner that it shows one sample in ``step`` (if > 1).

    Parameters
    ----------
    figure : Figure
        A figure of :func:`standard_figures`.
    step : int
        One sample in ``step`` shown (:func:`figure_result`).
    points : int
        Samples shown.
    """
    if step > 1:
        note = f"one sample in {step} shown ({points} points)"
        figure.text(0.995, 0.005, note, ha="right", va="bottom", fontsize="x-small")


@keyword_only_after
def standard_figures(
    result: Result,
    running_mean_period: float | None = None,
    *,
    extra: Sequence[FigureJob] = (),
) -> dict[str, Figure]:
    """Make the figures written to a run directory, by name (the file is ``<name>.png``).

    Parameters
    ----------
    result : Result
        The run.
    running_mean_period : float, optional
        Passed to :func:`plot_heading`.
    extra : sequence of callables, optional
        A scenario's own figure makers (``result -> {name: Figure}``), drawn from the same
        (decimated) result; their figures replace standard ones of the same name.

    Returns
    -------
    dict of str to Figure
        ``"joint_angles"``, ``"torques"``, ``"trajectory"``, ``"heading"`` and
        ``"cm_velocity"``, with the default overlays (``y_id``, ``u_id``) where logged; and,
        where the ideal signals are logged, ``"joint2_detail"`` (paper Figs. 4-6); and the
        figures of :func:`uwsnake.plots.l1.l1_figures` whose signals the run logs
        (``"ideal_deviation"``, ``"uncertainty_matched"``, ``"uncertainty_unmatched"``).
        Their captions in words are :data:`uwsnake.plots.captions.FIGURE_CAPTIONS`.
        A run of more than ``FIGURE_ROWS`` samples is shown decimated to at most that
        many (every k-th sample, and the last), which each figure notes.
    """
    result, step = figure_result(result)  # a long run (on disk) is read a window at a time
    figures: dict[str, Figure] = {}
    for job in figure_jobs(result, running_mean_period, extra=extra):
        figures.update(job(result))
    for figure in figures.values():
        note_decimation(figure, step, points=len(result.time))
    return figures
