"""Load a run directory (``timeseries.csv`` + ``summary.json``) back into a :class:`Result`.

The inverse of :func:`uwsnake.io.rundir.write_run`: the states, torques, references and logged
signals come from ``timeseries.csv`` (written with 10 significant digits, so values agree to
about ``1e-9`` relative), the parameters, the sample time and the metadata from
``summary.json``. ``scenario.toml``, when present, supplies the transient of the metrics.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import tomllib
from pathlib import Path

import numpy as np

from uwsnake.params import SnakeParams
from uwsnake.sim.result import Result

__all__ = ["RunDirectoryError", "load_run", "load_summary"]

_SIGNAL_COLUMN = re.compile(r"^(?P<name>.+)_(?P<index>[1-9][0-9]*)$")


class RunDirectoryError(ValueError):
    """A run directory is missing, incomplete or inconsistent (the message names the file)."""


def _run_dir(path: str | os.PathLike) -> Path:
    path = Path(path)
    if not path.exists():
        raise RunDirectoryError(f"run directory {str(path)!r} does not exist")
    if not path.is_dir():
        raise RunDirectoryError(f"run directory {str(path)!r} is not a directory")
    return path


def load_summary(path: str | os.PathLike) -> dict:
    """Read ``summary.json`` of the run directory ``path``.

    Parameters
    ----------
    path : str or PathLike
        The run directory.

    Returns
    -------
    dict
        The summary as written by :func:`uwsnake.io.rundir.summarise`.

    Raises
    ------
    RunDirectoryError
        If the directory or the file is missing or the file is not a JSON object; the
        message names the path.
    """
    file = _run_dir(path) / "summary.json"
    try:
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RunDirectoryError(
            f"{str(file)!r} is missing (not a uwsnake run directory?)"
        ) from None
    except OSError as error:
        raise RunDirectoryError(f"{str(file)!r} cannot be read: {error}") from error
    try:
        summary = json.loads(text)
    except json.JSONDecodeError as error:
        raise RunDirectoryError(f"{str(file)!r} is not valid JSON: {error}") from error
    if not isinstance(summary, dict):
        raise RunDirectoryError(f"{str(file)!r} does not hold a JSON object")
    return summary


def _params(summary: dict, file: Path) -> SnakeParams:
    raw = summary.get("parameters")
    if not isinstance(raw, dict):
        raise RunDirectoryError(f"{str(file)!r} has no 'parameters' object")
    derived = set(raw.get("derived") or ())
    names = {f.name for f in dataclasses.fields(SnakeParams) if f.init}
    unknown = sorted(set(raw) - names - {"derived"})
    if unknown:
        raise RunDirectoryError(f"{str(file)!r}: unknown parameters {unknown}")
    # derived coefficients are passed as None so that SnakeParams derives (and marks) them
    values = {k: (None if k in derived else v) for k, v in raw.items() if k != "derived"}
    if "current" in values and values["current"] is not None:
        values["current"] = tuple(values["current"])
    try:
        return SnakeParams(**values)
    except (TypeError, ValueError) as error:
        raise RunDirectoryError(f"{str(file)!r}: invalid parameters: {error}") from error


def _read_table(file: Path) -> tuple[list[str], np.ndarray]:
    try:
        with open(file, encoding="utf-8") as handle:
            header = handle.readline().strip()
            table = np.loadtxt(handle, delimiter=",", ndmin=2)
    except FileNotFoundError:
        raise RunDirectoryError(
            f"{str(file)!r} is missing (not a uwsnake run directory?)"
        ) from None
    except ValueError as error:
        raise RunDirectoryError(f"{str(file)!r} is not a numeric CSV table: {error}") from error
    names = header.split(",") if header else []
    if not names or names[0] != "t":
        raise RunDirectoryError(f"{str(file)!r}: the header must start with column 't'")
    if len(set(names)) != len(names):
        raise RunDirectoryError(f"{str(file)!r}: duplicate column names in the header")
    if table.shape[0] == 0:
        raise RunDirectoryError(f"{str(file)!r} has no samples")
    if table.shape[1] != len(names):
        raise RunDirectoryError(
            f"{str(file)!r}: {table.shape[1]} values per row but {len(names)} column names"
        )
    return names, table


def _group_signals(names: list[str]) -> list[tuple[str, list[str]]]:
    """Group ``<name>_1 .. <name>_k`` (k >= 2) into one signal; other columns are scalars."""
    groups: list[tuple[str, list[str]]] = []
    i = 0
    while i < len(names):
        match = _SIGNAL_COLUMN.match(names[i])
        if match and match["index"] == "1":
            stem, k = match["name"], 1
            while i + k < len(names) and names[i + k] == f"{stem}_{k + 1}":
                k += 1
            if k >= 2:
                groups.append((stem, names[i : i + k]))
                i += k
                continue
        groups.append((names[i], [names[i]]))
        i += 1
    return groups


def load_run(path: str | os.PathLike) -> Result:
    """Rebuild the :class:`Result` of a run directory.

    Parameters
    ----------
    path : str or PathLike
        Directory written by :func:`uwsnake.io.rundir.write_run` (or ``uwsnake run``).

    Returns
    -------
    Result
        Time, states, torques, joint and heading references (where written), every logged
        signal (as an ``(N, k)`` array; a one-column signal as ``(N, 1)``), the parameters,
        the sample time, and metadata ``scenario``, ``description``, ``seed``, ``integrator``,
        ``substeps``, ``diverged``, ``transient``, ``uwsnake_version`` and ``run_dir``.

    Raises
    ------
    RunDirectoryError
        A :class:`ValueError` naming the missing directory, file or column, or the
        inconsistency found.
    """
    directory = _run_dir(path)
    summary = load_summary(directory)
    summary_file = directory / "summary.json"
    params = _params(summary, summary_file)
    csv_file = directory / "timeseries.csv"
    names, table = _read_table(csv_file)
    column = {name: j for j, name in enumerate(names)}
    n = params.n_links

    def take(wanted: list[str]) -> np.ndarray:
        missing = [name for name in wanted if name not in column]
        if missing:
            shown = ", ".join(missing[:6]) + (", ..." if len(missing) > 6 else "")
            raise RunDirectoryError(
                f"{str(csv_file)!r} lacks column(s) {shown} (n_links={n} in summary.json)"
            )
        return table[:, [column[name] for name in wanted]]

    links = range(1, n + 1)
    joints = range(1, n)
    state_names = [f"theta_{i}" for i in links] + ["p_x", "p_y"]
    state_names += [f"dtheta_{i}" for i in links] + ["dp_x", "dp_y"]
    time = table[:, 0].copy()
    states = take(state_names)
    torques = take([f"u_{i}" for i in joints])
    joint_refs = take([f"phi_ref_{i}" for i in joints]) if "phi_ref_1" in column else None
    heading_refs = take(["heading_ref"])[:, 0] if "heading_ref" in column else None

    known = {"t", "heading", *state_names}
    known |= {f"{prefix}_{i}" for prefix in ("phi", "dphi", "u") for i in joints}
    if joint_refs is not None:
        known |= {f"phi_ref_{i}" for i in joints}
    if heading_refs is not None:
        known.add("heading_ref")
    signals = {
        name: take(columns)
        for name, columns in _group_signals([c for c in names if c not in known])
    }

    sample_time = summary.get("sample_time")
    if sample_time is None:
        if time.size < 2:
            raise RunDirectoryError(f"{str(summary_file)!r} has no 'sample_time'")
        sample_time = float(np.median(np.diff(time)))

    transient = summary.get("metrics", {}).get("transient")
    scenario_file = directory / "scenario.toml"
    if scenario_file.is_file():
        try:
            scenario = tomllib.loads(scenario_file.read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError) as error:
            raise RunDirectoryError(f"{str(scenario_file)!r} cannot be read: {error}") from error
        transient = scenario.get("simulation", {}).get("transient", transient)

    metadata = {
        key: summary.get(key)
        for key in ("scenario", "description", "seed", "integrator", "substeps", "diverged")
    }
    metadata |= {
        "transient": 2.0 if transient is None else float(transient),
        "uwsnake_version": summary.get("uwsnake_version"),
        "run_dir": str(directory),
    }
    return Result(
        time=time,
        states=states,
        torques=torques,
        joint_references=joint_refs,
        heading_references=heading_refs,
        signals=signals,
        params=params,
        sample_time=float(sample_time),
        metadata=metadata,
    )
