"""Standard deviations and 95 % intervals from an information matrix, in log space.

The coefficients are fitted as ``z = log(c / c_0)``, so their intervals are taken in that
space, ``log c +- 1.96 std`` (Bates & Watts 1988, ch. 2: Gauss-Newton covariance
``s^2 (J^T J)^{-1}``), and mapped back only at the end: nothing overflows, and a standard
deviation too large to report (the interval would reach beyond the float range, or the
data do not determine the unknown at all) is *unbounded*.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "RELATIVE_RCOND",
    "UNBOUNDED_LOG_WIDTH",
    "Z_95",
    "log_interval",
    "stds_from_information",
    "stds_from_singular",
]

#: Two-sided 95 % quantile of the standard normal distribution.
Z_95 = 1.959963984540054
#: Singular values below this fraction of the largest count as zero (an undetermined
#: direction).
RELATIVE_RCOND = 1e-12
#: A 95 % half-width in log units beyond which an interval is reported as unbounded: a
#: factor e^50 either way says nothing, and e^709 would overflow.
UNBOUNDED_LOG_WIDTH = 50.0


def stds_from_singular(sigma: np.ndarray, vt: np.ndarray, *, scale: float) -> np.ndarray:
    """``s sqrt(sum_k (v_ki / sigma_k)^2)`` per unknown i, inf where a null direction enters.

    Parameters
    ----------
    sigma : ndarray, shape (g,)
        Singular values of the reduced Jacobian, largest first.
    vt : ndarray, shape (g, g)
        Rows: its right singular vectors.
    scale : float
        ``s``, the noise scale.

    Returns
    -------
    ndarray, shape (g,)
        The standard deviation of each unknown (in its scaled units).
    """
    sigma = np.asarray(sigma, dtype=float)
    if sigma.size == 0:
        return np.zeros(0)
    top = sigma[0] if sigma.size and sigma[0] > 0 else 0.0
    null = ~(sigma > top * RELATIVE_RCOND) | (sigma <= 0)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        weights = np.where(null[:, None], 0.0, vt / np.where(null, 1.0, sigma)[:, None])
        variance = np.sum(weights**2, axis=0) * scale**2
    undetermined = np.any(null[:, None] & (np.abs(vt) > 1e-9), axis=0)
    std = np.sqrt(variance)
    std[undetermined | ~np.isfinite(std)] = np.inf
    return std


def stds_from_information(information: np.ndarray, scale: float) -> np.ndarray:
    """Standard deviations ``s sqrt(diag(I^+))`` of a symmetric information matrix ``I``.

    ``I = J_r^T J_r``; its eigenvectors and the square roots of its eigenvalues are the
    right singular vectors and singular values of ``J_r`` (:func:`stds_from_singular`).

    Parameters
    ----------
    information : ndarray, shape (g, g)
        ``I = J_r^T J_r`` (residuals in noise units).
    scale : float
        ``s``, the noise scale.

    Returns
    -------
    ndarray, shape (g,)
        The standard deviation of each unknown; inf where ``I`` leaves it undetermined.
    """
    information = np.asarray(information, dtype=float)
    if information.size == 0:
        return np.zeros(0)
    values, vectors = np.linalg.eigh(0.5 * (information + information.T))
    order = np.argsort(values)[::-1]
    sigma = np.sqrt(np.clip(values[order], 0.0, None))
    return stds_from_singular(sigma, vectors[:, order].T, scale=scale)


def log_interval(value: float, std: float) -> tuple[float, float, float]:
    """The 95 % interval ``value exp(+-1.96 std)`` and its relative half-width ``sinh(1.96 std)``.

    Parameters
    ----------
    value : float
        The fitted coefficient (positive).
    std : float
        Standard deviation of ``log(value)`` (inf: undetermined).

    Returns
    -------
    low : float
        Lower end ``value exp(-1.96 std)``.
    high : float
        Upper end ``value exp(+1.96 std)``.
    half_width : float
        Relative half-width ``sinh(1.96 std)``. All three are ``(0, inf, inf)`` when the
        half-width in log units exceeds :data:`UNBOUNDED_LOG_WIDTH` (unbounded).
    """
    width = Z_95 * float(std)
    if not np.isfinite(width) or width > UNBOUNDED_LOG_WIDTH:
        return 0.0, float("inf"), float("inf")
    log_value = float(np.log(value))
    return (
        float(np.exp(log_value - width)),
        float(np.exp(log_value + width)),
        float(np.sinh(width)),
    )
