"""Run figures drawn on one renderer per pixel size (uwsnake.plots.canvas)."""

from __future__ import annotations

import os
import threading

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from uwsnake.plots.canvas import RENDERERS_KEPT, SharedRendererCanvas
from uwsnake.plots.render import png_bytes


def _figure(canvas, label: str, size=(3.0, 2.0)) -> Figure:
    """A small figure with mathtext and tick labels on ``canvas``'s class."""
    figure = Figure(figsize=size, dpi=100)
    canvas(figure)
    ax = figure.subplots()
    ax.plot([0.0, 1.0, 2.0], [0.0, 2.5, 1.0], ":", label=label)
    ax.set_ylabel(rf"${label}_i$ [rad]")
    ax.set_title(f"{label} title")
    ax.legend()
    return figure


def _pixels(figure: Figure) -> np.ndarray:
    figure.canvas.draw()
    return np.asarray(figure.canvas.buffer_rgba()).copy()


def test_figures_of_one_size_share_a_renderer_and_draw_matplotlibs_pixels():
    first, second = _figure(SharedRendererCanvas, r"\phi"), _figure(SharedRendererCanvas, "u")
    assert first.canvas.get_renderer() is second.canvas.get_renderer()
    other = _figure(SharedRendererCanvas, "u", size=(2.0, 2.0))
    assert other.canvas.get_renderer() is not first.canvas.get_renderer()
    assert other.canvas.get_renderer().mathtext_parser is first.canvas.renderer.mathtext_parser
    for figure, label in ((first, r"\phi"), (second, "u"), (first, r"\phi"), (other, "u")):
        size = tuple(figure.get_size_inches())
        expected = _pixels(_figure(FigureCanvasAgg, label, size=size))
        assert np.array_equal(_pixels(figure), expected)  # drawn after another figure


def test_each_thread_has_its_own_renderers():
    figure = _figure(SharedRendererCanvas, "x")
    renderers = []
    thread = threading.Thread(target=lambda: renderers.append(figure.canvas.get_renderer()))
    thread.start()
    thread.join()
    assert renderers[0] is not figure.canvas.get_renderer()


def test_a_thread_keeps_the_renderers_of_its_last_sizes():
    figures = [_figure(SharedRendererCanvas, "x", size=(1.0 + k / 10, 1.0)) for k in range(9)]
    first = figures[0].canvas.get_renderer()
    for figure in figures[1 : RENDERERS_KEPT + 1]:
        figure.canvas.get_renderer()
    assert figures[0].canvas.get_renderer() is not first  # the least recent was dropped


def test_png_bytes_draws_on_the_shared_renderer():
    figure, again = _figure(FigureCanvasAgg, "x"), _figure(FigureCanvasAgg, "x")
    assert png_bytes(figure) == png_bytes(again)
    assert isinstance(figure.canvas, SharedRendererCanvas)
    assert figure.canvas.get_renderer() is again.canvas.get_renderer()


def test_a_forked_process_starts_without_the_parents_renderers():
    figure = _figure(SharedRendererCanvas, r"\phi")
    parent = figure.canvas.get_renderer()
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        fresh = figure.canvas.get_renderer()
        same = fresh is parent or fresh.mathtext_parser is parent.mathtext_parser
        os.write(write_fd, b"same" if same else b"new")
        os._exit(0)
    os.close(write_fd)
    answer = os.read(read_fd, 8)
    os.waitpid(pid, 0)
    os.close(read_fd)
    assert answer == b"new"  # its parsed mathtext held the parent's FreeType fonts
