"""The lane kernels' polynomial sine and cosine (uwsnake.models._sincos) against the C library.

The C library's ``sin`` and ``cos`` (glibc: within about 0.5 ulp) are the reference; the
polynomial may differ from them by at most 1 ulp, nowhere by more, and is within 1 ulp of the
exact value (checked with a 70-digit Taylor series, independently of the library). Exact
facts: odd and even bit for bit, the sign of zero, NaN for inf and NaN, the library's own
values past the reduction's range.
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext
from fractions import Fraction

import numpy as np
import pytest
from numba import njit

from uwsnake.models import _sincos
from uwsnake.models._sincos import REDUCTION_LIMIT, sin_cos_into

# pi to 80 digits, for the exact reference
_PI = Decimal(
    "3.1415926535897932384626433832795028841971693993751058209749445923078164062862089986"
)


@njit(cache=False)
def _library(angles, sines, cosines):
    """The C library's sin and cos of every angle (numba calls libm's, as the kernels do)."""
    for k in range(angles.shape[0]):
        sines[k] = math.sin(angles[k])
        cosines[k] = math.cos(angles[k])


def _both(angles):
    """``(polynomial sin, cos), (library sin, cos)`` of ``angles``."""
    poly = np.empty_like(angles), np.empty_like(angles)
    lib = np.empty_like(angles), np.empty_like(angles)
    sin_cos_into(angles, *poly)
    _library(angles, *lib)
    return poly, lib


def _ulps(a, b):
    """``|a - b|`` in units in the last place (distance along the ordered doubles; +0 = -0)."""
    ia, ib = a.view(np.int64), b.view(np.int64)
    ia = np.where(ia < 0, np.int64(-(2**63)) - ia, ia)  # sign-magnitude -> ordered integers
    ib = np.where(ib < 0, np.int64(-(2**63)) - ib, ib)
    return np.abs(ia - ib)


def _angles():
    """10^6 random angles in [-1e3, 1e3]; the doubles nearest each multiple of pi/4 up to the
    limit (where the reduction cancels most), +-1 ulp; tiny to large magnitudes."""
    rng = np.random.default_rng(2026)
    k = np.arange(1, int(REDUCTION_LIMIT / (np.pi / 4))) / 2
    # k pi/2 to 150 bits, rounded once (k pio2_1 is exact): the nearest double to it
    quarter = k * _sincos._PIO2_1 + (k * _sincos._PIO2_2 + k * _sincos._PIO2_3)
    quarter = quarter[quarter <= REDUCTION_LIMIT]
    near = [quarter, np.nextafter(quarter, np.inf), np.nextafter(quarter, -np.inf)]
    small = np.logspace(-300, np.log10(REDUCTION_LIMIT), 20_000)
    return np.concatenate([rng.uniform(-1e3, 1e3, 1_000_000), *near, small, -small])


@pytest.fixture(scope="module")
def values():
    angles = _angles()
    return angles, *_both(angles)


def test_the_library_reference_is_python_s_math_sin_and_cos(values):
    angles, _, (sines, cosines) = values
    every = slice(None, None, 997)
    assert np.array_equal(sines[every], [math.sin(a) for a in angles[every]])
    assert np.array_equal(cosines[every], [math.cos(a) for a in angles[every]])


def test_within_one_ulp_of_the_library_everywhere_a_few_percent_differ(values):
    angles, (sines, cosines), (lib_sines, lib_cosines) = values
    assert angles.size > 4_000_000
    for mine, lib in ((sines, lib_sines), (cosines, lib_cosines)):
        ulps = _ulps(mine, lib)
        assert ulps.max() == 1
        # measured 3.1 % on the random angles (msun's kernels are within 0.73 ulp of the
        # exact value, glibc's within 0.52): an error in the reduction's double-double tail
        # (half an ulp of the reduced angle) made it 15 %, with 2-ulp differences
        assert 0.01 < np.mean(ulps[:1_000_000] > 0) < 0.05


def _exact_sin(x):
    """sin x to about 70 digits: Taylor series after reducing by 2 pi in 80-digit arithmetic."""
    with localcontext() as context:
        context.prec = 80
        y = Decimal(x) % (2 * _PI)
        term = total = y
        k = 1
        while abs(term) > Decimal(10) ** -75:
            term = -term * y * y / ((k + 1) * (k + 2))
            total += term
            k += 2
        return total


def test_within_one_ulp_of_the_exact_value_where_it_differs_from_the_library(values):
    angles, (sines, cosines), (lib_sines, lib_cosines) = values
    worst = 0.0
    for mine, lib, shift in ((sines, lib_sines, 0.0), (cosines, lib_cosines, 1.0)):
        for k in np.flatnonzero(mine != lib)[:150]:
            exact = _exact_sin(Decimal(float(angles[k])) + Decimal(shift) * _PI / 2)
            ulp = Decimal(float(np.spacing(abs(float(exact)))))
            worst = max(worst, float(abs(Decimal(float(mine[k])) - exact) / ulp))
    assert worst < 1.0  # measured 0.73


def test_odd_and_even_bit_for_bit_and_the_sign_of_zero(values):
    angles, (sines, cosines), _ = values
    (minus_sines, minus_cosines), _ = _both(-angles)
    assert np.array_equal(minus_sines, -sines) and np.array_equal(minus_cosines, cosines)
    (zero_sines, zero_cosines), _ = _both(np.array([0.0, -0.0]))
    assert np.array_equal(np.signbit(zero_sines), [False, True])
    assert np.array_equal(zero_cosines, [1.0, 1.0])


def test_special_values_are_the_library_s():
    tiny = [5e-324, -5e-324, 2.0**-1022, 1e-300, -(2.0**-30), 2.0**-27]
    past = [np.nextafter(REDUCTION_LIMIT, np.inf), 3e6, -1e7, 1e22, -1e300, 1.7e308]
    special = np.array([np.inf, -np.inf, np.nan, *tiny, REDUCTION_LIMIT, *past])
    (sines, cosines), (lib_sines, lib_cosines) = _both(special)
    assert np.all(np.isnan(sines[:3])) and np.all(np.isnan(cosines[:3]))
    assert np.array_equal(sines[3:9], tiny) and np.all(cosines[3:9] == 1.0)
    assert np.array_equal(sines[3:], lib_sines[3:])
    assert np.array_equal(cosines[3:], lib_cosines[3:])


def test_the_reduction_s_products_are_exact_up_to_the_limit():
    # |k| = rint(|x| 2/pi) < 2^20 and each part of pi/2 has at most 33 significant bits, so
    # k * part fits the 53 bits of a double (the reduction's exactness, module docstring)
    assert REDUCTION_LIMIT * (2 / math.pi) + 0.5 < 2**20
    for part in (_sincos._PIO2_1, _sincos._PIO2_2, _sincos._PIO2_3):
        odd = Fraction(part).numerator
        while odd % 2 == 0:
            odd //= 2
        assert odd.bit_length() <= 33
        k = 2**20 - 1
        assert Fraction(k * part) == k * Fraction(part)
