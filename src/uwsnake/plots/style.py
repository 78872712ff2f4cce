"""The look shared by the run figures: line styles, figure size, axes and legends.

Colour scheme, used throughout: measured signals in ``C0`` (solid), references in black
dashed, the first overlay (e.g. the ideal response of an L1 controller's reference system)
in ``C1`` dotted, further overlays in ``C2``, ``C3``, ... with other dash patterns.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from functools import partial
from typing import TypedDict

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from uwsnake.plots import templates
from uwsnake.plots.sampling import check_result
from uwsnake.plots.ticking import RepeatingFormatter, RepeatingLocator

__all__ = [
    "MEAN",
    "MEASURED",
    "OVERLAY_STYLES",
    "REFERENCE",
    "LineStyle",
    "Margins",
    "RUNNING_MEAN",
    "WIDTH",
    "axes_legend",
    "check_result",
    "figure_legend",
    "fixed_figure",
    "new_figure",
    "preparing_rows",
    "share_ticks",
    "style_axes",
    "take_rows",
]


class LineStyle(TypedDict):
    """The keyword arguments of a line style (for :meth:`matplotlib.axes.Axes.plot`).

    Attributes
    ----------
    color : str
        A matplotlib colour.
    linestyle : str or tuple
        A named style or an ``(offset, (on, off, ...))`` dash pattern [points].
    linewidth : float
        Line width [points].
    """

    color: str
    linestyle: str | tuple[float, tuple[float, ...]]
    linewidth: float


#: Width of every run figure [in]: a double-column journal figure.
WIDTH = 7.2
#: Line of a measured signal.
MEASURED: LineStyle = {"color": "C0", "linestyle": "-", "linewidth": 1.2}
#: Line of a reference.
REFERENCE: LineStyle = {"color": "k", "linestyle": "--", "linewidth": 1.0}
#: Lines of the overlays, in order.
OVERLAY_STYLES: tuple[LineStyle, ...] = (
    {"color": "C1", "linestyle": ":", "linewidth": 1.6},
    {"color": "C2", "linestyle": "-.", "linewidth": 1.1},
    {"color": "C3", "linestyle": (0, (5, 1, 1, 1, 1, 1)), "linewidth": 1.1},
    {"color": "C4", "linestyle": (0, (1, 2)), "linewidth": 1.3},
)
#: Line of a mean over a window.
MEAN: LineStyle = {"color": "C3", "linestyle": "-", "linewidth": 1.4}
#: Line of a running mean.
RUNNING_MEAN: LineStyle = {"color": "C2", "linestyle": "-", "linewidth": 1.6}


def new_figure(height: float, width: float = WIDTH) -> Figure:
    """A new figure of ``width`` x ``height`` [in] with constrained layout (no pyplot).

    Parameters
    ----------
    height : float
        Figure height [in].
    width : float, optional
        Figure width [in]; default :data:`~uwsnake.plots.style.WIDTH` (7.2).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not registered with pyplot).
    """
    return Figure(figsize=(width, height), layout="constrained")


@dataclass(frozen=True)
class Margins:
    """A fixed layout: the space around and between a figure's grid of axes [in].

    The run figures are laid out by these fixed margins rather than by matplotlib's
    constrained layout, which measures every tick label at each draw (more than half the
    time of a run's figures); the margins hold the tick labels at the run figures' sizes,
    the axis labels, the titles and the legends above or below the axes.

    Attributes
    ----------
    left, right, top, bottom : float
        From the figure's edges to the grid [in].
    hspace, wspace : float
        Between rows and between columns of axes [in].
    """

    left: float = 0.78
    right: float = 0.15
    top: float = 0.4
    bottom: float = 0.5
    hspace: float = 0.35
    wspace: float = 0.15

    def apply(self, fig: Figure, *, nrows: int = 1, ncols: int = 1) -> None:
        """Set ``fig``'s subplot parameters to these margins for an ``nrows x ncols`` grid.

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The figure, at its final size.
        nrows, ncols : int
            The grid of axes.
        """
        width, height = fig.get_size_inches()
        axes_width = (width - self.left - self.right - (ncols - 1) * self.wspace) / ncols
        axes_height = (height - self.top - self.bottom - (nrows - 1) * self.hspace) / nrows
        fig.subplots_adjust(
            left=self.left / width,
            right=1.0 - self.right / width,
            top=1.0 - self.top / height,
            bottom=self.bottom / height,
            hspace=self.hspace / axes_height,
            wspace=self.wspace / axes_width,
        )


def fixed_figure(height: float, width: float = WIDTH) -> Figure:
    """A new figure of ``width`` x ``height`` [in] without a layout engine (no pyplot).

    Its axes are placed by :meth:`Margins.apply`. It is drawn on its own Agg canvas, whose
    renderer (and with it the renderer's caches of text sizes and parsed mathtext) serves
    every PNG drawn from the figure at one size.

    Parameters
    ----------
    height : float
        Figure height [in].
    width : float, optional
        Figure width [in]; default :data:`~uwsnake.plots.style.WIDTH` (7.2).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not registered with pyplot).
    """
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)  # becomes fig.canvas
    return fig


def _empty_rows(nrows: int, tight_x: bool) -> tuple[Figure, list[Axes]]:
    """A figure of ``nrows`` styled empty axes sharing x, one above the other."""
    fig = fixed_figure(1.0 + 1.6 * nrows)  # resized by take_rows
    axes = list(fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0])
    for ax in axes:
        share_ticks(ax)
        style_axes(ax, tight_x=tight_x)
    return fig, axes


def share_ticks(ax: Axes) -> None:
    """Give ``ax`` (and the axes sharing its ticker) ticks worked out once per view.

    The locator and formatter are matplotlib's defaults that repeat their last answer
    (:mod:`uwsnake.plots.ticking`): the same ticks and labels, found once for all the panels
    that share them.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes; with ``sharex``/``sharey`` the axes sharing them get the same.
    """
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(RepeatingLocator())
        axis.set_major_formatter(RepeatingFormatter())


def take_rows(height: float, nrows: int = 1, *, tight_x: bool = True) -> tuple[Figure, list[Axes]]:
    """A figure ``height`` [in] high of ``nrows`` empty axes sharing x, one above the other.

    In a figure process of :mod:`uwsnake.plots.render` it is made ahead
    (:func:`preparing_rows`); elsewhere it is new. Lay it out with :meth:`Margins.apply`.

    Parameters
    ----------
    height : float
        Figure height [in]; the width is :data:`WIDTH`.
    nrows : int
        Axes, top to bottom.
    tight_x : bool
        Passed to :func:`style_axes`, which every axes gets.

    Returns
    -------
    fig : matplotlib.figure.Figure
        The figure.
    axes : list of matplotlib.axes.Axes
        Its axes, top first.
    """
    fig, axes = templates.take(("rows", nrows, tight_x), partial(_empty_rows, nrows, tight_x))
    fig.set_size_inches(WIDTH, height)
    return fig, axes


def preparing_rows(nrows: int = 1, *, tight_x: bool = True) -> Iterator[None]:
    """Make one empty figure for :func:`take_rows` ahead of its data, step by step.

    Parameters
    ----------
    nrows : int
        Axes, top to bottom.
    tight_x : bool
        Passed to :func:`style_axes`.

    Returns
    -------
    Iterator of None
        One item after each step (:func:`uwsnake.plots.templates.preparing`).
    """
    return templates.preparing(("rows", nrows, tight_x), partial(_empty_rows, nrows, tight_x))


def style_axes(ax: Axes, *, tight_x: bool = True) -> None:
    """Light grid and small tick labels; ``tight_x`` fits the x axis to the data.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    tight_x : bool, optional
        Remove the x margins; default True.
    """
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.tick_params(labelsize=9)
    if tight_x:
        ax.margins(x=0)


def figure_legend(fig: Figure, ax: Axes) -> bool:
    """Draw one legend for the figure, below the panels, if ``ax`` has more than one series.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    ax : matplotlib.axes.Axes
        The panel whose series the legend lists.

    Returns
    -------
    bool
        Whether a legend was drawn.
    """
    handles, labels = ax.get_legend_handles_labels()
    drawn = len(handles) > 1
    if drawn:
        fig.legend(
            handles,
            labels,
            loc="outside lower center",
            ncols=len(handles),
            fontsize=9,
            frameon=False,
        )
    return drawn


def axes_legend(ax: Axes) -> None:
    """Draw the axes' legend in one row just above it, right-aligned, if it has > 1 series.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    """
    handles, labels = ax.get_legend_handles_labels()
    if len(handles) > 1:
        ax.legend(
            loc="lower right",
            bbox_to_anchor=(1.0, 1.0),
            ncols=len(handles),
            fontsize=8,
            frameon=False,
            borderaxespad=0.1,
            handlelength=2.5,
        )
