"""Leftovers of killed writers: temporary files and directories that name their writer.

Every temporary file or directory :mod:`uwsnake.io` creates carries a writer tag
``<host>-<pid>`` in its name (six hex digits of a hash of the host name, then the process id).
A leftover is *stale* when its writer ran on this host, is no longer running, and it was last
modified before the current process started (taken as the moment :mod:`uwsnake.io` was
imported). The next write of the same target removes stale leftovers; the others (a writer
that still runs, another host, a name without a tag) are left in place and logged on the
``uwsnake.io`` logger.
"""

from __future__ import annotations

import hashlib
import logging
import os
import re
import socket
import time
from pathlib import Path

__all__ = ["TAG_PATTERN", "is_stale", "log_leftover", "process_start", "writer_tag"]

#: The writer tag in a temporary name: host hash and process id (named groups).
TAG_PATTERN = r"(?P<host>[0-9a-f]{6})-(?P<pid>[0-9]+)"

_LOG = logging.getLogger("uwsnake.io")
_PROCESS_START = time.time()
_HOST = hashlib.sha256(socket.gethostname().encode("utf-8", "replace")).hexdigest()[:6]


def writer_tag() -> str:
    """The tag of the calling process, ``<host>-<pid>`` (see :data:`TAG_PATTERN`).

    Returns
    -------
    str
        ``<host>-<pid>``: six hex digits of a hash of the host name, then the process id.
    """
    return f"{_HOST}-{os.getpid()}"


def process_start() -> float:
    """When the current process imported :mod:`uwsnake.io` [s since the epoch].

    Returns
    -------
    float
        The import time [s since the epoch].
    """
    return _PROCESS_START


def _running(pid: int) -> bool | None:
    """Whether process ``pid`` runs on this host (None: cannot tell on this platform)."""
    if os.name != "posix":
        return None  # os.kill(pid, 0) would terminate the process on Windows
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it exists, under another user
        return True
    except OSError:
        return None
    return True


def is_stale(path: Path, match: re.Match | None) -> bool:
    """Whether the leftover ``path`` (its name matched against :data:`TAG_PATTERN`) is stale.

    Parameters
    ----------
    path : Path
        The temporary file or directory.
    match : re.Match or None
        The match of its name (with the groups ``host`` and ``pid``); None for a name without
        a writer tag, which is never stale.

    Returns
    -------
    bool
        True if its writer ran on this host, no longer runs, and ``path`` was last modified
        before the current process started.
    """
    if match is None or match["host"] != _HOST:
        return False
    if _running(int(match["pid"])) is not False:
        return False
    try:
        modified = path.lstat().st_mtime
    except FileNotFoundError:
        return False
    return modified < _PROCESS_START


def log_leftover(path: Path, match: re.Match | None) -> None:
    """Log that ``path`` was left in place, and why (it is not stale).

    Parameters
    ----------
    path : pathlib.Path
        The leftover sibling.
    match : re.Match or None
        Its name matched against its sibling pattern (the writer's host and pid); None if
        the name does not match.
    """
    if match is None:
        why = "its name does not say which process wrote it"
    elif match["host"] != _HOST:
        why = "it was written on another host"
    elif _running(int(match["pid"])) is not False:
        why = f"process {match['pid']} that writes it is still running"
    else:
        why = "it was modified after this process started"
    _LOG.warning("left %s in place: %s; remove it by hand if no writer is running", path, why)
