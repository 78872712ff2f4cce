"""Ctrl-C, kill -9 and concurrent sweeps: real processes and real signals.

Each test starts ``uwsnake`` in a subprocess, signals it once the work has started, and
checks what a user sees (exit status, one line on stderr, no traceback) and what is left
behind (no results directory, no worker process, a lock that a later sweep takes over).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from uwsnake.experiments import load_scenario
from uwsnake.experiments.sweep import JOURNAL, run_sweep
from uwsnake.experiments.sweep.lock import LOCK_FILE, DirectoryBusy, DirectoryLock

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="reads /proc, sends signals")

#: Runs the command line in a child process; prints "ready" once uwsnake is imported, so
#: that a signal lands in the command, not in the imports.
DRIVER = (
    "import signal, sys\n"
    "signal.signal(signal.SIGINT, signal.default_int_handler)  # even if inherited ignored\n"
    "from uwsnake.cli import main\n"
    "import uwsnake.cli.run, uwsnake.experiments.scenario, uwsnake.sim.planner  # the lazy ones\n"
    "print('ready', file=sys.stderr, flush=True)\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


def start(args: list[str], **kwargs) -> subprocess.Popen:
    process = subprocess.Popen(
        [sys.executable, "-c", DRIVER, *args],
        env={**os.environ, "MPLBACKEND": "Agg"},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )
    assert process.stderr.readline().strip() == "ready"
    return process


def descendants(pid: int) -> set[int]:
    """The pids of every living descendant of ``pid`` (from /proc/<pid>/task/*/children)."""
    found, todo = set(), [pid]
    while todo:
        parent = todo.pop()
        for task in Path(f"/proc/{parent}/task").glob("*"):
            try:
                children = (task / "children").read_text().split()
            except OSError:
                continue
            for child in map(int, children):
                if child not in found:
                    found.add(child)
                    todo.append(child)
    return found


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, dead but not yet reaped, does not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


def wait_for(condition, timeout: float, process: subprocess.Popen, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if process.poll() is not None:
            pytest.fail(f"exited ({process.returncode}) before {what}: {process.communicate()}")
        if time.monotonic() > deadline:
            process.kill()
            pytest.fail(f"no {what} within {timeout} s: {process.communicate()}")
        time.sleep(0.05)


def stop(process: subprocess.Popen, workers: set[int] = frozenset()) -> None:
    """Kill ``process`` and the ``workers`` it started, if still running; never hang."""
    for pid in workers:
        if alive(pid):
            os.kill(pid, signal.SIGKILL)
    if process.poll() is None:
        process.kill()
    try:
        process.communicate(timeout=10)
    except subprocess.TimeoutExpired:  # a survivor holds the pipes: let it go
        process.stdout.close()
        process.stderr.close()


# -- uwsnake run -----------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize(
    "scenario",
    [
        "paper-case1",  # L1, linear: the compiled executor
        "paper-orientation",  # nonlinear: the Python executor
    ],
)
def test_ctrl_c_stops_a_run_at_once_with_one_line_and_no_results(tmp_path, scenario):
    out = tmp_path / "results"
    # ~30 s of work (duration 500 s, 100 RK4 steps per sample), stopped after ~1.5 s
    args = ["run", scenario, "--out", str(out), "--set", "duration=500"]
    process = start(
        [*args, "--set", "simulation.integrator='rk4'", "--set", "simulation.substeps=100"]
    )
    try:
        time.sleep(1.5)  # into the simulation: the set-up takes ~0.3 s
        assert process.poll() is None, process.communicate()
        process.send_signal(signal.SIGINT)
        signalled = time.monotonic()
        _out, err = process.communicate(timeout=30)
        elapsed = time.monotonic() - signalled
    finally:
        stop(process)
    assert process.returncode == 130, err
    assert elapsed < 2.0, f"stopped {elapsed:.2f} s after the signal"
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("interrupted"), err
    assert "of the 500 s run; no results written" in lines[0]
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name != "results"]  # no partial siblings


# -- sweeps ----------------------------------------------------------------------------------


def sweep_args(out: Path, *extra: str) -> list[str]:
    # 200 samples of 100 s at 20 RK4 steps per sample: a task (10 samples) takes ~10 s
    return [
        "sweep",
        "paper-case1",
        "--samples",
        "200",
        "--seed",
        "3",
        "--out",
        str(out),
        "--no-plots",
        "--set",
        "duration=100",
        "--set",
        "simulation.integrator='rk4'",
        "--set",
        "simulation.substeps=20",
        *extra,
    ]


def workers_started(process: subprocess.Popen, count: int):
    def check() -> bool:
        return len(descendants(process.pid)) >= count

    return check


@pytest.mark.slow
def test_kill_9_of_a_sweep_leaves_no_worker_behind(tmp_path):
    process = start(sweep_args(tmp_path / "sweep", "--workers", "2"))
    workers = set()
    try:
        wait_for(workers_started(process, 2), 60, process, "two workers")
        time.sleep(0.5)  # the workers are running their first tasks
        workers = descendants(process.pid)
        assert all(alive(pid) for pid in workers)
        process.kill()  # SIGKILL: no handler, no cleanup in the parent
        process.wait(timeout=10)
        deadline = time.monotonic() + 5.0
        while any(alive(pid) for pid in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        survivors = [pid for pid in workers if alive(pid)]
    finally:
        stop(process, workers)
    assert not survivors, f"workers {survivors} outlived the sweep"


@pytest.mark.slow
@pytest.mark.parametrize("group", [True, False], ids=["ctrl-c", "kill-int-parent"])
def test_sigint_of_a_parallel_sweep_stops_it_and_its_workers_at_once(tmp_path, group):
    # Ctrl-C in a terminal signals the process group (parent and workers); ``kill -INT``
    # the parent only, whose workers are in the middle of ~10 s tasks
    out = tmp_path / "sweep"
    process = start(sweep_args(out, "--workers", "2"), start_new_session=True)
    workers = set()
    try:
        wait_for(workers_started(process, 2), 60, process, "two workers")
        time.sleep(0.5)
        workers = descendants(process.pid)
        if group:
            os.killpg(process.pid, signal.SIGINT)
        else:
            process.send_signal(signal.SIGINT)
        signalled = time.monotonic()
        _out, err = process.communicate(timeout=30)
        elapsed = time.monotonic() - signalled
        survivors = [pid for pid in workers if alive(pid)]
    finally:
        stop(process, workers)
    assert process.returncode == 130, err
    assert elapsed < 3.0, f"stopped {elapsed:.2f} s after the signal"
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip().splitlines()[-1].startswith("error: sweep interrupted after")
    assert not survivors
    assert not (out / LOCK_FILE).exists()


@pytest.mark.slow
def test_second_sweep_into_a_busy_directory_is_refused_then_takes_over_a_dead_lock(tmp_path):
    out = tmp_path / "sweep"
    process = start(sweep_args(out, "--workers", "1"))
    try:
        wait_for((out / JOURNAL).exists, 60, process, "a journal")
        status = subprocess.run(
            [sys.executable, "-c", DRIVER, *sweep_args(out, "--workers", "1")],
            env={**os.environ, "MPLBACKEND": "Agg"},
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert process.poll() is None  # the first sweep is still running
        process.kill()  # it leaves its lock file behind
        process.wait(timeout=10)
    finally:
        stop(process)
    assert status.returncode == 2
    ready, *lines = status.stderr.strip().splitlines()
    assert ready == "ready" and len(lines) == 1, status.stderr  # one line, no traceback
    assert f"{str(out)!r} is in use by another sweep (process {process.pid}" in lines[0]
    assert (out / LOCK_FILE).read_text().strip() == str(process.pid)
    # the owner is dead: its flock went with it, the next sweep takes the directory over
    scenario = load_scenario("paper-case1").with_overrides({"duration": 1.0})
    result = run_sweep(scenario, 2, seed=3, out_dir=out, workers=1, fresh=True)
    assert len(result.rows) == 2 and not (out / LOCK_FILE).exists()


def test_lock_is_exclusive_within_one_process_and_released(tmp_path):
    first = DirectoryLock(tmp_path).acquire()
    with pytest.raises(DirectoryBusy, match=rf"process {os.getpid()}"):
        DirectoryLock(tmp_path).acquire()
    first.release()
    first.release()  # twice is harmless
    assert not (tmp_path / LOCK_FILE).exists()
    with DirectoryLock(tmp_path) as again:
        assert (tmp_path / LOCK_FILE).read_text().strip() == str(os.getpid())
        assert again.path == tmp_path / LOCK_FILE
    assert not (tmp_path / LOCK_FILE).exists()
