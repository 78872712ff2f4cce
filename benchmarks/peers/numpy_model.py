"""The full model's right-hand side as a competent numpy user writes it (a benchmark peer).

Independent of uwsnake's kernel: the matrix form of the equations of motion (the paper's
App. A, after Kelasidi et al. 2014, "Modeling of underwater snake robots", Sec. III), with
the added mass and added inertia moved to the left-hand side, solved for the accelerations
``q = [ddtheta (n), ddp (2)]`` by one dense ``numpy.linalg.solve`` per call. With
``S = diag(sin theta)``, ``C = diag(cos theta)``, ``K = A^T (D D^T)^-1 D`` and the link CMs
``X = -l K^T cos theta + e p_x``, ``Y = -l K^T sin theta + e p_y`` (the paper's conventions):

    Xdd = l K^T (S ddtheta + C dtheta^2) + e ddp_x
    Ydd = l K^T (-C ddtheta + S dtheta^2) + e ddp_y
    J ddtheta + l S K (m Xdd - f_x) - l C K (m Ydd - f_y) - tau = D^T u       (torque balance)
    e^T (m Xdd - f_x) = 0,  e^T (m Ydd - f_y) = 0                             (force balance)

with ``f`` the fluid force on each link (drag, Kelasidi's rotating-current term and
``-(mu_t t t^T + mu_n n n^T) a``) and ``tau = -lambda1 ddtheta - lambda2 dtheta - lambda3
|dtheta| dtheta``. Every line is a whole-array numpy operation; nothing loops over links.
"""

from __future__ import annotations

import numpy as np


class NumpyModel:
    """The full model's right-hand side in vectorised numpy, for a :class:`SnakeParams`.

    Parameters
    ----------
    params : uwsnake.SnakeParams
        The robot and the fluid (its resolved coefficients are read once).
    current_added_mass : bool
        Kelasidi's ``dtheta V_c`` added-mass term (the model's default form) or not.
    """

    def __init__(self, params, *, current_added_mass: bool = True) -> None:
        n = params.n_links
        self.n = n
        self.l = params.half_length
        self.m = params.mass
        self.inertia = params.mass * params.half_length**2 / 3.0 + params.lambda1
        self.c_t, self.c_n = params.c_t, params.c_n
        self.c_t2, self.c_n2 = params.c_t2, params.c_n2
        self.mu_t, self.mu_n = params.mu_t, params.mu_n
        self.lambda2, self.lambda3 = params.lambda2, params.lambda3
        self.current = np.asarray(params.current, dtype=float)
        self.rotating_current = current_added_mass
        a = np.eye(n - 1, n) + np.eye(n - 1, n, 1)
        d = np.eye(n - 1, n) - np.eye(n - 1, n, 1)
        self.K = a.T @ np.linalg.solve(d @ d.T, d)  # K = A^T (D D^T)^-1 D
        self.D_T = d.T
        self.lKT = self.l * self.K.T

    def rhs(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``dx/dt`` of the state ``x = [theta, p, dtheta, dp]`` under the joint torques ``u``.

        Parameters
        ----------
        t : float
            Time [s] (the model is time invariant).
        x : ndarray, shape (2n + 4,)
            The state.
        u : ndarray, shape (n - 1,)
            Joint torques [N m].

        Returns
        -------
        ndarray, shape (2n + 4,)
        """
        n, l, m = self.n, self.l, self.m
        theta, dtheta, dp = x[:n], x[n + 2 : 2 * n + 2], x[2 * n + 2 :]
        c, s = np.cos(theta), np.sin(theta)
        w2 = dtheta * dtheta
        # link CM velocities (d/dt of X, Y)
        vx = self.lKT @ (s * dtheta) + dp[0]
        vy = -self.lKT @ (c * dtheta) + dp[1]
        # drag in the link frame (Kelasidi et al. 2014, eq. 10): relative velocity to the current
        rx, ry = vx - self.current[0], vy - self.current[1]
        v_t = c * rx + s * ry
        v_n = c * ry - s * rx
        f_t = -(self.c_t * v_t + self.c_t2 * np.abs(v_t) * v_t)
        f_n = -(self.c_n * v_n + self.c_n2 * np.abs(v_n) * v_n)
        if self.rotating_current:  # dtheta (mu_t (n.V_c) t - mu_n (t.V_c) n)
            f_t = f_t + self.mu_t * dtheta * (c * self.current[1] - s * self.current[0])
            f_n = f_n - self.mu_n * dtheta * (c * self.current[0] + s * self.current[1])
        f0x = c * f_t - s * f_n
        f0y = s * f_t + c * f_n
        # added mass -M_i a_i, M_i = mu_t t t^T + mu_n n n^T, moved with m to the left
        mxx = m + self.mu_t * c * c + self.mu_n * s * s
        mxy = (self.mu_t - self.mu_n) * s * c
        myy = m + self.mu_t * s * s + self.mu_n * c * c
        # Xdd = Ax q + bx, Ydd = Ay q + by
        ax = np.hstack([self.lKT * s, np.ones((n, 1)), np.zeros((n, 1))])
        ay = np.hstack([-self.lKT * c, np.zeros((n, 1)), np.ones((n, 1))])
        bx = self.lKT @ (c * w2)
        by = self.lKT @ (s * w2)
        # m Xdd - f_x = Gx q + gx (and y)
        gx_mat = mxx[:, None] * ax + mxy[:, None] * ay
        gy_mat = mxy[:, None] * ax + myy[:, None] * ay
        gx = mxx * bx + mxy * by - f0x
        gy = mxy * bx + myy * by - f0y
        kgx, kgy = self.K @ gx_mat, self.K @ gy_mat
        lhs = np.empty((n + 2, n + 2))
        lhs[:n] = l * s[:, None] * kgx - l * c[:, None] * kgy
        lhs[:n, :n] += self.inertia * np.eye(n)
        lhs[n] = gx_mat.sum(axis=0)
        lhs[n + 1] = gy_mat.sum(axis=0)
        rhs = np.empty(n + 2)
        rhs[:n] = (
            self.D_T @ u
            - self.lambda2 * dtheta
            - self.lambda3 * np.abs(dtheta) * dtheta
            - l * s * (self.K @ gx)
            + l * c * (self.K @ gy)
        )
        rhs[n] = -gx.sum()
        rhs[n + 1] = -gy.sum()
        return np.concatenate([x[n + 2 :], np.linalg.solve(lhs, rhs)])
