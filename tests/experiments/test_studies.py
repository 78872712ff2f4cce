import json

import numpy as np
import pytest

from uwsnake.cli import main
from uwsnake.experiments import load_scenario
from uwsnake.experiments.margin_studies import input_gain_study
from uwsnake.experiments.studies import sample_time_study


def test_torque_error_shrinks_with_the_sample_time():
    # a fast filter exposes the O(T) part of the error (the paper's filter masks it)
    scenario = load_scenario("paper-case3").with_overrides(
        {"duration": 4.0, "l1.c1_poles": [-60.0, -180.0], "l1.c2_poles": [-60.0, -180.0]}
    )
    rows = sample_time_study(scenario, sample_times=(0.02, 0.01, 0.005), laws=("exact", "euler"))
    for law in ("exact", "euler"):
        errors = np.array([r["rms_u_minus_u_id"] for r in rows if r["law"] == law])
        outputs = np.array([r["max_y_minus_y_id"] for r in rows if r["law"] == law])
        assert np.all(np.diff(errors) < 0) and errors[0] / errors[-1] > 3  # ~O(T)
        assert np.all(np.diff(outputs) < 0)


@pytest.mark.slow
def test_study_cli_writes_table(tmp_path, capsys):
    out = tmp_path / "study"
    status = main(
        [
            "study",
            "sample-time",
            "paper-case3",
            "--out",
            str(out),
            "--periods",
            "0.02",
            "0.01",
            "--set",
            "duration=1",
        ]
    )
    assert status == 0
    text = (out / "study.md").read_text()
    assert "rms_u_minus_u_id" in text and text.count("| exact |") == 2
    assert (out / "study.png").read_bytes().startswith(b"\x89PNG")


@pytest.mark.slow
def test_filter_bandwidth_study_trades_delay_margin_for_the_l1_condition(tmp_path, capsys):
    # faster filters: smaller delay margin and upper gain limit, smaller L1-norm condition value
    out = tmp_path / "bandwidth"
    argv = ["study", "filter-bandwidth", "paper-case3", "--out", str(out), "--values", "1", "4"]
    assert main([*argv, "--set", "duration=1"]) == 0
    rows = json.loads((out / "study.json").read_text())["rows"]
    slow, fast = rows
    assert fast["bandwidth"] == pytest.approx(4 * slow["bandwidth"], rel=1e-9)
    assert fast["delay_margin"] < slow["delay_margin"] and fast["gain_upper"] < slow["gain_upper"]
    assert fast["l1_condition"] < slow["l1_condition"]
    assert np.isfinite(slow["rms_tracking_error"]) and not slow["diverged"]
    assert "delay_margin" in (out / "study.csv").read_text().splitlines()[0]
    assert (out / "study.png").read_bytes().startswith(b"\x89PNG")


@pytest.mark.slow
def test_input_gain_study_one_joint_below_its_gain_limit_is_unstable():
    # joint 8's lower gain limit is 0.31 (paper design): at 0.25 its loop has no margin left
    scenario = load_scenario("paper-case3").with_overrides({"duration": 1.0})
    rows = input_gain_study(scenario, (1.0, 0.25), joint=8)
    assert 0.25 < rows[0]["gain_lower"] < 0.4 and rows[0]["delay_margin"] > 0.05
    assert rows[1]["delay_margin"] == 0.0 and np.isnan(rows[1]["gain_lower"])
    with pytest.raises(ValueError, match="joint=9 is out of range"):
        input_gain_study(scenario, (0.5,), joint=9)
