"""Checks of what a run directory holds: the types in ``summary.json``, the table against it.

Used by :mod:`uwsnake.io.load`; every failure is a :class:`~uwsnake.io.errors.RunDirectoryError`
naming the file and what is wrong.
"""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import numpy as np

from uwsnake.io.errors import RunDirectoryError
from uwsnake.sim.recorder import read_rows, series_file, spans
from uwsnake.sim.result import WINDOW_ROWS

__all__ = ["check_series", "check_summary", "check_table"]

# the type of every key summarise() writes; None is valid for each (a value not recorded)
_TEXT = ("scenario", "description", "uwsnake_version", "integrator")
_INTEGERS = ("seed", "substeps")


def _kind(value: object) -> str:
    return "null" if value is None else type(value).__name__


def _g(value: float) -> str:
    """A table value as text (10 significant digits, as written)."""
    return f"{float(value):.10g}"


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def check_summary(summary: object, file: Path) -> dict:
    """Check the types of the keys of a ``summary.json`` (unknown keys are left alone).

    Parameters
    ----------
    summary : object
        The parsed JSON.
    file : Path
        The file, for the messages.

    Returns
    -------
    dict
        ``summary``, unchanged.

    Raises
    ------
    RunDirectoryError
        For a summary that is not an object, a key of the wrong type, a sample time that is
        not positive, a negative duration, or a metric that is not a number.
    """
    name = str(file)
    if not isinstance(summary, dict):
        raise RunDirectoryError(f"{name!r} does not hold a JSON object")

    def wrong(key: str, expected: str) -> RunDirectoryError:
        value = summary[key]
        return RunDirectoryError(
            f"{name!r}: {key!r} must be {expected}, not {value!r} ({_kind(value)})"
        )

    for key in _TEXT:
        if summary.get(key) is not None and not isinstance(summary[key], str):
            raise wrong(key, "a string")
    for key in _INTEGERS:
        value = summary.get(key)
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)):
            raise wrong(key, "an integer")
    if summary.get("diverged") is not None and not isinstance(summary["diverged"], bool):
        raise wrong("diverged", "true or false")
    sample_time = summary.get("sample_time")
    if sample_time is not None and not (
        _is_number(sample_time) and sys.float_info.min <= sample_time < math.inf
    ):  # a subnormal period would give more rows than floats can count
        raise wrong("sample_time", "a number > 0, finite and normal [s]")
    duration = summary.get("duration")
    if duration is not None and not (_is_number(duration) and 0 <= duration < math.inf):
        raise wrong("duration", "a number >= 0, finite [s]")
    if sample_time is not None and duration is not None and duration / sample_time > 1e15:
        raise wrong("duration", f"at most 1e15 periods of sample_time={sample_time!r} s")
    if not isinstance(summary.get("parameters"), dict):
        if "parameters" not in summary:
            raise RunDirectoryError(f"{name!r} has no 'parameters' object")
        raise wrong("parameters", "an object")
    derived = summary["parameters"].get("derived")
    if derived is not None and not (
        isinstance(derived, list) and all(isinstance(d, str) for d in derived)
    ):
        raise RunDirectoryError(
            f"{name!r}: 'parameters.derived' must be a list of parameter names, not {derived!r}"
        )
    metrics = summary.get("metrics")
    if metrics is not None:
        if not isinstance(metrics, dict):
            raise wrong("metrics", "an object of numbers")
        for key, value in metrics.items():
            if value is not None and not _is_number(value):
                raise RunDirectoryError(
                    f"{name!r}: metric {key!r} must be a number, not {value!r} ({_kind(value)})"
                )
    return summary


def _indices(names: list[str], prefix: str) -> list[int]:
    pattern = re.compile(rf"{re.escape(prefix)}_([1-9][0-9]*)")
    return sorted(int(m[1]) for m in map(pattern.fullmatch, names) if m is not None)


def _check_columns(names: list[str], n_links: int, csv_name: str, summary_name: str) -> None:
    """The indexed state, joint and torque columns agree with ``n_links``."""
    joints = n_links - 1
    expected = {"theta": n_links, "dtheta": n_links, "phi": joints, "dphi": joints, "u": joints}
    if "phi_ref_1" in names:
        expected["phi_ref"] = joints
    for prefix, count in expected.items():
        found = set(_indices(names, prefix))
        missing = sorted(set(range(1, count + 1)) - found)
        extra = sorted(found - set(range(1, count + 1)))
        if missing or extra:
            detail = []
            if missing:
                detail.append("lacks " + ", ".join(f"{prefix}_{k}" for k in missing[:4]))
            if extra:
                detail.append("has extra " + ", ".join(f"{prefix}_{k}" for k in extra[:4]))
            raise RunDirectoryError(
                f"{csv_name!r} {' and '.join(detail)}: {summary_name!r} says "
                f"n_links={n_links} ({prefix}_1..{prefix}_{count}); do the files belong to "
                "different runs?"
            )


def _check_finite(table: np.ndarray, names: list[str], required: list[str], csv_name: str):
    columns = [names.index(name) for name in required]
    bad = ~np.isfinite(table[:, columns])
    if bad.any():
        row, j = (int(v[0]) for v in np.nonzero(bad))
        raise RunDirectoryError(
            f"{csv_name!r} line {row + 2}: column {required[j]!r} is "
            f"{float(table[row, columns[j]])}; every value of it must be a finite number"
        )


def _check_time(time: np.ndarray, summary: dict, csv_name: str, summary_name: str) -> None:
    """Rows, spacing and span of the time column against the summary's timing."""
    steps = np.diff(time)
    if np.any(steps <= 0):
        row = int(np.argmax(steps <= 0)) + 1
        raise RunDirectoryError(
            f"{csv_name!r} line {row + 2}: t = {_g(time[row])} does not increase "
            f"(previous t = {_g(time[row - 1])})"
        )
    sample_time, duration = summary.get("sample_time"), summary.get("duration")
    # 10 significant digits in the table: each t is rounded by up to 5e-10 |t|
    tolerance = 1e-6 * (sample_time or 0.0) + 4e-9 * float(np.max(np.abs(time)))
    span = float(time[-1] - time[0])
    if sample_time is not None and duration is not None:
        rows = round(duration / sample_time) + 1
        if time.size != rows:
            cut = " (cut short?)" if time.size < rows else ""
            raise RunDirectoryError(
                f"{csv_name!r} has {time.size} rows{cut}, but {summary_name!r} says "
                f"duration={duration!r} s at sample_time={sample_time!r} s, i.e. {rows} rows"
            )
    if duration is not None and abs(span - duration) > tolerance:
        raise RunDirectoryError(
            f"{csv_name!r} spans {_g(span)} s (t = {_g(time[0])} .. {_g(time[-1])}) but "
            f"{summary_name!r} says duration={duration!r} s"
        )
    if sample_time is not None and steps.size:
        worst = int(np.argmax(np.abs(steps - sample_time)))
        if abs(steps[worst] - sample_time) > tolerance:
            raise RunDirectoryError(
                f"{csv_name!r} line {worst + 3}: t advances by {_g(steps[worst])} s, but "
                f"{summary_name!r} says sample_time={sample_time!r} s"
            )


def check_table(
    names: list[str], table: np.ndarray, *, summary: dict, n_links: int, files: tuple[Path, Path]
) -> None:
    """Check ``timeseries.csv`` (``names``, ``table``) against its ``summary.json``.

    Parameters
    ----------
    names : list of str
        The header.
    table : ndarray, shape (N, len(names))
        The values.
    summary : dict
        The checked summary (:func:`check_summary`).
    n_links : int
        The number of links of the summary's parameters.
    files : tuple of Path
        ``(timeseries.csv, summary.json)``, for the messages.

    Raises
    ------
    RunDirectoryError
        If the indexed columns do not match ``n_links``, a required value (time, state,
        heading, joint angle or rate, torque) is not finite, the time does not increase, or
        the row count, span or spacing of the time disagree with the summary's ``duration``
        and ``sample_time``.
    """
    csv_name, summary_name = (str(f) for f in files)
    _check_columns(names, n_links, csv_name, summary_name)
    required = ["t", *(f"theta_{i}" for i in range(1, n_links + 1)), "p_x", "p_y"]
    required += [*(f"dtheta_{i}" for i in range(1, n_links + 1)), "dp_x", "dp_y", "heading"]
    required += [f"{p}_{i}" for p in ("phi", "dphi", "u") for i in range(1, n_links)]
    missing = [name for name in required if name not in names]
    if missing:
        shown = ", ".join(missing[:6]) + (", ..." if len(missing) > 6 else "")
        raise RunDirectoryError(
            f"{csv_name!r} lacks column(s) {shown} (n_links={n_links} in summary.json)"
        )
    _check_finite(table, names, required, csv_name)
    _check_time(table[:, 0], summary, csv_name, summary_name)


def _series_shapes(n_links: int, rows: int) -> dict[str, tuple]:
    """The shape of each array of a run on disk with ``rows`` rows (signals: any width)."""
    k = n_links - 1
    return {
        "time": (rows,),
        "states": (rows, 2 * n_links + 4),
        "torques": (rows, k),
        "joint_references": (rows, k),
        "heading_references": (rows,),
    }


def check_series(
    arrays: dict[str, np.ndarray], summary: dict, *, n_links: int, directory: Path
) -> None:
    """Check the arrays of a run recorded on disk (``timeseries.<name>.npy``) against its summary.

    Parameters
    ----------
    arrays : dict of str to ndarray
        By name (``time``, ``states``, ..., ``signal.<name>``), as opened.
    summary : dict
        The checked summary (:func:`check_summary`).
    n_links : int
        The number of links of the summary's parameters.
    directory : Path
        The run directory, for the messages.

    Raises
    ------
    RunDirectoryError
        If an array is missing or of another shape than ``n_links`` and the row count
        imply, a time, state or torque value is not finite, or the time disagrees with the
        summary's ``duration`` and ``sample_time``.
    """
    summary_name = str(directory / "summary.json")
    for name in ("time", "states", "torques"):
        if name not in arrays:
            raise RunDirectoryError(f"{str(directory / series_file(name))!r} is missing")
    rows = len(arrays["time"])
    if rows == 0:
        raise RunDirectoryError(f"{str(directory / series_file('time'))!r} has no samples")
    for name, array in arrays.items():
        expected = _series_shapes(n_links, rows).get(name)
        if expected is None:  # a logged signal: (rows, k)
            ok = array.ndim == 2 and array.shape[0] == rows
        else:
            ok = array.shape == expected
        if not ok:
            raise RunDirectoryError(
                f"{str(directory / series_file(name))!r} has shape {array.shape}; expected "
                f"{expected or (rows, 'k')} ({rows} rows, n_links={n_links} in {summary_name!r})"
            )
    for name in ("time", "states", "torques"):
        for start, stop in spans(rows, WINDOW_ROWS):
            bad = ~np.isfinite(read_rows(arrays[name], start, stop))
            if bad.any():
                row = start + int(np.nonzero(bad)[0][0])
                raise RunDirectoryError(
                    f"{str(directory / series_file(name))!r} row {row} is not finite; every "
                    "value of it must be a finite number"
                )
    time = np.asarray(arrays["time"])
    _check_time(time, summary, str(directory / series_file("time")), summary_name)
