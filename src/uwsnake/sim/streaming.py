"""A run's rows from its store back as a :class:`Result`; post-processing window by window.

A run recorded in memory is post-processed as a whole, as it always was. A run recorded on
disk (:class:`~uwsnake.sim.recorder.DiskStore`) is post-processed in windows of
:data:`~uwsnake.sim.result.WINDOW_ROWS` rows, each preceded by :data:`POST_WARMUP_ROWS` rows
of history, so that a causal computation whose memory fades within that history (the
delivered torque of a delayed actuator, the ideal system of paper eq. (12), whose reference
model is stable) gives the values of the whole-run computation. Where one window's warm-up
ends, its values are compared with the previous window's at the same row: a computation
that remembers more than its warm-up (they differ) stops the run with a ValueError naming
it, instead of writing wrong numbers.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from uwsnake.deprecation import keyword_only_after
from uwsnake.sim.recorder import RowStore, spans
from uwsnake.sim.result import WINDOW_ROWS, Result

if TYPE_CHECKING:
    from uwsnake.references.gaits import Reference
    from uwsnake.sim.simulation import Simulation

__all__ = ["POST_WARMUP_ROWS", "post_signals", "store_result", "write_reference_rows"]

#: Rows of history in front of each window of a post-processing on disk.
POST_WARMUP_ROWS = 2000
_OVERLAP_RTOL = 1e-9
_SIGNAL = "signal."


@keyword_only_after  # time, table positional until the next release
def write_reference_rows(
    store: RowStore, start: int, *, time: np.ndarray, table: Reference
) -> bool:
    """Write the instants and the reference of rows ``start..`` to ``store``.

    Parameters
    ----------
    store : MemoryStore or DiskStore
        The run's store (:data:`uwsnake.sim.recorder.RowStore`).
    start : int
        The first row to write.
    time : ndarray, shape (c,)
        Keyword-only. The instants of the c rows [s].
    table : Reference
        Keyword-only. The reference tabulated at ``time``: joint angles (c, n - 1) [rad],
        heading [rad] (NaN where none).

    Returns
    -------
    bool
        Whether any heading reference is set (not NaN).
    """
    heading = np.broadcast_to(table.heading, time.shape)
    store.write("time", start, time)
    store.write("joint_references", start, np.asarray(table.joint_angles))
    store.write("heading_references", start, heading)
    return not bool(np.all(np.isnan(heading)))


@keyword_only_after  # rows, loop positional until the next release
def store_result(
    simulation: Simulation, store: RowStore, *, rows: int, loop: str, has_heading: bool
) -> Result:
    """The first ``rows`` rows of ``store`` as the :class:`Result` of ``simulation``.

    Parameters
    ----------
    simulation : Simulation
        The run (its parameters, sample time and metadata).
    store : MemoryStore or DiskStore
        The store the run's rows were written to (:data:`uwsnake.sim.recorder.RowStore`).
    rows : int
        Keyword-only. The number of rows recorded.
    loop : str
        Keyword-only. The executor's name for the metadata (``"python"``, ``"compiled"``).
    has_heading : bool
        Keyword-only. Whether a heading reference was recorded (else it is dropped).

    Returns
    -------
    Result
        The run; on disk its arrays are read-only memory maps.
    """
    arrays = store.finish(rows)
    heading = arrays.pop("heading_references")
    if not has_heading and isinstance(heading, np.memmap) and heading.filename is not None:
        name = heading.filename
        del heading
        with contextlib.suppress(OSError):
            os.unlink(name)
    return Result(
        time=arrays.pop("time"),
        states=arrays.pop("states"),
        torques=arrays.pop("torques"),
        joint_references=arrays.pop("joint_references"),
        heading_references=heading if has_heading else None,
        signals={name.removeprefix(_SIGNAL): a for name, a in arrays.items()},
        params=simulation.model.params,
        sample_time=simulation.sample_time,
        metadata=simulation.run_metadata(loop),
    )


@keyword_only_after  # store positional until the next release
def post_signals(
    result: Result,
    function: Callable[[Result], dict[str, np.ndarray]],
    *,
    store: RowStore | None = None,
    warmup: int | None = None,
) -> Result:
    """``result`` with the signals ``function(result) -> {name: (N, k)}`` adds.

    In memory ``function`` sees the whole run; on disk (``result.streamed``) it sees windows
    with ``warmup`` rows of history (default :data:`POST_WARMUP_ROWS`; module docstring)
    and its signals are written to ``store``.

    Parameters
    ----------
    result : Result
        The recorded run.
    function : callable
        ``function(result) -> {name: (N, k) array}``, causal in the rows.
    store : MemoryStore or DiskStore, optional
        Keyword-only. The run's store; needed on disk, where the signals are written to it.
    warmup : int, optional
        Keyword-only. Rows of history before each window; default :data:`POST_WARMUP_ROWS`.

    Returns
    -------
    Result
        ``result`` with the new signals added.

    Raises
    ------
    ValueError
        If, on disk, a signal depends on more history than ``warmup`` rows, or ``store`` is
        None.
    """
    if not result.streamed:
        extra = function(result)
        return (
            dataclasses.replace(result, signals={**result.signals, **extra}) if extra else result
        )
    if store is None:
        raise ValueError("store=None for a run recorded on disk; valid: the run's store")
    rows = len(result.time)
    tails: dict[str, np.ndarray] = {}
    warmup = POST_WARMUP_ROWS if warmup is None else warmup
    for start, stop in spans(rows, WINDOW_ROWS):
        low = max(0, start - warmup)
        extra = function(result.window(low, stop))
        for name, values in extra.items():
            values = np.asarray(values, dtype=float).reshape(stop - low, -1)
            if start:
                _check_overlap(name, values[start - 1 - low], tails[name], start - 1, warmup)
            store.write(_SIGNAL + name, start, values[start - low :])
            tails[name] = values[-1].copy()
    added = {name.removeprefix(_SIGNAL): a for name, a in store.finish(rows).items()}
    return dataclasses.replace(result, signals={**result.signals, **added})


def _check_overlap(name: str, new: np.ndarray, old: np.ndarray, row: int, warmup: int) -> None:
    """Refuse a signal whose value at ``row`` depends on the window it is computed in."""
    scale = max(1.0, float(np.nanmax(np.abs(old), initial=0.0)))
    same = np.isclose(new, old, rtol=0.0, atol=_OVERLAP_RTOL * scale, equal_nan=True)
    if not np.all(same):
        raise ValueError(
            f"post-processed signal {name!r} at sample {row} depends on more than "
            f"{warmup} samples of history, so a run recorded on disk cannot compute it window "
            "by window; shorten duration so that the run is recorded in memory"
        )
