"""One writer per run directory: a lock file beside it naming the writing process.

:func:`writer_lock` takes ``<parent>/.<name>.lock`` while a run directory ``<parent>/<name>``
is simulated and written, so that a second writer of the same ``--out`` is refused at once,
naming the first by its process id, instead of both writing and the last one winning. Where
:mod:`fcntl` exists the file carries an exclusive :func:`fcntl.flock`, which the kernel
releases when its holder ends however it ends (``kill -9`` included); elsewhere the file is
created exclusively and one whose process no longer runs is taken over. The lock is
re-entrant within a process (``uwsnake run`` holds it around the simulation, and
:func:`uwsnake.io.rundir.write_run` takes it again), and the file is removed on release.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

try:
    import fcntl
except ImportError:  # Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["RunDirectoryBusy", "lock_file", "writer_lock"]

#: The targets this process holds the lock of, with how often it took each.
_HELD: dict[Path, int] = {}


class RunDirectoryBusy(ValueError):
    """Another running process writes the run directory (the message names its pid)."""


def lock_file(target: Path) -> Path:
    """The lock file of the run directory ``target``: ``<parent>/.<name>.lock``.

    Parameters
    ----------
    target : pathlib.Path
        The run directory.

    Returns
    -------
    pathlib.Path
        ``<parent>/.<name>.lock``.
    """
    return target.parent / f".{target.name}.lock"


def _holder(path: Path) -> int | None:
    try:
        return int(path.read_text(encoding="ascii").strip() or "x")
    except (OSError, ValueError):
        return None


def _busy(target: Path, path: Path) -> RunDirectoryBusy:
    pid = _holder(path)
    who = f"process {pid}" if pid is not None else "another process"
    return RunDirectoryBusy(
        f"output directory {str(target)!r} is being written by {who} (lock file "
        f"{str(path)!r}); wait for it to finish or choose another output directory"
    )


def _take_flock(target: Path, path: Path) -> int:
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise _busy(target, path) from None
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:  # not a file its last holder removed while this one opened it
            return fd
        os.close(fd)


def _take_exclusive(target: Path, path: Path) -> int:
    for _ in range(2):
        try:
            return os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            pid = _holder(path)
            if pid is not None and _alive(pid):
                raise _busy(target, path) from None
            with contextlib.suppress(FileNotFoundError):
                path.unlink()  # its holder is gone
    raise _busy(target, path)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists under another user, or cannot tell
        return True
    return True


@contextlib.contextmanager
def writer_lock(target: str | os.PathLike, *, make_parents: bool = False) -> Iterator[Path]:
    """Hold the lock of the run directory ``target`` for the block; yield the lock file.

    Parameters
    ----------
    target : str or PathLike
        The run directory, as an absolute path with links resolved
        (:func:`uwsnake.io.replace.resolve_target`).
    make_parents : bool
        Create the missing parents of ``target`` (else they must exist); those created are
        removed again if the block raises and leaves them empty, so that a refused command
        leaves no trace.

    Yields
    ------
    Path
        The lock file.

    Raises
    ------
    RunDirectoryBusy
        If another running process holds it (naming that process's id).
    ValueError
        If the lock file cannot be created (naming it).
    """
    target = Path(target)
    created = _missing_parents(target) if make_parents else []
    try:
        for directory in reversed(created):
            os.mkdir(directory)
    except OSError as error:
        raise ValueError(f"output directory {str(target)!r} cannot be created: {error}") from None
    try:
        with _locked(target):
            yield lock_file(target)
    except BaseException:
        for directory in created:  # innermost first; a directory that holds files stays
            with contextlib.suppress(OSError):
                os.rmdir(directory)
        raise


def _missing_parents(target: Path) -> list[Path]:
    """The parents of ``target`` that do not exist, innermost first."""
    missing, parent = [], target.parent
    while not parent.exists() and parent != parent.parent:
        missing.append(parent)
        parent = parent.parent
    return missing


@contextlib.contextmanager
def _locked(target: Path) -> Iterator[None]:
    path = lock_file(target)
    if target in _HELD:
        _HELD[target] += 1
        try:
            yield
        finally:
            _HELD[target] -= 1
        return
    try:
        fd = _take_exclusive(target, path) if fcntl is None else _take_flock(target, path)
    except RunDirectoryBusy:
        raise
    except OSError as error:
        raise ValueError(f"cannot lock the output directory {str(target)!r}: {error}") from None
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode("ascii"))
        _HELD[target] = 1
        yield
    finally:
        _HELD.pop(target, None)
        with contextlib.suppress(FileNotFoundError):
            path.unlink()  # while still locked: a waiter re-checks the inode
        os.close(fd)
