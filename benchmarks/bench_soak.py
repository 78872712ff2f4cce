"""Soak: the peak resident memory of ``uwsnake run paper-case1`` against the simulated time.

A long run is recorded on disk while it runs (docs/long-runs.md), so its memory must not grow
with the simulated time. Each duration runs in a fresh process (``uwsnake run paper-case1
--stream --set duration=D``, figures included) that reports its peak resident set size
(:func:`uwsnake.experiments.resources.peak_resident_bytes`: ``VmHWM``, which counts file
pages mapped into the process too) and the wall time; its run directory is deleted
afterwards. A 1 s run first fills the compiled-code cache. The ratio is the
shortest run's peak over each longer one's (1.0: flat; bigger is better). Target: every run
under 1 GiB. ``make bench`` runs :data:`DURATIONS` (about 1.5 min of wall time, 1.2 GB of
disk at the longest); ``UWSNAKE_SOAK_DURATIONS=1e3,1e4,1e5`` adds the 1e5 s run (about
11 GB of disk and 15 min).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from performance_page import row

#: Simulated durations [s] of ``make bench`` (``UWSNAKE_SOAK_DURATIONS`` overrides them).
DURATIONS = (1e3, 1e4)
#: Largest acceptable peak resident memory [MiB] (the issue's 1 GB).
LIMIT_MIB = 1024.0

_DRIVER = """
import json, sys, time
from uwsnake.cli import main
from uwsnake.experiments.resources import peak_resident_bytes
start = time.perf_counter()
code = main(sys.argv[1:])
wall = time.perf_counter() - start
peak = peak_resident_bytes() / 2**20
print(json.dumps({"exit": code, "wall": wall, "peak_mib": peak}), file=sys.stderr)
"""


def durations() -> tuple[float, ...]:
    """The durations to run: :data:`DURATIONS` or ``UWSNAKE_SOAK_DURATIONS`` (comma list)."""
    text = os.environ.get("UWSNAKE_SOAK_DURATIONS")
    if not text:
        return DURATIONS
    values = tuple(float(part) for part in text.split(","))
    if not values or min(values) <= 0:
        raise ValueError(
            f"UWSNAKE_SOAK_DURATIONS={text!r}; valid: durations [s] > 0, e.g. 1e3,1e4"
        )
    return values


def soak_run(duration: float, scratch: Path) -> dict:
    """Run paper-case1 recorded on disk for ``duration`` s in a new process; its figures."""
    out = scratch / f"soak-{duration:g}"
    command = [sys.executable, "-c", _DRIVER, "run", "paper-case1", "--stream", "--out", str(out)]
    command += ["--set", f"duration={duration:g}", "--max-time", "none"]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    done = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
    try:
        figures = json.loads(done.stderr.strip().splitlines()[-1])
    except (IndexError, json.JSONDecodeError):
        raise RuntimeError(f"soak run of {duration:g} s failed: {done.stderr[-2000:]}") from None
    if figures["exit"] != 0:
        raise RuntimeError(f"soak run of {duration:g} s exited {figures['exit']}: {done.stderr}")
    disk = sum(f.stat().st_size for f in out.iterdir())
    shutil.rmtree(out)
    return {"duration": duration, "disk_bytes": disk, **figures}


def main() -> dict:
    """Run every duration; return the runs and the rows of the performance table."""
    scratch = Path(tempfile.mkdtemp(prefix="uwsnake-soak-"))
    try:
        soak_run(1.0, scratch)  # fills the compiled-code cache: compiling peaks high
        runs = [soak_run(duration, scratch) for duration in durations()]
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    base = runs[0]
    rows = [
        row(
            f"peak RSS of paper-case1 recorded on disk, {run['duration']:g} s simulated "
            f"({run['wall']:.0f} s wall, {run['disk_bytes'] / 2**30:.2f} GiB on disk)",
            run["peak_mib"],
            "MiB",
            peer=None if run is base else f"the same run, {base['duration']:g} s simulated",
            peer_value=None if run is base else base["peak_mib"],
            ratio=None if run is base else base["peak_mib"] / run["peak_mib"],
            target=f"<= {LIMIT_MIB:g} MiB",
            holds=run["peak_mib"] <= LIMIT_MIB,
        )
        for run in runs
    ]
    return {"runs": runs, "rows": rows}


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
