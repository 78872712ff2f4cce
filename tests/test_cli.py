import csv
import json
import math

import pytest

from uwsnake.cli import main
from uwsnake.experiments import ScenarioError, builtin_names, load_scenario
from uwsnake.experiments.schema import parse_number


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
