"""
6. Your robot: the controller as C
==================================

``uwsnake export-c SCENARIO --out DIR`` writes the scenario's controller as two
dependency-free C99 files for the robot's microcontroller: fixed-size arrays, no
allocation, one function called once per sample period (:doc:`../hardware`). The C code
reproduces the Python controller's torques to about 1e-13 N m (the tests compile and
compare it).
"""

# %%
import pathlib

from uwsnake.cli import main

status = main(["export-c", "paper-case1", "--out", "results/c"])
assert status == 0
for path in sorted(pathlib.Path("results/c").iterdir()):
    print(f"{path.name}: {path.stat().st_size // 1024} kB")

# %%
# The interface, from the header:

header = next(pathlib.Path("results/c").glob("*.h")).read_text()
print(
    "\n".join(line for line in header.splitlines() if line.startswith(("void", "int", "#define")))
)
