"""The heading figure of a run: the heading, its reference and its running mean.

The running mean is split at the steps of the heading reference, so that no average mixes
two headings (:func:`heading_switches`). Like every run figure it is a new
:class:`matplotlib.figure.Figure` built without pyplot.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from uwsnake.plots.style import (
    MEASURED,
    REFERENCE,
    RUNNING_MEAN,
    Margins,
    axes_legend,
    check_result,
    take_rows,
)
from uwsnake.sim.result import Result
from uwsnake.validation import check_real

__all__ = ["heading_switches", "plot_heading"]


def _window(time: np.ndarray, period: float) -> int:
    """Samples in one running-mean window of ``period`` [s] (checked against the run)."""
    period = check_real("running_mean_period", period, positive=True, unit="s")
    dt = float(np.median(np.diff(time))) if time.size > 1 else 0.0
    if dt <= 0:
        raise ValueError("a running mean needs at least two increasing sample instants")
    window = max(1, round(period / dt))
    if window > time.size:
        raise ValueError(
            f"running_mean_period={period!r} s spans {window} samples; the run has {time.size}"
        )
    return window


def _running_mean(time: np.ndarray, values: np.ndarray, window: int) -> tuple[np.ndarray, ...]:
    """Centred moving average of ``values`` over ``window`` consecutive samples.

    A window of ``w = round(period / dt)`` samples spans exactly one period of a signal
    sampled ``w`` times per period; its mean is placed at the mean time of the window. Only
    complete windows are returned (none if ``window`` exceeds the samples).
    """
    if window > time.size:
        return np.empty(0), np.empty(0)
    csum_v = np.concatenate([[0.0], np.cumsum(values)])
    csum_t = np.concatenate([[0.0], np.cumsum(time)])
    mean = (csum_v[window:] - csum_v[:-window]) / window
    centre = (csum_t[window:] - csum_t[:-window]) / window
    return centre, mean


def heading_switches(result: Result, hold: float) -> np.ndarray:
    """Sample indices where the heading reference steps from one held value to another.

    Parameters
    ----------
    result : Result
        The run; its ``heading_references`` (none: no switches).
    hold : float
        A change counts as a step only if the reference is constant for at least ``hold``
        [s] before and after it, so a reference that moves every sample (LOS guidance) has
        none, and a heading schedule has one per switching instant.

    Returns
    -------
    ndarray of int
        The index of the first sample at each new value, increasing.
    """
    hold = check_real("hold", hold, minimum=0.0, unit="s")
    refs = result.heading_references
    if refs is None or result.time.size < 2:
        return np.empty(0, dtype=int)
    refs = np.asarray(refs, dtype=float)
    same = (refs[1:] == refs[:-1]) | (np.isnan(refs[1:]) & np.isnan(refs[:-1]))
    edges = np.concatenate([[0], np.flatnonzero(~same) + 1, [refs.size]])
    held = np.diff(edges) * result.sample_time >= hold - 1e-9  # each constant stretch
    steps = [edges[k] for k in range(1, edges.size - 1) if held[k - 1] and held[k]]
    return np.asarray(steps, dtype=int)


def plot_heading(result: Result, running_mean_period: float | None = None) -> Figure:
    """Heading over time, with its reference and optionally its running mean.

    Parameters
    ----------
    result : Result
        The run.
    running_mean_period : float, optional
        Also draw the centred moving average of the heading over windows of this length [s]
        (typically one gait period ``2 pi / omega``), which removes the oscillation at the
        gait frequency. The average restarts at every step of the heading reference
        (:func:`heading_switches` with ``hold`` half the period): no window spans a step.

    Returns
    -------
    Figure
        One axes: heading ``varphi`` [rad] (``C0``), ``heading_references`` as a black dashed
        step line where the run has them, the running mean (``C2``, one line per stretch
        between steps, each gid ``"running_mean"``), against time [s].

    Raises
    ------
    ValueError
        For a non-positive period or one longer than the run.
    """
    result = check_result(result)
    fig, (ax,) = take_rows(3.0)
    Margins().apply(fig)
    t = result.time
    heading = result.heading
    ax.plot(t, heading, label=r"heading $\varphi$", gid="measured", **MEASURED)
    refs = result.heading_references
    if refs is not None and np.any(np.isfinite(refs)):
        ax.plot(t, refs, drawstyle="steps-post", label="reference", gid="reference", **REFERENCE)
    if running_mean_period is not None:
        window = _window(t, running_mean_period)
        bounds = [0, *heading_switches(result, 0.5 * running_mean_period), t.size]
        label = f"running mean ({running_mean_period:.3g} s)"
        for start, stop in zip(bounds[:-1], bounds[1:], strict=True):
            centre, mean = _running_mean(t[start:stop], heading[start:stop], window)
            if centre.size:
                ax.plot(centre, mean, label=label, gid="running_mean", **RUNNING_MEAN)
                label = "_nolegend_"
    ax.set_xlabel("time $t$ [s]")
    ax.set_ylabel(r"$\varphi$ [rad]")
    ax.set_title("Heading", fontsize=11, loc="left", y=1.0)  # a fixed height: cheaper draw
    axes_legend(ax)
    return fig
