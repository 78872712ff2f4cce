"""The full model's right-hand side for B independent runs at once, one run per vector lane.

The arithmetic of :mod:`uwsnake.models._full_kernel`, operation for operation, with every
array in structure-of-arrays form: a state is ``x[component, run]`` (2n + 4, B), a torque
``u[joint, run]``, the coefficients ``coef[COEF_*, run]``; scratch rows are
``work[link, row, run]``. The innermost loop of every step runs over the B runs, with no
branch on a run and contiguous loads and stores, so LLVM adds the runs in the processor's
vector lanes; the loops over links and joints, and the carries along them (the chain's
relative velocities, the block Thomas algorithm's ``E_j`` and ``z_j``), are the single-run
kernel's, held per run in ``carry[row, run]``. No fastmath flag (as in the single-run kernel):
without reassociation or contraction each lane rounds exactly as the single-run kernel does,
so a run's result does not depend on its batch, its lane or B (tests/models/test_lanes.py checks it
bit for bit). The sines and cosines are the C library's, which the single-run kernel calls:
computed in the lanes by :mod:`uwsnake.models._glibc_sincos` where it reproduces them bit for
bit (glibc's FMA build, checked at import), else one scalar call per link and run.

The equations, their sources and the order of elimination are in the single-run kernel's
module docstring (Newton-Euler per link, Kelasidi et al. 2014; block Thomas algorithm,
Golub & Van Loan Sec. 4.5.1).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numba import types
from numba.extending import intrinsic
from numba.np.arrayobj import make_array
from numpy.typing import NDArray

from uwsnake._compiled import borrowed_array, njit
from uwsnake.models._full_kernel import (
    _COS,
    _E00,
    _E01,
    _E10,
    _E11,
    _FX,
    _FY,
    _HX,
    _HY,
    _SIN,
    _TAU,
    _WORK_ROWS,
    COEF_CN,
    COEF_CN2,
    COEF_CT,
    COEF_CT2,
    COEF_CURRENT_ADDED_MASS,
    COEF_INERTIA,
    COEF_LAMBDA2,
    COEF_LAMBDA3,
    COEF_MASS,
    COEF_MUN,
    COEF_MUT,
    COEF_VX,
    COEF_VY,
)
from uwsnake.models._glibc_sincos import SCRATCH_ROWS, library_sin_cos_into, shared_table
from uwsnake.models._sincos import sin_cos_into

_FAST: dict[str, Any] = {"error_model": "numpy"}
#: A block's array: (rows, LANES) on the stack, or a flat view of one.
LaneRows = NDArray[np.float64]

# rows of ``carry``: per run, the constants of the rhs and the values carried along the chain
_BT, _BN, _INVJ, _GAMMA = range(4)
(
    _RELX,
    _RELY,
    _SUMX,
    _SUMY,
    _BASEX,
    _BASEY,
    _C00,
    _C01,
    _C10,
    _C11,
    _ZX,
    _ZY,
    _QXX,
    _QXY,
    _QYY,
    _PXX,
    _PXY,
    _PYY,
    _FRX,
    _FRY,
) = range(4, 24)
_SCRATCH = 24  # rows _SCRATCH ...: library_sin_cos_into's scratch
_CARRY_ROWS = _SCRATCH + SCRATCH_ROWS


#: Runs per block: two AVX-512 registers of doubles, so that the two halves' chains (the
#: block Thomas algorithm's recursion along the links) hide each other's latency.
LANES = 16
#: Most links a lane kernel takes: a block's arrays live on the stack (about 4 kB per link;
#: 0.3 MB for a Dormand-Prince block at 64 links, well inside a thread's stack).
MAX_LANE_LINKS = 64


def _typed_lane_rows(typingctx: Any, rows: Any) -> tuple[Any, Any]:
    """A (rows, LANES) float64 array on the caller's stack (uninitialised, freed on return).

    The lane kernels keep a block's arrays here, not on the heap: LLVM knows that stack
    arrays alias nothing else and that their row stride is the constant ``LANES``, which it
    needs to pack a block's runs into vector registers. Call it outside loops.
    """
    array_type = types.Array(types.float64, 2, "C")

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        (count,) = args
        lanes = context.get_constant(types.intp, LANES)
        itemsize = context.get_constant(types.intp, 8)
        data = builder.alloca(
            context.get_value_type(types.float64), size=builder.mul(count, lanes)
        )
        strides = [builder.mul(lanes, itemsize), itemsize]
        return borrowed_array(context, builder, array_type, data, [count, lanes], strides)

    return array_type(types.intp), codegen


def _typed_lane_flat(typingctx: Any, rows: Any, first: Any, count: Any) -> tuple[Any, Any]:
    """Rows ``first .. first + count - 1`` of an array of :func:`lane_rows`, as one flat view.

    The ``(count * LANES,)`` view of the same stack memory: an elementwise loop over it is
    one contiguous loop indexed from 0 (no offset that numba's negative-index wraparound
    would turn into gathers), which LLVM vectorises as it stands; over (row, lane) it may
    vectorise the rows instead, with gathers.
    """
    flat_type = types.Array(types.float64, 1, "C")

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        source = make_array(signature.args[0])(context, builder, args[0])
        lanes = context.get_constant(types.intp, LANES)
        itemsize = context.get_constant(types.intp, 8)
        data = builder.gep(source.data, [builder.mul(args[1], lanes)])
        length = builder.mul(args[2], lanes)
        return borrowed_array(context, builder, flat_type, data, [length], [itemsize])

    return flat_type(rows, types.intp, types.intp), codegen


# numba's intrinsic decorator is untyped: the callers see the compiled call's signature
lane_rows: Callable[[int], LaneRows] = intrinsic(_typed_lane_rows)
lane_flat: Callable[[LaneRows, int, int], LaneRows] = intrinsic(_typed_lane_flat)


@njit(cache=True, inline="always")
def _lane_workspace(n: int) -> tuple[LaneRows, LaneRows]:
    """Scratch arrays ``(work, carry)`` of :func:`lane_derivative` for ``n`` links (stack)."""
    return lane_rows(n * _WORK_ROWS), lane_rows(_CARRY_ROWS)


@njit(cache=True, inline="always", **_FAST)
def lane_derivative(
    x: LaneRows,
    u: LaneRows,
    w: LaneRows,
    coef: LaneRows,
    half: float,
    awake: LaneRows,
    out: LaneRows,
    first: int,
    work: LaneRows,
    carry: LaneRows,
    sincos: int,
) -> None:
    """``out[first : first + 2n + 4] = dx/dt + w`` of a block of :data:`LANES` runs.

    ``x``, ``w`` have 2n + 4 rows, ``u`` n - 1 (one run a column); all are arrays of
    :func:`lane_rows` (``out`` holds the integrator's stages one after another: a row offset,
    not a view, keeps its row stride the constant ``LANES`` that vectorising needs).

    ``coef`` (N_COEF, LANES) holds each run's coefficients, ``half`` the links' half-length,
    ``awake`` (1, LANES) is 0.0 for a lane whose result is not kept (an idle run, padding:
    it skips the C library's sines and cosines where they are calls), ``work`` and
    ``carry`` the scratch of :func:`_lane_workspace`, ``sincos`` the sine and cosine (0: the C
    library's, 1: :func:`~uwsnake.models._sincos.sin_cos_into`; :func:`_lane_loads`).
    """
    n = work.shape[0] // _WORK_ROWS
    for b in range(LANES):
        m = coef[COEF_MASS, b]
        # M_i^-1 = t t^T / (m + mu_t) + n n^T / (m + mu_n)
        carry[_BT, b] = 1.0 / (m + coef[COEF_MUT, b])
        carry[_BN, b] = 1.0 / (m + coef[COEF_MUN, b])
        inv_j = 1.0 / coef[COEF_INERTIA, b]
        carry[_INVJ, b] = inv_j
        carry[_GAMMA, b] = half * half * inv_j
    _lane_loads(x, u, coef, half, awake, work, carry, sincos)
    _lane_joint_forces(x, half, work, carry)
    size = n + 2
    _lane_accelerations(half, work, carry, out, first + size)
    for i in range(size):
        for b in range(LANES):
            out[first + i, b] = x[size + i, b] + w[i, b]
            out[first + size + i, b] += w[size + i, b]


@njit(cache=True, inline="always", **_FAST)
def _lane_loads(
    x: LaneRows,
    u: LaneRows,
    coef: LaneRows,
    half: float,
    awake: LaneRows,
    work: LaneRows,
    carry: LaneRows,
    sincos: int,
) -> None:
    """cos, sin, the fluid force ``f_i`` and the torque ``tau_i`` of every link and run.

    ``sincos`` 0: the C library's sine and cosine (the single-run kernel's), vectorised by
    :func:`~uwsnake.models._glibc_sincos.library_sin_cos_into` where
    :func:`~uwsnake.models._glibc_sincos.shared_table`'s switch is on, else scalar calls
    skipped in idle lanes; 1: the vectorised polynomial of :mod:`uwsnake.models._sincos`
    (within 1 ulp of the library's). Vectorised, every lane is computed (an idle lane's
    values are dropped, and skipping them would cost a select).
    """
    n = work.shape[0] // _WORK_ROWS
    table = shared_table()
    if sincos == 0 and table[-1] == 0.0:  # the library's, called: no reproduction here
        for i in range(n):
            for b in range(LANES):
                if awake[0, b] != 0.0:
                    work[i * _WORK_ROWS + _COS, b] = np.cos(x[i, b])
                    work[i * _WORK_ROWS + _SIN, b] = np.sin(x[i, b])
                else:  # a lane whose result is dropped: any finite angle
                    work[i * _WORK_ROWS + _COS, b] = 1.0
                    work[i * _WORK_ROWS + _SIN, b] = 0.0
    elif sincos == 0:  # the library's, reproduced in the lanes
        for i in range(n):
            library_sin_cos_into(
                lane_flat(x, i, 1),
                lane_flat(work, i * _WORK_ROWS + _SIN, 1),
                lane_flat(work, i * _WORK_ROWS + _COS, 1),
                lane_flat(carry, _SCRATCH, SCRATCH_ROWS),
                table,
            )
    else:
        for i in range(n):
            sin_cos_into(
                lane_flat(x, i, 1),
                lane_flat(work, i * _WORK_ROWS + _SIN, 1),
                lane_flat(work, i * _WORK_ROWS + _COS, 1),
            )
    carry[_RELX : _SUMY + 1] = 0.0
    _lane_relative_velocity(x, half, work, carry, 0, False)  # link 0: no joint behind it
    for i in range(1, n):
        _lane_relative_velocity(x, half, work, carry, i, True)
    for b in range(LANES):
        # p is the mean of the link CMs (App. A): link 0 moves with dp - mean(relative velocity)
        carry[_BASEX, b] = x[2 * n + 2, b] - carry[_SUMX, b] / n - coef[COEF_VX, b]
        carry[_BASEY, b] = x[2 * n + 3, b] - carry[_SUMY, b] / n - coef[COEF_VY, b]
    for i in range(n):
        for b in range(LANES):
            c = work[i * _WORK_ROWS + _COS, b]
            s = work[i * _WORK_ROWS + _SIN, b]
            w = x[n + 2 + i, b]
            vcx = coef[COEF_VX, b]
            vcy = coef[COEF_VY, b]
            c_t = coef[COEF_CT, b]
            c_n = coef[COEF_CN, b]
            c_t2 = coef[COEF_CT2, b]
            c_n2 = coef[COEF_CN2, b]
            current_t = coef[COEF_CURRENT_ADDED_MASS, b] * coef[COEF_MUT, b]
            current_n = coef[COEF_CURRENT_ADDED_MASS, b] * coef[COEF_MUN, b]
            # relative velocity in the link frame (Kelasidi et al. 2014; docs/model.md)
            vrx = work[i * _WORK_ROWS + _FX, b] + carry[_BASEX, b]
            vry = work[i * _WORK_ROWS + _FY, b] + carry[_BASEY, b]
            v_t = c * vrx + s * vry
            v_n = c * vry - s * vrx
            f_t = current_t * w * (c * vcy - s * vcx) - (c_t * v_t + c_t2 * abs(v_t) * v_t)
            f_n = -current_n * w * (c * vcx + s * vcy) - (c_n * v_n + c_n2 * abs(v_n) * v_n)
            work[i * _WORK_ROWS + _FX, b] = f_t * c - f_n * s
            work[i * _WORK_ROWS + _FY, b] = f_t * s + f_n * c
            # fluid torque -lambda2 w - lambda3 |w| w (Sec. 2.1) and D^T u
            torque = -(coef[COEF_LAMBDA2, b] * w + coef[COEF_LAMBDA3, b] * abs(w) * w)
            if i < n - 1:
                torque += u[i, b]
            if i > 0:
                torque -= u[i - 1, b]
            work[i * _WORK_ROWS + _TAU, b] = torque


@njit(cache=True, inline="always", **_FAST)
def _lane_relative_velocity(
    x: LaneRows, half: float, work: LaneRows, carry: LaneRows, i: int, joined: bool
) -> None:
    """Link ``i``'s CM velocity relative to link 0 (joint constraint), carried along the chain.

    ``joined`` is False for link 0 only: a constant at each call site, so that the lanes'
    loop has no branch (LLVM packs only straight-line code).
    """
    n = work.shape[0] // _WORK_ROWS
    for b in range(LANES):
        c = work[i * _WORK_ROWS + _COS, b]
        s = work[i * _WORK_ROWS + _SIN, b]
        lw = half * x[n + 2 + i, b]
        rel_x = carry[_RELX, b]
        rel_y = carry[_RELY, b]
        if joined:
            rel_x -= lw * s
            rel_y += lw * c
        work[i * _WORK_ROWS + _FX, b] = rel_x
        work[i * _WORK_ROWS + _FY, b] = rel_y
        carry[_SUMX, b] += rel_x
        carry[_SUMY, b] += rel_y
        carry[_RELX, b] = rel_x - lw * s
        carry[_RELY, b] = rel_y + lw * c


@njit(cache=True, inline="always", **_FAST)
def _lane_joint_forces(x: LaneRows, half: float, work: LaneRows, carry: LaneRows) -> None:
    """The joint forces ``h`` of every run (block Thomas algorithm, as the single-run kernel)."""
    n = work.shape[0] // _WORK_ROWS
    carry[_C00 : _FRY + 1] = 0.0
    for i in range(n):
        for b in range(LANES):
            b_t = carry[_BT, b]
            b_n = carry[_BN, b]
            gamma = carry[_GAMMA, b]
            c = work[i * _WORK_ROWS + _COS, b]
            s = work[i * _WORK_ROWS + _SIN, b]
            b_xx = b_t * c * c + b_n * s * s
            b_xy = (b_t - b_n) * s * c
            b_yy = b_t * s * s + b_n * c * c
            a_x = (
                b_xx * work[i * _WORK_ROWS + _FX, b] + b_xy * work[i * _WORK_ROWS + _FY, b]
            )  # M_i^-1 f_i
            a_y = b_xy * work[i * _WORK_ROWS + _FX, b] + b_yy * work[i * _WORK_ROWS + _FY, b]
            spin = half * x[n + 2 + i, b] ** 2  # l dtheta_i^2 (centripetal)
            turn = half * carry[_INVJ, b] * work[i * _WORK_ROWS + _TAU, b]  # l tau_i / J
            g_ss = gamma * s * s
            g_cc = gamma * c * c
            g_sc = gamma * s * c
            qi_xx = b_xx - g_ss  # Q_i
            qi_xy = b_xy + g_sc
            qi_yy = b_yy - g_cc
            if i > 0:  # joint j = i - 1, between the previous link and link i
                j = i - 1
                q_xx = carry[_QXX, b]
                q_xy = carry[_QXY, b]
                q_yy = carry[_QYY, b]
                e00 = carry[_C00, b]
                e01 = carry[_C01, b]
                e10 = carry[_C10, b]
                e11 = carry[_C11, b]
                z_x = carry[_ZX, b]
                z_y = carry[_ZY, b]
                d_xx = carry[_PXX, b] + b_xx + g_ss - (q_xx * e00 + q_xy * e10)
                d_xy = carry[_PXY, b] + b_xy - g_sc - (q_xx * e01 + q_xy * e11)
                d_yy = carry[_PYY, b] + b_yy + g_cc - (q_xy * e01 + q_yy * e11)
                y_x = a_x + spin * c + turn * s - carry[_FRX, b] + q_xx * z_x + q_xy * z_y
                y_y = a_y + spin * s - turn * c - carry[_FRY, b] + q_xy * z_x + q_yy * z_y
                r = 1.0 / (d_xx * d_yy - d_xy * d_xy)
                i_xx = r * d_yy
                i_xy = -r * d_xy
                i_yy = r * d_xx
                z_x = i_xx * y_x + i_xy * y_y
                z_y = i_xy * y_x + i_yy * y_y
                e00 = i_xx * qi_xx + i_xy * qi_xy  # E_j = D_j^-1 Q_i
                e01 = i_xx * qi_xy + i_xy * qi_yy
                e10 = i_xy * qi_xx + i_yy * qi_xy
                e11 = i_xy * qi_xy + i_yy * qi_yy
                carry[_C00, b] = e00
                carry[_C01, b] = e01
                carry[_C10, b] = e10
                carry[_C11, b] = e11
                carry[_ZX, b] = z_x
                carry[_ZY, b] = z_y
                work[j * _WORK_ROWS + _E00, b] = e00
                work[j * _WORK_ROWS + _E01, b] = e01
                work[j * _WORK_ROWS + _E10, b] = e10
                work[j * _WORK_ROWS + _E11, b] = e11
                work[j * _WORK_ROWS + _HX, b] = z_x
                work[j * _WORK_ROWS + _HY, b] = z_y
            carry[_QXX, b] = qi_xx
            carry[_QXY, b] = qi_xy
            carry[_QYY, b] = qi_yy
            carry[_PXX, b] = b_xx + g_ss  # P_i
            carry[_PXY, b] = b_xy - g_sc
            carry[_PYY, b] = b_yy + g_cc
            carry[_FRX, b] = a_x - spin * c - turn * s  # q_i
            carry[_FRY, b] = a_y - spin * s + turn * c
    # back substitution, j = n - 3 .. 0, on flat views of joint j's rows and joint j + 1's
    # (indexed as work[j * _WORK_ROWS + row] from a descending range, it stayed scalar)
    for back in range(n - 2):
        here = lane_flat(work, (n - 3 - back) * _WORK_ROWS, _WORK_ROWS)
        ahead = lane_flat(work, (n - 2 - back) * _WORK_ROWS, _WORK_ROWS)
        for b in range(LANES):
            h_x = ahead[_HX * LANES + b]
            h_y = ahead[_HY * LANES + b]
            here[_HX * LANES + b] += here[_E00 * LANES + b] * h_x + here[_E01 * LANES + b] * h_y
            here[_HY * LANES + b] += here[_E10 * LANES + b] * h_x + here[_E11 * LANES + b] * h_y


@njit(cache=True, inline="always", **_FAST)
def _lane_accelerations(
    half: float, work: LaneRows, carry: LaneRows, out: LaneRows, start: int
) -> None:
    """``ddtheta_i`` and ``ddp = mean(a_i)`` of every run into ``out[start:]``."""
    n = work.shape[0] // _WORK_ROWS
    carry[_SUMX : _SUMY + 1] = 0.0
    carry[_FRX : _FRY + 1] = 0.0
    # h_{n-1} = 0 (the head's front end is free), in the unused joint rows of the last link,
    # so that no lane branches on the link
    work[(n - 1) * _WORK_ROWS + _HX] = 0.0
    work[(n - 1) * _WORK_ROWS + _HY] = 0.0
    for i in range(n):
        for b in range(LANES):
            b_t = carry[_BT, b]
            b_n = carry[_BN, b]
            c = work[i * _WORK_ROWS + _COS, b]
            s = work[i * _WORK_ROWS + _SIN, b]
            rear_x = carry[_FRX, b]  # h_{i-1}
            rear_y = carry[_FRY, b]
            front_x = work[i * _WORK_ROWS + _HX, b]
            front_y = work[i * _WORK_ROWS + _HY, b]
            carry[_FRX, b] = front_x
            carry[_FRY, b] = front_y
            # J ddtheta_i = tau_i + l n_i . (h_i + h_{i-1})
            arm = c * (front_y + rear_y) - s * (front_x + rear_x)
            out[start + i, b] = (work[i * _WORK_ROWS + _TAU, b] + half * arm) * carry[_INVJ, b]
            # M_i a_i = f_i + h_i - h_{i-1}
            g_x = work[i * _WORK_ROWS + _FX, b] + front_x - rear_x
            g_y = work[i * _WORK_ROWS + _FY, b] + front_y - rear_y
            b_xy = (b_t - b_n) * s * c
            carry[_SUMX, b] += (b_t * c * c + b_n * s * s) * g_x + b_xy * g_y
            carry[_SUMY, b] += b_xy * g_x + (b_t * s * s + b_n * c * c) * g_y
    for b in range(LANES):
        out[start + n, b] = carry[_SUMX, b] / n
        out[start + n + 1, b] = carry[_SUMY, b] / n
