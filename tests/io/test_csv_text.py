"""timeseries.csv's formatter: byte for byte what numpy.savetxt(fmt="%.10g") writes."""

from __future__ import annotations

import io

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from uwsnake.io.csv_text import csv_rows


def savetxt_bytes(table: np.ndarray) -> bytes:
    """The previous writer: numpy's savetxt with the same format."""
    out = io.BytesIO()
    np.savetxt(out, table, delimiter=",", fmt="%.10g")
    return out.getvalue()


EDGES = [
    0.0, -0.0, np.nan, -np.nan, np.inf, -np.inf, 1e23, 1e22, 9.999999999e22, 0.1, 1e-4,
    9.9999999995e-5, 1e-5, 123456789012.0, 9999999999.5, 9999999999.4, 999999999.95,
    1e10, 1e9, 5e-324, 2.2250738585072014e-308, 1e-298, 1e-299, 1.7976931348623157e308,
    -2.5, 0.5, 1.25, 100.0, 1234567890.0, 12345678905.0, 0.00012345678905, 3e-310,
]  # fmt: skip


def test_edge_values_match_savetxt():
    table = np.array(EDGES).reshape(4, 8)
    assert csv_rows(table) == savetxt_bytes(table)


def test_ties_fall_back_to_python_formatting():
    # eleven significant digits ending in 5: the scaled value is within 1e-5 of a tie
    rng = np.random.default_rng(7)
    digits = rng.integers(10**9, 10**10, size=300)
    exponents = rng.integers(-30, 30, size=300)
    values = np.array([float(f"{d}5e{k}") for d, k in zip(digits, exponents, strict=True)])
    table = np.stack([values, -values, values * 3.0], axis=1)
    assert csv_rows(table) == savetxt_bytes(table)


@settings(max_examples=200, deadline=None)
@given(
    hnp.arrays(
        np.float64,
        hnp.array_shapes(min_dims=2, max_dims=2, min_side=1, max_side=12),
        elements=st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True),
    )
)
def test_any_table_matches_savetxt(table):
    assert csv_rows(table) == savetxt_bytes(table)


def test_run_like_values_and_chunks_match():
    rng = np.random.default_rng(3)
    table = np.cumsum(rng.standard_normal((2000, 30)) * 1e-3, axis=0)
    table[:, 0] = 0.01 * np.arange(2000)
    assert csv_rows(table) == savetxt_bytes(table)
    assert csv_rows(table[:0]) == b""


def test_a_table_of_other_dimensions_is_refused():
    with pytest.raises(ValueError, match="table has shape"):
        csv_rows(np.zeros(3))
