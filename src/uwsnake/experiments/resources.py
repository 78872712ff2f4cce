"""The machine's memory and disk, and amounts of memory and time read from and written as text.

The probes :mod:`uwsnake.experiments.budget` checks a run against (the default memory budget,
the free space of a file system, this process's peak memory) and the units its messages and
its ``--max-memory`` / ``--max-time`` options use: binary prefixes for bytes (``KiB``,
``MiB``, ... ; ``K``, ``M``, ``G``, ``T`` in an option) and seconds to years for wall times.
"""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path

__all__ = [
    "MEMORY_FRACTION",
    "default_memory_budget",
    "format_bytes",
    "format_seconds",
    "free_bytes",
    "parse_memory",
    "parse_seconds",
    "peak_resident_bytes",
]

#: Fraction of the physical memory a run may take by default.
MEMORY_FRACTION = 0.5
_UNITS = {"": 1, "B": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
_UNKNOWN_MEMORY = 8 * 2**30  # assumed physical memory where it cannot be read [B]


def default_memory_budget() -> float:
    """The default memory budget: :data:`MEMORY_FRACTION` of the memory this process may use.

    That memory is the physical memory (``sysconf``), or the cgroup v2 limit
    (``/sys/fs/cgroup/memory.max``) where that is lower; 8 GiB where neither can be read.

    Returns
    -------
    float
        The budget [B]: half of that memory, 4 GiB where it is unknown.
    """
    total: float | None = None
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        pass
    try:
        with open("/sys/fs/cgroup/memory.max", encoding="ascii") as limit:
            text = limit.read().strip()
        if text.isdigit():
            total = min(total or math.inf, int(text))
    except OSError:
        pass
    return MEMORY_FRACTION * (total if total else _UNKNOWN_MEMORY)


def free_bytes(path: str | os.PathLike) -> tuple[float, Path]:
    """Free space of the file system ``path`` would be on, and its nearest existing part.

    Parameters
    ----------
    path : str or PathLike
        A file or directory, which need not exist yet (e.g. a run's output directory).

    Returns
    -------
    free : float
        Free space [B] for this user (``inf`` where the file system cannot be queried: the
        write itself then reports a full disk).
    existing : pathlib.Path
        The absolute ``path`` or its nearest existing ancestor, the one queried.
    """
    existing = Path(os.path.abspath(path))
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    try:
        return float(shutil.disk_usage(existing).free), existing
    except OSError:
        return math.inf, existing  # unknown: the write itself reports a full disk


def peak_resident_bytes() -> float:
    """Peak resident memory of this process since it started (``VmHWM``, Linux).

    ``resource.getrusage(RUSAGE_SELF).ru_maxrss`` is not this figure in a child: Linux
    carries the parent's resident size at the ``fork`` into it across the ``exec``, so a
    small run started by a large process reports the large one's memory. ``VmHWM`` is the
    high-water mark of this process's own address space.

    Returns
    -------
    float
        The high-water mark of the resident set [B].

    Raises
    ------
    OSError
        Where ``/proc/self/status`` does not exist or has no ``VmHWM`` line.
    """
    with open("/proc/self/status", encoding="ascii") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                value, unit = line.split()[1:3]
                return float(value) * _UNITS[unit[0].upper()]
    raise OSError("/proc/self/status has no VmHWM line")


def format_bytes(value: float) -> str:
    """An amount of memory or disk as text with a binary prefix, for messages.

    Parameters
    ----------
    value : float
        The amount [B]; ``inf`` or ``nan`` allowed.

    Returns
    -------
    str
        Three significant digits and the largest unit below it, ``"512 B"``, ``"12.3 MiB"``
        (up to ``PiB``); ``"inf B"`` for infinity.
    """
    if not math.isfinite(value):
        return f"{value} B"
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(value) < 1024.0 or unit == "PiB":
            break
        value /= 1024.0
    return f"{value:.3g} {unit}"


def format_seconds(value: float) -> str:
    """A wall time as text in a unit that suits it, for messages.

    Parameters
    ----------
    value : float
        The time [s]; ``inf`` or ``nan`` allowed.

    Returns
    -------
    str
        Three significant digits in ``us``, ``ms``, ``s`` (below 2 min), ``min`` (below 2 h),
        ``h`` (below 2 days), ``days`` or ``years``: ``"45 us"``, ``"2.5 s"``, ``"3.2 h"``;
        ``"inf s"`` for infinity.
    """
    if not math.isfinite(value):
        return f"{value} s"
    for limit, scale, unit in (
        (1e-3, 1e-6, "us"),
        (1.0, 1e-3, "ms"),
        (120.0, 1.0, "s"),
        (7200.0, 60.0, "min"),
        (172800.0, 3600.0, "h"),
        (3.15e7, 86400.0, "days"),
    ):
        if value < limit:
            return f"{value / scale:.3g} {unit}"
    return f"{value / 3.156e7:.3g} years"


def parse_memory(text: str, *, name: str = "--max-memory") -> float:
    """A memory size (``--max-memory``) in bytes.

    Parameters
    ----------
    text : str
        ``"512M"``, ``"8G"``, ``"1.5T"``, ``"100000"`` (bytes) or ``"none"``.
    name : str, optional
        The option named in the error; default ``"--max-memory"``.

    Returns
    -------
    float
        The size [B]; ``inf`` for ``"none"``.

    Raises
    ------
    ValueError
        Naming ``name`` and the value, for anything else or a size <= 0.
    """
    clean = str(text).strip().upper().removesuffix("IB").removesuffix("B")
    if clean in ("NONE", "INF"):
        return math.inf
    unit = clean[-1:] if clean[-1:] in _UNITS else ""
    try:
        value = float(clean[: len(clean) - len(unit)]) * _UNITS[unit]
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(
            f"{name}={text!r} is not a memory size; valid: a number > 0 of bytes with an "
            "optional K, M, G or T suffix (512M, 8G), or none"
        )
    return value


def parse_seconds(text: str, *, name: str = "--max-time") -> float:
    """A wall time (``--max-time``) in seconds.

    Parameters
    ----------
    text : str
        ``"600"`` (seconds) or ``"none"``.
    name : str, optional
        The option named in the error; default ``"--max-time"``.

    Returns
    -------
    float
        The time [s]; ``inf`` for ``"none"``.

    Raises
    ------
    ValueError
        Naming ``name`` and the value, for anything else or a time <= 0.
    """
    clean = str(text).strip().lower()
    if clean in ("none", "inf"):
        return math.inf
    try:
        value = float(clean)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name}={text!r} is not a time; valid: seconds > 0, or none")
    return value
