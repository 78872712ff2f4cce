"""ROS 2 logs (MCAP files, rosbag2 directories) as identification input (uwsnake identify)."""

import json
import math

import numpy as np
import pytest

pytest.importorskip("rosbags")
mcap_ros2_writer = pytest.importorskip("mcap_ros2.writer")

from rosbags.rosbag2 import StoragePlugin, Writer  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402
from rosbags.typesys.store import Nodetype  # noqa: E402

from uwsnake.cli import main  # noqa: E402
from uwsnake.experiments import load_scenario  # noqa: E402
from uwsnake.identification import (  # noqa: E402
    COEFFICIENTS,
    LogError,
    identify,
    load_ros_log,
    log_from_result,
)
from uwsnake.identification.synthetic import noisy_log, perturbed, synthetic_run  # noqa: E402
from uwsnake.io.mcap import write_mcap  # noqa: E402
from uwsnake.io.rundir import write_run  # noqa: E402
from uwsnake.params import SnakeParams  # noqa: E402

PAPER = SnakeParams.paper()
TRUTH = perturbed(PAPER, dict(c_t=1.3, c_n=0.7, mu_n=1.3, c_t2=0.7, lambda2=1.3, lambda3=0.7))
STORE = get_typestore(Stores.LATEST)
NAMES = [f"joint_{i}" for i in range(1, PAPER.n_links)]
BASE = "pd-lateral-undulation"


# -- writing logs as a ROS 2 robot would ---------------------------------------------------


def _stamp(ns: int) -> dict:
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return {"sec": sec, "nanosec": nanosec}


def _joint_message(ns, angles, rates, torques, order=None) -> dict:
    order = np.arange(len(angles)) if order is None else np.asarray(order)
    return {
        "header": {"stamp": _stamp(ns), "frame_id": ""},
        "name": [NAMES[i] for i in order],
        "position": [float(v) for v in np.asarray(angles)[order]],
        "velocity": [float(v) for v in np.asarray(rates)[order]],
        "effort": [float(v) for v in np.asarray(torques)[order]],
    }


def _pose(x, y, heading) -> dict:
    half = 0.5 * heading
    return {
        "position": {"x": float(x), "y": float(y), "z": 0.0},
        "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(half), "w": math.cos(half)},
    }


def _pose_message(ns, x, y, heading, msgtype="geometry_msgs/msg/PoseStamped") -> dict:
    header = {"stamp": _stamp(ns), "frame_id": "world"}
    if msgtype == "geometry_msgs/msg/PoseStamped":
        return {"header": header, "pose": _pose(x, y, heading)}
    zero = {"x": 0.0, "y": 0.0, "z": 0.0}
    return {  # nav_msgs/msg/Odometry
        "header": header,
        "child_frame_id": "cm",
        "pose": {"pose": _pose(x, y, heading), "covariance": [0.0] * 36},
        "twist": {"twist": {"linear": zero, "angular": zero}, "covariance": [0.0] * 36},
    }


def _streams(run, *, joint_every=1, pose_every=1, pose_from=0, shuffle=False, pose_type=None):
    """``{topic: (type, [(log time ns, message dict)])}`` of a run, each topic at its own rate."""
    pose_type = pose_type or "geometry_msgs/msg/PoseStamped"
    ns = np.round(run.time * 1e9).astype(np.int64)
    order = np.random.default_rng(0).permutation(len(NAMES)) if shuffle else None
    joints = [
        (
            ns[k],
            _joint_message(ns[k], run.joint_angles[k], run.joint_rates[k], run.torques[k], order),
        )
        for k in range(0, len(run.time), joint_every)
    ]
    position, heading = run.cm_position, run.heading
    poses = [
        (ns[k], _pose_message(ns[k], *position[k], heading[k], pose_type))
        for k in range(pose_from, len(run.time), pose_every)
    ]
    return {"/joint_states": ("sensor_msgs/msg/JointState", joints), "/pose": (pose_type, poses)}


def _write_mcap(path, streams):
    """A ROS 2 MCAP (profile ros2, CDR) written by mcap-ros2-support, messages by log time."""
    with path.open("wb") as handle:
        writer = mcap_ros2_writer.Writer(handle)
        schemas = {
            msgtype: writer.register_msgdef(
                msgtype, STORE.generate_msgdef(msgtype, ros_version=2)[0]
            )
            for msgtype, _ in streams.values()
        }
        merged = sorted(
            (ns, topic, message) for topic, (_, rows) in streams.items() for ns, message in rows
        )
        for ns, topic, message in merged:
            writer.write_message(topic, schemas[streams[topic][0]], message, log_time=int(ns))
        writer.finish()
    return path


def _ros(msgtype: str, values):
    """A ``rosbags`` message object of ``msgtype`` from its dict."""
    kwargs = {}
    for name, (node, arg) in STORE.fielddefs[msgtype][1]:
        value = values[name]
        if node == Nodetype.NAME:
            value = _ros(arg, value)
        elif node in (Nodetype.ARRAY, Nodetype.SEQUENCE) and arg[0][1][0] == "float64":
            value = np.asarray(value, dtype=np.float64)
        kwargs[name] = value
    return STORE.types[msgtype](**kwargs)


def _write_rosbag2(path, streams, storage, *, log_offset_ns=0):
    """A rosbag2 directory written by rosbags; log times ``log_offset_ns`` after the stamps."""
    with Writer(path, version=9, storage_plugin=storage) as writer:
        for topic, (msgtype, rows) in streams.items():
            connection = writer.add_connection(topic, msgtype, typestore=STORE)
            for ns, message in rows:
                data = STORE.serialize_cdr(_ros(msgtype, message), msgtype)
                writer.write(connection, int(ns) + log_offset_ns, data)
    return path


# -- reading back: the channels, to the interpolation error --------------------------------


@pytest.fixture(scope="module")
def fine_run():
    """3 s of the excitation sampled at 2 ms: the truth between the logged samples."""
    return synthetic_run(TRUTH, duration=3.0, sample_time=0.002)


def _check_channels(log, run, joint_every, pose_every, pose_from):
    """Joint channels exact; pose within the linear-interpolation bound h^2/8 max|f''|."""
    first = -(-pose_from // joint_every) * joint_every  # first joint state inside the pose span
    last = pose_from + (len(run.time) - 1 - pose_from) // pose_every * pose_every
    rows = np.arange(first, last + 1, joint_every)
    T = joint_every * run.sample_time
    assert log.sample_time == pytest.approx(T, rel=1e-12)
    np.testing.assert_allclose(log.time, np.arange(rows.size) * T, atol=1e-12)
    np.testing.assert_array_equal(log.joint_angles, run.joint_angles[rows])
    np.testing.assert_array_equal(log.joint_rates, run.joint_rates[rows])
    np.testing.assert_array_equal(log.torques, run.torques[rows])
    h, dt = pose_every * run.sample_time, run.sample_time
    for measured, true in ((log.heading, run.heading), (log.position, run.cm_position)):
        second = np.abs(np.diff(true, 2, axis=0)).max(axis=0) / dt**2
        bound = 1.05 * second * h**2 / 8 + 1e-12
        error = np.abs(measured - true[rows]).reshape(rows.size, -1).max(axis=0)
        assert np.all(error <= bound), (error, bound)
        assert np.all(bound < 2e-3)  # the bound is a real constraint: below the sensor noise


def test_mcap_reads_back_with_the_pose_interpolated(tmp_path, fine_run):
    # joint states at 100 Hz, named in a shuffled order; poses every 22 ms from 6 ms on
    streams = _streams(fine_run, joint_every=5, pose_every=11, pose_from=3, shuffle=True)
    path = _write_mcap(tmp_path / "log.mcap", streams)
    log = load_ros_log(path, params=PAPER, min_duration=1.0)
    _check_channels(log, fine_run, 5, 11, 3)
    assert log.params == PAPER and "/joint_states" in log.source and "/pose" in log.source


@pytest.mark.parametrize("storage", [StoragePlugin.SQLITE3, StoragePlugin.MCAP])
def test_rosbag2_directory_with_odometry_and_other_topic_names(tmp_path, fine_run, storage):
    streams = _streams(
        fine_run, joint_every=5, pose_every=7, pose_from=2, pose_type="nav_msgs/msg/Odometry"
    )
    # other names than the defaults: each is the only topic of its type, so it is found
    renamed = {"/robot/joints": streams["/joint_states"], "/odom": streams["/pose"]}
    # the log times lag the header stamps by 3 ms: the header stamps are used
    path = _write_rosbag2(tmp_path / "bag", renamed, storage, log_offset_ns=3_000_000)
    log = load_ros_log(path, params=PAPER, min_duration=1.0)
    _check_channels(log, fine_run, 5, 7, 2)
    assert "/robot/joints" in log.source and "/odom" in log.source


def test_unstamped_messages_fall_back_to_the_log_time(tmp_path, fine_run):
    streams = _streams(fine_run, joint_every=5, pose_every=5)
    for _, rows in streams.values():
        for _, message in rows:
            message["header"]["stamp"] = {"sec": 0, "nanosec": 0}
    path = _write_rosbag2(tmp_path / "bag", streams, StoragePlugin.SQLITE3)
    _check_channels(load_ros_log(path, params=PAPER, min_duration=1.0), fine_run, 5, 5, 0)


def test_uwsnake_mcap_export_reads_as_its_run_directory(tmp_path):
    run = noisy_log(synthetic_run(TRUTH, duration=3.0), seed=2, recorded=PAPER)
    path = write_mcap(run, tmp_path / "run.mcap", start_time_ns=1_700_000_000_000_000_000)
    log = load_ros_log(path, min_duration=1.0)  # the robot is read from the file
    reference = log_from_result(run, "run", min_duration=1.0)
    assert log.params == PAPER
    assert log.sample_time == pytest.approx(reference.sample_time, rel=1e-12)
    np.testing.assert_allclose(log.time, reference.time, atol=1e-12)
    np.testing.assert_allclose(log.measurements(), reference.measurements(), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(log.torques, reference.torques)


def test_stamp_jitter_is_put_on_the_grid(tmp_path, fine_run):
    streams = _streams(fine_run, joint_every=5, pose_every=5)
    jitter = np.random.default_rng(1).uniform(-0.04, 0.04, len(streams["/joint_states"][1]))
    for (ns, message), offset in zip(streams["/joint_states"][1], jitter, strict=True):
        message["header"]["stamp"] = _stamp(ns + round(offset * 1e7))  # +-4 % of 10 ms
    log = load_ros_log(_write_mcap(tmp_path / "j.mcap", streams), params=PAPER, min_duration=1)
    assert log.sample_time == pytest.approx(0.01, rel=1e-3)
    np.testing.assert_array_equal(log.joint_angles, fine_run.joint_angles[::5])
    # the pose is interpolated to the stamps, up to 0.4 ms off the true sample instants:
    # off by at most speed * 0.4 ms plus the interpolation error h^2/8 max|p''|
    p, dt = fine_run.cm_position, fine_run.sample_time
    speed = np.abs(np.diff(p, axis=0)).max() / dt
    curvature = np.abs(np.diff(p, 2, axis=0)).max() / dt**2 * 0.01**2 / 8
    assert np.abs(log.position - p[::5]).max() <= 1.05 * (speed * 0.4e-3 + curvature)
    with pytest.raises(LogError, match="off the uniform grid|a step of"):
        load_ros_log(tmp_path / "j.mcap", params=PAPER, min_duration=1, max_jitter=0.01)


# -- bad data ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def short_run():
    return synthetic_run(PAPER, duration=3.0)


def _bad(tmp_path, streams, match, **kwargs):
    path = _write_mcap(tmp_path / "bad.mcap", streams)
    with pytest.raises(LogError, match=match) as error:
        load_ros_log(path, **({"params": PAPER, "min_duration": 1.0} | kwargs))
    assert str(path) in str(error.value)
    return str(error.value)


def test_missing_topics_are_named(tmp_path, short_run):
    streams = _streams(short_run)
    message = _bad(tmp_path, streams, "no topic '/nope'", pose_topic="/nope")
    assert "/joint_states (sensor_msgs/msg/JointState)" in message  # the topics are listed
    _bad(tmp_path, {"/joint_states": streams["/joint_states"]}, "no pose topic '/pose'")
    two = {
        "/joint_states": streams["/joint_states"],
        "/a": streams["/pose"],
        "/b": streams["/pose"],
    }
    _bad(tmp_path, two, "not exactly one topic .*found /a, /b")


def test_wrong_message_type(tmp_path, short_run):
    streams = _streams(short_run)
    points = [
        (ns, {"header": m["header"], "point": m["pose"]["position"]})
        for ns, m in streams["/pose"][1]
    ]
    streams["/pose"] = ("geometry_msgs/msg/PointStamped", points)
    _bad(tmp_path, streams, "topic /pose has type geometry_msgs/msg/PointStamped; valid pose")


def test_nan_position(tmp_path, short_run):
    streams = _streams(short_run)
    streams["/pose"][1][40][1]["pose"]["position"]["x"] = float("nan")
    _bad(
        tmp_path, streams, r"topic /pose: 1 row\(s\) with NaN or infinite position \(at t = 0.4 s"
    )


def test_joint_count_mismatch(tmp_path, short_run):
    streams = _streams(short_run)  # named joint_1 .. joint_8
    ten = SnakeParams(10, PAPER.link_length, mass=PAPER.mass)
    _bad(tmp_path, streams, r"missing \['joint_9'\]", params=ten)
    for _, message in streams["/joint_states"][1]:
        message["name"] = []
    _bad(tmp_path, streams, "message 0 has 8 position values .* valid: 9", params=ten)


def test_empty_recordings(tmp_path):
    with (tmp_path / "empty.mcap").open("wb") as handle:
        mcap_ros2_writer.Writer(handle).finish()
    with pytest.raises(LogError, match="no joint-state or pose messages .*topics: none"):
        load_ros_log(tmp_path / "empty.mcap", params=PAPER)
    (tmp_path / "zero.mcap").write_bytes(b"")
    with pytest.raises(LogError, match="zero.mcap: not a readable MCAP file"):
        load_ros_log(tmp_path / "zero.mcap", params=PAPER)


def test_bad_timing(tmp_path, short_run):
    streams = _streams(short_run)
    joints = streams["/joint_states"][1]
    joints[10][1]["header"], joints[11][1]["header"] = (
        joints[11][1]["header"],
        joints[10][1]["header"],
    )
    _bad(tmp_path, streams, "header stamps go backwards: message 11 is stamped before message 10")
    streams = _streams(short_run)
    del streams["/joint_states"][1][100]
    _bad(tmp_path, streams, "a step of 0.02 s between joint states 99 and 100")
    streams = _streams(short_run)
    streams["/pose"] = (streams["/pose"][0], streams["/pose"][1][:120])
    _bad(tmp_path, streams, r"overlap for 1.19 s", min_duration=2.0)
    streams = _streams(short_run)
    del streams["/pose"][1][100:140]
    _bad(tmp_path, streams, "no pose for 0.41 s")


def test_no_robot_and_no_package(tmp_path, short_run, monkeypatch, capsys):
    path = _write_mcap(tmp_path / "log.mcap", _streams(short_run))
    with pytest.raises(LogError, match="does not record the robot"):
        load_ros_log(path)
    monkeypatch.setitem(__import__("sys").modules, "mcap.reader", None)
    with pytest.raises(ImportError, match=r"pip install 'uwsnake\[ros\]'"):
        load_ros_log(path, params=PAPER)
    args = ["identify", str(path), "--out", str(tmp_path / "o"), "--base", "pd-lateral-undulation"]
    assert main(args) == 2
    assert "pip install 'uwsnake[ros]'" in capsys.readouterr().err


def test_cli_bad_ros_log_exits_2_naming_file_and_topic(tmp_path, short_run, capsys):
    streams = _streams(short_run)
    streams["/pose"][1][40][1]["pose"]["position"]["y"] = float("inf")
    path = _write_mcap(tmp_path / "log.mcap", streams)
    assert main(["identify", str(path), "--out", str(tmp_path / "o"), "--base", "pd-pd"]) == 2
    assert "pd-pd" in capsys.readouterr().err  # the scenario is checked first
    args = ["identify", str(path), "--out", str(tmp_path / "o"), "--base", "pd-lateral-undulation"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "topic /pose" in err[0], err
    assert main(["identify", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "--base" in capsys.readouterr().err
    run_dir = ["identify", str(tmp_path / "run"), "--out", str(tmp_path / "o")]
    assert main([*run_dir, "--pose-topic", "/odom"]) == 2
    assert "pose_topic='/odom' is for a ROS 2 log" in capsys.readouterr().err


# -- end to end: the CLI on a ROS 2 MCAP fits what the run directory fits -----------------


@pytest.mark.slow
def test_cli_on_a_ros_mcap_fits_what_the_csv_path_fits(tmp_path, capsys):
    run = synthetic_run(TRUTH, duration=4.0)  # two windows of 2 s
    # the robot recorded with the truth's fixed coefficients, the fitted ones at the paper's
    recorded = TRUTH.replace(c_n=PAPER.c_n, mu_n=PAPER.mu_n, lambda2=PAPER.lambda2)
    noisy = noisy_log(run, seed=4, recorded=recorded)
    fitted = ("c_n", "mu_n", "lambda2")
    csv_fit = identify(log_from_result(noisy, "csv"), coefficients=fitted, window=2.0)

    path = _write_mcap(tmp_path / "robot.mcap", _streams(noisy, shuffle=True))
    keys = {f"robot.{name}": getattr(recorded, name) for name in COEFFICIENTS}
    base = tmp_path / "robot.toml"
    base.write_text(load_scenario("pd-lateral-undulation").with_overrides(keys).to_toml())
    out = tmp_path / "fit"
    args = ["identify", str(path), "--out", str(out), "--base", str(base), "--no-plot"]
    status = main([*args, "--window", "2", "--fit", ",".join(fitted)])
    assert status == 0, capsys.readouterr().err
    record = json.loads((out / "identified.json").read_text())
    for item in csv_fit.estimates:
        value = record["coefficients"][item.name]["value"]
        assert value == pytest.approx(item.value, rel=1e-6), item.name
        assert abs(value / getattr(TRUTH, item.name) - 1) < 0.05, item.name
    assert load_scenario(out / "scenario.toml")["robot.c_t"] == recorded.c_t


# -- corrupt and truncated recordings: one line naming the file (issue 19 point 7) ----------


def test_corrupt_and_truncated_recordings_are_one_line(tmp_path, short_run, capsys):
    path = _write_mcap(tmp_path / "log.mcap", _streams(short_run))
    data = path.read_bytes()
    damaged = bytearray(data)
    damaged[len(data) // 2 : len(data) // 2 + 64] = bytes(64)  # inside a zstd chunk
    cases = {
        "corrupt.mcap": (bytes(damaged), "corrupt compressed chunk before byte"),
        "truncated.mcap": (data[: 2 * len(data) // 3], "not a readable MCAP file (near byte"),
    }
    bag = _write_rosbag2(tmp_path / "bag", _streams(short_run), StoragePlugin.SQLITE3)
    database = next(bag.glob("*.db3"))
    database.write_bytes(database.read_bytes()[: database.stat().st_size // 2])
    for name, (content, _) in cases.items():
        (tmp_path / name).write_bytes(content)
    for target, fragment in [(tmp_path / n, f) for n, (_, f) in cases.items()] + [
        (bag, "not a readable rosbag2 recording")
    ]:
        args = ["identify", str(target), "--out", str(tmp_path / "o"), "--base", BASE]
        assert main(args) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(target) in err[0] and fragment in err[0], err


def test_a_run_directory_and_an_mcap_fit_together(tmp_path, capsys):
    """Several logs of any kind, one robot: per-log sources and residuals in the report."""
    recorded = TRUTH.replace(c_n=PAPER.c_n)
    keys = {f"robot.{name}": getattr(recorded, name) for name in COEFFICIENTS}
    scenario = load_scenario("pd-lateral-undulation").with_overrides(keys | {"duration": 3.0})
    base = tmp_path / "robot.toml"
    base.write_text(scenario.to_toml())
    first = noisy_log(synthetic_run(TRUTH, duration=3.0), seed=5, recorded=recorded)
    second = noisy_log(synthetic_run(TRUTH, duration=3.0, gains=(3.0, 0.08)), seed=6)
    write_run(first, tmp_path / "run", scenario=scenario, plots=False)
    path = _write_mcap(tmp_path / "robot.mcap", _streams(second))
    out = tmp_path / "fit"
    args = ["identify", str(tmp_path / "run"), str(path), "--out", str(out), "--base", str(base)]
    assert main([*args, "--fit", "c_n", "--window", "1", "--no-plot"]) == 0, capsys.readouterr()
    record = json.loads((out / "identified.json").read_text())
    sources = [log["source"] for log in record["logs"]]
    assert sources[0].endswith("timeseries.csv") and str(path) in sources[1]
    assert all(0.8 < log["normalised_rms"]["joint_angles"] < 1.25 for log in record["logs"])
    assert abs(record["coefficients"]["c_n"]["value"] / TRUTH.c_n - 1) < 0.02


def _write_json_mcap(path, streams):
    """An MCAP of JSON-encoded messages (as a foxglove bridge writes), messages by log time."""
    from mcap.writer import Writer as McapWriter

    with path.open("wb") as handle:
        writer = McapWriter(handle)
        writer.start(profile="", library="test")
        channels = {
            topic: writer.register_channel(
                topic=topic,
                message_encoding="json",
                schema_id=writer.register_schema(name=msgtype, encoding="jsonschema", data=b"{}"),
            )
            for topic, (msgtype, _) in streams.items()
        }
        merged = sorted(
            (
                (ns, topic, k)
                for topic, (_, rows) in streams.items()
                for k, (ns, _) in enumerate(rows)
            ),
        )
        for ns, topic, k in merged:
            data = json.dumps(streams[topic][1][k][1]).encode()
            writer.add_message(channels[topic], log_time=int(ns), data=data, publish_time=int(ns))
        writer.finish()
    return path


def test_json_stamps_without_nanoseconds_and_null_joint_names_are_named(tmp_path, short_run):
    """A JSON log whose stamp lacks its nanoseconds, or whose joints are named null, is a
    LogError naming the message (it was a TypeError from int(None) or list(None))."""
    streams = _streams(short_run)
    log = load_ros_log(_write_json_mcap(tmp_path / "ok.mcap", streams), params=PAPER)
    np.testing.assert_allclose(log.joint_angles, short_run.joint_angles, rtol=0, atol=1e-12)
    del streams["/pose"][1][3][1]["header"]["stamp"]["nanosec"]
    path = _write_json_mcap(tmp_path / "stamp.mcap", streams)
    with pytest.raises(LogError, match="topic /pose: message 3 is stamped .*'nanosec'"):
        load_ros_log(path, params=PAPER)
    streams = _streams(short_run)
    streams["/joint_states"][1][5][1]["name"] = None
    path = _write_json_mcap(tmp_path / "names.mcap", streams)
    with pytest.raises(LogError, match="joint_states: message 5 names the joints None"):
        load_ros_log(path, params=PAPER)
