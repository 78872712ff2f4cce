"""Tests of ``uwsnake export`` and ``uwsnake.io.mcap`` / ``uwsnake.io.mat``.

A real run directory (paper-case1, 3 s) is exported; the MCAP file is read back with the
``mcap`` library's reader and the MATLAB file with ``scipy.io.loadmat``, and every value is
compared with the columns of the run's own ``timeseries.csv`` (an independent path: written
from the simulation, 10 significant digits) and exactly with ``load_run``'s Result.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import sys

import numpy as np
import pytest
import scipy.io
from mcap.reader import make_reader

from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
from uwsnake.cli import main
from uwsnake.control import JointPD
from uwsnake.io._export import PARAMETER_UNITS
from uwsnake.io.load import load_run
from uwsnake.io.mat import MATLAB_NAME_LENGTH, matlab_name, write_mat
from uwsnake.io.mcap import write_mcap

N_LINKS = 9
DURATION = 3.0
SAMPLE_TIME = 0.01
N_SAMPLES = round(DURATION / SAMPLE_TIME) + 1
CSV_RTOL = 1e-9  # timeseries.csv keeps 10 significant digits
# phi = D theta, dphi and the heading are computed from the rounded link values (|theta| <~ 1
# rad, |dtheta| <~ 3 rad/s), so they agree with their own CSV columns to that round-off
DERIVED_ATOL = 5e-9
# the field layout of the published message definitions (ROS 2 sensor_msgs/msg/JointState,
# Foxglove's PoseInFrame and FrameTransform)
JOINT_STATE_KEYS = {"header", "name", "position", "velocity", "effort"}
POSE_IN_FRAME_KEYS = {"timestamp", "frame_id", "pose"}
FRAME_TRANSFORM_KEYS = {"timestamp", "parent_frame_id", "child_frame_id"}
FRAME_TRANSFORM_KEYS |= {"translation", "rotation"}
FIXED_TOPICS = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/joint_references": "sensor_msgs/msg/JointState",
    "/pose": "foxglove.PoseInFrame",
    "/velocity": "uwsnake_msgs/VelocityInFrame",
    "/tf": "foxglove.FrameTransform",
    "/robot": "foxglove.SceneUpdate",
    "/heading": "uwsnake_msgs/Heading",
}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("export") / "case1"
    argv = ["run", "paper-case1", "--set", f"duration={DURATION}", "--no-plots", "--mat"]
    assert main([*argv, "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def csv_columns(run_dir):
    with open(run_dir / "timeseries.csv", encoding="utf-8") as handle:
        names = handle.readline().strip().split(",")
        table = np.loadtxt(handle, delimiter=",", ndmin=2)
    return {name: table[:, j] for j, name in enumerate(names)}


def columns(csv_columns, stem, count):
    return np.column_stack([csv_columns[f"{stem}_{i}"] for i in range(1, count + 1)])


def signal_stems(csv_columns):
    """The logged signals of paper-case1 (CSV stems after the reference columns)."""
    names = list(csv_columns)
    first = names.index(f"phi_ref_{N_LINKS - 1}") + 1
    return list(dict.fromkeys(re.sub(r"_\d+$", "", name) for name in names[first:]))


@pytest.fixture(scope="module")
def mcap_file(run_dir):
    assert main(["export", str(run_dir), "--format", "mcap"]) == 0
    return run_dir / "timeseries.mcap"


@pytest.fixture(scope="module")
def mcap_content(mcap_file):
    """``(summary, schemas by topic, {topic: [(log_time, sequence, message)]}, metadata)``."""
    with open(mcap_file, "rb") as handle:
        reader = make_reader(handle)
        summary = reader.get_summary()
        messages, schemas = {}, {}
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            assert channel.message_encoding == "json"
            schemas[channel.topic] = schema
            decoded = json.loads(message.data)
            messages.setdefault(channel.topic, []).append(
                (message.log_time, message.publish_time, message.sequence, decoded)
            )
        metadata = {record.name: record.metadata for record in reader.iter_metadata()}
    return summary, schemas, messages, metadata


def conforms(value, schema, where="$"):
    """Assert that ``value`` matches the subset of JSON Schema the export uses."""
    kind = schema.get("type")
    if kind == "object":
        assert isinstance(value, dict), where
        for key in schema.get("required", ()):
            assert key in value, f"{where}: required {key!r} missing"
        properties = schema.get("properties", {})
        for key, item in value.items():
            assert key in properties, f"{where}.{key} is not in the schema"
            conforms(item, properties[key], f"{where}.{key}")
    elif kind == "array":
        assert isinstance(value, list), where
        for i, item in enumerate(value):
            conforms(item, schema["items"], f"{where}[{i}]")
    elif kind == "number":
        assert isinstance(value, int | float) and not isinstance(value, bool), where
    elif kind == "integer":
        assert isinstance(value, int) and not isinstance(value, bool), where
        assert schema.get("minimum", -math.inf) <= value <= schema.get("maximum", math.inf)
    elif kind == "string":
        assert isinstance(value, str), where
    elif kind == "boolean":
        assert isinstance(value, bool), where
    else:
        raise AssertionError(f"{where}: schema type {kind!r} not handled")


def values(messages, topic, extract):
    return np.array([extract(message) for _, _, _, message in messages[topic]], dtype=float)


@pytest.mark.slow
def test_channels_schemas_and_message_counts(mcap_content, csv_columns):
    summary, schemas, messages, _ = mcap_content
    signals = signal_stems(csv_columns)
    assert len(signals) == 10 and "sigma_hat_m" in signals and "sigma_true_m" in signals
    expected = FIXED_TOPICS | {f"/signals/{name}": "uwsnake_msgs/Signal" for name in signals}
    assert {channel.topic for channel in summary.channels.values()} == set(expected)
    for channel_id, channel in summary.channels.items():
        schema = summary.schemas[channel.schema_id]
        assert schema.name == expected[channel.topic]
        assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
        assert json.loads(schema.data)["title"] == schema.name
        assert summary.statistics.channel_message_counts[channel_id] == N_SAMPLES
        assert len(messages[channel.topic]) == N_SAMPLES
    assert summary.statistics.message_count == N_SAMPLES * len(expected)
    # one schema record per schema name, shared by the channels that use it
    assert len(summary.schemas) == len(set(expected.values()))
    for topic, schema in schemas.items():
        definition = json.loads(schema.data)
        for _, _, _, message in messages[topic]:
            conforms(message, definition, topic)


def test_log_time_is_the_run_time_in_nanoseconds(mcap_content, csv_columns):
    _, _, messages, _ = mcap_content
    expected = [round(t * 1e9) for t in csv_columns["t"]]
    assert expected[1] == 10_000_000 and expected[-1] == 3_000_000_000
    for topic, received in messages.items():
        assert [log for log, _, _, _ in received] == expected, topic
        assert [publish for _, publish, _, _ in received] == expected, topic
        assert [sequence for _, _, sequence, _ in received] == list(range(N_SAMPLES))
        stamp = "header" if topic in ("/joint_states", "/joint_references") else "timestamp"
        for log, _, _, message in received:
            if stamp == "header":
                sec, nsec = (
                    message["header"]["stamp"]["sec"],
                    message["header"]["stamp"]["nanosec"],
                )
            elif topic == "/robot":
                sec, nsec = (message["entities"][0]["timestamp"][k] for k in ("sec", "nsec"))
            else:
                sec, nsec = message["timestamp"]["sec"], message["timestamp"]["nsec"]
            assert sec * 1_000_000_000 + nsec == log


def test_joint_states_are_the_run_joint_angles_rates_and_torques(
    mcap_content, csv_columns, run_dir
):
    _, _, messages, _ = mcap_content
    joints = N_LINKS - 1
    first = messages["/joint_states"][0][3]
    assert set(first) == JOINT_STATE_KEYS
    assert first["name"] == [f"joint_{i}" for i in range(1, N_LINKS)]
    for field, stem in (("position", "phi"), ("velocity", "dphi"), ("effort", "u")):
        received = values(messages, "/joint_states", lambda m, f=field: m[f])
        assert received.shape == (N_SAMPLES, joints)
        atol = 1e-12 if stem == "u" else DERIVED_ATOL
        np.testing.assert_allclose(
            received, columns(csv_columns, stem, joints), rtol=CSV_RTOL, atol=atol
        )
    # the JSON numbers are the loaded run's float64 exactly
    loaded = load_run(run_dir)
    assert np.array_equal(values(messages, "/joint_states", lambda m: m["effort"]), loaded.torques)
    references = values(messages, "/joint_references", lambda m: m["position"])
    np.testing.assert_allclose(references, columns(csv_columns, "phi_ref", joints), rtol=CSV_RTOL)
    assert all(m["velocity"] == [] for _, _, _, m in messages["/joint_references"])
    # the torques are not trivial: the comparison can fail
    assert np.abs(loaded.torques).max() > 0.5


def test_pose_velocity_and_transform(mcap_content, csv_columns):
    _, _, messages, _ = mcap_content
    assert set(messages["/pose"][0][3]) == POSE_IN_FRAME_KEYS
    assert set(messages["/tf"][0][3]) == FRAME_TRANSFORM_KEYS
    position = values(
        messages, "/pose", lambda m: [m["pose"]["position"][k] for k in ("x", "y", "z")]
    )
    cm = np.column_stack([csv_columns["p_x"], csv_columns["p_y"], np.zeros(N_SAMPLES)])
    np.testing.assert_allclose(position, cm, rtol=CSV_RTOL, atol=1e-12)
    assert np.ptp(position[:, 0]) > 0.5  # it swims
    quaternion = values(
        messages, "/pose", lambda m: [m["pose"]["orientation"][k] for k in ("x", "y", "z", "w")]
    )
    np.testing.assert_allclose(np.linalg.norm(quaternion, axis=1), 1.0, rtol=1e-15)
    assert np.all(quaternion[:, :2] == 0.0)
    yaw = 2.0 * np.arctan2(quaternion[:, 2], quaternion[:, 3])
    heading = np.mean(columns(csv_columns, "theta", N_LINKS), axis=1)
    np.testing.assert_allclose(yaw, heading, rtol=1e-8, atol=1e-10)
    transform = values(
        messages,
        "/tf",
        lambda m: [m["translation"][k] for k in "xyz"] + [m["rotation"][k] for k in "xyzw"],
    )
    np.testing.assert_array_equal(transform, np.hstack([position, quaternion]))
    assert {m["parent_frame_id"] for *_, m in messages["/tf"]} == {"world"}
    velocity = values(
        messages, "/velocity", lambda m: [m["linear"]["x"], m["linear"]["y"], m["angular"]["z"]]
    )
    rate = np.mean(columns(csv_columns, "dtheta", N_LINKS), axis=1)
    expected = np.column_stack([csv_columns["dp_x"], csv_columns["dp_y"], rate])
    np.testing.assert_allclose(velocity, expected, rtol=CSV_RTOL, atol=1e-12)


def test_heading_topic_and_robot_drawing(mcap_content, csv_columns):
    _, _, messages, _ = mcap_content
    heading = values(messages, "/heading", lambda m: m["heading"])
    np.testing.assert_allclose(heading, csv_columns["heading"], rtol=0, atol=DERIVED_ATOL)
    assert all("reference" not in m for *_, m in messages["/heading"])  # paper-case1 has none
    # /robot: a line strip through the n + 1 link end points, tail first; segment i is link i
    # (length 2l along theta_i) and the mean of the segment midpoints is the CM
    theta = columns(csv_columns, "theta", N_LINKS)
    link_length = SnakeParams().link_length
    for k in (0, N_SAMPLES // 2, N_SAMPLES - 1):
        (entity,) = messages["/robot"][k][3]["entities"]
        (line,) = entity["lines"]
        assert line["type"] == 0 and entity["frame_id"] == "world"
        points = np.array([[p["x"], p["y"]] for p in line["points"]])
        assert points.shape == (N_LINKS + 1, 2)
        segments = np.diff(points, axis=0)
        expected = link_length * np.column_stack([np.cos(theta[k]), np.sin(theta[k])])
        np.testing.assert_allclose(segments, expected, rtol=1e-8, atol=1e-10)
        midpoint = (points[:-1] + points[1:]).mean(axis=0) / 2
        cm = [csv_columns["p_x"][k], csv_columns["p_y"][k]]
        np.testing.assert_allclose(midpoint, cm, rtol=1e-8, atol=1e-10)


def test_every_logged_signal_is_a_topic(mcap_content, csv_columns, run_dir):
    summary, _, messages, _ = mcap_content
    loaded = load_run(run_dir)
    for name in signal_stems(csv_columns):
        k = sum(1 for column in csv_columns if re.fullmatch(rf"{name}_\d+", column))
        received = values(messages, f"/signals/{name}", lambda m: m["data"])
        assert received.shape == (N_SAMPLES, k)
        np.testing.assert_allclose(
            received, columns(csv_columns, name, k), rtol=CSV_RTOL, atol=1e-12, err_msg=name
        )
        assert np.array_equal(received, loaded.signals[name])
    channel = next(c for c in summary.channels.values() if c.topic == "/signals/noise")
    assert channel.metadata == {"signal": "noise", "size": str(2 * N_LINKS - 2)}


def test_file_metadata_records_the_run(mcap_content, run_dir):
    _, _, _, metadata = mcap_content
    run = metadata["run"]
    assert run["scenario"] == "paper-case1" and run["seed"] == "0"
    assert json.loads(run["n_samples"]) == N_SAMPLES
    assert json.loads(run["sample_time"]) == SAMPLE_TIME
    summary = json.loads((run_dir / "summary.json").read_text())
    parameters = {k: json.loads(v) for k, v in metadata["parameters"].items()}
    assert parameters == summary["parameters"]
    assert metadata["units"]["u"] == "N m"
    assert metadata["units"]["params.c_n"] == "N s/m"


def test_start_time_offsets_every_stamp(run_dir, tmp_path):
    start = 1_700_000_000_123_456_789
    out = write_mcap(load_run(run_dir), tmp_path / "epoch.mcap", start_time_ns=start)
    with open(out, "rb") as handle:
        reader = make_reader(handle)
        received = [
            (message.log_time, json.loads(message.data))
            for _, _, message in reader.iter_messages(topics=["/pose"])
        ]
    assert received[0][0] == start and received[-1][0] == start + 3_000_000_000
    last = received[-1][1]["timestamp"]
    assert (last["sec"], last["nsec"]) == (1_700_000_003, 123_456_789)
    with pytest.raises(ValueError, match="start_time_ns=-1 .*valid: start_time_ns >= 0"):
        write_mcap(load_run(run_dir), tmp_path / "before.mcap", start_time_ns=-1)
    assert not (tmp_path / "before.mcap").exists()


def synthetic_result():
    """A short run with a heading reference, odd signal names and non-finite values."""
    params = SnakeParams(n_links=4)
    run = simulate(FullModel(params), JointPD(4, 0.01), LateralUndulation(3), duration=0.2)
    n_time = run.time.size
    odd = np.linspace(0.0, 1.0, n_time)[:, None]
    signals = {
        "2nd-order": odd,
        "end": 2 * odd,
        "a" * 70: np.column_stack([odd, -odd]),
        "a" * 70 + "b": 3 * odd,
        "bad": np.where(odd > 0.5, np.nan, odd),
    }
    heading_ref = np.full(n_time, 3.0)  # error wraps: heading ~ 0, so ref - heading ~ 3
    heading_ref[-1] = -3.0
    return dataclasses.replace(run, signals=signals, heading_references=heading_ref)


def test_heading_reference_wrap_and_non_finite_values(tmp_path):
    result = synthetic_result()
    write_mcap(result, tmp_path / "s.mcap")
    with open(tmp_path / "s.mcap", "rb") as handle:
        reader = make_reader(handle)
        by_topic = {}
        for _, channel, message in reader.iter_messages():
            by_topic.setdefault(channel.topic, []).append(json.loads(message.data))
    heading = [m["heading"] for m in by_topic["/heading"]]
    np.testing.assert_array_equal(heading, result.heading)
    assert [m["reference"] for m in by_topic["/heading"]] == result.heading_references.tolist()
    errors = np.array([m["error"] for m in by_topic["/heading"]])
    np.testing.assert_allclose(
        errors,
        (result.heading_references - result.heading + np.pi) % (2 * np.pi) - np.pi,
        rtol=0,
        atol=1e-15,
    )
    assert np.all((-np.pi <= errors) & (errors < np.pi))
    bad = [m["data"][0] for m in by_topic["/signals/bad"]]
    assert bad.count(None) == int(np.isnan(result.signals["bad"]).sum()) > 0
    assert {f"/signals/{name}" for name in result.signals} <= set(by_topic)


def test_matlab_names():
    assert matlab_name("sigma_hat_m") == "sigma_hat_m"
    assert matlab_name("2nd-order") == "x2nd_order"
    assert matlab_name("end") == "xend"
    assert matlab_name("_private") == "x_private"
    assert matlab_name("café") == "caf_"
    long = matlab_name("a" * 70)
    assert long == "a" * MATLAB_NAME_LENGTH
    assert matlab_name("a" * 70 + "b", {long}) == "a" * (MATLAB_NAME_LENGTH - 2) + "_2"
    assert matlab_name("x", {"x", "x_2"}) == "x_3"
    valid = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,62}$")
    for name in ("", "9", "a b", "for", "ä", "a" * 100):
        assert valid.fullmatch(matlab_name(name)), name


def test_every_parameter_has_a_unit():
    fields = {field.name for field in dataclasses.fields(SnakeParams) if field.init}
    assert set(PARAMETER_UNITS) == fields


def test_mat_file_holds_the_run(run_dir, csv_columns):
    assert main(["export", str(run_dir), "--out", str(run_dir / "export.mat")]) == 0
    mat = scipy.io.loadmat(run_dir / "export.mat", simplify_cells=True)
    raw = scipy.io.loadmat(run_dir / "export.mat")
    assert raw["t"].shape == (N_SAMPLES, 1) and raw["u"].shape == (N_SAMPLES, N_LINKS - 1)
    joints = N_LINKS - 1
    np.testing.assert_allclose(mat["t"], csv_columns["t"], rtol=CSV_RTOL, atol=1e-12)
    for variable, stem, count in (
        ("theta", "theta", N_LINKS),
        ("dtheta", "dtheta", N_LINKS),
        ("phi", "phi", joints),
        ("dphi", "dphi", joints),
        ("u", "u", joints),
        ("phi_ref", "phi_ref", joints),
    ):
        np.testing.assert_allclose(
            mat[variable],
            columns(csv_columns, stem, count),
            rtol=CSV_RTOL,
            atol=DERIVED_ATOL if variable in ("phi", "dphi") else 1e-12,
        )
    for variable, names in (("p", ("p_x", "p_y")), ("dp", ("dp_x", "dp_y"))):
        expected = np.column_stack([csv_columns[name] for name in names])
        np.testing.assert_allclose(mat[variable], expected, rtol=CSV_RTOL, atol=1e-12)
    np.testing.assert_allclose(mat["heading"], csv_columns["heading"], rtol=0, atol=DERIVED_ATOL)
    loaded = load_run(run_dir)
    assert np.array_equal(mat["states"], loaded.states)
    assert "heading_ref" not in mat
    assert set(mat["signals"]) == set(signal_stems(csv_columns))
    for name, value in loaded.signals.items():
        assert np.array_equal(raw["signals"][name][0, 0], value), name
        assert mat["signal_names"][name] == name
    summary = json.loads((run_dir / "summary.json").read_text())
    params = mat["params"]
    for name, value in summary["parameters"].items():
        if name == "derived":
            assert list(params["derived"]) == value
        else:
            np.testing.assert_array_equal(params[name], value, err_msg=name)
    units = mat["units"]
    assert units["u"] == "N m" and units["dtheta"] == "rad/s" and units["t"] == "s"
    assert units["params"]["lambda2"] == "N m s" and units["params"]["current"] == "m/s"
    info = mat["info"]
    assert info["scenario"] == "paper-case1" and info["n_links"] == N_LINKS
    assert info["sample_time"] == SAMPLE_TIME and list(info["joint_names"])[-1] == "joint_8"
    assert raw["info"]["diverged"][0, 0].dtype == np.uint8  # a MATLAB logical
    # uwsnake run --mat wrote the same variables next to the CSV, from the run in memory (full
    # precision: it agrees with the CSV to its 10 digits, not exactly)
    from_run = scipy.io.loadmat(run_dir / "timeseries.mat", simplify_cells=True)
    assert set(from_run) == set(mat)
    for variable in ("t", "states", "u", "phi_ref"):
        np.testing.assert_allclose(from_run[variable], mat[variable], rtol=CSV_RTOL, atol=1e-12)
    assert not np.array_equal(from_run["states"], mat["states"])


def test_mat_file_renames_signals_and_keeps_a_heading_reference(tmp_path):
    result = synthetic_result()
    write_mat(result, tmp_path / "s.mat")
    mat = scipy.io.loadmat(tmp_path / "s.mat", simplify_cells=True)
    names = mat["signal_names"]
    assert names == {
        "x2nd_order": "2nd-order",
        "xend": "end",
        "a" * 63: "a" * 70,
        "a" * 61 + "_2": "a" * 70 + "b",
        "bad": "bad",
    }
    for field, original in names.items():
        np.testing.assert_array_equal(
            np.asarray(mat["signals"][field]).reshape(result.time.size, -1),
            result.signals[original],
        )
    np.testing.assert_array_equal(mat["heading_ref"], result.heading_references)
    assert mat["params"]["n_links"] == 4


def one_line_error(capsys):
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("error: ") and "Traceback" not in captured.err
    return lines[0]


def test_not_a_run_directory_is_exit_2_naming_the_path(tmp_path, capsys):
    assert main(["export", str(tmp_path), "--format", "mcap"]) == 2
    assert str(tmp_path / "summary.json") in one_line_error(capsys)
    assert main(["export", str(tmp_path / "missing"), "--format", "mat"]) == 2
    assert str(tmp_path / "missing") in one_line_error(capsys)


def test_unknown_or_missing_format_is_exit_2(run_dir, capsys):
    assert main(["export", str(run_dir), "--format", "csv"]) == 2
    message = one_line_error(capsys)
    assert "'csv'" in message and "mcap, mat" in message
    assert main(["export", str(run_dir), "--out", str(run_dir / "x.h5")]) == 2
    assert "--format" in one_line_error(capsys)


@pytest.mark.parametrize("fmt", ["mcap", "mat"])
def test_unwritable_output_is_exit_2_naming_the_path(run_dir, tmp_path, capsys, fmt):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    for out in (blocker / f"x.{fmt}", tmp_path / "no-such-dir" / f"x.{fmt}", tmp_path):
        assert main(["export", str(run_dir), "--format", fmt, "--out", str(out)]) == 2
        assert str(out) in one_line_error(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]


def test_a_failed_write_leaves_the_old_file(run_dir, tmp_path, monkeypatch):
    out = tmp_path / "kept.mcap"
    out.write_bytes(b"old")

    def fail(self):
        raise RuntimeError("disk full")

    monkeypatch.setattr("mcap.writer.Writer.finish", fail)
    with pytest.raises(RuntimeError, match="disk full"):
        write_mcap(load_run(run_dir), out)
    assert out.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kept.mcap"]


def test_missing_mcap_package_is_a_clear_error(run_dir, tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "mcap", None)
    monkeypatch.setitem(sys.modules, "mcap.writer", None)
    out = tmp_path / "x.mcap"
    assert main(["export", str(run_dir), "--out", str(out)]) == 2
    assert 'pip install "uwsnake[mcap]"' in one_line_error(capsys)
    assert not out.exists()
