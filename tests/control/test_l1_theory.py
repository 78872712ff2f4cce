"""The L1 theory's guarantees, checked on the linear simplified plant (9-link design robot).

The plant is written around the design's reference system, as the theory writes it
(paper eq. (4); Hovakimyan & Cao, *L1 Adaptive Control Theory*, SIAM 2010, ch. 2-3; Xargay,
Hovakimyan & Cao, ACC 2010): ``x' = A_m x + b_m (omega u + f_m) + b_um f_um`` with ``omega``
the input gain on the L1 input ``u``. The sampled loop is integrated exactly (matrix
exponential, control held); the reference systems are integrated by scipy (DOP853) from
their own equations, written here from the theory, not from the controller's code.
"""

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from uwsnake.control.filters import zoh_discretize
from uwsnake.control.input_gain import InputGainDesign
from uwsnake.control.joint_l1 import PAPER_FILTER, JointL1Controller
from uwsnake.control.l1_bandwidth import scaled_filters
from uwsnake.control.l1_condition import UncertaintySet, l1_condition
from uwsnake.control.l1_norm import l1_norm

JOINTS = 8
#: Frequencies [rad/s] of the smooth uncertainty (an exosystem of oscillators).
FREQUENCIES = np.array([1.3, 2.0, 3.0])
#: The order study's sample times [s] and its run length [s].
PERIODS = (0.02, 0.01, 0.005, 0.0025)
DURATION = 4.0
#: Negative joint damping [N m s/rad] of the condition test: f_m = c dphi.
NEGATIVE_DAMPING = 0.01


def gait(t):
    """r(t): the paper's gait (Figs. 3-6), A = pi/10, omega = pi, beta = pi/4."""
    return math.pi / 10 * np.sin(math.pi * t + np.arange(JOINTS) * math.pi / 4)


def input_gain_design(design, period, gain, gain_set=(0.5, 1.0)):
    arch = InputGainDesign(gain, gain_set=gain_set)
    return JointL1Controller(design, period, input_gain=arch)


class Uncertainty:
    """``g(t, x) = Theta x + E w(t)`` in the state equation's units, ``w' = S w`` (oscillators).

    The angle rows (unmatched for this design: ``b_um`` spans them) carry sines only, so
    ``f_um(0, 0) = 0`` and the reference systems start at rest without an impulse.
    """

    def __init__(self, theta: np.ndarray, *, forcing: bool = True) -> None:
        k = JOINTS
        self.theta = theta
        blocks = [np.array([[0.0, -v], [v, 0.0]]) for v in FREQUENCIES]  # [cos, sin]' = S [..]
        self.s = scipy.linalg.block_diag(*blocks)
        self.w0 = np.tile([1.0, 0.0], FREQUENCIES.size)
        self.e = np.zeros((2 * k, self.s.shape[0]))
        if forcing:
            for i in range(k):
                self.e[i, 1::2] = 0.05 * np.array([1.0, 0.5, 0.3])  # rad/s, sines only
                phase = 0.5 * i + np.arange(FREQUENCIES.size)
                self.e[k + i, 0::2], self.e[k + i, 1::2] = np.sin(phase), np.cos(phase)

    @classmethod
    def smooth(cls) -> "Uncertainty":
        """State-linear (matched and unmatched) plus smooth bounded forcing."""
        k = JOINTS
        theta = np.zeros((2 * k, 2 * k))
        theta[:k, :k] = 0.1 * np.eye(k)  # dphi' gains 0.1 phi: unmatched, state-dependent
        theta[k:, :k] = 2.0 * np.eye(k)  # softer joints [1/s^2]
        theta[k:, k:] = 1.0 * np.eye(k)  # less damping [1/s]
        return cls(theta)

    def split(self, l1):
        """``B^-1`` and ``H_m^-1 H_um = P1 s + P0`` of the design (by hand, from its blocks).

        ``A_m = [[0, I], [-A21, -A22]]``, ``b_m = [0; B2]``, ``b_um = [R1; R2]``: eliminating
        ``dphi`` gives ``(s^2 + A22 s + A21) phi = B2 u + ((s + A22) R1 + R2) f_um``.
        """
        k = JOINTS
        a22, b2, r1, r2 = -l1.A_m[k:, k:], l1.b_m[k:], l1.b_um[:k], l1.b_um[k:]
        assert np.allclose(l1.A_m[:k], np.hstack([np.zeros((k, k)), np.eye(k)]))
        assert np.allclose(l1.b_m[:k], 0.0)
        p1, p0 = np.linalg.solve(b2, r1), np.linalg.solve(b2, a22 @ r1 + r2)
        return np.linalg.inv(np.hstack([l1.b_m, l1.b_um])), p1, p0


def sampled_loop(l1, uncertainty, omega, period, duration, substeps=8):
    """The L1 loop, exact: plant and exosystem propagated by ``expm`` with ``u`` held.

    Returns the times, the states at the samples, the prediction errors ``|x_hat - x|``
    at the samples and ``sup |B sigma|`` over the run (``substeps`` points per period),
    ``B sigma = g(t, x) + b_m (omega - omega_0) u``: what the predictor must estimate.
    """
    n, m = l1.b_m.shape
    q = uncertainty.s.shape[0]
    generator = np.zeros((n + q + m, n + q + m))
    generator[:n, :n] = l1.A_m + uncertainty.theta
    generator[:n, n : n + q] = uncertainty.e
    generator[n : n + q, n : n + q] = uncertainty.s
    generator[:n, n + q :] = omega * l1.b_m
    step = scipy.linalg.expm(generator * (period / substeps))
    a_d, b_d = step[: n + q, : n + q], step[: n + q, n + q :]
    z = np.concatenate([np.zeros(n), uncertainty.w0])
    l1.reset(np.zeros(n))
    states, errors, largest = [z[:n].copy()], [0.0], 0.0
    for k in range(round(duration / period)):
        u = l1.update(z[:n], gait(k * period))
        predicted = l1.x_hat  # x_hat((k + 1) T)
        for _ in range(substeps):
            g = uncertainty.theta @ z[:n] + uncertainty.e @ z[n:]
            largest = max(largest, np.abs(g + (omega - l1.input_gain) * (l1.b_m @ u)).max())
            z = a_d @ z + b_d @ u
        states.append(z[:n].copy())
        errors.append(np.abs(predicted - z[:n]).max())
    times = period * np.arange(len(states))
    return times, np.array(states), np.array(errors), largest


def gamma_0(a_m, period):
    """``int_0^T ||e^{A_m s}||_inf ds``: ``|x_hat - x|`` at the samples <= this ``sup |B sigma|``.

    The exact law cancels ``e^{A_m T} x_tilde(iT)``, so ``x_tilde((i+1)T) = -int e^{A_m
    ((i+1)T - t)} B sigma(t) dt`` over one period (Hovakimyan & Cao 2010, Sec. 3.3).
    """
    grid = np.linspace(0.0, period, 201)
    norms = [np.abs(scipy.linalg.expm(a_m * t)).sum(axis=1).max() for t in grid]
    return float(np.trapezoid(norms, grid))


def _integrate(rhs, y0, times):
    sol = solve_ivp(
        rhs, (0.0, times[-1]), y0, method="DOP853", rtol=1e-11, atol=1e-13, t_eval=times
    )
    assert sol.success
    return sol.y


def reference_fixed(l1, uncertainty, times):
    """Reference system of the paper's architecture: the true f through C1 and C2 H_m^-1 H_um.

    ``u = K_g r - C1 f_m - C2 (P1 s + P0) f_um`` with ``C = n0 / (s^2 + d1 s + d0)`` in
    controllable form; ``s C2 f_um`` is read off C2's state derivative (no derivative of f).
    """
    (n0,), (_, d1, d0) = PAPER_FILTER
    n, m = l1.b_m.shape
    q = uncertainty.s.shape[0]
    b_inv, p1, p0 = uncertainty.split(l1)

    def rhs(t, y):
        x, w = y[:n], y[n : n + q]
        c1, dc1, c2, dc2 = np.split(y[n + q :], 4)
        f = b_inv @ (uncertainty.theta @ x + uncertainty.e @ w)
        f_m, f_um = f[:m], f[m:]
        u = l1.K_g @ gait(t) - n0 * c1 - n0 * (p1 @ dc2 + p0 @ c2)
        dx = l1.A_m @ x + l1.b_m @ (u + f_m) + l1.b_um @ f_um
        return np.concatenate(
            [dx, uncertainty.s @ w, dc1, f_m - d1 * dc1 - d0 * c1, dc2, f_um - d1 * dc2 - d0 * c2]
        )

    y0 = np.concatenate([np.zeros(n), uncertainty.w0, np.zeros(4 * m)])
    return _integrate(rhs, y0, times)[:n].T


def reference_input_gain(l1, uncertainty, gain, omega, times):
    """Reference system of ``u = K_g r / omega_0 - K D(s) eta``, D = 1/s, true ``omega`` and f.

    ``eta = omega u_fb + (omega / omega_0 - 1) K_g r + f_m + (P1 s + P0) f_um`` (what the
    predictor's uncertainty is on this plant); with ``v = u_fb + K P1 f_um`` the integrator
    is ``v' = -K (omega u_fb + (omega / omega_0 - 1) K_g r + f_m + P0 f_um)``.
    """
    n, m = l1.b_m.shape
    q = uncertainty.s.shape[0]
    b_inv, p1, p0 = uncertainty.split(l1)
    nominal = l1.input_gain

    def rhs(t, y):
        x, w, v = y[:n], y[n : n + q], y[n + q :]
        f = b_inv @ (uncertainty.theta @ x + uncertainty.e @ w)
        f_m, f_um = f[:m], f[m:]
        feedback = v - gain * (p1 @ f_um)
        r = l1.K_g @ gait(t)
        dx = l1.A_m @ x + l1.b_m @ (omega * (r / nominal + feedback) + f_m) + l1.b_um @ f_um
        eta = omega * feedback + (omega / nominal - 1.0) * r + f_m + p0 @ f_um
        return np.concatenate([dx, uncertainty.s @ w, -gain * eta])

    y0 = np.concatenate([np.zeros(n), uncertainty.w0, np.zeros(m)])
    return _integrate(rhs, y0, times)[:n].T


def reference_input_norm(l1, gain, omega):
    """``||H_xm R K_g||_L1``, ``R = (omega / omega_0)(s + omega_0 K) / (s + omega K)`` per channel.

    The reference system's response to r (K_g r / omega_0 outside the filter, true gain
    omega): ``omega u + f_m = R K_g r + (1 - C) f_m - C H_m^-1 H_um f_um``.
    """
    n, m = l1.b_m.shape
    ratio, nominal = omega / l1.input_gain, l1.input_gain
    # xi' = -omega K xi + (omega_0 - omega) K K_g r, R K_g r = ratio (xi + K_g r)
    a = np.block([[l1.A_m, ratio * l1.b_m], [np.zeros((m, n)), -omega * gain * np.eye(m)]])
    b = np.vstack([ratio * l1.b_m @ l1.K_g, (nominal - omega) * gain * l1.K_g])
    c = np.hstack([np.eye(n), np.zeros((n, m))])
    return l1_norm((a, b, c, np.zeros((n, m)))).value


# -- (a) the L1-norm condition -------------------------------------------------------------


@pytest.mark.slow
def test_when_the_condition_holds_the_adaptive_loop_is_stable_within_the_bound(design):
    # f_m = c dphi, a negative joint damping (L = c in the infinity norm) that destabilises
    # the state feedback alone; input gain omega = 0.6 on u, inside the design's set [0.5, 1]
    period, gain, omega = 0.0025, 150.0, 0.6
    controller = input_gain_design(design, period, gain)
    l1 = controller.l1
    matched = np.hstack([np.zeros((JOINTS, JOINTS)), NEGATIVE_DAMPING * np.eye(JOINTS)])
    theta = l1.b_m @ matched  # g = b_m f_m in the state equation
    lipschitz = np.abs(matched).sum(axis=1).max()  # induced infinity norm: c
    assert np.linalg.eigvals(l1.A_m + theta).real.max() > 1.0  # unstable without adaptation
    # the condition, its filter read from the design (K, D = 1/s, set [0.5, 1])
    condition = l1_condition(controller, UncertaintySet(lipschitz, 0.0))
    assert condition.holds and condition.worst == "uniform 0"  # slowest filter, omega_l K
    # the loop is LTI: its sampled transition matrix (plant ZOH, controller's discrete form)
    phi, gamma = zoh_discretize(l1.A_m + theta, omega * l1.b_m, sample_time=period)
    system = l1.as_state_space()
    a, b, c, d = (np.asarray(mat) for mat in (system.A, system.B, system.C, system.D))
    n = phi.shape[0]
    loop = np.block([[phi + gamma @ d[:, :n], gamma @ c], [b[:, :n], a]])
    assert np.abs(np.linalg.eigvals(loop)).max() < 1.0
    # the small-gain bound of the reference system, x(0) = 0, f(0) = 0:
    # ||x_ref|| <= ||H_xm R K_g||_L1 ||r|| / (1 - lambda) (Hovakimyan & Cao 2010, ch. 2-3)
    bound = reference_input_norm(l1, gain, omega) * (math.pi / 10) / (1.0 - condition.value)
    uncertainty = Uncertainty(theta, forcing=False)
    _, states, _, _ = sampled_loop(l1, uncertainty, omega, period, 10.0, substeps=1)
    assert np.abs(states).max() < bound  # measured 1.13 against 4.60
    assert np.abs(states[-400:]).max() > 0.5  # it tracks the gait (not a decayed state)


@pytest.mark.slow
def test_condition_falls_as_the_filter_bandwidth_grows(design):
    # G_m = H_xm (1 - C), C = omega K / (s + omega K): a faster filter passes less of f_m;
    # over the set the worst case is the slowest filter, so lambda depends on omega_l K only
    bounds = UncertaintySet(NEGATIVE_DAMPING, 0.0)
    slow = l1_condition(input_gain_design(design, 0.0025, 75.0), bounds)
    middle = l1_condition(input_gain_design(design, 0.0025, 150.0), bounds)
    # the bandwidth helper: K D(s) -> K D(s / 2) is K -> 2 K for D = 1/s
    fast = l1_condition(scaled_filters(input_gain_design(design, 0.0025, 150.0), 2.0), bounds)
    assert 1.0 > slow.value > middle.value > fast.value  # 0.815, 0.494, 0.283
    cases = {label: value for label, _, _, value in middle.cases}
    assert fast.value == pytest.approx(cases["uniform 1"], rel=1e-9)  # 2 K omega_l = K
    narrow = input_gain_design(design, 0.0025, 75.0, gain_set=(1.0, 1.0))
    assert l1_condition(narrow, bounds).value == pytest.approx(middle.value, rel=1e-9)


# -- (b) the distance to the reference system as T shrinks --------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("architecture", ["fixed", "input_gain"])
def test_distance_to_the_reference_system_is_first_order_in_the_sample_time(design, architecture):
    # the theory: |x_hat - x| <= gamma_0(T) and |x - x_ref| <= gamma_1(T), both -> 0 as
    # T -> 0; gamma_0 = O(T) for the piecewise-constant law, so the order is 1. Filter
    # poles times T (15 T, omega K T = 24 T) are at most 0.5 here, which bends the pairwise
    # slope by up to 0.15 at the coarse end (measured: 1.05, 1.02, 1.01 fixed; 0.86, 0.93,
    # 0.97 input gain K = 40, omega = 0.6)
    uncertainty = Uncertainty.smooth()
    distances, predictions = [], []
    for period in PERIODS:
        if architecture == "fixed":
            l1, omega = JointL1Controller(design, period).l1, 1.0
        else:
            l1, omega = input_gain_design(design, period, 40.0).l1, 0.6
        times, states, errors, largest = sampled_loop(l1, uncertainty, omega, period, DURATION)
        if architecture == "fixed":
            reference = reference_fixed(l1, uncertainty, times)
        else:
            reference = reference_input_gain(l1, uncertainty, 40.0, omega, times)
        distances.append(np.abs(states - reference).max())
        predictions.append(errors.max())
        assert errors.max() <= gamma_0(l1.A_m, period) * largest  # measured ratio 0.51-0.90
    log_t = np.log(PERIODS)
    for values in (distances, predictions):
        assert np.all(np.diff(values) < 0)
        order = np.polyfit(log_t, np.log(values), 1)[0]
        assert 0.85 < order < 1.15
        finest = np.diff(np.log(values))[-1] / np.diff(log_t)[-1]
        assert 0.9 < finest < 1.1  # the asymptotic order
    assert distances[-1] < 0.01 * np.abs(states).max()
