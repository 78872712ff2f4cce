"""uwsnake identify from the command line: every scenario, the design start, any logger,
several logs, the plan, and bad files (issue 19)."""

import json
import math

import numpy as np
import pytest

from uwsnake.cli import main
from uwsnake.experiments import load_scenario, run_scenario
from uwsnake.experiments.builtin import builtin_names
from uwsnake.identification import COEFFICIENTS, identify, log_from_result
from uwsnake.identification.sources import read_log
from uwsnake.identification.statistics import log_interval, stds_from_singular
from uwsnake.identification.synthetic import noisy_log, perturbed, synthetic_run
from uwsnake.identification.tables import parse_columns
from uwsnake.io.rundir import write_run
from uwsnake.models.layout import StateLayout
from uwsnake.params import SnakeParams

PAPER = SnakeParams.paper()
TRUTH = perturbed(PAPER, dict(c_t=1.3, c_n=0.7, mu_n=1.3, c_t2=0.7, lambda2=1.3, lambda3=0.7))
BASE = "pd-lateral-undulation"
FAST = ["--window", "1", "--no-plot"]


@pytest.fixture(scope="module")
def noisy():
    """4.5 s of the default excitation on the perturbed robot, with sensor noise."""
    return noisy_log(synthetic_run(TRUTH, duration=4.5), seed=1, recorded=PAPER)


def _channels(result):
    layout = StateLayout(result.n_links)
    states = result.states
    return {
        "t": result.time,
        "phi": layout.joint_angles(states),
        "dphi": layout.joint_rates(states),
        "u": result.torques,
        "heading": layout.heading(states),
        "p": states[:, layout.position],
    }


def _write_csv(path, columns: dict):
    """A CSV with one header row; ``columns`` maps names to 1-D arrays."""
    names = list(columns)
    table = np.column_stack([columns[name] for name in names])
    lines = [",".join(names)] + [",".join(repr(float(v)) for v in row) for row in table]
    path.write_text("\n".join(lines) + "\n")
    return path


def _uwsnake_csv(path, result, *, pose=True):
    c = _channels(result)
    k = c["phi"].shape[1]
    columns = {"t": c["t"]}
    for key in ("phi", "dphi", "u"):
        columns |= {f"{key}_{i + 1}": c[key][:, i] for i in range(k)}
    if pose:
        columns |= {"heading": c["heading"], "p_x": c["p"][:, 0], "p_y": c["p"][:, 1]}
    return _write_csv(path, columns)


def _base(tmp_path, fitted):
    """A scenario whose robot is the truth but for the ``fitted`` coefficients, at the paper's.

    The fixed coefficients must be right: the fit is conditional on them.
    """
    keys = {f"robot.{name}": getattr(TRUTH, name) for name in COEFFICIENTS}
    keys |= {f"robot.{name}": getattr(PAPER, name) for name in fitted}
    path = tmp_path / "robot.toml"
    path.write_text(load_scenario(BASE).with_overrides(keys).to_toml())
    return path


def _one_error_line(capsys, *fragments):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    for fragment in fragments:
        assert fragment in err[0], (fragment, err[0])
    assert "usecols" not in err[0] and "Traceback" not in err[0]
    return err[0]


def _record(out):
    return json.loads((out / "identified.json").read_text())


# -- 1. never a traceback --------------------------------------------------------------------


def test_every_builtin_scenario_fits_or_is_refused_in_one_line(tmp_path, capsys):
    outcomes = {}
    for name in builtin_names():
        scenario = load_scenario(name).with_overrides({"duration": 2.2})
        directory = tmp_path / name
        write_run(run_scenario(scenario), directory, scenario=scenario, plots=False)
        args = ["identify", str(directory), "--out", str(tmp_path / f"fit-{name}"), *FAST]
        outcomes[name] = main([*args, "--max-iterations", "2"])
        if outcomes[name] == 2:
            _one_error_line(capsys, str(directory), "disturbance")
        else:
            assert outcomes[name] == 0, name
            record = _record(tmp_path / f"fit-{name}")
            assert set(record["coefficients"]) == set(COEFFICIENTS)
    assert outcomes["paper-case1"] == 2 and outcomes["paper-case2"] == 2  # noise on the joints
    assert outcomes["pd-lateral-undulation"] == 0 and outcomes["paper-case3"] == 0


def test_intervals_are_in_log_space_and_unbounded_when_too_wide():
    assert log_interval(2.0, 0.01) == pytest.approx(
        (2 * math.exp(-0.0196), 2 * math.exp(0.0196), math.sinh(0.0196)), rel=1e-3
    )
    for std in (400.0, 1e6, math.inf):  # math.exp(1.96 * 400) overflowed
        assert log_interval(0.3, std) == (0.0, math.inf, math.inf)
    # a null direction makes exactly the unknowns in it unbounded
    vt = np.array([[1.0, 0.0, 0.0], [0.0, 0.6, 0.8], [0.0, 0.8, -0.6]])
    std = stds_from_singular(np.array([4.0, 2.0, 0.0]), vt, scale=1.0)
    assert std[0] == pytest.approx(0.25) and np.all(np.isinf(std[1:]))


# -- 2. an honest start ----------------------------------------------------------------------


def test_default_start_is_the_design_robot_not_the_plant(tmp_path, capsys):
    scenario = load_scenario(BASE).with_overrides({"duration": 3.0, "plant.drag_scale": 1.3})
    directory = tmp_path / "run"
    write_run(run_scenario(scenario), directory, scenario=scenario, plots=False)
    assert main(["identify", str(directory), "--out", str(tmp_path / "fit"), *FAST]) == 0
    printed = capsys.readouterr().out
    assert "start: the robot table of" in printed
    assert "round-off level" in printed  # a noise-free log of this very model says so
    record = _record(tmp_path / "fit")["coefficients"]
    for name in ("c_t", "c_n", "lambda2"):  # the drag terms the plant scales by 1.3
        assert record[name]["initial"] == getattr(PAPER, name)
        assert record[name]["value"] == pytest.approx(1.3 * getattr(PAPER, name), rel=1e-3)
    assert record["mu_n"]["value"] == pytest.approx(PAPER.mu_n, rel=1e-3)
    out = tmp_path / "fit-log"
    args = ["identify", str(directory), "--out", str(out), *FAST, "--initial", "log"]
    assert main([*args, "--max-iterations", "1"]) == 0
    assert _record(out)["coefficients"]["c_n"]["initial"] == pytest.approx(1.3 * PAPER.c_n)


# -- 3. logs from any logger -----------------------------------------------------------------


def test_a_csv_with_uwsnake_names_needs_only_the_robot(tmp_path, noisy, capsys):
    path = _uwsnake_csv(tmp_path / "robot.csv", noisy)
    out = tmp_path / "fit"
    assert main(["identify", str(path), "--out", str(out), *FAST]) == 2
    _one_error_line(capsys, str(path), "--base")
    fitted = ("c_n", "mu_n", "lambda2")
    args = ["identify", str(path), "--out", str(out), "--base", BASE, *FAST]
    assert main([*args, "--fit", ",".join(fitted)]) == 0
    reference = identify(log_from_result(noisy, "csv"), coefficients=fitted, window=1.0)
    record = _record(out)["coefficients"]
    for item in reference.estimates:
        assert record[item.name]["value"] == pytest.approx(item.value, rel=1e-6), item.name


def test_columns_map_names_units_and_the_pose_delay(tmp_path, noisy, capsys):
    c = _channels(noisy)
    k, lag = c["phi"].shape[1], 3
    delayed = np.vstack([np.repeat(c["p"][:1], lag, 0), c["p"][:-lag]])  # mocap 30 ms late
    heading = np.concatenate([np.repeat(c["heading"][:1], lag), c["heading"][:-lag]])
    columns = {"stamp": 1e3 * c["t"] + 5e3}  # ms, from 5 s
    columns |= {f"enc{i + 1}": np.degrees(c["phi"][:, i]) for i in range(k)}
    columns |= {f"vel{i + 1}": np.degrees(c["dphi"][:, i]) for i in range(k)}
    columns |= {f"tau{i + 1}": 1e3 * c["u"][:, i] for i in range(k)}
    columns |= {"yaw": 1e3 * heading, "x": 1e3 * delayed[:, 0], "y": 1e3 * delayed[:, 1]}
    path = _write_csv(tmp_path / "logger.csv", columns)
    pairs = (
        "t=stamp[ms],phi=enc{i}[deg],dphi=vel*[deg/s],u=tau{i}[mN m],heading=yaw[mrad],"
        "p_x=x[mm],p_y=y[mm],pose_delay=30[ms]"
    )
    log = read_log(path, params=PAPER, columns=parse_columns([pairs]))
    n = log.n_samples
    assert n == noisy.time.size - lag and log.sample_time == pytest.approx(0.01, rel=1e-9)
    np.testing.assert_allclose(log.joint_angles, c["phi"][:n], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(log.torques, c["u"][:n], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(log.heading, c["heading"][:n], atol=1e-9)
    np.testing.assert_allclose(log.position, c["p"][:n], atol=1e-9)
    toml = tmp_path / "columns.toml"
    toml.write_text(
        '[columns]\nt = "stamp[ms]"\nphi = "enc{i}[deg]"\ndphi = "vel{i}[deg/s]"\n'
        'u = {column = "tau{i}", unit = "mN m"}\nheading = "yaw[mrad]"\n'
        'p_x = "x[mm]"\np_y = "y[mm]"\npose_delay = 0.03\n'
    )
    out = tmp_path / "fit"
    base = _base(tmp_path, ("c_n", "mu_n"))
    args = ["identify", str(path), "--out", str(out), "--base", str(base), "--columns", str(toml)]
    assert main([*args, *FAST, "--fit", "c_n,mu_n"]) == 0
    for name in ("c_n", "mu_n"):
        value = _record(out)["coefficients"][name]["value"]
        assert abs(value / getattr(TRUTH, name) - 1) < 0.05, name
    for bad, fragment in (("phi=enc{i}[grad]", "valid: rad, deg, mrad"), ("speed=v", "speed")):
        assert main([*args[:-2], "--columns", bad, *FAST]) == 2
        _one_error_line(capsys, fragment)


def test_a_log_without_pose_fits_the_joint_data_and_names_what_needs_the_pose(
    tmp_path, noisy, capsys
):
    path = _uwsnake_csv(tmp_path / "encoders.csv", noisy, pose=False)
    out = tmp_path / "fit"
    args = ["identify", str(path), "--out", str(out), "--base", BASE, *FAST]
    assert main(args) == 0
    printed = capsys.readouterr().out
    record = _record(out)
    assert record["normalised_rms"]["heading"] is None  # not measured
    assert 0.8 < record["normalised_rms"]["joint_angles"] < 1.25  # noise-level fit
    identifiable = [n for n, e in record["coefficients"].items() if e["identifiable"]]
    assert set(record["needs_pose"]) == set(COEFFICIENTS) - set(identifiable)
    assert record["needs_pose"] and "need the pose" in printed
    for name in identifiable:
        value = record["coefficients"][name]["value"]
        assert abs(value / getattr(TRUTH, name) - 1) < 0.05, name
    assert main([*args, "--current"]) == 2
    _one_error_line(capsys, str(path), "current")


# -- 4. several logs, one robot --------------------------------------------------------------


def test_several_logs_fit_one_robot_and_report_what_each_contributed(tmp_path, noisy, capsys):
    second = noisy_log(synthetic_run(TRUTH, duration=4.5, gains=(3.0, 0.08)), seed=2)
    scenario = load_scenario(BASE).with_overrides({"duration": 4.5})
    write_run(
        second.__class__(**{**second.__dict__, "params": PAPER}),
        tmp_path / "run",
        scenario=scenario,
    )
    path = _uwsnake_csv(tmp_path / "robot.csv", noisy)
    out = tmp_path / "fit"
    fitted = ("c_t", "c_n", "mu_n", "c_t2")
    base = ["--base", str(_base(tmp_path, fitted))]
    args = ["identify", str(tmp_path / "run"), str(path), "--out", str(out), *base, *FAST]
    assert main([*args, "--fit", ",".join(fitted)]) == 0
    printed = capsys.readouterr().out
    assert "[1] alone" in printed and "[2] alone" in printed
    record = _record(out)
    assert [log["source"] for log in record["logs"]] == [
        str(tmp_path / "run" / "timeseries.csv"),
        str(path),
    ]
    for name, entry in record["coefficients"].items():
        joint = entry["relative_half_width"]
        for log in record["logs"]:
            alone = log["half_width_alone"][name]
            assert alone is None or joint <= alone * (1 + 1e-9), name  # information adds
            assert log["narrowing"][name] is None or log["narrowing"][name] >= 1 - 1e-9
        assert abs(entry["value"] / getattr(TRUTH, name) - 1) < 0.05 or not entry["identifiable"]


# -- 5. plan the experiment ------------------------------------------------------------------


def test_plan_ranks_candidates_and_separates_the_tangential_drags(tmp_path, capsys):
    out = tmp_path / "plan"
    candidates = "0.785,6.28,0,4;0.785,3.14,0,4"
    args = ["identify", "--plan", "--out", str(out), "--fit", "c_t,c_t2", "--window", "1"]
    assert main(args) == 2
    _one_error_line(capsys, "--base")
    assert main([*args, "--base", BASE, "--candidates", candidates, "--max-runs", "4"]) == 0
    plan = json.loads((out / "plan.json").read_text())
    ranked = plan["candidates"]
    assert ranked[0]["log_det"] >= ranked[1]["log_det"]
    # independent runs add their information: k runs of one gait shrink it by sqrt(k)
    first = (plan["runs"][0]["frequency"], plan["runs"][0]["amplitude"])
    alone = next(c for c in ranked if (c["frequency"], c["amplitude"]) == first)
    for k, run in enumerate(plan["runs"], start=1):
        if (run["frequency"], run["amplitude"]) != first:
            break
        for name in ("c_t", "c_t2"):
            expected = math.sinh(math.asinh(alone["half_widths"][name]) / math.sqrt(k))
            assert run["predicted_half_widths"][name] == pytest.approx(expected, rel=1e-6)
    # the fewest runs: one run fewer leaves a coefficient above the threshold
    assert main([*args, "--base", BASE, "--candidates", candidates, "--threshold", "0.04"]) == 0
    plan = json.loads((out / "plan.json").read_text())
    widths = [run["predicted_half_widths"] for run in plan["runs"]]
    assert plan["complete"] and max(widths[-1].values()) <= 0.04
    assert len(widths) == 1 or max(widths[-2].values()) > 0.04
    assert "every coefficient identifiable after" in capsys.readouterr().out


# -- 7. corrupt, truncated, unreadable input -------------------------------------------------


def test_malformed_csv_is_one_line_naming_the_file_and_the_line(tmp_path, noisy, capsys):
    path = _uwsnake_csv(tmp_path / "robot.csv", noisy)
    lines = path.read_text().splitlines()
    cases = {
        "short.csv": lines[:50] + [lines[50].rsplit(",", 3)[0]] + lines[51:],
        "text.csv": lines[:20] + [lines[20].replace(lines[20].split(",")[2], "n/a", 1)],
        "empty.csv": [],
    }
    for name, content in cases.items():
        bad = tmp_path / name
        bad.write_text("\n".join(content))
        assert main(["identify", str(bad), "--out", str(tmp_path / "o"), "--base", BASE]) == 2
        line = _one_error_line(capsys, str(bad))
        assert {"short.csv": "line 51", "text.csv": "line 21", "empty.csv": "empty"}[name] in line
    assert main(["identify", str(tmp_path / "none.csv"), "--out", str(tmp_path / "o")]) == 2
    _one_error_line(capsys, "none.csv")
