"""The trajectory figure of a run: the CM path in the plane with the body drawn along it.

Like every run figure it is a new :class:`matplotlib.figure.Figure` built without pyplot.
The bodies' link end points come from the model (:func:`uwsnake.plots.sampling.trajectory_bodies`)
unless the caller gives them: the figure processes of :mod:`uwsnake.plots.render` are given
them, and never import the model.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from matplotlib.figure import Figure

from uwsnake.plots.robot import CurrentArrowStyle, RobotDrawer, RobotStyle, draw_current
from uwsnake.plots.sampling import body_indices, trajectory_bodies
from uwsnake.plots.style import MEASURED, WIDTH, Margins, check_result, take_rows
from uwsnake.sim.result import Result

__all__ = ["plot_trajectory"]

#: The bodies of the trajectory figure (the body colour is set per instant, light to dark).
_BODY_STYLE = RobotStyle(
    body_width=1.8,
    link_end_size=2.5,
    head_link_width=2.4,
    head_size=5.0,
    head_edge_width=0.5,
    cm_colour=None,
    trail_colour=None,
)
_CURRENT_ARROW = CurrentArrowStyle(anchor=(0.06, 0.9), length=28.0, linewidth=1.8, fontsize=8)


def plot_trajectory(
    result: Result,
    *,
    body_every: float | None = None,
    n_bodies: int = 6,
    bodies: np.ndarray | None = None,
) -> Figure:
    """CM path in the plane with the robot's body drawn at regular instants.

    Parameters
    ----------
    result : Result
        The run.
    body_every : float, optional
        Draw the body every ``body_every`` seconds from the first sample on [s].
    n_bodies : int
        Otherwise draw it at this many evenly spaced samples, first and last included.
    bodies : ndarray, shape (B, n + 1, 2), optional
        The link end points at those B samples [m], as
        :func:`~uwsnake.plots.sampling.trajectory_bodies` computes them with the same
        ``body_every`` and ``n_bodies``; computed here if not given.

    Returns
    -------
    Figure
        One axes, equal aspect, [m]: the CM path (``C0``), its start (white circle), each
        sampled body as a grey polyline through the ``n + 1`` link end points (tail to head),
        the head link in red with a red dot at the head end, the time of each body, and an
        arrow showing the ocean current if it is nonzero.

    Raises
    ------
    ValueError
        For ``body_every <= 0`` or ``n_bodies < 1``, or ``bodies`` of another shape.
    """
    result = check_result(result)
    indices = body_indices(result.time, body_every=body_every, n_bodies=n_bodies)
    if bodies is None:
        bodies = trajectory_bodies(result, body_every=body_every, n_bodies=n_bodies)
    bodies = np.asarray(bodies, dtype=float)
    expected = (len(indices), result.params.n_links + 1, 2)
    if bodies.shape != expected:
        raise ValueError(f"bodies has shape {bodies.shape}; expected {expected} (B, n + 1, 2)")
    cm = result.cm_position
    points = np.concatenate([cm, bodies.reshape(-1, 2)])
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = 0.1 * result.params.n_links * result.params.link_length
    lo, hi = lo - pad, hi + pad
    extent = hi - lo
    # size the figure to the data so equal axes fill it: axes ~ (WIDTH - 0.9) in wide
    height = float(np.clip((WIDTH - 0.9) * extent[1] / extent[0] + 1.3, 2.4, 7.5))
    fig, (ax,) = take_rows(height, tight_x=False)
    Margins(top=0.55).apply(fig)  # the legend, then the title, above the axes
    ax.plot(cm[:, 0], cm[:, 1], label="CM path", gid="cm_path", **MEASURED)
    shades = np.linspace(0.65, 0.15, len(indices)) if len(indices) > 1 else [0.25]
    for k, (index, body) in enumerate(zip(indices, bodies, strict=True)):
        style = dataclasses.replace(_BODY_STYLE, body_colour=str(shades[k]))
        RobotDrawer(ax, style, labels=k == 0).draw(body)
        ax.annotate(
            f"{result.time[index]:.4g} s",
            (body.mean(axis=0)[0], body[:, 1].max()),
            xytext=(0, 6),
            textcoords="offset points",
            ha="center",
            va="bottom",
            fontsize=8,
            color="0.2",
        )
    ax.plot(
        cm[0, 0],
        cm[0, 1],
        linestyle="none",
        marker="o",
        markersize=7,
        markerfacecolor="w",
        markeredgecolor="k",
        label="start",
        gid="start",
        zorder=6,
    )
    draw_current(ax, result.params.current, style=_CURRENT_ARROW)
    ax.update_datalim([lo, hi])
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("$x$ [m]")
    ax.set_ylabel("$y$ [m]")
    ax.set_title("Trajectory", fontsize=11, y=1.0)  # a fixed height: cheaper draw
    fig.legend(loc="outside upper center", ncols=4, fontsize=9, frameon=False)
    return fig
