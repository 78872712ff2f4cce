"""Sine and cosine of doubles as straight-line code, which LLVM packs into vector lanes.

The lane kernels' opt-in ``sincos=1`` mode (:mod:`uwsnake.models._lane_kernel`): the C
library's ``sin`` and ``cos`` are one scalar call per angle, the same function here is
arithmetic and selects only, so that a loop over a block's runs runs in the processor's
vector registers. It follows FreeBSD msun's double-precision sine and cosine
(``e_rem_pio2.c``'s medium-size Cody-Waite reduction, ``k_sin.c``, ``k_cos.c``; the same
constants, operations and order), with every branch of that code made unconditional:

- ``x`` is reduced by pi/2 (Cody & Waite, "Software Manual for the Elementary Functions",
  1980, ch. 8): ``k = rint(x 2/pi)``, ``r = x - k pi/2`` as a double-double ``y0 + y1``, with
  pi/2 in three parts of at most 33 bits and a tail (``pio2_1 + pio2_2 + pio2_3 + pio2_3t``:
  the 151 bits fdlibm uses). For ``|x| <= REDUCTION_LIMIT`` = 2^20, ``|k| < 2^20`` and the
  parts have 31, 32 and 28 significant bits, so every product ``k * pio2_i`` is exact; each
  subtraction's rounding error is kept (Fast2Sum), so ``y0 + y1`` is ``x - k pi/2`` to the
  double-double's precision (about 2^-104 relative) plus under 2^-130 absolute from the tail.
  The three rounds run whatever the cancellation, and the second round's rounding error is
  carried into the third (fdlibm runs the third only after a cancellation, where that error
  is zero, and drops it; carrying it is what keeps the unconditional rounds exact). The
  tests take the double nearest every multiple of pi/4 up to the limit, where the reduction
  cancels most.
- ``sin`` and ``cos`` of ``y0 + y1`` on [-pi/4, pi/4] (slightly past it where ``x 2/pi``
  rounds up a half) are msun's minimax polynomials of degree 13 and 14 with the first-order
  correction for ``y1`` (their error bound 2^-58 relative on [-pi/4, pi/4]), and the
  quadrant ``k mod 4`` swaps and negates them.
- Past the reduction's range (``|x| > REDUCTION_LIMIT``, finite) the value is the C
  library's, in a second loop over the angles that need it (a branch in the first would
  keep it scalar); ``x`` = +-inf or NaN gives NaN as the library does (the arithmetic
  propagates it).

No fastmath, no contraction: the same operations round the same way on every CPU (LLVM
keeps their order and fuses no multiply-add). Accuracy (tests/models/test_sincos.py): within
1 ulp of the exact value over the reduction's range (0.73 ulp the largest error found; msun
claims under 1 ulp for these kernels), so at most 1 ulp from the C library's (glibc, within
about 0.52 ulp): over 10^6 random angles in [-1e3, 1e3] 3.1 % of the sines and cosines
differ from glibc's, each by 1 ulp. Odd and even exactly: ``sin(-x) == -sin(x)``,
``cos(-x) == cos(x)`` bit for bit, ``sin(+-0) = +-0``.

The FreeBSD sources this follows carry this notice, kept here as it asks:

    Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.

    Developed at SunSoft, a Sun Microsystems, Inc. business.
    Permission to use, copy, modify, and distribute this
    software is freely granted, provided that this notice
    is preserved.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from uwsnake._compiled import njit

#: Largest ``|x|`` whose reduction is exact (module docstring); past it, the C library's.
REDUCTION_LIMIT = 2.0**20
# below it sin x rounds to x (the next term, x^3 / 6, is under half an ulp: msun's s_sin.c)
_TINY = 2.0**-27
# 1.5 * 2^52: (a + _ROUND) - _ROUND is a rounded to the nearest integer, ties to even, for
# |a| < 2^51 (the shifted sum has no fraction bits left)
_ROUND = 6755399441055744.0

# e_rem_pio2.c: 2/pi to 53 bits; pi/2 = pio2_1 + pio2_2 + pio2_3 + pio2_3t (33 bits a part,
# the tail rounded to a double)
_INVPIO2 = 6.36619772367581382433e-01  # 0x3FE45F30 6DC9C883
_PIO2_1 = 1.57079632673412561417e00  # 0x3FF921FB 54400000
_PIO2_2 = 6.07710050630396597660e-11  # 0x3DD0B461 1A600000
_PIO2_3 = 2.02226624871116645580e-21  # 0x3BA3198A 2E000000
_PIO2_3T = 8.47842766036889956997e-32  # 0x397B839A 252049C1
# k_sin.c: sin x ~ x + S1 x^3 + ... + S6 x^13 on [-pi/4, pi/4]
_S1 = -1.66666666666666324348e-01  # 0xBFC55555 55555549
_S2 = 8.33333333332248946124e-03  # 0x3F811111 1110F8A6
_S3 = -1.98412698298579493134e-04  # 0xBF2A01A0 19C161D5
_S4 = 2.75573137070700676789e-06  # 0x3EC71DE3 57B1FE7D
_S5 = -2.50507602534068634195e-08  # 0xBE5AE5E6 8A2B9CEB
_S6 = 1.58969099521155010221e-10  # 0x3DE5D93A 5ACFD57C
# k_cos.c: cos x ~ 1 - x^2 / 2 + C1 x^4 + ... + C6 x^14 on [-pi/4, pi/4]
_C1 = 4.16666666666666019037e-02  # 0x3FA55555 5555554C
_C2 = -1.38888888888741095749e-03  # 0xBF56C16C 16C15177
_C3 = 2.48015872894767294178e-05  # 0x3EFA01A0 19CB1590
_C4 = -2.75573143513906633035e-07  # 0xBE927E4F 809C52AD
_C5 = 2.08757232129817482790e-09  # 0x3E21EE9E BDB4B1C4
_C6 = -1.13596475577881948265e-11  # 0xBDA8FAE9 BE8838D4


@njit(cache=True, inline="always")
def _reduce(x: float) -> tuple[float, float, float]:
    """``(k, y0, y1)``: ``x = k pi/2 + y0 + y1``, ``|y0| <~ pi/4`` (e_rem_pio2.c, medium case).

    Exact for ``|x| <= REDUCTION_LIMIT`` (module docstring); NaN for a non-finite ``x``.
    """
    k = (x * _INVPIO2 + _ROUND) - _ROUND  # rint(x 2/pi)
    r = x - k * _PIO2_1  # exact: k * pio2_1 is, and r is near the difference (Sterbenz)
    w = k * _PIO2_2  # exact; t - w = r + e exactly (Fast2Sum: e is r's rounding error)
    t = r
    r = t - w
    e = (t - r) - w
    w = k * _PIO2_3  # exact; e gathers both rounds' rounding errors (msun drops the second
    t = r  # round's: it runs the third only after a cancellation, where that error is 0)
    r = t - w
    e = ((t - r) - w) + e
    w = k * _PIO2_3T - e  # the tail: x - k pi/2 = r - w to 33 + 33 + 33 + 53 bits of pi/2
    y0 = r - w
    return k, y0, (r - y0) - w


@njit(cache=True, inline="always")
def _kernel_sin(x: float, y: float) -> float:
    """sin(x + y) for ``|x| <~ pi/4``, ``|y| <= ulp(x) / 2`` (k_sin.c, ``iy = 1``)."""
    z = x * x
    w = z * z
    r = _S2 + z * (_S3 + z * _S4) + z * w * (_S5 + z * _S6)
    v = z * x
    # sin(x + y) ~ sin x + (1 - x^2 / 2) y (k_sin.c, step 4)
    return x - ((z * (0.5 * y - v * r) - y) - v * _S1)


@njit(cache=True, inline="always")
def _kernel_cos(x: float, y: float) -> float:
    """cos(x + y) for ``|x| <~ pi/4``, ``|y| <= ulp(x) / 2`` (k_cos.c)."""
    z = x * x
    w = z * z
    r = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w = 1.0 - hz
    # cos(x + y) ~ cos x - x y, with 1 - hz's rounding error added back (k_cos.c)
    return w + (((1.0 - w) - hz) + (z * r - x * y))


@njit(cache=True, inline="always")
def reduced_sin_cos(x: float) -> tuple[float, float]:
    """``(sin x, cos x)`` for ``|x| <= REDUCTION_LIMIT`` or non-finite ``x``, without a branch.

    Straight-line code (the conditions are selects), so that a loop over angles vectorises;
    past ``REDUCTION_LIMIT`` the result is wrong: :func:`sin_cos_into` replaces it there.

    Parameters
    ----------
    x : float
        The angle [rad].

    Returns
    -------
    sin, cos : float
        Its sine and cosine (NaN for +-inf and NaN).
    """
    k, y0, y1 = _reduce(x)
    sine = _kernel_sin(y0, y1)
    cosine = _kernel_cos(y0, y1)
    quadrant = k - 4.0 * np.floor(0.25 * k)  # k mod 4 exactly: 0, 1, 2 or 3 (NaN for non-finite x)
    odd = quadrant == 1.0 or quadrant == 3.0  # sin(y + pi/2) = cos y, cos(y + pi/2) = -sin y
    s = cosine if odd else sine
    c = sine if odd else cosine
    s = -s if quadrant >= 2.0 else s  # sin(y + pi) = -sin y
    c = -c if quadrant == 1.0 or quadrant == 2.0 else c  # cos(y + pi) = -cos y
    s = x if abs(x) < _TINY else s  # keeps the sign of +-0 (msun returns x there too)
    return s, c


@njit(cache=True)  # compiled once for both lane integrators (inlined into them: no faster)
def sin_cos_into(
    angles: NDArray[np.float64], sines: NDArray[np.float64], cosines: NDArray[np.float64]
) -> None:
    """``sines[k], cosines[k] = sin(angles[k]), cos(angles[k])`` for every k, vectorised.

    :func:`reduced_sin_cos` over all the angles (one vector loop, which also notes whether
    any angle is past :data:`REDUCTION_LIMIT`), then, only if one is, the C library's
    values for those (a second, scalar loop: a branch in the first would keep it scalar).

    Parameters
    ----------
    angles : ndarray, shape (m,)
        The angles [rad].
    sines, cosines : ndarray, shape (m,)
        Receive their sines and cosines (may not overlap ``angles``).
    """
    large = False
    for k in range(angles.shape[0]):
        sines[k], cosines[k] = reduced_sin_cos(angles[k])
        large |= abs(angles[k]) > REDUCTION_LIMIT
    if large:
        for k in range(angles.shape[0]):
            if abs(angles[k]) > REDUCTION_LIMIT:  # and +-inf: the library's NaN
                sines[k] = math.sin(angles[k])
                cosines[k] = math.cos(angles[k])
