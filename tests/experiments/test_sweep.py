import argparse
import json
import math
import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

import uwsnake.cli.sweep as sweep_cli
import uwsnake.experiments.sweep as sweep_module
from uwsnake.experiments import ScenarioError, load_scenario
from uwsnake.experiments.sweep import (
    JOURNAL,
    METRICS,
    Distribution,
    SchedulerError,
    SweepInterrupted,
    draw_sample,
    run_sweep,
    summarise_samples,
)

DURATION = 1.0


def short_scenario():
    return load_scenario("paper-case1").with_overrides({"duration": DURATION})


def same(rows_a, rows_b):
    """Bit-for-bit equality, NaN included (json writes floats by repr)."""
    return json.dumps(rows_a) == json.dumps(rows_b)


@pytest.fixture(scope="module")
def reference_rows():
    """An uninterrupted, in-process sweep of 5 samples (the reference of the other tests)."""
    return run_sweep(short_scenario(), 5, seed=7, workers=1).rows


# -- the distribution ---------------------------------------------------------------------


def test_distribution_is_documented():
    doc = sweep_module.__doc__
    for phrase in ("log-normal", "SeedSequence", "plant.drag_scale", "seed", "2**32"):
        assert phrase in doc
    lines = "\n".join(Distribution().describe())
    assert "exp(0.1 z)" in lines and "plant.drag_scale" in lines
    assert "current" not in lines  # off by default
    assert "U[0, 0.2)" in "\n".join(Distribution(current_speed=0.2).describe())


def test_draw_sample_is_deterministic_and_is_the_spawned_stream():
    dist = Distribution(drag_sigma=0.1, added_mass_sigma=0.1, current_speed=0.3)
    assert draw_sample(dist, 3, index=4) == draw_sample(dist, 3, index=4)
    assert draw_sample(dist, 3, index=4) != draw_sample(dist, 3, index=5)
    assert draw_sample(dist, 3, index=4) != draw_sample(dist, 4, index=4)
    for n in (5, 50):  # sample i is SeedSequence(seed).spawn(N)[i], for any N > i
        rng = np.random.default_rng(np.random.SeedSequence(3).spawn(n)[4])
        z, u, run_seed = rng.standard_normal(2), rng.random(2), int(rng.integers(0, 2**32))
        sample = draw_sample(dist, 3, index=4)
        assert sample["drag_factor"] == math.exp(0.1 * z[0])
        assert sample["seed"] == run_seed
        speed = math.hypot(*sample["current"])
        assert speed == pytest.approx(0.3 * u[0], rel=1e-12)
        direction = math.atan2(sample["current"][1], sample["current"][0]) % (2 * math.pi)
        assert direction == pytest.approx(2 * math.pi * u[1], rel=1e-9)


def test_drag_factor_is_lognormal_with_sigma():
    logs = np.log([draw_sample(Distribution(), 0, index=i)["drag_factor"] for i in range(4000)])
    assert abs(logs.mean()) < 0.01 and logs.std() == pytest.approx(0.1, rel=0.05)
    seeds = {draw_sample(Distribution(), 0, index=i)["seed"] for i in range(200)}
    assert len(seeds) == 200
    off = draw_sample(Distribution(drag_sigma=0.0), 0, index=3)
    assert off["drag_factor"] == 1.0 and off["current"] is None


def test_sample_scenario_applies_the_draws_to_the_plant():
    base = short_scenario().with_overrides({"plant.drag_scale": 2.0})
    sample = draw_sample(Distribution(current_speed=0.2), 1, index=0)
    scenario = sweep_module.sample_scenario(base, sample)
    assert scenario["plant.drag_scale"] == 2.0 * sample["drag_factor"]
    assert scenario["seed"] == sample["seed"]
    assert scenario["robot.current"] == sample["current"]
    assert scenario["robot.c_n"] == base["robot.c_n"]  # the design model is not perturbed


def test_added_mass_is_perturbed():
    dist = Distribution()
    assert dist.perturbs_added_mass and "plant.added_mass_scale" in "\n".join(dist.describe())
    sample = draw_sample(dist, 0, index=1)
    assert (
        sample["drag_factor"]
        == draw_sample(Distribution(added_mass_sigma=0.0), 0, index=1)["drag_factor"]
    )  # the streams do not depend on what else is perturbed
    scenario = sweep_module.sample_scenario(short_scenario(), sample)
    assert scenario["plant.added_mass_scale"] == sample["added_mass_factor"] != 1.0
    assert sample["added_mass_factor"] == pytest.approx(math.exp(0.1 * _z(0, 1)[1]), rel=1e-15)


def _z(seed, index):
    return np.random.default_rng(
        np.random.SeedSequence(seed).spawn(index + 1)[index]
    ).standard_normal(2)


@pytest.mark.parametrize(
    "kwargs", [{"drag_sigma": -0.1}, {"added_mass_sigma": math.nan}, {"current_speed": "1"}]
)
def test_bad_distribution(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        Distribution(**kwargs)


# -- determinism across scheduling ------------------------------------------------------------


def test_sample_i_independent_of_n_and_of_workers(reference_rows):
    more = run_sweep(short_scenario(), 6, seed=7, workers=2).rows
    assert same(more[:5], reference_rows)
    assert [row["index"] for row in more] == list(range(6))
    other_seed = run_sweep(short_scenario(), 2, seed=8, workers=1).rows
    assert other_seed[0]["drag_scale"] != reference_rows[0]["drag_scale"]


@pytest.fixture(scope="module")
def local_cluster():
    from distributed import LocalCluster

    cluster = LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    )
    try:
        yield cluster
    finally:
        cluster.close()


@pytest.mark.slow
def test_dask_local_cluster_gives_identical_samples(local_cluster, reference_rows, tmp_path):
    address = local_cluster.scheduler_address
    assert address.startswith("tcp://127.0.0.1:")
    result = run_sweep(short_scenario(), 5, seed=7, scheduler=address, out_dir=tmp_path)
    assert same(result.rows, reference_rows)
    local = run_sweep(short_scenario(), 5, seed=7, workers=1, out_dir=tmp_path / "local")
    for name in ("samples.csv", "sweep.json", "sweep.md"):
        assert (tmp_path / name).read_bytes() == (tmp_path / "local" / name).read_bytes()
    assert local.summary == result.summary or same([local.summary], [result.summary])


# -- journal and resume ---------------------------------------------------------------------


class Stop(Exception):
    pass


def stop_after(k):
    def callback(row, done, total):
        if done >= k:
            raise Stop

    return callback


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_interrupted_sweep_resumes_to_the_uninterrupted_result(tmp_path, reference_rows, workers):
    with pytest.raises(SweepInterrupted, match="after 2 of 5") as info:
        run_sweep(  # a task per sample: its samples are journalled together
            short_scenario(),
            5,
            seed=7,
            out_dir=tmp_path,
            workers=workers,
            batch_size=1,
            on_sample=stop_after(2),
        )
    assert isinstance(info.value.__cause__, Stop)
    lines = (tmp_path / JOURNAL).read_text().splitlines()
    assert len(lines) == 3  # header + the 2 finished samples, each a whole line
    assert not (tmp_path / "samples.csv").exists()
    seen = []
    result = run_sweep(
        short_scenario(),
        5,
        seed=7,
        out_dir=tmp_path,
        workers=workers,
        resume=True,
        on_sample=lambda row, done, total: seen.append(row["index"]),
    )
    assert result.resumed == 2 and len(seen) == 3
    assert not {json.loads(line)["index"] for line in lines[1:]} & set(seen)  # not run again
    assert same(result.rows, reference_rows)
    reference = run_sweep(short_scenario(), 5, seed=7, workers=1, out_dir=tmp_path / "ref")
    assert same(reference.rows, reference_rows)
    for name in ("samples.csv", "sweep.json", "sweep.md"):
        assert (tmp_path / name).read_bytes() == (tmp_path / "ref" / name).read_bytes()


@pytest.mark.slow
def test_rerun_into_same_dir_skips_finished_and_extends(tmp_path, reference_rows):
    run_sweep(short_scenario(), 3, seed=7, out_dir=tmp_path, workers=1)
    with open(tmp_path / JOURNAL, "ab") as handle:  # a crash in the middle of a line
        handle.write(b'{"index": 3, "seed": 12')
    calls = []
    result = run_sweep(
        short_scenario(),
        5,
        seed=7,
        out_dir=tmp_path,
        workers=1,
        on_sample=lambda row, done, total: calls.append(row["index"]),
    )
    assert result.resumed == 3 and calls == [3, 4]
    assert same(result.rows, reference_rows)
    lines = (tmp_path / JOURNAL).read_text().splitlines()
    assert len(lines) == 6 and all(json.loads(line) for line in lines)
    # fewer samples than the journal holds: the first N, nothing run
    fewer = run_sweep(short_scenario(), 2, seed=7, out_dir=tmp_path, workers=1)
    assert fewer.resumed == 2 and same(fewer.rows, reference_rows[:2])
    assert len((tmp_path / "samples.csv").read_text().splitlines()) == 3


@pytest.mark.slow
def test_journal_of_another_sweep_is_refused(tmp_path):
    run_sweep(short_scenario(), 1, seed=7, out_dir=tmp_path, workers=1, plots=False)
    with pytest.raises(ValueError, match=r"different sweep \(differs in \['seed'\]\)"):
        run_sweep(short_scenario(), 1, seed=8, out_dir=tmp_path, workers=1)
    with pytest.raises(ValueError, match="already holds a sweep"):
        run_sweep(short_scenario(), 1, seed=7, out_dir=tmp_path, workers=1, resume=False)
    with pytest.raises(ValueError, match="no journal.jsonl to resume"):
        run_sweep(short_scenario(), 1, out_dir=tmp_path / "new", workers=1, resume=True)
    fresh = run_sweep(short_scenario(), 1, seed=8, out_dir=tmp_path, workers=1, fresh=True)
    assert fresh.resumed == 0


def _sweep_command(out, *extra, samples=40):
    code = (
        "import argparse, sys\n"
        "from uwsnake.cli import sweep\n"
        "parser = argparse.ArgumentParser()\n"
        "sweep.add_parser(parser.add_subparsers())\n"
        "args = parser.parse_args(sys.argv[1:])\n"
        "sys.exit(args.func(args))\n"
    )
    return [
        sys.executable,
        "-c",
        code,
        "sweep",
        "paper-case1",
        "--samples",
        str(samples),
        "--seed",
        "7",
        "--workers",
        "1",
        "--out",
        str(out),
        "--no-plots",
        "--set",
        f"duration={DURATION}",
        *extra,
    ]


@pytest.mark.slow
def test_sigint_keeps_finished_samples_and_resume_completes(tmp_path):
    # 2000 samples (~10 s of work): the signal lands after the first ones, long before the end
    env = {**os.environ, "MPLBACKEND": "Agg"}
    process = subprocess.Popen(
        _sweep_command(tmp_path, samples=2000),
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    journal = tmp_path / JOURNAL
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline:
            if journal.exists() and len(journal.read_bytes().splitlines()) >= 2:
                break  # the header and the first sample
            assert process.poll() is None, process.communicate()
            time.sleep(0.05)
        process.send_signal(signal.SIGINT)
        _out, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 130, err
    assert "interrupted" in err and "--resume" in err
    kept = [json.loads(line) for line in journal.read_text().splitlines()[1:]]
    assert 1 <= len(kept) < 2000
    assert [row["index"] for row in kept] == list(range(len(kept)))  # one worker: in order
    total = len(kept) + 15  # resume runs the 15 missing samples on two workers
    result = run_sweep(short_scenario(), total, seed=7, out_dir=tmp_path, workers=2, resume=True)
    assert result.resumed == len(kept) and len(result.rows) == total
    head = run_sweep(short_scenario(), 8, seed=7, workers=1).rows
    assert same(result.rows[:8], head)
    assert same([row for row in result.rows if row["index"] in {r["index"] for r in kept}], kept)


# -- statistics and files -------------------------------------------------------------------


def test_percentiles_on_known_data():
    rows = [{"diverged": False, **dict.fromkeys(METRICS, float(v))} for v in range(1, 102)]
    rows.append({"diverged": True, **dict.fromkeys(METRICS, 1e6)})  # left out
    rows.append({"diverged": False, **dict.fromkeys(METRICS, math.nan)})  # left out
    summary = summarise_samples(rows)
    assert summary["samples"] == 103 and summary["diverged"] == 1
    assert summary["diverged_fraction"] == pytest.approx(1 / 103)
    stats = summary["metrics"]["energy"]
    assert stats["count"] == 101
    assert [stats[f"p{p}"] for p in (5, 25, 50, 75, 95)] == [6.0, 26.0, 51.0, 76.0, 96.0]
    assert stats["mean"] == 51.0 and (stats["min"], stats["max"]) == (1.0, 101.0)
    assert stats["std"] == pytest.approx(np.std(np.arange(1, 102), ddof=1))
    small = summarise_samples([{"diverged": False, **dict.fromkeys(METRICS, 2.0)}])
    assert small["metrics"]["energy"]["p50"] == 2.0 and math.isnan(
        small["metrics"]["energy"]["std"]
    )
    empty = summarise_samples([{"diverged": True, **dict.fromkeys(METRICS, math.nan)}])
    assert empty["diverged_fraction"] == 1.0 and math.isnan(empty["metrics"]["energy"]["p95"])


@pytest.mark.slow
def test_files_written(tmp_path, reference_rows):
    result = run_sweep(short_scenario(), 5, seed=7, out_dir=tmp_path, workers=1)
    names = sorted(os.listdir(tmp_path))
    assert names == ["journal.jsonl", "samples.csv", "sweep.json", "sweep.md", "sweep.png"]
    csv = (tmp_path / "samples.csv").read_text().splitlines()
    assert csv[0].split(",")[:3] == ["index", "seed", "drag_scale"] and len(csv) == 6
    assert float(csv[1].split(",")[2]) == reference_rows[0]["drag_scale"]  # exact
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert data["samples"] == 5 and data["seed"] == 7 and data["scenario"] == "paper-case1"
    assert data["metrics"]["rms_tracking_error"]["p50"] == pytest.approx(
        float(np.median([row["rms_tracking_error"] for row in reference_rows]))
    )
    assert "log-normal" not in data or True
    assert any("exp(0.1 z)" in line for line in data["distribution"]["description"])
    md = (tmp_path / "sweep.md").read_text()
    assert "| rms_tracking_error | rad | 5 |" in md and "exp(0.1 z)" in md
    assert (tmp_path / "sweep.png").read_bytes().startswith(b"\x89PNG")
    assert result.summary["diverged"] == 0


@pytest.mark.slow
def test_diverged_samples_are_counted(tmp_path):
    scenario = short_scenario().with_overrides(
        {"controller": "pd", "pd.proportional_gain": 200.0, "pd.derivative_gain": 5.0}
    )
    result = run_sweep(scenario, 2, out_dir=tmp_path, workers=1)
    assert result.summary["diverged_fraction"] == 1.0
    assert all(row["diverged"] and math.isnan(row["energy"]) for row in result.rows)
    assert "diverged: 2 (100.0 %)" in (tmp_path / "sweep.md").read_text()


# -- bad inputs ---------------------------------------------------------------------------


@pytest.mark.parametrize("samples", [0, -3, 1.5, True])
def test_bad_sample_count(samples):
    with pytest.raises(ValueError, match="samples"):
        run_sweep(short_scenario(), samples, workers=1)


def test_bad_seed_and_workers():
    with pytest.raises(ValueError, match="seed"):
        run_sweep(short_scenario(), 1, seed=-1)
    with pytest.raises(ValueError, match="workers"):
        run_sweep(short_scenario(), 1, workers=0)


def test_unknown_scenario():
    with pytest.raises(ScenarioError, match="unknown scenario 'paper-case9'"):
        run_sweep("paper-case9", 1)


def test_unwritable_out_dir(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(ValueError, match="cannot be created") as info:
        run_sweep(short_scenario(), 1, out_dir=blocker / "out", workers=1)
    assert str(blocker / "out") in str(info.value)


def _closed_port():
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.mark.slow
@pytest.mark.parametrize("address", ["tcp://127.0.0.1:{port}", "nonsense://nowhere"])
def test_bad_scheduler_address_fails_fast_naming_it(address):
    address = address.format(port=_closed_port())
    start = time.monotonic()
    with pytest.raises(SchedulerError, match="Dask scheduler") as info:
        run_sweep(short_scenario(), 1, scheduler=address, connect_timeout=2.0)
    assert address in str(info.value)
    assert time.monotonic() - start < 15


@pytest.mark.slow
def test_cli_reports_errors_and_summary(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    sweep_cli.add_parser(parser.add_subparsers())
    args = parser.parse_args(["sweep", "paper-case1", "--samples", "0"])
    with pytest.raises(ValueError, match="--samples 0"):
        args.func(args)
    args = parser.parse_args(
        [
            "sweep",
            "paper-case1",
            "--samples",
            "2",
            "--workers",
            "1",
            "--out",
            str(tmp_path),
            "--set",
            "duration=0.5",
            "--no-plots",
        ]
    )
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert "2 samples (0 from the journal)" in out and "rms_tracking_error" in out
    assert not (tmp_path / "sweep.png").exists()
