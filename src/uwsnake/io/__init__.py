"""Files: atomic writes, results tables, run directories and their loaders."""

from uwsnake.io.files import (
    atomic_path,
    atomic_write,
    ensure_directory,
    timeseries_columns,
    write_json,
    write_timeseries,
)

__all__ = [
    "atomic_path",
    "atomic_write",
    "ensure_directory",
    "timeseries_columns",
    "write_json",
    "write_timeseries",
]
