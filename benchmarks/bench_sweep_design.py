"""A sweep of chosen keys against the default sweep: a 1000-sample Latin hypercube, per sample.

Workload: ``paper-case1`` (L1, n = 9, T = 0.01 s), 10 s per sample, 1000 samples on two
workers through :func:`uwsnake.experiments.sweep.run_sweep`, in memory: the default
perturbations (drag and added mass log-normal, drawn in the workers) against a design of
``--vary plant.drag_scale=lognormal(0,0.1) --vary plant.added_mass_scale=lognormal(0,0.1)
--design lhs`` (drawn and validated in the parent, before the first run). Both keep one
controller design for every sample. The two alternate in a fresh child process (its workers
forked from it, warm; each goes first in turn); each figure is the best of
:data:`REPEATS` rounds with its spread
(worst / best - 1). The target: the design's sweep is no slower per sample than the default.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

from performance_page import row

SCENARIO = "paper-case1"
DURATION = 10.0
SAMPLES = 1000
WORKERS = 2
REPEATS = 3
TARGET = 1.0  # the default sweep's time per sample / the design's


def measure() -> dict:
    """The timings, in this process (run in a fresh child by :func:`main`)."""
    from uwsnake.experiments import load_scenario
    from uwsnake.experiments.sweep import Design, parse_factor, run_sweep

    scenario = load_scenario(SCENARIO).with_overrides({"duration": DURATION})
    design = Design(
        (
            parse_factor("plant.drag_scale=lognormal(0,0.1)"),
            parse_factor("plant.added_mass_scale=lognormal(0,0.1)"),
        ),
        "lhs",
        SAMPLES,
    )
    run_sweep(scenario, 4, workers=1)  # kernels loaded before the workers fork
    times: dict = {"default": [], "lhs": []}
    order = [("default", {"samples": SAMPLES}), ("lhs", {"design": design})]
    for repeat in range(REPEATS):
        for name, keywords in order if repeat % 2 == 0 else order[::-1]:  # each first in turn
            start = time.perf_counter()
            result = run_sweep(scenario, workers=WORKERS, **keywords)
            times[name].append(time.perf_counter() - start)
            assert result.summary["diverged"] == 0
    return times


def main() -> dict:
    """Measure in a fresh process; return the figures and the table's row."""
    code = "import json, bench_sweep_design as b; print(json.dumps(b.measure()))"
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        cwd=__import__("pathlib").Path(__file__).parent,
    )
    times = json.loads(done.stdout.strip().splitlines()[-1])
    best = {name: min(values) for name, values in times.items()}
    spread = {name: max(values) / min(values) - 1 for name, values in times.items()}
    per_sample = {name: 1e3 * value / SAMPLES for name, value in best.items()}
    ratio = per_sample["default"] / per_sample["lhs"]
    return {
        "samples": SAMPLES,
        "workers": WORKERS,
        "seconds": best,
        "spread": spread,
        "ms_per_sample": per_sample,
        "rows": [
            row(
                f"sweep of chosen keys, LHS, {SAMPLES} samples, 2 workers (per sample)",
                per_sample["lhs"],
                "ms",
                peer="the default sweep, same samples and workers",
                accuracy="every drawn value validated before the first run",
                peer_value=per_sample["default"],
                ratio=ratio,
                target=f">= {TARGET:g}x (no slower)",
                holds=ratio >= TARGET,
            )
        ],
    }


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
