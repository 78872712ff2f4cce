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
  errors (a missing or misspelt option) print the usage and one `error:` line. A write the
  system refuses (a full disk: ENOSPC; a file-size limit: EFBIG; an I/O error) is one
  `error:` line naming the file, exit 2 for a run, an export, a report or `export-c`, 1 for a
  sweep (its journal keeps every record written before, cut back to its last whole line).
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
  A write that fails midway (a full disk, a file-size limit, in a run recorded on disk too)
  removes what it had written: the old run, or nothing, stays.
- **Only what is uwsnake's is replaced.** `--out` replaces a directory only if it is a run
  directory uwsnake wrote, recognised by its manifest (format 1, listing `summary.json`,
  every listed file a regular file of the listed size, `summary.json` matching its digest),
  not by the names of its files: a directory that merely holds a `manifest.json` or a
  `summary.json` is refused without `--force`. One writer at a time: `uwsnake run` holds
  the lock file `.<name>.lock` beside `--out` from before the simulation until the run
  directory is in place, and a second writer of the same `--out` is refused at once, naming
  the first by its process id (a sweep locks its directory with `sweep.lock` likewise).
- **Divergence stays divergence.** A run that diverges, under any controller (the joint
  controllers, heading, LOS, orientation), exits 3 with its partial results written and
  marked `"diverged": true`; the metrics and figures of a partial run (a single row
  included) are NaN or inf where they cannot be computed, never a crash, a bad-input error
  or a numpy warning.
- **Values no simulation can represent are refused by name**, at validation, in the Python
  API as in the command line: subnormal numbers; a relative tolerance above 1 or below
  machine precision (2.2e-16); a start time so large that the sample instants are not
  resolved to 1e-4 of a period; positions so far out that floats there are coarser than
  1e-8 of a link; angles beyond 1e6 rad; gaits whose accelerations `A w^2` overflow;
  scale factors and damping ratios above 1e100; more than 1e15 sample periods; and, in
  `simulate`, a run whose rows would not fit in the machine's memory, before anything is
  allocated.
- **The right culprit.** A reference that turns NaN is named as the reference, with the
  instant, not as the controller's torque or a stiff plant; a vector key or argument takes
  one number (the Python API: the same for every entry) or exactly its number of entries,
  never a list of one stretched over every joint (`orientation.beta` as
  `plant.actuator_efficiency`); a divergence message is one line.
- **Interrupts.** Ctrl-C during `uwsnake run` stops with status 130 and one line saying
  where the run stopped; nothing is written. A sweep journals every finished sample (a line
  each, one `write` and `fsync` per finished task), so a killed sweep, run again with the
  same arguments (or `--resume`), takes the journalled samples and loses at most the tasks
  being run or written;
  `tests/cli/test_interrupts.py` sends the signals to real processes (a run recorded on disk
  removes what it had recorded; after kill -9 the next run into the same directory removes it).
- **Fuzzed.** `tests/experiments/test_fuzz.py` draws scenario keys with values of the right
  and wrong types and of extreme magnitudes, and gives every numeric key each of 1e308, -1e308, the
  smallest subnormal, -0.0, nan, inf and -inf; every draw must run, be refused by a
  ValueError naming a drawn key, or be reported as diverged, without a numpy warning.

## The trust model

- **What is read, never executed.** uwsnake reads scenario files (TOML, parsed as data; a
  `--set` value is a TOML literal or a number expression of `pi`, numbers and `+ - * / **`,
  evaluated by its own bounded parser, never `eval`), run directories (JSON, CSV, `.npy`
  arrays read as raw little-endian floats, never with pickles), sweep journals (JSON lines)
  and identification logs (MCAP, rosbag2, CSV). Nothing it reads is executed, imported or
  unpickled; a damaged file is named in one line.
- **What is trusted.** The Python code a user registers (controllers, builders) runs as
  given. A Dask scheduler given with `--scheduler` is trusted like the local machine: Dask
  sends it pickled functions and results, so it must be your own (reach it over a trusted
  network or an SSH tunnel).
- **Symbolic links in inputs.** The loaders read a run directory only from its own files:
  a file that is a symbolic link leading out of the directory is refused (with or without
  a manifest), so a run directory without a manifest does not follow links out of itself.
  A file listed in a manifest is a regular file when written; a link in its place is not
  taken as a run directory's.
- **Symbolic links in outputs.** A `--out` that is a symbolic link is resolved explicitly:
  followed only to a run directory uwsnake wrote (which is replaced in place, and the path
  it was written to is printed); a broken link, a loop of links, or a link to anything else
  is refused, `--force` or not, and nothing is created at a link's target. A single file
  (`report --out`, `export --out`) is written beside its path and renamed onto it, which
  replaces a link there by the file, never writing through it.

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
Latin-1; the ownership rows name directories made for them (`{junk_manifest}`: a
`manifest.json` that is not uwsnake's; `{empty_manifest}`: one listing nothing;
`{summary_only}`: a `summary.json` without a manifest; `{cut_run}`, `{edited_run}`,
`{linked_run}`: a copy of a run with a file cut, changed, or made a link; `{run_copy}`: a
copy of a run; `{dangling}`, `{loop}`, `{link_foreign}`, `{link_empty}`, `{link_file}`,
`{link_run}`: symbolic links; `{locked}`: a directory another process is writing, holding
its lock). Rows marked "every fsync fails" run with `os.fsync` failing with ENOSPC (as a
full disk reports a write it could not keep); rows with "files limited to" run in a real
process under `RLIMIT_FSIZE` (writes past it fail with EFBIG); both check that no
temporary file is left and, for exit 2, that every file is as it was. A row that exits 3
also loads the partial run it wrote. A `loader` row's message must not hold numpy's advice
or a line break.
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
