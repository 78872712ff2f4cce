"""Speed of the sampled-data simulator against the way a user would do it by hand.

Built-in scenario: the paper's robot (n = 9), PD lateral undulation, 120 s, T = 0.01 s. Also the
model kernel alone against the dense formulation it replaced (tests/oracles/dense_kernel.py), the
cost of a long robot against the paper's, one RK4 step against the run budget's cost model, and
paper Case 1 (the L1 controller) in real time.
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp

from uwsnake import FullModel, LateralUndulation, Reference, SnakeParams, simulate
from uwsnake._compiled import njit
from uwsnake.control import JointPD
from uwsnake.control.joint_l1 import JointL1Controller
from uwsnake.experiments import load_scenario
from uwsnake.experiments.assembly import setup_run
from uwsnake.experiments.budget import rk4_step_seconds
from uwsnake.models import _full_kernel as kernel
from uwsnake.models.compiled import SINCOS_MODES, libm_vectorised, rk4_interval, rk4_lanes
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.sim import run_simulation

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests" / "oracles"))
import dense_kernel  # noqa: E402  (the former O(n^3) kernel, kept as the tests' oracle)
from peers.numpy_model import NumpyModel  # noqa: E402  (vectorised numpy, tests/test_peers.py)
from performance_page import row  # noqa: E402

DURATION = 120.0
PERIOD = 0.01
REPEATS = 3
KERNEL_SIZES = (3, 9, 20, 50)
#: Robot sizes at which the run budget's RK4 cost model is checked against the kernel.
BUDGET_SIZES = (9, 60)
#: Repeats of the timings that the targets are judged on (best of, as timeit advises).
TARGET_REPEATS = 5


def _setup(n_links: int = 9):
    params = SnakeParams.paper().replace(n_links=n_links)
    gait = LateralUndulation(n_links - 1)
    return FullModel(params), gait


def by_hand(model: FullModel, gait, duration: float, rhs=None) -> np.ndarray:
    """The MATLAB-style way: solve_ivp RK45 (rtol 1e-6) restarted every sample, torque held.

    ``rhs(t, x, u)`` defaults to uwsnake's compiled ``model.rhs`` (the favourable case for the
    by-hand way); the vectorised numpy peer (benchmarks/peers/) is what a user would write.
    """
    rhs = model.rhs if rhs is None else rhs
    controller = JointPD(model.n_links, PERIOD)
    x = np.zeros(model.state_size)
    n_samples = round(duration / PERIOD)
    states = np.empty((n_samples + 1, model.state_size))
    for k in range(n_samples + 1):
        t = k * PERIOD
        states[k] = x
        if k == n_samples:
            break
        u = controller.update(t, x, gait(t))
        sol = solve_ivp(lambda s, y, u=u: rhs(s, y, u), (t, t + PERIOD), x, rtol=1e-6)
        x = sol.y[:, -1]
    return states


def _timed(function, *args, repeats=REPEATS, **kwargs):
    """Return ``function``'s value and its best wall time over ``repeats`` calls.

    The best of several runs (as :mod:`timeit` advises) filters out the other tenants of a
    shared virtual machine, whose load varies timings by 30 % from one run to the next.
    """
    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        value = function(*args, **kwargs)
        walls.append(time.perf_counter() - start)
    return value, min(walls)


def main() -> dict:
    """Print and return the simulator's speed figures."""
    first_case1 = paper_case1()
    model, gait = _setup()
    simulate(model, JointPD(9, PERIOD), gait, duration=1.0)  # compile (or load the cache)
    simulate(model, JointPD(9, PERIOD), gait, duration=1.0, compiled=False)
    fast, wall_fast = _timed(simulate, model, JointPD(9, PERIOD), gait, duration=DURATION)
    _, wall_python = _timed(
        simulate, model, JointPD(9, PERIOD), gait, duration=DURATION, compiled=False
    )
    rk4, wall_rk4 = _timed(
        simulate, model, JointPD(9, PERIOD), gait, duration=DURATION, integrator="rk4"
    )
    fine, wall_fine = _timed(
        simulate,
        model,
        JointPD(9, PERIOD),
        gait,
        duration=DURATION,
        integrator="rk4",
        substeps=2,
    )
    hand, wall_hand = _timed(by_hand, model, gait, DURATION)
    numpy_rhs = NumpyModel(model.params).rhs
    hand_numpy, wall_numpy = _timed(by_hand, model, gait, DURATION, numpy_rhs, repeats=1)
    exact, wall_exact = _timed(
        simulate,
        model,
        JointPD(9, PERIOD),
        gait,
        repeats=1,
        duration=DURATION,
        integrator="solve_ivp",
        rtol=1e-11,
        atol=1e-13,
    )
    d = model.joint_angles(exact.states)
    error_fast = np.max(np.abs(model.joint_angles(fast.states) - d))
    error_rk4 = np.max(np.abs(model.joint_angles(rk4.states) - d))
    error_fine = np.max(np.abs(model.joint_angles(fine.states) - d))
    error_hand = np.max(np.abs(model.joint_angles(hand) - d))
    error_numpy = np.max(np.abs(model.joint_angles(hand_numpy) - d))
    figures = {
        "uwsnake_wall_s": wall_fast,
        "python_loop_wall_s": wall_python,
        "python_loop_real_time_factor": DURATION / wall_python,
        "uwsnake_real_time_factor": DURATION / wall_fast,
        "by_hand_wall_s": wall_hand,
        "speedup_vs_by_hand": wall_hand / wall_fast,
        "by_hand_numpy_wall_s": wall_numpy,
        "speedup_vs_by_hand_numpy": wall_numpy / wall_fast,
        "by_hand_numpy_max_joint_error_rad": error_numpy,
        "uwsnake_max_joint_error_rad": error_fast,
        "rk4_wall_s": wall_rk4,
        "rk4_max_joint_error_rad": error_rk4,
        "substeps2_wall_s": wall_fine,
        "substeps2_max_joint_error_rad": error_fine,
        "substeps2_speedup_vs_by_hand": wall_hand / wall_fine,
        "by_hand_max_joint_error_rad": error_hand,
        "reference_wall_s": wall_exact,
    }
    print(f"PD lateral undulation, n = 9, {DURATION:g} s simulated, T = {PERIOD} s")
    factor = DURATION / wall_fast
    print(
        f"  uwsnake (default: adaptive Dormand-Prince 5(4)): {wall_fast:7.3f} s wall, "
        f"{factor:6.0f}x real time"
    )
    print(f"  uwsnake with RK4, 1 step per T: {wall_rk4:.3f} s wall, {DURATION / wall_rk4:.0f}x")
    print(
        f"  the same through the Python loop (compiled=False): {wall_python:.3f} s wall, "
        f"{DURATION / wall_python:.0f}x real time"
    )
    print("  by hand (solve_ivp RK45 rtol 1e-6 restarted each T):")
    for label, wall in (("uwsnake's compiled rhs", wall_hand), ("the numpy peer rhs", wall_numpy)):
        print(f"    with {label:22s}: {wall:7.2f} s wall, {wall / wall_fast:6.1f}x slower")
    print(
        f"  max joint-angle error vs DOP853 rtol 1e-11 ({wall_exact:.1f} s): "
        f"uwsnake (default) {error_fast:.2e} rad, RK4 1 step {error_rk4:.2e}, by hand "
        f"{error_hand:.2e} (compiled rhs) and {error_numpy:.2e} rad (numpy rhs)"
    )
    print(
        f"  uwsnake with 2 RK4 steps per T: {wall_fine:.3f} s wall, error {error_fine:.2e} rad, "
        f"{wall_hand / wall_fine:.1f}x faster than by hand with the compiled rhs"
    )
    print("  cost against n (10 s simulated):")
    for n in (5, 9, 20, 50):
        model_n, gait_n = _setup(n)
        simulate(model_n, JointPD(n, PERIOD), gait_n, duration=0.1)
        _, wall = _timed(simulate, model_n, JointPD(n, PERIOD), gait_n, duration=10.0)
        figures[f"real_time_factor_n{n}"] = 10.0 / wall
        print(f"    n = {n:3d}: {wall:6.3f} s wall, {10.0 / wall:6.0f}x real time")
    figures.update(kernel_costs())
    figures.update(rhs_per_call())
    figures.update(lane_costs())
    figures.update(long_robot())
    figures.update(budget_model())
    # a second round a minute after the first (the first is taken at the start): the shared
    # machine's speed drifts by 15 % over minutes, and the target is judged on the better
    figures.update(
        max(first_case1, paper_case1(), key=lambda f: f["paper_case1_real_time_factor"])
    )
    figures.update(l1_closed_loop())
    figures.update(cold_start())
    figures["rows"] = rows(figures)
    return figures


@njit(cache=False)
def _drive(accelerations_into, x0, u, coef, geometry, work, steps):
    """``steps`` explicit Euler steps of 1 us through a kernel: its cost in a dependent chain."""
    x = x0.copy()
    half = x.shape[0] // 2
    acc = np.empty(half)
    for _ in range(steps):
        accelerations_into(x, u, coef, geometry, acc, work)
        for i in range(half):
            x[i] += 1e-6 * x[half + i]
            x[half + i] += 1e-6 * acc[i]
    return x


def kernel_costs() -> dict:
    """One right-hand side of the O(n) kernel and of the dense one, side by side per n."""
    figures = {}
    print("  one right-hand side, O(n) kernel vs the dense mass matrix + Cholesky it replaced:")
    for n in KERNEL_SIZES:
        model = FullModel(SnakeParams.paper().replace(n_links=n))
        rng = np.random.default_rng(n)
        x = np.concatenate([rng.uniform(-1, 1, n + 2), rng.normal(0, 1, n + 2)])
        u, coef = rng.normal(0.0, 1.0, n - 1), model.coefficient_vector
        kernels = {
            "new": (kernel.accelerations_into, model.geometry, kernel.workspace(n)),
            "dense": (
                dense_kernel.accelerations_into,
                dense_kernel.geometry(model.params),
                dense_kernel.workspace(n),
            ),
        }
        steps = max(2000, 200_000 // n)
        best = {}
        for _ in range(2 * TARGET_REPEATS):  # interleaved, so both see the same load
            for name, (function, geometry, work) in kernels.items():
                _, wall = _timed(_drive, function, x, u, coef, geometry, work, steps, repeats=1)
                best[name] = min(best.get(name, np.inf), wall / steps)
        figures[f"rhs_us_n{n}"] = 1e6 * best["new"]
        figures[f"dense_rhs_us_n{n}"] = 1e6 * best["dense"]
        answers = {}
        for name, (function, geometry, work) in kernels.items():
            answers[name] = np.empty(n + 2)
            function(x, u, coef, geometry, answers[name], work)
        gap = np.linalg.norm(answers["new"] - answers["dense"])
        figures[f"rhs_relative_difference_n{n}"] = float(gap / np.linalg.norm(answers["dense"]))
        print(
            f"    n = {n:3d}: {1e6 * best['new']:6.3f} us, dense {1e6 * best['dense']:7.3f} us "
            f"({best['dense'] / best['new']:.1f}x)"
        )
    return figures


def rhs_per_call(n_links: int = 9, calls: int = 2000) -> dict:
    """One right-hand side called from Python: ``FullModel.rhs`` and the numpy peer, per call.

    The by-hand loop calls its right-hand side this way (from ``solve_ivp``), so this is the
    cost that loop pays per evaluation with each of them; interleaved, best of several.
    """
    model, _ = _setup(n_links)
    peer = NumpyModel(model.params)
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(-1, 1, n_links + 2), rng.normal(0, 1, n_links + 2)])
    u = rng.normal(0.0, 1.0, n_links - 1)
    gap = np.max(np.abs(peer.rhs(0.0, x, u) - model.rhs(0.0, x, u)))
    best = {"uwsnake": np.inf, "numpy": np.inf}
    for _ in range(TARGET_REPEATS):
        for name, rhs in (("uwsnake", model.rhs), ("numpy", peer.rhs)):
            start = time.perf_counter()
            for _ in range(calls):
                rhs(0.0, x, u)
            best[name] = min(best[name], (time.perf_counter() - start) / calls)
    print(
        f"  one rhs called from Python, n = {n_links}: FullModel.rhs {1e6 * best['uwsnake']:.2f} "
        f"us, the numpy peer {1e6 * best['numpy']:.1f} us (max difference {gap:.1e})"
    )
    return {
        "python_rhs_us": 1e6 * best["uwsnake"],
        "numpy_peer_rhs_us": 1e6 * best["numpy"],
        "numpy_peer_max_difference": float(gap),
    }


#: Batch sizes of the lane kernel's cost row (runs advanced together, one per vector lane).
LANE_BATCHES = (8, 16, 64)
#: Batch sizes of the rows with the lanes' polynomial sine and cosine (``sincos=1``).
POLYNOMIAL_BATCHES = (16, 64)


def lane_costs(n_links: int = 9, rounds: int = 2 * TARGET_REPEATS) -> dict:
    """RK4 steps of B runs in vector lanes (``rk4_lanes``) against one run alone, per run.

    Both advance the same states over the same steps; the rounds interleave the two (and, at
    the ``POLYNOMIAL_BATCHES``, the lanes with the polynomial sine and cosine), so that all
    see the same load, and each keeps its best. The polynomial mode's accuracy is its largest
    difference from the C library's mode in the timed run's final states.
    """
    model, _ = _setup(n_links)
    rng = np.random.default_rng(3)
    size, half = model.state_size, model.geometry[0]
    figures = {}
    single_best = np.inf
    steps = 2000
    x0 = np.concatenate([rng.uniform(-0.3, 0.3, n_links + 2), rng.normal(0, 0.3, n_links + 2)])
    u, w = np.zeros(n_links - 1), np.zeros(size)
    rk4_interval(x0, u, w, 1e-4, 1, model.coefficient_vector, model.geometry)
    for batch in LANE_BATCHES:
        lanes = np.ascontiguousarray(np.tile(x0[:, None], (1, batch)))
        coefs = np.ascontiguousarray(np.tile(model.coefficient_vector[:, None], (1, batch)))
        lane_u, lane_w = np.zeros((n_links - 1, batch)), np.zeros((size, batch))
        active = np.ones(batch, dtype=np.bool_)
        modes = ("libm", "polynomial") if batch in POLYNOMIAL_BATCHES else ("libm",)
        best = dict.fromkeys(modes, np.inf)
        final = {}
        lane_steps = max(50, steps // batch)
        for mode in modes:
            rk4_lanes(lanes.copy(), lane_u, lane_w, 1e-4, 1, coefs, half, active,
                      SINCOS_MODES[mode])  # fmt: skip
        for _ in range(rounds):
            start = time.perf_counter()
            rk4_interval(x0, u, w, 1e-4, steps, model.coefficient_vector, model.geometry)
            single_best = min(single_best, (time.perf_counter() - start) / steps)
            for mode in modes:
                state = lanes.copy()
                start = time.perf_counter()
                rk4_lanes(state, lane_u, lane_w, 1e-4, lane_steps, coefs, half, active,
                          SINCOS_MODES[mode])  # fmt: skip
                best[mode] = min(best[mode], (time.perf_counter() - start) / (lane_steps * batch))
                final[mode] = state
        figures[f"lane_rk4_step_us_b{batch}"] = 1e6 * best["libm"]
        if "polynomial" in modes:
            figures[f"lane_polynomial_rk4_step_us_b{batch}"] = 1e6 * best["polynomial"]
            gap = np.abs(final["polynomial"] - final["libm"]).max()
            figures[f"lane_polynomial_max_difference_b{batch}"] = float(gap)
            figures[f"lane_polynomial_timed_steps_b{batch}"] = lane_steps
    figures["lane_single_rk4_step_us"] = 1e6 * single_best
    figures["lane_libm_vectorised"] = libm_vectorised()
    print(
        "  one RK4 step per run in vector lanes, n = 9: "
        + ", ".join(f"B = {b}: {figures[f'lane_rk4_step_us_b{b}']:.3f} us" for b in LANE_BATCHES)
        + ", polynomial sine/cosine "
        + ", ".join(
            f"B = {b}: {figures[f'lane_polynomial_rk4_step_us_b{b}']:.3f} us"
            for b in POLYNOMIAL_BATCHES
        )
        + f"; one run alone {1e6 * single_best:.3f} us"
    )
    return figures


def long_robot() -> dict:
    """A 20 s PD run at n = 50 against the same at n = 9 (wall time, best of several)."""
    runs = {}
    for n in (9, 50):
        model, gait = _setup(n)
        simulate(model, JointPD(n, PERIOD), gait, duration=0.1)
        runs[n] = (model, gait)
    best = {}
    for _ in range(TARGET_REPEATS):
        for n, (model, gait) in runs.items():
            _, wall = _timed(simulate, model, JointPD(n, PERIOD), gait, duration=20.0, repeats=1)
            best[n] = min(best.get(n, np.inf), wall)
    print(
        f"  20 s PD run: n = 9 {best[9]:.4f} s, n = 50 {best[50]:.4f} s "
        f"({best[50] / best[9]:.2f}x the cost)"
    )
    return {"pd20_wall_s_n9": best[9], "pd20_wall_s_n50": best[50]}


def budget_model() -> dict:
    """One RK4 step of the compiled model against the run budget's cost model."""
    figures = {}
    for n in BUDGET_SIZES:
        model = FullModel(SnakeParams(n_links=n))
        x = model.layout.straight(0.0, position=(0.0, 0.0), velocity=(0.0, 0.0))
        u, w = np.zeros(n - 1), np.zeros(model.state_size)
        args = (model.coefficient_vector, model.geometry)
        rk4_interval(x, u, w, 1e-4, 1, *args)  # compile or load
        steps = 20000 if n < 20 else 2000
        _, wall = _timed(rk4_interval, x, u, w, 1e-4, steps, *args, repeats=TARGET_REPEATS)
        figures[f"rk4_step_us_n{n}"] = 1e6 * wall / steps
        figures[f"rk4_step_modelled_us_n{n}"] = 1e6 * rk4_step_seconds(n)
        print(
            f"  one RK4 step, n = {n}: {1e6 * wall / steps:.3f} us, the budget's model "
            f"{1e6 * rk4_step_seconds(n):.3f} us"
        )
    return figures


def paper_case1() -> dict:
    """Paper Case 1 (joint L1, 20 s) warm through ``run_simulation``: real-time factor, error."""
    scenario = load_scenario("paper-case1")
    simulation = setup_run(scenario).simulation
    run_simulation(simulation)  # compile (or load the cache)
    walls, cpus = [], []
    for _ in range(TARGET_REPEATS):
        start, cpu = time.perf_counter(), time.thread_time()
        result = run_simulation(simulation)
        walls.append(time.perf_counter() - start)
        cpus.append(time.thread_time() - cpu)
    exact = run_simulation(
        setup_run(
            scenario.with_overrides(
                {
                    "simulation.integrator": "solve_ivp",
                    "simulation.rtol": 1e-10,
                    "simulation.atol": 1e-12,
                }
            )
        ).simulation
    )
    error = float(np.max(np.abs(result.joint_angles - exact.joint_angles)))
    print(
        f"  paper-case1 ({scenario.duration:g} s, warm, best of {TARGET_REPEATS}): "
        f"{min(walls):.4f} s wall, {scenario.duration / min(walls):.0f}x real time "
        f"(CPU time {min(cpus):.4f} s: {scenario.duration / min(cpus):.0f}x); max joint error "
        f"vs DOP853 rtol 1e-10 {error:.2e} rad"
    )
    return {
        "paper_case1_wall_s": min(walls),
        "paper_case1_real_time_factor": scenario.duration / min(walls),
        "paper_case1_cpu_real_time_factor": scenario.duration / min(cpus),
        "paper_case1_max_joint_error_rad": error,
    }


def rows(figures: dict) -> list[dict]:
    """The table rows (ratios: bigger is better)."""
    hand_error = figures["by_hand_numpy_max_joint_error_rad"]
    default_error = figures["uwsnake_max_joint_error_rad"]
    speedup = figures["speedup_vs_by_hand_numpy"]
    out = [
        row(
            f"PD demo (n = 9, {DURATION:g} s): default (adaptive, compiled loop) vs by hand",
            figures["uwsnake_wall_s"],
            "s",
            peer="by hand: solve_ivp RK45 rtol 1e-6 restarted every sample, vectorised numpy "
            "rhs (benchmarks/peers/)",
            peer_value=figures["by_hand_numpy_wall_s"],
            ratio=speedup,
            target=">= 100x at equal accuracy",
            holds=bool(speedup >= 100.0 and default_error <= hand_error),
            accuracy=f"max joint error vs DOP853 rtol 1e-11: {default_error:.1e} rad, "
            f"by hand {hand_error:.1e} rad",
        ),
        row(
            f"PD demo (n = 9, {DURATION:g} s): default vs by hand with uwsnake's compiled rhs",
            figures["uwsnake_wall_s"],
            "s",
            peer="by hand: solve_ivp RK45 rtol 1e-6 restarted every sample, compiled rhs",
            peer_value=figures["by_hand_wall_s"],
            ratio=figures["speedup_vs_by_hand"],
            accuracy=f"by hand {figures['by_hand_max_joint_error_rad']:.1e} rad",
        ),
    ]
    out.append(
        row(
            "one right-hand side, n = 9, called from Python (`FullModel.rhs`, as solve_ivp calls "
            "it)",
            figures["python_rhs_us"],
            "us",
            peer="vectorised numpy rhs (benchmarks/peers/numpy_model.py)",
            peer_value=figures["numpy_peer_rhs_us"],
            ratio=figures["numpy_peer_rhs_us"] / figures["python_rhs_us"],
            accuracy=f"max difference {figures['numpy_peer_max_difference']:.0e} "
            "(tests/test_peers.py holds it to 1e-8)",
        )
    )
    for n in KERNEL_SIZES:
        new, dense = figures[f"rhs_us_n{n}"], figures[f"dense_rhs_us_n{n}"]
        out.append(
            row(
                f"one right-hand side of the full model, n = {n} (O(n) kernel)",
                new,
                "us",
                peer="dense mass matrix + Cholesky (the former kernel)",
                peer_value=dense,
                ratio=dense / new,
                accuracy=f"relative difference {figures[f'rhs_relative_difference_n{n}']:.0e} "
                "at the timed state (tests hold it to 1e-10)",
            )
        )
    single = figures["lane_single_rk4_step_us"]
    lane_modes = [(batch, "libm") for batch in LANE_BATCHES]
    lane_modes += [(batch, "polynomial") for batch in POLYNOMIAL_BATCHES]
    for batch, mode in lane_modes:
        if mode == "libm":
            lane = figures[f"lane_rk4_step_us_b{batch}"]
            how = "vectorised" if figures.get("lane_libm_vectorised") else "called"
            kind = f" (`rk4_lanes`, the C library's sine/cosine {how})"
            accuracy = "each run bit-identical to it alone (tests/models/test_lanes.py)"
        else:
            lane = figures[f"lane_polynomial_rk4_step_us_b{batch}"]
            gap = figures[f"lane_polynomial_max_difference_b{batch}"]
            timed = figures[f"lane_polynomial_timed_steps_b{batch}"]
            kind = ", polynomial sine/cosine (`sincos=1`)"
            accuracy = (
                f"max state difference from the C library's sine/cosine (`sincos=0`) after "
                f"the timed {timed} steps of 0.1 ms: {gap:.1e} (each sine/cosine within 1 ulp "
                "of it; 2 s of swimming: 5e-13, tests/models/test_lanes.py)"
            )
        out.append(
            row(
                f"one RK4 step per run, n = 9, B = {batch} runs in vector lanes{kind}, "
                "interleaved best of 10",
                lane,
                "us",
                peer="one run alone (`rk4_interval`)",
                peer_value=single,
                ratio=lane / single,
                target="<= 0.35x" if batch == 16 else None,
                holds=bool(lane / single <= 0.35) if batch == 16 else None,
                accuracy=accuracy,
            )
        )
    cost = figures["pd20_wall_s_n50"] / figures["pd20_wall_s_n9"]
    out.append(
        row(
            "20 s PD run at n = 50: cost relative to n = 9",
            cost,
            "x",
            target="<= 8x",
            holds=bool(cost <= 8.0),
        )
    )
    for n in BUDGET_SIZES:
        measured, modelled = figures[f"rk4_step_us_n{n}"], figures[f"rk4_step_modelled_us_n{n}"]
        out.append(
            row(
                f"one RK4 step, n = {n}: the run budget's cost model (experiments/budget.py)",
                measured,
                "us",
                peer="modelled",
                peer_value=modelled,
                ratio=measured / modelled,
                target="0.2x to 5x",
                holds=bool(0.2 <= measured / modelled <= 5.0),
            )
        )
    factor = figures["paper_case1_real_time_factor"]
    out.append(
        row(
            f"paper-case1 (joint L1, 20 s), warm, best of 2 rounds of {TARGET_REPEATS} a minute "
            "apart: real-time factor",
            factor,
            "x real time",
            target=">= 1000x",
            holds=bool(factor >= 1000.0),
            accuracy=f"max joint error {figures['paper_case1_max_joint_error_rad']:.1e} rad vs "
            "DOP853 rtol 1e-10",
        )
    )
    return out


def l1_closed_loop() -> dict:
    """The joint L1 closed loop on the full model (n = 9, 120 s, T = 0.01 s)."""
    model, gait = _setup()
    controller = JointL1Controller(SimplifiedModel(model.params), PERIOD)
    simulate(model, controller, gait, duration=1.0)
    simulate(model, controller, gait, duration=1.0, compiled=False)
    _, wall = _timed(simulate, model, controller, gait, duration=DURATION)
    result, wall_python = _timed(
        simulate, model, controller, gait, duration=DURATION, compiled=False
    )
    # replay the recorded measurements through the controller alone: its share of the loop
    references = gait.tabulate(result.time)
    controller.reset(0.0, result.states[0], gait(0.0))
    start = time.perf_counter()
    for k in range(len(result.time)):
        ref = Reference(
            references.joint_angles[k],
            references.joint_rates[k],
            references.joint_accelerations[k],
        )
        controller.update(result.time[k], result.states[k], ref)
    controller_wall = time.perf_counter() - start
    print(
        f"  joint L1 closed loop, n = 9, {DURATION:g} s: {wall:.3f} s wall, "
        f"{DURATION / wall:.0f}x real time (compiled loop); Python loop {wall_python:.3f} s, "
        f"{DURATION / wall_python:.0f}x, of which the controller's update "
        f"{100 * controller_wall / wall_python:.0f} %"
    )
    return {
        "l1_wall_s": wall,
        "l1_real_time_factor": DURATION / wall,
        "l1_python_loop_wall_s": wall_python,
        "l1_python_loop_real_time_factor": DURATION / wall_python,
        "l1_controller_share_python_loop": controller_wall / wall_python,
    }


def cold_start() -> dict:
    """Time ``uwsnake run`` from a cold numba cache, then warm."""
    exe = os.path.join(os.path.dirname(sys.executable), "uwsnake")
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": os.path.join(tmp, "cache"), "MPLBACKEND": "Agg"}
        command = [
            exe,
            "run",
            "pd-lateral-undulation",
            "--out",
            os.path.join(tmp, "run"),
            "--no-plots",
            "--set",
            "duration=1",
        ]
        walls = []
        for _ in range(2):
            start = time.perf_counter()
            subprocess.run(command, env=env, check=True, capture_output=True)
            walls.append(time.perf_counter() - start)
    print(
        f"  `uwsnake run` (1 s simulated, no plots): cold {walls[0]:.2f} s, warm {walls[1]:.2f} s"
    )
    return {"cold_start_s": walls[0], "warm_start_s": walls[1]}


if __name__ == "__main__":
    main()
