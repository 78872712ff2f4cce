"""Messages between a process and the processes it forks, over pipes (pickled objects).

A request is its length, then its pickle (:func:`message_bytes`, :func:`read_message`); a
forked process answers once, ``(True, value)`` or ``(False, traceback)``, and exits
(:func:`answer`), and its parent reads the answer and reaps it (:func:`receive`).
"""

from __future__ import annotations

import os
import pickle
import traceback
from collections.abc import Callable
from typing import Any

__all__ = ["answer", "message_bytes", "read_message", "receive", "write_all"]


def answer(fd: int, work: Callable[[], object]) -> None:
    """In a forked process: send ``(True, work())`` or ``(False, traceback)`` to ``fd``; exit.

    Parameters
    ----------
    fd : int
        The write end of the pipe to the parent (closed here).
    work : callable
        ``work() -> value``, the value pickled for the parent.
    """
    status = 0
    try:
        message: tuple[bool, object] = (True, work())
    except BaseException as error:  # sent to the parent, which raises it
        message, status = (False, f"{type(error).__name__}: {error}\n{traceback.format_exc()}"), 1
    try:
        with os.fdopen(fd, "wb") as pipe:
            pickle.dump(message, pipe, protocol=pickle.HIGHEST_PROTOCOL)
    finally:
        os._exit(status)


def receive(pid: int, fd: int) -> Any:
    """The answer of the forked process ``pid`` on ``fd`` (:func:`answer`; unpickled), reaped.

    Parameters
    ----------
    pid : int
        The forked process, waited for once its answer is read.
    fd : int
        The read end of the pipe it answers on (closed here).

    Returns
    -------
    object
        The value of its ``work()``.

    Raises
    ------
    RuntimeError
        If it ended without an answer, or its work raised (with the traceback).
    """
    try:
        with os.fdopen(fd, "rb") as pipe:
            data = pipe.read()
    finally:
        _, status = os.waitpid(pid, 0)
    if not data:
        raise RuntimeError(f"a figure process ended without an answer (status {status})")
    ok, payload = pickle.loads(data)
    if not ok:
        raise RuntimeError(f"drawing the figures in a forked process failed: {payload}")
    return payload


#: Bytes of the length that precedes each message to the renderer's process.
_HEADER = 8


def message_bytes(message: object) -> bytes:
    """``message`` pickled, after its length (what :func:`read_message` reads)."""
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    return len(data).to_bytes(_HEADER, "little") + data


def _read_exactly(fd: int, size: int) -> bytes:
    """``size`` bytes from the pipe ``fd``, or fewer if it is closed first."""
    chunks, left = [], size
    while left:
        chunk = os.read(fd, min(left, 1 << 20))
        if not chunk:
            break
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def read_message(fd: int) -> Any:
    """The next message on ``fd`` (:func:`message_bytes`), or None once the pipe is closed."""
    header = _read_exactly(fd, _HEADER)
    if len(header) < _HEADER:
        return None
    data = _read_exactly(fd, int.from_bytes(header, "little"))
    return pickle.loads(data)


def write_all(fd: int, data: bytes) -> None:
    """Write ``data`` to the pipe ``fd`` (a process that failed reads nothing: no error).

    Parameters
    ----------
    fd : int
        The write end of the pipe.
    data : bytes
        What to write, all of it.
    """
    view = memoryview(data)
    try:
        while view:
            view = view[os.write(fd, view) :]
    except BrokenPipeError:  # it failed before reading: its answer says why
        pass
