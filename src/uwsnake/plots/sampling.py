"""The samples a run's figures show, without matplotlib (the figure processes' input).

:func:`figure_result` is what :func:`uwsnake.plots.figures.standard_figures` draws and what
:class:`uwsnake.plots.render.FigureRenderer` sends its processes: a run of more than
:data:`FIGURE_ROWS` samples decimated to every ``step``-th sample. :func:`check_result` is
every figure's check of its argument. :func:`body_indices` picks the instants at which the
trajectory figure draws the robot, and :func:`trajectory_bodies` computes its link end points
there from the model: the process that ran the simulation (the model loaded) sends them to the
figure processes, which then never import the model and its compiled kernels. Nothing here
imports matplotlib, so a process that only hands a run over to the figure processes does not
load it.
"""

from __future__ import annotations

import math

import numpy as np

from uwsnake.sim.result import Result
from uwsnake.validation import check_integer, check_real

__all__ = ["FIGURE_ROWS", "body_indices", "check_result", "figure_result", "trajectory_bodies"]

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


def body_indices(
    time: np.ndarray, *, body_every: float | None = None, n_bodies: int = 6
) -> np.ndarray:
    """The samples at which the trajectory figure draws the robot's body.

    Parameters
    ----------
    time : ndarray, shape (N,)
        The run's sample times [s], increasing.
    body_every : float, optional
        One body every ``body_every`` seconds from the first sample on (the sample at or
        just after each instant) [s].
    n_bodies : int
        Otherwise this many evenly spaced samples, first and last included (>= 1).

    Returns
    -------
    ndarray of int
        Sample indices, increasing, without repeats.

    Raises
    ------
    ValueError
        For ``body_every <= 0`` or ``n_bodies < 1``.
    """
    t = np.asarray(time, dtype=float)
    if body_every is not None:
        body_every = check_real("body_every", body_every, positive=True, unit="s")
        span = t[-1] - t[0]
        instants = t[0] + body_every * np.arange(math.floor(span / body_every + 1e-9) + 1)
        indices = np.clip(np.searchsorted(t, instants - 1e-9 * max(1.0, span)), 0, t.size - 1)
    else:
        n_bodies = check_integer("n_bodies", n_bodies, minimum=1)
        indices = np.rint(np.linspace(0, t.size - 1, n_bodies)).astype(int)
    return np.unique(indices)


def trajectory_bodies(
    result: Result, *, body_every: float | None = None, n_bodies: int = 6
) -> np.ndarray:
    """The robot's link end points at the trajectory figure's instants (:func:`body_indices`).

    Computed by :meth:`uwsnake.models.FullModel.link_endpoints` (imported here, when called).

    Parameters
    ----------
    result : Result
        The run, as the figure shows it (decimated: :func:`figure_result`).
    body_every : float, optional
        As for :func:`body_indices` [s].
    n_bodies : int
        As for :func:`body_indices`.

    Returns
    -------
    ndarray, shape (B, n + 1, 2)
        For each of the B instants, the link end points from the tail to the head [m].

    Raises
    ------
    ValueError
        For ``body_every <= 0`` or ``n_bodies < 1``.
    """
    from uwsnake.models import FullModel  # the model's compiled kernels: not at import

    result = check_result(result)
    indices = body_indices(result.time, body_every=body_every, n_bodies=n_bodies)
    return FullModel(result.params).link_endpoints(np.asarray(result.states[indices], float))
