"""Replace a directory as a whole: build it in a hidden sibling, then rename it into place.

A run directory ``<parent>/<name>`` is written into ``<parent>/.<name>.partial-<tag>-<hex>``
(``<tag>`` names the writing process, :mod:`uwsnake.io.leftovers`) and then put in place:

- no target yet: one :func:`os.rename`;
- an existing target, on Linux: ``renameat2(RENAME_EXCHANGE)`` swaps the two directories in
  one step, then the old one (now under the temporary name) is deleted;
- elsewhere (or on a file system without the exchange): the target is renamed aside to
  ``.<name>.old-<tag>-<hex>``, the new directory renamed in, the old one deleted. A crash
  between the two renames leaves no target and the old run aside; the next write into the
  target renames it back before it starts.

So a reader finds the old complete directory or the new one, never a mixture.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import logging
import os
import re
import secrets
import shutil
import stat
import sys
from pathlib import Path

from uwsnake.io.files import ensure_directory
from uwsnake.io.leftovers import TAG_PATTERN, is_stale, log_leftover, writer_tag
from uwsnake.io.manifest import not_a_run_directory

__all__ = ["clean_siblings", "install", "new_partial", "resolve_target", "sibling_pattern"]

_LOG = logging.getLogger("uwsnake.io")
_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def _load_renameat2():
    if not sys.platform.startswith("linux"):
        return None
    try:
        function = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):  # a libc without renameat2 (glibc < 2.28, musl)
        return None
    function.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p]
    function.argtypes += [ctypes.c_uint]
    function.restype = ctypes.c_int
    return function


_RENAMEAT2 = _load_renameat2()


def sibling_pattern(target: Path, kind: str) -> re.Pattern:
    """Names of the ``kind`` (``"partial"`` or ``"old"``) siblings of ``target``.

    Parameters
    ----------
    target : pathlib.Path
        The directory.
    kind : {"partial", "old"}
        Which siblings.

    Returns
    -------
    re.Pattern
        A pattern whose ``fullmatch`` of a name gives the writer's ``host`` and ``pid``.
    """
    return re.compile(rf"\.{re.escape(target.name)}\.{kind}-{TAG_PATTERN}-[0-9a-f]+")


def _exchange(first: Path, second: Path) -> bool:
    """Swap two directories atomically; False where the system cannot."""
    if _RENAMEAT2 is None:
        return False
    first_name, second_name = os.fsencode(first), os.fsencode(second)
    status = _RENAMEAT2(_AT_FDCWD, first_name, _AT_FDCWD, second_name, _RENAME_EXCHANGE)
    if status == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False  # this file system (or kernel) has no RENAME_EXCHANGE
    raise OSError(code, os.strerror(code), str(second))


def _sibling(target: Path, kind: str) -> Path:
    return target.parent / f".{target.name}.{kind}-{writer_tag()}-{secrets.token_hex(4)}"


def _fsync_directory(path: Path) -> None:
    with contextlib.suppress(OSError):  # not every system can open a directory
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _link_problem(given: str, path: Path) -> str | None:
    """Why the symbolic link ``given`` (resolving to ``path``) may not be written through."""
    try:
        os.stat(given)
    except OSError as error:
        if error.errno == errno.ELOOP:
            return f"output directory {given!r} is a loop of symbolic links"
        return (
            f"output directory {given!r} is a broken symbolic link (to "
            f"{os.readlink(given)!r}); uwsnake does not create a run directory at a link's "
            "target: remove the link or give the directory itself"
        )
    why = not_a_run_directory(path) if path.is_dir() else "it is not a directory"
    if why is None:
        return None  # resolved explicitly: the run directory it points to is replaced
    return (
        f"output directory {given!r} is a symbolic link to {str(path)!r}, which is not a "
        f"uwsnake run directory ({why}); uwsnake writes through a link only into a run "
        "directory it wrote: give the directory itself"
    )


def resolve_target(
    target: str | os.PathLike, *, force: bool = False, create_parents: bool = True
) -> Path:
    """Check that a run directory may be written at ``target``; return its real path.

    ``target`` may be missing (its parents are created), an empty directory, or a uwsnake run
    directory (recognised by its manifest: :func:`uwsnake.io.manifest.not_a_run_directory`),
    which is replaced as a whole. A symbolic link is resolved explicitly: it is followed
    only to a uwsnake run directory (which is replaced); a broken link, a loop of links, or a
    link to anything else is refused, with ``force`` too.

    Parameters
    ----------
    target : str or PathLike
        The run directory.
    force : bool
        Also replace a non-empty directory that is not a run directory (deleting what it
        holds).
    create_parents : bool
        Create the missing parents now; ``False`` only checks that they could be created
        (a check that leaves nothing behind when the command then stops).

    Returns
    -------
    Path
        The absolute path, symbolic links resolved.

    Raises
    ------
    ValueError
        If ``target`` is a file, the root, the home directory, the current directory or one
        of its parents, a non-empty directory that is not a run directory (without
        ``force``), a symbolic link refused as above, or its parent cannot be created or
        written; the message names it.
    """
    given = str(target)
    path = Path(os.path.realpath(target))
    if os.path.islink(given) and (problem := _link_problem(given, path)):
        raise ValueError(problem)
    try:
        home = Path.home().resolve()
    except (KeyError, RuntimeError):  # no home directory known
        home = None
    if path == Path(path.anchor) or path == home:
        raise ValueError(f"refusing to replace {given!r} ({str(path)!r}) by a run directory")
    cwd = Path.cwd().resolve()
    if path == cwd or path in cwd.parents:
        raise ValueError(
            f"refusing to replace {given!r}: it holds the current directory; "
            "choose another output directory"
        )
    if path.exists() and not path.is_dir():
        raise ValueError(f"output directory {given!r} exists and is not a directory")
    why = not_a_run_directory(path) if path.is_dir() else None
    if why is not None:
        try:
            occupied = next(path.iterdir(), None) is not None
        except OSError as error:
            raise ValueError(f"output directory {given!r} cannot be read: {error}") from error
        if occupied and not force:
            raise ValueError(
                f"output directory {given!r} is not empty and not a uwsnake run directory "
                f"({why}); writing the run replaces it as a whole: choose another "
                "directory, or pass --force (force=True) to replace it and delete what it "
                "holds"
            )
    if not create_parents:
        problem = _creation_problem(path.parent)
        if problem:
            raise ValueError(f"output directory {given!r} cannot be created: {problem}")
        return path
    try:
        ensure_directory(path.parent)
    except ValueError as error:
        raise ValueError(f"output directory {given!r} cannot be created: {error}") from None
    return path


def _creation_problem(directory: Path) -> str | None:
    """Why ``directory`` could not be created (or written), or None; creates nothing."""
    existing = directory
    while not existing.exists():
        if existing.is_symlink():  # a dangling link
            return f"{str(existing)!r} is a broken symbolic link"
        existing = existing.parent
    if not existing.is_dir():
        return f"{str(existing)!r} is not a directory"
    if not os.access(existing, os.W_OK | os.X_OK):
        return f"{str(existing)!r} is not writable"
    return None


def clean_siblings(target: Path) -> None:
    """Restore or remove the leftovers of killed writers of ``target``.

    A stale ``.old-`` sibling (a crash between the two renames of :func:`install`) is renamed
    back to ``target`` when ``target`` is missing (the newest one, if several); every other
    stale sibling is deleted. Siblings that are not stale are logged and left alone.

    Parameters
    ----------
    target : pathlib.Path
        The directory whose siblings are cleaned.
    """
    found = []
    with contextlib.suppress(OSError):
        for kind in ("old", "partial"):
            pattern = sibling_pattern(target, kind)
            for entry in os.scandir(target.parent):
                match = pattern.fullmatch(entry.name)
                if match is not None:
                    found.append((kind, Path(entry.path), match))
    stale = [(kind, path) for kind, path, match in found if is_stale(path, match)]
    for _kind, path, match in found:
        if (_kind, path) not in stale:
            log_leftover(path, match)
    olds = sorted((p for kind, p in stale if kind == "old"), key=lambda p: p.lstat().st_mtime)
    if olds and not os.path.lexists(target):
        newest = olds.pop()
        try:
            os.rename(newest, target)
        except OSError as error:
            _LOG.warning("could not restore %s from %s: %s", target, newest, error)
        else:
            _LOG.warning("restored %s from %s (a write into it was interrupted)", target, newest)
    for _kind, path in stale:
        if path.exists():
            _remove(path)


def _remove(path: Path) -> None:
    try:
        shutil.rmtree(path)
    except OSError as error:
        _LOG.warning("could not remove %s: %s", path, error)


def new_partial(target: Path) -> Path:
    """Create the empty hidden sibling a new ``target`` is written into.

    Its permissions are those of the ``target`` it replaces (else ``0o777`` less the umask).

    Parameters
    ----------
    target : pathlib.Path
        The directory to be written.

    Returns
    -------
    pathlib.Path
        The new empty sibling, ``.<name>.partial-<tag>-<hex>``.

    Raises
    ------
    ValueError
        If it cannot be created, naming ``target``.
    """
    for _ in range(100):
        partial = _sibling(target, "partial")
        try:
            os.mkdir(partial, 0o777)
        except FileExistsError:
            continue
        except OSError as error:
            raise ValueError(f"cannot write the run directory {str(target)!r}: {error}") from None
        with contextlib.suppress(OSError):
            os.chmod(partial, stat.S_IMODE(target.stat().st_mode))
        return partial
    raise ValueError(f"cannot create a temporary directory beside {str(target)!r}")


def install(partial: Path, target: Path) -> None:
    """Put the complete directory ``partial`` at ``target`` in one step, replacing the old one.

    Parameters
    ----------
    partial : pathlib.Path
        The complete new directory (from :func:`new_partial`).
    target : pathlib.Path
        Where it goes.

    Raises
    ------
    OSError
        If a rename fails; the old ``target`` is then still in place (or renamed back).
    """
    _fsync_directory(partial)
    if not os.path.lexists(target):
        os.rename(partial, target)  # replaces an empty directory that appeared meanwhile
    elif _exchange(partial, target):
        _fsync_directory(target.parent)
        _remove(partial)  # the old run, now under the temporary name
    else:
        aside = _sibling(target, "old")
        os.rename(target, aside)
        try:
            os.rename(partial, target)
        except BaseException:
            os.rename(aside, target)
            raise
        _fsync_directory(target.parent)
        _remove(aside)
    _fsync_directory(target.parent)
