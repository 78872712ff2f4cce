"""A ROS 2 log (MCAP file or rosbag2 directory) as a :class:`MeasuredLog`.

Two topics make a log (docs/identification.md, "ROS 2 logs"): ``sensor_msgs/msg/JointState``
(joint angles ``position``, rates ``velocity`` and applied torques ``effort``, joints named
``joint_1 .. joint_{n-1}``) and a pose (``geometry_msgs/msg/PoseStamped``,
``geometry_msgs/msg/PoseWithCovarianceStamped``, ``nav_msgs/msg/Odometry``, or the
``foxglove.PoseInFrame`` of uwsnake's own MCAP export): the CM position and the heading as the
orientation's yaw. The joint-state stamps are the samples; the pose is interpolated onto
them (linearly, the heading unwrapped first). The result passes the same checks as a run
directory (:func:`uwsnake.identification.data.checked_log`).
"""

from __future__ import annotations

import os

import numpy as np

from uwsnake.identification.data import LogError, MeasuredLog, _check_finite, checked_log
from uwsnake.identification.rosbag import Recording, Topic, read_recording
from uwsnake.io._export import joint_names
from uwsnake.io.load import params_from_record as recorded_params
from uwsnake.params import SnakeParams
from uwsnake.validation import check_real

__all__ = [
    "DEFAULT_JOINT_TOPIC",
    "DEFAULT_POSE_TOPIC",
    "JOINT_STATE",
    "POSE_TYPES",
    "grid_step",
    "load_ros_log",
]

#: The joint-state message type.
JOINT_STATE = "sensor_msgs/msg/JointState"
#: Pose message types: (path of the stamp, path of the ``geometry_msgs/Pose``) in the message.
POSE_TYPES = {
    "geometry_msgs/msg/PoseStamped": ("header.stamp", "pose"),
    "geometry_msgs/msg/PoseWithCovarianceStamped": ("header.stamp", "pose.pose"),
    "nav_msgs/msg/Odometry": ("header.stamp", "pose.pose"),
    "foxglove.PoseInFrame": ("timestamp", "pose"),
}
#: Topics read when none is named (if absent, the only topic of the type is taken).
DEFAULT_JOINT_TOPIC = "/joint_states"
DEFAULT_POSE_TOPIC = "/pose"


def load_ros_log(
    path: str | os.PathLike,
    *,
    params: SnakeParams | None = None,
    joint_topic: str | None = None,
    pose_topic: str | None = None,
    min_duration: float = 2.0,
    max_jitter: float = 0.1,
    max_pose_gap: float = 0.25,
) -> MeasuredLog:
    """Read and check a ROS 2 log: joint states and a pose, on the joint-state stamps.

    Parameters
    ----------
    path : str or PathLike
        An ``.mcap`` file (ROS 2 CDR messages, or uwsnake's JSON export), a ``.db3`` file or
        a rosbag2 directory (``metadata.yaml``, sqlite3 or MCAP storage).
    params : SnakeParams, optional
        The robot (geometry, mass, the nominal coefficients the fit starts from), for a log
        that records none (keyword-only, as the rest). An MCAP that uwsnake wrote records
        its run's parameters, and those are used, as a run directory's are.
    joint_topic, pose_topic : str, optional
        The topics. Default :data:`DEFAULT_JOINT_TOPIC` and :data:`DEFAULT_POSE_TOPIC`, or,
        where the default is absent, the only topic of the right type.
    min_duration : float
        Shortest log accepted [s] (the overlap of the two topics).
    max_jitter : float
        Largest deviation of a joint-state stamp from the uniform grid, as a fraction of the
        sample time (steps may deviate by twice that). The samples are then taken on the
        grid; the pose is still interpolated to the stamps.
    max_pose_gap : float
        Longest time between two pose messages inside the log [s]: longer gaps are not
        interpolated across.

    Returns
    -------
    MeasuredLog
        Time from 0 at the first joint state inside the pose's time span.

    Raises
    ------
    LogError
        A ValueError naming the file, the topic and the problem.
    ImportError
        Without the optional packages (``pip install 'uwsnake[ros]'``).
    """
    min_duration = check_real("min_duration", min_duration, minimum=0.0, unit="s")
    max_jitter = check_real("max_jitter", max_jitter, positive=True, maximum=0.5)
    max_pose_gap = check_real("max_pose_gap", max_pose_gap, positive=True, unit="s")
    recording = read_recording(path, {JOINT_STATE, *POSE_TYPES})
    if not any(topic.messages for topic in recording.topics.values()):
        shown = ", ".join(sorted(recording.topics)) or "none"
        raise LogError(
            f"{recording.path}: no joint-state or pose messages (an empty recording? "
            f"topics: {shown})"
        )
    params = _robot(recording, params)
    joints = _select(recording, joint_topic, DEFAULT_JOINT_TOPIC, (JOINT_STATE,), "joint-state")
    pose = _select(recording, pose_topic, DEFAULT_POSE_TOPIC, tuple(POSE_TYPES), "pose")
    source = f"{recording.path} ({joints.name}, {pose.name})"
    j_stamps, angles, rates, torques = _joint_states(recording, joints, params.n_links)
    p_stamps, heading, position = _poses(recording, pose)
    keep = _overlap(source, j_stamps, p_stamps, min_duration)
    stamps = j_stamps[keep]
    at = (stamps - stamps[0]) * 1e-9  # the stamps [s] from the first, exact differences
    sample_time = grid_step(f"{recording.path}: topic {joints.name}", at, max_jitter=max_jitter)
    p_at = (p_stamps - stamps[0]) * 1e-9
    _check_pose_gaps(f"{recording.path}: topic {pose.name}", p_at, at, max_pose_gap)
    return checked_log(
        source,
        time=np.arange(at.size) * sample_time,
        sample_time=sample_time,
        joint_angles=angles[keep],
        joint_rates=rates[keep],
        heading=np.interp(at, p_at, heading),
        position=np.column_stack([np.interp(at, p_at, p) for p in position.T]),
        torques=torques[keep],
        params=params,
        min_duration=min_duration,
    )


def _robot(recording: Recording, params: SnakeParams | None) -> SnakeParams:
    if recording.parameters is not None:
        return recorded_params({"parameters": recording.parameters}, recording.path)
    if params is None:
        raise LogError(
            f"{recording.path}: the log does not record the robot (geometry, mass, nominal "
            "coefficients); give it as params (uwsnake identify: --base SCENARIO)"
        )
    return params


def _select(
    recording: Recording, name: str | None, default: str, types: tuple[str, ...], role: str
) -> Topic:
    """The named topic, checked for its type, or the default, or the only one of the type."""
    topics = recording.topics
    valid = " or ".join(types)
    listing = ", ".join(f"{t.name} ({t.msgtype})" for t in topics.values()) or "none"
    chosen = name if name is not None else default
    if chosen not in topics and name is None:
        candidates = [t for t in topics.values() if t.msgtype in types]
        if len(candidates) == 1:
            chosen = candidates[0].name
        else:
            found = "none" if not candidates else ", ".join(t.name for t in candidates)
            raise LogError(
                f"{recording.path}: no {role} topic {default!r}, and not exactly one topic "
                f"of type {valid} (found {found}); name the topic ({role.split('-')[0]}_topic, "
                f"uwsnake identify --{role.split('-')[0]}-topic). "
                f"Topics: {listing}"
            )
    if chosen not in topics:
        raise LogError(f"{recording.path}: no topic {chosen!r}. Topics: {listing}")
    topic = topics[chosen]
    if topic.msgtype not in types:
        raise LogError(
            f"{recording.path}: topic {chosen} has type {topic.msgtype}; valid {role} types: "
            f"{valid}"
        )
    if len(topic.messages) < 2:
        raise LogError(
            f"{recording.path}: topic {chosen} has {len(topic.messages)} message(s); "
            "identification needs a time series"
        )
    return topic


def _field(message: object, path: str) -> object:
    """``message.a.b`` for ``path = "a.b"``: attributes (CDR) or keys (JSON)."""
    for name in path.split("."):
        message = message[name] if isinstance(message, dict) else getattr(message, name)
    return message


def _names(where: str, k: int, names: object) -> list[str]:
    """The joint names of message ``k`` (empty: the joints in uwsnake's order)."""
    if not isinstance(names, list | tuple) or not all(isinstance(n, str) for n in names):
        raise LogError(
            f"{where}: message {k} names the joints {names!r}; valid: a list of joint names"
        )
    return list(names)


def _stamp_ns(where: str, k: int, stamp: object) -> int:
    """A ``builtin_interfaces/Time`` (``nanosec``) or Foxglove time (``nsec``) in ns."""
    get = stamp.get if isinstance(stamp, dict) else lambda key: getattr(stamp, key, None)
    seconds, nanoseconds = get("sec"), get("nanosec")
    if nanoseconds is None:
        nanoseconds = get("nsec")
    if seconds is None or nanoseconds is None:
        raise LogError(
            f"{where}: message {k} is stamped {stamp!r}; valid: a time with 'sec' [s] and "
            "'nanosec' (or 'nsec') [ns]"
        )
    return int(seconds) * 1_000_000_000 + int(nanoseconds)


def _stamps(where: str, stamps: np.ndarray, log_times: np.ndarray) -> np.ndarray:
    """The header stamps, or the log times if no message is stamped; strictly increasing."""
    source = "header stamps"
    if not stamps.any():
        stamps, source = log_times, "log times (no header stamps)"
    steps = np.diff(stamps)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        how = "repeats the stamp of" if steps[k - 1] == 0 else "is stamped before"
        raise LogError(
            f"{where}: the {source} go backwards: message {k} {how} message {k - 1} "
            f"({(stamps[k] - stamps[0]) * 1e-9:.9g} s after the first, message {k - 1} at "
            f"{(stamps[k - 1] - stamps[0]) * 1e-9:.9g} s); valid: increasing stamps"
        )
    return stamps


def _joint_order(where: str, k: int, names: list[str], expected: list[str]) -> np.ndarray:
    if sorted(names) != sorted(expected):
        missing = sorted(set(expected) - set(names))
        unknown = sorted(set(names) - set(expected))
        raise LogError(
            f"{where}: message {k} names the joints {names}; valid: {expected[0]} .. "
            f"{expected[-1]} (the robot's {len(expected)} joints), each once (missing "
            f"{missing}, unexpected {unknown})"
        )
    return np.array([names.index(name) for name in expected])


def _joint_states(
    recording: Recording, topic: Topic, n_links: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Stamps [ns] and the joint angles, rates and torques (N, n - 1) in uwsnake's order."""
    where = f"{recording.path}: topic {topic.name}"
    expected = joint_names(n_links)
    orders: dict[tuple[str, ...], np.ndarray] = {}
    header_stamps: list[int] = []
    log_times: list[int] = []
    rows: list[list[np.ndarray]] = []
    for k, (log_time, message) in enumerate(recording.decode(topic)):
        names = _names(where, k, _field(message, "name"))
        if names and tuple(names) not in orders:
            orders[tuple(names)] = _joint_order(where, k, names, expected)
        size = len(names) if names else len(expected)
        row = []
        for field, what in (
            ("position", "joint angles"),
            ("velocity", "joint rates"),
            ("effort", "applied joint torques"),
        ):
            values = np.asarray(_field(message, field), dtype=float)
            if values.size != size:
                raise LogError(
                    f"{where}: message {k} has {values.size} {field} values ({what}); valid: "
                    f"{size}, one per joint (the robot's n_links={n_links} has "
                    f"{n_links - 1} joints)"
                )
            row.append(values[orders[tuple(names)]] if names else values)
        header_stamps.append(_stamp_ns(where, k, _field(message, "header.stamp")))
        log_times.append(log_time)
        rows.append(row)
    stamps = _stamps(where, np.array(header_stamps, np.int64), np.array(log_times, np.int64))
    angles, rates, torques = (np.array([row[i] for row in rows]) for i in range(3))
    at = (stamps - stamps[0]) * 1e-9
    _check_finite(where, at, {"position": angles, "velocity": rates, "effort": torques})
    return stamps, angles, rates, torques


def _poses(recording: Recording, topic: Topic) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stamps [ns], the unwrapped heading (yaw) [rad] and the position (x, y) [m]."""
    where = f"{recording.path}: topic {topic.name}"
    stamp_path, pose_path = POSE_TYPES[topic.msgtype]
    header_stamps: list[int] = []
    log_times: list[int] = []
    entries: list[list[object]] = []
    for k, (log_time, message) in enumerate(recording.decode(topic)):
        pose = _field(message, pose_path)
        point, turn = _field(pose, "position"), _field(pose, "orientation")
        entries.append([_field(point, a) for a in "xy"] + [_field(turn, a) for a in "xyzw"])
        header_stamps.append(_stamp_ns(where, k, _field(message, stamp_path)))
        log_times.append(log_time)
    stamps = _stamps(where, np.array(header_stamps, np.int64), np.array(log_times, np.int64))
    values = np.array(entries, dtype=float)  # JSON's null (a NaN in uwsnake's export): NaN
    at = (stamps - stamps[0]) * 1e-9
    _check_finite(where, at, {"position": values[:, :2], "orientation": values[:, 2:]})
    x, y, z, w = values[:, 2:].T
    norm = np.sqrt(x * x + y * y + z * z + w * w)
    if np.any(norm < 1e-9):
        k = int(np.argmax(norm < 1e-9))
        raise LogError(
            f"{where}: message {k} (at {at[k]:.6g} s) has the zero quaternion as orientation; "
            "valid: a rotation (unit quaternion)"
        )
    # yaw of the quaternion (rotation about z first in the z-y-x Euler sequence, REP 103);
    # w^2 + x^2 - y^2 - z^2 is 1 - 2 (y^2 + z^2) for a unit quaternion, valid for any norm
    yaw = np.arctan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)
    return stamps, np.unwrap(yaw), values[:, :2]


def _overlap(source: str, joints: np.ndarray, poses: np.ndarray, min_duration: float) -> slice:
    """The joint states inside the pose's time span (no extrapolation), as a slice."""
    start = int(np.searchsorted(joints, poses[0], side="left"))
    stop = int(np.searchsorted(joints, poses[-1], side="right"))
    duration = (joints[stop - 1] - joints[start]) * 1e-9 if stop - start >= 1 else 0.0
    if stop - start < 3 or duration < min_duration:
        first = joints[0]
        span = (
            f"joint states {0.0:.6g} .. {(joints[-1] - first) * 1e-9:.6g} s, pose "
            f"{(poses[0] - first) * 1e-9:.6g} .. {(poses[-1] - first) * 1e-9:.6g} s"
        )
        raise LogError(
            f"{source}: the topics overlap for {duration:.6g} s ({stop - start} joint "
            f"states; {span} from the first joint state); identification needs at least "
            f"{max(min_duration, 0.0):.6g} s and 3 samples"
        )
    return slice(start, stop)


def grid_step(where: str, at: np.ndarray, *, max_jitter: float) -> float:
    """The mean sample time of the stamps ``at`` [s], if they lie on its uniform grid.

    Parameters
    ----------
    where : str
        Named in the error (file and topic or column).
    at : ndarray, shape (N,)
        Stamps [s] from the first (``at[0] = 0``), increasing.
    max_jitter : float
        Largest deviation from the grid, as a fraction of the step (steps: twice that).

    Returns
    -------
    float
        The step [s].

    Raises
    ------
    LogError
        A step or a stamp off the grid (a dropped or repeated sample).
    """
    sample_time = float(at[-1] / (at.size - 1))
    steps = np.diff(at)
    k = int(np.argmax(np.abs(steps - sample_time)))
    if abs(steps[k] - sample_time) > 2 * max_jitter * sample_time:
        raise LogError(
            f"{where}: a step of {steps[k]:.6g} s between joint states {k} and {k + 1} (at "
            f"{at[k]:.6g} s), the mean step being {sample_time:.6g} s; valid: within "
            f"{2 * max_jitter:.0%} of it (a dropped or repeated message, or a changed rate?)"
        )
    drift = np.abs(at - sample_time * np.arange(at.size))
    k = int(np.argmax(drift))
    if drift[k] > max_jitter * sample_time:
        raise LogError(
            f"{where}: joint state {k} (at {at[k]:.6g} s) lies {drift[k]:.3g} s off the "
            f"uniform grid of the mean step {sample_time:.6g} s; valid: within "
            f"{max_jitter:g} sample times (the rate changes during the log?)"
        )
    return sample_time


def _check_pose_gaps(where: str, poses: np.ndarray, at: np.ndarray, max_gap: float) -> None:
    inside = slice(
        max(int(np.searchsorted(poses, at[0], side="right")) - 1, 0),
        int(np.searchsorted(poses, at[-1], side="left")) + 1,
    )
    gaps = np.diff(poses[inside])
    if gaps.size and gaps.max() > max_gap:
        k = int(np.argmax(gaps))
        begin = poses[inside][k]
        raise LogError(
            f"{where}: no pose for {gaps[k]:.6g} s (from {begin:.6g} s); valid: gaps up to "
            f"{max_gap:g} s (max_pose_gap) inside the log, which is interpolated linearly"
        )
