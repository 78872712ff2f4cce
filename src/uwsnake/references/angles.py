"""Angle wrapping: the one convention of uwsnake, ``[-pi, pi)``."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["wrap_angle"]


def wrap_angle(angle: float | np.ndarray) -> float | np.ndarray:
    """Wrap ``angle`` [rad] to ``[-pi, pi)`` (scalars stay scalars).

    Parameters
    ----------
    angle : float or numpy.ndarray
        Angle(s) [rad], any shape.

    Returns
    -------
    float or numpy.ndarray
        ``angle`` wrapped to ``[-pi, pi)`` [rad]: a float for a scalar, else an array of the
        same shape.

    Examples
    --------
    >>> import numpy as np
    >>> from uwsnake.references import wrap_angle
    >>> wrap_angle(np.array([np.pi, -np.pi, 3 * np.pi / 2])) / np.pi  # into [-pi, pi)
    array([-1. , -1. , -0.5])
    """
    wrapped = np.mod(np.asarray(angle, dtype=float) + math.pi, 2.0 * math.pi) - math.pi
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped
