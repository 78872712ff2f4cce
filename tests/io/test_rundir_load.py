"""Loading a run directory back into a Result (``uwsnake.io.load``), and what it checks.

Also the sweep journal's checks of its lines and the scenario names that become paths.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil

import numpy as np
import pytest

from uwsnake import FullModel, LateralUndulation, Result, SnakeParams, simulate
from uwsnake.cli import main
from uwsnake.control import JointPD
from uwsnake.experiments import ScenarioError, load_scenario
from uwsnake.io.journal import Journal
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
    assert loaded.metadata["integrator"] == result.metadata["integrator"] is not None
    # derived quantities agree too
    np.testing.assert_allclose(loaded.joint_angles, result.joint_angles, rtol=1e-8, atol=1e-10)


def test_round_trip_without_references_and_with_scenario(tmp_path):
    run = simulate(
        FullModel(SnakeParams(n_links=3)), JointPD(3, 0.01), LateralUndulation(2), duration=0.2
    )
    run = dataclasses.replace(run, joint_references=None)
    scenario = load_scenario("pd-lateral-undulation").with_overrides(["simulation.transient=0.7"])
    write_run(run, tmp_path, scenario=scenario, plots=False)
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


# -- manifest.json ------------------------------------------------------------------------


def _copy(run_dir, tmp_path, *, manifest=True):
    """A copy of the run directory (without manifest.json if ``manifest`` is False)."""
    copy = tmp_path / "copy"
    shutil.copytree(run_dir, copy)
    if not manifest:
        (copy / "manifest.json").unlink()
    return copy


def test_manifest_lists_every_file_with_size_and_digest(result, tmp_path):
    write_run(
        result, tmp_path / "run", scenario=load_scenario("pd-lateral-undulation"), plots=False
    )
    out = tmp_path / "run"
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["format"] == 1
    names = sorted(p.name for p in out.iterdir() if p.name != "manifest.json")
    assert names == ["scenario.toml", "summary.json", "timeseries.csv"]
    assert sorted(manifest["files"]) == names
    for name, entry in manifest["files"].items():
        data = (out / name).read_bytes()
        assert entry == {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}


@pytest.mark.parametrize("name", ["timeseries.csv", "summary.json"])
def test_a_changed_or_cut_file_is_named(run_dir, tmp_path, name):
    copy = _copy(run_dir, tmp_path)
    data = bytearray((copy / name).read_bytes())
    data[-3] = ord("7") if data[-3] != ord("7") else ord("8")  # same size, other content
    (copy / name).write_bytes(bytes(data))
    with pytest.raises(RunDirectoryError, match="SHA-256") as info:
        load_run(copy)
    assert name in str(info.value)
    (copy / name).write_bytes(bytes(data[:-40]))  # cut short
    with pytest.raises(RunDirectoryError, match=f"{name}' has .* bytes but manifest.json"):
        load_run(copy)
    if name == "summary.json":
        with pytest.raises(RunDirectoryError, match="summary.json"):
            load_summary(copy)


def test_a_file_of_another_run_is_detected(result, run_dir, tmp_path):
    """The mixture a non-atomic writer left: the new table beside the old summary."""
    shorter = tmp_path / "shorter"
    n = round(0.7 / result.sample_time) + 1
    cut = dataclasses.replace(
        result,
        time=result.time[:n],
        states=result.states[:n],
        torques=result.torques[:n],
        joint_references=result.joint_references[:n],
        heading_references=result.heading_references[:n],
        signals={k: v[:n] for k, v in result.signals.items()},
    )
    write_run(cut, shorter, plots=False)
    mixed = _copy(run_dir, tmp_path)
    shutil.copy(shorter / "timeseries.csv", mixed / "timeseries.csv")
    with pytest.raises(RunDirectoryError, match="timeseries.csv.*manifest.json"):
        load_run(mixed)
    (mixed / "manifest.json").unlink()  # without the manifest, the timing gives it away
    with pytest.raises(RunDirectoryError, match=f"has {n} rows \\(cut short\\?\\)"):
        load_run(mixed)


def test_listed_file_missing_and_unlisted_file_present(run_dir, tmp_path):
    copy = _copy(run_dir, tmp_path)
    (copy / "report.html").write_text("<html></html>")  # added later: not listed, ignored
    (copy / "animation.mp4").write_bytes(b"\0" * 10)
    assert load_run(copy).time.size == load_run(run_dir).time.size
    (copy / "scenario.toml").write_text("[simulation]\ntransient = 0.1\n")  # read: must be listed
    with pytest.raises(RunDirectoryError, match="scenario.toml' is not listed in manifest.json"):
        load_run(copy)
    (copy / "scenario.toml").unlink()
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["files"]["joint_angles.png"] = {"size": 3, "sha256": "0" * 64}
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(RunDirectoryError, match="joint_angles.png' is listed in manifest.json"):
        load_run(copy)
    (copy / "joint_angles.png").write_bytes(b"abc")  # right size, wrong digest
    with pytest.raises(RunDirectoryError, match="joint_angles.png' does not match"):
        load_run(copy)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("{not json", "manifest.json' is not valid JSON"),
        ('{"format": 2, "files": {}}', "not a uwsnake manifest"),
        ('{"format": 1, "files": []}', "'files' must be an object"),
        ('{"format": 1, "files": {"../x": {"size": 1, "sha256": "%s"}}}' % ("0" * 64), "'../x'"),
        ('{"format": 1, "files": {"a": {"size": -1, "sha256": "%s"}}}' % ("0" * 64), "'size'"),
        ('{"format": 1, "files": {"a": {"size": 1, "sha256": "xyz"}}}', "'sha256'"),
    ],
)
def test_a_broken_manifest_is_named(run_dir, tmp_path, text, match):
    copy = _copy(run_dir, tmp_path)
    (copy / "manifest.json").write_text(text)
    with pytest.raises(RunDirectoryError, match=match) as info:
        load_summary(copy)
    assert "manifest.json" in str(info.value)


def test_a_directory_without_manifest_still_loads(run_dir, tmp_path):
    """Directories written before manifests existed: checked for consistency only."""
    copy = _copy(run_dir, tmp_path, manifest=False)
    np.testing.assert_array_equal(load_run(copy).states, load_run(run_dir).states)


# -- the table against the summary ----------------------------------------------------------


def _rewrite_csv(copy, edit):
    lines = (copy / "timeseries.csv").read_text().splitlines()
    (copy / "timeseries.csv").write_text("\n".join(edit(lines)) + "\n")


def _rewrite_summary(copy, edit):
    summary = json.loads((copy / "summary.json").read_text())
    edit(summary)
    (copy / "summary.json").write_text(json.dumps(summary))


def test_a_table_cut_at_a_row_boundary_is_reported(run_dir, tmp_path):
    copy = _copy(run_dir, tmp_path, manifest=False)
    _rewrite_csv(copy, lambda lines: lines[:-20])
    rows = len((run_dir / "timeseries.csv").read_text().splitlines()) - 1
    with pytest.raises(RunDirectoryError, match=f"has {rows - 20} rows.*i.e. {rows} rows"):
        load_run(copy)


def test_summary_claiming_other_links_is_reported(tmp_path):
    """A 9-link table with a summary that says 5 links (extra columns), and the reverse."""
    nine = SnakeParams(n_links=9)
    run = simulate(FullModel(nine), JointPD(9, 0.01), LateralUndulation(8), duration=0.2)
    write_run(run, tmp_path / "nine", plots=False)
    copy = _copy(tmp_path / "nine", tmp_path, manifest=False)
    _rewrite_summary(copy, lambda s: s["parameters"].update(n_links=5))
    with pytest.raises(RunDirectoryError, match="has extra theta_6") as info:
        load_run(copy)
    assert "n_links=5" in str(info.value) and "summary.json" in str(info.value)
    _rewrite_summary(copy, lambda s: s["parameters"].update(n_links=11))
    with pytest.raises(RunDirectoryError, match="lacks theta_10, theta_11"):
        load_run(copy)


def test_time_that_disagrees_with_the_summary_is_reported(run_dir, tmp_path):
    copy = _copy(run_dir, tmp_path, manifest=False)
    original = (copy / "timeseries.csv").read_text()

    def shift_row(k, value):
        def edit(lines):
            cells = lines[k].split(",")
            cells[0] = value
            lines[k] = ",".join(cells)
            return lines

        return edit

    _rewrite_csv(copy, shift_row(10, "0.0905"))  # line 11, sample 9: t = 0.09 -> 0.0905
    with pytest.raises(RunDirectoryError, match=r"line 11: t advances by 0.0105 s, .*=0.01 s"):
        load_run(copy)
    (copy / "timeseries.csv").write_text(original)
    _rewrite_csv(copy, shift_row(10, "0.07"))
    with pytest.raises(RunDirectoryError, match="line 11: t = 0.07 does not increase"):
        load_run(copy)
    (copy / "timeseries.csv").write_text(original)
    _rewrite_summary(copy, lambda s: s.update(sample_time=0.02))
    with pytest.raises(RunDirectoryError, match="i.e. 76 rows"):
        load_run(copy)
    _rewrite_summary(copy, lambda s: s.update(sample_time=None, duration=2.0))
    with pytest.raises(RunDirectoryError, match=r"spans 1.5 s .*duration=2.0 s"):
        load_run(copy)


@pytest.mark.parametrize(("column", "value"), [("theta_2", "nan"), ("u_3", "inf"), ("t", "nan")])
def test_non_finite_required_values_are_reported(run_dir, tmp_path, column, value):
    copy = _copy(run_dir, tmp_path, manifest=False)

    def edit(lines):
        j = lines[0].split(",").index(column)
        cells = lines[17].split(",")
        cells[j] = value
        lines[17] = ",".join(cells)
        return lines

    _rewrite_csv(copy, edit)
    with pytest.raises(RunDirectoryError, match=f"line 18: column '{column}' is"):
        load_run(copy)


def test_non_finite_signal_values_are_kept(run_dir, tmp_path):
    """Logged signals may hold NaN (an estimate not yet defined); only the state is required."""
    copy = _copy(run_dir, tmp_path, manifest=False)

    def edit(lines):
        j = lines[0].split(",").index("sigma")
        cells = lines[5].split(",")
        cells[j] = "nan"
        lines[5] = ",".join(cells)
        return lines

    _rewrite_csv(copy, edit)
    sigma = load_run(copy).signals["sigma"][:, 0]
    assert np.isnan(sigma[4]) and np.isfinite(np.delete(sigma, 4)).all()


def test_an_empty_cell_is_reported(run_dir, tmp_path):
    copy = _copy(run_dir, tmp_path, manifest=False)
    _rewrite_csv(copy, lambda lines: [*lines[:5], lines[5].replace(",", ",,", 1), *lines[6:]])
    with pytest.raises(RunDirectoryError, match="timeseries.csv' is not a numeric CSV table"):
        load_run(copy)


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("metrics", "oops", "'metrics' must be an object of numbers, not 'oops' \\(str\\)"),
        ("metrics", {"rms_torque": "fast"}, "metric 'rms_torque' must be a number"),
        ("seed", "3", "'seed' must be an integer"),
        ("seed", True, "'seed' must be an integer"),
        ("sample_time", -0.01, "'sample_time' must be a number > 0"),
        ("duration", "long", "'duration' must be a number >= 0"),
        ("diverged", "no", "'diverged' must be true or false"),
        ("scenario", 5, "'scenario' must be a string"),
        ("parameters", "paper", "'parameters' must be an object"),
    ],
)
def test_summary_values_of_the_wrong_type_are_named(run_dir, tmp_path, key, value, match):
    copy = _copy(run_dir, tmp_path, manifest=False)
    _rewrite_summary(copy, lambda s: s.update({key: value}))
    for load in (load_summary, load_run):
        with pytest.raises(RunDirectoryError, match=match) as info:
            load(copy)
        assert "summary.json" in str(info.value)


def test_parameters_of_the_wrong_type_are_named(run_dir, tmp_path):
    copy = _copy(run_dir, tmp_path, manifest=False)
    _rewrite_summary(copy, lambda s: s["parameters"].update(current=0.05))
    with pytest.raises(RunDirectoryError, match="'parameters.current' must be a list"):
        load_run(copy)
    _rewrite_summary(copy, lambda s: s["parameters"].update(current=[0, 0], derived="lambda2"))
    with pytest.raises(RunDirectoryError, match="'parameters.derived' must be a list"):
        load_summary(copy)


@pytest.mark.parametrize("name", ["summary.json", "timeseries.csv", "scenario.toml"])
def test_files_that_are_not_utf8_are_named(result, tmp_path, name):
    out = tmp_path / "run"
    write_run(result, out, scenario=load_scenario("pd-lateral-undulation"), plots=False)
    (out / "manifest.json").unlink()
    data = (out / name).read_bytes()
    (out / name).write_bytes(data[:20] + b"\xff\xfe" + data[20:])
    with pytest.raises(RunDirectoryError, match=f"{name}' is not UTF-8 text \\(byte 0xff"):
        load_run(out)


def test_scenario_toml_of_the_wrong_shape_is_named(result, tmp_path):
    out = tmp_path / "run"
    write_run(result, out, plots=False)
    (out / "manifest.json").unlink()
    (out / "scenario.toml").write_text("simulation = 3\n")
    with pytest.raises(RunDirectoryError, match="scenario.toml': 'simulation' must be a table"):
        load_run(out)
    (out / "scenario.toml").write_text('[simulation]\ntransient = "long"\n')
    with pytest.raises(RunDirectoryError, match="'simulation.transient' must be a number"):
        load_run(out)
    (out / "scenario.toml").write_text("[simulation\n")
    with pytest.raises(RunDirectoryError, match="scenario.toml' is not valid TOML"):
        load_run(out)


# -- the sweep journal ------------------------------------------------------------------------


def _journal_file(tmp_path, lines):
    path = tmp_path / "journal.jsonl"
    header = json.dumps({"format": 1, "config": {"a": 1}})
    path.write_bytes(b"\n".join([header.encode(), *lines]) + b"\n")
    return path


@pytest.mark.parametrize(
    ("line", "match"),
    [
        (b'{"value": 1.0}', "line 3 has no integer 'index' >= 0 \\(index=None\\)"),
        (b'{"index": "2"}', "line 3 has no integer 'index'"),
        (b'{"index": true}', "line 3 has no integer 'index'"),
        (b"[1, 2]", "line 3 is not a JSON object"),
        (b'{"index": 2,', "line 3 is not JSON"),
        (b'{"index": 2, "name": "\xff"}', "line 3 is not UTF-8 text \\(byte 0xff\\)"),
    ],
)
def test_corrupt_journal_lines_are_named(tmp_path, line, match):
    path = _journal_file(tmp_path, [b'{"index": 0, "x": 1}', line, b'{"index": 1}'])
    with pytest.raises(ValueError, match=match) as info:
        Journal(path, {"a": 1})
    assert str(path) in str(info.value)


def test_journal_survives_a_crash_before_and_inside_lines(tmp_path):
    path = tmp_path / "journal.jsonl"
    path.write_bytes(b'{"format": 1, "conf')  # killed while writing the header
    with Journal(path, {"a": 1}) as journal:
        assert journal.records == {}
        journal.add({"index": 4, "v": 0.5})
    with open(path, "ab") as handle:
        handle.write(b'{"index": 5, "v"')  # killed while writing a record
    with Journal(path, {"a": 1}) as journal:
        assert journal.records == {4: {"index": 4, "v": 0.5}}
        with pytest.raises(ValueError, match="has no integer 'index'"):
            journal.add({"v": 1.0})
    assert path.read_bytes().count(b"\n") == 2  # header and one record


def test_journal_appends_records_together_or_not_at_all(tmp_path):
    path = tmp_path / "journal.jsonl"
    with Journal(path, {"a": 1}) as journal:
        journal.add({"index": 0, "v": 1.0}, {"index": 1, "v": 2.0})
        with pytest.raises(ValueError, match="has no integer 'index'"):
            journal.add({"index": 2, "v": 3.0}, {"v": 4.0})
    with open(path, "ab") as handle:  # killed inside the second line of a write of two
        handle.write(b'{"index": 3, "v": 5.0}\n{"index": 4, "v"')
    with Journal(path, {"a": 1}) as journal:
        assert sorted(journal.records) == [0, 1, 3]  # the complete lines of the torn write


def test_a_journal_header_without_config_is_not_a_journal(tmp_path):
    path = tmp_path / "journal.jsonl"
    path.write_text('{"format": 1}\n')
    with pytest.raises(ValueError, match="is not a uwsnake journal"):
        Journal(path, {"a": 1})


# -- scenario names that become paths ---------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "match"),
    [
        ("../../x", "one path component: it holds '/'"),
        ("/tmp/abs", "one path component"),
        ("a\\b", "one path component: it holds '\\\\\\\\'"),
        ("c:x", "one path component: it holds ':'"),
        ("", "must not be empty"),
        (".", "not '.' or '..'"),
        ("..", "not '.' or '..'"),
        (".hidden", "must not start with '.'"),
        ("nul\0byte", "control characters"),
        ("tab\there", "control characters"),
        (" padded", "white space"),
        ("x" * 201, "at most 200"),
    ],
)
def test_unsafe_scenario_names_are_refused(name, match):
    with pytest.raises(ScenarioError, match=match) as info:
        load_scenario("pd-lateral-undulation").with_overrides({"name": name})
    assert str(info.value).startswith(f"name={name!r} ")


@pytest.mark.parametrize("name", ["paper-case1", "my run 2", "schlange-ü", "v1.2_final"])
def test_safe_scenario_names_are_accepted(name):
    assert load_scenario("pd-lateral-undulation").with_overrides({"name": name})["name"] == name


def test_cli_refuses_an_unsafe_name_before_running(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "pd-lateral-undulation", "--set", "name='../escape'"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: name='../escape' ") and err.count("\n") == 1
    assert not list(tmp_path.iterdir()) and not (tmp_path.parent / "escape").exists()
