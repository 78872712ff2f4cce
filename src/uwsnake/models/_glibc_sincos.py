"""The GNU C library's sine and cosine, operation for operation, as code that vectorises.

The lane kernels' default sines and cosines (:mod:`uwsnake.models._lane_kernel`,
``sincos=0``): the single-run kernel calls the C library's ``sincos`` once per link angle, a
scalar call that keeps a block of runs from the processor's vector registers. On x86-64
GNU/Linux with glibc 2.28 or later and a processor with fused multiply-add (the library then
runs its FMA build), this module computes the same bits with arithmetic, table loads and
selects only, so that a loop over a block's runs packs into vector lanes.

It follows glibc's ``sysdeps/ieee754/dbl-64/s_sincos.c`` (and the helpers ``do_sin``,
``do_cos`` and ``reduce_sincos`` it shares with ``s_sin.c``; IBM Accurate Mathematical
Library, rewritten by Wilco Dijkstra for glibc 2.28): for ``|x| < 0.855469`` the sine and
cosine of the nearest multiple of 1/128 from a table plus Taylor corrections (a degree-11
Taylor sine below 0.126); up to 2.426265, the same around pi/2 - |x|; up to 105414350, a
three-part Cody-Waite reduction by pi/2 to 136 bits. The library's FMA build is that C
compiled with ``-mfma -mavx2``, where GCC fuses each product whose every use is an add or a
subtract into a fused multiply-add: the functions below make the same fusions explicit
(:func:`fma`, LLVM's correctly rounded ``llvm.fma``); every other operation rounds on its
own, as numba compiles without contraction.

The table (110 rows of ``sin(k/128)`` and ``cos(k/128)``, each as a double and its rounding
remainder) is the library's own, read from the loaded ``libm`` file
(:func:`library_table`): 18 of its 220 remainders differ from correctly rounded ones, by up
to 39 units in their last place (the table holds each value to about 2^-106), and the
bits of the results depend on them. Whether the reproduction holds on this machine is
measured at import, not assumed
(:func:`reproduces_library`); the table and that switch sit in memory the compiled kernels
read at run time (:func:`shared_table`), and where the switch is off (another C library, an
older glibc, no FMA) the lane kernels call the library.

Past 105414350 the library reduces with a many-word expansion of 2/pi (``__branred``); there,
and for inf and NaN, the lanes take the library's values (a second, scalar pass over the
angles, only when one needs it).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any

import llvmlite.binding
import numba
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic
from numba.np.arrayobj import make_array
from numpy.typing import NDArray

from uwsnake._compiled import borrowed_array, njit


def _double(bits: int) -> float:
    return float(struct.unpack("<d", bits.to_bytes(8, "little"))[0])


# usncs.h: the Taylor sine's coefficients (1/3!, ..., 1/11!, adjusted), the table's grid
# shift 1.5 * 2^45 (big + |x| rounds |x| to 1/128), pi/2 in two parts (hp0 + hp1), in three
# for the reduction (mp1 + mp2 + pp3 + pp4), 2/pi and 1.5 * 2^52 (rounds to an integer)
_S1 = _double(0xBFC5555555555555)
_S2 = _double(0x3F81111111110ECE)
_S3 = _double(0xBF2A01A019DB08B8)
_S4 = _double(0x3EC71DE27B9A7ED9)
_S5 = _double(0xBE5ADDFFC2FCDF59)
_BIG = _double(0x42C8000000000000)
_HP0 = _double(0x3FF921FB54442D18)
_HP1 = _double(0x3C91A62633145C07)
_MP1 = _double(0x3FF921FB58000000)
_MP2 = _double(0xBE4DDE973C000000)
_PP3 = _double(0xBC8CB3B398000000)
_PP4 = _double(0xBACD747F23E32ED7)
_HPINV = _double(0x3FE45F306DC9C883)
_TOINT = _double(0x4338000000000000)
# s_sin.c: sin and cos of the remainder from the grid point (|x| <= 1/256)
_SN3 = -1.66666666666664880952546298448555e-01
_SN5 = 8.33333214285722277379541354343671e-03
_CS2 = 4.99999999999999999999950396842453e-01
_CS4 = -4.16666666666664434524222570944589e-02
_CS6 = 1.38888874007937613028114285595617e-03
# s_sincos.c's ranges, by the high word of |x| (each bound as the double it compares with)
_TINY = _double(0x3E40000000000000)  # 2^-27: sin x = x, cos x = 1
_NEAR_ZERO = _double(0x3FEB600000000000)  # 0.855469: the table around x
_NEAR_HALF_PI = _double(0x400368FD00000000)  # 2.426265: the table around pi/2 - |x|
_REDUCIBLE = _double(0x419921FB00000000)  # 105414350: the Cody-Waite reduction
_TAYLOR = 0.126  # do_sin: the Taylor sine below it
#: Rows of the table (``sin``, its remainder, ``cos``, its remainder at k/128, k < 110).
TABLE_ROWS = 110


def _typed_fma(typingctx: Any, a: Any, b: Any, c: Any) -> tuple[Any, Any]:  # noqa: ARG001
    """``a * b + c`` rounded once (LLVM's ``llvm.fma.f64``; IEEE 754 fusedMultiplyAdd)."""
    signature = types.float64(types.float64, types.float64, types.float64)

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:  # noqa: ARG001
        double = ir.DoubleType()
        kind = ir.FunctionType(double, [double, double, double])
        function = builder.module.declare_intrinsic("llvm.fma", [double], kind)
        return builder.call(function, args)

    return signature, codegen


# numba's intrinsic decorator is untyped: the callers see the compiled call's signature
fma: Callable[[float, float, float], float] = intrinsic(_typed_fma)


@njit(cache=True, inline="always")
def _taylor_sin(x: float, dx: float) -> float:
    """sin(x + dx) for ``|x| < 0.126`` (s_sin.c, TAYLOR_SIN; GCC's fusions)."""
    xx = x * x
    p = fma(xx, fma(xx, fma(xx, fma(xx, _S5, _S4), _S3), _S2), _S1)
    return x + fma(xx, fma(x, p, -(0.5 * dx)), dx)


@njit(cache=True, inline="always")
def _table_row(x: float) -> int:
    """Index of the row of the multiple of 1/128 nearest ``|x|`` (``|x| < 0.8594``)."""
    return 4 * int(((_BIG + abs(x)) - _BIG) * 128.0)


@njit(cache=True, inline="always")
def _table_sin(x: float, dx: float, sn: float, ssn: float, cs: float, ccs: float) -> float:
    """sin(x + dx) for ``0.126 <= |x| < 0.8594`` from its table row (s_sin.c, do_sin)."""
    dx = -dx if x <= 0.0 else dx
    r = abs(x) - ((_BIG + abs(x)) - _BIG)
    rr = r * r
    s = fma(rr * r, fma(rr, _SN5, _SN3), dx) + r
    c = fma(dx, r, rr * fma(rr, fma(rr, _CS6, _CS4), _CS2))
    return math.copysign(fma(s, cs, fma(-c, sn, fma(s, ccs, ssn))) + sn, x)


@njit(cache=True, inline="always")
def _table_cos(x: float, dx: float, sn: float, ssn: float, cs: float, ccs: float) -> float:
    """cos(x + dx) for ``|x| < 0.8594`` from its table row (s_sin.c, do_cos)."""
    dx = -dx if x < 0.0 else dx
    r = (abs(x) - ((_BIG + abs(x)) - _BIG)) + dx
    rr = r * r
    s = fma(rr * r, fma(rr, _SN5, _SN3), r)
    c = rr * fma(rr, fma(rr, _CS6, _CS4), _CS2)
    return cs + fma(-s, sn, fma(-c, cs, fma(-s, ssn, ccs)))


@njit(cache=True, inline="always")
def _quadrant(x: float) -> tuple[float, int]:
    """``(xn, n)``: the multiple of pi/2 nearest ``x`` and its residue mod 4 (reduce_sincos)."""
    xn = fma(x, _HPINV, _TOINT) - _TOINT
    return xn, (int(xn) & 3 if abs(x) < _REDUCIBLE else 0)  # s_sin.c: the low bits of t


@njit(cache=True, inline="always")
def _reduced(x: float) -> tuple[float, float]:
    """The argument ``a + da`` that s_sincos.c passes to do_sin and do_cos for ``x``.

    ``x`` itself below 0.855469; pi/2 - |x| below 2.426265; else ``x - n pi/2`` (three-part
    Cody-Waite reduction, s_sin.c's reduce_sincos, GCC's fusions), negated for n = 1, 2;
    zero past 105414350 and for inf and NaN (which the library's values replace), so that
    the table row stays in range.
    """
    ax = abs(x)
    y = _HP0 - ax
    a_half = y + _HP1
    da_half = (y - a_half) + _HP1
    xn, n = _quadrant(x)
    y = fma(-xn, _MP2, fma(-xn, _MP1, x))
    t2 = fma(-xn, _PP3, y)
    db = fma(-xn, _PP3, y - t2)
    b = fma(-xn, _PP4, t2)
    db = db + fma(-xn, _PP4, t2 - b)
    flip = n == 1 or n == 2
    reducible = ax < _REDUCIBLE
    b = (-b if flip else b) if reducible else 0.0
    db = (-db if flip else db) if reducible else 0.0
    if ax < _NEAR_ZERO:
        return x, 0.0
    return (a_half, da_half) if ax < _NEAR_HALF_PI else (b, db)


@njit(cache=True, inline="always")
def _assembled(
    x: float, a: float, da: float, sn: float, ssn: float, cs: float, ccs: float
) -> tuple[float, float]:
    """``(sin x, cos x)`` from do_sin and do_cos of ``a + da`` and its table row (s_sincos.c)."""
    taylor = _taylor_sin(a, da)
    tabled = _table_sin(a, da, sn, ssn, cs, ccs)
    sine = taylor if abs(a) < _TAYLOR else tabled
    cosine = _table_cos(a, da, sn, ssn, cs, ccs)
    ax = abs(x)
    n = _quadrant(x)[1]
    if ax < _NEAR_ZERO:
        s, c = sine, cosine
    elif ax < _NEAR_HALF_PI:
        s, c = math.copysign(cosine, x), sine
    else:
        odd = n & 1 == 1
        s = cosine if odd else sine
        c = sine if odd else cosine
        s = -s if n == 3 else s
        c = -c if n == 2 else c
    tiny = ax < _TINY
    return (x if tiny else s), (1.0 if tiny else c)


#: Rows of :func:`library_sin_cos_into`'s scratch (a, da, the table row and its 4 values).
SCRATCH_ROWS = 7
_A, _DA, _ROW, _SN, _SSN, _CS, _CCS = range(SCRATCH_ROWS)
_WIDTH = 8  # angles a register holds (AVX-512 doubles)


def _typed_table_loads(typingctx: Any, table: Any, scratch: Any, m: Any) -> tuple[Any, Any]:  # noqa: ARG001
    """The table rows of the first ``m - m % 8`` angles into the scratch, 8 at a time.

    For each 8 angles: one vector load of their row indices, 32 scalar loads from the table
    gathered into 4 registers, 4 vector stores. In memory (scalar stores read back as
    vectors) the same loads stall on store-to-load forwarding: 1.7 ns an angle, the most
    of the function's cost; LLVM will not vectorise them itself (gathers are slow here).
    """
    signature = types.void(table, scratch, types.intp)

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:  # noqa: ARG001
        source = make_array(sig.args[0])(context, builder, args[0]).data
        rows = make_array(sig.args[1])(context, builder, args[1]).data
        count = args[2]
        index, lane = ir.IntType(64), ir.IntType(32)
        vector = ir.VectorType(ir.DoubleType(), _WIDTH)
        chunks = builder.sdiv(count, ir.Constant(index, _WIDTH))
        with cgutils.for_range(builder, chunks) as loop:
            first = builder.mul(loop.index, ir.Constant(index, _WIDTH))

            def at(row: int) -> Any:  # the first of this chunk's 8 entries of scratch row
                offset = builder.add(builder.mul(ir.Constant(index, row), count), first)
                return builder.bitcast(builder.gep(rows, [offset]), vector.as_pointer())

            table_rows = builder.fptosi(
                builder.load(at(_ROW), align=8), ir.VectorType(index, _WIDTH)
            )
            for column in range(4):
                values = ir.Constant(vector, ir.Undefined)
                for j in range(_WIDTH):
                    row = builder.extract_element(table_rows, ir.Constant(lane, j))
                    entry = builder.gep(source, [builder.add(row, ir.Constant(index, column))])
                    values = builder.insert_element(
                        values, builder.load(entry), ir.Constant(lane, j)
                    )
                builder.store(values, at(_SN + column), align=8)
        return context.get_dummy_value()

    return signature, codegen


_table_loads: Callable[[NDArray[np.float64], NDArray[np.float64], int], None] = intrinsic(
    _typed_table_loads
)


@njit(cache=True, inline="always")
def library_sin_cos_into(
    angles: NDArray[np.float64],
    sines: NDArray[np.float64],
    cosines: NDArray[np.float64],
    scratch: NDArray[np.float64],
    table: NDArray[np.float64],
) -> None:
    """``sines[k], cosines[k] = sin(angles[k]), cos(angles[k])`` as glibc's, vectorised.

    Three loops: the arguments and table rows (vector), the table loads (8 angles' loads
    gathered into registers, :func:`_typed_table_loads`), the sines and cosines (vector);
    then, only if an angle is past 105414350 or not finite, the library's values for those
    (a fourth, scalar loop).

    Parameters
    ----------
    angles : ndarray, shape (m,)
        The angles [rad].
    sines, cosines : ndarray, shape (m,)
        Receive their sines and cosines (may not overlap ``angles``).
    scratch : ndarray, shape (SCRATCH_ROWS * m,)
        Overwritten.
    table : ndarray, shape (440,)
        :func:`library_table`'s rows, flat.
    """
    m = angles.shape[0]
    far = False
    for k in range(m):
        a, da = _reduced(angles[k])
        scratch[_A * m + k] = a
        scratch[_DA * m + k] = da
        scratch[_ROW * m + k] = _table_row(a)
        far |= not abs(angles[k]) < _REDUCIBLE
    _table_loads(table, scratch, m)
    for k in range(m - m % _WIDTH, m):
        row = int(scratch[_ROW * m + k])
        scratch[_SN * m + k] = table[row]
        scratch[_SSN * m + k] = table[row + 1]
        scratch[_CS * m + k] = table[row + 2]
        scratch[_CCS * m + k] = table[row + 3]
    for k in range(m):
        sines[k], cosines[k] = _assembled(
            angles[k],
            scratch[_A * m + k],
            scratch[_DA * m + k],
            scratch[_SN * m + k],
            scratch[_SSN * m + k],
            scratch[_CS * m + k],
            scratch[_CCS * m + k],
        )
    if far:
        for k in range(m):
            if not abs(angles[k]) < _REDUCIBLE:  # and inf, NaN
                cosines[k] = np.cos(angles[k])
                sines[k] = np.sin(angles[k])


def _loaded_libm() -> Path | None:
    """The file of the C math library this process has loaded (Linux), or None."""
    try:
        maps = Path("/proc/self/maps").read_text()
    except OSError:
        return None
    for line in maps.splitlines():
        path = line.split(maxsplit=5)[-1]
        if "/libm.so" in path or "/libm-" in path:
            return Path(path)
    return None


@cache
def library_table() -> NDArray[np.float64]:
    """The sine and cosine table of glibc (``__sincostab``), read from the loaded ``libm``.

    Returns
    -------
    ndarray, shape (440,)
        ``sin(k/128)``, its remainder, ``cos(k/128)``, its remainder for k = 0 ... 109; all
        zeros where no such table is found (another C library or system): then
        :func:`reproduces_library` is False.
    """
    empty = np.zeros(4 * TABLE_ROWS)
    path = _loaded_libm()
    if path is None:
        return empty
    try:
        data = path.read_bytes()
    except OSError:
        return empty
    grid = np.arange(TABLE_ROWS) / 128.0
    expected = np.stack([np.sin(grid), np.cos(grid)], axis=1)
    # the row of 1/128 starts the search: sin(1/128) is the double 0x3F7FFFEAAAAEEEEF
    key = struct.pack("<d", _double(0x3F7FFFEAAAAEEEEF))
    start = data.find(key)
    while start >= 0:
        begin = start - 32
        if begin >= 0 and begin + 32 * TABLE_ROWS <= len(data):
            rows = np.frombuffer(data, "<f8", 4 * TABLE_ROWS, begin).reshape(TABLE_ROWS, 4)
            values = rows[:, [0, 2]]
            remainders = rows[:, [1, 3]]
            if np.all(np.abs(values - expected) <= 2.3e-16 * np.abs(expected)) and np.all(
                np.abs(remainders) <= np.spacing(np.abs(values)) / 2
            ):
                return rows.ravel().astype(np.float64)
        start = data.find(key, start + 1)
    return empty


def _probe_angles() -> NDArray[np.float64]:
    """The angles :func:`reproduces_library` compares on: every range and its bounds.

    8192 random angles (fixed seed) spread over s_sincos.c's ranges and beyond, the doubles
    next to each range bound, the table's grid points and the doubles nearest the multiples
    of pi/2 up to 10^6 (where the reduction cancels most).
    """
    rng = np.random.default_rng(20181)
    spans = [0.126, 0.86, 2.43, 10.0, 1e3, 1e6, _REDUCIBLE]
    random = np.concatenate([rng.uniform(-span, span, 1024) for span in spans + [1e3]])
    bounds = np.array([_TINY, _TAYLOR, _NEAR_ZERO, _NEAR_HALF_PI, _REDUCIBLE])
    near = np.concatenate([np.nextafter(bounds, 0.0), bounds, np.nextafter(bounds, np.inf)])
    grid = np.arange(1, TABLE_ROWS) / 128.0
    multiples = np.round(np.geomspace(1.0, 1e6 / (np.pi / 2), 64)) * (np.pi / 2)
    probes = np.concatenate([random, near, grid, multiples])
    return np.concatenate([probes, -probes])


@njit(cache=True)
def _disagreements(angles: NDArray[np.float64], table: NDArray[np.float64]) -> int:
    """How many of ``angles`` have a sine or cosine whose bits differ from the library's."""
    m = angles.shape[0]
    sines, cosines = np.empty(m), np.empty(m)
    library_sin_cos_into(angles, sines, cosines, np.empty(SCRATCH_ROWS * m), table)
    count = 0
    for k in range(m):
        c = np.cos(angles[k])  # as the single-run kernel calls them (one sincos)
        s = np.sin(angles[k])
        same = (s == sines[k] and c == cosines[k]) or (s != s and sines[k] != sines[k])
        same = same and math.copysign(1.0, s) == math.copysign(1.0, sines[k])
        count += 0 if same else 1
    return count


# The table and a flag (1.0: the reproduction holds) in memory the compiled kernels read at
# run time through a named symbol, so that a kernel loaded from numba's cache reads this
# process's values, never those of the process that compiled it.
_SHARED_SIZE = 4 * TABLE_ROWS + 1
_SYMBOL = "uwsnake_glibc_sincos_table"
_SHARED = np.zeros(_SHARED_SIZE)


def _typed_shared(typingctx: Any) -> tuple[Any, Any]:  # noqa: ARG001
    """The shared table as a (441,) float64 array over the symbol's memory."""
    array_type = types.Array(types.float64, 1, "C")

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:  # noqa: ARG001
        double = ir.DoubleType()
        variable = builder.module.globals.get(_SYMBOL)
        if variable is None:
            variable = ir.GlobalVariable(
                builder.module, ir.ArrayType(double, _SHARED_SIZE), _SYMBOL
            )
            variable.linkage = "external"
        zero = ir.Constant(ir.IntType(32), 0)
        data = builder.gep(variable, [zero, zero])
        length = context.get_constant(types.intp, _SHARED_SIZE)
        itemsize = context.get_constant(types.intp, 8)
        return borrowed_array(context, builder, array_type, data, [length], [itemsize])

    return array_type(), codegen


_shared: Callable[[], NDArray[np.float64]] = intrinsic(_typed_shared)


@njit(cache=True, inline="always")
def shared_table() -> NDArray[np.float64]:
    """The table :func:`library_sin_cos_into` takes, in this process; last, the switch.

    Returns
    -------
    ndarray, shape (441,)
        :func:`library_table` and, last, 1.0 where :func:`reproduces_library` (else 0.0).
    """
    return _shared()


@cache
def reproduces_library() -> bool:
    """Whether :func:`library_sin_cos_into` gives the loaded library's bits on this machine.

    Measured once per process on :func:`_probe_angles` (about 17 000 angles): True on x86-64
    glibc 2.28 or later with FMA; False where the table is missing or any bit differs, and
    under ``NUMBA_DISABLE_JIT`` (nothing is compiled).

    Returns
    -------
    bool
        True if every probe's sine and cosine are the library's, bit for bit.
    """
    table = library_table()
    if numba.config.DISABLE_JIT or not table.any():
        return False
    return _disagreements(_probe_angles(), table) == 0


def _install() -> None:
    _SHARED[:-1] = library_table()
    _SHARED[-1] = 1.0 if reproduces_library() else 0.0
    llvmlite.binding.add_symbol(_SYMBOL, _SHARED.ctypes.data)


_install()
