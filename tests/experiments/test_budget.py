"""The run budget: the estimate against measurements, and the refusals naming their keys."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from uwsnake.cli import main
from uwsnake.experiments import ScenarioError, builtin_names, load_scenario, run_scenario
from uwsnake.experiments.budget import (
    DEFAULT_MAX_TIME,
    MEMORY_ENV,
    TIME_ENV,
    check_budget,
    estimate_run,
    fitting_batch,
    resolve_limits,
)
from uwsnake.experiments.resources import (
    default_memory_budget,
    format_bytes,
    format_seconds,
    parse_memory,
    parse_seconds,
)
from uwsnake.sim import SimulationDiverged

GIB = 2.0**30


def scenario(**overrides):
    return load_scenario("paper-orientation").with_overrides(overrides)


# -- the estimate ------------------------------------------------------------------------------


@pytest.mark.parametrize("name", builtin_names())
def test_rows_are_the_recorded_samples_and_their_bytes_cover_the_result(name):
    chosen = load_scenario(name).with_overrides({"duration": 2.0})
    estimate = estimate_run(chosen)
    try:
        result = run_scenario(chosen)
    except SimulationDiverged as error:
        result = error.result
    assert estimate.rows == len(result.time) == 201
    arrays = [result.time, result.states, result.torques, *result.signals.values()]
    arrays += [a for a in (result.joint_references, result.heading_references) if a is not None]
    recorded = sum(np.asarray(a).nbytes for a in arrays)
    # what stays in memory is the result and what is derived from it: at least 3x
    assert estimate.rows * estimate.row_bytes >= 3.0 * recorded


def test_the_estimate_scales_exactly_as_documented():
    base = estimate_run(scenario(duration=10.0))
    longer = estimate_run(scenario(duration=20.0))
    assert base.rows == 1001 and longer.rows == 2001
    assert longer.model_bytes == base.model_bytes and longer.row_bytes == base.row_bytes
    assert longer.seconds - base.seconds == pytest.approx(1000 * base.step_seconds)
    big = estimate_run(scenario(duration=10.0, **{"robot.n_links": 90}))
    assert big.row_bytes == pytest.approx(10 * base.row_bytes)  # linear in n
    assert big.model_bytes == pytest.approx(100 * base.model_bytes)  # quadratic in n
    rk4 = scenario(duration=10.0, **{"simulation.integrator": "rk4", "simulation.substeps": 5})
    one = scenario(duration=10.0, **{"simulation.integrator": "rk4"})
    n = 9
    rk4_step = 0.3e-6 + 0.105e-6 * n  # the documented cost of one RK4 step
    assert estimate_run(rk4).step_seconds - estimate_run(one).step_seconds == pytest.approx(
        4 * rk4_step
    )
    assert estimate_run(scenario(sample_time=1e-300)).rows == pytest.approx(1.2e302)


@pytest.mark.slow
@pytest.mark.skipif(sys.platform != "linux", reason="the peak is read from /proc/self/status")
def test_peak_resident_memory_is_the_child_own_not_its_parent():
    # a child started by a 1 GiB process: ru_maxrss there reports the parent's size carried
    # across exec; the child's own high-water mark is its 256 MiB and the interpreter
    parent = np.ones(2**27)  # 1 GiB, touched
    code = (
        "import numpy as np\n"
        "from uwsnake.experiments.resources import peak_resident_bytes\n"
        "block = np.ones(2**25)\n"  # 256 MiB, touched
        "print(peak_resident_bytes())\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    peak = float(done.stdout)
    beside = f"{parent.nbytes >> 20} MiB parent"
    assert 2**28 <= peak < 2**28 + 2**28, f"{peak / 2**20:.0f} MiB beside a {beside}"


@pytest.mark.slow
@pytest.mark.skipif(sys.platform != "linux", reason="the peak is read from /proc/self/status")
def test_memory_per_sample_bounds_the_measured_growth_of_a_run(tmp_path):
    # peak RSS of `uwsnake run paper-case1` (figures on: the most memory per sample of the
    # built-ins) at two durations; the growth per sample is what the estimate must cover. A
    # 1 s run first fills the compiled-code cache: compiling peaks higher than a 60 s run
    code = (
        "import sys\n"
        "from uwsnake.cli import main\n"
        "from uwsnake.experiments.resources import peak_resident_bytes\n"
        "status = main(sys.argv[1:])\n"
        "print(peak_resident_bytes(), file=sys.stderr)\n"
        "sys.exit(status)\n"
    )
    peaks = {}
    for duration in (1.0, 60.0, 240.0):
        out = subprocess.run(
            [sys.executable, "-c", code, "run", "paper-case1", "--set", f"duration={duration}"]
            + ["--out", str(tmp_path / f"run-{duration:g}")],
            env={**os.environ, "MPLBACKEND": "Agg"},
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert out.returncode == 0, out.stderr
        peaks[duration] = float(out.stderr.strip().splitlines()[-1])
    growth = (peaks[240.0] - peaks[60.0]) / 18000.0
    estimate = estimate_run(load_scenario("paper-case1"))
    assert 0.0 < growth <= 1.25 * estimate.row_bytes, f"{growth:.0f} B per sample measured"


# -- refusals ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("override", "names"),
    [
        ("duration=1e9", ["duration=1e+09", "sample_time=0.01", "memory"]),
        ("sample_time=1e-300", ["sample_time=1e-300", "memory"]),
        ("robot.n_links=100000", ["robot.n_links=100000", "memory", "lower robot.n_links"]),
        # the O(n) kernel runs n = 1000 within the hour; the controller's O(n^2) does not at 3000
        ("robot.n_links=3000", ["robot.n_links=3000", "--max-time", TIME_ENV]),
    ],
)
def test_runs_beyond_the_budget_are_refused_naming_the_key(tmp_path, capsys, override, names):
    out = tmp_path / "never"
    start = time.perf_counter()
    command = ["run", "paper-orientation", "--set", override, "--out", str(out)]
    assert main([*command, "--max-memory", "none"] if "--max-time" in names else command) == 2
    assert time.perf_counter() - start < 5.0  # refused before anything is built
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith("error: ")
    for name in names:
        assert name in err
    assert not out.exists()


def test_budgets_from_flags_environment_and_defaults(monkeypatch):
    monkeypatch.delenv(MEMORY_ENV, raising=False)
    monkeypatch.delenv(TIME_ENV, raising=False)
    assert resolve_limits() == {"memory_bytes": None, "seconds": None}
    monkeypatch.setenv(MEMORY_ENV, "2G")
    monkeypatch.setenv(TIME_ENV, "90")
    assert resolve_limits() == {"memory_bytes": 2 * GIB, "seconds": 90.0}
    assert resolve_limits("512M", "none") == {"memory_bytes": 512 * 2.0**20, "seconds": math.inf}
    small = scenario(duration=10.0)
    with pytest.raises(ScenarioError, match=r"budget of 1 KiB \(--max-memory"):
        check_budget(small, memory_bytes=1024)
    with pytest.raises(ScenarioError, match=r"for the 8 runs held at once"):
        check_budget(small, memory_bytes=estimate_run(small).memory_bytes * 7.5, copies=8)
    check_budget(small, memory_bytes=estimate_run(small).memory_bytes * 8.5, copies=8)
    huge = scenario(**{"robot.n_links": 3000})
    with pytest.raises(ScenarioError, match="60 min"):
        check_budget(huge, memory_bytes=math.inf)  # the default time budget
    assert DEFAULT_MAX_TIME == 3600.0
    check_budget(huge, memory_bytes=math.inf, seconds=math.inf)
    assert (
        0
        < default_memory_budget()
        <= 0.5 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    )


@pytest.mark.parametrize(
    ("text", "value"),
    [("100", 100.0), ("4k", 4096.0), ("1.5G", 1.5 * GIB), ("8GiB", 8 * GIB), ("none", math.inf)],
)
def test_parse_memory(text, value):
    assert parse_memory(text) == value


@pytest.mark.parametrize("text", ["", "-1G", "0", "12Q", "nan", "1e999", "G"])
def test_bad_memory_is_refused_naming_the_option(text):
    with pytest.raises(ValueError, match="--max-memory"):
        parse_memory(text)


@pytest.mark.parametrize("text", ["", "-1", "0", "1h", "nan", "inf s"])
def test_bad_time_is_refused_naming_the_option(text):
    with pytest.raises(ValueError, match=TIME_ENV):
        parse_seconds(text, name=TIME_ENV)
    assert parse_seconds("90") == 90.0 and parse_seconds("None") == math.inf


def test_bad_budget_on_the_command_line_is_one_line(monkeypatch, capsys):
    assert main(["run", "paper-case1", "--max-memory", "lots"]) == 2
    assert capsys.readouterr().err.strip() == (
        "error: --max-memory='lots' is not a memory size; valid: a number > 0 of bytes with "
        "an optional K, M, G or T suffix (512M, 8G), or none"
    )
    monkeypatch.setenv(TIME_ENV, "-3")
    assert main(["run", "paper-case1"]) == 2
    assert f"{TIME_ENV}='-3' is not a time" in capsys.readouterr().err


def test_sweep_and_benchmark_check_every_run(tmp_path, capsys):
    sweep = ["sweep", "paper-case1", "--samples", "20", "--workers", "2", "--out"]
    assert main([*sweep, str(tmp_path / "s"), "--set", "duration=1e7"]) == 2
    err = capsys.readouterr().err
    assert "duration=1e+07" in err and "the 2 runs held at once" in err  # a batch of 1 each
    assert not (tmp_path / "s").exists()
    bench = ["benchmark", "--cases", "paper-case1", "--controllers", "pd", "--out"]
    assert main([*bench, str(tmp_path / "b"), "--duration", "1e6"]) == 2
    assert "duration=1e+06" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()


def test_a_sweep_batch_shrinks_to_what_the_memory_budget_holds(tmp_path, monkeypatch):
    small = load_scenario("paper-case1").with_overrides({"duration": 0.2})
    run = estimate_run(small).memory_bytes
    assert fitting_batch(estimate_run(small), 25, workers=2, memory_bytes=7.5 * run) == 3
    assert fitting_batch(estimate_run(small), 25, workers=2, memory_bytes=1.5 * run) == 1
    assert fitting_batch(estimate_run(small), 25, workers=2, memory_bytes=math.inf) == 25
    assert fitting_batch(estimate_run(small), 4, workers=1, memory_bytes=100 * run) == 4
    # 2 workers x 25 runs would not fit; 2 x 3 do, so the sweep runs (in batches of 3)
    monkeypatch.setenv(MEMORY_ENV, str(int(7.5 * run)))
    sweep = ["sweep", "paper-case1", "--samples", "7", "--workers", "2", "--no-plots"]
    assert main([*sweep, "--set", "duration=0.2", "--out", str(tmp_path / "s")]) == 0


def test_the_moved_probes_and_units_are_still_importable_from_budget():
    from uwsnake.experiments import budget, resources

    for name in resources.__all__:
        assert getattr(budget, name) is getattr(resources, name), name


def test_formats():
    assert format_bytes(512) == "512 B" and format_bytes(3 * 2**30) == "3 GiB"
    assert format_bytes(math.inf) == "inf B"
    assert format_seconds(4.5e-5) == "45 us" and format_seconds(90) == "90 s"
    assert format_seconds(5400) == "90 min" and format_seconds(3 * 86400) == "3 days"
