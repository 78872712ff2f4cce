"""Compiled kernels of the full nonlinear model (arrays in, arrays out).

Notation: state ``x = [theta (n), p (2), dtheta (n), dp (2)]``; ``coef`` packs the per-link
coefficients in the order of the ``COEF_*`` indices below; ``kt = l K^T`` (n x n) with
``K = A^T (D D^T)^{-1} D`` (paper App. A). The equations are the paper's torque and force
balance (Sec. 2.2, App. A) with Kelasidi et al. (2014)'s fluid forces, written as
``M(theta) [ddtheta; ddp] = rhs`` with added mass and added inertia in ``M``:

    v_links = G dtheta + E dp,  a_links = G ddtheta + E ddp + g0,
    G = [l K^T S_theta; -l K^T C_theta],  g0 = [l K^T C_theta dtheta^2; l K^T S_theta dtheta^2],
    [G E]^T (M_t a_links - f) + [(J + lambda1) ddtheta; 0] = [D^T u + tau_drag; 0],

where ``M_t`` stacks the 2 x 2 blocks ``m I + mu_t t t^T + mu_n n n^T`` and ``f`` is the fluid
force without its acceleration term.
"""

from __future__ import annotations

import numpy as np

from uwsnake._compiled import njit

COEF_MASS = 0
COEF_INERTIA = 1  # m l^2 / 3 + lambda1 (link inertia plus added inertia)
COEF_CT = 2
COEF_CN = 3
COEF_CT2 = 4
COEF_CN2 = 5
COEF_MUT = 6
COEF_MUN = 7
COEF_LAMBDA2 = 8
COEF_LAMBDA3 = 9
COEF_VX = 10
COEF_VY = 11
COEF_CURRENT_ADDED_MASS = 12  # 1.0: Kelasidi's dtheta V_c added-mass term; 0.0: invariant form
N_COEF = 13


@njit(cache=True)
def workspace(n):
    """Scratch arrays for :func:`accelerations_into` (allocated once per integration)."""
    return np.empty((8, n)), np.empty((4, n, n)), np.empty((n + 2, n + 3))


@njit(cache=True)
def accelerations(x, u, coef, kt, out):
    """Write ``[ddtheta (n), ddp (2)]`` of the full model into ``out`` (length n + 2)."""
    accelerations_into(x, u, coef, kt, out, workspace(kt.shape[0]))


# Reassociation lets the reductions vectorise; no flag that assumes finite values, so a
# diverging state still shows up as NaN/inf.
@njit(cache=True, fastmath={"reassoc", "contract"})
def accelerations_into(x, u, coef, kt, out, work):
    """:func:`accelerations` with the scratch arrays ``work`` of :func:`workspace`."""
    n = kt.shape[0]
    vectors, matrices, system = work
    m = coef[COEF_MASS]
    c_t = coef[COEF_CT]
    c_n = coef[COEF_CN]
    c_t2 = coef[COEF_CT2]
    c_n2 = coef[COEF_CN2]
    mu_t = coef[COEF_MUT]
    mu_n = coef[COEF_MUN]
    vcx = coef[COEF_VX]
    vcy = coef[COEF_VY]
    added_current = coef[COEF_CURRENT_ADDED_MASS]

    s = vectors[0]
    c = vectors[1]
    dth = vectors[2]
    for i in range(n):
        s[i] = np.sin(x[i])
        c[i] = np.cos(x[i])
        dth[i] = x[n + 2 + i]
    dpx = x[2 * n + 2]
    dpy = x[2 * n + 3]

    # G = [l K^T S; -l K^T C] (App. A, link CM kinematics X = -l K^T cos(theta) + e p_x),
    # stored transposed (gx[j, i] = G_x[i, j]) so that the sums over links run along rows
    gx = matrices[0]
    gy = matrices[1]
    for i in range(n):
        for j in range(n):
            gx[j, i] = kt[i, j] * s[j]
            gy[j, i] = -kt[i, j] * c[j]

    # Per-link velocity, g0 (centripetal part of the CM acceleration), added-mass blocks and
    # residual r_i = M_t,i g0_i - f_i (Kelasidi et al. 2014 fluid forces; docs/model.md).
    rx = vectors[3]
    ry = vectors[4]
    mxx = vectors[5]
    mxy = vectors[6]
    myy = vectors[7]
    for i in range(n):
        vx = dpx
        vy = dpy
        g0x = 0.0
        g0y = 0.0
        for j in range(n):
            vx += gx[j, i] * dth[j]
            vy += gy[j, i] * dth[j]
            w2 = dth[j] * dth[j]
            g0x += kt[i, j] * c[j] * w2
            g0y += kt[i, j] * s[j] * w2
        # relative velocity in the link frame: v_t = t . v_r, v_n = n . v_r
        vrx = vx - vcx
        vry = vy - vcy
        v_t = c[i] * vrx + s[i] * vry
        v_n = -s[i] * vrx + c[i] * vry
        # drag: -(c_t v_t + c_t2 |v_t| v_t) t - (c_n v_n + c_n2 |v_n| v_n) n
        f_t = -(c_t * v_t + c_t2 * abs(v_t) * v_t)
        f_n = -(c_n * v_n + c_n2 * abs(v_n) * v_n)
        # current seen rotating in the link frame: dtheta (mu_t (n.V_c) t - mu_n (t.V_c) n)
        vc_t = c[i] * vcx + s[i] * vcy
        vc_n = -s[i] * vcx + c[i] * vcy
        f_t += added_current * dth[i] * mu_t * vc_n
        f_n -= added_current * dth[i] * mu_n * vc_t
        fx = f_t * c[i] - f_n * s[i]
        fy = f_t * s[i] + f_n * c[i]
        # M_t,i = m I + mu_t t t^T + mu_n n n^T
        mxx[i] = m + mu_t * c[i] * c[i] + mu_n * s[i] * s[i]
        mxy[i] = (mu_t - mu_n) * s[i] * c[i]
        myy[i] = m + mu_t * s[i] * s[i] + mu_n * c[i] * c[i]
        rx[i] = mxx[i] * g0x + mxy[i] * g0y - fx
        ry[i] = mxy[i] * g0x + myy[i] * g0y - fy

    size = n + 2
    mass = system[:, :size]
    rhs = system[:, size]
    inertia = coef[COEF_INERTIA]
    lambda2 = coef[COEF_LAMBDA2]
    lambda3 = coef[COEF_LAMBDA3]
    # H = M_t G (transposed like G): link i's (hx, hy) = (mxx gx + mxy gy, mxy gx + myy gy)
    hx = matrices[2]
    hy = matrices[3]
    for i in range(n):
        for k in range(n):
            hx[k, i] = mxx[i] * gx[k, i] + mxy[i] * gy[k, i]
            hy[k, i] = mxy[i] * gx[k, i] + myy[i] * gy[k, i]
    # [G E]^T M_t [G E] + diag(J + lambda1, 0) (paper App. A torque and force balance)
    for j in range(n):
        for k in range(j, n):
            acc = 0.0
            for i in range(n):
                acc += gx[j, i] * hx[k, i] + gy[j, i] * hy[k, i]
            mass[j, k] = acc
        mass[j, j] += inertia
        ax = 0.0
        ay = 0.0
        rj = 0.0
        for i in range(n):
            ax += hx[j, i]
            ay += hy[j, i]
            rj += gx[j, i] * rx[i] + gy[j, i] * ry[i]
        mass[j, n] = ax
        mass[j, n + 1] = ay
        # D^T u: +u_j on link j, -u_{j-1} on link j (docs/conventions.md)
        torque = 0.0
        if j < n - 1:
            torque += u[j]
        if j > 0:
            torque -= u[j - 1]
        # fluid torque without its added-inertia part (Sec. 2.1): -lambda2 w - lambda3 |w| w
        torque -= lambda2 * dth[j] + lambda3 * abs(dth[j]) * dth[j]
        rhs[j] = torque - rj
    sxx = 0.0
    sxy = 0.0
    syy = 0.0
    srx = 0.0
    sry = 0.0
    for i in range(n):
        sxx += mxx[i]
        sxy += mxy[i]
        syy += myy[i]
        srx += rx[i]
        sry += ry[i]
    mass[n, n] = sxx
    mass[n, n + 1] = sxy
    mass[n + 1, n + 1] = syy
    rhs[n] = -srx
    rhs[n + 1] = -sry
    _cholesky_solve(mass, rhs, out)


@njit(cache=True)
def _cholesky_solve(a, b, out):
    """Solve ``a out = b`` for symmetric positive definite ``a`` given by its upper triangle.

    Overwrites the upper triangle of ``a`` with the Cholesky factor R (``a = R^T R``).
    """
    size = a.shape[0]
    for j in range(size):
        d = a[j, j]
        for k in range(j):
            d -= a[k, j] * a[k, j]
        d = np.sqrt(d)
        a[j, j] = d
        for i in range(j + 1, size):
            v = a[j, i]
            for k in range(j):
                v -= a[k, j] * a[k, i]
            a[j, i] = v / d
    for i in range(size):
        v = b[i]
        for k in range(i):
            v -= a[k, i] * out[k]
        out[i] = v / a[i, i]
    for i in range(size - 1, -1, -1):
        v = out[i]
        for k in range(i + 1, size):
            v -= a[i, k] * out[k]
        out[i] = v / a[i, i]


@njit(cache=True)
def state_derivative(x, u, w, coef, kt, out):
    """Write ``dx = [dtheta, dp, ddtheta, ddp] + w`` into ``out``.

    ``w`` is an additive state-derivative disturbance (length 2n + 4), held over a sample.
    """
    n = kt.shape[0]
    _derivative_into(x, u, w, coef, kt, out, workspace(n), np.empty(n + 2))


@njit(cache=True)
def _derivative_into(x, u, w, coef, kt, out, work, acc):
    """:func:`state_derivative` with scratch arrays (``acc``: length n + 2)."""
    half = acc.shape[0]
    accelerations_into(x, u, coef, kt, acc, work)
    for i in range(half):
        out[i] = x[half + i] + w[i]
        out[half + i] = acc[i] + w[half + i]


@njit(cache=True)
def rk4_interval(x, u, w, h, n_steps, coef, kt):
    """Integrate over ``n_steps`` classical RK4 steps of size ``h`` with ``u``, ``w`` held.

    Returns the new state (a new array); stops early with the last finite state if a stage
    becomes non-finite (the caller checks finiteness).
    """
    size = x.shape[0]
    y = x.copy()
    k1 = np.empty(size)
    k2 = np.empty(size)
    k3 = np.empty(size)
    k4 = np.empty(size)
    tmp = np.empty(size)
    work = workspace(kt.shape[0])
    acc = np.empty(kt.shape[0] + 2)
    for _ in range(n_steps):
        # classical Runge-Kutta (Butcher tableau 0 | 1/2 | 1/2 | 1; weights 1/6, 1/3, 1/3, 1/6)
        _derivative_into(y, u, w, coef, kt, k1, work, acc)
        for i in range(size):
            tmp[i] = y[i] + 0.5 * h * k1[i]
        _derivative_into(tmp, u, w, coef, kt, k2, work, acc)
        for i in range(size):
            tmp[i] = y[i] + 0.5 * h * k2[i]
        _derivative_into(tmp, u, w, coef, kt, k3, work, acc)
        for i in range(size):
            tmp[i] = y[i] + h * k3[i]
        _derivative_into(tmp, u, w, coef, kt, k4, work, acc)
        finite = True
        for i in range(size):
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if not np.isfinite(y[i]):
                finite = False
        if not finite:
            break
    return y


@njit(cache=True)
def max_abs(x, start):
    """Return ``max |x[start:]|`` (NaN if any entry is NaN): the divergence check."""
    largest = 0.0
    for i in range(start, x.shape[0]):
        v = abs(x[i])
        if not v <= largest:
            largest = v
    return largest


@njit(cache=True)
def accelerations_along(states, torques, coef, kt, out):
    """Write the accelerations of every row of ``states`` (N, 2n + 4) under ``torques``."""
    work = workspace(kt.shape[0])
    for r in range(states.shape[0]):
        accelerations_into(states[r], torques[r], coef, kt, out[r], work)


# Dormand-Prince 5(4) (Dormand & Prince 1980; Hairer, Norsett & Wanner, "Solving ODEs I",
# Table 5.2): nodes, stage weights, 5th-order weights (= last stage, FSAL) and error weights.
_DP_C = (0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0)
_DP_A = (
    (1.0 / 5.0, 0.0, 0.0, 0.0, 0.0),
    (3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0),
    (44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0),
    (19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0),
    (9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0),
)
_DP_B = (35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0)
_DP_E = (
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
)
#: Most Dormand-Prince steps in one sample interval before the integration gives up (stiff).
MAX_ADAPTIVE_STEPS = 20_000


@njit(cache=True)
def dopri_interval(x, u, w, duration, h, rtol, atol, coef, kt):
    """Integrate over ``duration`` with ``u``, ``w`` held, by Dormand-Prince 5(4) steps.

    The step is controlled so that the local error of each step, in the norm
    ``sqrt(mean((err / (atol + rtol max(|y|, |y_new|)))^2))``, is <= 1 (Hairer et al.,
    Sec. II.4, with safety factor 0.9 and step ratios in [0.2, 5]); the last step is clipped to
    end on ``duration``. ``h`` is the first trial step.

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
    n = kt.shape[0]
    work = workspace(n)
    acc = np.empty(n + 2)
    k = np.empty((7, size))
    y = x.copy()
    y_new = np.empty(size)
    tmp = np.empty(size)
    t = 0.0
    steps = 0
    tries = 0
    _derivative_into(y, u, w, coef, kt, k[0], work, acc)  # u changed: no FSAL across intervals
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
                    total += _DP_A[s][j] * k[j, i]
                tmp[i] = y[i] + step * total
            _derivative_into(tmp, u, w, coef, kt, k[s + 1], work, acc)
        for i in range(size):
            total = 0.0
            for j in range(6):
                total += _DP_B[j] * k[j, i]
            y_new[i] = y[i] + step * total
        _derivative_into(y_new, u, w, coef, kt, k[6], work, acc)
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
