"""A run directory is written as a whole: killed writers, re-runs, --force, leftovers.

The kill tests start a real ``uwsnake run`` in a subprocess, wait for a chosen moment of its
write (its temporary sibling appears, the table is in it, the manifest is in it), kill it
with SIGKILL, and check that the target is the previous complete run (or absent), never a
mixture, and that the next run cleans what the killed one left.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

import uwsnake.io.replace as replace  # noqa: E402
from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate  # noqa: E402
from uwsnake.cli import main  # noqa: E402
from uwsnake.control import JointPD  # noqa: E402
from uwsnake.io import atomic_write  # noqa: E402
from uwsnake.io.leftovers import process_start, writer_tag  # noqa: E402
from uwsnake.io.load import RunDirectoryError, load_run  # noqa: E402
from uwsnake.io.rundir import write_run  # noqa: E402
from uwsnake.plots.report import write_report  # noqa: E402

RUNNER = "import sys; from uwsnake.cli import main; sys.exit(main(sys.argv[1:]))"

# the same CLI, on a system without RENAME_EXCHANGE, stopping between its two renames
SLOW_FALLBACK = """
import os, sys, time
import uwsnake.io.replace as replace
replace._exchange = lambda first, second: False
rename = os.rename
def slow_rename(source, target):
    rename(source, target)
    if ".old-" in os.path.basename(target):
        time.sleep(120)  # the test kills the process here
os.rename = slow_rename
from uwsnake.cli import main
sys.exit(main(sys.argv[1:]))
"""

RUN = ["run", "pd-lateral-undulation", "--set", "duration=0.5", "--out", "run"]


def _start(cwd: Path, *args: str, script: str = RUNNER) -> subprocess.Popen:
    env = os.environ | {"MPLBACKEND": "Agg"}
    command = [sys.executable, "-c", script, *args]
    return subprocess.Popen(
        command, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _uwsnake(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    process = _start(cwd, *args)
    out, err = process.communicate(timeout=300)
    assert process.returncode == 0, err
    return subprocess.CompletedProcess(process.args, process.returncode, out, err)


def _siblings(target: Path) -> list[Path]:
    return sorted(p for p in target.parent.iterdir() if p.name.startswith(f".{target.name}."))


def _wait_for(find, process: subprocess.Popen, timeout: float = 300.0):
    """Poll ``find()`` until it returns a path; None if the process succeeded first."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = find()
        if found is not None:
            return found
        if process.poll() is not None:
            out, err = process.communicate()
            assert process.returncode == 0, f"uwsnake run failed:\n{out}\n{err}"
            return None
        time.sleep(0.002)
    process.kill()
    pytest.fail("the moment never came")


def _kill(process: subprocess.Popen) -> None:
    os.kill(process.pid, signal.SIGKILL)
    process.communicate(timeout=60)
    assert process.returncode == -signal.SIGKILL


def _seed_of_complete_run(directory: Path) -> int:
    """The seed of the run at ``directory``, which must hold exactly its manifest's files."""
    manifest = json.loads((directory / "manifest.json").read_text())
    present = sorted(p.name for p in directory.iterdir())
    assert present == sorted([*manifest["files"], "manifest.json"])
    return load_run(directory).metadata["seed"]  # checks every file against the manifest


def _partial_holding(target: Path, name: str | None):
    def find():
        for path in _siblings(target):
            if ".partial-" in path.name and (name is None or (path / name).exists()):
                return path
        return None

    return find


@pytest.mark.slow
@pytest.mark.parametrize(
    ("moment", "old"),
    [(None, True), ("timeseries.csv", True), ("timeseries.csv", False), ("manifest.json", True)],
)
def test_a_killed_run_leaves_the_old_run_or_nothing(tmp_path, monkeypatch, moment, old):
    monkeypatch.chdir(tmp_path)
    target = tmp_path / "run"
    if old:
        assert main([*RUN, "--seed", "1", "--no-plots"]) == 0
        assert _seed_of_complete_run(target) == 1
    process = _start(tmp_path, *RUN, "--seed", "2")  # with figures: a second of writing
    partial = _wait_for(_partial_holding(target, moment), process)
    if partial is None:  # only possible for the last moment, which is short
        assert moment == "manifest.json" and process.returncode == 0
        assert _seed_of_complete_run(target) == 2
    else:
        _kill(process)
        if old:
            # the manifest is written last, the swap follows: the old run, or the new one
            expected = {1, 2} if moment == "manifest.json" else {1}
            assert _seed_of_complete_run(target) in expected
        else:
            assert not target.exists()
        assert _siblings(target)  # the killed writer's temporary directory
    # the next run cleans the leftovers of the killed one
    _uwsnake(tmp_path, *RUN, "--seed", "3", "--no-plots")
    assert _seed_of_complete_run(target) == 3
    assert not list(target.glob("*.png"))  # no figure of the killed run, none of the old
    assert _siblings(target) == []


@pytest.mark.slow
def test_a_run_killed_between_the_two_renames_is_restored(tmp_path, monkeypatch):
    """Without RENAME_EXCHANGE the old directory is renamed aside first; a kill there."""
    monkeypatch.chdir(tmp_path)
    target = tmp_path / "run"
    assert main([*RUN, "--seed", "1", "--no-plots"]) == 0
    process = _start(tmp_path, *RUN, "--seed", "2", "--no-plots", script=SLOW_FALLBACK)

    def old_aside():
        return next((p for p in _siblings(target) if ".old-" in p.name), None)

    aside = _wait_for(old_aside, process)
    assert aside is not None
    _kill(process)
    assert not target.exists()
    assert _seed_of_complete_run(aside) == 1  # the old run, complete, beside
    with pytest.raises(RunDirectoryError, match="interrupted.*restores") as info:
        load_run(target)
    assert "run" in str(info.value)
    finished = _uwsnake(tmp_path, *RUN, "--seed", "3", "--no-plots")
    assert "restored" in finished.stderr
    assert _seed_of_complete_run(target) == 3
    assert _siblings(target) == []


# -- in-process: replacing, refusing, failing ---------------------------------------------


@pytest.fixture(scope="module")
def run():
    params = SnakeParams(n_links=3)
    return simulate(FullModel(params), JointPD(3, 0.01), LateralUndulation(2), duration=0.3)


def _figure():
    figure, axes = plt.subplots(figsize=(2, 2))
    axes.plot([0, 1], [1, 0])
    return figure


@pytest.mark.slow
def test_a_rerun_replaces_the_directory_as_a_whole(run, tmp_path):
    target = tmp_path / "run"
    write_run(run, target, figures={"custom": _figure(), "torques": _figure()})
    write_report(target)  # `uwsnake report` writes into the run directory
    (target / "animation.mp4").write_bytes(b"not really")  # as `uwsnake animate` would
    assert load_run(target).time.size == run.time.size  # files it did not write: ignored
    write_run(run, target, plots=False)
    assert sorted(p.name for p in target.iterdir()) == [
        "manifest.json",
        "summary.json",
        "timeseries.csv",
    ]
    assert _siblings(target) == []


def test_the_exchange_and_the_two_rename_fallback_give_the_same_directory(
    run, tmp_path, monkeypatch
):
    target = tmp_path / "run"
    write_run(run, target, extra_files={"notes.txt": lambda p: p.write_text("a")})
    monkeypatch.setattr(replace, "_exchange", lambda first, second: False)
    write_run(run, target, extra_files={"other.txt": lambda p: p.write_text("b")})
    names = sorted(p.name for p in target.iterdir())
    assert names == ["manifest.json", "other.txt", "summary.json", "timeseries.csv"]
    assert json.loads((target / "manifest.json").read_text())["files"]["other.txt"]["size"] == 1
    assert _siblings(target) == []


def test_a_failed_write_leaves_the_old_run_and_no_temporary_directory(run, tmp_path):
    target = tmp_path / "run"
    write_run(run, target, extra_files={"first.txt": lambda p: p.write_text("1")})
    before = {p.name: p.read_bytes() for p in target.iterdir()}

    class Broken:
        def savefig(self, *args, **kwargs):
            raise RuntimeError("figure failed")

    other = dataclasses.replace(run, metadata={**run.metadata, "seed": 99})
    with pytest.raises(RuntimeError, match="figure failed"):
        write_run(other, target, figures={"broken": Broken()})
    assert {p.name: p.read_bytes() for p in target.iterdir()} == before
    assert _siblings(target) == []


def test_figures_given_as_a_call_are_asked_for_after_the_data_files(run, tmp_path):
    target = tmp_path / "run"
    written_before = []

    def figures():  # e.g. FigureRenderer.render_later's: waits for figures drawn meanwhile
        (partial,) = [p for p in _siblings(target) if ".partial-" in p.name]
        written_before.append(sorted(p.name for p in partial.iterdir()))
        return {"late": b"\x89PNG late"}

    write_run(run, target, figures=figures)
    assert written_before == [["summary.json", "timeseries.csv"]]
    assert (target / "late.png").read_bytes() == b"\x89PNG late"
    assert "late.png" in json.loads((target / "manifest.json").read_text())["files"]
    before = {p.name: p.read_bytes() for p in target.iterdir()}
    with pytest.raises(ValueError, match="'late.png' is not a free"):  # named as a figure
        write_run(run, target, figures=lambda: {"late": b"x"}, extra_files={"late.png": print})
    assert {p.name: p.read_bytes() for p in target.iterdir()} == before
    assert _siblings(target) == []


def test_a_failed_second_rename_puts_the_old_run_back(run, tmp_path, monkeypatch):
    target = tmp_path / "run"
    write_run(run, target, extra_files={"first.txt": lambda p: p.write_text("1")})
    monkeypatch.setattr(replace, "_exchange", lambda first, second: False)
    rename = os.rename

    def failing(source, destination):
        if ".partial-" in os.path.basename(source):
            raise OSError(28, "No space left on device")
        rename(source, destination)

    monkeypatch.setattr(os, "rename", failing)
    with pytest.raises(ValueError, match="cannot write the run directory .*No space") as info:
        write_run(run, target, plots=False)
    assert str(target) in str(info.value) and isinstance(info.value.__cause__, OSError)
    monkeypatch.undo()
    assert (target / "first.txt").exists()
    load_run(target)
    assert _siblings(target) == []


def test_a_directory_that_is_not_a_run_is_refused_without_force(run, tmp_path, capsys):
    documents = tmp_path / "Documents"
    documents.mkdir()
    (documents / "thesis.tex").write_text("precious")
    with pytest.raises(ValueError, match="not a uwsnake run directory.*--force") as info:
        write_run(run, documents)
    assert str(documents) in str(info.value)
    assert sorted(p.name for p in documents.iterdir()) == ["thesis.tex"]
    assert _siblings(documents) == []
    args = ["run", "pd-lateral-undulation", "--set", "duration=0.2", "--no-plots"]
    assert main([*args, "--out", str(documents)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: output directory {str(documents)!r} is not empty")
    assert err.count("\n") == 1 and (documents / "thesis.tex").exists()
    assert main([*args, "--out", str(documents), "--force"]) == 0
    assert not (documents / "thesis.tex").exists()
    assert load_run(documents).metadata["scenario"] == "pd-lateral-undulation"


def test_targets_that_are_not_replaced(run, tmp_path, monkeypatch):
    empty = tmp_path / "empty"
    empty.mkdir()
    write_run(run, empty, plots=False)  # an empty directory is taken
    assert (empty / "manifest.json").exists()
    file = tmp_path / "file"
    file.write_text("")
    with pytest.raises(ValueError, match="exists and is not a directory"):
        write_run(run, file, plots=False)
    monkeypatch.chdir(empty)
    with pytest.raises(ValueError, match="holds the current directory"):
        write_run(run, ".", plots=False)
    with pytest.raises(ValueError, match="holds the current directory"):
        write_run(run, tmp_path, plots=False, force=True)
    with pytest.raises(ValueError, match="refusing to replace '/'"):
        write_run(run, "/", plots=False, force=True)


def test_a_symbolic_link_and_the_permissions_are_kept(run, tmp_path):
    real = tmp_path / "real"
    write_run(run, real, plots=False)
    real.chmod(0o750)
    link = tmp_path / "link"
    link.symlink_to(real)
    write_run(run, link, plots=False)
    assert link.is_symlink() and link.resolve() == real.resolve()
    assert stat.S_IMODE(real.stat().st_mode) == 0o750
    assert load_run(link).time.size == run.time.size


# -- leftovers of killed writers ------------------------------------------------------------


def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def _age(path: Path) -> Path:
    """Make ``path`` look older than this process."""
    then = process_start() - 60.0
    os.utime(path, (then, then))
    return path


def test_stale_siblings_are_removed_and_live_ones_kept(run, tmp_path, caplog):
    target = tmp_path / "run"
    host = writer_tag().split("-")[0]
    stale = tmp_path / f".run.partial-{host}-{_dead_pid()}-00aa11bb"
    stale.mkdir()
    (stale / "timeseries.csv").write_text("half")
    _age(stale)
    live = tmp_path / f".run.partial-{host}-{os.getppid()}-22cc33dd"  # a running process
    live.mkdir()
    _age(live)
    other_host = tmp_path / f".run.partial-{'0' if host[0] != '0' else '1'}{host[1:]}-1-44ee55ff"
    other_host.mkdir()
    _age(other_host)
    with caplog.at_level(logging.WARNING, logger="uwsnake.io"):
        write_run(run, target, plots=False)
    assert not stale.exists()
    assert live.exists() and other_host.exists()
    assert f"process {os.getppid()}" in caplog.text and "another host" in caplog.text


def test_stale_temporary_files_of_a_target_are_removed(tmp_path, caplog):
    target = tmp_path / "report.html"
    host = writer_tag().split("-")[0]
    stale = tmp_path / f".report.html.{host}-{_dead_pid()}-abcd1234.tmp.html"
    live = tmp_path / f".report.html.{host}-{os.getppid()}-efgh5678.tmp.html"
    untagged = tmp_path / ".report.html.k2j4h5g6.tmp.html"  # written before tags existed
    unrelated = tmp_path / ".notes.html.abc.tmp.html"
    for path in (stale, live, untagged, unrelated):
        path.write_text("partial")
        _age(path)
    with caplog.at_level(logging.WARNING, logger="uwsnake.io"), atomic_write(target) as handle:
        handle.write("<html></html>")
    assert target.read_text() == "<html></html>"
    assert not stale.exists()
    assert live.exists() and untagged.exists() and unrelated.exists()
    assert str(untagged) in caplog.text and "does not say which process" in caplog.text
    recent = tmp_path / f".report.html.{host}-{_dead_pid()}-ijkl9012.tmp.html"
    recent.write_text("newer than this process: left, and logged")
    with atomic_write(target) as handle:
        handle.write("again")
    assert recent.exists()
