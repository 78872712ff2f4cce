"""Off-screen RGB rendering of a swimming snake robot with matplotlib's Agg canvas.

Uses :class:`matplotlib.figure.Figure` with :class:`matplotlib.backends.backend_agg.
FigureCanvasAgg` directly (no pyplot, no GUI backend), so it runs headless. The robot, its
CM and CM trail are drawn by :class:`uwsnake.plots.robot.RobotDrawer`, like the run figures
and the animation, in the env's own colours.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MultipleLocator

from uwsnake.deprecation import keyword_only_after
from uwsnake.models import FullModel
from uwsnake.plots.robot import (
    CurrentArrowStyle,
    RobotDrawer,
    RobotStyle,
    draw_current,
    robot_pose,
)
from uwsnake.validation import check_integer, check_real

__all__ = ["GRID_SPACING", "SwimRenderer"]

#: Spacing of the world-fixed grid [m] (it shows the motion under the following camera).
GRID_SPACING = 0.25

_WATER = "#dcecf5"
_CURRENT_ARROW = CurrentArrowStyle(
    anchor=(0.88, 0.9), length=28.0, linewidth=1.5, fontsize=7, colour="#00798c", label_below=True
)
_DPI = 100


class SwimRenderer:
    """Draw the robot, its CM trail and the ocean current into an RGB array.

    The camera follows the CM; the view spans ``view_scale`` body lengths.

    Parameters
    ----------
    model : FullModel
        The robot (for its kinematics and current).
    width, height : int
        Image size [pixels], >= 16.
    view_scale : float
        Width of the view in body lengths (> 0).
    path_heading : float, optional
        Direction [rad] of the straight path through the origin to draw, if any.
    """

    def __init__(
        self,
        model: FullModel,
        *,
        width: int = 480,
        height: int = 480,
        view_scale: float = 1.6,
        path_heading: float | None = None,
    ) -> None:
        self.model = model
        self.width = width = check_integer("width", width, minimum=16)
        self.height = height = check_integer("height", height, minimum=16)
        view_scale = check_real("view_scale", view_scale, positive=True)
        params = model.params
        body = params.n_links * params.link_length
        self._half_x = 0.5 * view_scale * body
        self._half_y = self._half_x * height / width
        self._figure = Figure(figsize=(width / _DPI, height / _DPI), dpi=_DPI, facecolor=_WATER)
        self._canvas = FigureCanvasAgg(self._figure)
        ax = self._figure.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.set_facecolor(_WATER)
        ax.set_aspect("equal")
        ax.xaxis.set_major_locator(MultipleLocator(GRID_SPACING))
        ax.yaxis.set_major_locator(MultipleLocator(GRID_SPACING))
        ax.grid(True, color="#b7d3e3", linewidth=0.8)
        ax.tick_params(labelbottom=False, labelleft=False, length=0)
        for spine in ax.spines.values():
            spine.set_visible(False)
        self._axes = ax
        if path_heading is not None:
            ax.axline(
                (0.0, 0.0),
                (math.cos(path_heading), math.sin(path_heading)),
                color="#3a7d44",
                linestyle="--",
                linewidth=1.2,
            )
        # line width ~ the drawn link diameter: about 1/25 of the body length on screen
        body_width = max(2.0, 0.04 * body / (2 * self._half_x) * width * 72 / _DPI)
        style = RobotStyle(
            body_colour="#2f3b45",
            body_width=body_width,
            link_end_size=0.0,
            joint_colour="#c9d3da",
            joint_size=2.5,
            head_colour="#d1495b",
            head_link_width=None,
            head_size=body_width,
            head_edge_width=None,
            cm_colour="#edae49",
            cm_size=6.0,
            trail_colour="#6a8caf",
            trail_width=1.0,
        )
        self._robot = RobotDrawer(ax, style, labels=False)
        self._text = ax.text(
            0.02, 0.98, "", transform=ax.transAxes, va="top", ha="left", fontsize=8
        )
        draw_current(ax, params.current, style=_CURRENT_ARROW)

    @keyword_only_after
    def render(self, state: np.ndarray, trail: np.ndarray, *, time: float) -> np.ndarray:
        """Return the image of ``state`` with the CM ``trail`` (N, 2) at ``time`` [s].

        Parameters
        ----------
        state : ndarray, shape (2n + 4,)
            Full-model state.
        trail : ndarray, shape (N, 2)
            Past CM positions [m] (may be empty).
        time : float
            Time shown in the corner [s].

        Returns
        -------
        ndarray, shape (height, width, 3), uint8
            The RGB frame, centred on the CM.
        """
        pose = robot_pose(self.model, state)
        self._robot.draw(pose.body, cm=pose.cm, trail=trail)
        cx, cy = pose.cm
        self._axes.set_xlim(cx - self._half_x, cx + self._half_x)
        self._axes.set_ylim(cy - self._half_y, cy + self._half_y)
        self._text.set_text(f"t = {time:.2f} s   grid {GRID_SPACING:g} m")
        self._canvas.draw()
        return np.array(np.asarray(self._canvas.buffer_rgba())[..., :3], dtype=np.uint8)

    def close(self) -> None:
        """Drop the figure."""
        self._figure.clear()
