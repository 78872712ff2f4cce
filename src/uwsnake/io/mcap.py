"""Write a run as MCAP, the log format that Foxglove and PlotJuggler open.

Every channel carries JSON messages (message encoding ``json``) described by a JSON Schema
(schema encoding ``jsonschema``). JSON rather than ROS 2 CDR: it needs only the ``mcap``
package (``pip install "uwsnake[mcap]"``), no ROS message definitions have to be embedded or
kept in step, both tools decode it, and the messages stay readable with any JSON tool; floats
are written with ``repr``, so every value is the run's float64 exactly (JSON has no NaN or
infinity: those, from a diverged run, become ``null``).

Topics, one message per sample on each (joint i sits between links i and i + 1, link 1 is
the tail), as ``topic`` (schema): content:

- ``/joint_states`` (``sensor_msgs/msg/JointState``, the ROS 2 message's field layout): names
  ``joint_1 .. joint_{n-1}``, position phi [rad], velocity dphi [rad/s], effort u [N m].
- ``/joint_references`` (``sensor_msgs/msg/JointState``), where the run has joint references:
  position phi_ref [rad]; velocity and effort empty.
- ``/pose`` (``foxglove.PoseInFrame``): CM position (p_x, p_y, 0) [m] in frame ``world``, the
  heading as the yaw quaternion.
- ``/velocity`` (``uwsnake_msgs/VelocityInFrame``): CM velocity (``linear``) [m/s] and heading
  rate (``angular.z``) [rad/s] in ``world``.
- ``/tf`` (``foxglove.FrameTransform``): ``world`` -> ``cm``, the same pose, for 3D views.
- ``/robot`` (``foxglove.SceneUpdate``): the links as one line strip through their end points,
  tail to head.
- ``/heading`` (``uwsnake_msgs/Heading``): heading and its rate; the reference and the error
  wrapped to [-pi, pi) where the run has a heading reference.
- ``/signals/<name>`` (``uwsnake_msgs/Signal``): every logged controller and disturbance
  signal, ``data`` = its k values.

Metadata records ``run`` (scenario, seed, sample time, ...), ``parameters`` and ``units`` map
names to strings (JSON for everything that is not a string).

Time: a sample at run time ``t`` [s] is logged (log time, publish time and the message's own
timestamp) at ``start_time_ns + round(t * 1e9)`` nanoseconds. The default ``start_time_ns = 0``
makes the log's clock the run's clock: viewers that show wall-clock dates show 1970-01-01,
and their elapsed time is the run time.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import numpy as np
import numpy.typing as npt

from uwsnake.io._export import (
    PARAMETER_UNITS,
    QUANTITY_UNITS,
    atomic_output,
    check_output_file,
    joint_names,
    run_info,
)
from uwsnake.models import FullModel
from uwsnake.references.angles import wrap_angle
from uwsnake.sim.result import Result
from uwsnake.validation import check_integer

__all__ = ["FRAME", "SIGNAL_TOPIC_PREFIX", "write_mcap"]

#: The fixed frame of every pose, transform and scene entity.
FRAME = "world"
#: Signal ``<name>`` is logged on topic ``SIGNAL_TOPIC_PREFIX + <name>``.
SIGNAL_TOPIC_PREFIX = "/signals/"

_INSTALL_HINT = 'writing MCAP needs the "mcap" package: pip install "uwsnake[mcap]"'
_NUMBER = {"type": "number"}
_NUMBERS = {"type": "array", "items": _NUMBER}


def _time(nanoseconds_key: str) -> dict:
    # Foxglove's schemas spell the field "nsec", ROS 2's builtin_interfaces/Time "nanosec"
    fields = {"sec": {"type": "integer", "minimum": 0}}
    fields[nanoseconds_key] = {"type": "integer", "minimum": 0, "maximum": 999_999_999}
    return {"type": "object", "properties": fields}


def _xyz(*names: str) -> dict:
    return {"type": "object", "properties": {name: _NUMBER for name in names}}


_STAMP = _time("nsec")
_VECTOR3 = _xyz("x", "y", "z")
_QUATERNION = _xyz("x", "y", "z", "w")
_IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
_POSE = {"type": "object", "properties": {"position": _VECTOR3, "orientation": _QUATERNION}}

_SCHEMAS = {
    "sensor_msgs/msg/JointState": {
        "type": "object",
        "properties": {
            "header": {
                "type": "object",
                "properties": {"stamp": _time("nanosec"), "frame_id": {"type": "string"}},
            },
            "name": {"type": "array", "items": {"type": "string"}},
            "position": _NUMBERS,
            "velocity": _NUMBERS,
            "effort": _NUMBERS,
        },
    },
    "foxglove.PoseInFrame": {
        "type": "object",
        "properties": {"timestamp": _STAMP, "frame_id": {"type": "string"}, "pose": _POSE},
    },
    "uwsnake_msgs/VelocityInFrame": {
        "type": "object",
        "description": "CM velocity [m/s] and heading rate (angular.z) [rad/s]",
        "properties": {
            "timestamp": _STAMP,
            "frame_id": {"type": "string"},
            "linear": _VECTOR3,
            "angular": _VECTOR3,
        },
    },
    "foxglove.FrameTransform": {
        "type": "object",
        "properties": {
            "timestamp": _STAMP,
            "parent_frame_id": {"type": "string"},
            "child_frame_id": {"type": "string"},
            "translation": _VECTOR3,
            "rotation": _QUATERNION,
        },
    },
    "foxglove.SceneUpdate": {  # the part of Foxglove's schema that /robot uses
        "type": "object",
        "properties": {
            "deletions": {"type": "array", "items": {"type": "object"}},
            "entities": {
                "type": "array",
                "items": {
                    "type": "object",
                    "properties": {
                        "timestamp": _STAMP,
                        "frame_id": {"type": "string"},
                        "id": {"type": "string"},
                        "lifetime": _time("nsec"),
                        "frame_locked": {"type": "boolean"},
                        "lines": {
                            "type": "array",
                            "items": {
                                "type": "object",
                                "properties": {
                                    "type": {"type": "integer", "description": "0: LINE_STRIP"},
                                    "pose": _POSE,
                                    "thickness": _NUMBER,
                                    "scale_invariant": {"type": "boolean"},
                                    "points": {"type": "array", "items": _VECTOR3},
                                    "color": _xyz("r", "g", "b", "a"),
                                },
                            },
                        },
                    },
                },
            },
        },
    },
    "uwsnake_msgs/Heading": {
        "type": "object",
        "description": "heading mean(theta) [rad], rate [rad/s], reference and error [rad]",
        "properties": {
            "timestamp": _STAMP,
            "heading": _NUMBER,
            "rate": _NUMBER,
            "reference": _NUMBER,
            "error": {**_NUMBER, "description": "wrap(reference - heading) to [-pi, pi)"},
        },
        "required": ["timestamp", "heading", "rate"],
    },
    "uwsnake_msgs/Signal": {
        "type": "object",
        "description": "one logged signal: its k values at the sample",
        "properties": {"timestamp": _STAMP, "data": _NUMBERS},
    },
}


def _rows(values: npt.ArrayLike) -> list:
    """``values.tolist()`` with NaN and infinities as None (JSON has neither)."""
    numbers = np.asarray(values, dtype=float)
    finite = np.isfinite(numbers)
    if finite.all():
        return numbers.tolist()
    rows = numbers.astype(object)
    rows[~finite] = None
    return rows.tolist()


def _log_times(time: np.ndarray, start_time_ns: int) -> list[int]:
    if not np.isfinite(time).all():
        raise ValueError("result.time has non-finite entries; valid: finite sample instants [s]")
    stamps = start_time_ns + np.round(time * 1e9).astype(np.int64)
    if stamps.min() < 0:
        earliest = -round(float(time.min()) * 1e9)
        raise ValueError(
            f"start_time_ns={start_time_ns} puts run time {float(time.min())!r} s before the "
            f"MCAP epoch (negative log time); valid: start_time_ns >= {earliest}"
        )
    return stamps.tolist()


def _messages(result: Result, stamps: list[int]) -> dict[str, tuple[str, dict, list]]:
    """``{topic: (schema name, channel metadata, [message per sample])}``."""
    n = result.n_links
    names = joint_names(n)
    heading = result.heading
    # heading rate: d/dt (e^T theta / n) = mean of the link rates (docs/conventions.md)
    heading_rate = result.states[:, result.layout.link_rates].mean(axis=1)
    half = 0.5 * heading
    # yaw quaternion (x, y, z, w) = (0, 0, sin(psi/2), cos(psi/2)): axis-angle form, psi about z
    sin_cos = np.column_stack([np.sin(half), np.cos(half)])
    ends = FullModel(result.params).link_endpoints(result.states)  # (N, n + 1, 2)
    phi, dphi, u = _rows(result.joint_angles), _rows(result.joint_rates), _rows(result.torques)
    position, velocity = _rows(result.cm_position), _rows(result.cm_velocity)
    yaw, points = _rows(sin_cos), _rows(ends)
    heading_values, rate_values = _rows(heading), _rows(heading_rate)
    joint_refs = None if result.joint_references is None else _rows(result.joint_references)
    heading_refs: list | None = None
    errors: list = []
    if result.heading_references is not None:
        heading_refs = _rows(result.heading_references)
        errors = _rows(wrap_angle(result.heading_references - heading))

    topics: dict[str, tuple[str, dict, list]] = {
        "/joint_states": (
            "sensor_msgs/msg/JointState",
            {"position": "rad", "velocity": "rad/s", "effort": "N m"},
            [],
        ),
        "/pose": ("foxglove.PoseInFrame", {"position": "m", "orientation": "yaw = heading"}, []),
        "/velocity": ("uwsnake_msgs/VelocityInFrame", {"linear": "m/s", "angular": "rad/s"}, []),
        "/tf": ("foxglove.FrameTransform", {"translation": "m"}, []),
        "/robot": ("foxglove.SceneUpdate", {"points": "m"}, []),
        "/heading": ("uwsnake_msgs/Heading", {"heading": "rad", "rate": "rad/s"}, []),
    }
    if joint_refs is not None:
        topics["/joint_references"] = ("sensor_msgs/msg/JointState", {"position": "rad"}, [])
    signals = {
        name: _rows(np.asarray(values).reshape(len(stamps), -1))
        for name, values in result.signals.items()
    }
    for name, values in signals.items():
        metadata = {"signal": name, "size": str(len(values[0]))}
        topics[SIGNAL_TOPIC_PREFIX + name] = ("uwsnake_msgs/Signal", metadata, [])

    for k, stamp in enumerate(stamps):
        sec, nsec = divmod(stamp, 1_000_000_000)
        fox = {"sec": sec, "nsec": nsec}
        header = {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": ""}
        xyz = {"x": position[k][0], "y": position[k][1], "z": 0.0}
        quaternion = {"x": 0.0, "y": 0.0, "z": yaw[k][0], "w": yaw[k][1]}
        topics["/joint_states"][2].append(
            {"header": header, "name": names, "position": phi[k], "velocity": dphi[k]}
            | {"effort": u[k]}
        )
        topics["/pose"][2].append(
            {"timestamp": fox, "frame_id": FRAME}
            | {"pose": {"position": xyz, "orientation": quaternion}}
        )
        topics["/velocity"][2].append(
            {"timestamp": fox, "frame_id": FRAME}
            | {"linear": {"x": velocity[k][0], "y": velocity[k][1], "z": 0.0}}
            | {"angular": {"x": 0.0, "y": 0.0, "z": rate_values[k]}}
        )
        topics["/tf"][2].append(
            {"timestamp": fox, "parent_frame_id": FRAME, "child_frame_id": "cm"}
            | {"translation": xyz, "rotation": quaternion}
        )
        line = {
            "type": 0,  # LINE_STRIP
            "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": _IDENTITY},
            "thickness": 0.02,
            "scale_invariant": False,
            "points": [{"x": x, "y": y, "z": 0.0} for x, y in points[k]],
            "color": {"r": 0.95, "g": 0.55, "b": 0.1, "a": 1.0},
        }
        topics["/robot"][2].append(
            {
                "deletions": [],
                "entities": [
                    {"timestamp": fox, "frame_id": FRAME, "id": "snake"}
                    | {"lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False}
                    | {"lines": [line]}
                ],
            }
        )
        heading_message = {"timestamp": fox, "heading": heading_values[k], "rate": rate_values[k]}
        if heading_refs is not None:
            heading_message |= {"reference": heading_refs[k], "error": errors[k]}
        topics["/heading"][2].append(heading_message)
        if joint_refs is not None:
            topics["/joint_references"][2].append(
                {"header": header, "name": names, "position": joint_refs[k]}
                | {"velocity": [], "effort": []}
            )
        for name, values in signals.items():
            topics[SIGNAL_TOPIC_PREFIX + name][2].append({"timestamp": fox, "data": values[k]})
    return topics


def _file_metadata(result: Result, start_time_ns: int) -> dict[str, dict[str, str]]:
    """MCAP metadata records (string to string): the run's facts, parameters and units."""
    info = run_info(result) | {"start_time_ns": start_time_ns}
    parameters = dataclasses.asdict(result.params) | {"derived": sorted(result.params.derived)}

    def text(value: object) -> str:  # strings as they are, everything else as JSON
        return value if isinstance(value, str) else json.dumps(value)

    return {
        "run": {key: text(value) for key, value in info.items()},
        "parameters": {key: text(value) for key, value in parameters.items()},
        "units": QUANTITY_UNITS | {f"params.{k}": v for k, v in PARAMETER_UNITS.items()},
    }


def write_mcap(result: Result, path: str | os.PathLike, *, start_time_ns: int = 0) -> Path:
    """Write ``result`` as an MCAP file (the topics and schemas of the module docstring).

    Parameters
    ----------
    result : Result
        The run, e.g. :func:`uwsnake.io.load.load_run` of a run directory.
    path : str or PathLike
        The ``.mcap`` file; its directory must exist. Written atomically.
    start_time_ns : int
        Log time [ns] of run time 0 (default 0: the log's clock is the run's clock).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ImportError
        If the ``mcap`` package is not installed (``pip install "uwsnake[mcap]"``).
    ValueError
        If ``path`` cannot be written (naming it), or a sample would fall before the MCAP
        epoch.
    """
    try:
        from mcap.writer import CompressionType, Writer
    except ImportError as error:
        raise ImportError(_INSTALL_HINT) from error
    path = check_output_file(path)
    start_time_ns = check_integer("start_time_ns", start_time_ns)
    stamps = _log_times(np.asarray(result.time, dtype=float), start_time_ns)
    topics = _messages(result, stamps)
    with atomic_output(path) as handle:
        writer = Writer(handle, compression=CompressionType.ZSTD)
        writer.start(profile="", library="uwsnake")
        schema_ids = {
            name: writer.register_schema(
                name=name,
                encoding="jsonschema",
                data=json.dumps({"title": name, **schema}).encode(),
            )
            for name, schema in _SCHEMAS.items()
            if any(topic[0] == name for topic in topics.values())
        }
        channels = {
            topic: writer.register_channel(
                topic=topic,
                message_encoding="json",
                schema_id=schema_ids[schema],
                metadata=metadata,
            )
            for topic, (schema, metadata, _) in topics.items()
        }
        for k, stamp in enumerate(stamps):
            for topic, (_, _, messages) in topics.items():
                data = json.dumps(messages[k], allow_nan=False, separators=(",", ":")).encode()
                writer.add_message(
                    channels[topic], log_time=stamp, data=data, publish_time=stamp, sequence=k
                )
        for name, record in _file_metadata(result, start_time_ns).items():
            writer.add_metadata(name, record)
        writer.finish()
    return path
