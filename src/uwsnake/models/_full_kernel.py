"""Compiled kernels of the full nonlinear model (arrays in, arrays out), O(n) per right-hand side.

Notation: state ``x = [theta (n), p (2), dtheta (n), dp (2)]``; ``coef`` packs the coefficients
in the order of the ``COEF_*`` indices below; ``geometry`` holds the half-length ``l`` of each
link (all equal; its length is the number of links n). Link i (0 = tail) has tangent
``t_i = (cos theta_i, sin theta_i)``, normal ``n_i = (-sin theta_i, cos theta_i)`` and CM
acceleration ``a_i``; ``h_i`` is the force link i + 1 exerts on link i at joint i (between
them; ``h_{-1} = h_{n-1} = 0``). Newton-Euler per link (the paper's Sec. 2.2 derivation;
Kelasidi et al. 2014, Sec. III, fluid forces with the added mass on the left):

    M_i a_i = f_i + h_i - h_{i-1},             M_i = m I + mu_t t_i t_i^T + mu_n n_i n_i^T
    J ddtheta_i = tau_i + l n_i . (h_i + h_{i-1}),        J = m l^2 / 3 + lambda1

with ``f_i`` the fluid force without its acceleration term and ``tau_i = (D^T u)_i -
lambda2 dtheta_i - lambda3 |dtheta_i| dtheta_i``. Joint i holds the front end of link i on the
rear end of link i + 1: ``a_i + l (ddtheta_i n_i - dtheta_i^2 t_i) = a_{i+1} - l (ddtheta_{i+1}
n_{i+1} - dtheta_{i+1}^2 t_{i+1})``. Eliminating ``a`` and ``ddtheta`` leaves the joint forces
in a symmetric positive definite block tridiagonal system (2 x 2 blocks; it is ``C M^-1 C^T`` of
the constrained chain):

    (P_i + P_{i+1}) h_i - Q_i h_{i-1} - Q_{i+1} h_{i+1} = r_{i+1} - q_i,
    P_i = M_i^-1 + (l^2 / J) n_i n_i^T,  Q_i = M_i^-1 - (l^2 / J) n_i n_i^T,
    q_i = M_i^-1 f_i - l dtheta_i^2 t_i + (l tau_i / J) n_i  (front end of link i, h = 0),
    r_i = M_i^-1 f_i + l dtheta_i^2 t_i - (l tau_i / J) n_i  (its rear end),

solved by block Gaussian elimination without pivoting (the block Thomas algorithm; Golub & Van
Loan, "Matrix Computations", 4th ed., Sec. 4.5.1). Then ``ddtheta`` and ``a`` follow link by link
and ``ddp = mean(a)`` (p is the mean of the link CMs). Every step is O(n); it replaced the
dense mass matrix in ``(theta, p)`` and its Cholesky factorisation, O(n^3), which the tests keep
as an oracle (docs/model.md, "The O(n) formulation", has both costs).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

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

# rows of the scratch array: per link (cos, sin, fluid force, torque), per joint (E_j, h_j)
_COS, _SIN, _FX, _FY, _TAU, _E00, _E01, _E10, _E11, _HX, _HY = range(11)
_WORK_ROWS = 11

# no Python error model: a division by zero gives inf/NaN (which the divergence check sees)
# instead of a check that costs a third of the kernel. No fastmath flag: with reassociation
# or contraction LLVM may round the inlined kernel differently in each caller (the compiled
# loop, the env, `advance`), and the same run would not give the same bits on every path;
# the flags bought under 2 % (1.70 against 1.71 us per RK4 step at n = 9)
_FAST: dict[str, Any] = {"error_model": "numpy"}

#: Every kernel array (states, torques, coefficients, scratch) is float64.
_Array = NDArray[np.float64]


@njit(cache=True)
def workspace(n: int) -> _Array:
    """Scratch array for :func:`accelerations_into` (allocated once per integration)."""
    return np.empty((_WORK_ROWS, n))


@njit(cache=True, **_FAST)
def accelerations_into(
    x: _Array, u: _Array, coef: _Array, geometry: _Array, out: _Array, work: _Array
) -> None:
    """Write ``[ddtheta (n), ddp (2)]`` into ``out`` (``work``: :func:`workspace`)."""
    _accelerations_at(x, u, coef, geometry, out, 0, work)


@njit(cache=True, inline="always", **_FAST)
def _accelerations_at(
    x: _Array, u: _Array, coef: _Array, geometry: _Array, out: _Array, start: int, work: _Array
) -> None:
    """Write the accelerations into ``out[start : start + n + 2]``."""
    half = geometry[0]
    m = coef[COEF_MASS]
    # M_i^-1 = t t^T / (m + mu_t) + n n^T / (m + mu_n)
    b_t = 1.0 / (m + coef[COEF_MUT])
    b_n = 1.0 / (m + coef[COEF_MUN])
    inv_j = 1.0 / coef[COEF_INERTIA]
    _link_loads(x, u, coef, half, work)
    _joint_forces(x, half, b_t, b_n, inv_j, work)
    _link_accelerations(half, b_t, b_n, inv_j, work, out, start)


@njit(cache=True, inline="always", **_FAST)
def _link_loads(x: _Array, u: _Array, coef: _Array, half: float, work: _Array) -> None:
    """Store cos, sin, the fluid force ``f_i`` and the torque ``tau_i`` of every link."""
    n = work.shape[1]
    # CM velocities relative to link 0 (joint constraint, d/dt of r_{i+1} = r_i + l t_i +
    # l t_{i+1}), kept in the force rows until the drag needs them
    rel_x = 0.0
    rel_y = 0.0
    sum_x = 0.0
    sum_y = 0.0
    for i in range(n):
        c = np.cos(x[i])
        s = np.sin(x[i])
        work[_COS, i] = c
        work[_SIN, i] = s
        lw = half * x[n + 2 + i]
        if i > 0:
            rel_x -= lw * s
            rel_y += lw * c
        work[_FX, i] = rel_x
        work[_FY, i] = rel_y
        sum_x += rel_x
        sum_y += rel_y
        rel_x -= lw * s
        rel_y += lw * c
    vcx = coef[COEF_VX]
    vcy = coef[COEF_VY]
    # p is the mean of the link CMs (App. A): link 0 moves with dp - mean(relative velocity)
    base_x = x[2 * n + 2] - sum_x / n - vcx
    base_y = x[2 * n + 3] - sum_y / n - vcy
    c_t = coef[COEF_CT]
    c_n = coef[COEF_CN]
    c_t2 = coef[COEF_CT2]
    c_n2 = coef[COEF_CN2]
    current_t = coef[COEF_CURRENT_ADDED_MASS] * coef[COEF_MUT]
    current_n = coef[COEF_CURRENT_ADDED_MASS] * coef[COEF_MUN]
    lambda2 = coef[COEF_LAMBDA2]
    lambda3 = coef[COEF_LAMBDA3]
    for i in range(n):
        c = work[_COS, i]
        s = work[_SIN, i]
        w = x[n + 2 + i]
        # relative velocity in the link frame: v_t = t . v_r, v_n = n . v_r
        vrx = work[_FX, i] + base_x
        vry = work[_FY, i] + base_y
        v_t = c * vrx + s * vry
        v_n = c * vry - s * vrx
        # drag -(c_t v_t + c_t2 |v_t| v_t) t - (c_n v_n + c_n2 |v_n| v_n) n, plus the current
        # seen rotating in the link frame, dtheta (mu_t (n.V_c) t - mu_n (t.V_c) n)
        # (Kelasidi et al. 2014; docs/model.md, fluid model)
        f_t = current_t * w * (c * vcy - s * vcx) - (c_t * v_t + c_t2 * abs(v_t) * v_t)
        f_n = -current_n * w * (c * vcx + s * vcy) - (c_n * v_n + c_n2 * abs(v_n) * v_n)
        work[_FX, i] = f_t * c - f_n * s
        work[_FY, i] = f_t * s + f_n * c
        # fluid torque without its added-inertia part (Sec. 2.1): -lambda2 w - lambda3 |w| w;
        # D^T u: +u_i on link i, -u_{i-1} on link i (docs/conventions.md)
        torque = -(lambda2 * w + lambda3 * abs(w) * w)
        if i < n - 1:
            torque += u[i]
        if i > 0:
            torque -= u[i - 1]
        work[_TAU, i] = torque


@njit(cache=True, inline="always", **_FAST)
def _joint_forces(
    x: _Array, half: float, b_t: float, b_n: float, inv_j: float, work: _Array
) -> None:
    """Solve the block tridiagonal system of the module docstring for the joint forces ``h``.

    Forward elimination, joint by joint: ``D_j = P_j + P_{j+1} - Q_j E_{j-1}``,
    ``E_j = D_j^-1 Q_{j+1}``, ``z_j = D_j^-1 (r_{j+1} - q_j + Q_j z_{j-1})``; back substitution
    ``h_j = z_j + E_j h_{j+1}`` (block Thomas algorithm, Golub & Van Loan Sec. 4.5.1).
    """
    n = work.shape[1]
    gamma = half * half * inv_j
    e00 = e01 = e10 = e11 = z_x = z_y = 0.0  # E_{j-1}, z_{j-1} (none before joint 0)
    q_xx = q_xy = q_yy = p_xx = p_xy = p_yy = front_x = front_y = 0.0  # of the previous link
    for i in range(n):
        c = work[_COS, i]
        s = work[_SIN, i]
        b_xx = b_t * c * c + b_n * s * s
        b_xy = (b_t - b_n) * s * c
        b_yy = b_t * s * s + b_n * c * c
        a_x = b_xx * work[_FX, i] + b_xy * work[_FY, i]  # M_i^-1 f_i
        a_y = b_xy * work[_FX, i] + b_yy * work[_FY, i]
        spin = half * x[n + 2 + i] ** 2  # l dtheta_i^2 (centripetal)
        turn = half * inv_j * work[_TAU, i]  # l tau_i / J
        g_ss = gamma * s * s
        g_cc = gamma * c * c
        g_sc = gamma * s * c
        qi_xx = b_xx - g_ss  # Q_i
        qi_xy = b_xy + g_sc
        qi_yy = b_yy - g_cc
        if i > 0:  # joint j = i - 1, between the previous link and link i
            j = i - 1
            d_xx = p_xx + b_xx + g_ss - (q_xx * e00 + q_xy * e10)
            d_xy = p_xy + b_xy - g_sc - (q_xx * e01 + q_xy * e11)
            d_yy = p_yy + b_yy + g_cc - (q_xy * e01 + q_yy * e11)
            y_x = a_x + spin * c + turn * s - front_x + q_xx * z_x + q_xy * z_y  # r_i - q_j + ...
            y_y = a_y + spin * s - turn * c - front_y + q_xy * z_x + q_yy * z_y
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
            work[_E00, j] = e00
            work[_E01, j] = e01
            work[_E10, j] = e10
            work[_E11, j] = e11
            work[_HX, j] = z_x
            work[_HY, j] = z_y
        q_xx = qi_xx
        q_xy = qi_xy
        q_yy = qi_yy
        p_xx = b_xx + g_ss  # P_i
        p_xy = b_xy - g_sc
        p_yy = b_yy + g_cc
        front_x = a_x - spin * c - turn * s  # q_i
        front_y = a_y - spin * s + turn * c
    for j in range(n - 3, -1, -1):
        h_x = work[_HX, j + 1]
        h_y = work[_HY, j + 1]
        work[_HX, j] += work[_E00, j] * h_x + work[_E01, j] * h_y
        work[_HY, j] += work[_E10, j] * h_x + work[_E11, j] * h_y


@njit(cache=True, inline="always", **_FAST)
def _link_accelerations(
    half: float, b_t: float, b_n: float, inv_j: float, work: _Array, out: _Array, start: int
) -> None:
    """``ddtheta_i`` and ``ddp = mean(a_i)`` from the joint forces (Newton-Euler per link)."""
    n = work.shape[1]
    sum_x = 0.0
    sum_y = 0.0
    front_x = 0.0  # h_i, the force at the front joint of link i
    front_y = 0.0
    for i in range(n):
        c = work[_COS, i]
        s = work[_SIN, i]
        rear_x = front_x  # h_{i-1}
        rear_y = front_y
        front_x = work[_HX, i] if i < n - 1 else 0.0
        front_y = work[_HY, i] if i < n - 1 else 0.0
        # J ddtheta_i = tau_i + l n_i . (h_i + h_{i-1})
        arm = c * (front_y + rear_y) - s * (front_x + rear_x)
        out[start + i] = (work[_TAU, i] + half * arm) * inv_j
        # M_i a_i = f_i + h_i - h_{i-1}
        g_x = work[_FX, i] + front_x - rear_x
        g_y = work[_FY, i] + front_y - rear_y
        b_xy = (b_t - b_n) * s * c
        sum_x += (b_t * c * c + b_n * s * s) * g_x + b_xy * g_y
        sum_y += b_xy * g_x + (b_t * s * s + b_n * c * c) * g_y
    out[start + n] = sum_x / n
    out[start + n + 1] = sum_y / n


@njit(cache=True)
def state_derivative(
    x: _Array, u: _Array, w: _Array, coef: _Array, geometry: _Array, out: _Array
) -> None:
    """Write ``dx = [dtheta, dp, ddtheta, ddp] + w`` into ``out``.

    ``w`` is an additive state-derivative disturbance (length 2n + 4), held over a sample.

    Parameters
    ----------
    x : ndarray, shape (2n + 4,)
        The state.
    u : ndarray, shape (n - 1,)
        The joint torques [N m].
    w : ndarray, shape (2n + 4,)
        The state-derivative term.
    coef : ndarray, shape (N_COEF,)
        Packed coefficients (:attr:`uwsnake.models.FullModel.coefficient_vector`).
    geometry : ndarray, shape (n,)
        The links' half-lengths [m] (:attr:`uwsnake.models.FullModel.geometry`).
    out : ndarray, shape (2n + 4,)
        Output: ``dx/dt``.
    """
    _derivative_into(x, u, w, coef, geometry, out, workspace(geometry.shape[0]))


@njit(cache=True, **_FAST)
def _derivative_into(
    x: _Array, u: _Array, w: _Array, coef: _Array, geometry: _Array, out: _Array, work: _Array
) -> None:
    """:func:`state_derivative` with the scratch array ``work``."""
    half = geometry.shape[0] + 2
    _accelerations_at(x, u, coef, geometry, out, half, work)
    for i in range(half):
        out[i] = x[half + i] + w[i]
        out[half + i] += w[half + i]


@njit(cache=True)
def max_abs(x: _Array, start: int) -> float:
    """Return ``max |x[start:]|`` (NaN if any entry is NaN): the divergence check.

    Parameters
    ----------
    x : ndarray, shape (2n + 4,)
        A state.
    start : int
        The first entry looked at (``n + 2``: the rates).

    Returns
    -------
    float
        The largest magnitude, or NaN.
    """
    largest = 0.0
    for i in range(start, x.shape[0]):
        v = abs(x[i])
        if not v <= largest:
            largest = v
    return largest


@njit(cache=True)
def accelerations_along(
    states: _Array, torques: _Array, coef: _Array, geometry: _Array, out: _Array
) -> None:
    """Write the accelerations of every row of ``states`` (N, 2n + 4) under ``torques``.

    Parameters
    ----------
    states : ndarray, shape (N, 2n + 4)
        A run's states.
    torques : ndarray, shape (N, n - 1)
        The torques the plant received [N m].
    coef, geometry : ndarray
        As in :func:`state_derivative`.
    out : ndarray, shape (N, n + 2)
        Output: ``[ddtheta, ddp]`` of each row.
    """
    work = workspace(geometry.shape[0])
    for r in range(states.shape[0]):
        accelerations_into(states[r], torques[r], coef, geometry, out[r], work)


# Dormand-Prince 5(4) (Dormand & Prince 1980; Hairer, Norsett & Wanner, "Solving ODEs I",
# Table 5.2): stage weights, 5th-order weights (= last stage, FSAL) and error weights; the
# nodes are not needed (the plant is time invariant over an interval). Global arrays are
# constants in compiled code, indexed without the branches a tuple needs. Shared by the
# single-run integrator (models/_full_integrators.py) and the lane one.
_DP_A = np.array(
    [
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0],
        [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0],
        [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0],
    ]
)
_DP_B = np.array([35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0])
_DP_E = np.array(
    [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ]
)
#: Most Dormand-Prince steps in one sample interval before the integration gives up (stiff).
MAX_ADAPTIVE_STEPS = 20_000
