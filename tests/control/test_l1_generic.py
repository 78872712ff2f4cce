"""Generic L1 adaptive controller and low-pass filters, on plants that are not snakes.

Every plant here is linear and integrated exactly (one matrix exponential per sample period,
with the held control and an exosystem for the disturbance), so the checks measure the
controller, not an integrator.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from uwsnake.control.filters import LowPassFilter, zoh_discretize
from uwsnake.control.l1 import L1AdaptiveController

PAPER_FILTER = ([75.0], [1.0, 20.0, 75.0])  # paper Sec. 4: 75 / ((s + 5)(s + 15))


def second_order(wc: float) -> tuple[list[float], list[float]]:
    """Critically damped filter wc^2 / (s + wc)^2."""
    return [wc * wc], [1.0, 2.0 * wc, wc * wc]


def companion(poles) -> np.ndarray:
    """Controllable canonical A with the given poles."""
    den = np.real(np.poly(poles))
    n = den.size - 1
    a = np.zeros((n, n))
    a[:-1, 1:] = np.eye(n - 1)
    a[-1] = -den[:0:-1]
    return a


def mechanical(a21, a22, b2):
    """A_m = [[0, I], [-A21, -A22]], b_m = [0; B2], c = [I, 0]."""
    m = b2.shape[0]
    z, eye = np.zeros((m, m)), np.eye(m)
    return np.block([[z, eye], [-a21, -a22]]), np.vstack([z, b2]), np.hstack([eye, z])


def siso2():
    return np.array([[0.0, 1.0], [-4.0, -3.0]]), np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]])


def siso2_rho1():
    a, b, _ = siso2()
    return a, b, np.array([[2.0, 1.0]])  # c b != 0, zero at s = -2


def siso3_zero(zero=-2.0):
    # H(s) = (s - zero) / ((s + 1)(s + 3)(s + 4)): relative degree 2, one zero
    return companion([-1, -3, -4]), np.array([[0.0], [0.0], [1.0]]), np.array([[-zero, 1.0, 0.0]])


def mimo4():
    a21 = np.array([[4.0, 1.0], [0.5, 3.0]])
    a22 = np.array([[3.0, 0.4], [-0.2, 2.5]])
    b2 = np.array([[1.0, 0.3], [0.2, 2.0]])
    return mechanical(a21, a22, b2)


def random_mechanical(m=5, seed=1):
    rng = np.random.default_rng(seed)
    q, p = rng.normal(size=(m, m)), rng.normal(size=(m, m))
    return mechanical(q @ q.T + np.eye(m), p @ p.T + np.eye(m), rng.normal(size=(m, m)))


def mimo5_zero_dynamics():
    # N = 5, M = 2, c b = 0: relative degree 2 and one zero-dynamics state
    rng = np.random.default_rng(3)
    a = rng.normal(size=(5, 5)) - 3.0 * np.eye(5)
    b = rng.normal(size=(5, 2))
    return a, b, scipy.linalg.null_space(b.T).T[:2]


def decoupled16(w=3.0, zeta=0.8):
    # paper-notes' decoupled design: every pole 8-fold repeated, c b_m = 0, dense B2 (J1^-1-like)
    rng = np.random.default_rng(5)
    q = rng.normal(size=(8, 8))
    eye = np.eye(8)
    return mechanical(w * w * eye, 2.0 * zeta * w * eye, np.linalg.inv(q @ q.T + eye))


SYSTEMS = {
    "siso2": siso2,
    "siso2_rho1": siso2_rho1,
    "siso3_zero": siso3_zero,
    "mimo4": mimo4,
    "random_mechanical": random_mechanical,
    "mimo5_zero_dynamics": mimo5_zero_dynamics,
    "decoupled16": decoupled16,
}


def direct_unmatched(a, b_m, b_um, c, c2: LowPassFilter, w: float) -> np.ndarray:
    """C2(jw) inv(c (jwI - A)^-1 b_m) c (jwI - A)^-1 b_um, evaluated directly."""
    s = 1j * w
    res = np.linalg.solve(s * np.eye(a.shape[0]) - a, np.hstack([b_m, b_um]))
    h_m, h_um = c @ res[:, : b_m.shape[1]], c @ res[:, b_m.shape[1] :]
    return np.polyval(c2.num, s) / np.polyval(c2.den, s) * np.linalg.solve(h_m, h_um)


class ExactPlant:
    """x' = A x + b_m u + W e, e' = S e (disturbance exosystem), exact ZOH per sample."""

    def __init__(self, a, b_m, ts, s, w, e0):
        n, m, ne = a.shape[0], b_m.shape[1], s.shape[0]
        aug = np.zeros((n + ne + m, n + ne + m))
        aug[:n, :n], aug[:n, n : n + ne], aug[:n, n + ne :] = a, w, b_m
        aug[n : n + ne, n : n + ne] = s
        self.step_matrix = scipy.linalg.expm(aug * ts)
        self.n, self.ne = n, ne
        self.z = np.concatenate([np.zeros(n), e0, np.zeros(m)])

    @property
    def x(self):
        return self.z[: self.n].copy()

    def step(self, u):
        self.z[self.n + self.ne :] = u
        self.z = self.step_matrix @ self.z


def constant_plant(a, b_m, ts, disturbance):
    return ExactPlant(a, b_m, ts, np.zeros((1, 1)), disturbance.reshape(-1, 1), np.ones(1))


def run(ctrl, plant, r, steps, adaptive=True):
    ys, us, sig = [], [], []
    ctrl.reset(plant.x)
    for _ in range(steps):
        x = plant.x
        u = ctrl.update(x, r) if adaptive else ctrl.K_g @ r
        ys.append(ctrl.c @ x)
        us.append(u)
        sig.append(np.concatenate(ctrl.sigma_hat))
        plant.step(u)
    return np.array(ys), np.array(us), np.array(sig)


# ------------------------------------------------------------------ filters
def test_low_pass_filter_properties_and_realisation():
    f = LowPassFilter(control.tf([1.5, 6.0], [1.0, 6.0, 11.0, 6.0]), name="C")
    assert (f.order, f.relative_degree) == (3, 2)
    assert f.dc_gain == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(np.sort(f.poles.real), [-3.0, -2.0, -1.0], rtol=1e-12)
    a, b, c, d = f.controllable_canonical()
    tf = f.as_transfer_function()
    assert isinstance(tf, control.TransferFunction)
    for s in (0.0, 0.7j, 3.0 + 2.0j, 50j):
        direct = np.polyval([1.5, 6.0], s) / np.polyval([1.0, 6.0, 11.0, 6.0], s)
        realised = (c @ np.linalg.solve(s * np.eye(3) - a, b) + d)[0, 0]
        assert realised == pytest.approx(direct, rel=1e-13)
        assert complex(tf(s)) == pytest.approx(direct, rel=1e-13)
    # Markov maps: s^j C(s) = H[j] (sI - A)^-1 B + d[j] for j <= relative degree
    h, dd = f.output_derivative_maps(2)
    np.testing.assert_array_equal(dd[:2], 0.0)
    for j in range(3):
        for s in (0.3j, 2.0 + 1.0j):
            lhs = s**j * np.polyval([1.5, 6.0], s) / np.polyval([1.0, 6.0, 11.0, 6.0], s)
            rhs = h[j] @ np.linalg.solve(s * np.eye(3) - a, b[:, 0]) + dd[j]
            assert rhs == pytest.approx(lhs, rel=1e-12)
    with pytest.raises(ValueError, match=r"max_order=3 must be in \[0, relative_degree=2\]"):
        f.output_derivative_maps(3)


def test_filter_zoh_equals_cont2discrete_for_parallel_channels():
    f = LowPassFilter(([1.5, 6.0], [1.0, 6.0, 11.0, 6.0]))
    ts = 0.013
    a_d, b_d, c_d, d_d = f.discretize_zoh(ts, channels=3)
    ref = scipy.signal.cont2discrete(f.controllable_canonical(), ts, method="zoh")
    np.testing.assert_allclose(a_d, scipy.linalg.block_diag(*[ref[0]] * 3), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(b_d, scipy.linalg.block_diag(*[ref[1]] * 3), rtol=1e-13, atol=1e-15)
    np.testing.assert_array_equal(c_d, scipy.linalg.block_diag(*[ref[2]] * 3))
    np.testing.assert_array_equal(d_d, np.zeros((3, 3)))
    a, b = np.array([[-1.0, 2.0], [0.0, -3.0]]), np.array([[0.5], [1.0]])
    for got, want in zip(
        zoh_discretize(a, b, sample_time=ts),
        scipy.signal.cont2discrete((a, b, np.eye(2), np.zeros((2, 1))), ts, method="zoh")[:2],
        strict=True,
    ):
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-16)


def test_filter_held_step_equals_continuous_step_response():
    ts, steps = 0.01, 150
    t = np.arange(steps) * ts
    paper = LowPassFilter(PAPER_FILTER)
    exact = 1.0 - 1.5 * np.exp(-5.0 * t) + 0.5 * np.exp(-15.0 * t)  # 75/(s(s+5)(s+15))
    other = LowPassFilter(([1.5, 6.0], [1.0, 6.0, 11.0, 6.0]))
    other_ref = control.step_response(other.as_transfer_function(), T=t).outputs
    for f, want in ((paper, exact), (other, other_ref)):
        a_d, b_d, c_d, _ = f.discretize_zoh(ts, channels=2)
        q, y = np.zeros(a_d.shape[0]), []
        for _ in range(steps):
            y.append(c_d @ q)
            q = a_d @ q + b_d @ np.array([1.0, -2.0])
        y = np.array(y)
        np.testing.assert_allclose(y[:, 0], want, rtol=1e-10, atol=1e-13)
        np.testing.assert_allclose(y[:, 1], -2.0 * want, rtol=1e-10, atol=1e-13)


# ------------------------------------------------ predictor and adaptive law
@pytest.mark.parametrize("law", ["exact", "euler"])
def test_predictor_step_and_adaptive_law_are_exact(law):
    a, b, c = mimo4()
    ts = 0.01
    ctrl = L1AdaptiveController(
        a, b, c=c, sample_time=ts, C1=PAPER_FILTER, C2=PAPER_FILTER, law=law
    )
    big_b = np.hstack([b, ctrl.b_um])
    rng = np.random.default_rng(0)
    x0, r = rng.normal(size=4), np.array([0.3, -0.2])
    ctrl.reset(x0)
    np.testing.assert_array_equal(ctrl.x_hat, x0)
    u0 = ctrl.update(x0, r)  # xtilde = 0: no estimate, filters at rest
    np.testing.assert_array_equal(np.concatenate(ctrl.sigma_hat), 0.0)
    np.testing.assert_allclose(u0, -np.linalg.inv(c @ np.linalg.solve(a, b)) @ r, rtol=1e-13)
    a_d, b_d, *_ = scipy.signal.cont2discrete((a, b, c, np.zeros((2, 2))), ts, method="zoh")
    np.testing.assert_allclose(ctrl.x_hat, a_d @ x0 + b_d @ u0, rtol=1e-12, atol=1e-15)

    expm = scipy.linalg.expm(a * ts)
    phi = np.linalg.solve(a, expm - np.eye(4))  # Phi(T) = A^-1 (e^{AT} - I)
    xhat1 = ctrl.x_hat
    x1 = xhat1 + np.array([0.01, -0.02, 0.03, 0.005])
    u1 = ctrl.update(x1, r)
    xt = xhat1 - x1
    if law == "exact":
        want = -np.linalg.solve(big_b, np.linalg.solve(phi, expm @ xt))
    else:
        want = -np.linalg.solve(big_b, (np.eye(4) + a * ts) @ xt) / ts
    np.testing.assert_allclose(np.concatenate(ctrl.sigma_hat), want, rtol=1e-10)
    s_m, s_um = ctrl.sigma_hat
    xhat2 = expm @ xhat1 + phi @ (b @ (u1 + s_m) + ctrl.b_um @ s_um)
    np.testing.assert_allclose(ctrl.x_hat, xhat2, rtol=1e-11, atol=1e-14)


def test_controller_filter_output_is_the_sampled_continuous_response():
    """Constant disturbance from t = 0: the estimate is a step at t = T (exact law), so
    u_k = -step_C1((k-1)T) sigma_m - step_F((k-1)T) sigma_um with the continuous filters."""
    a, b, c = mimo4()
    ts, steps = 0.01, 80
    ctrl = L1AdaptiveController(
        a, b, c=c, sample_time=ts, C1=PAPER_FILTER, C2=([10.0], [1.0, 10.0])
    )
    big_b = np.hstack([b, ctrl.b_um])
    sigma = np.array([0.4, -0.3, 0.5, 0.2])
    _, u, est = run(ctrl, constant_plant(a, b, ts, big_b @ sigma), np.zeros(2), steps)
    limit = np.linalg.solve(big_b, scipy.linalg.expm(a * ts) @ big_b @ sigma)
    np.testing.assert_array_equal(est[0], 0.0)
    np.testing.assert_allclose(est[1:], np.tile(limit, (steps - 1, 1)), rtol=1e-9, atol=1e-12)
    t = np.arange(steps - 1) * ts
    step_c1 = control.step_response(ctrl.C1.as_transfer_function(), T=t).outputs
    step_f = control.step_response(ctrl.filter_unmatched, T=t).outputs  # (M, N - M, time)
    assert np.abs(ctrl.filter_unmatched.D).max() > 0.1  # biproper: feedthrough is exercised
    want = -np.outer(step_c1, limit[:2]) - np.einsum("ijt,j->ti", step_f, limit[2:])
    np.testing.assert_array_equal(u[0], 0.0)
    np.testing.assert_allclose(u[1:], want, rtol=1e-9, atol=1e-12)


# ------------------------------------------------ C2 H_m^-1 H_um realisation
@pytest.mark.parametrize("name", list(SYSTEMS))
@pytest.mark.parametrize("c2", [PAPER_FILTER, ([6000.0], [1.0, 60.0, 1100.0, 6000.0])])
def test_unmatched_filter_matches_direct_evaluation(name, c2):
    a, b, c = SYSTEMS[name]()
    ctrl = L1AdaptiveController(a, b, c=c, sample_time=0.01, C1=PAPER_FILTER, C2=c2)
    f = ctrl.filter_unmatched
    m, n = b.shape[1], a.shape[0]
    assert (f.noutputs, f.ninputs) == (m, n - m)
    poles = f.poles()
    assert poles.real.max() < 0
    # poles = C2 poles per unmatched channel and the zeros of H_m: nothing cancelled
    assert f.nstates == ctrl.C2.order * (n - m) + n - ctrl.relative_degree * m
    want_poles = np.concatenate([np.tile(ctrl.C2.poles, n - m), ctrl.zeros])
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(want_poles), rtol=1e-6)
    for w in (0.0, 0.05, 0.7, 2.0, 9.0, 40.0, 300.0):
        want = direct_unmatched(a, b, ctrl.b_um, c, ctrl.C2, w)
        np.testing.assert_allclose(f(1j * w), want, rtol=1e-9, atol=1e-12 * np.abs(want).max())


def test_unmatched_filter_mechanical_closed_form_and_user_b_um():
    a, b, c = mimo4()
    b_um = np.array([[1.0, 2.0], [-1.0, 0.5], [0.0, 0.0], [0.0, 0.0]])  # [R1; 0], not orthonormal
    ctrl = L1AdaptiveController(
        a, b, c=c, sample_time=0.01, C1=PAPER_FILTER, C2=PAPER_FILTER, b_um=b_um
    )
    np.testing.assert_array_equal(ctrl.b_um, b_um)
    a22, b2, r1 = -a[2:, 2:], b[2:], b_um[:2]
    for w in (0.0, 1.0, 10.0):
        s = 1j * w
        closed = np.linalg.solve(b2, (s * np.eye(2) + a22) @ r1)  # paper-notes, Pitfalls
        c2 = 75.0 / ((s + 5.0) * (s + 15.0))
        np.testing.assert_allclose(ctrl.filter_unmatched(s), c2 * closed, rtol=1e-12)


def test_interop_systems_and_static_gain():
    a, b, c = mimo4()
    ctrl = L1AdaptiveController(a, b, c=c, sample_time=0.01, C1=PAPER_FILTER, C2=None)
    assert ctrl.filter_unmatched is None
    assert isinstance(ctrl.H_m, control.StateSpace) and isinstance(ctrl.H_um, control.StateSpace)
    for w in (0.0, 2.0):
        res = np.linalg.solve(1j * w * np.eye(4) - a, np.hstack([b, ctrl.b_um]))
        np.testing.assert_allclose(ctrl.H_m(1j * w), c @ res[:, :2], rtol=1e-12)
        np.testing.assert_allclose(ctrl.H_um(1j * w), c @ res[:, 2:], rtol=1e-12)
    np.testing.assert_allclose(ctrl.H_m(0).real @ ctrl.K_g, np.eye(2), atol=1e-13)
    np.testing.assert_allclose(ctrl.b_um.T @ ctrl.b_um, np.eye(2), atol=1e-14)
    np.testing.assert_allclose(b.T @ ctrl.b_um, 0.0, atol=1e-14)
    # full actuation (M = N): nothing unmatched
    full = L1AdaptiveController(
        -np.eye(2), np.eye(2), c=np.eye(2), sample_time=0.01, C1=PAPER_FILTER, C2=PAPER_FILTER
    )
    assert full.b_um.shape == (2, 0) and full.filter_unmatched is None and full.H_um is None
    full.reset(np.zeros(2))
    assert full.update(np.zeros(2), np.ones(2)).shape == (2,)
    assert full.sigma_hat[1].shape == (0,)


# ---------------------------------------------- closed loop on linear plants
@pytest.mark.parametrize("name", ["siso2", "mimo4"])
def test_constant_disturbance_is_compensated(name):
    a, b, c = SYSTEMS[name]()
    n, m = b.shape
    ts, steps = 0.01, 3000  # slowest reference mode e^{-1.27 t}: settled to 1e-16
    fast = second_order(30.0)
    ctrl = L1AdaptiveController(a, b, c=c, sample_time=ts, C1=fast, C2=fast)
    big_b = np.hstack([b, ctrl.b_um])
    sigma = np.linspace(0.5, -0.4, n)  # [sigma_m; sigma_um]
    r = np.linspace(0.2, -0.1, m)
    disturbance = big_b @ sigma
    y, u, est = run(ctrl, constant_plant(a, b, ts, disturbance), r, steps)
    y_na, _, _ = run(ctrl, constant_plant(a, b, ts, disturbance), r, steps, adaptive=False)
    y_id = r  # H_m(0) K_g r = r at steady state

    # estimates: the exact law's fixed point B^-1 e^{AT} B sigma, O(T) from sigma
    expm = scipy.linalg.expm(a * ts)
    np.testing.assert_allclose(est[-1], np.linalg.solve(big_b, expm @ disturbance), rtol=1e-9)
    assert np.abs(est[-1] - sigma).max() < 2 * ts * np.linalg.norm(a, 2) * np.abs(sigma).max()
    # output: y -> r + c Phi(T) B sigma exactly, which is O(T) close to y_id
    phi = np.linalg.solve(a, expm - np.eye(n))
    np.testing.assert_allclose(y[-1], y_id + c @ phi @ disturbance, rtol=1e-9, atol=1e-12)
    err, err_na = np.abs(y[-1] - y_id).max(), np.abs(y_na[-1] - y_id).max()
    assert err_na > 0.1
    assert err < 0.02 * err_na
    # control: u -> u_id = K_g r - sigma_m - H_m(0)^-1 H_um(0) sigma_um
    h0 = -c @ np.linalg.solve(a, big_b)  # [H_m(0), H_um(0)]
    g0 = np.linalg.solve(h0[:, :m], h0[:, m:])
    u_id = ctrl.K_g @ r - sigma[:m] - g0 @ sigma[m:]
    assert np.abs(u[-1] - u_id).max() < 2 * ts * np.linalg.norm(a, 2) * np.abs(u_id).max()

    # ablation: without C2 the unmatched part stays in the output
    ablated = L1AdaptiveController(a, b, c=c, sample_time=ts, C1=fast, C2=None)
    y_ab, _, est_ab = run(ablated, constant_plant(a, b, ts, disturbance), r, steps)
    np.testing.assert_allclose(est_ab[-1], est[-1], rtol=1e-9)  # same estimates, not used
    x_ss = -np.linalg.solve(a, b @ (ctrl.K_g @ r - est_ab[-1][:m]) + disturbance)
    np.testing.assert_allclose(y_ab[-1], c @ x_ss, rtol=1e-8, atol=1e-12)
    assert np.abs(y_ab[-1] - y_id).max() > 20 * err
    assert np.abs(y_ab[-1] - y_id).max() > 0.5 * np.abs(h0[:, m:] @ sigma[m:]).max()


def sinusoidal_error(ts, law, tend=10.0, settle=5.0):
    """max |y - y_id| after settle for sigma(t) = s0 + s1 sin(0.3 t), fast filters."""
    a, b, c = mimo4()
    fast = second_order(40.0)
    ctrl = L1AdaptiveController(a, b, c=c, sample_time=ts, C1=fast, C2=fast, law=law)
    big_b = np.hstack([b, ctrl.b_um])
    w = 0.3
    s = np.array([[0.0, w, 0.0], [-w, 0.0, 0.0], [0.0, 0.0, 0.0]])  # e = [sin, cos, 1]
    dist = big_b @ np.column_stack([[0.5, -0.3, 0.4, 0.2], np.zeros(4), [0.2, 0.1, -0.3, 0.3]])
    plant = ExactPlant(a, b, ts, s, dist, np.array([0.0, 1.0, 1.0]))
    r = np.array([0.2, -0.1])
    ideal = constant_plant(a, b, ts, np.zeros(4))  # y_id = H_m K_g r
    steps = int(round(tend / ts))
    ctrl.reset(plant.x)
    err = np.zeros(steps)
    for k in range(steps):
        err[k] = np.abs(c @ (plant.x - ideal.x)).max()
        plant.step(ctrl.update(plant.x, r))
        ideal.step(ctrl.K_g @ r)
    return err[np.arange(steps) * ts >= settle].max()


def test_error_bound_shrinks_with_sample_time():
    periods = (0.02, 0.01, 0.005, 0.002)
    for law in ("exact", "euler"):
        errors = [sinusoidal_error(ts, law) for ts in periods]
        assert all(e1 < e0 for e0, e1 in zip(errors, errors[1:], strict=False)), (law, errors)
        assert errors[-1] < 0.35 * errors[0], (law, errors)
        assert errors[-1] < 5e-3, (law, errors)


# -------------------------------------------------------- construction errors
def _make(**overrides):
    a, b, c = mimo4()
    kwargs = {
        "A_m": a,
        "b_m": b,
        "c": c,
        "sample_time": 0.01,
        "C1": PAPER_FILTER,
        "C2": PAPER_FILTER,
    }
    kwargs.update(overrides)
    return L1AdaptiveController(**kwargs)


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        (
            {"A_m": [[0.0, 1.0], [1.0, -1.0]], "b_m": [0.0, 1.0], "c": [1.0, 0.0]},
            r"A_m must be Hurwitz .*eigenvalue 0\.618.* has real part 0\.618",
        ),
        ({"A_m": np.zeros((2, 3))}, r"A_m has shape \(2, 3\); expected a square N x N"),
        ({"A_m": [[-1.0, np.nan], [0.0, -2.0]]}, r"A_m must be finite; A_m\[0, 1\] = nan"),
        ({"b_m": np.ones((3, 2))}, r"b_m has shape \(3, 2\); expected \(4 x any\)"),
        ({"b_m": np.full((4, 2), np.inf)}, r"b_m must be finite; b_m\[0, 0\] = inf"),
        ({"c": np.ones((2, 3))}, r"c has shape \(2, 3\); expected \(any x 4\)"),
        (
            {"c": np.eye(4)[:1]},
            r"H_m .* must be square: c has 1 rows .* b_m has 2 columns .*"
            r"expected c of shape \(2, 4\)",
        ),
        ({"b_um": np.ones((4, 3))}, r"b_um has shape \(4, 3\); expected \(4 x 2\)"),
        ({"b_um": np.ones((4, 2))}, r"b_um must be orthogonal to b_m .*\|\|b_m\^T b_um\|\| = "),
        (
            {"b_um": np.array([[1.0, 2.0], [1.0, 2.0], [0, 0], [0, 0]])},
            r"\[b_m, b_um\] must be invertible; its condition number",
        ),
        (
            {"A_m": siso3_zero(2.0)[0], "b_m": siso3_zero(2.0)[1], "c": siso3_zero(2.0)[2]},
            r"must be minimum phase .*zero 2\+0j has real part 2 >= 0",
        ),
        (
            {"c": np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]])},
            r"no uniform vector relative degree: .*c A_m\^1 b_m is singular \(rank 1 < 2\)",
        ),
        (
            {"C1": ([-2.0], [1.0, 1.0, -2.0])},
            r"C1 must be stable .*pole 1\+0j has real part 1 >= 0",
        ),
        (
            {"C1": ([1.0, 1.0], [1.0, 1.0])},
            r"C1 must be strictly proper .*numerator degree 1 "
            r"and denominator degree 1",
        ),
        ({"C2": ([2.0], [1.0, 1.0])}, r"C2 must have DC gain C\(0\) = 1 .*got C\(0\) = 2"),
        ({"C2": ([1.0], [1.0, np.inf])}, r"C2 coefficients must be finite"),
        ({"C2": control.tf([1.0], [1.0, 1.0], 0.1)}, r"C2 must be continuous-time"),
        (
            {"C1": control.tf([[[1.0]], [[1.0]]], [[[1.0, 1.0]], [[1.0, 1.0]]])},
            r"C1 must be a SISO transfer function",
        ),
        (
            {
                "A_m": companion([-1, -2, -3]),
                "b_m": [0.0, 0.0, 1.0],
                "c": [1.0, 0.0, 0.0],
                "C2": ([10.0], [1.0, 10.0]),
            },
            r"C2 has relative degree 1, but C2 H_m\^-1 H_um is proper only if C2 has relative "
            r"degree >= 2",
        ),
        ({"sample_time": 0.0}, r"sample_time=0\.0 is out of range; valid: > 0 \[s\]"),
        ({"sample_time": -0.01}, r"sample_time=-0\.01 is out of range; valid: > 0 \[s\]"),
        ({"sample_time": float("nan")}, r"sample_time=nan is not finite; valid: > 0 \[s\]"),
        ({"sample_time": float("inf")}, r"sample_time=inf is not finite; valid: > 0 \[s\]"),
        ({"sample_time": "0.01"}, r"sample_time='0\.01' is not a real number; valid: > 0"),
        ({"law": "rk4"}, r"law='rk4' is not valid; valid: \('exact', 'euler'\)"),
    ],
)
def test_construction_errors(overrides, match):
    with pytest.raises(ValueError, match=match):
        _make(**overrides)


def test_filter_of_wrong_type_is_rejected():
    # bad input is a ValueError naming the parameter and what is valid (docs/reliability.md)
    with pytest.raises(ValueError, match=r"C1=5.0 is not a filter; valid: a SISO control"):
        _make(C1=5.0)


def test_update_errors_leave_the_state_unchanged():
    ctrl = _make()
    ctrl.reset(np.zeros(4))
    ctrl.update(np.array([0.1, 0.0, 0.0, 0.0]), np.zeros(2))
    before = (ctrl.x_hat, *ctrl.sigma_hat)
    for x, r, match in [
        (np.zeros(3), np.zeros(2), r"x has shape \(3,\); expected \(4,\)"),
        (np.zeros(4), np.zeros(3), r"r has shape \(3,\); expected \(2,\)"),
        (np.array([0.0, np.nan, 0.0, 0.0]), np.zeros(2), r"x must be finite; x\[1\] = nan"),
        (np.zeros(4), np.array([0.0, -np.inf]), r"r must be finite; r\[1\] = -inf"),
    ]:
        with pytest.raises(ValueError, match=match):
            ctrl.update(x, r)
    for got, want in zip((ctrl.x_hat, *ctrl.sigma_hat), before, strict=True):
        np.testing.assert_array_equal(got, want)
    with pytest.raises(ValueError, match=r"x0 has shape \(2,\); expected \(4,\)"):
        ctrl.reset(np.zeros(2))


def test_filter_validation_messages():
    with pytest.raises(ValueError, match=r"filter numerator is identically zero"):
        LowPassFilter(([0.0], [1.0, 1.0]))
    with pytest.raises(ValueError, match=r"two non-empty 1-d coefficient lists"):
        LowPassFilter(([[1.0]], [1.0, 1.0]))
    with pytest.raises(ValueError, match=r"sample_time=0\.0 is out of range; valid: > 0"):
        LowPassFilter(PAPER_FILTER).discretize_zoh(0)


# ------------------------------------------------------------- determinism
def test_same_inputs_give_bit_identical_outputs():
    def trajectory(ctrl):
        ctrl.reset(np.array([0.1, -0.2, 0.0, 0.3]))
        rng = np.random.default_rng(7)
        return np.array(
            [
                np.concatenate(
                    [
                        ctrl.update(rng.normal(size=4), rng.normal(size=2)),
                        ctrl.x_hat,
                        *ctrl.sigma_hat,
                    ]
                )
                for _ in range(200)
            ]
        )

    first, other = _make(), _make()
    one = trajectory(first)
    np.testing.assert_array_equal(one, trajectory(other))
    np.testing.assert_array_equal(one, trajectory(first))  # reset clears everything
    assert np.abs(one).max() > 0.1
