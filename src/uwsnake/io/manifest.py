"""``manifest.json``: the files of a run directory with their sizes and SHA-256 digests.

:func:`uwsnake.io.rundir.write_run` writes it last, listing every file the run wrote; the
loaders (:mod:`uwsnake.io.load`) check each file they read against it. Files added to a run
directory later (``uwsnake animate``'s ``animation.mp4``, ``uwsnake report``'s
``report.html``) are not listed, and the loaders ignore them.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path

from uwsnake.io.errors import RunDirectoryError
from uwsnake.io.files import write_json

__all__ = [
    "MANIFEST",
    "file_digest",
    "not_a_run_directory",
    "read_manifest",
    "read_verified",
    "verify",
    "write_manifest",
]

#: File name of the manifest inside a run directory.
MANIFEST = "manifest.json"

_FORMAT = 1
_DIGEST = re.compile(r"[0-9a-f]{64}")
_CHUNK = 1 << 20


def file_digest(path: str | os.PathLike) -> str:
    """The SHA-256 digest of the file ``path`` as 64 hex digits.

    Parameters
    ----------
    path : str or os.PathLike
        The file (read in chunks).

    Returns
    -------
    str
        64 lower-case hex digits.
    """
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        while chunk := handle.read(_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def write_manifest(directory: str | os.PathLike) -> dict:
    """Write ``manifest.json`` listing every regular, non-hidden file in ``directory``.

    Parameters
    ----------
    directory : str or PathLike
        A complete run directory (nothing may be written to it afterwards).

    Returns
    -------
    dict
        ``{"format": 1, "files": {name: {"size": bytes, "sha256": hex}}}``, names sorted.
    """
    directory = Path(directory)
    files = {}
    for entry in sorted(os.scandir(directory), key=lambda e: e.name):
        if entry.name == MANIFEST or entry.name.startswith("."):
            continue
        if entry.is_file(follow_symlinks=False):
            size = entry.stat(follow_symlinks=False).st_size
            files[entry.name] = {"size": size, "sha256": file_digest(entry.path)}
    manifest = {"format": _FORMAT, "files": files}
    write_json(directory / MANIFEST, manifest)
    return manifest


def _check_entries(file: Path, files: object) -> dict:
    if not isinstance(files, dict):
        raise RunDirectoryError(f"{str(file)!r}: 'files' must be an object of file entries")
    for name, entry in files.items():
        if name in ("", ".", "..") or "/" in name or "\\" in name or "\0" in name:
            raise RunDirectoryError(f"{str(file)!r} lists {name!r}, which is not a file name")
        size = entry.get("size") if isinstance(entry, dict) else None
        digest = entry.get("sha256") if isinstance(entry, dict) else None
        if isinstance(size, bool) or not isinstance(size, int) or size < 0:
            raise RunDirectoryError(f"{str(file)!r}: {name!r} needs a 'size' >= 0 [bytes]")
        if not isinstance(digest, str) or not _DIGEST.fullmatch(digest):
            raise RunDirectoryError(f"{str(file)!r}: {name!r} needs a 'sha256' of 64 hex digits")
    return files


def read_manifest(directory: str | os.PathLike) -> dict | None:
    """Read and check ``manifest.json`` of ``directory``; None if there is none.

    Parameters
    ----------
    directory : str or os.PathLike
        The run directory.

    Returns
    -------
    dict or None
        The manifest (``format`` and ``files``: name -> size and digest); None if absent.

    Raises
    ------
    RunDirectoryError
        If it cannot be read, is not UTF-8 JSON, or is not a manifest (naming the file).
    """
    file = Path(directory) / MANIFEST
    try:
        data = file.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as error:
        raise RunDirectoryError(f"{str(file)!r} cannot be read: {error}") from error
    try:
        manifest = json.loads(data.decode("utf-8"))
    except UnicodeDecodeError as error:
        raise RunDirectoryError(f"{str(file)!r} is not UTF-8 text: {error}") from None
    except json.JSONDecodeError as error:
        raise RunDirectoryError(f"{str(file)!r} is not valid JSON: {error}") from None
    if not isinstance(manifest, dict) or manifest.get("format") != _FORMAT:
        raise RunDirectoryError(
            f"{str(file)!r} is not a uwsnake manifest (a JSON object with format {_FORMAT})"
        )
    _check_entries(file, manifest.get("files"))
    return manifest


def _expected(directory: Path, manifest: dict, name: str) -> dict:
    entry = manifest["files"].get(name)
    if entry is None:
        raise RunDirectoryError(
            f"{str(directory / name)!r} is not listed in {MANIFEST}: the directory mixes "
            "files of different runs, or the file was added after the run was written"
        )
    return entry


def _mismatch(file: Path, size: int, data_digest: str | None, entry: dict) -> None:
    if size != entry["size"]:
        raise RunDirectoryError(
            f"{str(file)!r} has {size} bytes but {MANIFEST} lists {entry['size']}: it was cut "
            "or changed after the run was written"
        )
    if data_digest is not None and data_digest != entry["sha256"]:
        raise RunDirectoryError(
            f"{str(file)!r} does not match its SHA-256 digest in {MANIFEST}: it was changed "
            "after the run was written"
        )


def _check_inside(directory: Path, file: Path) -> None:
    """Refuse a link out of the run directory, and a FIFO or device (reading would hang)."""
    if file.is_symlink():
        real, home = os.path.realpath(file), os.path.realpath(directory)
        if os.path.commonpath([real, home]) != home:
            raise RunDirectoryError(
                f"{str(file)!r} is a symbolic link to {real!r}, outside the run directory; a "
                "run directory is read only from its own files (copy the file in instead)"
            )
    if file.exists() and not file.is_file():
        raise RunDirectoryError(f"{str(file)!r} is not a regular file (a FIFO or a device?)")


def read_verified(directory: str | os.PathLike, name: str, *, manifest: dict | None) -> bytes:
    """Read the file ``name`` of ``directory``, checked against ``manifest`` when there is one.

    Parameters
    ----------
    directory : str or PathLike
        The run directory.
    name : str
        The file name, e.g. ``"summary.json"``.
    manifest : dict or None
        What :func:`read_manifest` returned; None reads the file unchecked.

    Returns
    -------
    bytes
        The content, exactly the bytes that were checked.

    Raises
    ------
    FileNotFoundError
        If the file is missing and the manifest does not list it (or there is no manifest).
    RunDirectoryError
        If it is listed but missing, not listed although present, of another size or digest,
        or cannot be read; the message names the file.
    """
    directory = Path(directory)
    file = directory / name
    entry = None if manifest is None else manifest["files"].get(name)
    _check_inside(directory, file)
    try:
        data = file.read_bytes()
    except FileNotFoundError:
        if entry is None:
            raise
        raise RunDirectoryError(f"{str(file)!r} is listed in {MANIFEST} but missing") from None
    except OSError as error:
        raise RunDirectoryError(f"{str(file)!r} cannot be read: {error}") from error
    if manifest is not None:
        entry = _expected(directory, manifest, name)
        _mismatch(file, len(data), hashlib.sha256(data).hexdigest(), entry)
    return data


def verify(directory: str | os.PathLike, manifest: dict, *, skip: tuple[str, ...] = ()) -> None:
    """Check every file ``manifest`` lists (except those in ``skip``): present, size, digest.

    Parameters
    ----------
    directory : str or os.PathLike
        The run directory.
    manifest : dict
        Its manifest (:func:`read_manifest`).
    skip : tuple of str, optional
        File names not checked; default none.

    Raises
    ------
    RunDirectoryError
        Naming the first file that is missing or differs.
    """
    directory = Path(directory)
    for name, entry in manifest["files"].items():
        if name in skip:
            continue
        file = directory / name
        _check_inside(directory, file)
        try:
            size = file.stat().st_size
            _mismatch(file, size, None, entry)
            _mismatch(file, size, file_digest(file), entry)
        except FileNotFoundError:
            raise RunDirectoryError(f"{str(file)!r} is listed in {MANIFEST} but missing") from None
        except OSError as error:
            raise RunDirectoryError(f"{str(file)!r} cannot be read: {error}") from error


def not_a_run_directory(directory: str | os.PathLike) -> str | None:
    """Why ``directory`` is not a run directory uwsnake wrote, or None if it is one.

    A run directory is recognised by its own manifest, not by the names of its files: a
    ``manifest.json`` of this format that lists ``summary.json``, every listed file present
    as a regular file (not a symbolic link) of the listed size, and ``summary.json`` matching
    its SHA-256 digest. (The other files' digests are left to the loaders: a long run's
    arrays take gigabytes to hash.)

    Parameters
    ----------
    directory : str or PathLike
        An existing directory.

    Returns
    -------
    str or None
        What is missing or differs (to follow the directory's name in a message), or None.
    """
    directory = Path(directory)
    try:
        manifest = read_manifest(directory)
    except RunDirectoryError:
        return f"its {MANIFEST} is not a uwsnake manifest"
    if manifest is None:
        return f"it has no {MANIFEST}"
    if "summary.json" not in manifest["files"]:
        return f"its {MANIFEST} does not list summary.json"
    for name, entry in manifest["files"].items():
        try:
            status = os.lstat(directory / name)
        except OSError:
            return f"{name!r}, listed in its {MANIFEST}, is missing"
        if not os.path.isfile(directory / name) or os.path.islink(directory / name):
            return f"{name!r}, listed in its {MANIFEST}, is not a regular file"
        if status.st_size != entry["size"]:
            return f"{name!r} is not of the size its {MANIFEST} lists"
    try:
        digest = file_digest(directory / "summary.json")
    except OSError:
        return "its summary.json cannot be read"
    if digest != manifest["files"]["summary.json"]["sha256"]:
        return f"its summary.json does not match the digest in its {MANIFEST}"
    return None
