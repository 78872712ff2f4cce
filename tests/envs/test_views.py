"""The env kernel's borrowed views: the same memory as numpy's, and no reference kept."""

from __future__ import annotations

import sys

import numpy as np
from numba import njit

from uwsnake.envs._views import borrowed, row_of, stack_vector


@njit
def _fill_rows(table):
    """Row b of ``table`` (B, d, k) gets b + 10 j + 100 i through the views."""
    for b in range(table.shape[0]):
        rows = row_of(table, b)
        for j in range(rows.shape[0]):
            row = row_of(rows, j)
            for i in range(row.shape[0]):
                row[i] = b + 10.0 * j + 100.0 * i


@njit
def _sum_through(values):
    """The sum of ``values`` (n,), copied into stack scratch through a borrowed view."""
    view = borrowed(values)
    scratch = stack_vector(view.shape[0])
    for i in range(view.shape[0]):
        scratch[i] = view[i]
    total = 0.0
    for i in range(scratch.shape[0]):
        total += scratch[i]
    return total


def test_row_views_write_the_parents_memory():
    table = np.zeros((3, 2, 4))
    references = sys.getrefcount(table)
    _fill_rows(table)
    b, j, i = np.meshgrid(np.arange(3), np.arange(2), np.arange(4), indexing="ij")
    np.testing.assert_array_equal(table, b + 10.0 * j + 100.0 * i)
    assert sys.getrefcount(table) == references  # nothing kept hold of it


def test_borrowed_and_stack_scratch_read_the_same_values():
    values = np.random.default_rng(0).normal(size=37)
    assert _sum_through(values) == sum(values.tolist())  # the same order of additions
