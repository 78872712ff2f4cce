"""Write ``docs/reliability.md`` from the catalogue of bad inputs (``tests/catalogue_cases.py``).

Run ``python benchmarks/reliability_table.py``; ``tests/test_catalogue.py`` fails while the
committed page differs from what this writes.
"""

from __future__ import annotations

import importlib.util
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "reliability.md"

__all__ = ["PAGE", "main", "render", "table"]

INTRO = """\
# Reliability

What uwsnake answers when it is given something it cannot use: a bad argument, a broken
scenario file, a damaged run directory, an interrupted run. The catalogue below is run by
`tests/test_catalogue.py`; this page is written from it by `benchmarks/reliability_table.py`
(a test fails when the two differ), so every row is checked on every test run.

## What is guaranteed

Each point holds for every row of the catalogue below.

- **Exit status.** `uwsnake` exits 0 on success, 2 on bad input (an unknown scenario, key,
  option or file, a value of the wrong type or out of range, a directory it must not
  write), 3 when the simulation diverged (the results up to the divergence are written and
  the message says when and why), 130 when interrupted with Ctrl-C, and 1 when a sweep
  stops early for another reason (its finished samples stay in the journal). A bad input
  prints exactly one line, `error: ...`, on stderr, and never a Python traceback; argparse's own
  errors (a missing or misspelt option) print the usage and one `error:` line.
- **Messages name what is wrong.** Each message names the key, option, parameter or file at
  fault, the value given and, where there is one, the valid range or the closest valid name
  (`did you mean 'duration'?`). The Python checks share one format
  (`uwsnake.validation`): `name=value what is wrong; valid: range [unit]`.
- **Exception types.** The Python API raises `ValueError` for bad arguments, or one of its
  documented subclasses: `uwsnake.experiments.ScenarioError` (scenario keys and files),
  `uwsnake.io.errors.RunDirectoryError` (run directories), `uwsnake.io.journal.JournalMismatch`
  (a sweep journal of another job). A run that diverges raises
  `uwsnake.sim.SimulationDiverged` (a `RuntimeError`) holding the partial result. An
  `AttributeError`, `KeyError`, `TypeError`, `IndexError` or `MemoryError` from uwsnake's
  own code is a bug, except Python's own `TypeError` for a call with missing or unknown
  arguments. `SwimEnv.step` before `reset` raises Gymnasium's `ResetNeeded`.
- **Refused before work starts.** Scenario keys are checked when the scenario is loaded and
  the whole run (sizes, sample times, the controller's design) when it is set up; the
  command line also checks the estimated memory and time against its budget
  (`--max-memory`, `--max-time`) before the first sample. A refused command leaves every
  file it was given as it was (the catalogue checks this for each `cli` row that exits 2).
- **Long runs are bounded in memory, not refused.** `uwsnake run` records a run whose rows
  would take more than 1 GiB of memory on disk while it runs (or any run with `--stream`;
  [long-runs.md](long-runs.md)), so its memory does not grow with `duration`; such a run is
  refused only when the file system of `--out` lacks the room, naming `duration`,
  `sample_time` and the space. `uwsnake sweep` checks `--samples` against the memory and
  time budgets before it draws a sample, and `uwsnake study` each of its runs before the
  first. A stiff plant cannot hold an integrator forever: the adaptive integrators stop a
  sample interval after a fixed amount of work (`integrator = "solve_ivp"` after 240 000
  model evaluations) and report the run as diverged, saying why.
- **Run directories are whole or absent.** A run directory is written beside its target and
  swapped into place, `manifest.json` (sizes and SHA-256 of every file) last; the loaders
  check each file against it, so a cut, changed or foreign file is named rather than read.
- **Interrupts.** Ctrl-C during `uwsnake run` stops with status 130 and one line saying
  where the run stopped; nothing is written. A sweep journals every finished sample (a line
  each, one `write` and `fsync` per finished task), so a killed sweep, run again with the
  same arguments (or `--resume`), takes the journalled samples and loses at most the tasks
  being run or written;
  `tests/cli/test_interrupts.py` sends the signals to real processes (a run recorded on disk
  removes what it had recorded; after kill -9 the next run into the same directory removes it).
- **Fuzzed.** `tests/experiments/test_fuzz.py` draws scenario keys with values of the right and
  wrong types and of extreme magnitudes; every draw must run, be refused by a ValueError naming a
  drawn key, or be reported as diverged.

## The catalogue

Kinds: `cli` runs `uwsnake` in-process through `uwsnake.cli.main` (rows marked ◆ also
in a real process); `toml` runs `uwsnake run case.toml` and loads the file with
`uwsnake.experiments.load_scenario`; `api` and `env` evaluate the Python expression (a
3-link robot `P`, its models `M` and `SM`, a PD controller `C`, an L1 controller `J`, the
gait `R`; `started()` is a `SwimEnv` after `reset`); `loader` reads a valid run directory
after the change shown; `journal` opens a sweep journal holding the lines shown. In the
`cli` rows, `…` stands for `--set duration=0.1 --no-plots` (a 0.1 s run without figures).
The message column is text the message must contain. Placeholders: `{run}` a valid run
directory, `{file}` a plain file, `{empty}` an empty directory, `{foreign}` a directory of
other files, `{cwd}` the working directory (which holds `dir.toml`, a directory),
`{journal}` a directory with another sweep's journal, `{latin1}` a scenario file in
Latin-1.
"""


def _catalogue():
    path = ROOT / "tests" / "catalogue_cases.py"
    spec = importlib.util.spec_from_file_location("_reliability_catalogue", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def _cell(text: str) -> str:
    """``text`` as the code span of one Markdown table cell."""
    text = text.replace("|", "\\|")
    fence = "``" if "`" in text else "`"
    pad = " " if "`" in text else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def table() -> str:
    """The Markdown table of every catalogue row."""
    catalogue = _catalogue()
    lines = [
        "| id | kind | input | outcome | message names |",
        "|---|---|---|---|---|",
    ]
    for case in catalogue.CASES:
        kind = case.kind + (" ◆" if case.subprocess else "")
        name = _cell(case.name) if case.name else ""
        shown = _cell(catalogue.shown_input(case))
        lines.append(f"| `{case.id}` | {kind} | {shown} | {case.outcome} | {name} |")
    return "\n".join(lines) + "\n"


def render() -> str:
    """The whole page ``docs/reliability.md``."""
    return INTRO + "\n" + f"{len(_catalogue().CASES)} rows.\n\n" + table()


def main() -> None:
    """Write the page (atomically)."""
    from uwsnake.io import atomic_write

    with atomic_write(PAGE) as handle:
        handle.write(render())
    print(f"written {PAGE}")


if __name__ == "__main__":
    main()
