"""Deprecated alias of the compiled executor's array interface (moved to a private module).

``uwsnake.sim.batch_runs`` had no caller in the package; its names (``BatchResult``,
``simulate_batch``, ``run_linear_form``) now live in ``uwsnake.sim._batch_runs``, reached by
the planner (:func:`uwsnake.sim.run_many`) for recorded runs. Importing them from here still
works for one release, with a DeprecationWarning; use :func:`uwsnake.sim.run_many` (runs that
share a linear controller are batched there) instead.
"""

from __future__ import annotations

import warnings

from uwsnake._deprecation import UwsnakeDeprecationWarning

_MOVED = ("BatchResult", "run_linear_form", "simulate_batch")

__all__ = list(_MOVED)


def __getattr__(name: str) -> object:
    """The moved name ``name``, with a DeprecationWarning."""
    if name not in _MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warnings.warn(
        f"uwsnake.sim.batch_runs.{name} is deprecated and will be removed in the next "
        "release; use uwsnake.sim.run_many (it batches runs that share a linear controller)",
        UwsnakeDeprecationWarning,
        stacklevel=2,
    )
    from uwsnake.sim import _batch_runs

    return getattr(_batch_runs, name)
