"""Run the benchmarks (``make bench``): figures to results/benchmarks.json, the table to docs/.

``python benchmarks/run.py`` runs every module of :data:`MODULES`; ``python benchmarks/run.py
bench_env bench_soak`` runs only those (the other modules keep their rows on the page). Each
module's ``main()`` returns its figures; its ``"rows"`` (benchmarks/performance_page.py,
``ROW_KEYS``) become docs/performance.md's table.
"""

from __future__ import annotations

import datetime
import importlib
import json
import os
import pathlib
import platform
import subprocess
import sys

HERE = pathlib.Path(__file__).parent
sys.path.insert(0, str(HERE))

import performance_page  # noqa: E402

MODULES = ["bench_startup", "bench_simulation", "bench_sweep", "bench_env", "bench_soak"]
#: The identification benchmark (issue 19), kept on its own line.
MODULES += ["bench_identify"]
MODULES.append("bench_sweep_design")  # issue 20: a sweep of chosen keys (LHS) per sample
MODULES.append("bench_outputs")  # issue 23: uwsnake run with figures, timeseries.csv


def conditions() -> str:
    """One line saying where and when the figures were measured."""
    import numba
    import numpy

    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=HERE
    ).stdout.strip()
    load = ", ".join(f"{value:.2f}" for value in os.getloadavg())
    return (
        f"{datetime.date.today().isoformat()}, commit {commit or 'unknown'}, "
        f"{os.cpu_count()} cores ({platform.machine()}), load average before the run {load}, "
        f"Python {platform.python_version()}, numpy {numpy.__version__}, numba {numba.__version__}"
    )


def chosen_modules(arguments: list[str]) -> list[str]:
    """The modules named on the command line (all of :data:`MODULES` when none is named)."""
    unknown = [name for name in arguments if name not in MODULES]
    if unknown:
        raise SystemExit(f"unknown benchmark module(s) {unknown}; valid: {MODULES}")
    return arguments or MODULES


def compile_package() -> None:
    """Compile uwsnake's bytecode, as ``pip install`` does for an installed package.

    An editable install under ``PYTHONDONTWRITEBYTECODE`` (this machine sets it) would
    otherwise compile every module from source at each start (about 0.1 s for a sweep's
    process), which no installed copy does; stale bytecode of an edited module is redone.
    """
    import compileall

    import uwsnake

    compileall.compile_dir(pathlib.Path(uwsnake.__file__).parent, quiet=1)


def main() -> None:
    """Run the chosen modules in order, save their figures and regenerate docs/performance.md."""
    compile_package()
    figures, measured = {}, {}
    for name in chosen_modules(sys.argv[1:]):
        print(f"== {name}", flush=True)
        line = conditions()
        figures[name] = importlib.import_module(name).main()
        measured[name] = {"conditions": line, "rows": figures[name].get("rows", [])}
    out = pathlib.Path("results")
    out.mkdir(exist_ok=True)
    saved = out / "benchmarks.json"
    if saved.exists():
        figures = {**json.loads(saved.read_text()), **figures}
    saved.write_text(json.dumps(figures, indent=2) + "\n")
    old = json.loads(performance_page.DATA.read_text()) if performance_page.DATA.exists() else None
    performance_page.write(performance_page.merge(old, measured, MODULES))
    print(f"figures written to {saved.resolve()}")
    print(f"table written to {performance_page.PAGE}")


if __name__ == "__main__":
    main()
