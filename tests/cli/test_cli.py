import csv
import json
import math

import pytest

from uwsnake.cli import main
from uwsnake.experiments import ScenarioError, builtin_names, load_scenario
from uwsnake.experiments.schema import parse_number


@pytest.mark.slow
def test_run_end_to_end_writes_documented_files(tmp_path, capsys):
    out = tmp_path / "run"
    status = main(
        ["run", "pd-lateral-undulation", "--out", str(out), "--seed", "5", "--set", "duration=2"]
    )
    assert status == 0
    assert str(out.resolve()) in capsys.readouterr().out
    with open(out / "timeseries.csv") as handle:
        header = next(csv.reader(handle))
        rows = sum(1 for _ in handle)
    n = 9
    expected = ["t", *[f"theta_{i}" for i in range(1, n + 1)], "p_x", "p_y"]
    assert header[: len(expected)] == expected
    for name in ("dp_x", "dp_y", "heading", "phi_1", "phi_8", "u_1", "u_8", "phi_ref_8"):
        assert name in header
    assert rows == 201
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "pd-lateral-undulation" and summary["seed"] == 5
    assert summary["uwsnake_version"]
    assert summary["parameters"]["n_links"] == 9
    assert {"mean_forward_speed", "rms_tracking_error"} <= set(summary["metrics"])
    assert (out / "scenario.toml").exists()
    assert not list(out.glob(".*.tmp"))
    rerun = load_scenario(str(out / "scenario.toml"))
    assert rerun["seed"] == 5 and rerun["duration"] == 2.0


def test_same_scenario_and_seed_give_same_numbers(tmp_path):
    for name in ("a", "b"):
        assert (
            main(
                [
                    "run",
                    "pd-lateral-undulation",
                    "--out",
                    str(tmp_path / name),
                    "--no-plots",
                    "--set",
                    "duration=1",
                ]
            )
            == 0
        )
    a = (tmp_path / "a" / "timeseries.csv").read_bytes()
    assert a == (tmp_path / "b" / "timeseries.csv").read_bytes()


def test_unknown_key_names_the_key_and_suggests(capsys):
    status = main(["run", "pd-lateral-undulation", "--set", "gait.amplitud=0.1"])
    assert status == 2
    err = capsys.readouterr().err
    assert "gait.amplitud" in err and "gait.amplitude" in err


@pytest.mark.parametrize(
    ("override", "match"),
    [
        ("gait.amplitude=-1", "gait.amplitude"),
        ("gait.kind='eel'", "eel_like"),
        ("sample_time=0", "sample_time"),
        ("simulation.substeps=1.5", "simulation.substeps"),
        ("robot.current=[0.1]", "robot.current"),
        ("controller='lq'", "controller"),
        ("duration", "key=value"),
        ("gait.frequency='pi/0'", "gait.frequency"),
    ],
)
def test_bad_values_name_the_key(override, match):
    with pytest.raises(ScenarioError, match=match):
        load_scenario("pd-lateral-undulation").with_overrides([override])


def test_unknown_scenario_and_table(tmp_path):
    with pytest.raises(ScenarioError, match="pd-lateral-undulation"):
        load_scenario("pd-lateral-undulaton")
    bad = tmp_path / "bad.toml"
    bad.write_text("[gate]\namplitude = 1.0\n")
    with pytest.raises(ScenarioError, match="gait"):
        load_scenario(str(bad))


def test_unwritable_output_is_refused_before_running(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("")
    assert main(["run", "pd-lateral-undulation", "--out", str(target / "sub")]) == 2
    assert str(target / "sub") in capsys.readouterr().err


def test_list_and_show(capsys):
    assert main(["list"]) == 0
    listing = capsys.readouterr().out
    for name in builtin_names():
        assert name in listing
    assert main(["show", "pd-lateral-undulation", "--keys"]) == 0
    shown = capsys.readouterr().out
    assert "gait.amplitude" in shown and "amplitude = 0.39269908" in shown


def test_number_expressions():
    assert parse_number("pi/8") == pytest.approx(math.pi / 8)
    assert parse_number("0.3*pi") == pytest.approx(0.3 * math.pi)
    with pytest.raises(ValueError):
        parse_number("__import__('os')")


# -- every message names its cause ------------------------------------------------------------


@pytest.mark.parametrize(
    ("scenario", "override", "names"),
    [
        # derived constraint: the keys that set mu are named, with their values
        (
            "paper-orientation",
            "robot.c_n=0.5",
            ["orientation.eta1=4 needs mu^2 >= eta1", "robot.c_n=0.5", "robot.c_t=", "mu_n="],
        ),
        ("paper-orientation", "seed=-1", ["seed=-1"]),
        ("paper-case1", "l1.c1_poles=[1.0, -2.0]", ["l1.c1_poles=[1.0, -2.0]"]),
        ("paper-case1", "l1.c2_poles=[]", ["l1.c2_poles=[]"]),
        ("paper-case1", "l1.poles=[-1.0, -2.0]", ["l1.poles has shape (2,)"]),
        ("paper-orientation", "orientation.beta=[1.0, 2.0]", ["orientation.beta=(1.0, 2.0)"]),
        (
            "paper-orientation",
            "orientation.schedule_times=[5.0, 1.0]",
            ["orientation.schedule_times=(5.0, 1.0)"],
        ),
        ("los-waypoints", "los.waypoints_y=[0.0]", ["los.waypoints_x=", "los.waypoints_y=(0.0,)"]),
        # a derived failure without a single key: the keys the scenario sets are listed
        ("paper-case1", "l1.bandwidth=1e6", ["l1: ", "l1.bandwidth=1000000.0"]),
    ],
)
def test_messages_name_the_scenario_keys(tmp_path, capsys, scenario, override, names):
    status = main(["run", scenario, "--set", override, "--out", str(tmp_path / "out")])
    assert status == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    for name in names:
        assert name in err, err
    assert not (tmp_path / "out").exists()


# -- Ctrl-C: one line, exit 130 (the signal itself: tests/cli/test_interrupts.py) ----------------


class _Interrupt(KeyboardInterrupt):
    time = 1.5  # where an executor that knows it says it stopped


def test_interrupted_run_writes_nothing_and_says_where(tmp_path, capsys, monkeypatch):
    import uwsnake.experiments as experiments

    def interrupted(setup, **_kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(experiments, "simulate_setup", interrupted)  # what `uwsnake run` calls
    out = tmp_path / "run"
    args = ["run", "pd-lateral-undulation", "--out", str(out), "--set", "duration=2"]
    assert main(args) == 130
    err = capsys.readouterr().err.strip()
    assert err.startswith("interrupted after ") and err.endswith(
        "of the 2 s run; no results written"
    )
    assert not out.exists() and list(tmp_path.iterdir()) == []

    def interrupted_at(setup, **_kwargs):
        raise _Interrupt

    monkeypatch.setattr(experiments, "simulate_setup", interrupted_at)
    assert main(args) == 130
    assert capsys.readouterr().err.strip() == (
        "interrupted at t = 1.5 s of the 2 s run; no results written"
    )


def test_any_command_interrupted_is_one_line_and_130(capsys, monkeypatch):
    import uwsnake.experiments.builtin as builtin

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(builtin, "builtin_names", interrupted)  # what `uwsnake list` calls
    assert main(["list"]) == 130
    captured = capsys.readouterr()
    assert captured.err == "interrupted: uwsnake list stopped before it finished\n"
