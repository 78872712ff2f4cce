"""Figures of one simulation run: the time series, and the set a run directory holds.

Every function takes a :class:`~uwsnake.sim.Result` and returns a new
:class:`matplotlib.figure.Figure` built directly (no pyplot, nothing registered globally,
nothing shown), so figures can be made from worker threads and never leak. Write them with
:func:`save_figure` (:func:`uwsnake.io.png.save_figure`, here for convenience), which
replaces the target file atomically at :data:`DPI`. :func:`standard_figures` adds the
trajectory (:func:`uwsnake.plots.trajectory.plot_trajectory`, also importable from here).
Line styles are those of :mod:`uwsnake.plots.style`.

Joints are numbered 1..n-1 from the tail (joint i connects links i and i + 1); link n is the
head.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from uwsnake.io.png import DPI, save_figure
from uwsnake.plots.style import (
    MEAN,
    MEASURED,
    OVERLAY_STYLES,
    REFERENCE,
    RUNNING_MEAN,
    WIDTH,
    axes_legend,
    check_result,
    figure_legend,
    new_figure,
    style_axes,
)
from uwsnake.plots.trajectory import plot_trajectory
from uwsnake.sim.result import Result
from uwsnake.validation import check_real

__all__ = [
    "DPI",
    "plot_cm_velocity",
    "plot_heading",
    "plot_joint_angles",
    "plot_joint_detail",
    "plot_torques",
    "plot_trajectory",
    "save_figure",
    "standard_figures",
]

#: Signals shown as overlays by default: name in ``Result.signals`` -> legend label.
_DEFAULT_ANGLE_OVERLAYS = {"y_id": "ideal"}
_DEFAULT_TORQUE_OVERLAYS = {"u_id": "ideal"}


# -- helpers --------------------------------------------------------------------------------


def _select_joints(result: Result, joints: int | Iterable[int] | None) -> list[int]:
    """1-based joint numbers to draw, validated against the robot."""
    n_joints = result.n_links - 1
    if joints is None:
        return list(range(1, n_joints + 1))
    selected = [joints] if isinstance(joints, int | np.integer) else list(joints)
    if not selected:
        raise ValueError("joints is empty; give 1-based joint numbers or None for all")
    for j in selected:
        if isinstance(j, bool) or not isinstance(j, int | np.integer) or not 1 <= j <= n_joints:
            raise ValueError(f"joint {j!r} is not a joint number in 1..{n_joints} (tail = 1)")
    return [int(j) for j in selected]


def _overlays(
    result: Result,
    overlays: Mapping[str, np.ndarray] | None,
    defaults: Mapping[str, str],
) -> dict[str, np.ndarray]:
    """Check the ``label -> (N, n - 1)`` overlays; ``None`` picks the default signals."""
    shape = (result.time.size, result.n_links - 1)
    if overlays is None:
        overlays = {
            label: result.signals[name]
            for name, label in defaults.items()
            if name in result.signals and np.shape(result.signals[name]) == shape
        }
    checked = {}
    for label, values in overlays.items():
        array = np.asarray(values, dtype=float)
        if array.shape != shape:
            raise ValueError(f"overlay {label!r} has shape {array.shape}; expected {shape}")
        checked[str(label)] = array
    if len(checked) > len(OVERLAY_STYLES):
        raise ValueError(f"at most {len(OVERLAY_STYLES)} overlays; got {len(checked)}")
    return checked


def _grid(fig: Figure, count: int) -> list[Axes]:
    """``count`` panels sharing both axes, on a grid of up to 2 columns (3 for many)."""
    ncols = 1 if count == 1 else 2 if count <= 8 else 3
    nrows = math.ceil(count / ncols)
    fig.set_size_inches(WIDTH, 1.0 + 1.45 * nrows)
    axes = fig.subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False).ravel()
    for ax in axes[count:]:
        ax.remove()
    panels = list(axes[:count])
    # the x tick labels of a panel without one below it (removed cell) must stay visible
    for k, ax in enumerate(panels):
        if k + ncols >= count:
            ax.xaxis.set_tick_params(labelbottom=True)
            ax.set_xlabel("time $t$ [s]", fontsize=10)
    return panels


def _joint_panels(
    result: Result,
    values: np.ndarray,
    references: np.ndarray | None,
    overlays: dict[str, np.ndarray],
    joints: list[int],
    *,
    title: str,
    symbol: str,
    unit: str,
    measured_label: str,
) -> Figure:
    fig = new_figure(4.0)
    panels = _grid(fig, len(joints))
    t = result.time
    for ax, j in zip(panels, joints, strict=True):
        ax.plot(t, values[:, j - 1], label=measured_label, gid="measured", **MEASURED)
        if references is not None:
            ax.plot(t, references[:, j - 1], label="reference", gid="reference", **REFERENCE)
        for (label, overlay), style in zip(overlays.items(), OVERLAY_STYLES, strict=False):
            ax.plot(t, overlay[:, j - 1], label=label, gid=f"overlay:{label}", **style)
        ax.set_title(f"joint {j}", fontsize=9, pad=3)
        style_axes(ax)
    fig.supylabel(f"{symbol} [{unit}]", fontsize=10)
    fig.suptitle(title, fontsize=11)
    figure_legend(fig, panels[0])
    return fig


# -- public API -----------------------------------------------------------------------------


def plot_joint_angles(
    result: Result,
    joints: int | Iterable[int] | None = None,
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
    """
    result = check_result(result)
    return _joint_panels(
        result,
        result.joint_angles,
        result.joint_references,
        _overlays(result, overlays, _DEFAULT_ANGLE_OVERLAYS),
        _select_joints(result, joints),
        title="Joint angles",
        symbol=r"joint angle $\phi_i$",
        unit="rad",
        measured_label="measured",
    )


def plot_torques(
    result: Result,
    joints: int | Iterable[int] | None = None,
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
        time [s].

    Raises
    ------
    ValueError
        For a joint number out of range or an overlay of the wrong shape.
    """
    result = check_result(result)
    return _joint_panels(
        result,
        result.torques,
        None,
        _overlays(result, overlays, _DEFAULT_TORQUE_OVERLAYS),
        _select_joints(result, joints),
        title="Joint torques",
        symbol="joint torque $u_i$",
        unit="N m",
        measured_label="applied",
    )


def plot_joint_detail(
    result: Result,
    joint: int,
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
        with torque overlays.

    Raises
    ------
    ValueError
        For a joint number out of range or an overlay of the wrong shape.
    """
    result = check_result(result)
    if isinstance(joint, bool) or not isinstance(joint, int | np.integer):
        raise ValueError(f"joint={joint!r} is not a 1-based joint number")
    (j,) = _select_joints(result, int(joint))
    angle_overlays = _overlays(result, overlays, _DEFAULT_ANGLE_OVERLAYS)
    u_overlays = _overlays(result, torque_overlays, _DEFAULT_TORQUE_OVERLAYS)
    fig = new_figure(4.6)
    top, bottom = fig.subplots(2, 1, sharex=True)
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
    top.set_title(f"Joint {j}: angle", fontsize=10, loc="left")
    bottom.set_title(f"Joint {j}: torque", fontsize=10, loc="left")
    for ax in (top, bottom):
        style_axes(ax)
        axes_legend(ax)
    return fig


def _running_mean(time: np.ndarray, values: np.ndarray, period: float) -> tuple[np.ndarray, ...]:
    """Centred moving average of ``values`` over windows of ``period`` [s].

    Each window holds ``w = round(period / dt)`` consecutive samples (so it spans exactly one
    period of a signal sampled ``w`` times per period); its mean is placed at the mean time
    of the window. Only complete windows are returned.
    """
    period = check_real("running_mean_period", period, positive=True, unit="s")
    dt = float(np.median(np.diff(time))) if time.size > 1 else 0.0
    if dt <= 0:
        raise ValueError("a running mean needs at least two increasing sample instants")
    window = max(1, round(period / dt))
    if window > time.size:
        raise ValueError(
            f"running_mean_period={period!r} s spans {window} samples; the run has {time.size}"
        )
    csum_v = np.concatenate([[0.0], np.cumsum(values)])
    csum_t = np.concatenate([[0.0], np.cumsum(time)])
    mean = (csum_v[window:] - csum_v[:-window]) / window
    centre = (csum_t[window:] - csum_t[:-window]) / window
    return centre, mean


def plot_heading(result: Result, running_mean_period: float | None = None) -> Figure:
    """Heading over time, with its reference and optionally its running mean.

    Parameters
    ----------
    result : Result
        The run.
    running_mean_period : float, optional
        Also draw the centred moving average of the heading over windows of this length [s]
        (typically one gait period ``2 pi / omega``), which removes the oscillation at the
        gait frequency.

    Returns
    -------
    Figure
        One axes: heading ``varphi`` [rad] (``C0``), ``heading_references`` as a black dashed
        step line where the run has them, the running mean (``C2``), against time [s].

    Raises
    ------
    ValueError
        For a non-positive period or one longer than the run.
    """
    result = check_result(result)
    fig = new_figure(3.0)
    ax = fig.subplots()
    t = result.time
    heading = result.heading
    ax.plot(t, heading, label=r"heading $\varphi$", gid="measured", **MEASURED)
    refs = result.heading_references
    if refs is not None and np.any(np.isfinite(refs)):
        ax.plot(t, refs, drawstyle="steps-post", label="reference", gid="reference", **REFERENCE)
    if running_mean_period is not None:
        centre, mean = _running_mean(t, heading, running_mean_period)
        ax.plot(
            centre,
            mean,
            label=f"running mean ({running_mean_period:.3g} s)",
            gid="running_mean",
            **RUNNING_MEAN,
        )
    ax.set_xlabel("time $t$ [s]")
    ax.set_ylabel(r"$\varphi$ [rad]")
    ax.set_title("Heading", fontsize=11, loc="left")
    style_axes(ax)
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
    fig = new_figure(4.2)
    axes = fig.subplots(2, 1, sharex=True)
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
        style_axes(ax)
        axes_legend(ax)
    axes[0].set_title("CM velocity", fontsize=11, loc="left")
    axes[1].set_xlabel("time $t$ [s]")
    return fig


def standard_figures(
    result: Result, running_mean_period: float | None = None
) -> dict[str, Figure]:
    """Make the figures written to a run directory, by name (the file is ``<name>.png``).

    Parameters
    ----------
    result : Result
        The run.
    running_mean_period : float, optional
        Passed to :func:`plot_heading`.

    Returns
    -------
    dict of str to Figure
        ``"joint_angles"``, ``"torques"``, ``"trajectory"``, ``"heading"`` and
        ``"cm_velocity"``, with the default overlays (``y_id``, ``u_id``) where logged; and,
        where the ideal signals are logged, ``"joint2_detail"`` (paper Figs. 4-6).
    """
    result = check_result(result)
    figures = {
        "joint_angles": plot_joint_angles(result),
        "torques": plot_torques(result),
        "trajectory": plot_trajectory(result),
        "heading": plot_heading(result, running_mean_period),
        "cm_velocity": plot_cm_velocity(result),
    }
    if "y_id" in result.signals and result.n_links > 2:
        figures["joint2_detail"] = plot_joint_detail(result, 2)
    return figures
