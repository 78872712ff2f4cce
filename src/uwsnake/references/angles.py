"""Angle wrapping: the one convention of uwsnake, ``[-pi, pi)``."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["wrap_angle"]


def wrap_angle(angle: float | np.ndarray) -> float | np.ndarray:
    """Wrap ``angle`` [rad] to ``[-pi, pi)`` (scalars stay scalars)."""
    wrapped = np.mod(np.asarray(angle, dtype=float) + math.pi, 2.0 * math.pi) - math.pi
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped
