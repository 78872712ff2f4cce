"""The full model's integrators over one sample interval, on the kernel of :mod:`._full_kernel`.

:func:`rk4_interval` takes fixed classical Runge-Kutta steps, :func:`dopri_interval` adaptive
Dormand-Prince 5(4) steps; both hold the torques ``u`` and the state-derivative term ``w`` over
the interval and return a new state (the argument is not changed). The lane integrators
(:mod:`._lane_integrators`) are these, operation for operation, for B runs at once.
"""

from __future__ import annotations

import numpy as np

from uwsnake._compiled import njit
from uwsnake.models._full_kernel import (
    _DP_A,
    _DP_B,
    _DP_E,
    MAX_ADAPTIVE_STEPS,
    _Array,
    _derivative_into,
    workspace,
)


@njit(cache=True)
def rk4_interval(
    x: _Array, u: _Array, w: _Array, h: float, n_steps: int, coef: _Array, geometry: _Array
) -> _Array:
    """Integrate over ``n_steps`` classical RK4 steps of size ``h`` with ``u``, ``w`` held.

    Returns the new state (a new array); stops early with the last finite state if a stage
    becomes non-finite (the caller checks finiteness).

    Parameters
    ----------
    x, u, w : ndarray
        As in :func:`state_derivative`.
    h : float
        The step [s].
    n_steps : int
        Number of steps.
    coef, geometry : ndarray
        As in :func:`state_derivative`.

    Returns
    -------
    ndarray, shape (2n + 4,)
        The state after ``n_steps`` steps.
    """
    size = x.shape[0]
    y = x.copy()
    stages = np.empty((5, size))
    k1, k2, k3, k4, tmp = stages[0], stages[1], stages[2], stages[3], stages[4]
    work = workspace(geometry.shape[0])
    for _ in range(n_steps):
        # classical Runge-Kutta (Butcher tableau 0 | 1/2 | 1/2 | 1; weights 1/6, 1/3, 1/3, 1/6)
        _derivative_into(y, u, w, coef, geometry, k1, work)
        for i in range(size):
            tmp[i] = y[i] + 0.5 * h * k1[i]
        _derivative_into(tmp, u, w, coef, geometry, k2, work)
        for i in range(size):
            tmp[i] = y[i] + 0.5 * h * k2[i]
        _derivative_into(tmp, u, w, coef, geometry, k3, work)
        for i in range(size):
            tmp[i] = y[i] + h * k3[i]
        _derivative_into(tmp, u, w, coef, geometry, k4, work)
        finite = True
        for i in range(size):
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if not np.isfinite(y[i]):
                finite = False
        if not finite:
            break
    return y


@njit(cache=True)
def dopri_interval(
    x: _Array,
    u: _Array,
    w: _Array,
    duration: float,
    h: float,
    rtol: float,
    atol: float,
    coef: _Array,
    geometry: _Array,
) -> tuple[_Array, float, int]:
    """Integrate over ``duration`` with ``u``, ``w`` held, by Dormand-Prince 5(4) steps.

    The step is controlled so that the local error of each step, in the norm
    ``sqrt(mean((err / (atol + rtol max(|y|, |y_new|)))^2))``, is <= 1 (Hairer et al.,
    Sec. II.4, with safety factor 0.9 and step ratios in [0.2, 5]); the last step is clipped to
    end on ``duration``. ``h`` is the first trial step.

    Parameters
    ----------
    x, u, w : ndarray
        As in :func:`state_derivative`.
    duration : float
        The interval [s].
    h : float
        The first trial step [s].
    rtol, atol : float
        Relative and absolute local error tolerances.
    coef, geometry : ndarray
        As in :func:`state_derivative`.

    Returns
    -------
    y : ndarray
        The state at ``duration`` (NaN if the integration failed).
    h_next : float
        The step to try first in the next interval.
    steps : int
        Accepted steps; ``-1`` when more than :data:`MAX_ADAPTIVE_STEPS` were needed.
    """
    size = x.shape[0]
    work = workspace(geometry.shape[0])
    stages = np.empty((9, size))
    k = stages[:7]
    y_new = stages[7]
    tmp = stages[8]
    y = x.copy()
    t = 0.0
    steps = 0
    tries = 0
    _derivative_into(y, u, w, coef, geometry, k[0], work)  # u changed: no FSAL across intervals
    while t < duration:
        tries += 1
        if tries > MAX_ADAPTIVE_STEPS:
            y[:] = np.nan
            return y, h, -1
        step = h
        last = t + step >= duration * (1.0 - 1e-12)
        if last:
            step = duration - t
        for s in range(5):
            for i in range(size):
                total = 0.0
                for j in range(s + 1):
                    total += _DP_A[s, j] * k[j, i]
                tmp[i] = y[i] + step * total
            _derivative_into(tmp, u, w, coef, geometry, k[s + 1], work)
        for i in range(size):
            total = 0.0
            for j in range(6):
                total += _DP_B[j] * k[j, i]
            y_new[i] = y[i] + step * total
        _derivative_into(y_new, u, w, coef, geometry, k[6], work)
        norm = 0.0
        for i in range(size):
            err = 0.0
            for j in range(7):
                err += _DP_E[j] * k[j, i]
            scale = atol + rtol * max(abs(y[i]), abs(y_new[i]))
            ratio = step * err / scale
            norm += ratio * ratio
        norm = np.sqrt(norm / size)
        if not np.isfinite(norm):
            if step < 1e-14 * max(duration, 1.0):
                y[:] = np.nan
                return y, h, -1
            h = 0.2 * step
            continue
        factor = 5.0 if norm == 0.0 else min(5.0, max(0.2, 0.9 * norm**-0.2))
        if norm <= 1.0:
            t = duration if last else t + step
            y[:] = y_new
            k[0, :] = k[6]  # FSAL within the interval
            steps += 1
            if not last or factor < 1.0:
                h = step * factor
        else:
            h = step * min(1.0, factor)
    return y, h, steps
