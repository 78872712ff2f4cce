"""A robot's own CSV log as a :class:`MeasuredLog`: column names, units, the pose's delay.

A logger writes one row per sample with a header row. :class:`ColumnMap` says which column
holds which channel, in which unit, as a TOML mapping or ``KEY=COLUMN`` pairs (the default
is uwsnake's own names, ``docs/results.md``):

============  ======================  ===================================  ================
key           default column          units                                channel
============  ======================  ===================================  ================
``t``         ``t``                   s, ms, us, ns                        sample time
``phi``       ``phi_{i}``             rad, deg, mrad                       joint angle i
``dphi``      ``dphi_{i}``            rad/s, deg/s, mrad/s                 joint rate i
``u``         ``u_{i}``               N m, mN m                            applied torque i
``heading``   ``heading``             rad, deg, mrad                       heading (mean θ)
``p_x/p_y``   ``p_x``, ``p_y``        m, mm, cm                            CM position
============  ======================  ===================================  ================

``{i}`` (or ``*``) stands for the joint number 1 .. n - 1. A value is ``COLUMN`` or
``COLUMN[UNIT]`` (in TOML also ``{column = ..., unit = ...}``); a per-joint key such as
``phi_3`` overrides the pattern for that joint. ``pose_delay`` (seconds, or ``12[ms]``) is
the time offset of the pose: the heading and position in the row at ``t`` were measured
at ``t - pose_delay`` (a motion-capture system's latency), and are interpolated back onto
the samples. A log with no heading or position columns (and none named) is a log without
the pose: joint encoders and torques only.

The time column's stamps must lie on a uniform grid within 10 % of a sample time (the
samples are then taken on the grid, as for a ROS 2 log).
"""

from __future__ import annotations

import csv
import math
import os
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from uwsnake.identification.data import LogError, MeasuredLog, checked_log
from uwsnake.identification.roslog import grid_step
from uwsnake.params import SnakeParams

__all__ = ["KEYS", "UNITS", "ColumnMap", "load_csv_log", "parse_columns"]

#: The channel keys of a mapping and their default columns.
KEYS = {
    "t": "t",
    "phi": "phi_{i}",
    "dphi": "dphi_{i}",
    "u": "u_{i}",
    "heading": "heading",
    "p_x": "p_x",
    "p_y": "p_y",
}
#: Valid units per key, as factors to SI.
UNITS = {
    "t": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9},
    "phi": {"rad": 1.0, "deg": math.pi / 180.0, "mrad": 1e-3},
    "dphi": {"rad/s": 1.0, "deg/s": math.pi / 180.0, "mrad/s": 1e-3},
    "u": {"N m": 1.0, "Nm": 1.0, "mN m": 1e-3, "mNm": 1e-3},
    "heading": {"rad": 1.0, "deg": math.pi / 180.0, "mrad": 1e-3},
    "p_x": {"m": 1.0, "mm": 1e-3, "cm": 1e-2},
    "p_y": {"m": 1.0, "mm": 1e-3, "cm": 1e-2},
}
_JOINT_KEYS = ("phi", "dphi", "u")
_VALUE = re.compile(r"^(?P<column>.*?)\s*(\[(?P<unit>[^\]]*)\])?$")


@dataclass(frozen=True)
class ColumnMap:
    """Which CSV column holds which channel, and its unit (module docstring).

    Parameters
    ----------
    columns : dict of str to str
        Column (or pattern with ``{i}``) per key of :data:`KEYS` or per joint (``phi_3``).
    units : dict of str to str
        Unit per key (default SI); per-joint keys take their group's unit.
    pose_delay : float
        The pose's time offset [s] (keyword-only).
    explicit : frozenset of str
        The keys the user named (a named pose column must exist).
    """

    columns: dict = field(default_factory=lambda: dict(KEYS))
    units: dict = field(default_factory=dict)
    pose_delay: float = 0.0
    explicit: frozenset = frozenset()

    def column(self, key: str, joint: int | None = None) -> str:
        """The column of ``key`` (of joint ``joint``, 1-based).

        Parameters
        ----------
        key : str
            A key of :data:`KEYS`.
        joint : int, optional
            The joint number, for ``phi``, ``dphi`` and ``u``.

        Returns
        -------
        str
            The column's name in the CSV header.
        """
        if joint is not None and f"{key}_{joint}" in self.columns:
            return self.columns[f"{key}_{joint}"]
        pattern = self.columns[key]
        return pattern.replace("{i}", str(joint)).replace("*", str(joint)) if joint else pattern

    def factor(self, key: str) -> float:
        """The factor from the column's unit to SI.

        Parameters
        ----------
        key : str
            A key of :data:`KEYS`.

        Returns
        -------
        float
            The column's values times this are in SI units (1 without a unit given).
        """
        unit = self.units.get(key)
        return 1.0 if unit is None else UNITS[key][unit]


def _split_value(key: str, text: str, where: str) -> tuple[str, str | None]:
    match = _VALUE.match(text.strip())
    assert match is not None  # the pattern matches every text
    column, unit = match.group("column").strip(), match.group("unit")
    if not column:
        raise ValueError(f"{where}: {key}={text!r} names no column; valid: COLUMN or COLUMN[UNIT]")
    return column, None if unit is None else unit.strip()


def _group(key: str) -> str:
    base, _, number = key.rpartition("_")
    return base if base in _JOINT_KEYS and number.isdigit() else key


def _delay(text, where: str) -> float:
    if isinstance(text, int | float) and not isinstance(text, bool):
        value = float(text)
    else:
        number, unit = _split_value("pose_delay", str(text), where)
        try:
            value = float(number) * (1.0 if unit is None else UNITS["t"][unit])
        except (KeyError, ValueError):
            raise ValueError(
                f"{where}: pose_delay={text!r}; valid: seconds, or a number with a unit "
                f"[{', '.join(UNITS['t'])}] such as 12[ms]"
            ) from None
    if not math.isfinite(value) or abs(value) > 10.0:
        raise ValueError(f"{where}: pose_delay={value!r} s; valid: a finite offset up to 10 s")
    return value


def parse_columns(spec: list[str] | str | os.PathLike | None) -> ColumnMap:
    """A :class:`ColumnMap` from a TOML file or from ``KEY=COLUMN[UNIT]`` pairs.

    Parameters
    ----------
    spec : list of str, str or PathLike, or None
        A path to a TOML file (keys at the top level or in a ``[columns]`` table), or pairs
        (one string may hold several, separated by commas); None: uwsnake's names.

    Returns
    -------
    ColumnMap
        The columns named by ``spec``; every key it leaves out keeps uwsnake's name.

    Raises
    ------
    ValueError
        One line naming the key, the value and what is valid.
    """
    if spec is None:
        return ColumnMap()
    items: dict = {}
    if isinstance(spec, str | os.PathLike) and Path(spec).suffix == ".toml":
        where = str(spec)
        try:
            data = tomllib.loads(Path(spec).read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
            raise ValueError(f"--columns {where}: not a readable TOML file ({error})") from None
        items = dict(data.get("columns", data))
    else:
        if isinstance(spec, os.PathLike):
            raise ValueError(f"--columns {str(spec)!r}: a column map file is a .toml file")
        where = "--columns"
        for pair in [spec] if isinstance(spec, str) else list(spec):
            for part in filter(None, (p.strip() for p in str(pair).split(","))):
                key, sep, value = part.partition("=")
                if not sep:
                    raise ValueError(
                        f"--columns {part!r} is not KEY=COLUMN; valid keys: "
                        f"{', '.join([*KEYS, 'pose_delay'])} (or phi_3, ...)"
                    )
                items[key.strip()] = value.strip()
    columns, units, delay, explicit = dict(KEYS), {}, 0.0, set()
    for key, value in items.items():
        if key == "pose_delay":
            delay = _delay(value, where)
            continue
        group = _group(key)
        if group not in KEYS:
            raise ValueError(
                f"{where}: unknown key {key!r}; valid: {', '.join([*KEYS, 'pose_delay'])} "
                "(or per joint phi_3, dphi_3, u_3)"
            )
        if isinstance(value, dict):
            column, unit = str(value.get("column", "")), value.get("unit")
        else:
            column, unit = _split_value(key, str(value), where)
        if unit is not None and unit not in UNITS[group]:
            raise ValueError(f"{where}: {key} unit {unit!r}; valid: {', '.join(UNITS[group])}")
        columns[key] = column
        if unit is not None:
            units[group] = unit
        explicit.add(group)
    return ColumnMap(columns, units, delay, frozenset(explicit))


def _read_table(path: Path, wanted: set[str]) -> tuple[list[str], dict[str, np.ndarray]]:
    """The header and the numeric values of the ``wanted`` columns (those present)."""
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            reader = csv.reader(handle)
            header = [name.strip() for name in next(reader, [])]
            if not header:
                raise LogError(f"{path}: empty file (no header row)")
            index = {name: k for k, name in enumerate(header) if name in wanted}
            values: dict[str, list[float]] = {name: [] for name in index}
            for row in reader:
                if not row or (len(row) == 1 and not row[0].strip()):
                    continue
                if len(row) != len(header):
                    raise LogError(
                        f"{path}: line {reader.line_num} has {len(row)} fields, the header "
                        f"{len(header)} (a truncated or malformed row)"
                    )
                for name, k in index.items():
                    try:
                        values[name].append(float(row[k]))
                    except ValueError:
                        raise LogError(
                            f"{path}: line {reader.line_num}, column {name}: {row[k]!r} is "
                            "not a number"
                        ) from None
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise LogError(f"{path}: not a readable CSV file ({error})") from None
    return header, {name: np.array(column) for name, column in values.items()}


def load_csv_log(
    path: str | os.PathLike,
    *,
    params: SnakeParams,
    columns: ColumnMap | None = None,
    min_duration: float = 2.0,
    max_jitter: float = 0.1,
) -> MeasuredLog:
    """Read and check a CSV log of the robot ``params`` (module docstring).

    Parameters
    ----------
    path : str or PathLike
        The CSV file (a header row, one row per sample).
    params : SnakeParams
        The robot (geometry, mass; keyword-only, as the rest).
    columns : ColumnMap, optional
        Default uwsnake's column names in SI units.
    min_duration : float
        Shortest log accepted [s].
    max_jitter : float
        Largest deviation of a stamp from the uniform grid, as a fraction of the sample time.

    Returns
    -------
    MeasuredLog
        The log's channels in SI units, checked (``has_pose`` False without pose columns).

    Raises
    ------
    LogError
        One line naming the file and the place (line, column) or the problem.
    """
    path = Path(path)
    mapping = ColumnMap() if columns is None else columns
    joints = params.n_links - 1
    names = {key: mapping.column(key) for key in ("t", "heading", "p_x", "p_y")}
    for key in _JOINT_KEYS:
        for i in range(1, joints + 1):
            names[f"{key}_{i}"] = mapping.column(key, i)
    if not path.is_file():
        raise LogError(f"{path}: no such file")
    header, table = _read_table(path, set(names.values()))
    pose_keys = ("heading", "p_x", "p_y")
    has_pose = any(names[key] in table for key in pose_keys) or bool(
        mapping.explicit & set(pose_keys)
    )
    needed = [key for key in names if key not in pose_keys or has_pose]
    missing = [f"{names[key]} ({key})" for key in needed if names[key] not in table]
    if missing:
        shown = ", ".join(header[:12]) + (" ..." if len(header) > 12 else "")
        raise LogError(
            f"{path}: no column {', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''} "
            f"for the robot's {joints} joints; columns: {shown} (map them with --columns)"
        )

    def channel(key: str, group: str) -> np.ndarray:
        return table[names[key]] * mapping.factor(group)

    stamps = channel("t", "t")
    if stamps.size < 3:
        raise LogError(f"{path}: {stamps.size} row(s); identification needs a time series")
    if not np.all(np.isfinite(stamps)):
        row = int(np.argmax(~np.isfinite(stamps)))
        raise LogError(f"{path}: line {row + 2}, column {names['t']}: not a finite time")
    at = stamps - stamps[0]
    sample_time = grid_step(f"{path}: column {names['t']}", at, max_jitter=max_jitter)
    joint = {
        key: np.column_stack([channel(f"{key}_{i}", key) for i in range(1, joints + 1)])
        for key in _JOINT_KEYS
    }
    heading = position = None
    if has_pose:
        pose = np.column_stack([channel(key, key) for key in pose_keys])
        measured_at = at - mapping.pose_delay
        finite = np.all(np.isfinite(pose), axis=1)
        if finite.sum() < 2:
            raise LogError(f"{path}: the pose columns hold fewer than two finite rows")
        # np.interp needs increasing times; they are (the grid check passed)
        heading = np.interp(at, measured_at[finite], np.unwrap(pose[finite, 0]))
        position = np.column_stack(
            [np.interp(at, measured_at[finite], pose[finite, c]) for c in (1, 2)]
        )
        if mapping.pose_delay:
            eps = 1e-6 * sample_time  # the stamps' round-off, not a sample
            span = measured_at[finite]
            inside = (at >= span[0] - eps) & (at <= span[-1] + eps)
            keep = slice(int(np.argmax(inside)), int(inside.size - np.argmax(inside[::-1])))
            at, heading, position = at[keep], heading[keep], position[keep]
            joint = {key: values[keep] for key, values in joint.items()}
    return checked_log(
        str(path),
        time=np.arange(at.size) * sample_time,
        sample_time=sample_time,
        joint_angles=joint["phi"],
        joint_rates=joint["dphi"],
        heading=heading,
        position=position,
        torques=joint["u"],
        params=params,
        min_duration=min_duration,
    )
