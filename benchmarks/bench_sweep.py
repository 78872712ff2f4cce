"""Monte Carlo throughput: simulated seconds per wall second, and how it scales with workers.

Workload: ``uwsnake sweep paper-case1`` (L1, n = 9, T = 0.01 s), 200 samples of 10 s each
(and 1000, where a second worker's start-up is amortised), default distribution, run in
memory (no files). A sweep runs its samples in compiled batches
(:func:`uwsnake.experiments.batch.run_scenarios`); for comparison the same samples also run
one by one through :func:`uwsnake.sim.simulate` (the per-step Python loop), and one such run
is dissected: how much of its wall time is the compiled plant integration (``dopri_interval``,
the default, or ``rk4_interval``) and how much is Python (controller, reference,
disturbance, recorder, setup).

The machine is shared: the figures include ``os.getloadavg()`` at the start so a loaded
run can be told from a slow one.
"""

from __future__ import annotations

import cProfile
import os
import pstats
import resource
import time

from threadpoolctl import threadpool_limits

from uwsnake.experiments import load_scenario, run_scenario, setup_run
from uwsnake.experiments.sweep import Distribution, draw_sample, run_sweep, sample_scenario
from uwsnake.models import _full_kernel as kernel

SCENARIO = "paper-case1"
DURATION = 10.0
SAMPLES = 200
WORKERS = (1, 2)


def _scenario():
    return load_scenario(SCENARIO).with_overrides({"duration": DURATION})


def one_by_one(samples: int = 40, compiled: bool | None = None) -> dict:
    """The same sweep samples one ``simulate`` call each, in process (``compiled`` as there)."""
    scenario = _scenario()
    run_scenario(scenario, compiled=compiled)
    start = time.perf_counter()
    with threadpool_limits(1):
        for i in range(samples):
            variant = sample_scenario(scenario, draw_sample(Distribution(), 0, i))
            run_scenario(variant, compiled=compiled)
    wall = time.perf_counter() - start
    return {"wall_s": wall, "sim_s_per_wall_s": samples * DURATION / wall}


def throughput(workers: int, samples: int = SAMPLES) -> dict:
    """Run the sweep with ``workers`` processes; return wall time and simulated s / wall s."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    start, cpu = time.perf_counter(), time.process_time()
    result = run_sweep(_scenario(), samples, seed=0, workers=workers)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    after = resource.getrusage(resource.RUSAGE_CHILDREN)  # the workers, joined by now
    cpu += (after.ru_utime + after.ru_stime) - (children.ru_utime + children.ru_stime)
    simulated = sum(row["simulated"] for row in result.rows)
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "simulated_s": simulated,
        "sim_s_per_wall_s": simulated / wall,
        "sim_s_per_cpu_s": simulated / cpu,
        # CPU time got / (wall x workers): below 1 when other jobs share the cores
        "core_share": cpu / (wall * workers),
        "diverged": result.summary["diverged"],
    }


class _Timed:
    """Wrap a compiled kernel function and add up the time spent in it."""

    def __init__(self, function) -> None:
        self.function, self.total, self.calls = function, 0.0, 0

    def __call__(self, *args):
        start = time.perf_counter()
        value = self.function(*args)
        self.total += time.perf_counter() - start
        self.calls += 1
        return value


def dissect(repeats: int = 5) -> dict:
    """Split one 10 s run into the compiled kernel and Python (best of ``repeats``).

    BLAS is limited to one thread, as in a sweep's workers.
    """
    with threadpool_limits(1):
        return _dissect(repeats)


def _dissect(repeats: int) -> dict:
    scenario = _scenario()
    run_scenario(scenario, compiled=False)  # compile / load the numba cache
    best = None
    for _ in range(repeats):
        # FullModel looks the integrators up on the kernel module at each call
        timers = {
            name: _Timed(getattr(kernel, name)) for name in ("dopri_interval", "rk4_interval")
        }
        originals = {name: getattr(kernel, name) for name in timers}
        try:
            for name, timer in timers.items():
                setattr(kernel, name, timer)
            start = time.perf_counter()
            setup_run(scenario)
            setup = time.perf_counter() - start
            start, cpu = time.perf_counter(), time.process_time()
            run_scenario(scenario, progress=False, compiled=False)
            total, cpu = time.perf_counter() - start, time.process_time() - cpu
        finally:
            for name, function in originals.items():
                setattr(kernel, name, function)
        in_kernel = sum(timer.total for timer in timers.values())
        figures = {
            "run_wall_s": total,
            "run_cpu_s": cpu,
            "setup_wall_s": setup,
            "kernel_s": in_kernel,
            "kernel_calls": sum(timer.calls for timer in timers.values()),
            "kernel_share": in_kernel / total,
            "python_share": 1.0 - in_kernel / total,
        }
        if best is None or total < best["run_wall_s"]:
            best = figures
    profile = cProfile.Profile()
    profile.enable()
    run_scenario(scenario, progress=False, compiled=False)
    profile.disable()
    stats = pstats.Stats(profile)
    rows = sorted(stats.stats.items(), key=lambda item: item[1][2], reverse=True)[:8]
    best["profile_top"] = [
        {"function": f"{path.rsplit('/', 1)[-1]}:{line}({name})", "tottime_s": tt}
        for (path, line, name), (_cc, _nc, tt, _ct, _callers) in rows
    ]
    best["profile_total_s"] = stats.total_tt
    return best


def main() -> dict:
    """Print and return the sweep's throughput figures."""
    load = os.getloadavg()[0]
    figures_end = {}
    print(
        f"Monte Carlo sweep of {SCENARIO}: {SAMPLES} samples x {DURATION:g} s "
        f"(load average {load:.2f} on {os.cpu_count()} cores)"
    )
    figures: dict = {"load_average": load, "cores": os.cpu_count()}
    # the pools first: a run in this process starts tqdm's monitor thread, after which the
    # workers come from a fork server (safe with threads, ~2 s slower to start) instead of fork
    for samples in (SAMPLES, 5 * SAMPLES):
        for workers in sorted(WORKERS, reverse=True):
            run = throughput(workers, samples)
            figures[f"samples_{samples}_workers_{workers}"] = run
            print(
                f"  {samples} samples, {workers} worker(s): {run['wall_s']:6.2f} s wall, "
                f"{run['sim_s_per_wall_s']:6.1f} simulated s per wall s"
            )
        speedup = (
            figures[f"samples_{samples}_workers_2"]["sim_s_per_wall_s"]
            / figures[f"samples_{samples}_workers_1"]["sim_s_per_wall_s"]
        )
        figures[f"samples_{samples}_speedup_2_workers"] = speedup
        print(f"    speed-up with 2 workers: {speedup:.2f}x (each worker pays its start-up)")
    batched = figures[f"samples_{SAMPLES}_workers_1"]["sim_s_per_wall_s"]
    for label, compiled in (("Python loop", False), ("compiled loop", None)):
        single = one_by_one(compiled=compiled)
        figures[f"one_by_one_{label.split()[0].lower()}"] = single
        print(
            f"  one by one, {label} (1 core): {single['sim_s_per_wall_s']:.1f} simulated s "
            f"per wall s; the batched sweep is {batched / single['sim_s_per_wall_s']:.1f}x that"
        )
    parts = dissect()
    figures["one_run"] = parts
    print(
        f"  one {DURATION:g} s run, Python loop: {parts['run_wall_s'] * 1e3:.0f} ms wall, "
        f"{parts['run_cpu_s'] * 1e3:.0f} ms CPU "
        f"(setup {parts['setup_wall_s'] * 1e3:.1f} ms); compiled kernel "
        f"{parts['kernel_share']:.0%} ({parts['kernel_calls']} calls, "
        f"{parts['kernel_s'] / parts['kernel_calls'] * 1e6:.1f} us each), "
        f"Python {parts['python_share']:.0%}"
    )
    print("  where the Python time goes (cProfile tottime, profiled run):")
    for row in parts["profile_top"][:6]:
        print(f"    {row['tottime_s'] * 1e3:7.1f} ms  {row['function']}")
    figures_end["load_average_end"] = os.getloadavg()[0]
    figures.update(figures_end)
    print(f"  load average at the end: {figures_end['load_average_end']:.2f}")
    return figures


if __name__ == "__main__":
    main()
