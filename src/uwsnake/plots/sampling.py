"""The samples a run's figures show, without matplotlib (the figure processes' input).

:func:`figure_result` is what :func:`uwsnake.plots.figures.standard_figures` draws and what
:class:`uwsnake.plots.render.FigureRenderer` sends its processes: a run of more than
:data:`FIGURE_ROWS` samples decimated to every ``step``-th sample. :func:`check_result` is
every figure's check of its argument. Nothing here imports matplotlib, so a process that
only hands a run over to the figure processes does not load it.
"""

from __future__ import annotations

from uwsnake.sim.result import Result

__all__ = ["FIGURE_ROWS", "check_result", "figure_result"]

#: A longer run's standard figures show every k-th sample, at most this many (its figures
#: then say so in their lower right corner).
FIGURE_ROWS = 20_000


def check_result(result: object, *, purpose: str = "plot") -> Result:
    """Return ``result`` if it is a Result with samples, else raise ValueError.

    Parameters
    ----------
    result : object
        The value to check.
    purpose : str, optional
        What the caller does with it, for the message; default ``"plot"``.

    Returns
    -------
    ~uwsnake.sim.result.Result
        ``result``.
    """
    if not isinstance(result, Result):
        raise ValueError(f"result={result!r} is not a uwsnake Result")
    if result.time.size == 0:
        raise ValueError(f"result has no samples; nothing to {purpose}")
    return result


def figure_result(result: Result) -> tuple[Result, int]:
    """The run as its figures show it: every ``step``-th sample, at most ``FIGURE_ROWS``.

    Parameters
    ----------
    result : Result
        The run (a long one on disk is read a window at a time).

    Returns
    -------
    result : Result
        The decimated run (``result`` itself when ``step`` is 1).
    step : int
        One sample in ``step`` kept.
    """
    result = check_result(result)
    step = -(-len(result.time) // FIGURE_ROWS)
    return result.decimated(step), step
