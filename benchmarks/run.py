"""Run every benchmark (``make bench``) and write their figures to results/benchmarks.json."""

from __future__ import annotations

import importlib
import json
import pathlib
import sys

HERE = pathlib.Path(__file__).parent
sys.path.insert(0, str(HERE))

MODULES = ["bench_startup", "bench_simulation", "bench_sweep"]


def main() -> None:
    """Run the benchmark modules in order and save what they measured."""
    figures = {}
    for name in MODULES:
        print(f"== {name}")
        figures[name] = importlib.import_module(name).main()
    out = pathlib.Path("results")
    out.mkdir(exist_ok=True)
    (out / "benchmarks.json").write_text(json.dumps(figures, indent=2) + "\n")
    print(f"figures written to {(out / 'benchmarks.json').resolve()}")


if __name__ == "__main__":
    main()
