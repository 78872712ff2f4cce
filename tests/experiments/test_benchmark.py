import argparse
import json
import math
import os

import pytest

import uwsnake.cli.benchmark as benchmark_cli
import uwsnake.experiments.benchmark as benchmark_module
from uwsnake.experiments import (
    CONTROLLERS,
    JOINT_CONTROLLERS,
    register_controller,
    unregister_controller,
)
from uwsnake.experiments.benchmark import (
    ACTUATOR_DELAY,
    CASES,
    RATE_LIMIT,
    TORQUE_LIMIT,
    benchmark_scenario,
    run_benchmark,
    write_benchmark,
)
from uwsnake.experiments.sweep import METRICS, evaluate

DURATION = 1.5


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    rows = run_benchmark(
        ["pd", "l1"], ["paper-case3", "torque-limit"], duration=DURATION, workers=2
    )
    out = write_benchmark(rows, tmp_path_factory.mktemp("bench"), duration=DURATION)
    return rows, out


def test_cases_are_the_documented_ones():
    assert list(CASES) == [
        "paper-case1",
        "paper-case2",
        "paper-case3",
        "drag+30%",
        "drag-oscillating",
        "current",
        "rate-noise",
        "torque-limit",
        "weak-joint4",
        "rate-limit",
        "delay-10ms",
    ]
    get = lambda case, key: benchmark_scenario(case, "pd")[key]  # noqa: E731
    assert get("paper-case1", "disturbance.kind") == "paper_case1"
    assert get("drag+30%", "plant.drag_scale") == 1.3
    assert get("drag+30%", "disturbance.kind") == "paper_case3"
    assert get("drag-oscillating", "plant.normal_drag_oscillation") == 0.2
    assert get("current", "robot.current") == [0.0, 0.1]
    assert get("rate-noise", "sensor.joint_rate_noise") == 0.05
    assert get("torque-limit", "simulation.torque_limit") == TORQUE_LIMIT == 0.25
    assert get("weak-joint4", "plant.actuator_efficiency") == [1, 1, 1, 0.5, 1, 1, 1, 1]
    assert get("rate-limit", "simulation.torque_rate_limit") == RATE_LIMIT == 0.8
    assert get("delay-10ms", "simulation.actuator_delay") == ACTUATOR_DELAY == 0.01
    assert get("paper-case3", "simulation.torque_limit") is None
    scenario = benchmark_scenario(
        "paper-case2", "l1", duration=3.0, overrides=["gait.amplitude=0.2"]
    )
    assert (scenario["controller"], scenario["duration"], scenario["gait.amplitude"]) == (
        "l1",
        3.0,
        0.2,
    )
    # the user's overrides win, and per-joint cases follow the robot
    assert (
        benchmark_scenario("torque-limit", "pd", overrides={"simulation.torque_limit": 1.0})[
            "simulation.torque_limit"
        ]
        == 1.0
    )
    five = benchmark_scenario("weak-joint4", "pd", overrides=["robot.n_links=5"])
    assert five["plant.actuator_efficiency"] == [1, 1, 1, 0.5]
    for case, text in (
        ("rate-noise", "0.05 rad/s"),
        ("torque-limit", "0.25 N m"),
        ("rate-limit", "0.8 N m/s"),
        ("delay-10ms", "10 ms"),
    ):
        assert text in benchmark_module.__doc__ and case in benchmark_module.__doc__


def test_table_shape_and_values(tiny):
    rows, out = tiny
    assert [(r["case"], r["controller"]) for r in rows] == [
        ("paper-case3", "pd"),
        ("paper-case3", "l1"),
        ("torque-limit", "pd"),
        ("torque-limit", "l1"),
    ]
    for row in rows:  # the parallel rows are the in-process runs, exactly
        direct = evaluate(benchmark_scenario(row["case"], row["controller"], duration=DURATION))
        label = {"pd": "pd", "l1": "l1 (r = gait, paper)"}[row["controller"]]
        assert json.dumps(row) == json.dumps(
            {"case": row["case"], "controller": row["controller"], "label": label, **direct}
        )
        assert not row["diverged"] and all(math.isfinite(row[name]) for name in METRICS)
    # saturation: the PD never commands more than the limit, so its RMS torque is below it
    limited = rows[2]
    assert limited["rms_torque"] <= TORQUE_LIMIT
    assert rows[0]["rms_tracking_error"] != limited["rms_tracking_error"]
    md = (out / "benchmark.md").read_text()
    rms_table = (
        md.split("## RMS joint tracking error [rad]")[1].split("##")[0].strip().splitlines()
    )
    assert rms_table[0] == "| case | pd | l1 (r = gait, paper) |" and len(rms_table) == 4
    assert rms_table[2].startswith("| paper-case3 | ") and rms_table[3].startswith(
        "| torque-limit"
    )
    pd_rms, l1_rms = (f"{row['rms_tracking_error']:.4g}" for row in rows[:2])
    assert rms_table[2] == f"| paper-case3 | {pd_rms} | {l1_rms} |"
    long_table = md.split("## All metrics")[1]
    assert long_table.count("\n| paper-case3 |") == 2 and "torque_total_variation" in long_table
    csv = (out / "benchmark.csv").read_text().splitlines()
    assert csv[0] == ",".join(
        ["case", "controller", "diverged", "diverged_at", "simulated", *METRICS]
    )
    assert len(csv) == 5
    assert float(csv[1].split(",")[5]) == rows[0]["rms_tracking_error"]  # exact


def test_files_written_atomically(tiny):
    _rows, out = tiny
    assert sorted(os.listdir(out)) == ["benchmark.csv", "benchmark.md", "benchmark.png"]
    assert (out / "benchmark.png").read_bytes().startswith(b"\x89PNG")


def test_diverged_runs_are_marked(tmp_path):
    unstable = ["pd.proportional_gain=200", "pd.derivative_gain=5"]
    rows = run_benchmark(["pd"], ["paper-case3"], duration=DURATION, overrides=unstable, workers=1)
    (row,) = rows
    assert row["diverged"] and row["diverged_at"] < DURATION
    assert all(math.isnan(row[name]) for name in METRICS)
    write_benchmark(rows, tmp_path)
    md = (tmp_path / "benchmark.md").read_text()
    assert "| paper-case3 | diverged at " in md and "| paper-case3 | pd | True |" in md
    assert (tmp_path / "benchmark.png").read_bytes().startswith(b"\x89PNG")
    assert ",True," in (tmp_path / "benchmark.csv").read_text()


def test_default_controllers_are_the_joint_controllers():
    register_controller("pd-copy", CONTROLLERS["pd"].builder)  # reads the pd.* keys
    try:
        joint = list(JOINT_CONTROLLERS)
        rows = run_benchmark(cases=["paper-case3"], duration=0.5, workers=1)
    finally:
        unregister_controller("pd-copy")
    assert joint[-1] == "pd-copy"
    assert [row["controller"] for row in rows] == joint
    assert "orientation_l1" not in joint  # direction controllers wrap one
    assert [row.pop("label") for row in rows] == joint[:1] + [
        "l1 (r = gait, paper)",
        *joint[2:],
    ]
    by_name = {row.pop("controller"): json.dumps(row) for row in rows}
    assert by_name["pd-copy"] == by_name["pd"]  # same PD, same numbers


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"controllers": ["nope"]}, "unknown controller 'nope'"),
        ({"cases": ["case9"]}, "unknown benchmark case 'case9'"),
        ({"cases": []}, "cases is empty"),
        ({"controllers": ["pd", "pd"]}, "duplicates"),
        ({"duration": 0}, "duration"),
    ],
)
def test_bad_inputs(kwargs, match):
    with pytest.raises(ValueError, match=match):
        run_benchmark(**{"cases": ["paper-case3"], "workers": 1, **kwargs})


def test_cli(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    benchmark_cli.add_parser(parser.add_subparsers())
    args = parser.parse_args(
        [
            "benchmark",
            "--controllers",
            "pd",
            "--cases",
            "current",
            "--duration",
            "0.5",
            "--out",
            str(tmp_path),
            "--workers",
            "1",
            "--no-plots",
        ]
    )
    assert args.func(args) == 0
    assert "pd on current" in capsys.readouterr().out
    assert sorted(os.listdir(tmp_path)) == ["benchmark.csv", "benchmark.md"]
    blocked = tmp_path / "benchmark.csv" / "sub"
    args = parser.parse_args(["benchmark", "--out", str(blocked), "--duration", "0.5"])
    with pytest.raises(ValueError, match="cannot be created"):
        args.func(args)


def test_l1_columns_are_labelled_by_their_reference(tmp_path):
    label = benchmark_module.controller_label
    assert label(benchmark_scenario("paper-case3", "l1")) == "l1 (r = gait, paper)"
    inverse = benchmark_scenario("paper-case3", "l1", overrides=["l1.reference='inverse'"])
    assert label(inverse) == "l1 (r = inverse)"
    assert label(benchmark_scenario("paper-case3", "mrac")) == "mrac"
    # rows of the two configurations (two runs) merged: one column each
    metrics = {"diverged": False, "diverged_at": math.nan, "simulated": 1.0}
    rows = [
        {"case": "paper-case3", "controller": "l1", "label": name, **metrics, **values}
        for name, values in (
            ("l1 (r = gait, paper)", dict.fromkeys(METRICS, 0.125)),
            ("l1 (r = inverse)", dict.fromkeys(METRICS, 0.0093)),
        )
    ]
    write_benchmark(rows, tmp_path, plots=False)
    md = (tmp_path / "benchmark.md").read_text()
    assert "| case | l1 (r = gait, paper) | l1 (r = inverse) |" in md
    assert "| paper-case3 | 0.125 | 0.0093 |" in md
    assert "| paper-case3 | l1 (r = inverse) | False |" in md
