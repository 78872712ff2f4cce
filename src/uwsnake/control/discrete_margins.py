"""Gain, phase and delay margins of a discrete-time SISO loop, from its exact frequency response.

The loop ``L`` (negative feedback, closed loop ``1 / (1 + L)``) is given in state space; its
response ``L(e^{j omega T})`` is evaluated exactly (complex Schur form, then back
substitution) on a log grid below the Nyquist frequency and its crossings are refined by root
finding. The gain limits are the real-axis crossings confirmed by the closed loop's
eigenvalues (python-control's polynomial ``stability_margins`` finds spurious crossings:
docs/l1-margins.md); the delay margin is ``min_c PM_c / omega_c`` over the unit-circle
crossings (Astrom & Murray, *Feedback Systems*, section on stability margins).
:mod:`uwsnake.control.l1_margins` forms the loops of a joint controller that this measures.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import control
import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike

__all__ = ["REGIMES", "Margins", "loop_margins"]

#: ``Margins.regime``: of a linear controller, or of the linear regime of a limited one.
REGIMES = ("linear", "below the actuator limits")

#: Relative accuracy of a gain margin (eigenvalue bisection).
_CONFIRM = 1e-9
#: Relative half-width of the bracket around a candidate critical gain.
_BRACKET = 1e-2
#: Frequency grid of the loop's response: decades below the Nyquist frequency, points.
_DECADES, _POINTS = 5.0, 3000


class Margins(NamedTuple):
    """Margins of one broken loop ``L`` (:func:`loop_margins`, :func:`joint_margins`).

    Attributes
    ----------
    stable : bool
        Whether the nominal loop ``1 / (1 + L)`` is stable (if not, the margins are 0 / NaN).
    gain_lower, gain_upper : float
        The loop stays stable for a gain ``k`` in front of ``L`` in ``(gain_lower,
        gain_upper)`` (0 and inf when unbounded); at a joint, the actuator's efficiency.
    gain_margin_db : float
        ``20 log10 min(gain_upper, 1 / gain_lower)`` [dB].
    phase_margin : float
        Phase margin at the crossover that sets the delay margin [deg].
    crossover : float
        That gain-crossover frequency [rad/s] (NaN if ``|L| != 1`` at all frequencies).
    delay_margin : float
        Largest tolerated delay in the loop [s] (inf without crossover).
    delay_margin_samples : float
        ``delay_margin / T``.
    regime : str
        One of :data:`REGIMES`: of a linear controller, or below a limited one's limits.
    """

    stable: bool
    gain_lower: float
    gain_upper: float
    gain_margin_db: float
    phase_margin: float
    crossover: float
    delay_margin: float
    delay_margin_samples: float
    regime: str = REGIMES[0]


def _radius(a: np.ndarray) -> float:
    return float(np.abs(np.linalg.eigvals(a)).max())


def _boundary(stable: Callable[[float], bool], gain: float) -> float | None:
    """The stability boundary near ``gain`` (eigenvalue bisection), or None if there is none."""
    inner, outer = (gain * (1 - _BRACKET), gain * (1 + _BRACKET))
    if gain < 1.0:
        inner, outer = outer, inner
    if not stable(inner) or stable(outer):
        return None
    while abs(outer - inner) > _CONFIRM * gain:
        mid = 0.5 * (inner + outer)
        inner, outer = (mid, outer) if stable(mid) else (inner, mid)
    return 0.5 * (inner + outer)


def _gain_limits(stable: Callable[[float], bool], critical: list[float]) -> tuple[float, float]:
    """The stable gain interval around 1 from the candidate critical gains.

    Each candidate (a real-axis crossing of the Nyquist plot) is confirmed by ``stable(gain)``
    (eigenvalues); the first confirmed one on each side of 1 bounds the interval.
    """
    above = (_boundary(stable, g) for g in sorted(g for g in critical if g > 1.0))
    below = (_boundary(stable, g) for g in sorted((g for g in critical if g < 1.0), reverse=True))
    upper = next((g for g in above if g is not None), math.inf)
    lower = next((g for g in below if g is not None), 0.0)
    return float(lower), float(upper)


def _evaluator(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, sample_time: float
) -> Callable[[ArrayLike], np.ndarray]:
    """``omega -> L(e^{j omega T}) = c (z I - a)^-1 b`` of a SISO discrete system.

    Complex Schur form ``a = U T U^H`` once (backward stable; Golub & Van Loan, ch. 7), then
    back substitution of ``(z I - T) y = U^H b``, vectorised over the frequencies.
    """
    t, u = scipy.linalg.schur(a, output="complex")
    rhs, out = u.conj().T @ b[:, 0], c[0] @ u

    def evaluate(omega: ArrayLike) -> np.ndarray:
        z = np.exp(1j * np.atleast_1d(np.asarray(omega, dtype=float)) * sample_time)
        y = np.empty((t.shape[0], z.size), dtype=complex)
        for i in range(t.shape[0] - 1, -1, -1):
            y[i] = (rhs[i] + t[i, i + 1 :] @ y[i + 1 :]) / (z - t[i, i])
        return out @ y

    return evaluate


def _crossings(score: Callable[[ArrayLike], np.ndarray], omega: np.ndarray) -> list[float]:
    """Zeros of the real function ``score`` of frequency: sign changes on the grid, refined."""
    values = score(omega)
    index = np.nonzero(values[:-1] * values[1:] < 0)[0]
    return [
        scipy.optimize.brentq(lambda w: float(score(w)[0]), omega[i], omega[i + 1], xtol=1e-13)
        for i in index
    ]


def _discrete_siso(
    system: control.StateSpace | control.TransferFunction,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """(A, B, C, D, T) of a discrete-time SISO python-control system, or ValueError."""
    if not isinstance(system, control.StateSpace | control.TransferFunction):
        raise ValueError(f"system={system!r} is not a python-control StateSpace/TransferFunction")
    if not system.isdtime(strict=True) or system.ninputs != 1 or system.noutputs != 1:
        raise ValueError(
            f"system must be a discrete-time SISO loop (dt > 0, 1 x 1); got dt={system.dt!r}, "
            f"{system.noutputs} x {system.ninputs}"
        )
    system = control.ss(system)
    a, b, c, d = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C, system.D))
    if not all(np.all(np.isfinite(m)) for m in (a, b, c, d)):
        raise ValueError("system must have finite matrices")
    return a, b, c, d, float(system.dt)


def loop_margins(
    system: control.StateSpace | control.TransferFunction, *, gains: bool = True
) -> Margins:
    """Gain, phase and delay margins of a discrete-time SISO loop ``L`` (loop ``1 / (1 + L)``).

    The Nyquist plot ``L(e^{j omega T})``, ``0 <= omega <= pi / T``, is evaluated exactly
    from the state space on a log grid (:data:`_POINTS` points over :data:`_DECADES`
    decades below ``pi / T``) and its crossings are refined by root finding:

    - gain limits: the real-axis crossings ``L = -1/k`` give candidate critical gains,
      each confirmed by the eigenvalues of the closed loop ``A - k B C / (1 + k D)``;
    - delay margin: ``min_c ((PM_c mod 360 deg) / omega_c)`` over the unit-circle crossings
      ``|L| = 1`` (Astrom & Murray, *Feedback Systems*, section on stability margins); a
      delay of ``tau`` multiplies ``L`` by ``e^{-j omega tau}``, ``z^-d`` for ``tau = d T``.

    Parameters
    ----------
    system : control.StateSpace or control.TransferFunction
        Discrete-time SISO loop transfer ``L`` with the negative-feedback sign.
    gains : bool
        Keyword-only. Compute the gain limits (False: NaN, only the delay margin).

    Returns
    -------
    Margins
        The gain limits, phase and delay margins and the crossing frequencies.

    Raises
    ------
    ValueError
        If ``system`` is not a discrete-time SISO python-control system with finite matrices.
    """
    a, b, c, d, sample_time = _discrete_siso(system)

    def stable(gain: float) -> bool:  # e = -k y, y = C x + D e
        return _radius(a - gain * (b @ c) / (1.0 + gain * d[0, 0])) < 1.0

    if not stable(1.0):
        return Margins(False, *(math.nan,) * 5, 0.0, 0.0)
    strictly = _evaluator(a, b, c, sample_time)

    def loop(omega: ArrayLike) -> np.ndarray:
        return strictly(omega) + d[0, 0]

    nyquist = math.pi / sample_time
    omega = np.logspace(math.log10(nyquist) - _DECADES, math.log10(nyquist), _POINTS)
    # real-axis crossings of the Nyquist plot, including z = 1 and z = -1 (L real there)
    lower, upper = math.nan, math.nan
    if gains:
        phase_cross = [*_crossings(lambda w: loop(w).imag, omega), 0.0, nyquist]
        candidates = [-1.0 / v.real for v in loop(phase_cross) if v.real < 0]
        lower, upper = _gain_limits(stable, candidates)
    delays = []
    for w in _crossings(lambda w: np.abs(loop(w)) - 1.0, omega):
        phase = math.degrees(np.angle(loop(w)[0])) + 180.0  # PM at this crossover
        delays.append((math.radians(phase % 360.0) / w, phase, w))  # tau = PM / omega_c
    delay, phase, crossover = min(delays, default=(math.inf, math.nan, math.nan))
    worst = min(upper, math.inf if lower == 0 else 1.0 / lower)
    return Margins(
        True,
        lower,
        upper,
        20.0 * math.log10(worst),
        float(phase),
        float(crossover),
        float(delay),
        float(delay / sample_time),
    )
