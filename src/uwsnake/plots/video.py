"""Encode RGB frames as an MP4 video or an animated GIF with ffmpeg, atomically.

Frames are streamed to the ``ffmpeg`` executable bundled with the ``imageio-ffmpeg`` package
(:func:`imageio_ffmpeg.get_ffmpeg_exe`), so memory stays constant however many there are:
H.264 in an MP4 container for ``.mp4``, an animated GIF with one fixed 256-colour palette for
``.gif``. The output is written to a temporary file in the target's directory and renamed
onto the target only when complete.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import tempfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from uwsnake.io import atomic_path
from uwsnake.validation import check_real

__all__ = ["FORMATS", "GIF_MAX_FPS", "check_video_path", "write_video"]

#: Output formats by file suffix.
FORMATS = (".mp4", ".gif")
#: Highest GIF frame rate: GIF delays are in 1/100 s; browsers slow down delays below 2/100 s.
GIF_MAX_FPS = 50.0


def check_video_path(out_path: str | os.PathLike, *, fps: float | None = None) -> Path:
    """Check that a video can be written to ``out_path`` (at ``fps`` frames/s, if given).

    Parameters
    ----------
    out_path : str or PathLike
        Target file, ending in ``.mp4`` or ``.gif``, in a writable directory.
    fps : float, optional
        Frames per second (at most :data:`GIF_MAX_FPS` for a GIF).

    Returns
    -------
    Path
        ``out_path``.

    Raises
    ------
    ValueError
        For an unknown suffix, a directory that does not exist or cannot be written, a
        target that is a directory, an ``fps`` not finite and > 0, or a GIF above 50
        frames/s; the message names the path or ``fps``.
    """
    path = Path(out_path)
    if path.suffix.lower() not in FORMATS:
        raise ValueError(
            f"cannot write animation {str(path)!r}: unknown suffix {path.suffix!r}; "
            f"valid: {', '.join(FORMATS)}"
        )
    parent = path.parent
    if not parent.is_dir():
        raise ValueError(f"cannot write animation {str(path)!r}: {str(parent)!r} is no directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write animation {str(path)!r}: {str(parent)!r} is not writable")
    if path.is_dir():
        raise ValueError(f"cannot write animation {str(path)!r}: it is a directory")
    if fps is not None:
        fps = check_real("fps", fps, positive=True)
    if fps is not None and path.suffix.lower() == ".gif" and fps > GIF_MAX_FPS:
        raise ValueError(
            f"fps={fps:g} is too high for a GIF ({str(path)!r}): GIF frame delays are "
            f"in 1/100 s and browsers slow down those below 2/100 s; use fps <= 50 or .mp4"
        )
    return path


def write_video(
    out_path: str | os.PathLike,
    frames: Iterable[np.ndarray],
    *,
    size: tuple[int, int],
    fps: float,
    palette_sample: np.ndarray | None = None,
) -> Path:
    """Encode ``frames`` into ``out_path`` (``.mp4`` or ``.gif``, by suffix), atomically.

    Parameters
    ----------
    out_path : str or PathLike
        Target file.
    frames : iterable of ndarray, shape (height, width, 3), uint8
        RGB frames, consumed one at a time.
    size : tuple of int
        Frame size (width, height) [pixels]; even for an MP4.
    fps : float
        Frames per second.
    palette_sample : ndarray, shape (h, w, 3), uint8, optional
        For a GIF: an image whose 256 median-cut colours become the palette of every frame
        (e.g. the first and last frames stacked); required for ``.gif``.

    Returns
    -------
    Path
        The encoded video, ``out_path`` as a Path.

    Raises
    ------
    ValueError
        See :func:`check_video_path`; also for a GIF without ``palette_sample``.
    RuntimeError
        If ffmpeg fails (with its error output) or imageio-ffmpeg is missing.
    """
    path = check_video_path(out_path, fps=fps)
    sample = None
    if path.suffix.lower() == ".gif":
        if palette_sample is None:
            raise ValueError(f"writing the GIF {str(path)!r} needs a palette_sample image")
        sample = palette_sample
    with atomic_path(path) as tmp:
        if sample is None:
            _run_ffmpeg(tmp, frames, size, fps, _mp4_options())
        else:
            with tempfile.TemporaryDirectory(prefix="uwsnake-gif-") as scratch:
                palette = Path(scratch) / "palette.png"
                _write_palette(sample, palette)
                _run_ffmpeg(tmp, frames, size, fps, _gif_options(), palette=palette)
    return path


def _write_palette(sample: np.ndarray, path: Path) -> None:
    """A 16 x 16 PNG of the 256 median-cut colours of ``sample`` (for ffmpeg's paletteuse)."""
    from PIL import Image

    quantised = Image.fromarray(sample).quantize(
        colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE
    )
    palette = quantised.getpalette()
    if palette is None:  # a quantised image is always in palette mode
        raise RuntimeError("PIL gave no palette for the GIF's palette sample")
    colours = np.array(palette[: 3 * 256], dtype=np.uint8)
    colours = np.resize(colours, 3 * 256).reshape(16, 16, 3)
    Image.fromarray(colours, "RGB").save(path, format="PNG")


def _run_ffmpeg(
    path: Path,
    frames: Iterable[np.ndarray],
    size: tuple[int, int],
    fps: float,
    options: list[str],
    palette: Path | None = None,
) -> None:
    try:
        import imageio_ffmpeg
    except ImportError:
        raise RuntimeError(
            "writing animations needs the imageio-ffmpeg package (pip install imageio-ffmpeg)"
        ) from None

    width, height = size
    command = [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-loglevel", "error", "-y"]
    command += ["-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}"]
    command += ["-framerate", f"{fps:.10g}", "-i", "pipe:0"]
    if palette is not None:
        command += ["-i", str(palette), "-lavfi", "[0:v][1:v]paletteuse=dither=none"]
    command += [*options, str(path)]
    with tempfile.TemporaryFile() as log:
        process = subprocess.Popen(
            command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=log
        )
        stdin = process.stdin
        assert stdin is not None  # stdin=PIPE
        try:
            try:
                for frame in frames:
                    stdin.write(frame.tobytes())
                stdin.close()
            except BrokenPipeError:
                pass
            status = process.wait()
        except BaseException:
            process.kill()
            with contextlib.suppress(OSError):
                stdin.close()
            process.wait()
            raise
        if status != 0:
            log.seek(0)
            message = log.read().decode(errors="replace").strip()
            raise RuntimeError(f"ffmpeg failed (exit status {status}): {message}")


def _mp4_options() -> list[str]:
    return ["-an", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "20"] + [
        "-preset",
        "medium",
        "-movflags",
        "+faststart",
        "-f",
        "mp4",
    ]


def _gif_options() -> list[str]:
    return ["-loop", "0", "-f", "gif"]
