"""A finished sweep's samples as a table: :func:`load_sweep`."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

__all__ = ["load_sweep"]


def _column(cells: list[str]) -> np.ndarray:
    """A column of ``samples.csv`` as the narrowest of int, bool, float or str arrays."""
    if cells and all(cell in ("True", "False") for cell in cells):
        return np.array([cell == "True" for cell in cells])
    for kind in (int, float):
        try:
            return np.array([kind(cell) for cell in cells], dtype=kind)
        except ValueError:
            continue
    return np.array(cells, dtype=str)


def load_sweep(directory: str | os.PathLike, *, dataframe: bool | None = None):
    """The samples of the sweep written into ``directory`` (its ``samples.csv``).

    Parameters
    ----------
    directory : str or PathLike
        A sweep's output directory (``uwsnake sweep --out``, ``run_sweep(out_dir=...)``).
    dataframe : bool, optional
        Keyword-only. True: a :class:`pandas.DataFrame` (pandas must be installed); False: a
        dict; None (default): a DataFrame when pandas is installed, else a dict.

    Returns
    -------
    pandas.DataFrame or dict of str to numpy.ndarray
        One row per sample, one column per column of ``samples.csv``: ``index``, ``seed``,
        the varied keys (named by the key; ``key[i]`` per entry of a list; the default
        sweep's ``drag_scale``, ``added_mass_scale``, ``current_x``, ``current_y``),
        ``diverged``, ``diverged_at``, ``simulated`` and the metrics. The dict maps each
        column, in that order, to a 1-D array of int, bool, float (NaN where the run has no
        value) or str.

    Raises
    ------
    ValueError
        If ``directory`` holds no readable ``samples.csv``, or ``dataframe=True`` without
        pandas.
    """
    path = Path(directory) / "samples.csv"
    try:
        with open(path, encoding="utf-8", newline="") as handle:
            lines = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(
            f"no sweep in {str(directory)!r}: {path.name} cannot be read ({error})"
        ) from None
    if not lines:
        raise ValueError(f"no sweep in {str(directory)!r}: {path.name} is empty")
    header, body = lines[0], lines[1:]
    for number, line in enumerate(body, start=2):
        if len(line) != len(header):
            raise ValueError(
                f"{str(path)!r} line {number}: {len(line)} cells for {len(header)} columns"
            )
    table = {name: _column([line[k] for line in body]) for k, name in enumerate(header)}
    if dataframe is False:
        return table
    try:
        import pandas
    except ImportError:
        if dataframe:
            raise ValueError(
                "load_sweep(dataframe=True) needs pandas: pip install 'uwsnake[tables]'"
            ) from None
        return table
    return pandas.DataFrame(table)
