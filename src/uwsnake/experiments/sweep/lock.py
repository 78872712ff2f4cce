"""One sweep per output directory: a lock file holding the owner's process id.

:class:`DirectoryLock` takes ``<directory>/sweep.lock`` for the life of a sweep. Where
:mod:`fcntl` exists the file carries an exclusive :func:`fcntl.flock`, which the kernel
releases when its owner ends however it ends (``kill -9`` included), so a stale file is taken
over by the next sweep without any check. Elsewhere the file is created exclusively, and one
whose process no longer runs is stale and taken over. The file is removed on release.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from types import ModuleType

fcntl: ModuleType | None
try:
    import fcntl
except ImportError:  # Windows
    fcntl = None

__all__ = ["LOCK_FILE", "DirectoryBusy", "DirectoryLock"]

#: The lock file in a sweep's output directory.
LOCK_FILE = "sweep.lock"


class DirectoryBusy(ValueError):
    """Another running sweep writes into the directory (the message names it and its pid)."""


def _read_pid(path: Path) -> int | None:
    try:
        return int(path.read_text(encoding="ascii").strip() or "x")
    except (OSError, ValueError):
        return None


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # runs, as another user
        return True
    return True


class DirectoryLock:
    """Hold ``directory/sweep.lock`` while a sweep writes into ``directory``.

    Parameters
    ----------
    directory : Path
        The sweep's output directory (it exists).

    Raises
    ------
    DirectoryBusy
        From :meth:`acquire` when a running process holds the lock.
    """

    def __init__(self, directory: Path) -> None:
        self.directory = Path(directory)
        self.path = self.directory / LOCK_FILE
        self._fd: int | None = None

    def _busy(self, pid: int | None) -> DirectoryBusy:
        owner = f"process {pid}" if pid is not None else "another process"
        return DirectoryBusy(
            f"{str(self.directory)!r} is in use by another sweep ({owner}, lock file "
            f"{str(self.path)!r}); wait for it to finish or give another --out directory"
        )

    def acquire(self) -> DirectoryLock:
        """Take the lock (a stale one is taken over); return ``self``.

        Returns
        -------
        DirectoryLock
            ``self``, holding the lock.
        """
        if fcntl is None:
            self._acquire_exclusive_create()
        else:
            self._acquire_flock(fcntl)
        return self

    def _acquire_flock(self, locks: ModuleType) -> None:
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                locks.flock(fd, locks.LOCK_EX | locks.LOCK_NB)
            except OSError:
                os.close(fd)
                raise self._busy(_read_pid(self.path)) from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:  # not a file its last owner removed while we opened it
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode("ascii"))
        self._fd = fd

    def _acquire_exclusive_create(self) -> None:
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                pid = _read_pid(self.path)
                if pid is not None and _running(pid):  # this process included
                    raise self._busy(pid) from None
                with contextlib.suppress(FileNotFoundError):
                    self.path.unlink()  # stale: its owner is gone
                continue
            os.write(fd, f"{os.getpid()}\n".encode("ascii"))
            self._fd = fd
            return
        raise self._busy(_read_pid(self.path))

    def release(self) -> None:
        """Remove the lock file and release the lock (safe to call twice)."""
        if self._fd is None:
            return
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()  # while still locked: a waiter re-checks the inode
        os.close(self._fd)
        self._fd = None

    def __enter__(self) -> DirectoryLock:
        """Acquire the lock."""
        return self.acquire()

    def __exit__(self, *exc_info: object) -> None:
        """Release the lock."""
        self.release()
