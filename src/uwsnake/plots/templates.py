"""Empty figures made ahead of their data and reused: axes and ticks once per layout.

Most of the time of a run figure goes to what does not depend on the data: making its axes
(each with its ticks, tick labels, grid lines and spines: matplotlib objects made one by one
in Python, the ticks at the first draw). A figure maker asks :func:`take`
for its empty figure by a key naming the layout, with the function that builds one and the
one that empties one again. In a process that has called :func:`enable` (the figure
processes of :mod:`uwsnake.plots.render`) the figure comes from a stock: filled by
:func:`prepare` (or step by step, :func:`preparing`) before the data exists, while the
simulation runs, and refilled by :func:`recycle` with figures whose PNG is written,
emptied (for the layouts that say how to empty them). Elsewhere (and for a layout with
nothing in stock) :func:`take` builds a new figure, and nothing is kept. A figure from the
stock is the same figure as a new one: the PNG bytes drawn from either are equal (tested).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterator
from typing import Any

__all__ = [
    "TICKS_PER_AXIS",
    "clear",
    "enable",
    "prepare",
    "preparing",
    "recycle",
    "stock",
    "take",
]

#: Major ticks made ahead on every axis of a prepared figure (a run figure's axes show 4-7,
#: counting the ones just outside the view that matplotlib also makes).
TICKS_PER_AXIS = 7

#: ``build() -> (figure, axes...)``: a new empty figure of one layout, the figure first.
Build = Callable[[], tuple[Any, ...]]
#: ``reset(figure, axes...)``: empty a figure of that layout again.
Reset = Callable[..., None]

_STOCK: dict[Hashable, list[tuple[Any, ...]]] = {}
_TAKEN: dict[int, tuple[Hashable, Reset, tuple[Any, ...]]] = {}  # id(figure) -> its layout
_ENABLED = [False]


def enable() -> None:
    """Keep figures for reuse in this process (:func:`prepare`, :func:`recycle`)."""
    _ENABLED[0] = True


def take(key: Hashable, build: Build, *, reset: Reset | None = None) -> tuple[Any, ...]:
    """An empty figure of layout ``key``: from the stock if it holds one, else ``build()``.

    Parameters
    ----------
    key : hashable
        The layout's name (the same for every figure ``build`` makes).
    build : callable
        ``build() -> (figure, axes...)``: makes a new empty figure.
    reset : callable, optional
        ``reset(figure, axes...)``: takes every artist the figure maker adds away again, and
        every property it sets back, so that the figure is as ``build`` made it; without
        it the figure is used once.

    Returns
    -------
    tuple
        ``(figure, axes...)`` as ``build`` returns it.
    """
    ready = _STOCK.get(key)
    made = ready.pop() if ready else build()
    if _ENABLED[0] and reset is not None:
        _TAKEN[id(made[0])] = (key, reset, made)
    return made


def preparing(key: Hashable, build: Build) -> Iterator[None]:
    """Make one empty figure of layout ``key`` for a later :func:`take`, step by step.

    The figure is built (and put in the stock) in the first step, then its ticks are made,
    :data:`TICKS_PER_AXIS` on each axis, one axes a step, so that the caller can stop
    between steps (what is made by then is used). Nothing is made unless :func:`enable`
    was called.

    Parameters
    ----------
    key : hashable
        The layout's name.
    build : callable
        ``build() -> (figure, axes...)``, as for :func:`take`.

    Yields
    ------
    None
        After each step.
    """
    if not _ENABLED[0]:
        return
    made = build()
    _STOCK.setdefault(key, []).append(made)
    yield
    for ax in made[0].axes:
        ax.xaxis.get_major_ticks(TICKS_PER_AXIS)
        ax.yaxis.get_major_ticks(TICKS_PER_AXIS)
        yield


def prepare(key: Hashable, build: Build) -> None:
    """Make one empty figure of layout ``key`` with its ticks (all of :func:`preparing`).

    Parameters
    ----------
    key : hashable
        The layout's name.
    build : callable
        ``build() -> (figure, axes...)``, as for :func:`take`.
    """
    for _ in preparing(key, build):
        pass


def recycle(figure: Any) -> bool:
    """Empty ``figure`` (its PNG written) and put it back in the stock, if it came from there.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        A figure that will not be drawn again.

    Returns
    -------
    bool
        Whether :func:`take` gave it in this process with a ``reset`` (it is now in stock).
    """
    entry = _TAKEN.pop(id(figure), None)
    if entry is None:
        return False
    key, reset, made = entry
    reset(*made)
    _STOCK.setdefault(key, []).append(made)
    return True


def stock(key: Hashable) -> int:
    """How many figures of layout ``key`` wait in the stock.

    Parameters
    ----------
    key : hashable
        The layout's name.

    Returns
    -------
    int
        The count.
    """
    return len(_STOCK.get(key, ()))


def clear() -> None:
    """Drop every figure kept, and stop keeping them (the state before :func:`enable`)."""
    _STOCK.clear()
    _TAKEN.clear()
    _ENABLED[0] = False
