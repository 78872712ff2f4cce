"""Monte Carlo throughput: simulated seconds per wall second on one and two cores.

Workload: the sweep of ``uwsnake sweep paper-case1`` (L1, n = 9, T = 0.01 s), 200 samples of
10 s each, default distribution, through :func:`uwsnake.experiments.sweep.run_sweep` (what
the command calls), in memory; its peer is one warm run of the same scenario
(:func:`uwsnake.experiments.run_scenario`, compiled loop, kernels loaded) in the same
process. The measurements run in a fresh child process with no other thread (so the
workers are forked from it, warm); the warm runs and the sweeps with 1 and 2 workers
alternate, and each figure is the best of :data:`REPEATS` rounds with its spread (worst /
best - 1), since the 2 cores are shared. CPU time counts the workers
(:attr:`SweepResult.cpu_s`). One worker's time per sample is split into its stages. The
command itself is timed end to end (process start, imports, the workers' first load of the
compiled kernels, journal and files), in the same rounds, best of :data:`REPEATS`; its
target is the engine's. Its fixed cost is the CPU time of every process of a 2-sample command,
alternating with its peer, a new process importing what the command must (numpy, numba and
scipy.linalg, with one OpenBLAS thread as the command starts them).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np
from peers.sparse_maps import csr_affine_into, csr_rows
from performance_page import row
from threadpoolctl import threadpool_limits

from uwsnake.experiments import load_scenario, run_scenario
from uwsnake.experiments.assembly import setup_run
from uwsnake.experiments.batch import setups
from uwsnake.experiments.sweep import (
    DEFAULT_BATCH_SIZE,
    Distribution,
    draw_sample,
    run_sweep,
    sample_scenario,
)
from uwsnake.experiments.sweep.evaluation import outcome_metrics
from uwsnake.sim import run_many
from uwsnake.sim._controller_maps import BLOCK_ROWS, affine_into, block_rows

SCENARIO = "paper-case1"
DURATION = 10.0
SAMPLES = 200
#: The command line is also timed on a longer sweep, where its start-up matters less.
LONG_SAMPLES = 1000
WORKERS = (1, 2)
REPEATS = 3
TARGET = 1.6  # the sweep on 2 workers against one warm run (issue 11)
LONG_TARGET = 4.0  # the 1000-sample command against 1000 warm runs in one process (issue 23)
#: Runs at once of the controller-map rows: a single run, and a sweep's batch.
MAP_RUNS = (1, DEFAULT_BATCH_SIZE)


def _scenario():
    return load_scenario(SCENARIO).with_overrides({"duration": DURATION})


def _best(function, repeats: int) -> tuple[float, float]:
    """Best wall time of ``repeats`` calls and the spread (worst / best - 1)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times), max(times) / min(times) - 1.0


def warm_run(repeats: int = 5) -> float:
    """Best wall time of one run of the scenario here, after a first has loaded the kernels."""
    scenario = _scenario()
    run_scenario(scenario)
    return _best(lambda: run_scenario(scenario), repeats)[0]


def sweep(workers: int) -> dict:
    """One in-memory sweep of :data:`SAMPLES` samples on ``workers`` processes."""
    threads = threading.active_count()
    start = time.perf_counter()
    result = run_sweep(_scenario(), SAMPLES, seed=0, workers=workers)
    wall = time.perf_counter() - start
    simulated = sum(row["simulated"] for row in result.rows)
    return {
        "wall_s": wall,
        "cpu_s": result.cpu_s,
        "sim_s_per_wall_s": simulated / wall,
        "sim_s_per_cpu_s": simulated / result.cpu_s,
        # CPU time got / (wall x workers): below 1 when other jobs share the cores
        "core_share": result.cpu_s / (wall * workers),
        "start_method": result.usage.start_method,
        "threads_before": threads,
        "diverged": result.summary["diverged"],
    }


def stages(batch: int = DEFAULT_BATCH_SIZE, repeats: int = 3) -> dict:
    """Milliseconds per sample of each stage of one worker's task (best of ``repeats``).

    As in a worker: the design kept from an earlier task, no derived or logged signals.
    """
    base, distribution = _scenario(), Distribution()
    figures, state, kept = {}, {}, {}
    steps = {
        "draw": lambda: [
            sample_scenario(base, draw_sample(distribution, 0, index=i)) for i in range(batch)
        ],
        "setup": lambda: setups(state["draw"], kept),
        "simulate": lambda: run_many(
            [setup.simulation for setup in state["setup"]], derived=False, signals=False
        ),
        "metrics": lambda: [  # on the runs as simulated: a sweep needs no post-processing
            outcome_metrics(s, o) for s, o in zip(state["draw"], state["simulate"], strict=True)
        ],
    }
    with threadpool_limits(1):
        for name, step in steps.items():
            state[name] = step()
            figures[name] = _best(step, repeats)[0] / batch * 1e3
    figures["total"] = sum(figures.values())
    return figures


def controller_maps(runs: int, repeats: int = 7, calls: int = 2000) -> dict:
    """Microseconds per sample of the L1 controller's two maps, dense blocks and CSR rows.

    ``z+ = [A B] [z; v]`` and ``u = [C D] [z; v]`` (the torque rows a sweep computes) of
    paper-case1 (48 controller states, 24 inputs), for ``runs`` runs at once, as the compiled
    loop calls them; the peer is the compressed-sparse-row product (``benchmarks/peers``).
    Both sum each run's terms in column order: the results are compared bit for bit.
    """
    form = setup_run(_scenario()).simulation.linear_form
    k = form.B.shape[1] // 3  # v = [phi; dphi; w]: n - 1 each
    maps = [(form.A, form.B), (form.C[:k], form.D[:k])]
    zv = np.random.default_rng(0).normal(size=(form.A.shape[1] + form.B.shape[1], runs))
    outs = [np.empty((m.shape[0], runs)) for m, _ in maps]
    peer_outs = [np.empty((m.shape[0], runs)) for m, _ in maps]
    dense = [block_rows(m, other) for m, other in maps]
    sparse = [csr_rows(m, other) for m, other in maps]
    acc, peer_acc = np.empty((BLOCK_ROWS, runs)), np.empty(runs)

    def ours():
        for out, blocks in zip(outs, dense, strict=True):
            affine_into(out, zv, acc, *blocks)

    def peer():
        for out, rows in zip(peer_outs, sparse, strict=True):
            csr_affine_into(out, zv, peer_acc, *rows)

    best = {"dense_us": np.inf, "csr_us": np.inf}
    for _ in range(repeats):  # alternating, best of the rounds
        for name, function in (("dense_us", ours), ("csr_us", peer)):
            start = time.perf_counter()
            for _ in range(calls):
                function()
            best[name] = min(best[name], (time.perf_counter() - start) / calls * 1e6)
    same = all(np.array_equal(a, b) for a, b in zip(outs, peer_outs, strict=True))
    nonzero = np.count_nonzero(np.hstack(maps[0])) / np.hstack(maps[0]).size
    return {**best, "runs": runs, "identical": same, "ab_nonzero": nonzero}


def _children_cpu() -> float:
    """CPU seconds (user + system) of this process's finished children so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def imports_cpu(repeats: int = 3) -> float:
    """CPU seconds of a new process that imports what a sweep must: numpy, numba, scipy.linalg.

    With one OpenBLAS thread, as ``uwsnake sweep`` starts it (``uwsnake.cli.console``): the
    sweep still needs scipy.linalg (the L1 design's ``expm`` and ``null_space``, in the
    parent before the workers fork).
    """
    costs = []
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    for _ in range(repeats):
        before = _children_cpu()
        code = "import numpy, numba, scipy.linalg"
        subprocess.run([sys.executable, "-c", code], check=True, env=env)
        costs.append(_children_cpu() - before)
    return min(costs)


def command_line(workers: int = 2, samples: int = SAMPLES, duration: float = DURATION) -> dict:
    """``uwsnake sweep`` as a user runs it: a new process, journal and files (no plots)."""
    with tempfile.TemporaryDirectory() as out:
        argv = [
            sys.executable,
            "-c",
            "import sys; from uwsnake.cli import console; sys.exit(console())",  # the command
            "sweep",
            SCENARIO,
            "--samples",
            str(samples),
            "--set",
            f"duration={duration}",
            "--workers",
            str(workers),
            "--out",
            out,
            "--no-plots",
        ]
        start, cpu = time.perf_counter(), _children_cpu()
        subprocess.run(argv, check=True, capture_output=True)
        wall, cpu = time.perf_counter() - start, _children_cpu() - cpu
    return {
        "wall_s": wall,
        "cpu_s": cpu,  # every process of the command (its workers are its children)
        "samples": samples,
        "sim_s_per_wall_s": samples * duration / wall,
    }


def measure() -> dict:
    """Every figure, measured in this process (which must run no other thread)."""
    figures: dict = {"load_average": os.getloadavg()[0], "cores": os.cpu_count()}
    runs: dict[int, list[dict]] = {workers: [] for workers in WORKERS}
    warm, cli = [], []  # measured between the sweeps: a burst of load does not pick one side
    for _ in range(REPEATS):
        warm.append(warm_run())
        for workers in WORKERS:
            runs[workers].append(sweep(workers))
        cli.append(command_line())
    figures["warm_run"] = {
        "wall_s": min(warm),
        "spread": max(warm) / min(warm) - 1.0,
        "sim_s_per_wall_s": DURATION / min(warm),
    }
    for workers, repeats in runs.items():
        rates = [run["sim_s_per_wall_s"] for run in repeats]
        best = max(repeats, key=lambda run: run["sim_s_per_wall_s"])
        figures[f"sweep_{workers}_workers"] = {
            **best,
            "spread": max(rates) / min(rates) - 1.0,
            "rates": rates,
        }
    figures["stages_ms_per_sample"] = stages()
    figures["controller_maps"] = [controller_maps(runs) for runs in MAP_RUNS]
    figures["command_line_2_workers"] = {
        **min(cli, key=lambda run: run["wall_s"]),
        "spread": max(run["wall_s"] for run in cli) / min(run["wall_s"] for run in cli) - 1.0,
    }
    figures["command_line_2_workers_long"] = min(  # best of REPEATS: the machine drifts
        (command_line(samples=LONG_SAMPLES) for _ in range(REPEATS)), key=lambda r: r["wall_s"]
    )
    fixed, imports = [], []
    for _ in range(REPEATS):  # alternating with its peer, best of the rounds
        fixed.append(command_line(samples=2, duration=0.01)["cpu_s"])
        imports.append(imports_cpu(repeats=1))
    figures["fixed_cost"] = {"cpu_s": min(fixed), "imports_cpu_s": min(imports)}
    figures["load_average_end"] = os.getloadavg()[0]
    return figures


def rows(figures: dict) -> list[dict]:
    """The rows of the performance table (benchmarks/performance_page.py)."""
    one, two = figures["sweep_1_workers"], figures["sweep_2_workers"]
    warm, cli = figures["warm_run"], figures["command_line_2_workers"]
    unit = "simulated s / wall s"
    workload = f"{SAMPLES} x {DURATION:g} s {SCENARIO}"
    ratio = two["sim_s_per_wall_s"] / warm["sim_s_per_wall_s"]
    accuracy = "samples bit-identical for any number of workers and batch size"
    long_run = figures["command_line_2_workers_long"]["sim_s_per_wall_s"]
    maps = [
        row(
            f"L1 controller maps of {SCENARIO} ([A B] and the torque rows of [C D], "
            f"{figures_maps['ab_nonzero']:.0%} nonzero), {figures_maps['runs']} run(s) at once: "
            "dense blocks",
            figures_maps["dense_us"],
            "us / sample",
            peer="sparse rows (CSR, benchmarks/peers)",
            peer_value=figures_maps["csr_us"],
            ratio=figures_maps["csr_us"] / figures_maps["dense_us"],
            # one run: eight sums at once instead of one dependent chain; a batch's runs were
            # already summed side by side (no target)
            target="> 1x (faster)" if figures_maps["runs"] == 1 else None,
            holds=figures_maps["dense_us"] < figures_maps["csr_us"]
            if figures_maps["runs"] == 1
            else None,
            accuracy="bit-identical (same summation order)"
            if figures_maps["identical"]
            else "**differs**",
        )
        for figures_maps in figures["controller_maps"]
    ]
    return [
        row(
            f"sweep on 2 workers ({workload}), best of {REPEATS}",
            two["sim_s_per_wall_s"],
            unit,
            peer="one warm run",
            peer_value=warm["sim_s_per_wall_s"],
            target=f">= {TARGET:g}x",
            holds=ratio >= TARGET,
            accuracy=accuracy,
        ),
        row(
            f"sweep scaling, 2 vs 1 workers ({workload})",
            two["sim_s_per_wall_s"],
            unit,
            peer="1 worker",
            peer_value=one["sim_s_per_wall_s"],
            accuracy=accuracy,
        ),
        row(
            f"`uwsnake sweep` end to end, 2 workers ({workload}, new process: imports, "
            f"journal, no plots), best of {REPEATS}",
            cli["sim_s_per_wall_s"],
            unit,
            peer="one warm run",
            peer_value=warm["sim_s_per_wall_s"],
            target=f">= {TARGET:g}x",
            holds=cli["sim_s_per_wall_s"] >= TARGET * warm["sim_s_per_wall_s"],
        ),
        row(
            f"`uwsnake sweep` end to end, 2 workers ({LONG_SAMPLES} x {DURATION:g} s "
            f"{SCENARIO}, as above), best of {REPEATS}",
            long_run,
            unit,
            peer="one warm run",
            peer_value=warm["sim_s_per_wall_s"],
            target=f">= {LONG_TARGET:g}x",
            holds=long_run >= LONG_TARGET * warm["sim_s_per_wall_s"],
        ),
        row(
            "`uwsnake sweep` fixed cost: CPU of every process of a 2-sample command "
            f"(0.01 s each, 2 workers, no plots), best of {REPEATS}",
            figures["fixed_cost"]["cpu_s"],
            "CPU s",
            peer="a new process importing numpy, numba and scipy.linalg (one OpenBLAS thread)",
            peer_value=figures["fixed_cost"]["imports_cpu_s"],
            target="<= 1 s",
            holds=figures["fixed_cost"]["cpu_s"] <= 1.0,
        ),
        *maps,
    ]


def _report(figures: dict) -> None:
    warm = figures["warm_run"]
    print(
        f"Monte Carlo sweep of {SCENARIO}: {SAMPLES} samples x {DURATION:g} s (load average "
        f"{figures['load_average']:.2f} -> {figures['load_average_end']:.2f} on "
        f"{figures['cores']} cores)"
    )
    print(
        f"  one warm run: {warm['wall_s'] * 1e3:.1f} ms, {warm['sim_s_per_wall_s']:.0f} "
        f"simulated s per wall s (spread {warm['spread']:.0%})"
    )
    for workers in WORKERS:
        run = figures[f"sweep_{workers}_workers"]
        print(
            f"  sweep, {workers} worker(s) ({run['start_method']}): {run['wall_s']:.2f} s wall, "
            f"{run['sim_s_per_wall_s']:.0f} simulated s per wall s (best of {REPEATS}, spread "
            f"{run['spread']:.0%}), CPU {run['cpu_s']:.2f} s, core share {run['core_share']:.2f}"
        )
    parts = ", ".join(f"{k} {v:.2f}" for k, v in figures["stages_ms_per_sample"].items())
    print(f"  one worker, ms per sample: {parts}")
    cli = figures["command_line_2_workers"]
    print(f"  uwsnake sweep end to end, 2 workers: {cli['wall_s']:.2f} s wall")
    for line in figures["rows"]:
        print(f"  {line['figure']}: {line['ratio']:.2f}x {line['peer']} (target {line['target']})")


def main() -> dict:
    """Measure in a fresh process (no thread of an earlier benchmark), print, return figures."""
    done = subprocess.run(
        [sys.executable, __file__, "--measure"], check=True, capture_output=True, text=True
    )
    figures = json.loads(done.stdout)
    figures["rows"] = rows(figures)
    _report(figures)
    return figures


if __name__ == "__main__":
    if sys.argv[1:] == ["--measure"]:
        print(json.dumps(measure()))
    else:
        main()
