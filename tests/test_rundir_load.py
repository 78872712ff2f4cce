"""Tests of loading a run directory back into a Result (``uwsnake.io.load``)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from uwsnake import FullModel, LateralUndulation, Result, SnakeParams, simulate
from uwsnake.control import JointPD
from uwsnake.experiments import load_scenario
from uwsnake.io.load import RunDirectoryError, load_run, load_summary
from uwsnake.io.rundir import write_run

# explicit lambda1 (not derived), a current, fewer links than the paper's robot
PARAMS = SnakeParams(n_links=6, lambda1=0.002, current=(0.05, -0.02))


@pytest.fixture(scope="module")
def result() -> Result:
    run = simulate(
        FullModel(PARAMS),
        JointPD(PARAMS.n_links, 0.01),
        LateralUndulation(PARAMS.n_links - 1),
        duration=1.5,
        metadata={"scenario": "round-trip", "transient": 0.5},
    )
    n_time = run.time.size
    rng = np.random.default_rng(1)
    signals = {
        "y_id": rng.normal(size=(n_time, PARAMS.n_links - 1)),  # name with "_", vector
        "sigma": rng.normal(size=(n_time, 1)),  # scalar, written as one column "sigma"
        "theta_hat_2": rng.normal(size=(n_time, 1)),  # scalar whose name ends in _<k>
        "w": rng.normal(size=(n_time, 3)) * 1e-7,  # small values: relative precision
    }
    heading = np.linspace(0.0, 0.3, n_time)
    return dataclasses.replace(run, signals=signals, heading_references=heading)


@pytest.fixture(scope="module")
def run_dir(result, tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    write_run(result, out, plots=False)
    return out


def test_round_trip_reproduces_the_result(result, run_dir):
    loaded = load_run(run_dir)
    assert isinstance(loaded, Result)
    # timeseries.csv keeps 10 significant digits
    np.testing.assert_allclose(loaded.time, result.time, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(loaded.states, result.states, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(loaded.torques, result.torques, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(loaded.joint_references, result.joint_references, rtol=1e-9)
    np.testing.assert_allclose(loaded.heading_references, result.heading_references, rtol=1e-9)
    assert loaded.heading_references.shape == result.heading_references.shape
    assert set(loaded.signals) == set(result.signals)
    for name, values in result.signals.items():
        assert loaded.signals[name].shape == values.shape, name
        np.testing.assert_allclose(loaded.signals[name], values, rtol=1e-9, atol=0, err_msg=name)
    assert loaded.params == result.params
    assert loaded.params.derived == result.params.derived
    assert "lambda1" not in loaded.params.derived and "lambda2" in loaded.params.derived
    assert loaded.params.current == (0.05, -0.02)
    assert loaded.sample_time == result.sample_time
    assert loaded.metadata["scenario"] is None  # write_run records names of Scenarios only
    assert loaded.metadata["transient"] == 0.5  # from the metrics, without scenario.toml
    assert loaded.metadata["seed"] == result.metadata["seed"]
    assert loaded.metadata["integrator"] == "rk4"
    # derived quantities agree too
    np.testing.assert_allclose(loaded.joint_angles, result.joint_angles, rtol=1e-8, atol=1e-10)


def test_round_trip_without_references_and_with_scenario(tmp_path):
    run = simulate(
        FullModel(SnakeParams(n_links=3)), JointPD(3, 0.01), LateralUndulation(2), duration=0.2
    )
    run = dataclasses.replace(run, joint_references=None)
    scenario = load_scenario("pd-lateral-undulation").with_overrides(["simulation.transient=0.7"])
    write_run(run, tmp_path, scenario, plots=False)
    loaded = load_run(tmp_path)
    assert loaded.joint_references is None and loaded.heading_references is None
    assert loaded.signals == {}
    assert loaded.metadata["transient"] == 0.7  # from scenario.toml
    assert loaded.metadata["scenario"] == "pd-lateral-undulation"
    assert load_summary(tmp_path)["parameters"]["n_links"] == 3


def test_missing_directory_and_files_are_named(tmp_path, run_dir):
    with pytest.raises(ValueError, match="does not exist") as info:
        load_run(tmp_path / "nowhere")
    assert "nowhere" in str(info.value)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(RunDirectoryError, match="summary.json"):
        load_run(empty)
    (empty / "summary.json").write_text((run_dir / "summary.json").read_text())
    with pytest.raises(RunDirectoryError, match="timeseries.csv"):
        load_run(empty)
    (empty / "summary.json").write_text("{not json")
    with pytest.raises(RunDirectoryError, match="not valid JSON"):
        load_run(empty)


def test_missing_column_is_named(tmp_path, run_dir):
    lines = (run_dir / "timeseries.csv").read_text().splitlines()
    header = lines[0].split(",")
    drop = header.index("theta_3")
    rows = [",".join(v for j, v in enumerate(line.split(",")) if j != drop) for line in lines]
    (tmp_path / "timeseries.csv").write_text("\n".join(rows) + "\n")
    (tmp_path / "summary.json").write_text((run_dir / "summary.json").read_text())
    with pytest.raises(RunDirectoryError, match="theta_3") as info:
        load_run(tmp_path)
    assert "timeseries.csv" in str(info.value)


def test_inconsistent_links_and_parameters_are_reported(tmp_path, run_dir):
    (tmp_path / "timeseries.csv").write_text((run_dir / "timeseries.csv").read_text())
    summary = json.loads((run_dir / "summary.json").read_text())
    summary["parameters"]["n_links"] = 8  # the table has 6 links
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(RunDirectoryError, match="theta_7"):
        load_run(tmp_path)
    summary["parameters"]["n_links"] = 6
    summary["parameters"]["mass"] = -1.0
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(RunDirectoryError, match="mass"):
        load_run(tmp_path)
