"""Runs recorded on disk (``uwsnake run --stream``): same numbers, flat memory, whole or absent.

A run recorded chunk by chunk into ``.npy`` files must give bitwise the states and torques of
the run in memory (the loop does the same arithmetic; only where the rows go differs), its
post-processed signals to round-off (they are computed window by window with a warm-up),
and a peak resident memory that does not grow with the simulated time. Ctrl-C or kill -9
during such a run leaves no run directory behind.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import uwsnake.sim.compiled_loop as compiled_loop
import uwsnake.sim.python_loop as python_loop
import uwsnake.sim.result as result_module
import uwsnake.sim.streaming as streaming
from uwsnake.cli import main
from uwsnake.experiments import ScenarioError, budget, load_scenario, setup_run, simulate_setup
from uwsnake.io.errors import RunDirectoryError
from uwsnake.io.load import load_run
from uwsnake.sim.recorder import DiskStore

PAPER = load_scenario("paper-case1")


def _small_windows(monkeypatch, *, chunk: int = 97, window: int = 500, warmup: int = 1000):
    """Chunks, windows and warm-ups far shorter than a run, so that a short run has many."""
    monkeypatch.setattr(compiled_loop, "CHUNK_WORK", chunk)
    monkeypatch.setattr(python_loop, "RECORD_CHUNK", chunk)
    monkeypatch.setattr(result_module, "WINDOW_ROWS", window)
    monkeypatch.setattr(streaming, "WINDOW_ROWS", window)
    monkeypatch.setattr(streaming, "POST_WARMUP_ROWS", warmup)


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
def test_a_run_on_disk_is_bitwise_the_run_in_memory(compiled, monkeypatch, tmp_path):
    scenario = PAPER.with_overrides({"duration": 30.0 if compiled else 6.0})
    in_memory = simulate_setup(setup_run(scenario), compiled=compiled)
    _small_windows(monkeypatch)
    setup = setup_run(scenario)
    store = DiskStore(tmp_path, setup.simulation.n_samples + 1)
    on_disk = simulate_setup(setup, compiled=compiled, store=store)
    assert on_disk.streamed and not in_memory.streamed
    assert on_disk.metadata["loop"] == ("compiled" if compiled else "python")
    for name in ("time", "states", "torques", "joint_references"):
        np.testing.assert_array_equal(getattr(on_disk, name), getattr(in_memory, name))
    assert on_disk.heading_references is None and in_memory.heading_references is None
    assert list(on_disk.signals) == list(in_memory.signals)
    for name in ("noise", "r", "sigma_hat_m", "u_l1"):  # recorded by the loop: bitwise
        np.testing.assert_array_equal(on_disk.signals[name], in_memory.signals[name])
    for name in ("sigma_true", "y_id", "u_id"):  # post-processed in windows with a warm-up
        np.testing.assert_allclose(
            on_disk.signals[name], in_memory.signals[name], rtol=1e-12, atol=1e-12
        )
    # the metrics read a run on disk a window at a time and agree with the whole-array ones
    from uwsnake.analysis.metrics import locomotion_metrics, tracking_metrics

    for metric in (lambda r: tracking_metrics(r, 2.0), locomotion_metrics):
        disk, memory = metric(on_disk), metric(in_memory)
        assert disk.keys() == memory.keys()
        for key, value in memory.items():
            assert disk[key] == pytest.approx(value, rel=1e-11, abs=1e-14), key


def test_a_post_processing_with_a_long_memory_is_refused_not_miscomputed(monkeypatch, tmp_path):
    scenario = PAPER.with_overrides({"duration": 5.0})
    _small_windows(monkeypatch, window=100, warmup=50)
    setup = setup_run(scenario)
    rows = setup.simulation.n_samples + 1
    # eq. (12)'s ideal system forgets its start as 0.95^k: 50 samples of warm-up are too few
    with pytest.raises(ScenarioError, match=r"'y_id' at sample 99 depends on more than 50"):
        simulate_setup(setup, store=DiskStore(tmp_path, rows))
    _small_windows(monkeypatch, window=100, warmup=1000)
    (tmp_path / "run").mkdir()
    on_disk = simulate_setup(setup_run(scenario), store=DiskStore(tmp_path / "run", rows))

    def running_sum(result):  # remembers every sample: no warm-up is long enough
        return {"total": np.cumsum(result.torques, axis=0)}

    with pytest.raises(ValueError, match=r"'total' at sample 99 depends on more than 50"):
        streaming.post_signals(on_disk, running_sum, store=DiskStore(tmp_path, rows), warmup=50)

    def delayed(result):  # a finite memory within the warm-up: exact
        return {"late": np.vstack([np.zeros((10, 8)), result.torques[:-10]])}

    late = streaming.post_signals(on_disk, delayed, store=DiskStore(tmp_path, rows), warmup=50)
    np.testing.assert_array_equal(late.signals["late"][10:], on_disk.torques[:-10])
    with pytest.raises(ValueError, match="store=None for a run recorded on disk"):
        streaming.post_signals(on_disk, delayed)


def _run(args: list[str]) -> int:
    return main(["run", "paper-case1", "--no-plots", *args])


def test_a_run_directory_on_disk_loads_and_names_a_damaged_file(tmp_path, capsys):
    memory, disk = tmp_path / "memory", tmp_path / "disk"
    assert _run(["--set", "duration=3", "--out", str(memory)]) == 0
    assert _run(["--set", "duration=3", "--out", str(disk), "--stream"]) == 0
    assert (memory / "timeseries.csv").is_file() and not (disk / "timeseries.csv").exists()
    assert (disk / "timeseries.states.npy").is_file()
    assert (
        json.loads((disk / "summary.json").read_text())["metrics"]
        == json.loads((memory / "summary.json").read_text())["metrics"]
    )
    loaded, csv = load_run(disk), load_run(memory)
    assert loaded.streamed and list(loaded.signals) == list(csv.signals)
    np.testing.assert_allclose(loaded.states, csv.states, rtol=1e-9, atol=1e-9)  # CSV: 10 digits
    np.testing.assert_array_equal(np.load(disk / "timeseries.torques.npy"), loaded.torques)
    assert main(["export", str(disk), "--out", str(tmp_path / "run.mcap")]) == 0
    capsys.readouterr()
    with open(disk / "timeseries.signal.y_id.npy", "r+b") as handle:  # one byte changed
        handle.seek(-1, os.SEEK_END)
        handle.write(b"\x01")
    with pytest.raises(RunDirectoryError, match=r"timeseries\.signal\.y_id\.npy.*SHA-256"):
        load_run(disk)
    (disk / "manifest.json").unlink()
    with pytest.raises(RunDirectoryError, match="no manifest.json"):
        load_run(disk)


def test_a_long_run_is_recorded_on_disk_by_default_and_refused_without_room(monkeypatch):
    long = PAPER.with_overrides({"duration": 1e5})
    assert budget.estimate_run(long, stream=None).streamed  # 1e7 rows: more than STREAM_BYTES
    assert not budget.estimate_run(PAPER, stream=None).streamed
    longer = budget.estimate_run(PAPER.with_overrides({"duration": 1e6}), stream=True)
    assert budget.estimate_run(long, stream=True).memory_bytes == longer.memory_bytes
    assert longer.disk_bytes == pytest.approx(
        10 * budget.estimate_run(long, stream=True).disk_bytes
    )
    assert budget.estimate_run(long, stream=True).memory_bytes < 2**30  # the 1 GB
    monkeypatch.setattr(budget, "free_bytes", lambda path: (1e9, Path("/results")))
    with pytest.raises(ScenarioError, match=r"to disk \(duration=100000 s.*'/results'"):
        budget.check_budget(long, stream=None, out_dir="results/x", seconds=float("inf"))


# -- real processes -----------------------------------------------------------------------------

_RSS_DRIVER = (
    "import json, sys\n"
    "from uwsnake.cli import main\n"
    "from uwsnake.experiments.resources import peak_resident_bytes\n"
    "code = main(sys.argv[1:])\n"
    "print(json.dumps({'exit': code, 'peak': peak_resident_bytes()}), file=sys.stderr)\n"
)


def _peak_bytes(duration: float, out: Path) -> int:
    command = [sys.executable, "-c", _RSS_DRIVER, "run", "paper-case1", "--stream", "--no-plots"]
    command += ["--set", f"duration={duration:g}", "--out", str(out)]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    figures = json.loads(done.stderr.strip().splitlines()[-1])
    assert figures["exit"] == 0, done.stderr
    return figures["peak"]


@pytest.mark.slow
@pytest.mark.skipif(sys.platform != "linux", reason="the peak is read from /proc/self/status")
def test_peak_memory_does_not_grow_with_the_simulated_time(tmp_path):
    # 2000 s is 200001 rows, about 1.1 GB if the run were held in memory (5.8 kB a row
    # measured with its post-processing): a recording in memory exceeds the margin tenfold
    _peak_bytes(1.0, tmp_path / "warm-up")  # fills the compiled-code cache (compiling peaks)
    short = _peak_bytes(200.0, tmp_path / "short")
    long = _peak_bytes(2000.0, tmp_path / "long")
    rows = 200_001
    assert os.path.getsize(tmp_path / "long" / "timeseries.states.npy") == 128 + rows * 22 * 8
    assert long <= short + 50 * 2**20, (short, long)


DRIVER = (
    "import signal, sys\n"
    "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
    "from uwsnake.cli import main\n"
    "import uwsnake.cli.run, uwsnake.experiments.scenario, uwsnake.sim.planner\n"
    "print('ready', file=sys.stderr, flush=True)\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


def _recording(out: Path) -> subprocess.Popen:
    """Start a long streamed run into ``out``; return once it has written rows to disk."""
    command = [sys.executable, "-c", DRIVER, "run", "paper-case1", "--stream", "--no-plots"]
    command += ["--set", "duration=2000", "--out", str(out)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert process.stderr.readline().strip() == "ready"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        states = list(out.parent.glob(f".{out.name}.partial-*/timeseries.states.npy"))
        if states and states[0].stat().st_size > 10**6:  # > 5000 rows recorded
            return process
        time.sleep(0.05)
    process.kill()
    raise AssertionError("the run did not start recording")


@pytest.mark.slow
@pytest.mark.skipif(sys.platform != "linux", reason="sends signals")
def test_ctrl_c_or_kill_during_a_run_on_disk_leaves_no_run_directory(tmp_path):
    out = tmp_path / "run"
    process = _recording(out)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert "interrupted at t = " in stderr and "no results written" in stderr
    assert "Traceback" not in stderr
    assert sorted(os.listdir(tmp_path)) == []  # neither the run nor its hidden partial

    process = _recording(out)
    process.kill()  # SIGKILL: no clean-up at all
    process.communicate(timeout=60)
    assert not out.exists()
    left = sorted(p.name for p in tmp_path.iterdir())  # the partial, and the writer's lock file
    assert left[0] == ".run.lock" and left[1].startswith(".run.partial-") and len(left) == 2
    # the next run, a process started after the dead writer's last write, removes its partial
    again = [sys.executable, "-c", DRIVER, "run", "paper-case1", "--no-plots", "--out", str(out)]
    done = subprocess.run([*again, "--set", "duration=1"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    assert load_run(out).time[-1] == pytest.approx(1.0)
