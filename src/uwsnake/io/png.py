"""Write figures as PNG files, atomically.

Takes any object with matplotlib's ``Figure.savefig`` (matplotlib is not imported here), so
the run directory can be written by :mod:`uwsnake.io.rundir` from figures made above it.
"""

from __future__ import annotations

import os
from pathlib import Path

from uwsnake.io.files import atomic_write

__all__ = ["DPI", "save_figure"]

#: Resolution of the PNG files written by :func:`save_figure` [dots per inch].
DPI = 120


def save_figure(fig: object, path: str | os.PathLike) -> Path:
    """Write ``fig`` as a PNG at :data:`DPI`, atomically.

    The image goes to a temporary file in the target's directory, which then replaces the
    target (:func:`os.replace`), so readers never see a partial file; on any error the
    temporary file is removed. Nothing is closed or registered globally.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or path-like
        Target file; its suffix must be ``.png``.

    Returns
    -------
    Path
        The PNG file written (``path`` as a Path).

    Raises
    ------
    ValueError
        For a suffix other than ``.png`` or a ``fig`` that is not a Figure.
    OSError
        If the directory does not exist or cannot be written; the message names ``path``.
    """
    savefig = getattr(fig, "savefig", None)
    if not callable(savefig):
        raise ValueError(f"fig={fig!r} is not a matplotlib Figure")
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"cannot save figure to {str(path)!r}: the file name must end in .png")
    with atomic_write(path, "wb") as stream:
        savefig(stream, format="png", dpi=DPI)
    return path
