"""Animate a run: the swimming robot as an MP4 video or an animated GIF.

Each frame shows the robot as :class:`uwsnake.plots.robot.RobotDrawer` draws it, its CM
and CM trail, a time stamp and the ocean current's arrow; the axes follow the robot or are
fixed to the whole path. Frames are rendered on matplotlib's Agg canvas (no pyplot) and
encoded by :func:`uwsnake.plots.video.write_video` (ffmpeg: H.264 MP4 or a GIF), atomically.
Frame ``k`` shows the sample nearest to ``t0 + k speed / fps`` (:func:`frame_indices`).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.text import Text

from uwsnake.io.load import load_run
from uwsnake.models import FullModel
from uwsnake.plots.frames import frame_indices
from uwsnake.plots.robot import (
    CurrentArrowStyle,
    RobotDrawer,
    RobotStyle,
    draw_current,
    robot_pose,
)
from uwsnake.plots.style import check_result, style_axes
from uwsnake.plots.video import check_video_path, write_video
from uwsnake.progress import progress_bar, wants_progress
from uwsnake.sim.result import Result
from uwsnake.validation import check_real

__all__ = ["VIEWS", "FrameData", "SwimAnimation", "animate_run", "frame_indices"]

#: Axes modes: follow the robot's CM, or fixed to the whole path.
VIEWS = ("follow", "fixed")
#: Animations of at least this many frames show a progress bar on a terminal.
ANIMATION_PROGRESS_FRAMES = 100

_MOVING = ("trail", "body", "head_link", "head", "cm", "time")  # redrawn at every frame
_AXES_RECT = (0.1, 0.09, 0.86, 0.82)  # left, bottom, width, height (figure fraction)
_STAMP: dict[str, Any] = dict(ha="left", va="top", fontsize=11, family="monospace", zorder=7)
_STAMP_BOX: dict[str, Any] = dict(boxstyle="round,pad=0.25", facecolor="white", alpha=0.8, lw=0)
_CURRENT_ARROW = CurrentArrowStyle(
    anchor=(0.08, 0.80), length=30.0, linewidth=2.0, fontsize=9, zorder=7
)


@dataclass(frozen=True)
class FrameData:
    """What one frame shows, in data coordinates [m].

    Attributes
    ----------
    frame : int
        Frame number k.
    index : int
        Sample index shown.
    time : float
        Sample instant [s].
    body : ndarray, shape (n + 1, 2)
        Link end points from the tail end to the head end.
    head : ndarray, shape (2,)
        The head end (``body[-1]``).
    cm : ndarray, shape (2,)
        Centre of mass.
    trail : ndarray, shape (m, 2)
        CM path shown behind the robot, oldest first, ending at ``cm``.
    xlim, ylim : tuple of float
        Axes limits.
    """

    frame: int
    index: int
    time: float
    body: np.ndarray
    head: np.ndarray
    cm: np.ndarray
    trail: np.ndarray
    xlim: tuple[float, float]
    ylim: tuple[float, float]


class SwimAnimation:
    """The frames of a run's animation: their data, their artists, their pixels.

    Parameters
    ----------
    result : Result
        The run.
    fps : float
        Frames per second of the video.
    speed : float
        Playback speed relative to real time.
    trail : float, optional
        Length of the CM trail [s]; ``None`` (default) the whole path so far, ``0`` none.
    view : {"follow", "fixed"}
        Axes centred on the CM (1.2 body lengths high), or fitted to the whole path.
    size : tuple of int
        Frame size (width, height) in pixels, both even (H.264 needs even sizes).
    dpi : float, optional
        Render resolution [dots per inch] (text and line size relative to the frame);
        default ``width / 8`` (an 8-inch figure, so every frame size looks alike).

    Raises
    ------
    ValueError
        For invalid arguments, naming them.
    """

    def __init__(
        self,
        result: Result,
        *,
        fps: float = 25.0,
        speed: float = 1.0,
        trail: float | None = None,
        view: str = "follow",
        size: tuple[int, int] = (800, 600),
        dpi: float | None = None,
    ) -> None:
        check_result(result, purpose="animate")
        if view not in VIEWS:
            raise ValueError(f"view={view!r}; valid: {VIEWS}")
        if trail is not None:
            trail = check_real("trail", trail, minimum=0.0, unit="s")
        try:
            width, height = (int(v) for v in size)
        except (TypeError, ValueError):
            raise ValueError(f"size={size!r} is not a pair of integers") from None
        if width < 64 or height < 64 or width % 2 or height % 2:
            raise ValueError(f"size={size!r} must be two even numbers of pixels >= 64")
        self.result = result
        self.fps = check_real("fps", fps, positive=True)
        self.speed = check_real("speed", speed, positive=True)
        self.trail = trail
        self.view = view
        self.size = (width, height)
        self.dpi = width / 8.0 if dpi is None else check_real("dpi", dpi, positive=True)
        self.indices = frame_indices(result.time, self.fps, speed=self.speed)
        self._bodies = robot_pose(FullModel(result.params), result.states[self.indices]).body
        self._cm = result.cm_position
        self._box_aspect = (_AXES_RECT[2] * width) / (_AXES_RECT[3] * height)
        self._fixed_limits = self._limits_fixed() if view == "fixed" else None
        self.figure, self.axes, self._robot, self._stamp, self._artists = self._build()
        self._canvas = FigureCanvasAgg(self.figure)
        self._background = None

    def __len__(self) -> int:
        """Number of frames."""
        return int(self.indices.size)

    @property
    def body_length(self) -> float:
        """Length of the robot, n times the link length [m]."""
        return self.result.params.n_links * self.result.params.link_length

    def _fit(self, centre: np.ndarray, half: np.ndarray) -> tuple[tuple, tuple]:
        """Limits around ``centre`` with at least ``half`` extents and the axes box's aspect."""
        hx, hy = float(half[0]), float(half[1])
        if hx < hy * self._box_aspect:
            hx = hy * self._box_aspect
        else:
            hy = hx / self._box_aspect
        cx, cy = float(centre[0]), float(centre[1])
        return (cx - hx, cx + hx), (cy - hy, cy + hy)

    def _limits_fixed(self) -> tuple[tuple, tuple]:
        points = np.concatenate([self._cm, self._bodies.reshape(-1, 2)])
        lo, hi = points.min(axis=0), points.max(axis=0)
        half = 0.5 * (hi - lo) + 0.1 * self.body_length
        return self._fit(0.5 * (lo + hi), half)

    def _check_frame(self, k: int) -> int:
        if (
            isinstance(k, bool)
            or not isinstance(k, int | np.integer)
            or not -len(self) <= k < len(self)
        ):
            raise ValueError(f"frame {k!r} is not a frame number in 0..{len(self) - 1}")
        return int(k) % len(self)

    def frame_data(self, k: int) -> FrameData:
        """Return what frame ``k`` shows (computed from the result, not from the artists).

        Parameters
        ----------
        k : int
            Frame number, ``0 <= k < len(self)`` (negative counts from the end).

        Returns
        -------
        FrameData
            The frame's sample, body, CM, trail and axes limits.
        """
        k = self._check_frame(k)
        index = int(self.indices[k])
        t = self.result.time
        if self.trail is None:
            start = 0
        else:
            start = int(np.searchsorted(t, t[index] - self.trail - 1e-9 * max(1.0, abs(t[index]))))
        trail = self._cm[min(start, index) : index + 1]
        body = self._bodies[k]
        cm = self._cm[index]
        if self._fixed_limits is not None:
            xlim, ylim = self._fixed_limits
        else:
            half = np.full(2, 0.6 * self.body_length)
            xlim, ylim = self._fit(cm, half)
        return FrameData(
            frame=k,
            index=index,
            time=float(t[index]),
            body=body.copy(),
            head=body[-1].copy(),
            cm=cm.copy(),
            trail=trail.copy(),
            xlim=xlim,
            ylim=ylim,
        )

    def _build(self) -> tuple[Figure, Axes, RobotDrawer, Text, dict[str, Artist]]:
        width, height = self.size
        fig = Figure(figsize=(width / self.dpi, height / self.dpi), dpi=self.dpi)
        ax = fig.add_axes(_AXES_RECT)
        ax.set_xlabel("$x$ [m]")
        ax.set_ylabel("$y$ [m]")
        style_axes(ax, tight_x=False)
        ax.set_autoscale_on(False)
        name = self.result.metadata.get("scenario")
        # a fixed title position spares matplotlib re-placing it at every frame
        ax.set_title(str(name) if name else "uwsnake run", fontsize=11, loc="left", y=1.0, pad=6)
        robot = RobotDrawer(ax, RobotStyle())
        stamp = ax.text(0.02, 0.97, "", transform=ax.transAxes, bbox=_STAMP_BOX, **_STAMP)
        artists: dict[str, Artist] = {**robot.artists, "time": stamp}
        arrow = draw_current(ax, self.result.params.current, style=_CURRENT_ARROW)
        if arrow is not None:
            artists["current"] = arrow
        # the legend sits above the axes, where it cannot hide the robot
        ax.legend(
            loc="lower right",
            bbox_to_anchor=(1.0, 1.0),
            ncols=4,
            fontsize=8,
            frameon=False,
            borderaxespad=0.2,
            handlelength=1.8,
        )
        if self._fixed_limits is not None:
            # fixed axes: draw the background once, then only the moving artists (blitting)
            ax.set_xlim(*self._fixed_limits[0])
            ax.set_ylim(*self._fixed_limits[1])
            for name in _MOVING:
                artists[name].set_animated(True)
        return fig, ax, robot, stamp, artists

    def draw(self, k: int) -> dict[str, Artist]:
        """Update the artists to frame ``k`` and return them by name.

        Parameters
        ----------
        k : int
            Frame number, ``0 <= k < len(self)`` (negative counts from the end).

        Returns
        -------
        dict of str to Artist
            ``"trail"``, ``"body"``, ``"head_link"``, ``"head"``, ``"cm"`` (Line2D),
            ``"time"`` (Text) and, with a nonzero current, ``"current"`` (the arrow).
        """
        data = self.frame_data(k)
        a = self._artists
        self._robot.draw(data.body, cm=data.cm, trail=data.trail)
        label = f"t = {data.time:7.2f} s"
        if self.speed != 1.0:
            label += f"  ({self.speed:g}x)"
        self._stamp.set_text(label)
        self.axes.set_xlim(*data.xlim)
        self.axes.set_ylim(*data.ylim)
        return dict(a)

    def artist_data(self, k: int) -> dict[str, object]:
        """Draw frame ``k`` and read back what its artists hold.

        Parameters
        ----------
        k : int
            Frame number, ``0 <= k < len(self)`` (negative counts from the end).

        Returns
        -------
        dict
            ``"trail"``, ``"body"``, ``"head_link"``, ``"head"``, ``"cm"``: ``(m, 2)`` data
            [m]; ``"time"``: the stamp's text; ``"xlim"``, ``"ylim"``; ``"head_pixel"``: the
            head marker's centre in :meth:`render`'s pixels (column, row from the top).
        """
        self.draw(k)
        lines = self._robot.artists  # the artists draw() returns, as Line2D
        data: dict[str, object] = {
            name: np.asarray(lines[name].get_xydata(), dtype=np.float64)
            for name in ("trail", "body", "head_link", "head", "cm")
        }
        data["time"] = self._stamp.get_text()
        data["xlim"] = tuple(self.axes.get_xlim())
        data["ylim"] = tuple(self.axes.get_ylim())
        x, y = self.axes.transData.transform(np.asarray(lines["head"].get_xydata())[0])
        data["head_pixel"] = (float(x), float(self.size[1] - y))
        return data

    def render(self, k: int) -> np.ndarray:
        """Draw frame ``k`` and return its pixels.

        Parameters
        ----------
        k : int
            Frame number, ``0 <= k < len(self)`` (negative counts from the end).

        Returns
        -------
        numpy.ndarray
            The RGB pixels, shape (height, width, 3), uint8.
        """
        artists = self.draw(k)
        if self._fixed_limits is None:
            self._canvas.draw()
        else:
            if self._background is None:
                self._canvas.draw()
                self._background = self._canvas.copy_from_bbox(self.figure.bbox)
            self._canvas.restore_region(self._background)
            for name in _MOVING:
                self.axes.draw_artist(artists[name])
        rgba = np.asarray(self._canvas.buffer_rgba())
        if rgba.shape[:2] != (self.size[1], self.size[0]):
            raise RuntimeError(f"rendered {rgba.shape[1]}x{rgba.shape[0]}; expected {self.size}")
        return np.ascontiguousarray(rgba[..., :3])

    def frames(self) -> Iterator[np.ndarray]:
        """Yield the pixels of every frame in order (see :meth:`render`).

        Yields
        ------
        ndarray, shape (height, width, 3)
            The RGB pixels of one frame (uint8).
        """
        for k in range(len(self)):
            yield self.render(k)

    def save(self, out_path: str | os.PathLike) -> Path:
        """Write the animation to ``out_path`` (``.mp4`` or ``.gif``), atomically.

        Parameters
        ----------
        out_path : str or os.PathLike
            The video file; its suffix, ``.mp4`` or ``.gif``, chooses the format.

        Returns
        -------
        Path
            The MP4 or GIF file written, ``out_path`` as a Path.

        Raises
        ------
        ValueError
            For an unknown suffix, a GIF above 50 frames/s, or a directory not writable.
        RuntimeError
            If ffmpeg fails (with its error output).
        """
        path = check_video_path(out_path, fps=self.fps)
        sample = None
        if path.suffix.lower() == ".gif":  # the palette: the colours of the first and last frames
            sample = np.concatenate([self.render(0), self.render(len(self) - 1)], axis=0)
        show = wants_progress(None, len(self), threshold=ANIMATION_PROGRESS_FRAMES)
        with progress_bar(len(self), unit="frame", show=show) as bar:
            frames = (bar.update() or frame for frame in self.frames())
            return write_video(path, frames, size=self.size, fps=self.fps, palette_sample=sample)


def _as_result(run_dir_or_result: object) -> Result:
    if isinstance(run_dir_or_result, Result):
        return run_dir_or_result
    if isinstance(run_dir_or_result, str | os.PathLike):
        return load_run(run_dir_or_result)
    raise ValueError(f"{run_dir_or_result!r} is neither a run directory nor a Result")


def animate_run(
    run_dir_or_result: str | os.PathLike | Result,
    out_path: str | os.PathLike,
    *,
    fps: float = 25.0,
    speed: float = 1.0,
    trail: float | None = None,
    view: str = "follow",
    size: tuple[int, int] = (800, 600),
    dpi: float | None = None,
) -> Path:
    """Render the swimming robot of a run to an MP4 or GIF file (by suffix), atomically.

    Parameters
    ----------
    run_dir_or_result : str, PathLike or Result
        A run directory (loaded with :func:`uwsnake.io.load.load_run`) or a Result.
    out_path : str or PathLike
        Target file, ending in ``.mp4`` or ``.gif``.
    fps : float
        Frames per second of the video (at most 50 for a GIF).
    speed : float
        Playback speed relative to real time (``floor(duration fps / speed) + 1`` frames).
    trail : float, optional
        Length of the CM trail [s]; ``None`` shows the whole path so far, ``0`` none.
    view : {"follow", "fixed"}
        Axes following the robot, or fixed to the whole path.
    size : tuple of int
        Frame size (width, height) [pixels], both even.
    dpi : float, optional
        Render resolution (sets the text size relative to the frame; default ``width / 8``).

    Returns
    -------
    Path
        The video of the run, at ``out_path``.

    Raises
    ------
    ValueError
        For an unknown suffix, a bad run directory, output path or option (named).
    RuntimeError
        If ffmpeg fails.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
    >>> from uwsnake.control import JointPD
    >>> from uwsnake.plots.animation import animate_run
    >>> model = FullModel(SnakeParams.paper())
    >>> result = simulate(model, JointPD(9, 0.01), LateralUndulation(8), duration=0.5)
    >>> gif = animate_run(result, pathlib.Path(tempfile.mkdtemp()) / "swim.gif", fps=4,
    ...                   size=(160, 120))
    >>> gif.suffix, gif.stat().st_size > 0  # floor(0.5 s * 4 fps) + 1 = 3 frames
    ('.gif', True)
    """
    path = check_video_path(out_path, fps=fps)  # fail before loading or rendering anything
    result = _as_result(run_dir_or_result)
    animation = SwimAnimation(
        result, fps=fps, speed=speed, trail=trail, view=view, size=size, dpi=dpi
    )
    return animation.save(path)
