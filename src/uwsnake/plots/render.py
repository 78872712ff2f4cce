"""Render a run's figures to PNG bytes in forked processes, started before the run.

A run's figures are independent (:func:`uwsnake.plots.figures.figure_jobs`); importing
matplotlib, drawing and encoding them is most of what ``uwsnake run`` spends after the
simulation. A :class:`FigureRenderer` forks one process at once (``uwsnake run`` makes it
before it loads the scenario): it imports matplotlib and draws a small figure (fonts,
mathtext) while the command's own modules load and the run runs on the other core.
:meth:`FigureRenderer.prepare` tells it the robot: it then builds the standard figures' empty
axes and ticks ahead (:mod:`uwsnake.plots.templates`), in steps, until the result comes.
:meth:`FigureRenderer.render` (or ``render_later``) sends it the (decimated) result; it
forks ``P - 1`` copies of itself (warm already: one import for all), and the ``P`` processes
take the figures from a shared queue, the per-joint ones first
(:func:`uwsnake.plots.figures.drawing_order`), each when done with the last, reusing the axes
of a figure it has written for the next of the same layout; the PNG bytes (:func:`png_bytes`)
come back through pipes. The bytes do not depend on the process that drew them, nor on ``P``,
nor on the figures made ahead: the dictionary is the same, in the same order, as drawing
every figure in one process (:func:`render_figures` with ``workers=1``). A process's error is
raised here with its traceback; leaving the renderer's block ends its process if it has not
answered. This module imports matplotlib only in the processes that draw.
"""

from __future__ import annotations

import gc
import io
import itertools
import os
import pickle
import select
import signal
from collections.abc import Callable, Sequence
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

from uwsnake.io.png import DPI, encode_png
from uwsnake.plots import _pipes as pipes
from uwsnake.plots.sampling import figure_result, trajectory_bodies
from uwsnake.sim.result import Result
from uwsnake.validation import check_integer

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["PNG_COMPRESSION", "FigureRenderer", "png_bytes", "render_figures"]

#: zlib level of the PNG files (1: fastest; the files are a few per cent larger than at 6).
PNG_COMPRESSION = 1

#: A figure maker of a scenario: ``make(result) -> {name: Figure}``.
FigureMaker = Callable[[Result], "dict[str, Figure]"]


def png_bytes(figure: Figure) -> bytes:
    """``figure`` as PNG bytes at :data:`uwsnake.io.png.DPI`, zlib level :data:`PNG_COMPRESSION`.

    Drawn by Agg (``savefig`` to raw RGBA) on the thread's renderer of its pixel size (its
    canvas becomes a :class:`~uwsnake.plots.canvas.SharedRendererCanvas`), encoded by
    :func:`uwsnake.io.png.encode_png` (RGB for an opaque figure).

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        The figure.

    Returns
    -------
    bytes
        The PNG file.
    """
    from uwsnake.plots.canvas import SharedRendererCanvas  # matplotlib: where figures are

    if not isinstance(figure.canvas, SharedRendererCanvas):
        SharedRendererCanvas(figure)  # becomes figure.canvas
    buffer = io.BytesIO()
    figure.savefig(buffer, format="rgba", dpi=DPI)
    width = int(figure.get_figwidth() * DPI)  # Agg's canvas: int(size * dpi) pixels
    height = int(figure.get_figheight() * DPI)
    pixels = np.frombuffer(buffer.getbuffer(), dtype=np.uint8).reshape(height, width, 4)
    return encode_png(pixels, dpi=DPI, level=PNG_COMPRESSION)


def _figures_input(result: Result) -> tuple[Result, int, np.ndarray]:
    """What the figure processes draw: the decimated run, its step, the trajectory's bodies.

    The bodies come from the model here (:func:`~uwsnake.plots.sampling.trajectory_bodies`),
    in the process that ran the simulation, so that the figure processes never import it.
    """
    decimated, step = figure_result(result)  # a run on disk: read in windows
    return decimated, step, trajectory_bodies(decimated)


def _draw_jobs(
    result: Result,
    step: int,
    bodies: np.ndarray,
    *,
    next_job: Callable[[], int | None],
    running_mean_period: float | None,
    extra: Sequence[FigureMaker],
) -> dict[int, dict[str, bytes]]:
    """The jobs of ``figure_jobs`` that ``next_job()`` names, until None, as PNG bytes."""
    from uwsnake.plots import templates
    from uwsnake.plots.figures import figure_jobs, note_decimation

    jobs = figure_jobs(result, running_mean_period, extra=extra, bodies=bodies)
    standard = len(jobs) - len(extra)  # a scenario's own figures are never reused
    drawn = {}
    while (j := next_job()) is not None and j < len(jobs):
        pngs = {}
        for name, figure in jobs[j](result).items():
            note_decimation(figure, step, points=len(result.time))
            pngs[name] = png_bytes(figure)
            if j < standard:
                templates.recycle(figure)  # its axes serve the next figure of its layout
        drawn[j] = pngs
    return drawn


#: Bytes of a job number in the queue the figure processes share (:func:`_job_queue`).
_JOB_BYTES = 2


def _job_queue(order: Sequence[int]) -> Callable[[], int | None]:
    """A queue of the job numbers ``order`` that forked processes share.

    The numbers are written to a pipe at once (each a read of :data:`_JOB_BYTES` bytes, atomic
    for a pipe; a pipe holds 64 KiB, thousands of jobs); each process takes the next when it
    is done with one, so that the figures spread over the processes as their costs say.
    """
    read_fd, write_fd = os.pipe()
    pipes.write_all(write_fd, b"".join(j.to_bytes(_JOB_BYTES, "little") for j in order))
    os.close(write_fd)

    def next_job() -> int | None:
        data = os.read(read_fd, _JOB_BYTES)
        return int.from_bytes(data, "little") if data else None

    return next_job


def _warm_up() -> None:
    """Import the figure modules and draw a small figure (fonts, mathtext, the PNG encoder)."""
    from matplotlib.figure import Figure

    import uwsnake.plots.figures  # noqa: F401 - the import is the warm-up

    figure = Figure(figsize=(2.0, 1.5))
    ax = figure.subplots()
    ax.plot([0.0, 1.0], [0.0, 1.0], "--", label="a")
    ax.set_ylabel(r"$\phi_1$ [rad]")
    ax.set_title("warm", fontsize=9)
    ax.legend(fontsize=8)
    png_bytes(figure)


def _draw_all(
    drawn: tuple[Result, int, np.ndarray], processes: int, draw: dict[str, Any]
) -> list[Any]:
    """Draw every job: here and in ``processes - 1`` forks of this warm process, sharing them."""
    from uwsnake.plots.figures import drawing_order, figure_jobs

    result, step, bodies = drawn
    jobs = figure_jobs(result, draw["running_mean_period"], extra=draw["extra"])
    next_job = _job_queue(drawing_order(jobs))
    forked = []
    for _ in range(1, processes):
        read_fd, write_fd = os.pipe()
        pid = os.fork()
        if pid == 0:  # pragma: no cover - a forked drawer
            os.close(read_fd)
            pipes.answer(write_fd, partial(_draw_jobs, *drawn, next_job=next_job, **draw))
        os.close(write_fd)
        forked.append((pid, read_fd))
    shares = [_draw_jobs(*drawn, next_job=next_job, **draw)]
    return shares + [pipes.receive(pid, fd) for pid, fd in forked]


def _prepare(joints: int, requests: int) -> None:
    """Make the standard figures' empty axes ahead (plots/templates.py) until a request.

    The per-joint grid first (five of the standard figures), then the one- and two-row
    figures; between steps of a few milliseconds it looks whether the result has come.
    """
    from uwsnake.plots.panels import preparing_grid
    from uwsnake.plots.style import preparing_rows

    steps = itertools.chain(
        preparing_grid(joints),
        preparing_rows(1),  # heading
        preparing_rows(1, tight_x=False),  # trajectory
        preparing_rows(2),  # CM velocity, joint detail
    )
    for _ in steps:
        if select.select([requests], [], [], 0)[0]:  # the run is done (or the renderer closed)
            return


def _serve(requests: int, answers: int, processes: int, draw: dict[str, Any]) -> None:
    """The renderer's process: warm up, prepare, read ``(result, step)``, draw, answer, exit."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C ends it at once

    def work() -> list[Any]:
        from uwsnake.plots import templates

        templates.enable()  # figures are reused in this process and the ones it forks
        _warm_up()
        gc.freeze()  # what is imported is never collected: the collector skips it
        while (message := pipes.read_message(requests)) is not None:
            kind, payload = message
            if kind == "prepare":
                joints, extra = payload
                if extra is not None:
                    draw["extra"] = extra
                _prepare(joints, requests)
            else:  # the result: draw it, without the cyclic collector (the processes end after)
                gc.disable()
                return _draw_all(payload, processes, draw)
        os._exit(0)  # the renderer was closed without a result

    pipes.answer(answers, work)


class FigureRenderer:
    """Processes that draw a run's standard figures, started before the run.

    Use it as a context manager around the work that makes the run (as early as can be:
    ``uwsnake run`` makes it before loading the scenario): one process is forked when it is
    made, imports matplotlib and warms up meanwhile; :meth:`prepare` tells it the robot, and
    it builds the figures' empty axes ahead (:mod:`uwsnake.plots.templates`); :meth:`render`
    hands it the result, and it forks ``processes - 1`` more (warm already) to draw the
    figures in ``processes`` shares, each process reusing the axes of a figure it has
    written for the next of the same layout. Leaving the block ends it if it has not
    answered. Without ``os.fork`` (or with ``processes=0``) :meth:`render` draws in this
    process.

    Parameters
    ----------
    running_mean_period : float, optional
        Passed to :func:`~uwsnake.plots.figures.plot_heading` [s].
    extra : sequence of callables, optional
        A scenario's own figure makers (``result -> {name: Figure}``), as in
        :func:`~uwsnake.plots.figures.standard_figures`; :meth:`prepare` may give them later.
    processes : int
        Processes drawing the figures (>= 0); 2 for a machine's two cores.

    Raises
    ------
    ValueError
        For ``processes < 0``.
    """

    def __init__(
        self,
        running_mean_period: float | None = None,
        *,
        extra: Sequence[FigureMaker] = (),
        processes: int = 2,
    ) -> None:
        self._processes = check_integer("processes", processes, minimum=0)
        self._draw: dict[str, Any] = {"running_mean_period": running_mean_period, "extra": extra}
        self._child: tuple[int, int, int] | None = None  # pid, request fd, answer fd
        self._drawing: tuple[int, int] | None = None  # pid, answer fd: handed the result
        self._start()

    def _start(self) -> None:
        """Fork the renderer's process (unless ``processes`` is 0 or there is no fork)."""
        if self._processes == 0 or not hasattr(os, "fork"):
            return
        request_read, request_write = os.pipe()
        answer_read, answer_write = os.pipe()
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the renderer's process
            os.close(request_write)
            os.close(answer_read)
            _serve(request_read, answer_write, self._processes, self._draw)
        os.close(request_read)
        os.close(answer_write)
        self._child = (pid, request_write, answer_read)

    def __enter__(self) -> FigureRenderer:
        """The renderer itself."""
        return self

    def __exit__(self, *exc_info: object) -> None:
        """End the processes still running (:meth:`close`)."""
        self.close()

    def close(self) -> None:
        """End the renderer's process if it has not answered, and release its pipes."""
        child, self._child = self._child, None
        drawing, self._drawing = self._drawing, None
        if child is not None:
            pid, request, answer = child
            os.close(request)
        elif drawing is not None:  # handed the result, its figures never collected
            pid, answer = drawing
        else:
            return
        os.close(answer)
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)

    def prepare(self, *, joints: int, extra: Sequence[FigureMaker] | None = None) -> None:
        """Say what the run will be, so that its figures' empty axes are made ahead.

        Parameters
        ----------
        joints : int
            The robot's joints (n - 1): the panels of the per-joint figures (>= 1).
        extra : sequence of callables, optional
            A scenario's own figure makers, replacing the ones given when the renderer was
            made. Makers that cannot be pickled are taken by forking the renderer anew.

        Raises
        ------
        ValueError
            For ``joints < 1``.
        """
        joints = check_integer("joints", joints, minimum=1)
        if extra is not None:
            self._draw["extra"] = extra
        if self._child is None:
            return
        try:
            message = pipes.message_bytes(("prepare", (joints, extra)))
        except (pickle.PicklingError, AttributeError, TypeError):  # e.g. a lambda
            self.close()  # a new renderer inherits them instead
            self._start()
            message = pipes.message_bytes(("prepare", (joints, None)))
        pipes.write_all(self._child[1], message)

    def render(self, result: Result) -> dict[str, bytes]:
        """The figures of ``result`` as PNG bytes, by name (once per renderer).

        Parameters
        ----------
        result : Result
            The run; decimated as :func:`~uwsnake.plots.sampling.figure_result` says.

        Returns
        -------
        dict of str to bytes
            ``name -> PNG file``: the names and order of
            :func:`~uwsnake.plots.figures.standard_figures`.

        Raises
        ------
        RuntimeError
            If a process fails (with its traceback) or ends without an answer.
        """
        return self.render_later(result)()

    def render_later(self, result: Result) -> Callable[[], dict[str, bytes]]:
        """Hand ``result`` to the figure processes; the figures come from the returned call.

        The processes draw while the caller goes on (writes the data files: ``write_run``
        of :mod:`uwsnake.io.rundir` takes the call as ``figures``). Once per renderer, like
        :meth:`render`; without processes the figures are drawn here, now.

        Parameters
        ----------
        result : Result
            The run; decimated as :func:`~uwsnake.plots.sampling.figure_result` says.

        Returns
        -------
        callable
            ``figures() -> dict of str to bytes``: waits for the processes and returns
            what :meth:`render` returns (``name -> PNG file``).

        Raises
        ------
        RuntimeError
            From the call: if a process fails (with its traceback) or ends unanswered.
        """
        if self._child is None:
            jobs = iter(itertools.count())
            drawn = _draw_jobs(*_figures_input(result), next_job=partial(next, jobs), **self._draw)
            return partial(_merge, [drawn])
        pid, request, answer = self._child
        self._child, self._drawing = None, (pid, answer)  # close() ends it if never collected
        try:
            pipes.write_all(request, pipes.message_bytes(("render", _figures_input(result))))
        finally:
            os.close(request)  # a process that failed reads nothing: its answer says why
        return self._collect

    def _collect(self) -> dict[str, bytes]:
        """The figures of the process handed the result (:meth:`render_later`), reaped."""
        drawing, self._drawing = self._drawing, None
        if drawing is None:
            raise RuntimeError("the figures were collected already, or the renderer closed")
        return _merge(pipes.receive(*drawing))  # the shares of its processes


def _merge(shares: list[dict[int, dict[str, bytes]]]) -> dict[str, bytes]:
    """The figures of every process's share, by job number (the order of ``figure_jobs``)."""
    drawn = {j: pngs for share in shares for j, pngs in share.items()}
    return {name: png for j in sorted(drawn) for name, png in drawn[j].items()}


def render_figures(
    result: Result,
    running_mean_period: float | None = None,
    *,
    extra: Sequence[FigureMaker] = (),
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
        A scenario's own figure makers (``result -> {name: Figure}``).
    workers : int
        Processes drawing the figures (>= 1): 1 draws them here, more fork a
        :class:`FigureRenderer` of that many.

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
    processes = 0 if workers == 1 else workers
    with FigureRenderer(running_mean_period, extra=extra, processes=processes) as renderer:
        return renderer.render(result)
