"""The robot drawer: the swimming robot's pose and the ocean current in matplotlib axes.

One function turns full-model states into what is drawn (:func:`robot_pose`: the link end
points from :meth:`uwsnake.models.FullModel.link_endpoints` and the CM from the state), and
one class draws a pose (:class:`RobotDrawer`: the body through the link end points, tail to
head, the head link and the head end in the head colour, the CM and its trail). The run
figures (:func:`uwsnake.plots.trajectory.plot_trajectory`), the animation
(:class:`uwsnake.plots.animation.SwimAnimation`) and the Gymnasium env's off-screen renderer
(:class:`uwsnake.envs.render.SwimRenderer`) all draw with them, each in its own
:class:`RobotStyle`; :func:`draw_current` adds the arrow of a nonzero ocean current.

Nothing here imports pyplot: the drawer works on any :class:`matplotlib.axes.Axes`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.text import Annotation

if TYPE_CHECKING:  # the model's compiled kernels are not imported with the drawer
    from uwsnake.models import FullModel

__all__ = [
    "CurrentArrowStyle",
    "RobotDrawer",
    "RobotPose",
    "RobotStyle",
    "draw_current",
    "robot_pose",
]


class RobotPose(NamedTuple):
    """Where the robot is at one or more instants [m].

    Attributes
    ----------
    body : ndarray, shape (..., n + 1, 2)
        Link end points from the tail end of link 1 to the head end of link n.
    cm : ndarray, shape (..., 2)
        Centre of mass p.
    """

    body: np.ndarray
    cm: np.ndarray


def robot_pose(model: FullModel, states: np.ndarray) -> RobotPose:
    """The drawn geometry of full-model states: link end points and CM.

    Parameters
    ----------
    model : FullModel
        The robot.
    states : ndarray, shape (2n + 4,) or (N, 2n + 4)
        Full-model states.

    Returns
    -------
    RobotPose
        ``body`` of shape (..., n + 1, 2) (tail to head) and ``cm`` of shape (..., 2) [m].
    """
    states = np.asarray(states, dtype=float)
    return RobotPose(model.link_endpoints(states), states[..., model.layout.position].copy())


@dataclass(frozen=True)
class RobotStyle:
    """How :class:`RobotDrawer` draws the robot (matplotlib colours; sizes in points).

    The defaults are the animation's look.

    Attributes
    ----------
    body_colour : str
        Colour of the body line through the link end points.
    body_width : float
        Width of the body line.
    link_end_size : float
        Size of the dots on the body line at every link end; 0 draws none.
    joint_colour : str or None
        Colour of separate dots on the joints (the inner link ends), drawn over the body;
        None draws none.
    joint_size : float
        Size of those joint dots.
    head_colour : str
        Colour of the head link and of the head-end marker.
    head_link_width : float or None
        Width of the head link drawn over the body; None leaves it in the body colour.
    head_size : float
        Size of the head-end marker.
    head_edge_width : float or None
        Width of the head marker's black rim; None draws it without a rim.
    cm_colour : str or None
        Colour of the CM cross; None draws no CM.
    cm_size : float
        Size of the CM cross.
    trail_colour : str or None
        Colour of the CM trail; None draws no trail.
    trail_width : float
        Width of the CM trail.
    zorder : float
        Stacking order of the body; the joints and head link lie 1 above it, the head 2, the
        CM 3 (the trail keeps matplotlib's default for lines).
    """

    body_colour: str = "0.25"
    body_width: float = 2.6
    link_end_size: float = 3.5
    joint_colour: str | None = None
    joint_size: float = 2.5
    head_colour: str = "tab:red"
    head_link_width: float | None = 3.2
    head_size: float = 8.0
    head_edge_width: float | None = 0.6
    cm_colour: str | None = "k"
    cm_size: float = 9.0
    trail_colour: str | None = "C0"
    trail_width: float = 1.3
    zorder: float = 3.0


def _markers(
    ax: Axes, marker: str, *, size: float, colour: str, zorder: float, **kwargs: Any
) -> Line2D:
    """An empty line of unconnected ``marker`` markers on ``ax`` (data set when drawn)."""
    (line,) = ax.plot(
        [],
        [],
        linestyle="none",
        marker=marker,
        markersize=size,
        color=colour,
        zorder=zorder,
        **kwargs,
    )
    return line


class RobotDrawer:
    """The artists of one robot pose in ``ax``, updated by :meth:`draw`.

    The artists are created empty, in this order (which is also the legend's): ``"trail"``,
    ``"body"``, ``"joints"``, ``"head_link"``, ``"head"``, ``"cm"``, each only if ``style``
    draws it. Every artist's gid is its name.

    Parameters
    ----------
    ax : Axes
        Where to draw.
    style : RobotStyle
        How to draw.
    labels : bool
        Give the artists legend labels (``"CM trail"``, ``"body"``, ``"head"``, ``"CM"``).
    """

    def __init__(self, ax: Axes, style: RobotStyle, *, labels: bool = True) -> None:
        self.axes = ax
        self.style = style

        def label(text: str) -> str | None:
            return text if labels else None

        z = style.zorder
        artists: dict[str, Line2D] = {}
        if style.trail_colour is not None:
            (artists["trail"],) = ax.plot(
                [],
                [],
                color=style.trail_colour,
                linewidth=style.trail_width,
                label=label("CM trail"),
            )
        (artists["body"],) = ax.plot(
            [],
            [],
            color=style.body_colour,
            linewidth=style.body_width,
            marker="o" if style.link_end_size > 0 else "None",
            markersize=style.link_end_size,
            solid_capstyle="round",
            label=label("body"),
            zorder=z,
        )
        if style.joint_colour is not None:
            artists["joints"] = _markers(
                ax, "o", size=style.joint_size, colour=style.joint_colour, zorder=z + 1
            )
        if style.head_link_width is not None:
            (artists["head_link"],) = ax.plot(
                [],
                [],
                color=style.head_colour,
                linewidth=style.head_link_width,
                solid_capstyle="round",
                zorder=z + 1,
            )
        rim: dict[str, Any] = {}
        if style.head_edge_width is not None:
            rim = {"markeredgecolor": "k", "markeredgewidth": style.head_edge_width}
        artists["head"] = _markers(
            ax,
            "o",
            size=style.head_size,
            colour=style.head_colour,
            zorder=z + 2,
            label=label("head"),
            **rim,
        )
        if style.cm_colour is not None:
            artists["cm"] = _markers(
                ax,
                "+",
                size=style.cm_size,
                colour=style.cm_colour,
                zorder=z + 3,
                label=label("CM"),
            )
        for name, artist in artists.items():
            artist.set_gid(name)
        self.artists = artists

    def draw(
        self,
        body: np.ndarray,
        *,
        cm: np.ndarray | None = None,
        trail: np.ndarray | None = None,
    ) -> dict[str, Line2D]:
        """Show the pose ``body`` (and ``cm``, ``trail`` where the style draws them).

        Parameters
        ----------
        body : ndarray, shape (n + 1, 2)
            Link end points, tail to head [m] (:attr:`RobotPose.body`).
        cm : ndarray, shape (2,), optional
            Centre of mass [m]; required if the style draws it.
        trail : ndarray, shape (m, 2), optional
            CM path to show, oldest first [m]; empty if not given.

        Returns
        -------
        dict of str to Line2D
            The artists by name.
        """
        a = self.artists
        a["body"].set_data(body[:, 0], body[:, 1])
        if "joints" in a:
            a["joints"].set_data(body[1:-1, 0], body[1:-1, 1])
        if "head_link" in a:
            a["head_link"].set_data(body[-2:, 0], body[-2:, 1])
        a["head"].set_data(body[-1:, 0], body[-1:, 1])
        if "cm" in a:
            if cm is None:
                raise ValueError("cm=None, but the style draws the CM; give its position [m]")
            a["cm"].set_data([cm[0]], [cm[1]])
        if "trail" in a:
            points = np.empty((0, 2)) if trail is None else np.asarray(trail, float).reshape(-1, 2)
            a["trail"].set_data(points[:, 0], points[:, 1])
        return dict(a)


@dataclass(frozen=True)
class CurrentArrowStyle:
    """Where and how :func:`draw_current` draws the ocean current's arrow.

    Attributes
    ----------
    anchor : tuple of float
        The arrow's head, in axes fraction.
    length : float
        The arrow's length [pt].
    linewidth : float
        Its line width [pt].
    fontsize : float
        Size of the label ``"current <speed> m/s"`` [pt].
    colour : str
        Colour of the arrow and label.
    label_below : bool
        Put the label centred below everywhere the arrow can reach, instead of to the right
        of its head.
    zorder : float, optional
        Stacking order of the arrow and label (matplotlib's default if None).
    """

    anchor: tuple[float, float]
    length: float
    linewidth: float
    fontsize: float
    colour: str = "C2"
    label_below: bool = False
    zorder: float | None = None


def draw_current(
    ax: Axes, current: np.ndarray | tuple[float, float], *, style: CurrentArrowStyle
) -> Annotation | None:
    """Draw an arrow along the ocean current, with its speed, if the current is nonzero.

    Parameters
    ----------
    ax : Axes
        Where to draw.
    current : array-like, shape (2,)
        Current velocity ``V_c`` [m/s].
    style : CurrentArrowStyle
        Placement and look.

    Returns
    -------
    Annotation or None
        The arrow (gid ``"current"``; its text offset ``xyann`` points from the head to the
        tail, in points), or None for no current.
    """
    current = np.asarray(current, dtype=float)
    speed = float(np.hypot(*current))
    if speed == 0:
        return None
    direction = current / speed
    layer: dict[str, Any] = {} if style.zorder is None else {"zorder": style.zorder}
    arrow = ax.annotate(
        "",
        xy=style.anchor,
        xycoords="axes fraction",
        xytext=(-direction[0] * style.length, -direction[1] * style.length),
        textcoords="offset points",
        arrowprops={"arrowstyle": "-|>", "color": style.colour, "linewidth": style.linewidth},
        gid="current",
        **layer,
    )
    if style.label_below:
        alignment: dict[str, Any] = {"ha": "center", "va": "top"}
        offset = (0.0, -(style.length + 4.0))
    else:
        alignment = {"ha": "left", "va": "center"}
        offset = (style.length * 0.5 + 6.0, 0.0)
    ax.annotate(
        f"current {speed:.3g} m/s",
        xy=style.anchor,
        xycoords="axes fraction",
        xytext=offset,
        textcoords="offset points",
        fontsize=style.fontsize,
        color=style.colour,
        **alignment,
        **layer,
    )
    return arrow
