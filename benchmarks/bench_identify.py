"""Identification: peak memory and time of ``uwsnake identify`` against the log's length.

Logs of 30, 60 and 120 s of the default excitation (``uwsnake.identification.synthetic``)
on the perturbed paper robot, with sensor noise, written as run directories; each is
fitted by ``uwsnake identify`` in a fresh process, which reports its own peak resident
memory (``VmHWM``, as ``uwsnake.experiments.resources.peak_resident_bytes`` reads it) and the
fit's wall time, iterations and replays. Targets: a 120 s log in at most 400 MiB, and the
time per replay per second of log at 120 s at most 1.5 times that at 30 s (about linear).

And one Jacobian evaluation (``FitProblem.linearise``: a batch of ``n_global + 2n + 4``
replays over every window) of a 30 s log, its replays in vector lanes (the default) against
the same replays pair by pair (the path before the lanes), interleaved rounds, best of each;
the two must agree bit for bit.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from performance_page import row

DURATIONS = (30.0, 60.0, 120.0)
LIMIT_MIB = 400.0
LINEARITY = 1.5
_CHILD = """
import json, sys
from uwsnake.cli import main
from uwsnake.experiments.resources import peak_resident_bytes
status = main(["identify", sys.argv[1], "--out", sys.argv[2], "--no-plot"])
record = json.load(open(sys.argv[2] + "/identified.json"))
print(json.dumps({"status": status, "peak_mib": peak_resident_bytes() / 2**20,
                  "seconds": record["fit"]["seconds"], "iterations": record["fit"]["iterations"],
                  "replays": record["fit"]["replays"]}))
"""


def _truth_and_paper():
    from uwsnake.identification.synthetic import perturbed
    from uwsnake.params import SnakeParams

    paper = SnakeParams.paper()
    truth = perturbed(paper, {"c_t": 1.3, "c_n": 0.7, "mu_n": 1.3, "c_t2": 0.7, "lambda2": 1.3})
    return truth, paper


def _write_log(directory: Path, duration: float) -> Path:
    from uwsnake.experiments import load_scenario
    from uwsnake.identification.synthetic import noisy_log, synthetic_run
    from uwsnake.io.rundir import write_run

    truth, paper = _truth_and_paper()
    run = noisy_log(synthetic_run(truth, duration=duration), seed=0, recorded=paper)
    scenario = load_scenario("pd-lateral-undulation").with_overrides({"duration": duration})
    path = directory / f"log-{duration:g}s"
    write_run(run, path, scenario=scenario, plots=False)
    return path


def measure(duration: float, directory: Path) -> dict:
    """Fit a log of ``duration`` seconds in a fresh process; its peak memory and times."""
    log = _write_log(directory, duration)
    out = directory / f"fit-{duration:g}s"
    done = subprocess.run(
        [sys.executable, "-c", _CHILD, str(log), str(out)],
        check=True,
        capture_output=True,
        text=True,
    )
    figures = json.loads(done.stdout.strip().splitlines()[-1])
    figures["duration"] = duration
    # replays, not iterations: the stages and the trial steps differ from log to log
    figures["per_replay_per_second"] = figures["seconds"] / figures["replays"] / duration
    return figures


def jacobian_in_lanes(duration: float = 30.0, rounds: int = 7) -> dict:
    """One Jacobian evaluation with its replays in lanes and pair by pair (best of rounds)."""
    from uwsnake.identification import FitProblem, log_from_result, replay
    from uwsnake.identification.synthetic import noisy_log, synthetic_run
    from uwsnake.models.compiled import LANES

    truth, paper = _truth_and_paper()
    run = noisy_log(synthetic_run(truth, duration=duration), seed=0, recorded=paper)
    problem = FitProblem(log_from_result(run, "synthetic"))
    z = problem.start()
    in_lanes = replay.FEWEST_IN_LANES
    modes = {"lanes": in_lanes, "alone": LANES + 1}  # more than a chunk holds: pair by pair
    best = dict.fromkeys(modes, np.inf)
    results = {}
    try:
        for _ in range(rounds):
            for mode, fewest in modes.items():
                replay.FEWEST_IN_LANES = fewest
                start = time.perf_counter()
                results[mode] = problem.linearise(z)
                best[mode] = min(best[mode], time.perf_counter() - start)
    finally:
        replay.FEWEST_IN_LANES = in_lanes
    same = all(
        np.array_equal(getattr(results["lanes"], name), getattr(results["alone"], name))
        for name in ("residual", "global_columns")
    ) and all(
        np.array_equal(a, b)
        for a, b in zip(results["lanes"].blocks, results["alone"].blocks, strict=True)
    )
    replays = problem.n_global + problem.layout.n_links * 2 + 4
    print(
        f"  one Jacobian evaluation, {duration:g} s log ({problem.windows.count} windows, "
        f"{replays} replays): lanes {1e3 * best['lanes']:.1f} ms, pair by pair "
        f"{1e3 * best['alone']:.1f} ms ({best['alone'] / best['lanes']:.2f}x), "
        f"bit-identical: {same}"
    )
    return {"duration": duration, "windows": problem.windows.count, "replays": replays,
            "lanes_s": best["lanes"], "alone_s": best["alone"], "identical": same}  # fmt: skip


def main() -> dict:
    """Print and return the memory and time of each fit, and the table rows."""
    with tempfile.TemporaryDirectory() as scratch:
        runs = [measure(duration, Path(scratch)) for duration in DURATIONS]
    print("uwsnake identify on logs of the default excitation (9 links, T = 0.01 s):")
    for run in runs:
        print(
            f"  {run['duration']:5.0f} s log: peak {run['peak_mib']:6.1f} MiB, fit "
            f"{run['seconds']:6.1f} s, {run['iterations']} iterations, {run['replays']} replays "
            f"({1e6 * run['per_replay_per_second']:.1f} us per replay per second of log)"
        )
    lanes = jacobian_in_lanes()
    first, last = runs[0], runs[-1]
    growth = last["per_replay_per_second"] / first["per_replay_per_second"]
    rows = [
        row(
            f"peak RSS of `uwsnake identify` on a {last['duration']:g} s log (9 links, 100 Hz)",
            last["peak_mib"],
            "MiB",
            peer=f"the same on a {first['duration']:g} s log",
            peer_value=first["peak_mib"],
            ratio=first["peak_mib"] / last["peak_mib"],
            target=f"<= {LIMIT_MIB:g} MiB",
            holds=last["peak_mib"] <= LIMIT_MIB,
        ),
        row(
            f"`uwsnake identify` time per replay per second of log, {last['duration']:g} s "
            f"log ({last['seconds']:.0f} s, {last['replays']} replays)",
            1e6 * last["per_replay_per_second"],
            "us",
            peer=f"the same, {first['duration']:g} s log",
            peer_value=1e6 * first["per_replay_per_second"],
            ratio=1.0 / growth,
            target=f"<= {LINEARITY:g}x the {first['duration']:g} s log's (linear in length)",
            holds=growth <= LINEARITY,
        ),
        row(
            f"one Jacobian evaluation of a {lanes['duration']:g} s log ({lanes['replays']} "
            f"replays x {lanes['windows']} windows), replays in vector lanes, best of 7",
            1e3 * lanes["lanes_s"],
            "ms",
            peer="the same replays pair by pair",
            peer_value=1e3 * lanes["alone_s"],
            ratio=lanes["alone_s"] / lanes["lanes_s"],
            accuracy="bit-identical to pair by pair"
            if lanes["identical"]
            else "NOT bit-identical to pair by pair",
        ),
    ]
    return {"runs": runs, "lanes": lanes, "rows": rows}


if __name__ == "__main__":
    main()
