"""Tick locations and labels worked out once for axes that share them.

The panels of a run figure share their axes (``sharex``/``sharey``: one locator and one
formatter for all of them), and matplotlib asks the locator and the formatter again for each
panel at each draw, with the same view. :class:`RepeatingLocator` and
:class:`RepeatingFormatter` are matplotlib's defaults (``AutoLocator``, ``ScalarFormatter``)
that answer a question asked again (the same view, the same axis length; the same tick values)
with their last answer: the same ticks and labels, without the search.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.ticker import AutoLocator, ScalarFormatter

__all__ = ["RepeatingFormatter", "RepeatingLocator"]


class RepeatingLocator(AutoLocator):
    """``AutoLocator`` that repeats its last tick locations for the same view and axis length."""

    def __init__(self) -> None:
        super().__init__()
        self._last: tuple[Any, np.ndarray] | None = None

    def __call__(self) -> Any:
        """The tick locations of the axis's view (those of the last call if it is the same).

        Returns
        -------
        ndarray
            Tick locations in data units.
        """
        axis = self.axis
        if axis is None:  # not attached to an axis: nothing to repeat
            return super().__call__()
        vmin, vmax = axis.get_view_interval()
        key = (float(vmin), float(vmax), axis.get_tick_space())
        if self._last is None or self._last[0] != key:
            self._last = (key, np.asarray(self.tick_values(vmin, vmax)))
        return self._last[1].copy()


class RepeatingFormatter(ScalarFormatter):
    """``ScalarFormatter`` that repeats its last labels for the same tick values and view."""

    def __init__(self) -> None:
        super().__init__()
        self._last: tuple[Any, list[str]] | None = None

    def format_ticks(self, values: Any) -> list[str]:
        """The labels of ``values`` (those of the last call for the same values and view).

        Parameters
        ----------
        values : array_like
            Tick locations in data units.

        Returns
        -------
        list of str
            Their labels; the offset text (``get_offset()``) is the one they were made with.
        """
        if self.axis is None:  # not attached to an axis: nothing to repeat
            return super().format_ticks(values)
        key = (tuple(np.asarray(values, dtype=float)), tuple(self.axis.get_view_interval()))
        if self._last is None or self._last[0] != key:
            self._last = (key, super().format_ticks(values))
        return list(self._last[1])
