"""Chain matrices, simplified model (App. A, eqs. 1-2) and joint state feedback (Sec. 3.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from uwsnake.control.joint_design import (
    DEFAULT_BANDWIDTH,
    DEFAULT_DAMPING,
    JointStateFeedback,
    decoupled_gain,
    pole_placement_gain,
)
from uwsnake.models.chain import chain_matrices
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.params import SnakeParams

CHAIN_SIZES = (2, 3, 5, 9, 20)
MODEL_SIZES = (2, 3, 5, 9, 12)


def random_params(n: int, seed: int) -> tuple[SnakeParams, float]:
    rng = np.random.default_rng(seed)
    params = SnakeParams(
        n_links=n,
        link_length=rng.uniform(0.05, 0.5),
        mass=rng.uniform(0.1, 3.0),
        c_t=rng.uniform(0.0, 2.0),
        c_n=rng.uniform(1.0, 20.0),
        mu_n=rng.uniform(0.0, 2.0),
    )
    return params, rng.uniform(0.0, 1.0)


def model_cases():
    cases = [(SnakeParams.paper(), 0.2)]
    for i, n in enumerate(MODEL_SIZES):
        for seed in range(2):
            cases.append(random_params(n, 100 * i + seed))
    return cases


MODELS = model_cases()
MODEL_IDS = [f"n{p.n_links}-{k}" for k, (p, _) in enumerate(MODELS)]


def assert_same_poles(got, want, rtol=1e-6):
    """Equal as multisets (up to rtol relative to max(1, |pole|))."""
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape
    dist = np.abs(got[:, None] - want[None, :]) / np.maximum(1.0, np.abs(want))[None, :]
    rows, cols = linear_sum_assignment(dist)
    assert dist[rows, cols].max() <= rtol, (got, want)


def theta_form_acceleration(model, theta, dtheta, u):
    """ddtheta of J ddtheta + mu J dtheta + Mv theta = D^T u (App. A), solved directly."""
    D = chain_matrices(model.n).D
    rhs = D.T @ u - model.mu * model.J @ dtheta - model.Mv @ theta
    return np.linalg.solve(model.J, rhs)


# -- chain matrices (App. A) -------------------------------------------------------------------


@pytest.mark.parametrize("n", CHAIN_SIZES)
def test_chain_identities(n):
    ch = chain_matrices(n)
    D, A, e, K, T, W = ch.D, ch.A, ch.e, ch.K, ch.T, ch.W
    assert D.shape == A.shape == (n - 1, n)
    assert e.shape == (n,) and K.shape == (n, n) and T.shape == (n, n - 1) and W.shape == (n, n)
    np.testing.assert_array_equal(D[0, :2], [1.0, -1.0])  # phi_1 = theta_1 - theta_2
    np.testing.assert_allclose(D @ T, np.eye(n - 1), atol=1e-12)
    np.testing.assert_allclose(e @ T, 0.0, atol=1e-12)
    np.testing.assert_allclose(K @ e, 0.0, atol=1e-12)
    np.testing.assert_allclose(D @ e, 0.0, atol=1e-15)
    np.testing.assert_allclose(D @ K.T, A, atol=1e-12)
    W_inv = np.vstack([D, e / n])
    np.testing.assert_allclose(np.linalg.inv(W), W_inv, atol=1e-10)
    np.testing.assert_allclose(W @ ch.W_inv, np.eye(n), atol=1e-12)
    np.testing.assert_allclose(K, A.T @ np.linalg.inv(D @ D.T) @ D, atol=1e-12)


def test_chain_paper_row_with_n_minus_1_is_not_the_inverse():
    # erratum 1: [D; e^T/(n-1)] is not the inverse of [T, e]
    ch = chain_matrices(5)
    wrong = np.vstack([ch.D, ch.e / 4])
    assert np.abs(wrong @ ch.W - np.eye(5)).max() > 0.1


def test_chain_cached_read_only_and_validated():
    ch = chain_matrices(4)
    assert chain_matrices(4) is ch
    for array in (ch.D, ch.A, ch.e, ch.K, ch.T, ch.W, ch.W_inv):
        assert not array.flags.writeable
    with pytest.raises(ValueError):
        ch.K[0, 0] = 1.0
    for bad in (1, 0, -3, 2.0, True, "3"):
        with pytest.raises(ValueError, match="n="):
            chain_matrices(bad)


# -- App. A identities ------------------------------------------------------------------------


@pytest.mark.parametrize(("params", "v_ref"), MODELS, ids=MODEL_IDS)
def test_appendix_identities(params, v_ref):
    model = SimplifiedModel(params, v_ref)
    n = params.n_links
    ch = chain_matrices(n)
    e, T, W = ch.e, ch.T, ch.W
    scale = np.abs(model.J).max()
    UWJW = model.U @ W.T @ model.J @ W
    np.testing.assert_allclose(UWJW[:-1, -1], 0.0, atol=1e-12 * scale)
    np.testing.assert_allclose(UWJW[-1, :-1], 0.0, atol=1e-12 * scale)
    np.testing.assert_allclose(UWJW[:-1, :-1], model.J1, rtol=1e-10, atol=1e-13 * scale)
    np.testing.assert_allclose(UWJW[-1:, -1:], model.J2, rtol=1e-10)
    np.testing.assert_allclose(model.J1, model.J1.T, atol=0.0)
    assert np.linalg.eigvalsh(model.J1).min() > 0.0
    assert model.J2[0, 0] > 0.0
    np.testing.assert_allclose(model.J1 @ model.J1_inv, np.eye(n - 1), atol=1e-9)
    np.testing.assert_allclose(model.Mv @ e, 0.0, atol=1e-12 * (1 + np.abs(model.Mv).max()))
    np.testing.assert_allclose(ch.D @ T, np.eye(n - 1), atol=1e-12)
    np.testing.assert_allclose(e @ T, 0.0, atol=1e-12)
    l = params.half_length  # noqa: E741
    np.testing.assert_allclose(model.mu, (params.c_t + params.c_n) / (params.mass + params.mu_n))
    np.testing.assert_allclose(model.Mv, v_ref * (params.c_n - params.c_t) * l * ch.K)
    # Mv1, Mv2 from the stiffness blocks after U W^T (erratum 3)
    UMW = model.U @ W.T @ model.Mv @ W
    np.testing.assert_allclose(UMW[:, -1], 0.0, atol=1e-12 * (1 + np.abs(UMW).max()))
    np.testing.assert_allclose(
        model.Mv1, model.J1_inv @ UMW[:-1, :-1], atol=1e-10 * (1 + np.abs(model.Mv1).max())
    )
    np.testing.assert_allclose(
        model.Mv2, UMW[-1:, :-1] / model.J2[0, 0], atol=1e-10 * (1 + np.abs(model.Mv2).max())
    )
    # shapes of the blocks
    assert model.J12.shape == (n - 1, 1) and model.J21.shape == (1, n - 1)
    assert model.J22.shape == model.J2.shape == (1, 1)
    assert model.Mv2.shape == (1, n - 1) and model.qv.shape == (n - 1,)


@pytest.mark.parametrize(("params", "v_ref"), MODELS, ids=MODEL_IDS)
def test_eqs_1_2_derived_from_theta_form(params, v_ref):
    """theta = T phi + e varphi maps the theta-form exactly onto A_p, b and (Mv2, qv)."""
    model = SimplifiedModel(params, v_ref)
    n = params.n_links
    ch = chain_matrices(n)
    rng = np.random.default_rng(n)
    for _ in range(5):
        phi, dphi, u = rng.normal(size=(3, n - 1))
        varphi, dvarphi = rng.normal(size=2)
        theta = ch.T @ phi + ch.e * varphi
        dtheta = ch.T @ dphi + ch.e * dvarphi
        ddtheta = theta_form_acceleration(model, theta, dtheta, u)
        ddphi = ch.D @ ddtheta
        ddvarphi = ch.e @ ddtheta / n
        x = np.concatenate([phi, dphi])
        dx = model.rhs(0.0, x, u)
        scale = 1.0 + np.abs(ddtheta).max()
        np.testing.assert_allclose(dx[: n - 1], dphi, atol=0.0)
        np.testing.assert_allclose(dx[n - 1 :], ddphi, atol=1e-9 * scale)
        expected = -model.mu * dvarphi - model.Mv2[0] @ phi + model.qv @ (model.J1_inv @ u)
        np.testing.assert_allclose(ddvarphi, expected, atol=1e-9 * scale)
        np.testing.assert_allclose(
            model.heading_acceleration(phi, dvarphi, u), ddvarphi, atol=1e-9 * scale
        )
        # eq. (1) input term: exactly J1^{-1} u (T^T D^T = I)
        np.testing.assert_allclose(
            ch.D @ np.linalg.solve(model.J, ch.D.T @ u),
            model.J1_inv @ u,
            atol=1e-9 * (1 + np.abs(model.J1_inv @ u).max()),
        )


def test_paper_literal_coefficients_fail_the_derivation():
    """The printed M_v1 (T^T T, no l) does not reproduce the theta-form: the check can fail."""
    params = SnakeParams.paper()
    model = SimplifiedModel(params, 0.2)
    ch = chain_matrices(params.n_links)
    T, e = ch.T, ch.e
    J12_J22 = model.J12 / model.J22[0, 0]
    literal = (
        0.2 * (params.c_n - params.c_t) * model.J1_inv @ (T.T @ T - J12_J22 @ (e @ ch.K @ T)[None])
    )
    assert np.abs(literal - model.Mv1).max() > 0.1 * np.abs(model.Mv1).max()


def test_zero_speed_has_no_stiffness():
    model = SimplifiedModel(SnakeParams.paper(), v_ref=0.0)
    assert np.all(model.Mv1 == 0.0) and np.all(model.Mv2 == 0.0)


def test_arrays_read_only_and_v_ref_validated():
    model = SimplifiedModel(SnakeParams.paper())
    assert model.v_ref == 0.2
    for name in ("J", "T", "W", "J1", "J2", "Mv", "Mv1", "Mv2", "qv", "A_p", "b", "c"):
        assert not getattr(model, name).flags.writeable, name
    for bad in (-0.1, math.nan, math.inf, True, "0.2", None):
        with pytest.raises(ValueError, match="v_ref"):
            SimplifiedModel(SnakeParams.paper(), v_ref=bad)
    with pytest.raises(ValueError, match="params"):
        SimplifiedModel("paper")
    with pytest.raises(ValueError, match="x has shape"):
        model.rhs(0.0, np.zeros(3), np.zeros(8))
    with pytest.raises(ValueError, match="beta"):
        model.bias_gain(np.ones(9))


# -- orientation rows (Sec. 3.2) --------------------------------------------------------------


@pytest.mark.parametrize(("params", "v_ref"), MODELS[:5], ids=MODEL_IDS[:5])
def test_bias_gain_is_heading_acceleration_per_unit_nu(params, v_ref):
    """Joints held at phi = beta nu: ddvarphi + mu dvarphi = (b^T beta) nu, from the theta-form."""
    model = SimplifiedModel(params, v_ref)
    n = params.n_links
    ch = chain_matrices(n)
    rows = model.orientation_rows()
    np.testing.assert_allclose(rows.b_v, model.Mv1.T @ model.qv - model.Mv2[0], atol=1e-12)
    np.testing.assert_allclose(rows.p_v, model.Mv2[0])
    # q_v^T = -J2^{-1} J21 J11^{-1} J1 (erratum 4)
    q_row = -np.linalg.solve(model.J11.T, model.J21.T).T @ model.J1 / model.J2[0, 0]
    np.testing.assert_allclose(rows.q_v, q_row[0], atol=1e-12 * (1 + np.abs(q_row).max()))
    rng = np.random.default_rng(7)
    for beta in (np.ones(n - 1), rng.normal(size=n - 1)):
        nu = 0.3
        phi = beta * nu
        u = model.J1 @ model.Mv1 @ phi  # holds ddphi = dphi = 0 in eq. (1)
        ddtheta = theta_form_acceleration(model, ch.T @ phi, np.zeros(n), u)
        np.testing.assert_allclose(ch.D @ ddtheta, 0.0, atol=1e-9 * (1 + np.abs(u).max()))
        np.testing.assert_allclose(
            ch.e @ ddtheta / n, model.bias_gain(beta) * nu, atol=1e-9 * (1 + abs(nu))
        )


def test_head_tail_symmetry_of_q_v():
    """q_v^T e = 0 (paper-notes pitfall): the dynamic law of Sec. 3.2 degenerates for beta = e."""
    model = SimplifiedModel(SnakeParams.paper())
    assert abs(model.qv @ np.ones(8)) < 1e-12 * np.abs(model.qv).max()
    np.testing.assert_allclose(model.qv, -model.qv[::-1], atol=1e-12)
    assert model.bias_gain(np.ones(8)) < -1.0  # paper robot: b^T e = -11.1 1/s^2


# -- state-space form and joint design (Sec. 3.1) --------------------------------------------


def test_state_space_matches_matrices():
    model = SimplifiedModel(SnakeParams.paper().replace(n_links=4))
    sys = model.state_space()
    np.testing.assert_array_equal(sys.A, model.A_p)
    np.testing.assert_array_equal(sys.B, model.b)
    np.testing.assert_array_equal(sys.C, np.eye(6))  # y = [phi; dphi] (docs/interop.md)
    np.testing.assert_array_equal(sys[:3, :].C, model.c)  # the paper's y = c x = phi
    np.testing.assert_array_equal(sys.D, 0.0)
    assert sys.input_labels == ["u[0]", "u[1]", "u[2]"]
    assert sys.output_labels == ["phi[0]", "phi[1]", "phi[2]", "dphi[0]", "dphi[1]", "dphi[2]"]
    assert sys.state_labels == sys.output_labels
    k = 3
    np.testing.assert_array_equal(model.A_p[:k, k:], np.eye(k))
    np.testing.assert_array_equal(model.A_p[k:, :k], -model.Mv1)
    np.testing.assert_array_equal(model.A_p[k:, k:], -model.mu * np.eye(k))
    np.testing.assert_array_equal(model.b[k:], model.J1_inv)
    # A_p is not Hurwitz at v_ref > 0 (Sec. 3.1)
    assert np.linalg.eigvals(model.A_p).real.max() > 0.0


@pytest.mark.parametrize(
    ("w", "zeta"), [(DEFAULT_BANDWIDTH, DEFAULT_DAMPING), (5.0, 0.5), (20.0, 1.5)]
)
@pytest.mark.parametrize("n", (2, 5, 9))
def test_decoupled_design(n, w, zeta):
    model = SimplifiedModel(SnakeParams.paper().replace(n_links=n))
    fb = decoupled_gain(model, w, damping=zeta)
    assert isinstance(fb, JointStateFeedback)
    k = n - 1
    expected = np.block(
        [[np.zeros((k, k)), np.eye(k)], [-(w**2) * np.eye(k), -2 * zeta * w * np.eye(k)]]
    )
    np.testing.assert_allclose(fb.A_m, expected, atol=1e-9 * w**2)
    np.testing.assert_allclose(fb.A_m, model.A_p - model.b @ fb.K, atol=0.0)
    root = np.sqrt(complex(zeta**2 - 1.0))
    wanted = np.sort_complex(np.repeat([w * (-zeta + root), w * (-zeta - root)], k))
    assert_same_poles(fb.poles, wanted)
    assert fb.poles.real.max() < 0.0
    sys = fb.closed_loop()
    np.testing.assert_array_equal(sys.A, fb.A_m)
    assert sys.output_labels == [f"phi[{i}]" for i in range(n - 1)]
    # K_g = -(c A_m^{-1} b)^{-1} gives unit static gain (= w^2 J1 for this design)
    Kg = fb.reference_gain()
    np.testing.assert_allclose(Kg, w**2 * model.J1, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(np.atleast_2d(sys.dcgain()) @ Kg, np.eye(k), atol=1e-8)


def test_default_design_passes_the_gait():
    """Default w = 3 pi, zeta = 0.9 at the gait frequency omega = pi: gain 0.93, lag 34 deg."""
    model = SimplifiedModel(SnakeParams.paper())
    fb = decoupled_gain(model)
    h = fb.closed_loop()(1j * math.pi) @ fb.reference_gain()
    np.testing.assert_allclose(h, h[0, 0] * np.eye(8), atol=1e-9)
    assert abs(h[0, 0]) == pytest.approx(0.933, abs=1e-3)
    assert math.degrees(np.angle(h[0, 0])) == pytest.approx(-34.0, abs=0.5)


@pytest.mark.parametrize("n", (2, 4, 9))
def test_pole_placement_reproduces_poles(n):
    model = SimplifiedModel(SnakeParams.paper().replace(n_links=n))
    k = n - 1
    rng = np.random.default_rng(n)
    pairs = -rng.uniform(2.0, 10.0, size=k // 2) + 1j * rng.uniform(0.5, 5.0, size=k // 2)
    real = -rng.uniform(2.0, 20.0, size=2 * k - 2 * (k // 2))
    poles = np.concatenate([pairs, pairs.conj(), real])
    fb = pole_placement_gain(model, poles)
    assert_same_poles(fb.poles, poles)
    np.testing.assert_allclose(fb.A_m, model.A_p - model.b @ fb.K, atol=0.0)
    assert np.isrealobj(fb.K)
    # the decoupled pole set (each pole (n-1)-fold = rank b) is admissible too
    w, zeta = DEFAULT_BANDWIDTH, DEFAULT_DAMPING
    p = w * (-zeta + 1j * math.sqrt(1 - zeta**2))
    fb2 = pole_placement_gain(model, np.repeat([p, p.conjugate()], k))
    assert_same_poles(fb2.poles, np.repeat([p, p.conjugate()], k))


def test_design_inputs_validated():
    model = SimplifiedModel(SnakeParams.paper().replace(n_links=3))
    for bad in (0.0, -1.0, math.nan, math.inf, "3"):
        with pytest.raises(ValueError, match="bandwidth"):
            decoupled_gain(model, bandwidth=bad)
        with pytest.raises(ValueError, match="damping"):
            decoupled_gain(model, damping=bad)
    with pytest.raises(ValueError, match="model"):
        decoupled_gain(np.eye(4))
    with pytest.raises(ValueError, match="shape"):
        pole_placement_gain(model, [-1.0, -2.0, -3.0])
    with pytest.raises(ValueError, match="left half plane"):
        pole_placement_gain(model, [-1.0, -2.0, -3.0, 0.5])
    with pytest.raises(ValueError, match="conjugate"):
        pole_placement_gain(model, [-1.0 + 1j, -2.0, -3.0, -4.0])
    with pytest.raises(ValueError, match="repeated 3 times"):
        pole_placement_gain(model, [-2.0, -2.0, -2.0, -4.0])
    with pytest.raises(ValueError, match="non-finite"):
        pole_placement_gain(model, [-1.0, -2.0, -3.0, math.nan])


# -- comparison with the full nonlinear model --------------------------------------------------


def full_model_linearisation(params, v_ref, h=1e-6):
    """Central differences of the full model's accelerations at theta = 0, dp = (v_ref, 0)."""
    full = pytest.importorskip("uwsnake.models.full")
    model = full.FullModel(params)
    n = params.n_links
    ch = chain_matrices(n)
    x0 = np.zeros(2 * n + 4)
    x0[2 * n + 2] = v_ref
    u0 = np.zeros(n - 1)

    def diff(dx, du):
        plus = model.accelerations(x0 + dx, u0 + du)[0]
        minus = model.accelerations(x0 - dx, u0 - du)[0]
        return (plus - minus) / (2 * h)

    blocks = {name: np.zeros((n, n - 1)) for name in ("phi", "dphi", "u")}
    for j in range(n - 1):
        dx = np.zeros(2 * n + 4)
        dx[:n] = h * ch.T[:, j]
        blocks["phi"][:, j] = diff(dx, np.zeros(n - 1))
        dx = np.zeros(2 * n + 4)
        dx[n + 2 : 2 * n + 2] = h * ch.T[:, j]
        blocks["dphi"][:, j] = diff(dx, np.zeros(n - 1))
        du = np.zeros(n - 1)
        du[j] = h
        blocks["u"][:, j] = diff(np.zeros(2 * n + 4), du)
    dx = np.zeros(2 * n + 4)
    dx[n + 2 : 2 * n + 2] = h * ch.e
    blocks["dvarphi"] = diff(dx, np.zeros(n - 1))
    ddp0 = model.accelerations(x0, u0)[1]
    return blocks, ddp0


@pytest.mark.parametrize("n", (5, 9))
def test_against_full_model_linearisation(n):
    """Joint/heading accelerations of the full model about straight swimming vs eqs. (1)-(2).

    Findings (paper robot, v_ref = 0.2): the input gain J1^{-1} and q_v are exact; the full
    model's damping is c_n/(m + mu_n) = 7.199 1/s (the paper's mu = (c_t + c_n)/(m + mu_n) =
    7.369 is 2.4 % high: the c_t part is of second order); its stiffness is M_v1 scaled by
    [v (c_n - c_t - c_t2 v) + mu_n ddp_x0] / [v (c_n - c_t)] = 0.9739 (quadratic tangential
    drag and the deceleration ddp_x0 = -0.0707 m/s^2 of the added mass).
    """
    params = SnakeParams.paper().replace(n_links=n)
    v = 0.2
    model = SimplifiedModel(params, v)
    ch = chain_matrices(n)
    blocks, ddp0 = full_model_linearisation(params, v)
    D, e = ch.D, ch.e
    # input gain: exact
    np.testing.assert_allclose(D @ blocks["u"], model.J1_inv, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(e @ blocks["u"] / n, model.J1_inv @ model.qv, atol=1e-9)
    # damping: mu_full I with mu_full = c_n / (m + mu_n) (lambda2 = c_n l^2 / 3, erratum 5)
    mu_full = params.c_n / (params.mass + params.mu_n)
    k = n - 1
    np.testing.assert_allclose(-D @ blocks["dphi"], mu_full * np.eye(k), atol=1e-5)
    np.testing.assert_allclose(-e @ blocks["dvarphi"] / n, mu_full, rtol=1e-6)
    np.testing.assert_allclose(D @ blocks["dvarphi"], 0.0, atol=1e-5)
    assert model.mu / mu_full - 1.0 == pytest.approx(params.c_t / params.c_n, rel=1e-9)
    # stiffness: a scalar multiple of M_v1 and M_v2
    ratio = (v * (params.c_n - params.c_t - params.c_t2 * v) + params.mu_n * ddp0[0]) / (
        v * (params.c_n - params.c_t)
    )
    assert ddp0[0] == pytest.approx(-(params.c_t * v + params.c_t2 * v**2) / params.mass)
    scale = np.abs(model.Mv1).max()
    np.testing.assert_allclose(-D @ blocks["phi"], ratio * model.Mv1, atol=1e-6 * scale)
    np.testing.assert_allclose(-e @ blocks["phi"] / n, ratio * model.Mv2[0], atol=1e-6 * scale)
    assert 0.97 < ratio < 0.98
