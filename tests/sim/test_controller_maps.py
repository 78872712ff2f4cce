"""The controller maps as dense blocks give the sparse product's bits (sim/_controller_maps.py)."""

import numpy as np
import pytest

from uwsnake.sim._controller_maps import BLOCK_ROWS, affine_into, block_rows


def _column_order_product(both: np.ndarray, zv: np.ndarray) -> np.ndarray:
    """Each sum over the nonzero coefficients only, in column order from 0.0 (Python floats)."""
    out = np.empty((both.shape[0], zv.shape[1]))
    for i in range(both.shape[0]):
        for j in range(zv.shape[1]):
            total = 0.0
            for c in np.flatnonzero(both[i]):
                total += float(both[i, c]) * float(zv[c, j])
            out[i, j] = total
    return out


@pytest.mark.parametrize("runs", [1, 3, 13])
def test_dense_blocks_equal_the_sparse_sums_bit_for_bit(runs):
    rng = np.random.default_rng(runs)
    rows, q, m = 2 * BLOCK_ROWS + 3, 11, 6  # a partial last block
    both = rng.normal(size=(rows, q + m)) * rng.lognormal(sigma=3.0, size=(rows, q + m))
    both[rng.random(both.shape) < 0.45] = 0.0  # scattered zeros inside the spans
    both[:, 4:9] = 0.0  # a gap wider than SPAN_GAP: two spans
    both[5] = 0.0  # an empty row (its output is +0.0)
    both[7, 2] = -0.0
    zv = rng.normal(size=(q + m, runs)) * 1e3
    zv[3] = 0.0
    zv[2, 0] = -0.0
    spans, starts, values = block_rows(both[:, :q], both[:, q:])
    assert len(starts) == -(-rows // BLOCK_ROWS) + 1
    assert len(spans) > len(starts) - 1  # the wide gap split a block's columns
    out = np.full((rows, runs), np.nan)
    affine_into(out, zv, np.empty((BLOCK_ROWS, runs)), spans, starts, values)
    expected = _column_order_product(both, zv)
    assert np.array_equal(out.view(np.int64), expected.view(np.int64))  # signs of zero too


def test_block_rows_keeps_every_coefficient_at_its_place():
    rng = np.random.default_rng(0)
    both = rng.normal(size=(10, 9))
    both[:, 3] = 0.0
    spans, starts, values = block_rows(both[:, :5], both[:, 5:])
    rebuilt = np.zeros((2 * BLOCK_ROWS, 9))
    for g in range(len(starts) - 1):
        for first, end, offset in spans[starts[g] : starts[g + 1]]:
            for c in range(first, end):
                base = offset + (c - first) * BLOCK_ROWS
                block = slice(g * BLOCK_ROWS, (g + 1) * BLOCK_ROWS)
                rebuilt[block, c] = values[base : base + BLOCK_ROWS]
    assert np.array_equal(rebuilt[:10], both) and not rebuilt[10:].any()


def test_sparse_rows_still_gives_the_nonzeros_row_by_row_with_a_warning():
    from uwsnake.sim.compiled_loop import sparse_rows

    matrix, other = np.array([[0.0, 2.0], [3.0, 0.0]]), np.array([[0.0], [5.0]])
    with pytest.deprecated_call(match="block_rows"):
        starts, columns, values = sparse_rows(matrix, other)
    assert starts.tolist() == [0, 1, 3]
    assert columns.tolist() == [1, 0, 2]
    assert values.tolist() == [2.0, 3.0, 5.0]
