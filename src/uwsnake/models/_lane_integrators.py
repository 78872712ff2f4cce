"""RK4 and Dormand-Prince 5(4) intervals of B independent runs, one run per vector lane.

:func:`rk4_lanes` and :func:`dopri_lanes` are :func:`~uwsnake.models._full_kernel.rk4_interval`
and :func:`~uwsnake.models._full_kernel.dopri_interval` with the state in structure-of-arrays
form (``x[component, run]``) and the right-hand side of :mod:`uwsnake.models._lane_kernel`.
Each run keeps its own step, its own accepted and rejected steps and its own stop (a
non-finite RK4 stage; too many adaptive steps); the runs advance in lock step, a run that has
finished idling (its lane computes values that are not kept), so a run's result is the
single-run integrator's, bit for bit, whatever else is in the batch. The batch is taken in
blocks of :data:`~uwsnake.models._lane_kernel.LANES` runs (the last one padded with copies of
its first run, inactive), each block integrated on its own.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from uwsnake._compiled import njit
from uwsnake.models._full_kernel import _DP_A, _DP_B, _DP_E, MAX_ADAPTIVE_STEPS, N_COEF
from uwsnake.models._lane_kernel import (
    LANES,
    LaneRows,
    _lane_workspace,
    lane_derivative,
    lane_flat,
    lane_rows,
)

# the stage weights of Dormand-Prince (rows 0..4) and its 5th-order weights (row 5), so that
# one loop (one call site of the inlined rhs) computes every stage
_DP_AB = np.zeros((6, 6))
_DP_AB[:5, :5] = _DP_A
_DP_AB[5] = _DP_B


@njit(cache=True, inline="always")
def _gather(source: NDArray[np.float64], start: int, block: LaneRows) -> None:
    """``block[:, b] = source[:, start + b]``, padding past the last run with run ``start``."""
    runs = source.shape[1]
    for i in range(source.shape[0]):
        for b in range(LANES):
            block[i, b] = source[i, start + b] if start + b < runs else source[i, start]


@njit(cache=True, inline="always")
def _scatter(block: LaneRows, start: int, target: NDArray[np.float64]) -> None:
    """``target[:, start + b] = block[:, b]`` for the block's real runs."""
    for b in range(min(LANES, target.shape[1] - start)):
        for i in range(target.shape[0]):
            target[i, start + b] = block[i, b]


@njit(cache=True, inline="always")
def _going(active: NDArray[np.bool_], start: int, going: LaneRows) -> None:
    """``going[0, b]`` = 1.0 for the block's active runs, 0.0 for the others and the padding."""
    for b in range(LANES):
        going[0, b] = 1.0 if start + b < active.shape[0] and active[start + b] else 0.0


@njit(cache=True, inline="always")
def _sincos_mode(sincos: int) -> int:
    """``sincos`` as an integer (one compiled block whether the caller passed it or not)."""
    if sincos != 0 and sincos != 1:
        raise ValueError("sincos must be 0 (the C library's) or 1 (polynomial)")
    return int(sincos)


@njit(cache=True)
def rk4_lanes(
    x: NDArray[np.float64],
    u: NDArray[np.float64],
    w: NDArray[np.float64],
    h: float,
    n_steps: int,
    coef: NDArray[np.float64],
    half: float,
    active: NDArray[np.bool_],
    sincos: int = 0,
) -> None:
    """``n_steps`` classical RK4 steps of size ``h`` for every ``active`` run, in place.

    ``x``, ``w`` (2n + 4, B), ``u`` (n - 1, B), ``coef`` (N_COEF, B), ``half`` the links'
    half-length, ``active`` (B,) bool (False: the run is left as it is). A run stops after the
    step whose result is not finite, as ``rk4_interval`` does; ``active`` is not changed.

    Parameters
    ----------
    x : ndarray, shape (2n + 4, B)
        The states, advanced in place.
    u : ndarray, shape (n - 1, B)
        The joint torques [N m].
    w : ndarray, shape (2n + 4, B)
        The state-derivative terms.
    h : float
        The step [s].
    n_steps : int
        Number of steps.
    coef : ndarray, shape (N_COEF, B)
        Each run's packed coefficients.
    half : float
        The links' half-length [m].
    active : ndarray of bool, shape (B,)
        The runs to advance.
    sincos : int, optional
        The sines and cosines of the links' angles: 0 (default) the C library's, each run
        bit-identical to ``rk4_interval`` (computed in the lanes where
        :mod:`uwsnake.models._glibc_sincos` reproduces them, else called); 1 a vectorised
        polynomial within 1 ulp of them (:mod:`uwsnake.models._sincos`), a little faster,
        each run's result still independent of its batch, lane and B.
        ``uwsnake.models.compiled.SINCOS_MODES`` names them.
    """
    mode = _sincos_mode(sincos)
    for start in range(0, x.shape[1], LANES):
        _rk4_block(x, u, w, h, n_steps, coef, half, active, start, mode)


@njit(cache=True, error_model="numpy", slp=True)
def _rk4_block(
    x_all: NDArray[np.float64],
    u_all: NDArray[np.float64],
    w_all: NDArray[np.float64],
    h: float,
    n_steps: int,
    coef_all: NDArray[np.float64],
    half: float,
    active: NDArray[np.bool_],
    start: int,
    sincos: int,
) -> None:
    """:func:`rk4_lanes` of the block of :data:`LANES` runs from run ``start``."""
    size = x_all.shape[0]
    n = (size - 4) // 2
    x, u, w, coef = lane_rows(size), lane_rows(n - 1), lane_rows(size), lane_rows(N_COEF)
    k = lane_rows(4 * size)  # k_1..k_4, one after another (rows stage * size + i)
    tmp = lane_rows(size)
    going = lane_rows(1)
    work, carry = _lane_workspace(n)
    _gather(x_all, start, x)
    _gather(u_all, start, u)
    _gather(w_all, start, w)
    _gather(coef_all, start, coef)
    _going(active, start, going)
    # flat views for the elementwise loops (entry (i, b) is i * LANES + b)
    flat_x, flat_tmp = lane_flat(x, 0, size), lane_flat(tmp, 0, size)
    k1, k2, k3 = lane_flat(k, 0, size), lane_flat(k, size, size), lane_flat(k, 2 * size, size)
    k4 = lane_flat(k, 3 * size, size)
    count = size * LANES
    for _ in range(n_steps):
        # classical Runge-Kutta (Butcher tableau 0 | 1/2 | 1/2 | 1; weights 1/6, 1/3, 1/3, 1/6);
        # one call site of the inlined rhs for the four stages (compile time)
        for stage in range(4):
            stage_x = x if stage == 0 else tmp
            lane_derivative(stage_x, u, w, coef, half, going, k, stage * size, work, carry, sincos)
            if stage < 3:
                factor = h if stage == 2 else 0.5 * h
                slope = k1 if stage == 0 else k2 if stage == 1 else k3
                for r in range(count):
                    flat_tmp[r] = flat_x[r] + factor * slope[r]
        for r in range(count):
            flat_tmp[r] = flat_x[r] + h / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r])
        # the lanes' steps taken apart from their arithmetic (no select): when every lane
        # goes on, one contiguous copy and check; else, or at a non-finite entry, lane by lane
        every = True
        for b in range(LANES):
            every = every and going[0, b] != 0.0
        if every:
            finite = True
            for r in range(count):
                flat_x[r] = flat_tmp[r]
                finite &= np.isfinite(flat_tmp[r])
            if finite:
                continue
        anyone = False
        for b in range(LANES):
            if going[0, b] != 0.0:
                for i in range(size):
                    x[i, b] = tmp[i, b]
                    if not np.isfinite(tmp[i, b]):
                        going[0, b] = 0.0
            anyone = anyone or going[0, b] != 0.0
        if not anyone:
            break
    _scatter(x, start, x_all)


@njit(cache=True)
def dopri_lanes(
    x: NDArray[np.float64],
    u: NDArray[np.float64],
    w: NDArray[np.float64],
    duration: float,
    h: NDArray[np.float64],
    rtol: float,
    atol: float,
    coef: NDArray[np.float64],
    half: float,
    active: NDArray[np.bool_],
    sincos: int = 0,
) -> NDArray[np.int64]:
    """Dormand-Prince 5(4) over ``duration`` for every ``active`` run, in place.

    As ``dopri_interval`` per run (error norm, step control, clipping of the last step):
    ``x`` (2n + 4, B) is advanced, ``h`` (B,) holds each run's first trial step and receives
    its next one; the rest as in :func:`rk4_lanes`.

    Parameters
    ----------
    x, u, w : ndarray
        As in :func:`rk4_lanes`.
    duration : float
        The interval [s].
    h : ndarray, shape (B,)
        Each run's first trial step [s]; receives its next one.
    rtol, atol : float
        Relative and absolute local error tolerances.
    coef : ndarray, shape (N_COEF, B)
        As in :func:`rk4_lanes`.
    half : float
        As in :func:`rk4_lanes`.
    active : ndarray of bool, shape (B,)
        As in :func:`rk4_lanes`.
    sincos : int, optional
        As in :func:`rk4_lanes` (0, the default: each run bit-identical to ``dopri_interval``).

    Returns
    -------
    steps : ndarray of int, shape (B,)
        Accepted steps per run; ``-1`` when more than ``MAX_ADAPTIVE_STEPS`` were needed
        (then the run's state is NaN); 0 for an inactive run.
    """
    runs = x.shape[1]
    steps = np.zeros(runs, dtype=np.int64)
    mode = _sincos_mode(sincos)
    for start in range(0, runs, LANES):
        _dopri_block(x, u, w, duration, h, rtol, atol, coef, half, active, start, steps, mode)
    return steps


@njit(cache=True, error_model="numpy", slp=True)
def _dopri_block(
    x_all: NDArray[np.float64],
    u_all: NDArray[np.float64],
    w_all: NDArray[np.float64],
    duration: float,
    h_all: NDArray[np.float64],
    rtol: float,
    atol: float,
    coef_all: NDArray[np.float64],
    half: float,
    active: NDArray[np.bool_],
    start: int,
    steps_all: NDArray[np.int64],
    sincos: int,
) -> None:
    """:func:`dopri_lanes` of the block of :data:`LANES` runs from run ``start``."""
    size = x_all.shape[0]
    n = (size - 4) // 2
    x, u, w, coef = lane_rows(size), lane_rows(n - 1), lane_rows(size), lane_rows(N_COEF)
    k = lane_rows(7 * size)  # k_0..k_6, one after another (rows j * size + i)
    y_new, tmp = lane_rows(size), lane_rows(size)  # apart from k: LLVM sees they alias nothing
    work, carry = _lane_workspace(n)
    _gather(x_all, start, x)
    _gather(u_all, start, u)
    _gather(w_all, start, w)
    _gather(coef_all, start, coef)
    total = lane_rows(1)
    per_run = lane_rows(4)  # h, t, step, norm of each run, on the stack (alias nothing)
    h, t, step, norm = per_run[0], per_run[1], per_run[2], per_run[3]
    t[:] = 0.0
    for b in range(LANES):
        h[b] = h_all[start + b] if start + b < x_all.shape[1] else h_all[start]
    going = np.zeros(LANES, dtype=np.bool_)
    awake = lane_rows(1)  # going, as the rhs reads it
    for b in range(min(LANES, x_all.shape[1] - start)):
        going[b] = active[start + b]
    steps = np.zeros(LANES, dtype=np.int64)
    tries = np.zeros(LANES, dtype=np.int64)
    last = np.zeros(LANES, dtype=np.bool_)
    first = -1  # the first pass evaluates k_0 at x (u changed: no FSAL across intervals)
    remaining = 0
    for b in range(LANES):
        if going[b] and not t[b] < duration:
            going[b] = False
        remaining += going[b]
    while remaining > 0:
        for b in range(LANES):
            if not going[b]:
                step[b] = 0.0
                continue
            tries[b] += 1
            if tries[b] > MAX_ADAPTIVE_STEPS:
                x[:, b] = np.nan
                steps[b] = -1
                going[b] = False
                step[b] = 0.0
                continue
            step[b] = h[b]
            last[b] = t[b] + step[b] >= duration * (1.0 - 1e-12)
            if last[b]:
                step[b] = duration - t[b]
        for b in range(LANES):
            awake[0, b] = 1.0 if going[b] else 0.0
        # k_0 (first pass only), stages 2..6 (tmp), the 5th-order solution (y_new, FSAL): one
        # call site of the inlined rhs (compile time)
        for s in range(first, 6):
            target = x if s < 0 else tmp if s < 5 else y_new
            if s >= 0:
                for i in range(size):
                    for b in range(LANES):
                        total[0, b] = 0.0
                    for j in range(s + 1):  # the runs innermost: each run's sum in order of j
                        weight = _DP_AB[s, j]
                        for b in range(LANES):
                            total[0, b] += weight * k[j * size + i, b]
                    for b in range(LANES):
                        target[i, b] = x[i, b] + step[b] * total[0, b]
            lane_derivative(
                target, u, w, coef, half, awake, k, (s + 1) * size, work, carry, sincos
            )
        first = 0
        norm[:] = 0.0
        for i in range(size):
            for b in range(LANES):
                total[0, b] = 0.0
            for j in range(7):
                weight = _DP_E[j]
                for b in range(LANES):
                    total[0, b] += weight * k[j * size + i, b]
            for b in range(LANES):
                scale = atol + rtol * max(abs(x[i, b]), abs(y_new[i, b]))
                ratio = step[b] * total[0, b] / scale
                norm[b] += ratio * ratio
        remaining = 0
        for b in range(LANES):
            if not going[b]:
                continue
            _control(b, x, h, t, step, norm, steps, last, going, k, y_new, duration, size)
            remaining += going[b]
    _scatter(x, start, x_all)
    for b in range(min(LANES, x_all.shape[1] - start)):
        h_all[start + b] = h[b]
        steps_all[start + b] = steps[b]


@njit(cache=True, inline="always")
def _control(
    b: int,
    x: LaneRows,
    h: LaneRows,
    t: LaneRows,
    step: LaneRows,
    norm: LaneRows,
    steps: NDArray[np.int64],
    last: NDArray[np.bool_],
    going: NDArray[np.bool_],
    k: LaneRows,
    y_new: LaneRows,
    duration: float,
    size: int,
) -> None:
    """Accept or reject run ``b``'s trial step and choose its next one (Hairer et al. II.4)."""
    error = np.sqrt(norm[b] / size)
    if not np.isfinite(error):
        if step[b] < 1e-14 * max(duration, 1.0):
            x[:, b] = np.nan
            steps[b] = -1
            going[b] = False
            return
        h[b] = 0.2 * step[b]
        return
    factor = 5.0 if error == 0.0 else min(5.0, max(0.2, 0.9 * error**-0.2))
    if error <= 1.0:
        t[b] = duration if last[b] else t[b] + step[b]
        for i in range(size):
            x[i, b] = y_new[i, b]
            k[i, b] = k[6 * size + i, b]  # FSAL within the interval
        steps[b] += 1
        if not last[b] or factor < 1.0:
            h[b] = step[b] * factor
        if not t[b] < duration:
            going[b] = False
    else:
        h[b] = step[b] * min(1.0, factor)
