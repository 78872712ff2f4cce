"""Outputs: ``uwsnake run`` with its figures against ``--no-plots``, and timeseries.csv's writer.

Rows:

- ``uwsnake run paper-case1`` with its figures vs the same command with ``--no-plots``: each a
  fresh process (imports, the cached kernels, the run, the run directory), the two
  alternating, best of :data:`REPEATS` each. Target: at most 1.5x.
- ``timeseries.csv`` of a 300 s paper-case1 run (30 001 rows):
  ``uwsnake.io.files.write_timeseries`` against ``numpy.savetxt`` with the same ``%.10g``
  format (what the writer did before, and what a competent user writes), alternating in this
  process, best of :data:`REPEATS`; the two files are compared byte for byte.
"""

from __future__ import annotations

import filecmp
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from performance_page import row

from uwsnake.experiments import load_scenario, run_scenario
from uwsnake.io.files import atomic_write, timeseries_columns, write_timeseries

REPEATS = 3
#: ``uwsnake run`` with figures: at most this multiple of ``--no-plots``.
FIGURES_TARGET = 1.5
#: timeseries.csv: at least this speed-up over numpy.savetxt ("several times faster").
CSV_TARGET = 3.0
#: Simulated time of the run whose timeseries.csv is timed [s].
CSV_DURATION = 300.0
UWSNAKE = os.path.join(os.path.dirname(sys.executable), "uwsnake")


def _children_cpu() -> float:
    """CPU time [s] of this process's reaped descendants so far (user + system)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _wall(command: list[str], cpu: list[float] | None = None) -> float:
    """Wall time [s] of one fresh process running ``command`` (its CPU time appended to cpu)."""
    start, used = time.perf_counter(), _children_cpu()
    environment = {**os.environ, "MPLBACKEND": "Agg"}
    subprocess.run(command, check=True, capture_output=True, env=environment)
    if cpu is not None:
        cpu.append(_children_cpu() - used)
    return time.perf_counter() - start


def figures_vs_no_plots(scratch: Path) -> dict:
    """Best wall times of ``uwsnake run paper-case1`` with and without figures, alternating."""
    base = [UWSNAKE, "run", "paper-case1", "--force"]
    with_plots = [*base, "--out", str(scratch / "with-figures")]
    no_plots = [*base, "--out", str(scratch / "no-plots"), "--no-plots"]
    _wall(no_plots)  # the kernel cache and the bytecode warm
    walls: dict[str, list[float]] = {"figures": [], "no_plots": []}
    cpu: dict[str, list[float]] = {"figures": [], "no_plots": []}  # the command's processes
    for _ in range(REPEATS):
        walls["figures"].append(_wall(with_plots, cpu["figures"]))
        walls["no_plots"].append(_wall(no_plots, cpu["no_plots"]))
    figures = sorted(p.name for p in (scratch / "with-figures").glob("*.png"))
    return {
        "figures_s": min(walls["figures"]),
        "no_plots_s": min(walls["no_plots"]),
        "walls": walls,
        "cpu": cpu,
        "pngs": figures,
    }


def savetxt_writer(path: Path, result) -> None:
    """The peer: timeseries.csv by ``numpy.savetxt`` (``%.10g``), written atomically."""
    names, table = timeseries_columns(result)
    with atomic_write(path) as handle:
        handle.write(",".join(names) + "\n")
        np.savetxt(handle, table, delimiter=",", fmt="%.10g")


def csv_writers(scratch: Path) -> dict:
    """Best times of write_timeseries and the savetxt peer on one long run, alternating."""
    result = run_scenario(load_scenario("paper-case1").with_overrides({"duration": CSV_DURATION}))
    ours, peer = scratch / "ours.csv", scratch / "peer.csv"
    write_timeseries(ours, result)  # compiled formatter: loaded from the cache
    times: dict[str, list[float]] = {"uwsnake": [], "savetxt": []}
    for _ in range(REPEATS):
        for name, writer, path in (
            ("uwsnake", write_timeseries, ours),
            ("savetxt", savetxt_writer, peer),
        ):
            start = time.perf_counter()
            writer(path, result)
            times[name].append(time.perf_counter() - start)
    return {
        "rows": len(result.time),
        "columns": len(timeseries_columns(result.window(0, 1))[0]),
        "megabytes": ours.stat().st_size / 1e6,
        "uwsnake_s": min(times["uwsnake"]),
        "savetxt_s": min(times["savetxt"]),
        "identical": filecmp.cmp(ours, peer, shallow=False),
        "times": times,
    }


def main() -> dict:
    """Print and return the two comparisons and their table rows."""
    with tempfile.TemporaryDirectory(prefix="uwsnake-bench-outputs-") as name:
        scratch = Path(name)
        run = figures_vs_no_plots(scratch)
        csv = csv_writers(scratch)
    ratio = run["figures_s"] / run["no_plots_s"]
    speedup = csv["savetxt_s"] / csv["uwsnake_s"]
    print(
        f"uwsnake run paper-case1: {run['figures_s']:.2f} s with {len(run['pngs'])} figures, "
        f"{run['no_plots_s']:.2f} s with --no-plots ({ratio:.2f}x); CPU time "
        f"{min(run['cpu']['figures']):.2f} s vs {min(run['cpu']['no_plots']):.2f} s"
    )
    print(
        f"timeseries.csv, {csv['rows']} rows x {csv['columns']} ({csv['megabytes']:.0f} MB): "
        f"{csv['uwsnake_s']:.2f} s vs np.savetxt {csv['savetxt_s']:.2f} s ({speedup:.1f}x), "
        f"identical: {csv['identical']}"
    )
    rows = [
        row(
            f"`uwsnake run paper-case1` with its {len(run['pngs'])} figures vs `--no-plots` "
            f"(new process each, alternating, best of {REPEATS})",
            run["figures_s"],
            "s",
            peer="`--no-plots`",
            peer_value=run["no_plots_s"],
            ratio=ratio,
            target=f"<= {FIGURES_TARGET:g}x",
            holds=ratio <= FIGURES_TARGET,
        ),
        row(
            f"timeseries.csv write, {csv['rows']} rows x {csv['columns']} columns "
            f"({csv['megabytes']:.0f} MB, a {CSV_DURATION:g} s run), best of {REPEATS}",
            csv["uwsnake_s"],
            "s",
            peer="`np.savetxt(fmt='%.10g')`",
            peer_value=csv["savetxt_s"],
            ratio=speedup,
            target=f">= {CSV_TARGET:g}x",
            holds=speedup >= CSV_TARGET,
            accuracy="byte-identical to np.savetxt"
            if csv["identical"]
            else "**differs from np.savetxt**",
        ),
    ]
    return {"run": run, "csv": csv, "rows": rows}


if __name__ == "__main__":
    main()
