"""An Agg canvas whose renderer serves every figure of one pixel size in a thread.

matplotlib keeps the sizes of the texts it lays out and the mathtext it parses in caches
keyed by the renderer that measured them (``Text._get_text_metrics_with_cache``, keyed by
the renderer; ``MathTextParser.parse``, keyed by the renderer's parser), and a
``FigureCanvasAgg`` makes a new renderer for each figure, and again whenever the figure's
pixel size changes. The run figures repeat the same labels, tick labels and units in
figure after figure, so that every figure measured and parsed them anew. A
:class:`SharedRendererCanvas` draws with one renderer for all the figures of its pixel
size and dpi in the calling thread (kept for the last :data:`RENDERERS_KEPT` sizes), whose
mathtext parser is one for all of them: a text measured or parsed for one figure is not
measured or parsed again for the next. Agg clears the renderer before each draw, and what
it draws depends only on the figure: the pixels are those of a new renderer. A forked
process starts with none of them: parsed mathtext holds the parent's FreeType fonts, which
cannot be used across a fork (matplotlib empties its own font cache in a forked child for
that reason; drawing them in two forked processes failed with FreeType errors).
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict

from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg

__all__ = ["RENDERERS_KEPT", "SharedRendererCanvas"]

#: Pixel sizes (width, height, dpi) whose renderer a thread keeps (the least recent goes).
RENDERERS_KEPT = 8

_LOCAL = threading.local()  # .renderers: OrderedDict of (w, h, dpi) -> RendererAgg; .parser


def _forget() -> None:
    """Drop the renderers and the mathtext parser (in a forked child: the parent's)."""
    global _LOCAL
    _LOCAL = threading.local()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget)


def _renderer(width: int, height: int, dpi: float) -> RendererAgg:
    """The calling thread's renderer of ``width`` x ``height`` pixels at ``dpi``, made once."""
    renderers = getattr(_LOCAL, "renderers", None)
    if renderers is None:
        renderers = _LOCAL.renderers = OrderedDict()
    key = (width, height, dpi)
    renderer = renderers.get(key)
    if renderer is None:
        renderer = RendererAgg(width, height, dpi)
        parser = getattr(_LOCAL, "parser", None)
        if parser is None:
            parser = _LOCAL.parser = renderer.mathtext_parser
        renderer.mathtext_parser = parser  # its parse cache is keyed by the parser
        renderers[key] = renderer
        if len(renderers) > RENDERERS_KEPT:
            renderers.popitem(last=False)
    else:
        renderers.move_to_end(key)
    return renderer


class SharedRendererCanvas(FigureCanvasAgg):
    """``FigureCanvasAgg`` drawing with the calling thread's renderer of its pixel size.

    Made like ``FigureCanvasAgg(figure)`` (it becomes ``figure.canvas``); ``savefig`` and
    ``draw`` behave as with matplotlib's canvas and give the same pixels.

    Parameters
    ----------
    figure : matplotlib.figure.Figure, optional
        The figure to draw (matplotlib's ``FigureCanvasBase`` argument; a new one if None).
    """

    def get_renderer(self) -> RendererAgg:
        """The renderer of the figure's pixel size and dpi (this thread's, shared).

        Returns
        -------
        matplotlib.backends.backend_agg.RendererAgg
            The renderer (also ``self.renderer``).
        """
        width, height = self.get_width_height(physical=True)
        self.renderer = _renderer(width, height, self.figure.dpi)
        self._lastKey = (width, height, self.figure.dpi)
        return self.renderer
