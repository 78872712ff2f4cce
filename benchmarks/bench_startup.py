"""Start-up: ``import uwsnake``, ``uwsnake --help`` and ``uwsnake list`` against ``import numpy``.

Each command runs in a fresh process, best of seven (the machine is shared). Targets: the CLI at
most 3x ``import numpy``, ``import uwsnake`` at most 4x.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

REPEATS = 7
UWSNAKE = os.path.join(os.path.dirname(sys.executable), "uwsnake")
COMMANDS = {
    "import numpy": [sys.executable, "-c", "import numpy"],
    "import uwsnake": [sys.executable, "-c", "import uwsnake"],
    "uwsnake --help": [UWSNAKE, "--help"],
    "uwsnake list": [UWSNAKE, "list"],
}


def best_wall(command: list[str]) -> float:
    """Best wall time [s] of ``command`` over :data:`REPEATS` fresh processes."""
    walls = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True)
        walls.append(time.perf_counter() - start)
    return min(walls)


def main() -> dict:
    """Print and return the start-up times and their ratios to ``import numpy``."""
    walls = {name: best_wall(command) for name, command in COMMANDS.items()}
    numpy = walls["import numpy"]
    print(f"Start-up, best of {REPEATS} fresh processes:")
    figures = {}
    for name, wall in walls.items():
        ratio = wall / numpy
        figures[name] = {"wall_s": wall, "ratio_to_import_numpy": ratio}
        print(f"  {name:16s} {wall * 1e3:7.1f} ms  {ratio:5.2f}x import numpy")
    return figures


if __name__ == "__main__":
    main()
