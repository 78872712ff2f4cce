"""Physics tests of the full nonlinear model ``uwsnake.FullModel``.

The model is checked against an independent maximal-coordinate formulation
(tests/oracles/reference_model.py: per-link Newton-Euler + joint constraint forces, one KKT solve)
and
against conservation laws, power balances, symmetries, exact solutions and the convergence
order of RK4. Conventions and the fluid model: shared/paper-notes.md.

``UWSNAKE_TEST_MODEL=reference`` runs the same tests against the reference model itself (used to
validate the reference and the tests while FullModel did not exist).

All randomness is seeded numpy (deterministic).
"""

from __future__ import annotations

import functools
import math
import os
import pathlib
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from uwsnake.params import SnakeParams

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "oracles"))
import reference_model as ref  # noqa: E402

if os.environ.get("UWSNAKE_TEST_MODEL", "") == "reference":
    ModelClass = ref.ReferenceModel
else:
    from uwsnake import FullModel as ModelClass

NS = (2, 3, 5, 9)
VARIANTS = ("kelasidi", "invariant")
PAPER = SnakeParams.paper()


# --------------------------------------------------------------------------------------------
# helpers


@functools.cache
def make_model(params, variant="kelasidi"):
    return ModelClass(params, current_added_mass=variant)


def random_params(rng, n, *, current=True, mu_t=None):
    """Coefficients scattered around the paper's (mu_t > 0 unless given)."""
    length = 0.125 * rng.uniform(0.7, 1.4)
    half = length / 2
    c_n = 9.375 * rng.uniform(0.5, 2.0)
    c_n2 = c_n * rng.uniform(0.5, 2.0)
    mu_n = 0.5522 * rng.uniform(0.5, 2.0)
    return SnakeParams(
        n_links=n,
        link_length=length,
        mass=0.75 * rng.uniform(0.7, 1.4),
        c_t=0.2209 * rng.uniform(0.5, 2.0),
        c_n=c_n,
        c_t2=0.2209 * rng.uniform(0.5, 2.0),
        c_n2=c_n2,
        mu_t=float(rng.uniform(0.05, 0.4)) if mu_t is None else mu_t,
        mu_n=mu_n,
        lambda1=mu_n * half**2 / 3 * rng.uniform(0.5, 2.0),
        lambda2=c_n * half**2 / 3 * rng.uniform(0.5, 2.0),
        lambda3=c_n2 * half**3 / 4 * rng.uniform(0.5, 2.0),
        current=tuple(rng.uniform(-0.3, 0.3, 2)) if current else (0.0, 0.0),
    )


def fluid_off(params):
    return params.replace(
        c_t=0.0,
        c_n=0.0,
        c_t2=0.0,
        c_n2=0.0,
        mu_t=0.0,
        mu_n=0.0,
        lambda1=0.0,
        lambda2=0.0,
        lambda3=0.0,
        current=(0.0, 0.0),
    )


def random_state(rng, n):
    return np.concatenate(
        [
            rng.uniform(-np.pi, np.pi, n),
            rng.uniform(-1.0, 1.0, 2),
            rng.normal(0.0, 1.0, n),
            rng.normal(0.0, 0.3, 2),
        ]
    )


def random_u(rng, n):
    return rng.normal(0.0, 1.0, n - 1)


def rel_err(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))


def frames(theta):
    t = np.column_stack([np.cos(theta), np.sin(theta)])
    nn = np.column_stack([-np.sin(theta), np.cos(theta)])
    return t, nn


def energy_rate(params, x, ddtheta, ddp):
    """Exact d/dt of the kinetic energy (incl. added mass) by the chain rule.

    Returns (dKE/dt, extra) where extra = 0.5 sum v_ri^T dM_i/dt v_ri
    = sum dtheta_i (mu_t - mu_n) v_t v_n is the part due to the rotating added-mass matrix.
    """
    n = params.n_links
    theta, dtheta = x[:n], x[n + 2 : 2 * n + 2]
    _, vel = ref.link_kinematics(params, x)
    acc = ref.link_accelerations(params, x, ddtheta, ddp)
    t, nn = frames(theta)
    vr = vel - np.asarray(params.current)
    vt, vn = np.sum(t * vr, 1), np.sum(nn * vr, 1)
    at, an = np.sum(t * acc, 1), np.sum(nn * acc, 1)
    rigid = params.mass * np.sum(vel * acc) + params.inertia * np.sum(dtheta * ddtheta)
    added = np.sum(params.mu_t * vt * at + params.mu_n * vn * an) + params.lambda1 * np.sum(
        dtheta * ddtheta
    )
    extra = np.sum(dtheta * (params.mu_t - params.mu_n) * vt * vn)
    return float(rigid + added + extra), float(extra)


def rk4(f, x0, h, steps):
    x = np.array(x0, float)
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


# --------------------------------------------------------------------------------------------
# 0. the reference model itself (independent of FullModel)


@pytest.mark.parametrize("n", NS)
def test_reference_constraints_hold(n):
    """Link kinematics satisfy the joints; the KKT accelerations are those of the reduced
    accelerations (d^2/dt^2 of every joint gap is zero), checked also by finite differences."""
    rng = np.random.default_rng(100 + n)
    for variant in VARIANTS:
        for _ in range(5):
            P = random_params(rng, n)
            x, u = random_state(rng, n), random_u(rng, n)
            pos, vel = ref.link_kinematics(P, x)
            th, dth = x[:n], x[n + 2 : 2 * n + 2]
            q = np.column_stack([pos, th])
            assert np.max(np.abs(ref.joint_gaps(P, q))) < 1e-14
            np.testing.assert_allclose(pos.mean(0), x[n : n + 2], atol=1e-14)
            acc, _ = ref.reference_solve(P, x, u, variant)
            dd_th, dd_p = ref.reference_accelerations(P, x, u, variant)
            np.testing.assert_allclose(
                acc[:, :2],
                ref.link_accelerations(P, x, dd_th, dd_p),
                atol=1e-10 * np.abs(acc).max(),
            )
            qd = np.column_stack([vel, dth])
            # gaps along q(s) = q + s qd + s^2/2 qdd: first and second derivative vanish at 0
            hs = 1e-4
            g = [ref.joint_gaps(P, q + s * qd + 0.5 * s * s * acc) for s in (-hs, 0.0, hs)]
            d1 = (g[2] - g[0]) / (2 * hs)
            d2 = (g[2] - 2 * g[1] + g[0]) / hs**2
            scale = P.half_length * (np.abs(dth).max() + np.abs(acc).max()) + 1.0
            assert np.max(np.abs(d1)) < 1e-7 * scale
            assert np.max(np.abs(d2)) < 1e-4 * scale


def test_reference_fluid_force_matches_notes_matrix_form():
    """The Kelasidi added-mass force equals the matrix form printed in paper-notes (mu_t = 0)."""
    rng = np.random.default_rng(7)
    n = 5
    P = random_params(rng, n, mu_t=0.0).replace(c_t=0.0, c_n=0.0, c_t2=0.0, c_n2=0.0)
    th, dth = rng.uniform(-np.pi, np.pi, n), rng.normal(size=n)
    vel = rng.normal(size=(n, 2))
    f, _, _, _ = ref.fluid_forces(P, th, vel, dth, "kelasidi")
    S, C = np.sin(th), np.cos(th)
    Vx, Vy = P.current
    mu = P.mu_n
    fx = -(-mu * S * C * Vx - mu * S**2 * Vy) * dth
    fy = -(mu * C**2 * Vx + mu * S * C * Vy) * dth
    np.testing.assert_allclose(f, np.column_stack([fx, fy]), atol=1e-14)
    f_inv, _, _, _ = ref.fluid_forces(P, th, vel, dth, "invariant")
    np.testing.assert_allclose(f_inv, 0.0, atol=0.0)


@pytest.mark.parametrize("n", NS)
def test_reference_conservation_without_fluid(n):
    rng = np.random.default_rng(200 + n)
    P = fluid_off(random_params(rng, n))
    for _ in range(5):
        x, u = random_state(rng, n), random_u(rng, n)
        dd_th, dd_p = ref.reference_accelerations(P, x, u)
        acc_scale = np.abs(dd_th).max() * P.half_length
        assert np.linalg.norm(dd_p) < 1e-12 * acc_scale
        pos, vel = ref.link_kinematics(P, x)
        acc = ref.link_accelerations(P, x, dd_th, dd_p)
        dL = P.mass * np.sum(pos[:, 0] * acc[:, 1] - pos[:, 1] * acc[:, 0]) + P.inertia * np.sum(
            dd_th
        )
        assert abs(dL) < 1e-11 * P.inertia * np.abs(dd_th).sum() * 10
        dke, _ = energy_rate(P, x, dd_th, dd_p)
        power = u @ (x[n + 2 : 2 * n + 1] - x[n + 3 : 2 * n + 2])
        assert abs(dke - power) < 1e-10 * (abs(power) + np.abs(u).sum())


def test_reference_energy_trajectory_without_fluid():
    rng = np.random.default_rng(3)
    n = 3
    P = fluid_off(random_params(rng, n))
    x0 = random_state(rng, n)
    sol = solve_ivp(
        lambda t, x: ref.reference_rhs(P, x, np.zeros(n - 1)),
        (0, 2),
        x0,
        rtol=1e-10,
        atol=1e-12,
        method="DOP853",
    )
    e0, e1 = ref.kinetic_energy(P, sol.y[:, 0]), ref.kinetic_energy(P, sol.y[:, -1])
    assert abs(e1 - e0) < 1e-7 * e0
    L0, L1 = ref.angular_momentum(P, sol.y[:, 0]), ref.angular_momentum(P, sol.y[:, -1])
    assert abs(L1 - L0) < 1e-7 * (abs(L0) + P.inertia)


@pytest.mark.parametrize("n", NS)
def test_reference_power_balance_with_fluid(n):
    rng = np.random.default_rng(300 + n)
    for mu_t in (None, "equal"):
        P = random_params(rng, n, current=False)
        if mu_t == "equal":
            P = P.replace(mu_t=P.mu_n)
        for _ in range(5):
            x, u = random_state(rng, n), random_u(rng, n)
            dd_th, dd_p = ref.reference_accelerations(P, x, u)
            dke, extra = energy_rate(P, x, dd_th, dd_p)
            dphi = x[n + 2 : 2 * n + 1] - x[n + 3 : 2 * n + 2]
            hp = ref.hydrodynamic_power(P, x)
            rhs = u @ dphi + hp + extra
            assert abs(dke - rhs) < 1e-9 * (abs(u @ dphi) + abs(hp) + abs(extra))
            if mu_t == "equal":
                assert extra == 0.0


# --------------------------------------------------------------------------------------------
# 1. agreement with the reference formulation


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("n", NS)
def test_rhs_agrees_with_reference(n, variant):
    rng = np.random.default_rng(1000 + 10 * n + VARIANTS.index(variant))
    worst = 0.0
    for _ in range(8):
        P = random_params(rng, n)
        model = make_model(P, variant)
        assert model.n_links == n and model.state_size == 2 * n + 4
        for _ in range(4):
            x, u = random_state(rng, n), random_u(rng, n)
            dx_ref = ref.reference_rhs(P, x, u, variant)
            dx = np.asarray(model.rhs(0.3, x, u))
            assert dx.shape == (2 * n + 4,)
            worst = max(worst, rel_err(dx, dx_ref))
            assert rel_err(dx, dx_ref) < 1e-8, (P, x, u)
            # ddp is the mean of the link accelerations: judge it on their scale
            acc, _ = ref.reference_solve(P, x, u, variant)
            dd_th, dd_p = model.accelerations(x, u)
            np.testing.assert_allclose(
                dd_th, dx_ref[n + 2 : 2 * n + 2], atol=1e-8 * np.linalg.norm(dx_ref)
            )
            assert (
                np.linalg.norm(np.asarray(dd_p) - dx_ref[-2:]) <= 1e-8 * np.abs(acc[:, :2]).max()
            )
    print(f"max relative discrepancy n={n} {variant}: {worst:.2e}")


@pytest.mark.parametrize("n", NS)
def test_variants_differ_only_by_the_rotating_current_term(n):
    """Kelasidi minus invariant is exactly the dtheta*V_c term; they coincide without current
    or without rotation."""
    rng = np.random.default_rng(1100 + n)
    P = random_params(rng, n)
    mk, mi = make_model(P, "kelasidi"), make_model(P, "invariant")
    x, u = random_state(rng, n), random_u(rng, n)
    assert rel_err(mk.rhs(0, x, u), mi.rhs(0, x, u)) > 1e-6
    x[n + 2 : 2 * n + 2] = 0.0
    assert rel_err(mk.rhs(0, x, u), mi.rhs(0, x, u)) < 1e-12
    P0 = P.replace(current=(0.0, 0.0))
    x = random_state(rng, n)
    assert (
        rel_err(make_model(P0, "kelasidi").rhs(0, x, u), make_model(P0, "invariant").rhs(0, x, u))
        < 1e-12
    )


@pytest.mark.parametrize("n", NS)
def test_kinematic_outputs_agree_with_reference(n):
    rng = np.random.default_rng(1200 + n)
    P = random_params(rng, n)
    model = make_model(P)
    for _ in range(5):
        x = random_state(rng, n)
        pos, vel = ref.link_kinematics(P, x)
        np.testing.assert_allclose(model.joint_angles(x), x[: n - 1] - x[1:n], atol=1e-15)
        assert model.heading(x) == pytest.approx(np.mean(x[:n]), abs=1e-15)
        np.testing.assert_allclose(model.link_positions(x), pos, atol=1e-13)
        np.testing.assert_allclose(model.link_velocities(x), vel, atol=1e-13)
        np.testing.assert_allclose(model.link_endpoints(x), ref.link_endpoints(P, x), atol=1e-13)
        np.testing.assert_allclose(model.cm_velocity(x), x[-2:], atol=1e-15)
        for inc in (True, False):
            assert model.kinetic_energy(x, include_added_mass=inc) == pytest.approx(
                ref.kinetic_energy(P, x, inc), rel=1e-12
            )
        assert model.hydrodynamic_power(x) == pytest.approx(
            ref.hydrodynamic_power(P, x), rel=1e-12
        )
    # endpoints: consecutive points are 2l apart along t_i, link CMs are midpoints
    ends = model.link_endpoints(x)
    t, _ = frames(x[:n])
    np.testing.assert_allclose(np.diff(ends, axis=0), P.link_length * t, atol=1e-13)
    np.testing.assert_allclose(0.5 * (ends[1:] + ends[:-1]), model.link_positions(x), atol=1e-13)


# --------------------------------------------------------------------------------------------
# 2. no fluid: momentum, angular momentum, energy


@pytest.mark.parametrize("n", NS)
def test_no_fluid_momenta_and_power(n):
    rng = np.random.default_rng(2000 + n)
    P = fluid_off(random_params(rng, n))
    model = make_model(P)
    for _ in range(10):
        x, u = random_state(rng, n), random_u(rng, n)
        dd_th, dd_p = (np.asarray(a) for a in model.accelerations(x, u))
        acc = ref.link_accelerations(P, x, dd_th, dd_p)
        acc_scale = np.abs(acc).max()
        # d/dt sum m v_i = n m ddp = 0
        assert np.linalg.norm(dd_p) < 1e-11 * acc_scale
        # d/dt of the angular momentum about the origin = 0
        pos = np.asarray(model.link_positions(x))
        dL = P.mass * np.sum(pos[:, 0] * acc[:, 1] - pos[:, 1] * acc[:, 0]) + P.inertia * np.sum(
            dd_th
        )
        dL_scale = P.mass * np.sum(np.abs(pos) * np.abs(acc)) + P.inertia * np.abs(dd_th).sum()
        assert abs(dL) < 1e-11 * dL_scale
        # instantaneous power balance dKE/dt = u . dphi
        dke, extra = energy_rate(P, x, dd_th, dd_p)
        assert extra == 0.0
        dphi = x[n + 2 : 2 * n + 1] - x[n + 3 : 2 * n + 2]
        power = float(u @ dphi)
        assert abs(dke - power) < 1e-10 * (abs(power) + np.sum(np.abs(u * dphi)) + 1e-12)


@pytest.mark.parametrize("n", NS)
def test_no_fluid_energy_conserved_along_trajectory(n):
    rng = np.random.default_rng(2100 + n)
    P = fluid_off(random_params(rng, n))
    model = make_model(P)
    x0 = random_state(rng, n)
    u0 = np.zeros(n - 1)
    sol = solve_ivp(
        lambda t, x: model.rhs(t, x, u0),
        (0.0, 3.0),
        x0,
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        dense_output=True,
    )
    assert sol.success
    e = np.array([model.kinetic_energy(sol.sol(t)) for t in np.linspace(0, 3, 31)])
    assert np.max(np.abs(e - e[0])) < 1e-7 * e[0]
    L = np.array([ref.angular_momentum(P, sol.sol(t)) for t in np.linspace(0, 3, 31)])
    assert np.max(np.abs(L - L[0])) < 1e-7 * (abs(L[0]) + P.inertia * np.abs(x0[n + 2 :]).sum())
    # linear momentum: the CM moves uniformly
    np.testing.assert_allclose(sol.y[n : n + 2, -1], x0[n : n + 2] + 3.0 * x0[-2:], atol=1e-8)


# --------------------------------------------------------------------------------------------
# 3. with fluid, no current: power balance and dissipation


@pytest.mark.parametrize("n", NS)
def test_power_balance_with_fluid(n):
    rng = np.random.default_rng(3000 + n)
    for case in ("mu_t != mu_n", "mu_t == mu_n"):
        P = random_params(rng, n, current=False)
        if case == "mu_t == mu_n":
            P = P.replace(mu_t=P.mu_n)
        for variant in VARIANTS:
            model = make_model(P, variant)
            for _ in range(5):
                x, u = random_state(rng, n), random_u(rng, n)
                dd_th, dd_p = (np.asarray(a) for a in model.accelerations(x, u))
                dke, extra = energy_rate(P, x, dd_th, dd_p)
                dphi = x[n + 2 : 2 * n + 1] - x[n + 3 : 2 * n + 2]
                hp = model.hydrodynamic_power(x)
                assert hp <= 0.0
                if case == "mu_t == mu_n":
                    assert extra == 0.0
                    target = u @ dphi + hp
                else:
                    assert abs(extra) > 0.0
                    target = u @ dphi + hp + extra
                scale = abs(u @ dphi) + abs(hp) + abs(extra)
                assert abs(dke - target) < 1e-9 * scale, (case, variant, dke, target)


@pytest.mark.parametrize("n", NS)
def test_hydrodynamic_power_nonpositive(n):
    rng = np.random.default_rng(3100 + n)
    P = random_params(rng, n, current=False)
    model = make_model(P)
    hp = [model.hydrodynamic_power(random_state(rng, n)) for _ in range(50)]
    assert max(hp) <= 0.0 and min(hp) < 0.0
    # exact dissipation form, also at speeds where the quadratic drag dominates:
    # P = -sum(c_t v_t^2 + c_t2 |v_t|^3 + c_n v_n^2 + c_n2 |v_n|^3 + l2 w^2 + l3 |w|^3)
    for scale in (1.0, 10.0):
        for _ in range(10):
            x = random_state(rng, n)
            x[n + 2 :] *= scale
            _, vel = ref.link_kinematics(P, x)
            t, nn = frames(x[:n])
            vt, vn, w = np.sum(t * vel, 1), np.sum(nn * vel, 1), x[n + 2 : 2 * n + 2]
            expected = -np.sum(
                P.c_t * vt**2
                + P.c_t2 * np.abs(vt) ** 3
                + P.c_n * vn**2
                + P.c_n2 * np.abs(vn) ** 3
                + P.lambda2 * w**2
                + P.lambda3 * np.abs(w) ** 3
            )
            assert model.hydrodynamic_power(x) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("equal_added_mass", (False, True))
def test_energy_decays_without_torque(equal_added_mass):
    P = PAPER.replace(mu_t=PAPER.mu_n) if equal_added_mass else PAPER
    n = P.n_links
    model = make_model(P)
    rng = np.random.default_rng(3200 + equal_added_mass)
    x0 = random_state(rng, n)
    u0 = np.zeros(n - 1)
    sol = solve_ivp(
        lambda t, x: model.rhs(t, x, u0),
        (0.0, 3.0),
        x0,
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        dense_output=True,
    )
    assert sol.success
    e = np.array([model.kinetic_energy(sol.sol(t)) for t in np.linspace(0, 3, 301)])
    assert e[-1] < e[0]
    assert e[-1] < 0.5 * e[0]
    if equal_added_mass:
        assert np.all(np.diff(e) <= 1e-10 * e[0])


# --------------------------------------------------------------------------------------------
# 4. invariance under rigid motions (no current)


def rot(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("n", NS)
def test_rotation_translation_invariance(n, variant):
    rng = np.random.default_rng(4000 + n)
    P = random_params(rng, n, current=False)
    model = make_model(P, variant)
    for _ in range(5):
        x, u = random_state(rng, n), random_u(rng, n)
        alpha = rng.uniform(-np.pi, np.pi)
        R = rot(alpha)
        y = x.copy()
        y[:n] += alpha
        y[n : n + 2] = R @ x[n : n + 2] + rng.uniform(-5, 5, 2)
        y[-2:] = R @ x[-2:]
        a_th, a_p = (np.asarray(a) for a in model.accelerations(x, u))
        b_th, b_p = (np.asarray(a) for a in model.accelerations(y, u))
        scale = np.linalg.norm(a_th) + np.linalg.norm(a_p)
        assert np.linalg.norm(b_th - a_th) < 1e-10 * scale
        assert np.linalg.norm(b_p - R @ a_p) < 1e-10 * scale


@pytest.mark.parametrize("variant", VARIANTS)
def test_rotation_invariance_with_rotated_current(variant):
    """Rotating the robot and the current together rotates the accelerations (both variants)."""
    rng = np.random.default_rng(4100)
    n = 5
    P = random_params(rng, n)
    x, u = random_state(rng, n), random_u(rng, n)
    alpha = 1.1
    R = rot(alpha)
    Q = P.replace(current=tuple(R @ np.asarray(P.current)))
    y = x.copy()
    y[:n] += alpha
    y[n : n + 2] = R @ x[n : n + 2]
    y[-2:] = R @ x[-2:]
    a_th, a_p = (np.asarray(a) for a in make_model(P, variant).accelerations(x, u))
    b_th, b_p = (np.asarray(a) for a in make_model(Q, variant).accelerations(y, u))
    scale = np.linalg.norm(a_th) + np.linalg.norm(a_p)
    assert np.linalg.norm(b_th - a_th) < 1e-10 * scale
    assert np.linalg.norm(b_p - R @ a_p) < 1e-10 * scale


def test_invariant_variant_is_galilean():
    """'invariant': a robot in a uniform current V_c behaves as in still water seen from the
    drifting frame; 'kelasidi' does not (when the links rotate)."""
    rng = np.random.default_rng(4200)
    n = 5
    P = random_params(rng, n)
    P0 = P.replace(current=(0.0, 0.0))
    x, u = random_state(rng, n), random_u(rng, n)
    y = x.copy()
    y[-2:] += np.asarray(P.current)
    still = np.asarray(make_model(P0, "invariant").rhs(0, x, u))[n + 2 :]
    assert rel_err(np.asarray(make_model(P, "invariant").rhs(0, y, u))[n + 2 :], still) < 1e-10
    assert rel_err(np.asarray(make_model(P, "kelasidi").rhs(0, y, u))[n + 2 :], still) > 1e-6


# --------------------------------------------------------------------------------------------
# 5. RK4 convergence order


@pytest.mark.parametrize("n", (3, 5, 9))
def test_rk4_convergence_order(n):
    """Order 4 +- 0.3 with the model's rhs (1 s, constant torque, h = 0.02, 0.01, 0.005,
    errors against RK4 with h/32). The quadratic drag v|v| is only C^1 (its second derivative
    jumps where a relative velocity component changes sign), which caps the global order of RK4
    at 3 when a sign change occurs; the test therefore uses the smooth model
    (c_t2 = c_n2 = lambda3 = 0)."""
    rng = np.random.default_rng(5100 + n)
    P = random_params(rng, n).replace(c_t2=0.0, c_n2=0.0, lambda3=0.0)
    model = make_model(P)
    x0, u = random_state(rng, n), 0.05 * random_u(rng, n)
    f = lambda x: np.asarray(model.rhs(0.0, x, u))  # noqa: E731
    h = 0.02
    fine = rk4(f, x0, h / 32, 32 * 50)
    errs = [np.linalg.norm(rk4(f, x0, h / k, 50 * k) - fine) for k in (1, 2, 4)]
    orders = [math.log2(errs[0] / errs[1]), math.log2(errs[1] / errs[2])]
    assert all(abs(p - 4.0) < 0.3 for p in orders), (errs, orders)


# --------------------------------------------------------------------------------------------
# 6. exact solution: a straight robot drifting along / across its axis, linear drag only


@pytest.mark.parametrize("direction", ("tangential", "normal"))
@pytest.mark.parametrize("n", NS)
def test_straight_robot_drift_decay(n, direction):
    """All links aligned, no rotation, u = 0, linear drag: no joint forces act and
    n (m + mu) dv/dt = -n c v, so the CM velocity decays as exp(-n c t / (n m + n mu)) with
    (c, mu) = (c_t, mu_t) along the axis and (c_n, mu_n) across it; theta stays constant."""
    rng = np.random.default_rng(6000 + n)
    P = random_params(rng, n, current=False).replace(c_t2=0.0, c_n2=0.0)
    theta0 = rng.uniform(-np.pi, np.pi)
    t_hat = np.array([math.cos(theta0), math.sin(theta0)])
    n_hat = np.array([-t_hat[1], t_hat[0]])
    e_dir, c, mu = {
        "tangential": (t_hat, P.c_t, P.mu_t),
        "normal": (n_hat, P.c_n, P.mu_n),
    }[direction]
    v0 = 0.4
    x0 = np.concatenate([np.full(n, theta0), [0.2, -0.1], np.zeros(n), v0 * e_dir])
    k = n * c / (n * P.mass + n * mu)
    for model in (make_model(P), ref.ReferenceModel(P)):
        dd_th, dd_p = (np.asarray(a) for a in model.accelerations(x0, np.zeros(n - 1)))
        np.testing.assert_allclose(dd_th, 0.0, atol=1e-12)
        np.testing.assert_allclose(dd_p, -k * v0 * e_dir, rtol=1e-12, atol=1e-14)
    model = make_model(P)
    T = 3.0 / k if direction == "tangential" else 0.5
    sol = solve_ivp(
        lambda t, x: model.rhs(t, x, np.zeros(n - 1)),
        (0.0, T),
        x0,
        method="DOP853",
        rtol=1e-11,
        atol=1e-13,
    )
    xe = sol.y[:, -1]
    v_exact = v0 * math.exp(-k * T) * e_dir
    p_exact = x0[n : n + 2] + v0 / k * (1 - math.exp(-k * T)) * e_dir
    np.testing.assert_allclose(xe[-2:], v_exact, rtol=1e-7, atol=1e-10)
    np.testing.assert_allclose(xe[n : n + 2], p_exact, rtol=1e-7, atol=1e-10)
    np.testing.assert_allclose(xe[:n], theta0, atol=1e-9)


# --------------------------------------------------------------------------------------------
# 7. bad input


@pytest.mark.parametrize("n", (2, 5))
def test_bad_input_raises_value_error_naming_argument(n):
    model = make_model(PAPER.replace(n_links=n))
    rng = np.random.default_rng(7000 + n)
    x, u = random_state(rng, n), random_u(rng, n)
    bad_x = [np.zeros(2 * n + 3), np.zeros(2 * n + 5), np.zeros((2 * n + 4, 1)), np.zeros((1,))]
    for val in (np.nan, np.inf, -np.inf):
        xb = x.copy()
        xb[n + 1] = val
        bad_x.append(xb)
    bad_u = [np.zeros(n), np.zeros(n - 2), np.zeros((n - 1, 1)), np.zeros((n - 1, 2))]
    for val in (np.nan, np.inf):
        ub = u.copy()
        ub[-1] = val
        bad_u.append(ub)
    for xb in bad_x:
        with pytest.raises(ValueError, match=r"\bx\b"):
            model.rhs(0.0, xb, u)
        with pytest.raises(ValueError, match=r"\bx\b"):
            model.accelerations(xb, u)
    for ub in bad_u:
        with pytest.raises(ValueError, match=r"\bu\b"):
            model.rhs(0.0, x, ub)
        with pytest.raises(ValueError, match=r"\bu\b"):
            model.accelerations(x, ub)
    # the good input still works
    assert np.all(np.isfinite(model.rhs(0.0, x, u)))
