"""Where the rows of a run go: arrays in memory (the default) or ``.npy`` files on disk.

The executors write a run chunk by chunk into a *store* under names (``time``, ``states``,
``torques``, ``joint_references``, ``heading_references``, ``signal.<name>``) and get the
arrays back from its ``finish(rows)``:

- :class:`MemoryStore` preallocates every array (``simulate(...)``, sweeps, the benchmark);
- :class:`DiskStore` appends each chunk to ``timeseries.<name>.npy`` in a directory (the
  run directory being written, for ``uwsnake run``) and gives read-only memory maps back.
  Appended pages sit in the page cache, not in the process, so the resident memory of a
  long run stays bounded by one chunk; readers take rows with :func:`read_rows`, which
  reads the file instead of mapping it.

The ``.npy`` files are the standard format (``numpy.load`` reads them); the header is padded
to :data:`HEADER_BYTES` so that it can be rewritten in place when a run stops early.
"""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np

__all__ = [
    "HEADER_BYTES",
    "RowStore",
    "SERIES_PREFIX",
    "DiskStore",
    "MemoryStore",
    "open_series",
    "read_rows",
    "series_file",
    "series_name",
    "spans",
]

#: Prefix of the array files of a run recorded on disk: ``timeseries.<name>.npy``.
SERIES_PREFIX = "timeseries."
#: Size of every ``.npy`` header written here (magic, version, length and padded dict).
HEADER_BYTES = 128
_MAGIC = b"\x93NUMPY\x01\x00"
_NAME = re.compile(r"[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)?")


def series_file(name: str) -> str:
    """The file name of the recorded array ``name``: ``timeseries.<name>.npy``.

    Parameters
    ----------
    name : str
        The array's name, e.g. ``"states"`` or ``"signal.sigma_hat_m"``.

    Returns
    -------
    str
        ``timeseries.<name>.npy``.

    Raises
    ------
    ValueError
        If ``name`` is not letters, digits and ``_`` (with one optional ``.`` part).
    """
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise ValueError(
            f"recorded array name={name!r} is not valid; valid: letters, digits and '_', "
            "with one optional '.part' (e.g. 'signal.sigma_hat_m')"
        )
    return f"{SERIES_PREFIX}{name}.npy"


def series_name(file: str) -> str | None:
    """The array name of a file called ``timeseries.<name>.npy``, or None for any other file.

    Parameters
    ----------
    file : str
        A file name (no directory).

    Returns
    -------
    str or None
        ``<name>``, or None.
    """
    if file.startswith(SERIES_PREFIX) and file.endswith(".npy"):
        return file[len(SERIES_PREFIX) : -len(".npy")]
    return None


def spans(rows: int, size: int) -> Iterator[tuple[int, int]]:
    """The half-open row ranges ``(start, stop)`` of ``rows`` rows in pieces of ``size``.

    Parameters
    ----------
    rows : int
        Number of rows.
    size : int
        Rows per piece (the last piece may be shorter).

    Yields
    ------
    tuple of int
        ``(start, stop)`` of one piece.
    """
    for start in range(0, rows, size):
        yield start, min(start + size, rows)


def _header(shape: tuple[int, ...]) -> bytes:
    """A version 1.0 ``.npy`` header of float64 C-order ``shape``, :data:`HEADER_BYTES` long."""
    text = f"{{'descr': '<f8', 'fortran_order': False, 'shape': {shape!r}, }}"
    room = HEADER_BYTES - len(_MAGIC) - 2
    if len(text) + 1 > room:
        raise ValueError(f"shape={shape} does not fit an .npy header of {HEADER_BYTES} bytes")
    body = text.ljust(room - 1).encode("latin1") + b"\n"
    return _MAGIC + room.to_bytes(2, "little") + body


def read_rows(array: np.ndarray, start: int, stop: int) -> np.ndarray:
    """Rows ``start..stop - 1`` of ``array`` as an array in memory.

    A memory map opened by :class:`DiskStore` (or ``numpy.load(..., mmap_mode="r")``) is
    read from its file, so that its pages are not kept resident; anything else is sliced.

    Parameters
    ----------
    array : ndarray or memory map
        The recorded array.
    start, stop : int
        The half-open row range.

    Returns
    -------
    ndarray
        The rows, shape (stop - start, ...) (fewer if ``array`` ends before ``stop``).
    """
    if not isinstance(array, np.memmap) or array.filename is None or array.base is None:
        return array[start:stop]
    stop = min(stop, len(array))
    width = int(np.prod(array.shape[1:], dtype=np.int64))
    count = max(0, stop - start) * width
    with open(array.filename, "rb") as handle:
        handle.seek(array.offset + start * width * array.itemsize)
        values = np.fromfile(handle, dtype=array.dtype, count=count)
    if values.size != count:
        raise ValueError(f"{array.filename!r} ends before row {stop} (truncated?)")
    return values.reshape((max(0, stop - start), *array.shape[1:]))


class MemoryStore:
    """Every recorded array preallocated in memory.

    Parameters
    ----------
    rows : int
        The rows of the run.
    """

    streamed = False

    def __init__(self, rows: int) -> None:
        self.rows = rows
        self._arrays: dict[str, np.ndarray] = {}

    def write(self, name: str, start: int, values: np.ndarray) -> None:
        """Put ``values`` (rows, ...) at rows ``start..`` of the array ``name``.

        Parameters
        ----------
        name : str
            The array's name.
        start : int
            Its first row to write.
        values : ndarray, shape (rows, ...)
            The rows.
        """
        array = self._arrays.get(name)
        if array is None:  # NaN where nothing is written (not filled twice: a run is large)
            array = self._arrays[name] = np.empty((self.rows, *np.shape(values)[1:]))
            array[:start] = np.nan
            array[start + len(values) :] = np.nan
        array[start : start + len(values)] = values

    def finish(self, rows: int) -> dict[str, np.ndarray]:
        """The arrays, each cut to its first ``rows`` rows.

        Parameters
        ----------
        rows : int
            The number of rows the run recorded.

        Returns
        -------
        dict of str to ndarray
            Each array's name to its first ``rows`` rows (views).
        """
        return {name: array[:rows] for name, array in self._arrays.items()}

    def close(self) -> None:
        """Nothing to release."""


class DiskStore:
    """Every recorded array an ``.npy`` file in ``directory``, written chunk by chunk.

    Rows of an array must come in order (each :meth:`write` continues where the last one
    stopped); an array that starts late (a post-processed signal) begins at row 0.

    Parameters
    ----------
    directory : str or Path
        An existing directory (the partial run directory).
    rows : int
        The rows of the run (at most; :meth:`finish` cuts the files to the rows written).
    """

    streamed = True

    def __init__(self, directory: str | os.PathLike[str], rows: int) -> None:
        self.directory = Path(directory)
        self.rows = rows
        self._files: dict[
            str, tuple[Any, tuple[int, ...], int]
        ] = {}  # name -> (handle, width shape, rows written)

    def write(self, name: str, start: int, values: np.ndarray) -> None:
        """Append ``values`` (rows, ...) to the array ``name``; ``start`` must continue it.

        Parameters
        ----------
        name : str
            The array's name.
        start : int
            Its first row to write.
        values : ndarray, shape (rows, ...)
            The rows.

        Raises
        ------
        ValueError
            If ``start`` is not the next row of ``name`` or the row shape changes.
        """
        values = np.ascontiguousarray(values, dtype="<f8")
        entry = self._files.get(name)
        path = self.directory / series_file(name)
        try:
            if entry is None:
                handle = open(path, "wb")  # noqa: SIM115 (kept open)
                self._files[name] = entry = (handle, values.shape[1:], 0)
                handle.write(_header((0, *values.shape[1:])))
            handle, shape, written = entry
            if start != written or values.shape[1:] != shape:
                raise ValueError(
                    f"array {name!r}: rows from {start} of shape {values.shape[1:]}; expected "
                    f"row {written} of shape {shape} (a disk store is written in order)"
                )
            handle.write(values.tobytes())
        except OSError as error:  # a full disk, a file-size limit: say which file
            raise OSError(
                error.errno, f"cannot record the run in {str(path)!r}: {error.strerror}"
            ) from None
        self._files[name] = (handle, shape, written + len(values))

    def finish(self, rows: int) -> dict[str, np.ndarray]:
        """Close every file cut to ``rows`` rows; return them as read-only memory maps.

        Parameters
        ----------
        rows : int
            The number of rows the run recorded.

        Returns
        -------
        dict of str to numpy.memmap
            Each array's name to its file, opened by :func:`open_series`.

        Raises
        ------
        ValueError
            If an array has fewer than ``rows`` rows.
        """
        arrays: dict[str, np.ndarray] = {}
        for name, (handle, shape, written) in self._files.items():
            if written < rows:
                raise ValueError(f"array {name!r} has {written} rows; the run has {rows}")
            width = int(np.prod(shape, dtype=np.int64))
            try:
                handle.truncate(HEADER_BYTES + rows * width * 8)
                handle.seek(0)
                handle.write(_header((rows, *shape)))
                handle.flush()
                os.fsync(handle.fileno())
                handle.close()
            except OSError as error:  # a full disk, a file-size limit: say which file
                raise OSError(
                    error.errno,
                    f"cannot record the run in {str(self.directory / series_file(name))!r}: "
                    f"{error.strerror}",
                ) from None
            arrays[name] = open_series(self.directory / series_file(name))
        self._files.clear()
        return arrays

    def close(self) -> None:
        """Close the files still open (a run that stopped; its directory is removed)."""
        for handle, _shape, _written in self._files.values():
            with contextlib.suppress(OSError):
                handle.close()
        self._files.clear()


def open_series(path: str | os.PathLike[str]) -> np.ndarray:
    """Open a recorded ``.npy`` array read-only (a memory map; an empty array is read).

    Parameters
    ----------
    path : str or Path
        The ``.npy`` file.

    Returns
    -------
    numpy.memmap or ndarray
        The array, read-only.

    Raises
    ------
    ValueError
        If the file is not a float64 C-order ``.npy`` array or is shorter than its header
        says, naming the file.
    """
    path = Path(path)
    try:
        with open(path, "rb") as handle:
            version = np.lib.format.read_magic(handle)
            read = {(1, 0): np.lib.format.read_array_header_1_0}.get(
                version, np.lib.format.read_array_header_2_0
            )
            shape, fortran, dtype = read(handle)
            offset = handle.tell()
            size = os.fstat(handle.fileno()).st_size
    except (OSError, ValueError, SyntaxError) as error:
        raise ValueError(f"{str(path)!r} is not an .npy array: {error}") from None
    if fortran or dtype != np.dtype("<f8") or len(shape) not in (1, 2):
        raise ValueError(
            f"{str(path)!r} holds {dtype} of shape {shape} (Fortran order: {fortran}); "
            "valid: float64 in C order, 1 or 2 dimensions"
        )
    expected = offset + int(np.prod(shape, dtype=np.int64)) * 8
    if size != expected:
        raise ValueError(f"{str(path)!r} has {size} bytes; its header {shape} needs {expected}")
    if 0 in shape:
        return np.empty(shape)
    return np.memmap(path, dtype="<f8", mode="r", offset=offset, shape=shape)


#: Where an executor writes a run's rows: in memory or on disk (the store contract
#: ``write(name, start, rows)``, ``finish(rows)``, ``streamed``).
RowStore: TypeAlias = MemoryStore | DiskStore
