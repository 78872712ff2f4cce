"""Render a run's figures to PNG bytes, the jobs shared between this process and forked ones.

A run's figures are independent (:func:`uwsnake.plots.figures.figure_jobs`); drawing and
encoding them is most of what ``uwsnake run`` spends after the simulation. With
``workers > 1`` (and ``os.fork``), :func:`render_figures` forks ``workers - 1`` children
that inherit the run, deals the jobs out round robin (this process takes its share), and
collects each child's PNG bytes through a pipe. The bytes do not depend on the process
that drew them, nor on ``workers``: the result is the same dictionary, in the same order, as
drawing every figure here. A child's error is raised here with the child's traceback; an
interrupt or an error here ends the children.
"""

from __future__ import annotations

import io
import os
import pickle
import signal
import traceback
from collections.abc import Sequence

from matplotlib.figure import Figure

from uwsnake.io.png import DPI
from uwsnake.plots.figures import FigureJob, figure_jobs, figure_result, note_decimation
from uwsnake.sim.result import Result
from uwsnake.validation import check_integer

__all__ = ["PNG_COMPRESSION", "png_bytes", "render_figures"]

#: zlib level of the PNG files (1: fastest; the files are a few per cent larger than at 6).
PNG_COMPRESSION = 1


def png_bytes(figure: Figure) -> bytes:
    """``figure`` as PNG bytes at :data:`uwsnake.io.png.DPI`, zlib level :data:`PNG_COMPRESSION`.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        The figure (drawn on an Agg canvas).

    Returns
    -------
    bytes
        The PNG file.
    """
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI, pil_kwargs={"compress_level": PNG_COMPRESSION})
    return buffer.getvalue()


def _draw(jobs: Sequence[FigureJob], result: Result, step: int) -> list[dict[str, bytes]]:
    """Run ``jobs`` on ``result``: each job's figures as PNG bytes, by name."""
    drawn = []
    for job in jobs:
        pngs = {}
        for name, figure in job(result).items():
            note_decimation(figure, step, len(result.time))
            pngs[name] = png_bytes(figure)
        drawn.append(pngs)
    return drawn


def _child(write_fd: int, jobs: Sequence[FigureJob], result: Result, step: int) -> None:
    """In the forked child: draw ``jobs``, send ``(ok, payload)`` to ``write_fd``, exit."""
    status = 0
    try:
        message: tuple[bool, object] = (True, _draw(jobs, result, step))
    except BaseException as error:  # sent to the parent, which raises it
        message, status = (False, f"{type(error).__name__}: {error}\n{traceback.format_exc()}"), 1
    try:
        with os.fdopen(write_fd, "wb") as pipe:
            pickle.dump(message, pipe, protocol=pickle.HIGHEST_PROTOCOL)
    finally:
        os._exit(status)


def _fork(jobs: Sequence[FigureJob], result: Result, step: int) -> tuple[int, int]:
    """Fork a child drawing ``jobs``; return its pid and the read end of its pipe."""
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child (coverage does not follow it)
        os.close(read_fd)
        signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C ends it at once
        _child(write_fd, jobs, result, step)
    os.close(write_fd)
    return pid, read_fd


def _collect(pid: int, read_fd: int) -> list[dict[str, bytes]]:
    """Read a child's answer, reap it; raise its error as a RuntimeError."""
    try:
        with os.fdopen(read_fd, "rb") as pipe:
            data = pipe.read()
    finally:
        _, status = os.waitpid(pid, 0)
    if not data:
        raise RuntimeError(f"a figure process ended without an answer (wait status {status})")
    ok, payload = pickle.loads(data)
    if not ok:
        raise RuntimeError(f"drawing the figures in a forked process failed: {payload}")
    return payload


def render_figures(
    result: Result,
    running_mean_period: float | None = None,
    *,
    extra: Sequence[FigureJob] = (),
    workers: int = 2,
) -> dict[str, bytes]:
    """The figures of :func:`~uwsnake.plots.figures.standard_figures` as PNG bytes, by name.

    Parameters
    ----------
    result : Result
        The run.
    running_mean_period : float, optional
        Passed to :func:`~uwsnake.plots.figures.plot_heading` [s].
    extra : sequence of callables, optional
        A scenario's own figure makers (``result -> {name: Figure}``), as in
        :func:`~uwsnake.plots.figures.standard_figures`.
    workers : int
        Processes drawing the figures, this one included (>= 1); more than one needs
        ``os.fork`` (else this process draws them all).

    Returns
    -------
    dict of str to bytes
        ``name -> PNG file`` (:func:`png_bytes`), the names and order of
        :func:`~uwsnake.plots.figures.standard_figures`, whatever ``workers``.

    Raises
    ------
    ValueError
        For ``workers < 1``.
    RuntimeError
        If a forked process fails (with its traceback).
    """
    workers = check_integer("workers", workers, minimum=1)
    result, step = figure_result(result)
    jobs = figure_jobs(result, running_mean_period, extra=extra)
    workers = min(workers, len(jobs)) if hasattr(os, "fork") else 1
    shares = [jobs[k::workers] for k in range(workers)]  # round robin
    pending: list[tuple[int, int]] = []
    try:
        pending = [_fork(share, result, step) for share in shares[1:]]
        drawn = [_draw(shares[0], result, step)]
        while pending:
            drawn.append(_collect(*pending.pop(0)))
    finally:
        for pid, read_fd in pending:  # an error or an interrupt here: end the children
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            os.close(read_fd)
    # back in job order: job j is the (j // workers)-th of share j % workers
    figures: dict[str, bytes] = {}
    for j in range(len(jobs)):
        figures.update(drawn[j % workers][j // workers])
    return figures
