"""Independent reference formulation of the full nonlinear underwater snake model (tests only).

Maximal coordinates with constraint forces, derived per link from first principles; it uses
none of the matrices K, G, T, W of the paper's reduced form. Each link i has CM (x_i, y_i) and
angle theta_i; the unknowns are the 3n link accelerations and the 2(n-1) joint forces, solved
together from one KKT system:

    link i, force:   (m I + M_i) a_i = f_i + h_{i-1} - h_i
    link i, torque:  (m l^2/3 + lambda1) ddtheta_i
                         = tau_i + u_i - u_{i-1} + (l t_i) x (-h_i) + (-l t_i) x h_{i-1}
    joint j:         d^2/dt^2 [ (x_{j+1} - l t_{j+1}) - (x_j + l t_j) ] = 0     (j = 1..n-1)

where h_j is the force link j exerts on link j+1 at joint j (h_0 = h_n = 0, u_0 = u_n = 0),
M_i = mu_t t_i t_i^T + mu_n n_i n_i^T the added-mass matrix, f_i the fluid force without the
acceleration term and tau_i the fluid torque without the -lambda1 ddtheta_i term
(shared/paper-notes.md, "Fluid model"). The joint equation is the second time derivative of
x_{j+1} - x_j = l cos theta_j + l cos theta_{j+1} (same with sin for y).

The reduced state is the project's x = [theta, p, dtheta, dp] with p the mean of the link CMs.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "link_kinematics",
    "link_accelerations",
    "link_endpoints",
    "fluid_forces",
    "reference_solve",
    "reference_accelerations",
    "reference_rhs",
    "kinetic_energy",
    "hydrodynamic_power",
    "angular_momentum",
    "joint_gaps",
]

VARIANTS = ("kelasidi", "invariant")


def _split(params, x):
    n = params.n_links
    x = np.asarray(x, dtype=float)
    if x.shape != (2 * n + 4,):
        raise ValueError(f"x has shape {x.shape}, expected ({2 * n + 4},)")
    theta = x[:n]
    p = x[n : n + 2]
    dtheta = x[n + 2 : 2 * n + 2]
    dp = x[2 * n + 2 :]
    return theta, p, dtheta, dp


def _chain(start_offsets):
    """Positions of a chain whose consecutive differences are ``start_offsets`` (length n-1),
    shifted so that their mean is zero."""
    rel = np.concatenate([[0.0], np.cumsum(start_offsets)])
    return rel - rel.mean()


def link_kinematics(params, x):
    """Link CM positions and velocities, each (n, 2), from the reduced state.

    Built by walking the chain from link 1: r_{k+1} = r_k + l t_k + l t_{k+1}, then shifting
    so that the mean of the CMs is p (and the mean of the velocities is dp).
    """
    theta, p, dtheta, dp = _split(params, x)
    l = params.half_length
    c, s = np.cos(theta), np.sin(theta)
    # differences between consecutive CMs and their time derivatives
    dx = l * (c[:-1] + c[1:])
    dy = l * (s[:-1] + s[1:])
    dvx = -l * (s[:-1] * dtheta[:-1] + s[1:] * dtheta[1:])
    dvy = l * (c[:-1] * dtheta[:-1] + c[1:] * dtheta[1:])
    pos = np.column_stack([_chain(dx) + p[0], _chain(dy) + p[1]])
    vel = np.column_stack([_chain(dvx) + dp[0], _chain(dvy) + dp[1]])
    return pos, vel


def link_accelerations(params, x, ddtheta, ddp):
    """Link CM accelerations (n, 2) implied by the kinematics for given ddtheta, ddp."""
    theta, _, dtheta, _ = _split(params, x)
    l = params.half_length
    c, s = np.cos(theta), np.sin(theta)
    ddtheta = np.asarray(ddtheta, dtype=float)
    # a_{k+1} - a_k = d^2/dt^2 (l t_k + l t_{k+1}), d^2 t/dt^2 = ddtheta n - dtheta^2 t
    ax_link = l * (-s * ddtheta - c * dtheta**2)
    ay_link = l * (c * ddtheta - s * dtheta**2)
    dax = ax_link[:-1] + ax_link[1:]
    day = ay_link[:-1] + ay_link[1:]
    return np.column_stack([_chain(dax) + ddp[0], _chain(day) + ddp[1]])


def link_endpoints(params, x):
    """Joint and end points (n+1, 2): tail end of link 1, joints 1..n-1, head end of link n."""
    theta = _split(params, x)[0]
    l = params.half_length
    pos, _ = link_kinematics(params, x)
    t = np.column_stack([np.cos(theta), np.sin(theta)])
    return np.vstack([pos[0] - l * t[0], pos + l * t])


def joint_gaps(params, q):
    """Joint constraint violations for maximal coordinates q = (n, 3) rows (x_i, y_i, theta_i):
    (x_{j+1} - l cos theta_{j+1}) - (x_j + l cos theta_j), same for y; shape (n-1, 2)."""
    q = np.asarray(q, dtype=float)
    l = params.half_length
    t = np.column_stack([np.cos(q[:, 2]), np.sin(q[:, 2])])
    tail = q[:, :2] - l * t
    head = q[:, :2] + l * t
    return tail[1:] - head[:-1]


def fluid_forces(params, theta, vel, dtheta, current_added_mass="kelasidi"):
    """Acceleration-free fluid forces (n, 2) and torques (n,) on the links at their CMs.

    Returns (f, tau, f_drag, tau_drag): f includes the Kelasidi rotating-current added-mass
    term (if selected), f_drag only the linear + nonlinear drag; tau = tau_drag =
    -lambda2 dtheta - lambda3 |dtheta| dtheta.
    """
    if current_added_mass not in VARIANTS:
        raise ValueError(f"current_added_mass={current_added_mass!r} not in {VARIANTS}")
    P = params
    vc = np.asarray(P.current, dtype=float)
    t = np.column_stack([np.cos(theta), np.sin(theta)])
    nn = np.column_stack([-np.sin(theta), np.cos(theta)])
    vr = vel - vc
    vt = np.sum(t * vr, axis=1)
    vn = np.sum(nn * vr, axis=1)
    ft = -(P.c_t * vt + P.c_t2 * np.abs(vt) * vt)
    fn = -(P.c_n * vn + P.c_n2 * np.abs(vn) * vn)
    f_drag = ft[:, None] * t + fn[:, None] * nn
    f = f_drag.copy()
    if current_added_mass == "kelasidi":
        # link frame: f = -M_a (R^T a - d/dt(R^T V_c)); d/dt(R^T V_c) = dtheta (n.V_c, -t.V_c)
        ct = nn @ vc
        cn = t @ vc
        f += dtheta[:, None] * (P.mu_t * ct[:, None] * t - P.mu_n * cn[:, None] * nn)
    tau = -P.lambda2 * dtheta - P.lambda3 * np.abs(dtheta) * dtheta
    return f, tau, f_drag, tau.copy()


def _check_u(params, u):
    u = np.asarray(u, dtype=float)
    if u.shape != (params.n_links - 1,):
        raise ValueError(f"u has shape {u.shape}, expected ({params.n_links - 1},)")
    return u


def reference_solve(params, x, u, current_added_mass="kelasidi"):
    """Solve the maximal-coordinate KKT system.

    Returns (acc, h): acc (n, 3) rows (xdd_i, ydd_i, ddtheta_i), h (n-1, 2) joint forces
    (force of link j on link j+1 at joint j).
    """
    P = params
    n = P.n_links
    l = P.half_length
    theta, _, dtheta, _ = _split(P, x)
    u = _check_u(P, u)
    _, vel = link_kinematics(P, x)
    f, tau, _, _ = fluid_forces(P, theta, vel, dtheta, current_added_mass)
    c, s = np.cos(theta), np.sin(theta)
    t = np.column_stack([c, s])
    nn = np.column_stack([-s, c])

    nq, nc = 3 * n, 2 * (n - 1)
    A = np.zeros((nq + nc, nq + nc))
    b = np.zeros(nq + nc)
    inertia = P.mass * l**2 / 3.0
    for i in range(n):
        r = 3 * i
        Madd = P.mu_t * np.outer(t[i], t[i]) + P.mu_n * np.outer(nn[i], nn[i])
        A[r : r + 2, r : r + 2] = P.mass * np.eye(2) + Madd
        A[r + 2, r + 2] = inertia + P.lambda1
        b[r : r + 2] = f[i]
        torque = tau[i]
        if i < n - 1:
            torque += u[i]  # +u_i on link i
        if i > 0:
            torque -= u[i - 1]  # -u_{i-1} on link i (it is link (i-1)+1)
        b[r + 2] = torque

    # joint forces h_j: +h_j on link j+1 at its tail (-l t_{j+1}), -h_j on link j at its head
    # (+l t_j). The unknowns h_j enter the left-hand side with the opposite sign.
    def moment_row(rv):  # z-component of r x f as coefficients of (f_x, f_y)
        return np.array([-rv[1], rv[0]])

    for j in range(n - 1):
        col = nq + 2 * j
        lo, hi = 3 * j, 3 * (j + 1)
        # link j: force -h_j, torque (l t_j) x (-h_j)
        A[lo : lo + 2, col : col + 2] += np.eye(2)
        A[lo + 2, col : col + 2] += moment_row(l * t[j])
        # link j+1: force +h_j, torque (-l t_{j+1}) x h_j
        A[hi : hi + 2, col : col + 2] -= np.eye(2)
        A[hi + 2, col : col + 2] -= moment_row(-l * t[j + 1])
        # constraint rows: d^2/dt^2 of gap = 0,
        # gap = r_{j+1} - l t_{j+1} - r_j - l t_j, d^2 t/dt^2 = ddtheta n - dtheta^2 t
        row = nq + 2 * j
        A[row : row + 2, hi : hi + 2] = np.eye(2)
        A[row : row + 2, hi + 2] = -l * nn[j + 1]
        A[row : row + 2, lo : lo + 2] = -np.eye(2)
        A[row : row + 2, lo + 2] = -l * nn[j]
        b[row : row + 2] = -(l * dtheta[j + 1] ** 2 * t[j + 1] + l * dtheta[j] ** 2 * t[j])
    sol = np.linalg.solve(A, b)
    return sol[:nq].reshape(n, 3), sol[nq:].reshape(n - 1, 2)


def reference_accelerations(params, x, u, current_added_mass="kelasidi"):
    """(ddtheta (n,), ddp (2,)) of the reference model."""
    acc, _ = reference_solve(params, x, u, current_added_mass)
    return acc[:, 2].copy(), acc[:, :2].mean(axis=0)


def reference_rhs(params, x, u, current_added_mass="kelasidi"):
    """dx/dt (2n+4,) of the reference model in the project's state convention."""
    n = params.n_links
    x = np.asarray(x, dtype=float)
    _split(params, x)
    ddtheta, ddp = reference_accelerations(params, x, u, current_added_mass)
    return np.concatenate([x[n + 2 :], ddtheta, ddp])


def kinetic_energy(params, x, include_added_mass=True):
    """Kinetic energy as defined by the FullModel API (see tests/models/test_full_model.py)."""
    P = params
    theta, _, dtheta, _ = _split(P, x)
    _, vel = link_kinematics(P, x)
    ke = 0.5 * P.mass * np.sum(vel**2) + 0.5 * P.inertia * np.sum(dtheta**2)
    if include_added_mass:
        vr = vel - np.asarray(P.current)
        vt = np.cos(theta) * vr[:, 0] + np.sin(theta) * vr[:, 1]
        vn = -np.sin(theta) * vr[:, 0] + np.cos(theta) * vr[:, 1]
        ke += 0.5 * np.sum(P.mu_t * vt**2 + P.mu_n * vn**2) + 0.5 * P.lambda1 * np.sum(dtheta**2)
    return float(ke)


def hydrodynamic_power(params, x):
    """Power of the drag forces and fluid torques (no added mass), sum v_i.f_i + dtheta_i tau_i."""
    theta, _, dtheta, _ = _split(params, x)
    _, vel = link_kinematics(params, x)
    _, _, f_drag, tau = fluid_forces(params, theta, vel, dtheta, "invariant")
    return float(np.sum(vel * f_drag) + np.sum(dtheta * tau))


def angular_momentum(params, x):
    """Angular momentum of the rigid links (no added mass) about the origin."""
    _, _, dtheta, _ = _split(params, x)
    pos, vel = link_kinematics(params, x)
    return float(
        params.mass * np.sum(pos[:, 0] * vel[:, 1] - pos[:, 1] * vel[:, 0])
        + params.inertia * np.sum(dtheta)
    )


class ReferenceModel:
    """The reference formulation behind the FullModel API (so that the physics tests can be
    run against it: ``UWSNAKE_TEST_MODEL=reference``). Slow; tests only."""

    def __init__(self, params, current_added_mass="kelasidi"):
        if current_added_mass not in VARIANTS:
            raise ValueError(f"current_added_mass={current_added_mass!r} not in {VARIANTS}")
        self.params = params
        self.current_added_mass = current_added_mass
        self.n_links = params.n_links
        self.state_size = 2 * params.n_links + 4

    def _x(self, x):
        x = np.asarray(x, dtype=float)
        if x.shape != (self.state_size,):
            raise ValueError(f"x has shape {x.shape}, expected ({self.state_size},)")
        if not np.all(np.isfinite(x)):
            raise ValueError("x contains non-finite values")
        return x

    def _u(self, u):
        u = np.asarray(u, dtype=float)
        if u.shape != (self.n_links - 1,):
            raise ValueError(f"u has shape {u.shape}, expected ({self.n_links - 1},)")
        if not np.all(np.isfinite(u)):
            raise ValueError("u contains non-finite values")
        return u

    def rhs(self, t, x, u):
        return reference_rhs(self.params, self._x(x), self._u(u), self.current_added_mass)

    def accelerations(self, x, u):
        return reference_accelerations(
            self.params, self._x(x), self._u(u), self.current_added_mass
        )

    def joint_angles(self, x):
        th = self._x(x)[: self.n_links]
        return th[:-1] - th[1:]

    def heading(self, x):
        return float(np.mean(self._x(x)[: self.n_links]))

    def link_positions(self, x):
        return link_kinematics(self.params, self._x(x))[0]

    def link_velocities(self, x):
        return link_kinematics(self.params, self._x(x))[1]

    def link_endpoints(self, x):
        return link_endpoints(self.params, self._x(x))

    def cm_velocity(self, x):
        return self._x(x)[-2:].copy()

    def kinetic_energy(self, x, include_added_mass=True):
        return kinetic_energy(self.params, self._x(x), include_added_mass)

    def hydrodynamic_power(self, x):
        return hydrodynamic_power(self.params, self._x(x))
