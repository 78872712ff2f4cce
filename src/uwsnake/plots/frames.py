"""Which sample each frame of a run's animation shows (:func:`frame_indices`).

Frame ``k`` of a video of ``fps`` frames per second at ``speed`` times real time shows the
sample nearest to ``t0 + k speed / fps``; :class:`uwsnake.plots.animation.SwimAnimation`
draws those samples.
"""

from __future__ import annotations

import math

import numpy as np

from uwsnake.deprecation import keyword_only_after
from uwsnake.validation import check_real

__all__ = ["frame_indices"]


@keyword_only_after
def frame_indices(time: np.ndarray, fps: float = 25.0, *, speed: float = 1.0) -> np.ndarray:
    """Sample index shown in each frame of a video of ``fps`` frames/s at ``speed`` x real time.

    Parameters
    ----------
    time : ndarray, shape (N,)
        Increasing sample instants [s].
    fps : float
        Frames per second of the video.
    speed : float
        Playback speed relative to real time (2 plays twice as fast).

    Returns
    -------
    ndarray of int, shape (K + 1,)
        For frame ``k``, the sample nearest to ``time[0] + k speed / fps``, where
        ``K = floor((time[-1] - time[0]) fps / speed)``.

    Raises
    ------
    ValueError
        For ``fps`` or ``speed`` not finite and > 0, or an empty ``time``.
    """
    fps = check_real("fps", fps, positive=True)
    speed = check_real("speed", speed, positive=True)
    time = np.asarray(time, dtype=float)
    if time.ndim != 1 or time.size == 0:
        raise ValueError(f"time has shape {time.shape}; expected a non-empty 1-d array")
    step = speed / fps  # simulated seconds per frame
    span = float(time[-1] - time[0])
    count = math.floor(span / step + 1e-9) + 1
    instants = time[0] + step * np.arange(count)
    right = np.clip(np.searchsorted(time, instants), 1, max(time.size - 1, 1))
    left = right - 1
    if time.size == 1:
        return np.zeros(count, dtype=int)
    nearer_left = np.abs(instants - time[left]) <= np.abs(time[right] - instants)
    return np.where(nearer_left, left, right).astype(int)
