"""An append-only journal of finished work, so that a long job killed midway can resume.

The file is JSON lines: a header ``{"format": 1, "config": {...}}`` that identifies the job,
then one record per finished item, each a JSON object with an integer ``"index"``. The
records of one call are appended with one ``write`` (``O_APPEND`` puts it whole at the end)
followed by one ``fsync``, so a crash loses at most the lines being written, of which the
next opening keeps the complete ones and drops a partial last one (an empty file, left by a
crash before the header was written, is started afresh). Every other line must be a JSON
object with an integer ``"index"`` (>= 0): a line that is not is a :class:`ValueError`
naming the file and the line number, never silently skipped.
"""

from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path

from uwsnake.io.files import read_regular

__all__ = ["Journal", "JournalMismatch"]

_FORMAT = 1
_REMEDY = "the journal is damaged: remove the line (its item is then run again) or the file"


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _record_problem(record: object) -> str | None:
    """What keeps ``record`` from being a journal record, or None."""
    if not isinstance(record, dict):
        return f"is not a JSON object but {_short(record)}"
    index = record.get("index")
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        return f"has no integer 'index' >= 0 (index={index!r})"
    return None


class JournalMismatch(ValueError):
    """The journal at ``path`` belongs to another job: its config differs in ``differs``.

    Parameters
    ----------
    path : pathlib.Path
        The journal.
    differs : list of str
        The config keys whose values differ, sorted.

    Attributes
    ----------
    path : Path
        The journal.
    differs : list of str
        The config keys whose values differ, sorted.
    """

    def __init__(self, path: Path, differs: list[str]) -> None:
        self.path, self.differs = path, differs
        super().__init__(f"{str(path)!r} journals a different job (differs in {differs})")


class Journal:
    """Open (or create) the journal at ``path`` of the job identified by ``config``.

    Parameters
    ----------
    path : str or PathLike
        The file; created with the header if missing.
    config : dict
        JSON-serialisable description of the job; an existing journal must hold the same.

    Attributes
    ----------
    path : Path
        The file.
    records : dict
        The records journalled so far by their ``index`` (the first one of an index wins).

    Raises
    ------
    ValueError
        If the file is not a journal, holds a line that is not a record (naming the line),
        or cannot be read or written (naming the path); :class:`JournalMismatch` if it
        journals another config.
    """

    def __init__(self, path: str | os.PathLike, config: dict) -> None:
        self.path = Path(path)
        self.records: dict[int, dict] = {}
        fresh = not self.path.exists() or self._load(config)
        self._fd = self._open()
        if fresh:
            self._append({"format": _FORMAT, "config": config})

    def __enter__(self) -> Journal:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def _open(self) -> int:
        try:
            return os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        except OSError as error:
            raise ValueError(f"journal {str(self.path)!r} cannot be written: {error}") from None

    def _line(self, number: int, line: bytes) -> object:
        try:
            return json.loads(line.decode("utf-8"))
        except UnicodeDecodeError as error:
            problem = f"is not UTF-8 text (byte {line[error.start]:#04x})"
        except json.JSONDecodeError as error:
            problem = f"is not JSON ({error})"
        raise ValueError(f"{str(self.path)!r} line {number} {problem}; {_REMEDY}")

    def _load(self, config: dict) -> bool:
        """Read the journal; True if it is empty (to be started afresh)."""
        try:
            data = read_regular(self.path)  # a FIFO in its place would wait forever
        except OSError as error:
            raise ValueError(f"journal {str(self.path)!r} cannot be read: {error}") from None
        end = data.rfind(b"\n") + 1
        if end < len(data):  # a crash mid-line: drop the partial line
            os.truncate(self.path, end)
        lines = data[:end].splitlines()
        if not lines:  # a crash before the header was complete
            return True
        try:
            header = self._line(1, lines[0])
        except ValueError:
            header = None
        if (
            not isinstance(header, dict)
            or header.get("format") != _FORMAT
            or not isinstance(header.get("config"), dict)
        ):
            raise ValueError(
                f"{str(self.path)!r} is not a uwsnake journal (format {_FORMAT}); "
                "use another directory or remove it"
            )
        if header["config"] != config:
            old = header["config"]
            differs = sorted(
                key for key in set(config) | set(old) if config.get(key) != old.get(key)
            )
            raise JournalMismatch(self.path, differs)
        for number, line in enumerate(lines[1:], start=2):
            record = self._line(number, line)
            problem = _record_problem(record)
            if problem:
                raise ValueError(f"{str(self.path)!r} line {number} {problem}; {_REMEDY}")
            assert isinstance(record, dict)  # _record_problem found none
            self.records.setdefault(record["index"], record)
        return False

    def _append(self, *records: dict) -> None:
        """Append the lines of ``records`` whole, or nothing (a failed write is cut back).

        Raises
        ------
        OSError
            If the system refuses the write (a full disk, a file-size limit), naming the
            journal; the file is cut back to its last complete line first.
        """
        data = "".join(json.dumps(record, allow_nan=True) + "\n" for record in records).encode()
        size = os.fstat(self._fd).st_size
        try:
            written = os.write(self._fd, data)  # one write: O_APPEND puts it whole at the end
            while written < len(data):  # only on a full disk or a signal
                written += os.write(self._fd, data[written:])
            os.fsync(self._fd)
        except OSError as error:
            with contextlib.suppress(OSError):  # no partial line left behind
                os.ftruncate(self._fd, size)
            raise OSError(
                error.errno,
                f"cannot append to the journal {str(self.path)!r}: {error.strerror}; it keeps "
                "the records written before",
            ) from None

    def add(self, *records: dict) -> None:
        """Append ``records`` (JSON-serialisable dicts with an integer ``index`` >= 0) at once.

        One ``write`` and one ``fsync`` for all of them (a sweep journals a task's samples
        together: on a disk whose ``fsync`` takes milliseconds, one per sample would hold
        up the sweep).

        Parameters
        ----------
        *records : dict
            The records to append.

        Raises
        ------
        ValueError
            If a record has no such ``index`` (then none is appended).
        """
        for record in records:
            problem = _record_problem(record)
            if problem:
                raise ValueError(f"journal record {_short(record)} {problem}")
        self._append(*records)
        for record in records:
            self.records[record["index"]] = record

    def close(self) -> None:
        """Close the file (the records stay readable)."""
        os.close(self._fd)
