"""The O(n) kernel of the full model against the dense formulation it replaced and the reference.

``uwsnake.models._full_kernel`` solves Newton-Euler per link with the joint forces from a block
tridiagonal system; ``tests/oracles/dense_kernel.py`` is the former kernel (generalised
coordinates, dense mass matrix, Cholesky) and ``tests/oracles/reference_model.py`` the
maximal-coordinates model with one KKT solve. The new kernel must agree with the former to
1e-10 (relative) on random states, torques, rates, currents and state-rate disturbances for n
from 2 to 50, and keep the conservation laws at the long chains the older tests do not reach.
"""

from __future__ import annotations

import pathlib
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uwsnake import FullModel
from uwsnake.models import _full_kernel as kernel
from uwsnake.models.compiled import state_derivative

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "oracles"))
import dense_kernel  # noqa: E402
import reference_model as ref  # noqa: E402
from test_full_model import (  # noqa: E402
    energy_rate,
    fluid_off,
    random_params,
    random_state,
    random_u,
    rel_err,
)

LONG = (20, 50)


def new_accelerations(model, x, u):
    out = np.empty(model.n_links + 2)
    work = kernel.workspace(model.n_links)
    kernel.accelerations_into(x, u, model.coefficient_vector, model.geometry, out, work)
    return out


@pytest.mark.slow
@settings(max_examples=80, deadline=None)
@given(
    n=st.integers(2, 50),
    seed=st.integers(0, 2**32 - 1),
    variant=st.sampled_from(("kelasidi", "invariant")),
    current=st.booleans(),
    rate_scale=st.sampled_from((1e-3, 1.0, 10.0)),
    torque_scale=st.sampled_from((0.0, 1.0, 100.0)),
)
def test_agrees_with_the_dense_formulation(n, seed, variant, current, rate_scale, torque_scale):
    """States, torques and rates at scales where the linear or the quadratic drag dominates."""
    rng = np.random.default_rng(seed)
    params = random_params(rng, n, current=current)
    model = FullModel(params, current_added_mass=variant)
    x = random_state(rng, n)
    x[n + 2 :] *= rate_scale
    u = torque_scale * random_u(rng, n)
    w = rng.normal(0.0, 1.0, 2 * n + 4)  # a state-rate disturbance, as the simulator adds it
    old = dense_kernel.dense_accelerations(model, x, u)
    new = new_accelerations(model, x, u)
    assert rel_err(new, old) <= 1e-10
    # ddp is the mean of the link accelerations: on their scale, not on its own (it is ~0 when
    # the fluid is weak)
    link_scale = np.abs(ref.link_accelerations(params, x, old[:n], old[n:])).max()
    assert np.max(np.abs(new[n:] - old[n:])) <= 1e-10 * link_scale
    # the simulator's path: dx/dt + w through the public door
    dx = np.empty(2 * n + 4)
    state_derivative(x, u, w, model.coefficient_vector, model.geometry, dx)
    expected = np.concatenate([x[n + 2 :], old]) + w
    assert rel_err(dx, expected) <= 1e-10


@pytest.mark.parametrize("variant", ("kelasidi", "invariant"))
@pytest.mark.parametrize("n", LONG)
def test_long_chains_agree_with_the_reference_model(n, variant):
    rng = np.random.default_rng(8000 + n)
    worst = 0.0
    for _ in range(4):
        params = random_params(rng, n)
        model = FullModel(params, current_added_mass=variant)
        x, u = random_state(rng, n), random_u(rng, n)
        expected = ref.reference_rhs(params, x, u, variant)
        worst = max(worst, rel_err(model.rhs(0.0, x, u), expected))
    assert worst <= 1e-10


@pytest.mark.parametrize("n", LONG)
def test_long_chains_without_fluid_keep_momentum_and_power(n):
    rng = np.random.default_rng(8100 + n)
    params = fluid_off(random_params(rng, n))
    model = FullModel(params)
    for _ in range(4):
        x, u = random_state(rng, n), random_u(rng, n)
        dd_th, dd_p = (np.asarray(a) for a in model.accelerations(x, u))
        acc = ref.link_accelerations(params, x, dd_th, dd_p)
        assert np.linalg.norm(dd_p) < 1e-11 * np.abs(acc).max()  # n m ddp = sum of forces = 0
        pos = model.link_positions(x)
        torque = params.mass * (pos[:, 0] * acc[:, 1] - pos[:, 1] * acc[:, 0])
        spin = params.inertia * dd_th
        scale = np.sum(np.abs(torque)) + np.sum(np.abs(spin))
        assert abs(np.sum(torque) + np.sum(spin)) < 1e-11 * scale  # dL/dt = 0
        dke, _ = energy_rate(params, x, dd_th, dd_p)
        power = u @ (x[n + 2 : 2 * n + 1] - x[n + 3 : 2 * n + 2])  # u . dphi
        assert abs(dke - power) < 1e-10 * (abs(power) + np.sum(np.abs(u)))


@pytest.mark.parametrize("n", LONG)
def test_long_chains_power_balance_with_fluid(n):
    """d/dt (T + T_added) = u . dphi + P_drag + extra, the balance of docs/model.md (Energy)."""
    rng = np.random.default_rng(8200 + n)
    params = random_params(rng, n, current=False)
    model = FullModel(params)
    for _ in range(4):
        x, u = random_state(rng, n), random_u(rng, n)
        dd_th, dd_p = (np.asarray(a) for a in model.accelerations(x, u))
        dke, extra = energy_rate(params, x, dd_th, dd_p)
        useful = u @ (x[n + 2 : 2 * n + 1] - x[n + 3 : 2 * n + 2])
        drag = model.hydrodynamic_power(x)
        assert abs(dke - (useful + drag + extra)) < 1e-9 * (abs(useful) + abs(drag) + abs(extra))


def test_a_singular_state_shows_up_as_non_finite_not_an_exception():
    """Infinite rates (a diverged integration) give NaN/inf, which the divergence check sees."""
    model = FullModel(random_params(np.random.default_rng(1), 5))
    x = random_state(np.random.default_rng(2), 5)
    x[7] = np.inf
    out = new_accelerations(model, x, np.zeros(4))
    assert not np.all(np.isfinite(out))
