"""The controller's affine maps as a competent user writes them sparse: CSR rows in numba.

``[M N] [z; v]`` over the nonzeros of each row (compressed sparse rows), each run's sum in
column order from 0.0, the runs of a batch advancing together one nonzero at a time: what
uwsnake's compiled loop did before its dense blocks (``uwsnake.sim._controller_maps``), and
the peer of the benchmark row that times them (``benchmarks/bench_sweep.py``).
"""

from __future__ import annotations

import numba
import numpy as np


def csr_rows(matrix: np.ndarray, other: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``[M N]`` as ``(row_starts, columns, values)``, the nonzeros in row-major order."""
    both = np.hstack([matrix, other])
    rows, columns = np.nonzero(both)
    starts = np.searchsorted(rows, np.arange(both.shape[0] + 1))
    values = np.ascontiguousarray(both[rows, columns], dtype=float)
    return starts.astype(np.int64), columns.astype(np.int64), values


@numba.njit(cache=True)
def csr_affine_into(out, zv, acc, starts, columns, values):
    """``out (p, B) = [M N] zv`` with ``zv`` (q + m, B); ``acc`` (B,) scratch."""
    n_runs = out.shape[1]
    for i in range(out.shape[0]):
        acc[:] = 0.0
        for p in range(starts[i], starts[i + 1]):
            value, column = values[p], columns[p]
            for j in range(n_runs):
                acc[j] += value * zv[column, j]
        out[i] = acc
