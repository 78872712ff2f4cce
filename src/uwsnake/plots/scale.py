"""Robust y-limits: axes scaled to the steady band of a signal, with its rare peaks marked.

A heading step or the first sample of a run can ask for a torque tens of times the steady
one; scaled to those peaks, the steady torque is a flat line. :func:`robust_limits` takes
the axis from the band the signal keeps to in most stretches of the run (widened by a
margin) and keeps the full range when nothing is far outside it;
:func:`mark_clipped` then puts a marker at the axis edge where each cut excursion peaks and
writes the extreme values (largest, then smallest) in the panel's corner.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from matplotlib.axes import Axes

__all__ = [
    "MARGIN",
    "MIN_STRETCH",
    "SPREAD",
    "STRETCHES",
    "STRETCH_PERCENTILE",
    "mark_clipped",
    "robust_limits",
]

#: The run is cut into this many stretches of time (fewer if a stretch would hold fewer
#: than :data:`MIN_STRETCH` samples); the steady band is taken from their extremes.
STRETCHES = 20
MIN_STRETCH = 10
#: The band runs from this percentile of the stretches' minima to the opposite percentile of
#: their maxima [%]: up to a quarter of the stretches may hold a spike without moving it.
STRETCH_PERCENTILE = 25.0
#: Margin on either side of the band, as a fraction of its width.
MARGIN = 0.5
#: The axis is cut to the band only if the full range is more than this many times wider.
SPREAD = 1.5


def robust_limits(values: Iterable[np.ndarray]) -> tuple[float, float, bool]:
    """Y-limits that show the steady band of ``values``; whether peaks are cut.

    Parameters
    ----------
    values : iterable of ndarray
        Every series drawn on the (shared) axes, each with time along its first axis and
        the same number of samples; NaN and inf are ignored.

    Returns
    -------
    low, high : float
        The steady band widened by :data:`MARGIN` of its width on each side, if the full
        range is more than :data:`SPREAD` times wider than that; else the full range with a
        5 % margin. The band: the run is cut into :data:`STRETCHES` stretches of time; it
        runs from the lower quartile of their minima to the upper quartile of their maxima
        (:data:`STRETCH_PERCENTILE`), so peaks confined to a few stretches (a heading step,
        the start-up) do not widen it.
    clipped : bool
        True when some value lies outside ``[low, high]``.
    """
    columns = [np.asarray(v, dtype=float) for v in values]
    columns = [c.reshape(c.shape[0], -1) for c in columns if c.size]
    if not columns:
        return -1.0, 1.0, False
    data = np.hstack(columns)
    data = np.where(np.isfinite(data), data, np.nan)
    finite = np.isfinite(data).any(axis=1)
    if not finite.any():
        return -1.0, 1.0, False
    data = data[finite]
    full_low, full_high = float(np.nanmin(data)), float(np.nanmax(data))
    count = max(1, min(STRETCHES, data.shape[0] // MIN_STRETCH))
    stretches = np.array_split(data, count, axis=0)
    band_low = float(np.percentile([np.nanmin(s) for s in stretches], STRETCH_PERCENTILE))
    band_high = float(np.percentile([np.nanmax(s) for s in stretches], 100 - STRETCH_PERCENTILE))
    width = band_high - band_low
    if width <= 0.0:
        width = max(abs(band_high), 1e-12)
    low, high = band_low - MARGIN * width, band_high + MARGIN * width
    if full_high - full_low <= SPREAD * (high - low):
        pad = 0.05 * (full_high - full_low) or 0.05 * max(abs(full_high), 1e-12)
        return full_low - pad, full_high + pad, False
    return low, high, bool(full_low < low or full_high > high)


def _excursions(outside: np.ndarray) -> list[tuple[int, int]]:
    """``[start, stop)`` index ranges of the runs of True in ``outside``."""
    edges = np.diff(np.concatenate([[0], outside.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


def mark_clipped(
    ax: Axes,
    time: np.ndarray,
    *,
    values: np.ndarray,
    limits: tuple[float, float],
    unit: str,
    color: str = "C3",
) -> int:
    """Mark where ``values`` leaves ``limits``: a triangle at the edge per excursion, a note.

    Parameters
    ----------
    ax : Axes
        The panel, already limited to ``limits``.
    time, values : ndarray, shape (N,)
        The series drawn on ``ax``.
    limits : tuple of float
        ``(low, high)`` of the axis.
    unit : str
        Unit of ``values``, for the note.
    color : str
        Colour of the markers.

    Returns
    -------
    int
        Number of excursions marked (0: nothing cut, nothing drawn).
    """
    low, high = limits
    values = np.asarray(values, dtype=float)
    finite = np.isfinite(values)
    marked = 0
    extremes = []
    for outside, edge, marker in (
        (finite & (values > high), high, "^"),
        (finite & (values < low), low, "v"),
    ):
        runs = _excursions(outside)
        if not runs:
            continue
        peaks = [start + int(np.argmax(np.abs(values[start:stop] - edge))) for start, stop in runs]
        ax.plot(
            time[peaks],
            np.full(len(peaks), edge),
            linestyle="none",
            marker=marker,
            markersize=5,
            color=color,
            clip_on=False,
            gid="clipped",
            label="_clipped",
        )
        worst = max(peaks, key=lambda i: abs(values[i] - edge))
        extremes.append(f"{values[worst]:.3g}")
        marked += len(runs)
    if extremes:
        ax.text(
            0.01,
            0.97,
            f"beyond axis: {' / '.join(extremes)} {unit}",
            transform=ax.transAxes,
            ha="left",
            va="top",
            fontsize=7,
            color="0.25",
            gid="clip_note",
            bbox={"boxstyle": "square,pad=0.15", "facecolor": "white", "alpha": 0.8, "lw": 0},
            zorder=5,
        )
    return marked
