"""What the MCAP and MATLAB exports share: the output-file check, the units, the run's facts."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from uwsnake.io.files import atomic_write
from uwsnake.params import PARAMETER_UNITS
from uwsnake.sim.result import Result

__all__ = [
    "PARAMETER_UNITS",
    "QUANTITY_UNITS",
    "atomic_output",
    "check_output_file",
    "joint_names",
    "run_info",
]


#: Units of the exported time series, by the names both exports use (timeseries.csv's stems).
QUANTITY_UNITS = {
    "t": "s",
    "theta": "rad",
    "p": "m",
    "dtheta": "rad/s",
    "dp": "m/s",
    "heading": "rad",
    "heading_rate": "rad/s",
    "phi": "rad",
    "dphi": "rad/s",
    "u": "N m",
    "phi_ref": "rad",
    "heading_ref": "rad",
    "sample_time": "s",
}


def check_output_file(path: str | os.PathLike) -> Path:
    """Return ``path`` as a Path if a file can be written there, or raise ValueError.

    Parameters
    ----------
    path : str or PathLike
        The output file; its directory must exist (it is not created).

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        If ``path`` is a directory, or its directory is missing, not a directory or not
        writable; the message names the path.
    """
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"output file {str(path)!r} is a directory; valid: a file path")
    parent = path.parent
    if not parent.exists():
        raise ValueError(f"output file {str(path)!r}: directory {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise ValueError(f"output file {str(path)!r}: {str(parent)!r} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"output file {str(path)!r}: directory {str(parent)!r} is not writable")
    return path


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike) -> Iterator[BinaryIO]:
    """Check ``path`` and open it atomically in binary mode (:func:`uwsnake.io.atomic_write`).

    Raises
    ------
    ValueError
        If the file cannot be written (:func:`check_output_file`, or an OSError while
        writing); the message names ``path``. Nothing is left at ``path`` then.
    """
    path = check_output_file(path)
    try:
        with atomic_write(path, "wb") as handle:
            yield handle
    except OSError as error:
        reason = error.strerror or str(error)
        message = reason if str(path) in reason else f"cannot write {str(path)!r}: {reason}"
        raise ValueError(message) from error


def joint_names(n_links: int) -> list[str]:
    """Joint names ``joint_1 .. joint_{n-1}`` (joint i between links i and i + 1, tail first)."""
    return [f"joint_{i}" for i in range(1, n_links)]


def run_info(result: Result) -> dict:
    """The run's facts both exports record: scenario, seed, timing, version (None omitted).

    Returns
    -------
    dict
        ``scenario``, ``description``, ``seed``, ``integrator``, ``substeps``, ``diverged``,
        ``uwsnake_version`` from the metadata (where not None), and ``n_links``,
        ``sample_time`` [s], ``start_time`` [s], ``duration`` [s], ``n_samples``.
    """
    keys = ("scenario", "description", "seed", "integrator", "substeps", "diverged")
    info = {key: result.metadata.get(key) for key in (*keys, "uwsnake_version")}
    info = {key: value for key, value in info.items() if value is not None}
    return info | {
        "n_links": result.n_links,
        "sample_time": float(result.sample_time),
        "start_time": float(result.time[0]),
        "duration": float(result.time[-1] - result.time[0]),
        "n_samples": int(result.time.size),
    }
