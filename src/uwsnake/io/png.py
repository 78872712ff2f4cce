"""Write figures as PNG files, atomically; encode an image as PNG bytes, fast.

Takes any object with matplotlib's ``Figure.savefig`` (matplotlib is not imported here), so
the run directory can be written by :mod:`uwsnake.io.rundir` from figures made above it.
:func:`encode_png` writes an 8-bit RGB(A) image as a PNG file without row filters, one zlib
stream at a chosen level: for the flat colours of a plot, at level 1, a quarter of the time
Pillow's encoder (which tries every row filter) takes, and smaller files than it writes at
that level.
"""

from __future__ import annotations

import os
import struct
import zlib
from pathlib import Path

import numpy as np

from uwsnake.io.files import atomic_write

__all__ = ["DPI", "encode_png", "save_figure"]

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


#: The eight bytes every PNG file starts with (PNG specification, W3C 2003, section 5.2).
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _chunk(kind: bytes, data: bytes) -> bytes:
    """A PNG chunk: length, type, data, CRC-32 of type and data (PNG spec, section 5.3)."""
    crc = zlib.crc32(data, zlib.crc32(kind))
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)


def encode_png(pixels: np.ndarray, *, dpi: float = DPI, level: int = 1) -> bytes:
    """``pixels`` as a PNG file: 8-bit RGB, or RGBA where some pixel is not opaque.

    Parameters
    ----------
    pixels : ndarray of uint8, shape (height, width, 3 or 4)
        The image, top row first (RGBA: straight, not premultiplied, alpha).
    dpi : float
        Resolution written in the file's ``pHYs`` chunk [dots per inch].
    level : int
        The zlib compression level, 0 (none) to 9 (smallest).

    Returns
    -------
    bytes
        The PNG file (no row filters: PNG spec, section 9.2, filter type 0).

    Raises
    ------
    ValueError
        For an array that is not 8-bit RGB(A), or a level outside 0..9.
    """
    pixels = np.asarray(pixels)
    if pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[2] not in (3, 4):
        raise ValueError(
            f"pixels of dtype {pixels.dtype} and shape {pixels.shape} are not an 8-bit "
            "RGB or RGBA image of shape (height, width, 3 or 4)"
        )
    if isinstance(level, bool) or not isinstance(level, int) or not 0 <= level <= 9:
        raise ValueError(f"level={level!r} is not a zlib compression level (0..9)")
    if pixels.shape[2] == 4 and bool((pixels[..., 3] == 255).all()):
        pixels = pixels[..., :3]  # opaque: the alpha channel says nothing
    height, width, channels = pixels.shape
    rows = np.zeros((height, 1 + width * channels), dtype=np.uint8)  # filter byte 0 per row
    rows[:, 1:] = pixels.reshape(height, width * channels)
    colour_type = 2 if channels == 3 else 6  # truecolour, truecolour with alpha (11.2.2)
    header = struct.pack(">IIBBBBB", width, height, 8, colour_type, 0, 0, 0)
    per_metre = round(dpi / 0.0254)  # pHYs: pixels per metre, unit 1 (11.3.5.3)
    return b"".join(
        [
            PNG_SIGNATURE,
            _chunk(b"IHDR", header),
            _chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1)),
            _chunk(b"IDAT", zlib.compress(rows.data, level)),
            _chunk(b"IEND", b""),
        ]
    )
