"""The L1 norm of a stable continuous-time LTI system (the L1-norm condition's building block).

``||G||_L1 = max_i sum_j (|D_ij| + int_0^inf |g_ij(t)| dt)`` with ``g(t) = C e^{At} B``
(Hovakimyan & Cao, *L1 Adaptive Control Theory*, SIAM 2010, appendix on L-norms of LTI systems):
the gain of the system from inputs to outputs in the L-infinity norm.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import control
import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from uwsnake.control.filters import zoh_discretize
from uwsnake.validation import check_real

__all__ = ["L1Norm", "l1_norm"]

#: Samples per fastest time constant ``1/max|eig(A)|`` of the impulse-response grid.
_SAMPLES_PER_TIME_CONSTANT = 20
#: Largest number of grid samples of one impulse response.
_MAX_SAMPLES = 2_000_000
#: Bisection steps locating a zero crossing inside one grid segment (2^-40 of a segment).
_ROOT_STEPS = 40
#: Grid segments evaluated at once (one matrix product per block of the impulse response).
_BLOCK = 64


class L1Norm(NamedTuple):
    """The L1 norm of a stable LTI system (:func:`l1_norm`).

    Attributes
    ----------
    value : float
        ``max_i sum_j (|D_ij| + int_0^inf |g_ij(t)| dt)``: the induced infinity-norm gain.
    rows : ndarray, shape (p,)
        The row sums; ``value`` is their maximum.
    truncation_bound : float
        Upper bound on the part of any row sum beyond ``horizon`` (left out of ``rows``).
    horizon : float
        Where the integration stopped [s].
    step : float
        Grid step of the impulse response [s].
    """

    value: float
    rows: np.ndarray
    truncation_bound: float
    horizon: float
    step: float


def _realisation(system: object, name: str) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of a continuous-time system given as a StateSpace/TransferFunction/tuple."""
    if isinstance(system, control.TransferFunction | control.StateSpace):
        if system.isdtime(strict=True):
            raise ValueError(f"{name} must be continuous-time (dt = 0); got dt={system.dt!r}")
        realised = control.ss(system)
        parts: Sequence[ArrayLike] = (realised.A, realised.B, realised.C, realised.D)
    elif isinstance(system, tuple | list) and len(system) == 4:
        parts = system
    else:
        raise ValueError(
            f"{name}={system!r} is not a system; valid: a continuous control.StateSpace or "
            "TransferFunction, or an (A, B, C, D) tuple"
        )
    a, b, c, d = (np.atleast_2d(np.asarray(p, dtype=float)) for p in parts)
    n = a.shape[0]
    if (
        a.shape != (n, n)
        or b.shape[0] != n
        or c.shape[1] != n
        or d.shape
        != (
            c.shape[0],
            b.shape[1],
        )
    ):
        raise ValueError(
            f"{name} has inconsistent shapes A {a.shape}, B {b.shape}, C {c.shape}, D {d.shape}"
        )
    for label, arr in zip("ABCD", (a, b, c, d), strict=True):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite; its {label} matrix has non-finite entries")
    return a, b, c, d


def _stability_margin(a: np.ndarray, name: str) -> float:
    """``-max Re eig(a)`` > 0, or ValueError naming the unstable pole."""
    eig = np.linalg.eigvals(a)
    worst = eig[np.argmax(eig.real)]
    if worst.real >= 0:
        raise ValueError(
            f"{name} must be stable (all poles in the open left half-plane); pole "
            f"{complex(worst):.6g} has real part {worst.real:.6g} >= 0"
        )
    return float(-worst.real)


def _tail_bound(a: np.ndarray, c: np.ndarray, alpha: float) -> Callable[[np.ndarray], np.ndarray]:
    """Return ``x -> bound on int_0^inf |c_i e^{a t} x| dt`` (any row i), per column of x.

    Cauchy-Schwarz with the weight ``e^{-eps t}``: ``int |y| <= sqrt(1/(2 eps))
    sqrt(x^T P x)``, ``(a + eps I)^T P + P (a + eps I) = -c^T c``, ``eps = alpha/2``
    (exact for a single real mode ``e^{-alpha t}``).
    """
    eps = 0.5 * alpha
    shifted = a + eps * np.eye(a.shape[0])
    p = scipy.linalg.solve_continuous_lyapunov(shifted.T, -c.T @ c)
    p = 0.5 * (p + p.T)
    return lambda x: np.sqrt(np.maximum(np.einsum("ij,ik,kj->j", x, p, x), 0.0) / (2.0 * eps))


def _segment_integrals(
    h0: np.ndarray, h1: np.ndarray, d0: np.ndarray, d1: np.ndarray, exact: np.ndarray, step: float
) -> np.ndarray:
    """``int |h|`` over grid segments from the exact segment integrals ``exact``.

    Without a sign change at the ends the segment's ``|int h|`` is exact. With one, the
    smaller lobe is taken from the cubic Hermite interpolant of ``h`` (values ``h0, h1``,
    slopes ``d0, d1``; error O(step^5) per crossing): ``int |h| = |l| + |exact - l|``.
    """
    out = np.abs(exact)
    cross = h0 * h1 < 0.0
    if not np.any(cross):
        return out
    y0, y1 = h0[cross], h1[cross]
    s0, s1 = step * d0[cross], step * d1[cross]

    def cubic(
        t: np.ndarray,
    ) -> np.ndarray:  # Hermite basis on [0, 1] (de Boor, A Practical Guide to Splines, ch. IV)
        return (
            y0 * (2 * t**3 - 3 * t**2 + 1)
            + s0 * (t**3 - 2 * t**2 + t)
            + y1 * (-2 * t**3 + 3 * t**2)
            + s1 * (t**3 - t**2)
        )

    lo, hi = np.zeros(y0.shape), np.ones(y0.shape)
    for _ in range(_ROOT_STEPS):  # bisection: the cubic changes sign on [0, 1]
        mid = 0.5 * (lo + hi)
        left = np.sign(cubic(mid)) == np.sign(y0)
        lo, hi = np.where(left, mid, lo), np.where(left, hi, mid)
    t = 0.5 * (lo + hi)
    # integral of the Hermite basis functions from 0 to t
    lobe = step * (
        y0 * (t**4 / 2 - t**3 + t)
        + s0 * (t**4 / 4 - 2 * t**3 / 3 + t**2 / 2)
        + y1 * (-(t**4) / 2 + t**3)
        + s1 * (t**4 / 4 - t**3 / 3)
    )
    out[cross] = np.abs(lobe) + np.abs(exact[cross] - lobe)
    return out


class _Block:
    """``_BLOCK`` grid segments of ``c e^{A t} x`` at once, from stacked powers of ``e^{A step}``.

    ``values`` stacks ``c E^j`` (j = 0 .. _BLOCK), ``slopes`` ``c A E^j`` and ``exact``
    ``c Phi(step) E^j`` (j < _BLOCK) with ``E = e^{A step}`` (Van Loan: ``Phi`` and ``E`` from
    one matrix exponential), so a block of the impulse response is three products.
    """

    def __init__(self, a: np.ndarray, c: np.ndarray, step: float) -> None:
        e_step, phi_step = zoh_discretize(a, np.eye(a.shape[0]), sample_time=step)
        powers = [np.eye(a.shape[0])]
        for _ in range(_BLOCK):
            powers.append(e_step @ powers[-1])
        self.values = np.vstack([c @ p for p in powers])
        self.slopes = np.vstack([c @ a @ p for p in powers])
        self.exact = np.vstack([c @ phi_step @ p for p in powers[:-1]])
        self.advance, self.step, self.outputs = powers[-1], step, c.shape[0]

    def integrals(self, x: np.ndarray) -> np.ndarray:
        """Row sums of ``int |c e^{A t} x|`` over the block's segments, shape (p,)."""
        shape = (-1, self.outputs, x.shape[1])
        h, dh = (self.values @ x).reshape(shape), (self.slopes @ x).reshape(shape)
        exact = (self.exact @ x).reshape(shape)
        segments = _segment_integrals(h[:-1], h[1:], dh[:-1], dh[1:], exact, self.step)
        return segments.sum(axis=(0, 2))


def l1_norm(system: object, *, tol: float = 1e-10, name: str = "system") -> L1Norm:
    """Return the L1 norm of a stable continuous-time LTI system (induced infinity-norm gain).

    ``||G||_L1 = max_i sum_j (|D_ij| + int_0^inf |g_ij(t)| dt)``, ``g(t) = C e^{At} B``
    (Hovakimyan & Cao 2010, appendix on L-norms of LTI systems).

    The impulse response is propagated exactly on a grid (step ``0.05 / max|eig(A)|``,
    one matrix exponential), :data:`_BLOCK` segments per matrix product; each segment's
    integral ``C Phi(step) e^{A t_k} B`` is exact (Van Loan 1978), and a segment whose ends
    differ in sign is split at the zero of the cubic Hermite interpolant. The integration
    stops at the end of the first block where the bound on the remaining tail
    (Cauchy-Schwarz with a Lyapunov weight, :func:`_tail_bound`) is below
    ``tol * max(1, value)``.

    Parameters
    ----------
    system : control.StateSpace or control.TransferFunction or tuple
        A continuous-time system, or ``(A, B, C, D)``.
    tol : float
        Keyword-only. Relative tolerance of the truncated tail, in (0, 1).
    name : str
        Keyword-only. Used in error messages.

    Returns
    -------
    L1Norm
        The norm, its row sums, the truncation bound and the grid.

    Raises
    ------
    ValueError
        If the system is not a continuous-time system with finite, consistent matrices, or
        is not stable; or ``tol`` is not in (0, 1).
    """
    tol = check_real("tol", tol, positive=True, maximum=1.0)
    a, b, c, d = _realisation(system, name)
    direct = np.abs(d).sum(axis=1)
    if a.shape[0] == 0:
        return L1Norm(float(direct.max(initial=0.0)), direct, 0.0, 0.0, 0.0)
    alpha = _stability_margin(a, name)
    step = 1.0 / (_SAMPLES_PER_TIME_CONSTANT * float(np.abs(np.linalg.eigvals(a)).max()))
    block = _Block(a, c, step)
    tail = _tail_bound(a, c, alpha)
    x = b.copy()  # e^{A t_k} B at the start of the block
    rows = direct.copy()
    for k in range(0, _MAX_SAMPLES, _BLOCK):
        bound = float(tail(x).sum())
        if bound <= tol * max(1.0, float(rows.max())):
            return L1Norm(float(rows.max()), rows, bound, k * step, step)
        rows += block.integrals(x)
        x = block.advance @ x
    raise ValueError(
        f"{name}: the impulse response did not decay below tol={tol:g} within "
        f"{_MAX_SAMPLES} samples (slowest decay rate {alpha:.3g} 1/s, step {step:.3g} s)"
    )
