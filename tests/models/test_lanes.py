"""The lane kernels (uwsnake.models.compiled.rk4_lanes, dopri_lanes) against the single-run ones.

A run's result must not depend on its batch, its lane or B: bit for bit the single-run
kernel's (rk4_interval, dopri_interval), whatever runs sit beside it, including runs that stop
(a non-finite state) and runs left inactive.
"""

from __future__ import annotations

import numpy as np
import pytest

from uwsnake import FullModel, SnakeParams
from uwsnake.models.compiled import (
    SINCOS_MODES,
    dopri_interval,
    dopri_lanes,
    rk4_interval,
    rk4_lanes,
)


def _runs(n_links, count, seed):
    """``count`` runs of one robot size: states, torques, rate terms, coefficients (one a row)."""
    rng = np.random.default_rng(seed)
    base = SnakeParams.paper().replace(n_links=n_links)
    model = FullModel(base)
    states = np.array(
        [
            np.concatenate([rng.uniform(-1, 1, n_links + 2), rng.normal(0, 1, n_links + 2)])
            for _ in range(count)
        ]
    )
    torques = rng.normal(0.0, 1.0, (count, n_links - 1))
    rates = rng.normal(0.0, 0.1, (count, 2 * n_links + 4))
    coefs = np.array(
        [
            model.coefficients(
                base.replace(
                    c_n=base.c_n * rng.uniform(0.7, 1.3),
                    mu_t=rng.uniform(0.0, 0.2),
                    current=tuple(rng.uniform(-0.2, 0.2, 2)),
                )
            )
            for _ in range(count)
        ]
    )
    return model, states, torques, rates, coefs


def _lanes(rows):
    """Runs as rows -> the lane layout (component, run), contiguous."""
    return np.array(rows.T, order="C")  # a copy: the kernels advance it in place


@pytest.mark.parametrize(("n_links", "count"), [(2, 3), (9, 1), (9, 13), (20, 9)])
def test_rk4_lanes_are_the_single_run_kernel_bit_for_bit(n_links, count):
    model, states, torques, rates, coefs = _runs(n_links, count, seed=count)
    x = _lanes(states)
    active = np.ones(count, dtype=np.bool_)
    active[count // 2] = count == 1  # one run left alone (unless it is the only one)
    rk4_lanes(x, _lanes(torques), _lanes(rates), 2e-3, 7, _lanes(coefs), model.geometry[0], active)
    for j in range(count):
        expected = (
            rk4_interval(states[j], torques[j], rates[j], 2e-3, 7, coefs[j], model.geometry)
            if active[j]
            else states[j]
        )
        assert np.array_equal(x[:, j], expected), j


def test_a_run_s_bits_do_not_depend_on_its_lane_or_batch():
    model, states, torques, rates, coefs = _runs(9, 11, seed=4)
    half = model.geometry[0]
    results = []
    for order in (np.arange(11), np.arange(11)[::-1], np.roll(np.arange(11), 5)):
        x = _lanes(states[order])
        h = np.full(11, 0.01)
        dopri_lanes(
            x, _lanes(torques[order]), _lanes(rates[order]), 0.02, h, 1e-8, 1e-10,
            _lanes(coefs[order]), half, np.ones(11, dtype=np.bool_),
        )  # fmt: skip
        results.append(x[:, np.argsort(order)])
    assert np.array_equal(results[0], results[1]) and np.array_equal(results[0], results[2])


@pytest.mark.parametrize(("n_links", "count"), [(3, 5), (9, 17)])
def test_dopri_lanes_are_the_single_run_integrator_bit_for_bit(n_links, count):
    model, states, torques, rates, coefs = _runs(n_links, count, seed=10 + count)
    x = _lanes(states)
    h = np.linspace(0.002, 0.02, count)  # each run its own trial step, so their steps differ
    first = h.copy()
    steps = dopri_lanes(
        x, _lanes(torques), _lanes(rates), 0.03, h, 1e-9, 1e-11, _lanes(coefs),
        model.geometry[0], np.ones(count, dtype=np.bool_),
    )  # fmt: skip
    assert len(set(steps.tolist())) > 1  # the runs took different numbers of steps
    for j in range(count):
        y, h_next, taken = dopri_interval(
            states[j], torques[j], rates[j], 0.03, first[j], 1e-9, 1e-11, coefs[j],
            model.geometry,
        )  # fmt: skip
        assert np.array_equal(x[:, j], y) and h[j] == h_next and steps[j] == taken, j


def test_a_run_that_blows_up_stops_as_alone_and_leaves_the_others():
    model, states, torques, rates, coefs = _runs(9, 4, seed=1)
    torques[2] = 1e200  # this run's state overflows in the first steps
    x = _lanes(states)
    rk4_lanes(x, _lanes(torques), _lanes(rates), 1e-3, 20, _lanes(coefs), model.geometry[0],
              np.ones(4, dtype=np.bool_))  # fmt: skip
    for j in range(4):
        expected = rk4_interval(
            states[j], torques[j], rates[j], 1e-3, 20, coefs[j], model.geometry
        )
        assert np.array_equal(x[:, j], expected, equal_nan=True), j
    assert not np.all(np.isfinite(x[:, 2])) and np.all(np.isfinite(x[:, [0, 1, 3]]))


def test_the_old_batch_module_still_answers_with_a_deprecation_warning():
    from uwsnake.sim import _batch_runs, batch_runs

    with pytest.warns(DeprecationWarning, match="uwsnake.sim.batch_runs.simulate_batch"):
        assert batch_runs.simulate_batch is _batch_runs.simulate_batch


def _angles():
    """10^5 angles: tiny to large magnitudes of both signs, near multiples of pi/2, random."""
    rng = np.random.default_rng(7)
    magnitudes = np.logspace(-8, 5, 30_000)
    quarter = np.arange(-5000, 5000) * (np.pi / 2)
    near = np.concatenate([quarter, quarter + 1e-9, np.nextafter(quarter, np.inf)])
    return np.concatenate(
        [magnitudes, -magnitudes, near, rng.uniform(-10, 10, 40_000 - near.size)]
    )


def test_the_kernels_fused_sine_and_cosine_are_the_c_library_s_bit_for_bit():
    # LLVM fuses the kernels' np.sin and np.cos of one angle into one sincos call; the C
    # library's separate sin and cos (math.sin, math.cos) must give the same bits
    import math

    from numba import njit

    @njit
    def fused(angles, sines, cosines):
        for i in range(angles.shape[0]):
            cosines[i] = np.cos(angles[i])
            sines[i] = np.sin(angles[i])

    angles = _angles()
    sines, cosines = np.empty_like(angles), np.empty_like(angles)
    fused(angles, sines, cosines)
    assert angles.size == 100_000
    assert np.array_equal(sines, [math.sin(a) for a in angles])
    assert np.array_equal(cosines, [math.cos(a) for a in angles])


# the polynomial sine and cosine (sincos=1, uwsnake.models._sincos): bits independent of the
# batch, within a bound of the C library's mode, the library's past the reduction's range


def _polynomial_rk4(states, torques, rates, coefs, half, steps=50):
    x = _lanes(states)
    active = np.ones(len(states), dtype=np.bool_)
    rk4_lanes(x, _lanes(torques), _lanes(rates), 1e-3, steps, _lanes(coefs), half, active,
              SINCOS_MODES["polynomial"])  # fmt: skip
    return x


def test_polynomial_mode_a_run_s_bits_do_not_depend_on_its_batch_lane_or_b():
    model, states, torques, rates, coefs = _runs(9, 37, seed=23)
    half = model.geometry[0]
    every = _polynomial_rk4(states, torques, rates, coefs, half)
    rng = np.random.default_rng(0)
    for batch in (1, 5, 16):
        pick = rng.choice(37, batch, replace=False)  # other runs beside it, in other lanes
        alone = _polynomial_rk4(states[pick], torques[pick], rates[pick], coefs[pick], half)
        assert np.array_equal(alone, every[:, pick]), batch
    order = rng.permutation(37)
    h = np.full(37, 0.01)
    x = _lanes(states[order])
    dopri_lanes(x, _lanes(torques[order]), _lanes(rates[order]), 0.02, h, 1e-8, 1e-10,
                _lanes(coefs[order]), half, np.ones(37, dtype=np.bool_), 1)  # fmt: skip
    for batch in (1, 16):
        y, h_one = _lanes(states[order[:batch]]), np.full(batch, 0.01)
        dopri_lanes(y, _lanes(torques[order[:batch]]), _lanes(rates[order[:batch]]), 0.02, h_one,
                    1e-8, 1e-10, _lanes(coefs[order[:batch]]), half,
                    np.ones(batch, dtype=np.bool_), 1)  # fmt: skip
        assert np.array_equal(y, x[:, :batch]) and np.array_equal(h_one, h[:batch]), batch


def _swim(states, coefs, half, amplitudes, sincos):
    """2 s of a travelling torque wave (0.2-0.5 N m, held 10 ms at a time), 1 ms RK4 steps."""
    x = _lanes(states)
    runs, joints = len(states), states.shape[1] // 2 - 3
    rates, active = np.zeros_like(x), np.ones(runs, dtype=np.bool_)
    for k in range(200):
        wave = np.sin(np.pi * 0.01 * k + np.arange(joints)[:, None] * np.pi / 4)
        u = np.ascontiguousarray(amplitudes * wave)
        rk4_lanes(x, u, rates, 1e-3, 10, _lanes(coefs), half, active, sincos)
    return x


def test_polynomial_mode_stays_within_rounding_of_the_library_mode_over_2_s():
    model, states, _, _, coefs = _runs(9, 16, seed=1)
    states[:, :9] *= 0.3  # link angles within +-0.3 rad, velocities within a few 0.1 /s
    states[:, 11:] *= 0.1
    amplitudes = np.random.default_rng(1).uniform(0.2, 0.5, 16)
    half = model.geometry[0]
    library = _swim(states, coefs, half, amplitudes, SINCOS_MODES["libm"])
    polynomial = _swim(states, coefs, half, amplitudes, SINCOS_MODES["polynomial"])
    gap = np.abs(polynomial - library).max(axis=1)
    # measured 9.6e-14 (angles, positions) and 5.1e-13 (velocities, up to 14 rad/s): the
    # library's mode started 1 ulp away moves by 6.2e-14 and 3.7e-13, so the sines' 1-ulp
    # differences (in 3 % of them) are the integration's own rounding, amplified as it is;
    # 1e-11 leaves 20 times that for other seeds and robots
    assert 0.0 < gap.max() <= 1e-11, gap


def test_polynomial_mode_past_the_reduction_s_range_is_the_library_s():
    # every link far past 2^20 rad (a stage moves it by less than a radian): each sine and
    # cosine is the C library's, so the whole run is the library mode's, bit for bit
    model, states, torques, rates, coefs = _runs(9, 5, seed=3)
    states[:, :9] += 3e6
    half = model.geometry[0]
    x = _lanes(states)
    rk4_lanes(x, _lanes(torques), _lanes(rates), 1e-3, 50, _lanes(coefs), half,
              np.ones(5, dtype=np.bool_))  # fmt: skip
    assert np.array_equal(_polynomial_rk4(states, torques, rates, coefs, half), x)


def test_an_unknown_sincos_mode_is_refused():
    model, states, torques, rates, coefs = _runs(3, 2, seed=0)
    with pytest.raises(ValueError, match=r"sincos must be 0 \(the C library.s\) or 1 "):
        rk4_lanes(_lanes(states), _lanes(torques), _lanes(rates), 1e-3, 1, _lanes(coefs),
                  model.geometry[0], np.ones(2, dtype=np.bool_), 2)  # fmt: skip
    assert SINCOS_MODES == {"libm": 0, "polynomial": 1}
