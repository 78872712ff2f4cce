"""Identification: peak memory and time of ``uwsnake identify`` against the log's length.

Logs of 30, 60 and 120 s of the default excitation (``uwsnake.identification.synthetic``)
on the perturbed paper robot, with sensor noise, written as run directories; each is
fitted by ``uwsnake identify`` in a fresh process, which reports its own peak resident
memory (``VmHWM``, as ``uwsnake.experiments.resources.peak_resident_bytes`` reads it) and the
fit's wall time, iterations and replays. Targets: a 120 s log in at most 400 MiB, and the
time per replay per second of log at 120 s at most 1.5 times that at 30 s (about linear).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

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


def _write_log(directory: Path, duration: float) -> Path:
    from uwsnake.experiments import load_scenario
    from uwsnake.identification.synthetic import noisy_log, perturbed, synthetic_run
    from uwsnake.io.rundir import write_run
    from uwsnake.params import SnakeParams

    paper = SnakeParams.paper()
    truth = perturbed(paper, {"c_t": 1.3, "c_n": 0.7, "mu_n": 1.3, "c_t2": 0.7, "lambda2": 1.3})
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
    ]
    return {"runs": runs, "rows": rows}


if __name__ == "__main__":
    main()
