"""Rows of floats as CSV text, byte for byte what ``numpy.savetxt(fmt="%.10g")`` writes, fast.

``timeseries.csv`` holds every value as C's ``%.10g`` (ten significant digits, the shorter of
the fixed and exponent forms, trailing zeros dropped: C99 7.21.6.1). :func:`csv_rows`
formats a table in one compiled pass instead of one Python ``%`` per row: each value ``x`` is
scaled to ``v = |x| 10^(9 - e)`` with ``1e9 <= v < 1e10`` (``e`` its decimal exponent) by one
multiplication or division by a correctly rounded power of ten, so ``v`` is within 2.3e-16 of
its exact value, under 2.3e-6 in absolute terms; rounding ``v`` to an integer then gives the
ten digits printf gives, except where the exact ``v`` may lie within that error of a
half-integer (a rounding tie), or ``|x|`` is below 1e-298 (subnormal scales). Those rows,
about one in a thousand, are formatted by Python's ``%`` instead, so the text is always
exactly ``%.10g``'s.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from uwsnake._compiled import njit

__all__ = ["FORMAT", "csv_rows"]

#: The printf format of every value (Python's ``%`` applies it exactly).
FORMAT = "%.10g"

#: Correctly rounded powers of ten 1e0 .. 1e308 (Python parses each literal exactly rounded).
_POWERS = np.array([float(f"1e{k}") for k in range(309)])
#: Largest bytes one value takes: ``-1.234567891e-100`` and its comma.
_WIDTH = 18
#: Smallest magnitude formatted in compiled code (below it the power of ten would overflow).
_TINY = 1e-298
#: A scaled value this close to a half-integer may round either way: Python formats its row.
_TIE = 1e-5


@njit(inline="always")  # one compiled function (one cache entry) in all
def _scaled(a: float, k: int, powers: NDArray[np.float64]) -> float:  # pragma: no cover
    """``a 10^k`` with one rounding (``powers[|k|]`` is correctly rounded)."""
    return a * powers[k] if k >= 0 else a / powers[-k]


@njit(inline="always")  # one compiled function (one cache entry) in all
def _put_int(out: NDArray[np.uint8], pos: int, value: int) -> int:  # pragma: no cover
    """Write the decimal digits of ``value >= 0`` at ``out[pos]``; return the next position."""
    digits = 1
    power = 10
    while power <= value:
        digits += 1
        power *= 10
    for i in range(digits - 1, -1, -1):
        out[pos + i] = 48 + value % 10
        value //= 10
    return pos + digits


@njit(inline="always")  # one compiled function (one cache entry) in all
def _put_word(out: NDArray[np.uint8], pos: int, a: int, b: int, c: int) -> int:  # pragma: no cover
    """Write the three bytes ``a b c`` at ``out[pos]``; return the next position."""
    out[pos] = a
    out[pos + 1] = b
    out[pos + 2] = c
    return pos + 3


@njit(inline="always")  # one compiled function (one cache entry) in all
def _put_digits(out: NDArray[np.uint8], pos: int, value: np.uint64, count: int, point: int) -> int:
    """Write the ``count`` digits of ``value`` at ``out[pos]``, a "." after the first ``point``.

    ``point >= count``: no decimal point. Returns the next position.
    """  # pragma: no cover
    end = pos + count + (1 if point < count else 0)
    at = end - 1
    for i in range(count - 1, -1, -1):
        out[at] = np.uint64(48) + value % np.uint64(10)
        value //= np.uint64(10)
        at -= 1
        if i == point:
            out[at] = 46  # "."
            at -= 1
    return end


@njit(inline="always")  # one compiled function (one cache entry) in all
def _put_value(  # pragma: no cover
    out: NDArray[np.uint8], pos: int, x: float, powers: NDArray[np.float64]
) -> int:
    """Write ``x`` as ``%.10g`` at ``out[pos]``; return the next position, or -1 (a tie)."""
    if x != x:
        return _put_word(out, pos, 110, 97, 110)  # "nan"
    if math.copysign(1.0, x) < 0.0:
        out[pos] = 45  # "-"
        pos += 1
    a = abs(x)
    if a == math.inf:
        return _put_word(out, pos, 105, 110, 102)  # "inf"
    if a == 0.0:
        out[pos] = 48
        return pos + 1
    if a < _TINY:
        return -1
    # the decimal exponent from the binary one (a in [2^(b-1), 2^b)): e or e - 1
    e = math.floor((math.frexp(a)[1] - 1) * 0.30102999566398120)
    v = _scaled(a, 9 - e, powers)
    if v >= 1e10:
        e += 1
        v = _scaled(a, 9 - e, powers)
    elif v < 1e9:
        e -= 1
        v = _scaled(a, 9 - e, powers)
    if abs(v - math.floor(v) - 0.5) < _TIE:
        return -1
    mantissa = np.uint64(v + 0.5)  # rounded (v > 0); unsigned: divisions by 10 are cheap
    if mantissa >= np.uint64(10_000_000_000):  # 9999999999.5 and above: one digit more
        mantissa //= np.uint64(10)
        e += 1
    count = 10  # significant digits, trailing zeros dropped
    while mantissa % np.uint64(10) == np.uint64(0):
        mantissa //= np.uint64(10)
        count -= 1
    if 0 <= e < 10:  # fixed notation: e + 1 digits before the point, then zeros or the rest
        if count > e + 1:
            return _put_digits(out, pos, mantissa, count, e + 1)
        pos = _put_digits(out, pos, mantissa, count, count)
        for _ in range(e + 1 - count):
            out[pos] = 48
            pos += 1
        return pos
    if -4 <= e < 0:  # fixed notation: "0." and -e - 1 zeros before the digits
        out[pos] = 48
        out[pos + 1] = 46
        pos += 2
        for _ in range(-e - 1):
            out[pos] = 48
            pos += 1
        return _put_digits(out, pos, mantissa, count, count)
    pos = _put_digits(out, pos, mantissa, count, 1)
    out[pos] = 101  # "e"
    out[pos + 1] = 45 if e < 0 else 43
    pos += 2
    if abs(e) < 10:
        out[pos] = 48
        pos += 1
    return _put_int(out, pos, abs(e))


@njit(cache=True)
def _format_table(  # pragma: no cover
    table: NDArray[np.float64],
    out: NDArray[np.uint8],
    ends: NDArray[np.int64],
    powers: NDArray[np.float64],
) -> None:
    """Write the rows of ``table`` into ``out``; ``ends[r]`` the end of row r, -1 if a tie."""
    pos = 0
    for r in range(table.shape[0]):
        start = pos
        tie = False
        for c in range(table.shape[1]):
            if c > 0:
                out[pos] = 44  # ","
                pos += 1
            pos = _put_value(out, pos, table[r, c], powers)
            if pos < 0:
                tie = True
                break
        if tie:
            pos = start
            ends[r] = -1
            continue
        out[pos] = 10  # "\n"
        pos += 1
        ends[r] = pos


def csv_rows(table: NDArray[np.float64]) -> bytes:
    """The rows of ``table`` as CSV lines, each value as ``%.10g`` (module docstring).

    Parameters
    ----------
    table : numpy.ndarray, shape (rows, columns)
        The values (converted to float64).

    Returns
    -------
    bytes
        One line per row, values separated by commas, each line ending in a newline: the
        bytes ``numpy.savetxt(handle, table, delimiter=",", fmt="%.10g")`` writes.
    """
    table = np.ascontiguousarray(table, dtype=np.float64)
    if table.ndim != 2:
        raise ValueError(f"table has shape {table.shape}; expected (rows, columns)")
    rows, columns = table.shape
    if rows == 0:
        return b""
    out = np.empty(rows * (columns * _WIDTH + 1), dtype=np.uint8)
    ends = np.empty(rows, dtype=np.int64)
    _format_table(table, out, ends, _POWERS)
    ties = np.flatnonzero(ends < 0)
    # a tie row takes no bytes in ``out``: the rows between ties are contiguous there
    filled = np.maximum.accumulate(np.concatenate([[0], ends]))
    line = ",".join([FORMAT] * columns) + "\n"
    parts: list[bytes | memoryview] = []
    view, start = memoryview(out.data), 0
    for r in ties:  # Python's % formats the row of a tie
        parts += [view[start : filled[r]], (line % tuple(table[r].tolist())).encode()]
        start = filled[r]
    parts.append(view[start : filled[-1]])
    return b"".join(parts)
