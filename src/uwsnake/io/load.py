"""Load a run directory (``timeseries.csv`` + ``summary.json``) back into a :class:`Result`.

A run recorded on disk (``timeseries.<name>.npy`` instead of ``timeseries.csv``,
docs/long-runs.md) loads as a Result of read-only memory maps, each file checked against
``manifest.json`` (which such a run always has) before it is opened.

The inverse of :func:`uwsnake.io.rundir.write_run`: the states, torques, references and logged
signals come from ``timeseries.csv`` (written with 10 significant digits, so values agree to
about ``1e-9`` relative), the parameters, the sample time and the metadata from
``summary.json``. ``scenario.toml``, when present, supplies the transient of the metrics.

What is read is checked: each file against ``manifest.json`` (size and SHA-256, when the
directory has one: directories written before uwsnake wrote manifests have none), the types
in ``summary.json`` and the table against the summary (number of links, rows, span and
spacing of the time, finite values where they are required)
(:mod:`uwsnake.io.consistency`). Files the manifest does not list and that the loaders do not
read (an animation, a report) are ignored.
"""

from __future__ import annotations

import dataclasses
import io
import json
import os
import re
import tomllib
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from uwsnake.io.consistency import check_series, check_summary, check_table
from uwsnake.io.errors import RunDirectoryError
from uwsnake.io.manifest import read_manifest, read_verified, verify
from uwsnake.io.replace import sibling_pattern
from uwsnake.params import SnakeParams
from uwsnake.sim.recorder import SERIES_PREFIX, open_series, series_name
from uwsnake.sim.result import Result

__all__ = ["RunDirectoryError", "load_run", "load_summary"]

_SIGNAL_COLUMN = re.compile(r"^(?P<name>.+)_(?P<index>[1-9][0-9]*)$")


def _run_dir(path: str | os.PathLike) -> Path:
    path = Path(path)
    if not path.exists():
        hint = ""
        with_old = sibling_pattern(Path(os.path.abspath(path)), "old")
        if path.parent.is_dir() and any(with_old.fullmatch(p.name) for p in path.parent.iterdir()):
            hint = (
                f"; a write into it was interrupted and the previous run is in the hidden "
                f"directory .{path.name}.old-*, which the next write into {str(path)!r} "
                "restores first"
            )
        raise RunDirectoryError(f"run directory {str(path)!r} does not exist{hint}")
    if not path.is_dir():
        raise RunDirectoryError(f"run directory {str(path)!r} is not a directory")
    return path


def _text(file: Path, data: bytes) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise RunDirectoryError(
            f"{str(file)!r} is not UTF-8 text (byte {data[error.start]:#04x} at offset "
            f"{error.start})"
        ) from None


def _read(directory: Path, name: str, manifest: dict | None) -> str:
    """The text of the run file ``name``, checked against the manifest."""
    file = directory / name
    try:
        data = read_verified(directory, name, manifest=manifest)
    except FileNotFoundError:
        raise RunDirectoryError(
            f"{str(file)!r} is missing (not a uwsnake run directory?)"
        ) from None
    except IsADirectoryError:
        raise RunDirectoryError(f"{str(file)!r} is a directory, not a file") from None
    return _text(file, data)


def _summary(directory: Path, manifest: dict | None) -> dict:
    file = directory / "summary.json"
    try:
        summary = json.loads(_read(directory, "summary.json", manifest))
    except json.JSONDecodeError as error:
        raise RunDirectoryError(f"{str(file)!r} is not valid JSON: {error}") from error
    return check_summary(summary, file)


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
        If the directory or the file is missing, differs from ``manifest.json``, is not UTF-8
        JSON, or holds a value of the wrong type (:func:`uwsnake.io.consistency.check_summary`);
        the message names the path.
    """
    directory = _run_dir(path)
    return _summary(directory, read_manifest(directory))


def params_from_record(summary: dict, file: Path) -> SnakeParams:
    """The robot a recording describes: ``summary["parameters"]``, checked, naming ``file``."""
    raw = summary.get("parameters")
    if not isinstance(raw, dict):
        raise RunDirectoryError(f"{str(file)!r} has no 'parameters' object")
    derived = set(raw.get("derived") or ())
    names = {f.name for f in dataclasses.fields(SnakeParams) if f.init}
    unknown = sorted(set(raw) - names - {"derived"})
    if unknown:
        raise RunDirectoryError(f"{str(file)!r}: unknown parameters {unknown}")
    # derived coefficients are passed as None so that SnakeParams derives (and marks) them
    # JSON values: their types are SnakeParams' to check (a TypeError becomes the error below)
    values: dict[str, Any] = {
        k: (None if k in derived else v) for k, v in raw.items() if k != "derived"
    }
    if "current" in values and values["current"] is not None:
        if not isinstance(values["current"], list):
            raise RunDirectoryError(
                f"{str(file)!r}: 'parameters.current' must be a list [V_x, V_y] [m/s], "
                f"not {values['current']!r}"
            )
        values["current"] = tuple(values["current"])
    try:
        return SnakeParams(**values)
    except (TypeError, ValueError) as error:
        raise RunDirectoryError(f"{str(file)!r}: invalid parameters: {error}") from error


def _read_table(directory: Path, manifest: dict | None) -> tuple[list[str], np.ndarray]:
    file = directory / "timeseries.csv"
    header, _, body = _read(directory, "timeseries.csv", manifest).partition("\n")
    header = header.strip()
    names = header.split(",") if header else []
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "input contained no data"
            table = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2)
    except ValueError:  # numpy's message gives advice (usecols) that is not ours: say where
        raise RunDirectoryError(
            f"{str(file)!r} is not a numeric CSV table: {_table_problem(names, body)}"
        ) from None
    if not names or names[0] != "t":
        raise RunDirectoryError(f"{str(file)!r}: the header must start with column 't'")
    if len(set(names)) != len(names):
        raise RunDirectoryError(f"{str(file)!r}: duplicate column names in the header")
    if table.size == 0:
        raise RunDirectoryError(f"{str(file)!r} has no samples")
    if table.shape[1] != len(names):
        raise RunDirectoryError(
            f"{str(file)!r}: {table.shape[1]} values per row but {len(names)} column names"
        )
    return names, table


def _table_problem(names: list[str], body: str) -> str:
    """Where the CSV ``body`` (below the header ``names``) stops being a table of numbers."""
    width = None
    for number, line in enumerate(body.splitlines(), start=2):
        if not line.strip():
            continue
        cells = line.split(",")
        width = len(cells) if width is None else width
        if len(cells) != width:
            return f"line {number} has {len(cells)} values, the lines above {width}"
        for column, cell in enumerate(cells):
            try:
                float(cell)
            except ValueError:
                name = names[column] if column < len(names) else f"number {column + 1}"
                return f"line {number}, column {name!r}: {_short(cell)} is not a number"
    return "it cannot be read as numbers"


def _short(text: str) -> str:
    return repr(text) if len(text) <= 40 else repr(text[:37] + "...")


def _transient(directory: Path, manifest: dict | None, transient: float | None) -> float | None:
    """The transient of ``scenario.toml`` if there is one, else ``transient``."""
    file = directory / "scenario.toml"
    listed = manifest is not None and "scenario.toml" in manifest["files"]
    if not listed and not file.is_file():
        return transient
    try:
        scenario = tomllib.loads(_read(directory, "scenario.toml", manifest))
    except tomllib.TOMLDecodeError as error:
        raise RunDirectoryError(f"{str(file)!r} is not valid TOML: {error}") from error
    simulation = scenario.get("simulation", {})
    if not isinstance(simulation, dict):
        raise RunDirectoryError(f"{str(file)!r}: 'simulation' must be a table")
    value = simulation.get("transient", transient)
    if value is not None and (isinstance(value, bool) or not isinstance(value, int | float)):
        raise RunDirectoryError(
            f"{str(file)!r}: 'simulation.transient' must be a number [s], not {value!r}"
        )
    return value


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


def _series_names(directory: Path, manifest: dict | None) -> list[str]:
    """The ``timeseries.<name>.npy`` files of a run recorded on disk (none: a CSV run)."""
    listed = manifest["files"] if manifest is not None else {}
    if "timeseries.csv" in listed or (directory / "timeseries.csv").exists():
        return []
    found = {p.name for p in directory.glob(f"{SERIES_PREFIX}*.npy")}
    found |= {name for name in listed if series_name(name) is not None}
    return sorted(found)


def _read_series(directory: Path, manifest: dict | None, names: list[str]) -> dict:
    """The arrays of a run on disk by name, each file verified against the manifest first."""
    if manifest is None:
        raise RunDirectoryError(
            f"{str(directory)!r} holds {names[0]} but no manifest.json: a run recorded on "
            "disk is complete only with its manifest"
        )
    arrays = {}
    for file in names:
        verify(directory, {"files": {file: _listed(directory, manifest, file)}})
        try:
            arrays[series_name(file)] = open_series(directory / file)
        except ValueError as error:
            raise RunDirectoryError(str(error)) from None
    return arrays


def _listed(directory: Path, manifest: dict, name: str) -> dict:
    entry = manifest["files"].get(name)
    if entry is None:
        raise RunDirectoryError(
            f"{str(directory / name)!r} is not listed in manifest.json: the directory mixes "
            "files of different runs, or the file was added after the run was written"
        )
    return entry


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
        A :class:`ValueError` naming the missing directory, file or column, the file that
        differs from ``manifest.json``, or the inconsistency found.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
    >>> from uwsnake.control import JointPD
    >>> from uwsnake.io.load import load_run
    >>> from uwsnake.io.rundir import write_run
    >>> model = FullModel(SnakeParams.paper())
    >>> result = simulate(model, JointPD(9, 0.01), LateralUndulation(8), duration=0.5)
    >>> run_dir = pathlib.Path(tempfile.mkdtemp()) / "run"
    >>> summary = write_run(result, run_dir, plots=False)
    >>> again = load_run(run_dir)  # timeseries.csv holds 10 significant digits
    >>> bool(np.allclose(again.states, result.states, rtol=1e-9, atol=1e-12))
    True
    """
    directory = _run_dir(path)
    manifest = read_manifest(directory)
    summary = _summary(directory, manifest)
    summary_file = directory / "summary.json"
    params = params_from_record(summary, summary_file)
    series = _series_names(directory, manifest)
    if series:
        arrays = _read_series(directory, manifest, series)
        check_series(arrays, summary, n_links=params.n_links, directory=directory)
        signals = {
            name.removeprefix("signal."): arrays.pop(name)
            for name in list(arrays)
            if name.startswith("signal.")
        }
        order = summary.get("signals")  # as written (write_run); else by name
        order = order if isinstance(order, list) and set(order) == set(signals) else signals
        arrays["signals"] = {name: signals[name] for name in order}
    else:
        arrays = _csv_arrays(directory, manifest, summary, params.n_links)
    time = arrays["time"]
    sample_time = summary.get("sample_time")
    if sample_time is None:
        if time.size < 2:
            raise RunDirectoryError(f"{str(summary_file)!r} has no 'sample_time'")
        sample_time = float(np.median(np.diff(time)))

    transient = _transient(directory, manifest, (summary.get("metrics") or {}).get("transient"))
    if manifest is not None:
        skip = ("summary.json", "timeseries.csv", "scenario.toml", *series)
        verify(directory, manifest, skip=skip)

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
        states=arrays["states"],
        torques=arrays["torques"],
        joint_references=arrays.get("joint_references"),
        heading_references=arrays.get("heading_references"),
        signals=arrays["signals"],
        params=params,
        sample_time=float(sample_time),
        metadata=metadata,
    )


def _csv_arrays(directory: Path, manifest: dict | None, summary: dict, n: int) -> dict:
    """The arrays of ``timeseries.csv``, checked (:func:`check_table`), by Result field."""
    csv_file, summary_file = directory / "timeseries.csv", directory / "summary.json"
    names, table = _read_table(directory, manifest)
    check_table(names, table, summary=summary, n_links=n, files=(csv_file, summary_file))
    column = {name: j for j, name in enumerate(names)}

    def take(wanted: list[str]) -> np.ndarray:
        missing = [name for name in wanted if name not in column]
        if missing:
            shown = ", ".join(missing[:6]) + (", ..." if len(missing) > 6 else "")
            raise RunDirectoryError(
                f"{str(csv_file)!r} lacks column(s) {shown} (n_links={n} in summary.json)"
            )
        return table[:, [column[name] for name in wanted]]

    links, joints = range(1, n + 1), range(1, n)
    state_names = [f"theta_{i}" for i in links] + ["p_x", "p_y"]
    state_names += [f"dtheta_{i}" for i in links] + ["dp_x", "dp_y"]
    arrays: dict[str, np.ndarray | dict[str, np.ndarray]] = {
        "time": table[:, 0].copy(),
        "states": take(state_names),
    }
    arrays["torques"] = take([f"u_{i}" for i in joints])
    known = {"t", "heading", *state_names}
    known |= {f"{prefix}_{i}" for prefix in ("phi", "dphi", "u") for i in joints}
    if "phi_ref_1" in column:
        arrays["joint_references"] = take([f"phi_ref_{i}" for i in joints])
        known |= {f"phi_ref_{i}" for i in joints}
    if "heading_ref" in column:
        arrays["heading_references"] = take(["heading_ref"])[:, 0]
        known.add("heading_ref")
    arrays["signals"] = {
        name: take(columns)
        for name, columns in _group_signals([c for c in names if c not in known])
    }
    return arrays
