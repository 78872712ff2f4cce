"""The lane kernels' default sine and cosine (uwsnake.models._glibc_sincos) against the C library.

Where the reproduction is expected to hold (x86-64, glibc 2.28 or later, a processor with
FMA: the library's FMA build), every sine and cosine must be the library's bit for bit, over
each of s_sincos.c's ranges, their bounds and past them; the table read from the library
must be sin and cos of k/128 to about 2^-104 (checked with a 40-digit Taylor series,
independently of the library); and the check that switches the reproduction on must fail
when a bit differs. The lane kernels read the table and the switch at run time (a kernel
loaded from numba's cache too): with the switch off they call the library.
"""

from __future__ import annotations

import math
import os
import platform
from decimal import Decimal, localcontext
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from uwsnake import FullModel, SnakeParams
from uwsnake.models import _glibc_sincos
from uwsnake.models._glibc_sincos import (
    SCRATCH_ROWS,
    TABLE_ROWS,
    library_sin_cos_into,
    library_table,
    reproduces_library,
)
from uwsnake.models.compiled import rk4_interval, rk4_lanes


def _expected_here() -> bool:
    """x86-64 with glibc >= 2.28 and FMA: where the library runs the code reproduced."""
    try:
        name, version = os.confstr("CS_GNU_LIBC_VERSION").split()
        flags = Path("/proc/cpuinfo").read_text()
    except (ValueError, OSError, AttributeError):
        return False
    major, minor = (int(part) for part in version.split(".")[:2])
    return (
        platform.machine() == "x86_64"
        and name == "glibc"
        and (major, minor) >= (2, 28)
        and " fma " in flags.replace("\n", " ")
    )


needs_glibc_fma = pytest.mark.skipif(
    not _expected_here(), reason="the reproduction is of x86-64 glibc >= 2.28 with FMA"
)


@njit(cache=False)
def _library(angles, sines, cosines):
    """The C library's sine and cosine of every angle (numba calls libm, as the kernels do)."""
    for k in range(angles.shape[0]):
        cosines[k] = np.cos(angles[k])
        sines[k] = np.sin(angles[k])


def _differing(angles, table=None):
    """Indices of ``angles`` whose reproduced sine or cosine differs from the library's."""
    table = library_table() if table is None else table
    m = angles.shape[0]
    ours, theirs = (np.empty(m), np.empty(m)), (np.empty(m), np.empty(m))
    library_sin_cos_into(angles, *ours, np.empty(SCRATCH_ROWS * m), table)
    _library(angles, *theirs)
    bits = [(a.view(np.int64) != b.view(np.int64)) for a, b in zip(ours, theirs, strict=True)]
    return np.flatnonzero(bits[0] | bits[1])


@needs_glibc_fma
def test_the_reproduction_holds_where_expected():
    assert reproduces_library()
    assert library_table().any()


@needs_glibc_fma
@pytest.mark.parametrize("span", [0.126, 0.8555, 0.87, 2.4263, 40.0, 1e4, 1e8, 1e300])
def test_every_sine_and_cosine_is_the_librarys_bit_for_bit(span):
    angles = np.random.default_rng(int(math.log10(span) * 10 + 100)).uniform(-span, span, 400_000)
    assert _differing(angles).size == 0


@needs_glibc_fma
def test_range_bounds_and_special_values_are_the_librarys():
    bounds = [2.0**-27, 0.126, 0.85546875, 2.426265, 105414350.0, math.pi / 2, math.pi]
    near = [np.nextafter(b, d) for b in bounds for d in (0.0, np.inf)] + bounds
    grid = list(np.arange(TABLE_ROWS) / 128.0)
    multiples = list(np.round(np.geomspace(1.0, 6.6e7, 300)) * (np.pi / 2))
    special = [0.0, 5e-324, 1e-300, 1e-9, np.inf, np.nan, 1e308, 2.0**60]
    angles = np.array(near + grid + multiples + special)
    angles = np.concatenate([angles, -angles])
    assert _differing(angles).size == 0


def _exact_sin_cos(x: Decimal) -> tuple[Decimal, Decimal]:
    """sin x and cos x by their Taylor series to 40 digits (|x| < 1)."""
    with localcontext() as context:
        context.prec = 45
        sine, cosine, term, k = Decimal(0), Decimal(0), Decimal(1), 0
        while term != 0 and abs(term) > Decimal(10) ** -44:
            if k % 2 == 0:
                cosine += term if k % 4 == 0 else -term
            else:
                sine += term if k % 4 == 1 else -term
            k += 1
            term = term * x / k
        return sine, cosine


@needs_glibc_fma
def test_the_table_is_sin_and_cos_of_the_grid():
    rows = library_table().reshape(TABLE_ROWS, 4)
    for k, (sn, ssn, cs, ccs) in enumerate(rows):
        for value, remainder, exact in zip(
            (sn, cs), (ssn, ccs), _exact_sin_cos(Decimal(k) / 128), strict=True
        ):
            assert value == float(exact)  # correctly rounded
            error = abs(float(exact - Decimal(value)) - remainder)
            assert error <= 2.0**-104 * abs(value)  # value + remainder: a double-double's worth


def test_the_check_fails_when_a_bit_differs():
    table = library_table().copy()
    table[4 * 100] = np.nextafter(table[4 * 100], 1.0)  # sin(100/128) one ulp up
    assert _glibc_sincos._disagreements(_glibc_sincos._probe_angles(), table) > 0


def _lane_runs(count=5, seed=4):
    rng = np.random.default_rng(seed)
    model = FullModel(SnakeParams.paper())
    n = model.params.n_links
    x = rng.uniform(-1.0, 1.0, (count, 2 * n + 4))
    u = rng.normal(0.0, 1.0, (count, n - 1))
    return model, x, u


@pytest.mark.parametrize("reproduced", [True, False])
def test_the_lanes_read_the_switch_and_the_table_at_run_time(reproduced):
    """A wrong table changes the lanes' results only while the switch is on."""
    model, x, u = _lane_runs()
    w, coef, geometry = np.zeros(x.shape[1]), model.coefficient_vector, model.geometry
    alone = np.array(
        [
            rk4_interval(state, us, w, 1e-3, 20, coef, geometry)
            for state, us in zip(x, u, strict=True)
        ]
    )
    shared = _glibc_sincos._SHARED
    saved = shared.copy()
    try:
        shared[:-1] = 0.5  # no sine table
        shared[-1] = 1.0 if reproduced else 0.0
        lanes = np.array(x.T, order="C")
        count = x.shape[0]
        rk4_lanes(lanes, np.array(u.T, order="C"), np.zeros_like(lanes), 1e-3, 20,
                  np.array(np.tile(coef[:, None], (1, count)), order="C"), geometry[0],
                  np.ones(count, dtype=np.bool_))  # fmt: skip
    finally:
        shared[:] = saved
    assert np.array_equal(lanes.T, alone) != reproduced
