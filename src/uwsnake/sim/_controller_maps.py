"""The controller's affine maps of the compiled loop, as dense blocks (private).

``z+ = A z + B v`` and ``[u; s] = C z + D v`` (:class:`uwsnake.control.LinearForm`) for B
runs at once, each run's sums in the order of the sparse product's, so that the compiled
loop (:mod:`uwsnake.sim.compiled_loop`) gives the same bits whatever the layout.
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import NDArray

from uwsnake._compiled import njit
from uwsnake._deprecation import UwsnakeDeprecationWarning

__all__ = [
    "BLOCK_ROWS",
    "SPAN_GAP",
    "Blocks",
    "FloatArray",
    "IntArray",
    "affine_into",
    "block_rows",
    "sparse_rows",
]

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]
#: A controller map as :func:`block_rows` gives it.
Blocks = tuple[IntArray, IntArray, FloatArray]

#: Rows of a controller map taken together (:func:`block_rows`): eight sums advance at once.
BLOCK_ROWS = 8
#: All-zero columns of a row block kept inside a dense span rather than splitting it.
SPAN_GAP = 4


def block_rows(matrix: np.ndarray, other: np.ndarray) -> Blocks:
    """``[M N]`` as dense blocks: :data:`BLOCK_ROWS` rows at a time, over their nonzero columns.

    Each block of rows keeps the spans of columns where any of its rows is nonzero (spans
    closer than :data:`SPAN_GAP` zero columns merged), their coefficients stored densely,
    column by column (zeros included): the L1 controller's ``[A B]`` is 61 % nonzero, and a
    dense span costs less than a sparse row's index per coefficient. For ``affine_into``.

    Parameters
    ----------
    matrix : ndarray, shape (p, q)
        ``M``, e.g. a controller's ``A`` or ``C``.
    other : ndarray, shape (p, m)
        ``N``, placed to the right of ``M``.

    Returns
    -------
    spans : ndarray of int64, shape (S, 3)
        Per span ``(first column, end column, offset)``: the coefficient of row ``r`` of the
        block (``r < BLOCK_ROWS``) in column ``c`` is ``values[offset + (c - first) *
        BLOCK_ROWS + r]``.
    block_starts : ndarray of int64, shape (ceil(p / BLOCK_ROWS) + 1,)
        Block ``g``'s spans are ``block_starts[g]..block_starts[g + 1] - 1``, in column order.
    values : ndarray of float
        The coefficients of the spans (rows past ``p`` in the last block are zeros).
    """
    both = np.hstack([matrix, other]).astype(float)
    blocks = -(-both.shape[0] // BLOCK_ROWS)
    padded = np.zeros((blocks * BLOCK_ROWS, both.shape[1]))
    padded[: both.shape[0]] = both
    spans: list[tuple[int, int, int]] = []
    starts, parts, offset = [0], [], 0
    for g in range(blocks):
        block = padded[g * BLOCK_ROWS : (g + 1) * BLOCK_ROWS]
        columns = np.flatnonzero(np.any(block != 0.0, axis=0))
        if len(columns):
            breaks = np.flatnonzero(np.diff(columns) > SPAN_GAP + 1)
            firsts = np.concatenate([columns[:1], columns[breaks + 1]])
            ends = np.concatenate([columns[breaks], columns[-1:]]) + 1
            for first, end in zip(firsts.tolist(), ends.tolist(), strict=True):
                spans.append((first, end, offset))
                parts.append(block[:, first:end].T.ravel())
                offset += (end - first) * BLOCK_ROWS
        starts.append(len(spans))
    return (
        np.array(spans, dtype=np.int64).reshape(-1, 3),
        np.array(starts, dtype=np.int64),
        np.concatenate(parts) if parts else np.zeros(0),
    )


def sparse_rows(matrix: np.ndarray, other: np.ndarray) -> Blocks:
    """``[M N]`` in compressed sparse rows: ``(row_starts, columns, values)`` (deprecated).

    The compiled loop takes :func:`block_rows` now; this form is kept for one release.

    Parameters
    ----------
    matrix : ndarray, shape (p, q)
        ``M``, e.g. a controller's ``A`` or ``C``.
    other : ndarray, shape (p, m)
        ``N``, placed to the right of ``M``.

    Returns
    -------
    row_starts : ndarray of int64, shape (p + 1,)
        Row i's nonzeros are ``row_starts[i]..row_starts[i + 1] - 1``.
    columns : ndarray of int64
        The column of each nonzero, in row-major order.
    values : ndarray of float
        The nonzeros of ``[M N]``, in the same order.
    """
    warnings.warn(
        "sparse_rows is deprecated: the compiled loop takes block_rows",
        UwsnakeDeprecationWarning,
        2,
    )
    both = np.hstack([matrix, other])
    rows, columns = np.nonzero(both)
    starts = np.searchsorted(rows, np.arange(both.shape[0] + 1))
    values = np.ascontiguousarray(both[rows, columns], dtype=float)
    return starts.astype(np.int64), columns.astype(np.int64), values


@njit(cache=True)
def affine_into(
    out: FloatArray,
    zv: FloatArray,
    acc: FloatArray,
    spans: IntArray,
    block_starts: IntArray,
    values: FloatArray,
) -> None:
    """``out = [M N] [z; v]`` for every run: ``out`` (p, B), ``zv`` (q + m, B), one run a column.

    Over the dense blocks of :func:`block_rows`, in column order: each run's sum for a row
    runs over the columns in order from 0.0, as the sparse and the dense products do, the
    zeros of a span adding exact zeros (a sum that starts at +0.0 is never -0.0, and x + 0.0
    is x), so the result is the sparse product's bit for bit for finite ``[z; v]``. A block's
    :data:`BLOCK_ROWS` sums advance together, in ``acc`` (BLOCK_ROWS, B); the B runs' sums
    too, one coefficient at a time (the processor adds them in its vector lanes).
    """
    n_rows, n_runs = out.shape
    for g in range(block_starts.shape[0] - 1):
        first_row = g * BLOCK_ROWS
        rows = min(BLOCK_ROWS, n_rows - first_row)
        if n_runs == 1:  # one run: the block's sums are independent chains
            for r in range(BLOCK_ROWS):
                acc[r, 0] = 0.0
            for s in range(block_starts[g], block_starts[g + 1]):
                first, end, offset = spans[s, 0], spans[s, 1], spans[s, 2]
                for c in range(first, end):
                    base = offset + (c - first) * BLOCK_ROWS
                    z = zv[c, 0]
                    for r in range(BLOCK_ROWS):
                        acc[r, 0] += values[base + r] * z
            for r in range(rows):
                out[first_row + r, 0] = acc[r, 0]
            continue
        acc[:] = 0.0
        for s in range(block_starts[g], block_starts[g + 1]):
            first, end, offset = spans[s, 0], spans[s, 1], spans[s, 2]
            for c in range(first, end):
                base = offset + (c - first) * BLOCK_ROWS
                for r in range(BLOCK_ROWS):
                    value = values[base + r]
                    for j in range(n_runs):
                        acc[r, j] += value * zv[c, j]
        for r in range(rows):
            for j in range(n_runs):
                out[first_row + r, j] = acc[r, j]
