"""Atomic file writing and the run directory (timeseries.csv, summary.json, scenario.toml)."""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import shutil
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any, BinaryIO, Literal, TextIO, overload

import numpy as np

from uwsnake.io.leftovers import TAG_PATTERN, is_stale, log_leftover, writer_tag
from uwsnake.progress import progress_bar, wants_progress
from uwsnake.sim.result import Result

__all__ = [
    "MAX_SCENARIO_BYTES",
    "atomic_path",
    "atomic_write",
    "ensure_directory",
    "read_regular",
    "remove_stale_temporaries",
    "timeseries_columns",
    "write_json",
    "write_timeseries",
]

#: Rows per chunk of ``timeseries.csv``; a table of more than CSV_PROGRESS_ROWS rows shows a
#: progress bar on a terminal.
CSV_CHUNK_ROWS, CSV_PROGRESS_ROWS = 20_000, 200_000


#: Largest scenario file read [bytes] (the built-in ones take a few kB).
MAX_SCENARIO_BYTES = 16 << 20


def read_regular(path: str | os.PathLike, *, limit: int | None = None) -> bytes:
    """Read the regular file ``path`` whole; a FIFO, a device or a directory is refused.

    Reading a FIFO or a terminal would wait forever for a writer, ``/dev/zero`` would never
    end: the file is opened without blocking and checked to be a regular file first.

    Parameters
    ----------
    path : str or PathLike
        The file.
    limit : int, optional
        Largest size accepted [bytes].

    Returns
    -------
    bytes
        Its content.

    Raises
    ------
    OSError
        If it cannot be opened or read, is not a regular file, or is larger than ``limit``
        (the message says which).
    """
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    with os.fdopen(fd, "rb") as handle:
        status = os.fstat(fd)
        if not stat.S_ISREG(status.st_mode):
            raise OSError(errno.EINVAL, "not a regular file (a FIFO, a device or a directory)")
        if limit is not None and status.st_size > limit:
            raise OSError(errno.EFBIG, f"{status.st_size} bytes, more than the {limit} read")
        return handle.read()


def ensure_directory(path: str | os.PathLike) -> Path:
    """Create ``path`` (and parents) and check that it is writable.

    Parameters
    ----------
    path : str or os.PathLike
        The output directory.

    Returns
    -------
    pathlib.Path
        ``path``, existing and writable.

    Raises
    ------
    ValueError
        If it cannot be created or written, naming the path.
    """
    path = Path(path)
    if path.is_symlink() and not path.exists():
        raise ValueError(
            f"output directory {str(path)!r} is a broken symbolic link (to "
            f"{os.readlink(path)!r}); remove it or give the directory itself"
        )
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ValueError(f"output directory {str(path)!r} cannot be created: {error}") from error
    if not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"output directory {str(path)!r} is not writable")
    return path


def _temporary_name(path: Path) -> re.Pattern:
    """The names :func:`atomic_path` gives its temporary files for ``path``."""
    suffix = re.escape(f".tmp{path.suffix}")
    return re.compile(rf"\.{re.escape(path.name)}\.(?:{TAG_PATTERN}-)?[^.]+{suffix}")


def remove_stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Remove the temporary files of killed writers of ``path`` (see :mod:`uwsnake.io.leftovers`).

    Parameters
    ----------
    path : str or PathLike
        A target file of :func:`atomic_path`.

    Returns
    -------
    list of Path
        The temporary files of ``path`` left in place (their writer may still run); each is
        logged on the ``uwsnake.io`` logger.
    """
    path = Path(path)
    pattern = _temporary_name(path)
    kept: list[Path] = []
    start = f".{path.name}."
    try:
        entries = [e for e in os.scandir(path.parent) if e.name.startswith(start)]
    except OSError:
        return kept
    for entry in entries:
        match = pattern.fullmatch(entry.name)
        if match is None:
            continue
        leftover = Path(entry.path)
        tagged = match if match["pid"] is not None else None
        if is_stale(leftover, tagged):
            with contextlib.suppress(FileNotFoundError):
                if leftover.is_dir() and not leftover.is_symlink():
                    shutil.rmtree(leftover)
                else:
                    leftover.unlink()
        else:
            log_leftover(leftover, tagged)
            kept.append(leftover)
    return kept


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success only.

    For writers that want a file name (ffmpeg, savefig); the temporary file keeps ``path``'s
    suffix, names the writing process (``.<name>.<host>-<pid>-<random>.tmp<suffix>``) and is
    removed if the block raises. The temporary files of killed writers of ``path`` are removed
    first (:func:`remove_stale_temporaries`).

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.

    Yields
    ------
    Path
        The temporary file to write to (renamed onto ``path`` when the block succeeds).

    Raises
    ------
    OSError
        If the directory does not exist or is not writable (the message names ``path``).
    """
    path = Path(path)
    remove_stale_temporaries(path)
    try:
        fd, name = tempfile.mkstemp(
            prefix=f".{path.name}.{writer_tag()}-", suffix=f".tmp{path.suffix}", dir=path.parent
        )
    except OSError as error:
        raise OSError(error.errno, f"cannot write {str(path)!r}: {error.strerror}") from error
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o644)  # mkstemp makes it 0600
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@overload
def atomic_write(
    path: str | os.PathLike, mode: Literal["w"] = "w"
) -> contextlib.AbstractContextManager[TextIO]: ...
@overload
def atomic_write(
    path: str | os.PathLike, mode: Literal["wb"]
) -> contextlib.AbstractContextManager[BinaryIO]: ...
def atomic_write(
    path: str | os.PathLike, mode: str = "w"
) -> contextlib.AbstractContextManager[IO[Any]]:
    """Open a temporary file beside ``path``; rename it onto ``path`` only on success.

    Parameters
    ----------
    path : str or PathLike
        Final file path.
    mode : {"w", "wb"}
        Text (UTF-8, newlines as written) or binary.

    Returns
    -------
    context manager
        Yields the open file object; on leaving the block without an error the file is
        flushed, synced and renamed onto ``path`` (:func:`atomic_path`).
    """
    return _atomic_file(path, mode)


@contextlib.contextmanager
def _atomic_file(path: str | os.PathLike, mode: str) -> Iterator[IO[Any]]:
    """The context manager of :func:`atomic_write`."""
    encoding, newline = (None, None) if "b" in mode else ("utf-8", "")
    with (
        atomic_path(path) as tmp,
        open(tmp, mode, encoding=encoding, newline=newline) as handle,
    ):
        yield handle
        handle.flush()
        os.fsync(handle.fileno())


def write_json(path: str | os.PathLike, data: dict) -> None:
    """Write ``data`` as indented JSON atomically (NaN and inf become null).

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (replaced whole).
    data : dict
        JSON-serialisable content (numpy scalars and arrays are converted).
    """
    with atomic_write(path) as handle:
        json.dump(_jsonable(data), handle, indent=2, sort_keys=False, allow_nan=False)
        handle.write("\n")


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def timeseries_columns(result: Result) -> tuple[list[str], np.ndarray]:
    """Return the column names and the (N, columns) table of ``timeseries.csv``.

    Columns: ``t``, ``theta_1..theta_n``, ``p_x``, ``p_y``, ``dtheta_1..dtheta_n``, ``dp_x``,
    ``dp_y``, ``heading``, ``phi_1..phi_{n-1}``, ``dphi_1..``, ``u_1..u_{n-1}``,
    ``phi_ref_1..`` and ``heading_ref`` where references exist, then every logged signal
    ``<name>_<k>`` (``<name>`` when it is a scalar).

    Parameters
    ----------
    result : ~uwsnake.sim.result.Result
        The run (or a window of it).

    Returns
    -------
    names : list of str
        The column names.
    table : numpy.ndarray
        The values, shape (N, len(names)).
    """
    n = result.n_links
    joints = range(1, n)
    names = ["t", *(f"theta_{i}" for i in range(1, n + 1)), "p_x", "p_y"]
    names += [*(f"dtheta_{i}" for i in range(1, n + 1)), "dp_x", "dp_y", "heading"]
    names += [f"phi_{i}" for i in joints] + [f"dphi_{i}" for i in joints]
    names += [f"u_{i}" for i in joints]
    blocks = [
        result.time[:, None],
        result.states,
        result.heading[:, None],
        result.joint_angles,
        result.joint_rates,
        result.torques,
    ]
    if result.joint_references is not None:
        names += [f"phi_ref_{i}" for i in joints]
        blocks.append(result.joint_references)
    if result.heading_references is not None:
        names.append("heading_ref")
        blocks.append(result.heading_references[:, None])
    for name, values in result.signals.items():
        values = values.reshape(len(result.time), -1)
        if values.shape[1] == 1:
            names.append(name)
        else:
            names += [f"{name}_{k}" for k in range(1, values.shape[1] + 1)]
        blocks.append(values)
    return names, np.hstack(blocks)


def write_timeseries(path: str | os.PathLike, result: Result) -> None:
    """Write ``timeseries.csv`` (header row, one row per sample, 10 significant digits).

    Every value is C's ``%.10g``, formatted in compiled code (:func:`uwsnake.io.csv_text.csv_rows`:
    the bytes ``numpy.savetxt(fmt="%.10g")`` writes, several times faster).

    The rows are built and written a window at a time (:meth:`Result.windows`), so a run
    recorded on disk is not read into memory whole.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (replaced whole).
    result : ~uwsnake.sim.result.Result
        The run; the columns are those of :func:`timeseries_columns`.
    """
    rows = len(result.time)
    from uwsnake.io.csv_text import csv_rows  # numba: not for a process that only draws

    show = wants_progress(None, rows, threshold=CSV_PROGRESS_ROWS)
    with atomic_write(path, "wb") as handle, progress_bar(rows, unit="row", show=show) as bar:
        for start, part in result.windows():
            names, table = timeseries_columns(part)
            if start == 0:
                handle.write((",".join(names) + "\n").encode())
            for begin in range(0, len(table), CSV_CHUNK_ROWS):
                chunk = table[begin : begin + CSV_CHUNK_ROWS]
                handle.write(csv_rows(chunk))  # the bytes of np.savetxt(fmt="%.10g")
                bar.update(len(chunk))
