"""The error of a run directory that cannot be read as one."""

from __future__ import annotations

__all__ = ["RunDirectoryError"]


class RunDirectoryError(ValueError):
    """A run directory is missing, incomplete or inconsistent (the message names the file)."""
