"""The preset studies are sweeps of their keys: the same rows as ``study --vary`` of them."""

import csv
import json

import pytest

from uwsnake.cli import main
from uwsnake.experiments import load_scenario
from uwsnake.experiments.margin_studies import input_gain_study
from uwsnake.experiments.studies import sample_time_study
from uwsnake.experiments.sweep import METRICS, Design, Factor, run_sweep
from uwsnake.experiments.sweep.design import parse_factor


def _samples(directory) -> list[dict]:
    with open(directory / "samples.csv", newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.mark.slow
def test_sample_time_preset_equals_the_study_of_its_keys(tmp_path, capsys):
    scenario = load_scenario("paper-case1").with_overrides({"duration": 1.0})
    preset = tmp_path / "preset"
    rows = sample_time_study(scenario, (0.02, 0.01), engine={"out_dir": preset, "workers": 1})
    argv = ["study", "paper-case1", "--set", "duration=1", "--workers", "1", "--out"]
    vary = ["--vary", "l1.law=exact,euler", "--vary", "sample_time=0.02,0.01"]
    assert main([*argv, str(tmp_path / "vary"), *vary]) == 0
    ours, theirs = _samples(preset), _samples(tmp_path / "vary")
    assert len(ours) == len(theirs) == len(rows) == 4
    shared = ["index", "seed", "l1.law", "sample_time", "diverged", *METRICS]
    for mine, other, row in zip(ours, theirs, rows, strict=True):
        assert {k: mine[k] for k in shared} == {k: other[k] for k in shared}  # to the last digit
        assert (row["law"], row["sample_time"]) == (mine["l1.law"], float(mine["sample_time"]))
        assert repr(row["rms_tracking_error"]) == mine["rms_tracking_error"]
        assert repr(row["rms_u_minus_u_id"]) == mine["rms_u_minus_u_id"]
    # a second run into the directory reads every sample from the journal: the same rows
    again = sample_time_study(scenario, (0.02, 0.01), engine={"out_dir": preset, "workers": 1})
    assert json.dumps(again) == json.dumps(rows)
    with pytest.raises(ValueError, match="different sweep"):
        sample_time_study(scenario, (0.02,), engine={"out_dir": preset, "workers": 1})


def test_input_gain_preset_equals_the_study_of_the_efficiencies(tmp_path, capsys):
    scenario = load_scenario("paper-case3").with_overrides({"duration": 0.5})
    rows = input_gain_study(scenario, (1.0, 0.5), joint=2, engine={"workers": 1})
    weak = [[1.0, value, *[1.0] * 6] for value in (1.0, 0.5)]
    design = Design((Factor("plant.actuator_efficiency", "grid", tuple(weak)),))
    swept = run_sweep(scenario, design=design, workers=1).rows
    for row, sample in zip(rows, swept, strict=True):
        assert row["rms_tracking_error"] == sample["rms_tracking_error"]
        assert row["diverged"] == sample["diverged"] is False
    # the weakened joint has less loop gain left: the worst lower gain limit rises
    assert rows[1]["gain_lower"] > rows[0]["gain_lower"]


def test_a_zipped_design_pairs_its_lists():
    pair = (parse_factor("sample_time=0.02,0.01"), parse_factor("l1.law=exact,euler"))
    points = Design(pair, zipped=True).points(0)
    assert points == [
        {"sample_time": 0.02, "l1.law": "exact"},
        {"sample_time": 0.01, "l1.law": "euler"},
    ]
    assert Design(pair).size == 4
    assert Design.from_json(Design(pair, zipped=True).to_json()) == Design(pair, zipped=True)
    assert "zipped" not in Design(pair).to_json()  # the journals of crossed grids still match
    with pytest.raises(ValueError, match="one length"):
        Design((pair[0], parse_factor("l1.law=exact")), zipped=True)
    with pytest.raises(ValueError, match="columns= needs a design"):
        run_sweep("paper-case1", 1, columns=lambda sample, outcome: {})
