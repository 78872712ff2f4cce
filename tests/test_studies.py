import numpy as np

from uwsnake.cli import main
from uwsnake.experiments import load_scenario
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
