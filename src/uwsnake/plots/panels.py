"""Panels of per-joint series shared by the run figures: joint selection, overlays, grid.

Each figure with one panel per joint (joint angles, torques, tracking errors, uncertainty
estimates) is made by :func:`joint_panels`: a grid of up to 2 columns (3 for many joints)
sharing both axes, the measured series in ``C0``, the reference in black dashed, overlays in
the styles of :mod:`uwsnake.plots.style`, and, with ``robust=True``, the y-axis scaled to
the steady band with the peaks beyond it marked (:mod:`uwsnake.plots.scale`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping
from functools import partial

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from uwsnake.plots import templates
from uwsnake.plots.scale import mark_clipped, robust_limits
from uwsnake.plots.style import (
    MEASURED,
    OVERLAY_STYLES,
    REFERENCE,
    WIDTH,
    LineStyle,
    Margins,
    figure_legend,
    fixed_figure,
    share_ticks,
    style_axes,
)
from uwsnake.sim.result import Result

__all__ = [
    "check_overlays",
    "grid",
    "joint_panels",
    "preparing_grid",
    "select_joints",
    "take_grid",
]


def select_joints(result: Result, joints: int | Iterable[int] | None) -> list[int]:
    """1-based joint numbers to draw, validated against the robot (``None``: all).

    Parameters
    ----------
    result : ~uwsnake.sim.result.Result
        The run (its number of joints, n - 1).
    joints : int, iterable of int, or None
        Joint numbers in ``1..n - 1`` (tail = 1); None for all.

    Returns
    -------
    list of int
        The joint numbers.

    Raises
    ------
    ValueError
        For an empty selection or a number that is not a joint.
    """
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


def check_overlays(
    result: Result,
    overlays: Mapping[str, np.ndarray] | None,
    *,
    defaults: Mapping[str, str],
) -> dict[str, np.ndarray]:
    """Check the ``label -> (N, n - 1)`` overlays; ``None`` picks the default signals.

    ``defaults`` maps a signal name of ``result.signals`` to its legend label; a default
    signal of another shape is left out.

    Parameters
    ----------
    result : ~uwsnake.sim.result.Result
        The run (its sample count N and joint count n - 1).
    overlays : dict of str to numpy.ndarray, or None
        Legend label -> series of shape (N, n - 1); None takes ``defaults``.
    defaults : dict of str to str
        Signal name -> legend label of the default overlays.

    Returns
    -------
    dict of str to numpy.ndarray
        Label -> float array of shape (N, n - 1), at most ``len(OVERLAY_STYLES)`` of them.

    Raises
    ------
    ValueError
        For an overlay of another shape, or too many overlays.
    """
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


def _grid_shape(count: int) -> tuple[int, int]:
    """Rows and columns of :func:`grid` for ``count`` panels."""
    ncols = 1 if count == 1 else 2 if count <= 8 else 3
    return math.ceil(count / ncols), ncols


def grid(fig: Figure, count: int) -> list[Axes]:
    """``count`` panels sharing both axes, on a grid of up to 2 columns (3 for many).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (resized to the grid's height).
    count : int
        Number of panels.

    Returns
    -------
    list of matplotlib.axes.Axes
        The panels, row by row; the bottom panel of each column has the time label.
    """
    nrows, ncols = _grid_shape(count)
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
        else:  # no x label: nothing to place below the tick labels at each draw
            ax.xaxis.set_label_coords(0.5, 0.0)
        ax.yaxis.set_label_coords(0.0, 0.5)  # the figure's y label (supylabel) stands for all
    return panels


#: The gids of the figure texts :func:`joint_panels` sets on every figure it makes.
_FIGURE_TITLES = ("supylabel", "suptitle")


def _empty_grid(count: int) -> tuple[Figure, list[Axes]]:
    """A figure of ``count`` styled empty panels (:func:`grid`, :func:`style_axes`)."""
    fig = fixed_figure(4.0)
    panels = grid(fig, count)
    share_ticks(panels[0])  # one locator and formatter per direction for every panel
    for ax in panels:
        style_axes(ax)
    return fig, panels


def _reset_grid(fig: Figure, panels: list[Axes]) -> None:
    """Empty a figure of :func:`joint_panels` again: as :func:`_empty_grid` made it."""
    for ax in panels:
        for artist in [*ax.lines, *ax.texts, *ax.patches, *ax.collections]:
            artist.remove()
        ax.relim()  # no data: the limits follow the next figure's lines
        ax.set_autoscaley_on(True)
    for legend in list(fig.legends):
        legend.remove()
    for text in [text for text in fig.texts if text.get_gid() not in _FIGURE_TITLES]:
        text.remove()  # e.g. the note of a decimated run; the titles are set each time


def take_grid(count: int) -> tuple[Figure, list[Axes]]:
    """An empty figure of ``count`` panels (:func:`grid`), from the figure stock or new.

    In a figure process of :mod:`uwsnake.plots.render` the figure is prepared ahead
    (:func:`preparing_grid`) or is the emptied figure of an earlier one
    (:func:`uwsnake.plots.templates.recycle`); elsewhere it is new.

    Parameters
    ----------
    count : int
        Number of panels.

    Returns
    -------
    fig : matplotlib.figure.Figure
        The figure, sized to its grid.
    panels : list of matplotlib.axes.Axes
        Its panels (:func:`grid`), styled (:func:`~uwsnake.plots.style.style_axes`).
    """
    fig, panels = templates.take(
        ("joint grid", count), partial(_empty_grid, count), reset=_reset_grid
    )
    return fig, panels


def preparing_grid(count: int) -> Iterator[None]:
    """Make one empty figure of ``count`` panels ahead of its data, for :func:`take_grid`.

    Parameters
    ----------
    count : int
        Number of panels (the robot's joints, for the standard figures).

    Returns
    -------
    Iterator of None
        One item after each step (:func:`uwsnake.plots.templates.preparing`).
    """
    return templates.preparing(("joint grid", count), partial(_empty_grid, count))


def joint_panels(
    result: Result,
    values: np.ndarray,
    *,
    references: np.ndarray | None,
    overlays: dict[str, np.ndarray],
    joints: list[int],
    title: str,
    symbol: str,
    unit: str,
    measured_label: str,
    panel_title: str = "joint {j}",
    reference_style: LineStyle | None = None,
    reference_label: str = "reference",
    robust: bool = False,
) -> Figure:
    """One panel per joint of ``joints``: ``values`` (C0), ``references``, ``overlays``.

    Parameters
    ----------
    result : Result
        The run (its time axis).
    values : ndarray, shape (N, n - 1)
        The measured series (gid ``"measured"``).
    references : ndarray, shape (N, n - 1), or None
        Drawn black dashed (gid ``"reference"``), or in ``reference_style``.
    overlays : dict of str to ndarray
        Checked overlays (:func:`check_overlays`), gid ``"overlay:<label>"``.
    joints : list of int
        1-based joint numbers.
    title, symbol, unit, measured_label : str
        Figure title, y-axis quantity and unit, legend label of ``values``.
    panel_title : str
        Title of each panel, ``{j}`` the joint number.
    reference_style : dict, optional
        Line style of ``references`` (default :data:`~uwsnake.plots.style.REFERENCE`).
    reference_label : str
        Legend label of ``references``.
    robust : bool
        Scale the shared y-axis to the steady band of every series drawn and mark the
        excursions of ``values`` beyond it (:func:`~uwsnake.plots.scale.robust_limits`).

    Returns
    -------
    matplotlib.figure.Figure
        The figure: one panel per joint, a shared legend below.
    """
    fig, panels = take_grid(len(joints))
    t = result.time
    style = REFERENCE if reference_style is None else reference_style
    for ax, j in zip(panels, joints, strict=True):
        ax.plot(t, values[:, j - 1], label=measured_label, gid="measured", **MEASURED)
        if references is not None:
            ax.plot(t, references[:, j - 1], label=reference_label, gid="reference", **style)
        for (label, overlay), line_style in zip(overlays.items(), OVERLAY_STYLES, strict=False):
            ax.plot(t, overlay[:, j - 1], label=label, gid=f"overlay:{label}", **line_style)
        # a fixed title height (y=1) spares matplotlib placing it above the tick labels
        ax.set_title(panel_title.format(j=j), fontsize=9, pad=3, y=1.0)
    if robust:
        columns = [j - 1 for j in joints]
        drawn = [values[:, columns], *(o[:, columns] for o in overlays.values())]
        if references is not None:
            drawn.append(references[:, columns])
        low, high, clipped = robust_limits(drawn)
        panels[0].set_ylim(low, high)  # shared by every panel
        if clipped:
            for ax, j in zip(panels, joints, strict=True):
                mark_clipped(ax, t, values=values[:, j - 1], limits=(low, high), unit=unit)
    fig.supylabel(f"{symbol} [{unit}]", fontsize=10, gid="supylabel")
    fig.suptitle(title, fontsize=11, gid="suptitle")
    legend = figure_legend(fig, panels[0])
    nrows, ncols = _grid_shape(len(panels))
    # the title's lines and the panel titles above, the time labels and the legend below
    top, bottom = 0.5 + 0.19 * title.count("\n"), 0.5 + (0.3 if legend else 0.0)
    margins = Margins(left=0.85, right=0.2, top=top, bottom=bottom, hspace=0.3, wspace=0.4)
    margins.apply(fig, nrows=nrows, ncols=ncols)
    return fig
