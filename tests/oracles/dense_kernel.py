"""The dense formulation the O(n) kernel replaced, kept as a test oracle (tests only).

uwsnake's kernel until the O(n) formulation (``uwsnake.models._full_kernel``, docs/model.md):
the paper's torque and force balance (Sec. 2.2, App. A) in the generalised coordinates
``(theta, p)``, with the added mass and added inertia in the mass matrix,

    v_links = G dtheta + E dp,  a_links = G ddtheta + E ddp + g0,
    G = [l K^T S_theta; -l K^T C_theta],  g0 = [l K^T C_theta dtheta^2; l K^T S_theta dtheta^2],
    [G E]^T (M_t a_links - f) + [(J + lambda1) ddtheta; 0] = [D^T u + tau_drag; 0],

assembled densely (O(n^3)) and solved by a Cholesky factorisation. ``kt = l K^T`` (n x n) with
``K = A^T (D D^T)^{-1} D``; ``coef`` is ``FullModel.coefficient_vector``. The code is the
former kernel unchanged (compiled the same way), so that the new kernel is held to it and the
benchmark can time both in one process.
"""

from __future__ import annotations

import numpy as np

from uwsnake._compiled import njit
from uwsnake.models._full_kernel import (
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
from uwsnake.models.chain import chain_matrices

__all__ = ["dense_accelerations", "geometry", "workspace", "accelerations_into"]


def geometry(params) -> np.ndarray:
    """``l K^T`` (n, n), the geometry this formulation takes (paper App. A)."""
    return np.ascontiguousarray(params.half_length * chain_matrices(params.n_links).K.T)


def dense_accelerations(model, x, u) -> np.ndarray:
    """``[ddtheta, ddp]`` of ``model`` (a ``FullModel``) at ``x`` under torques ``u``."""
    kt = geometry(model.params)
    out = np.empty(model.n_links + 2)
    accelerations_into(
        np.asarray(x, float),
        np.asarray(u, float),
        model.coefficient_vector,
        kt,
        out,
        workspace(model.n_links),
    )
    return out


@njit(cache=True)
def workspace(n):
    """Scratch arrays for :func:`accelerations_into` (allocated once per integration)."""
    return np.empty((8, n)), np.empty((4, n, n)), np.empty((n + 2, n + 3))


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
