"""The L1 architecture for an unknown input gain: ``u = -K D(s) eta_hat`` (generic).

For the plant ``x' = A_m x + b_m (omega u + sigma_m) + b_um sigma_um`` whose input gain
``omega`` is only known to lie in ``[omega_l, omega_u]``, the L1 controller's predictor uses
a nominal ``omega_0`` and the control law (Xargay, Hovakimyan & Cao 2010, eq. (9);
Hovakimyan & Cao 2010, Sec. 3.3) is

    ``u = -K D(s) eta_hat``,  ``eta_hat = omega_0 u_fb + sigma_hat_m + H_m^-1 H_um sigma_hat_um``

around the reference feedforward ``K_g r / omega_0`` (``u = K_g r / omega_0 + u_fb``; the
paper's law keeps ``K_g r`` outside the filter, so the filter does not delay the gait).
Closed on itself the law is ``u_fb = -C_0(s) (...) / omega_0`` with
``C_0 = omega_0 K D (1 + omega_0 K D)^-1``: the generic
:class:`~uwsnake.control.l1.L1AdaptiveController` with ``C1 = C2 = C_0`` and
``input_gain = omega_0``. On the plant with gain ``omega`` the uncertainty (including
``(omega - omega_0) u``) is then removed through

    ``C(s) = omega K D(s) (1 + omega K D(s))^-1``,

a filter that depends on the true gain: low-pass with ``C(0) = 1`` when ``D`` has a pole at
``s = 0``, and stable for every ``omega`` of the set when the design passes
:func:`InputGainDesign` 's check. With ``D = 1/s``, ``C(s) = omega K / (s + omega K)``: a
joint at half efficiency (``omega = 0.5``) sees half the filter bandwidth.

References
----------
.. [1] E. Xargay, N. Hovakimyan and C. Cao, "L1 adaptive controller for multi-input
   multi-output systems in the presence of nonlinear unmatched uncertainties", Proc. American
   Control Conference, 2010, pp. 874-879.
.. [2] N. Hovakimyan and C. Cao, *L1 Adaptive Control Theory*, SIAM, 2010, Ch. 2-3 (the
   filter ``C(s) = omega k D(s) / (1 + omega k D(s))`` for an unknown input gain).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from uwsnake.control.filters import LowPassFilter
from uwsnake.validation import check_real

if TYPE_CHECKING:
    import control

__all__ = ["InputGainDesign", "integrator_filter"]

#: Relative size below which the constant coefficient of D's denominator counts as zero.
_INTEGRATOR_RTOL = 1e-12


def integrator_filter(poles=()) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Return ``D(s) = (1/s) prod(-p_i / (s - p_i))`` as ``(num, den)``, highest power first.

    Parameters
    ----------
    poles : sequence of float
        Extra real poles [rad/s], each < 0 (none: ``D = 1/s``).

    Returns
    -------
    num : tuple of float
        ``D``'s numerator coefficients, highest power first.
    den : tuple of float
        ``D``'s denominator coefficients, highest power first.
    """
    values = np.asarray(poles, dtype=float).ravel()
    if not np.all(values < 0):  # NaN fails too
        raise ValueError(
            f"poles={poles!r} is out of range; valid: a list of finite reals < 0 [rad/s]"
        )
    den = np.polymul(np.poly(values), [1.0, 0.0])  # s prod(s - p_i)
    return (float(np.prod(-values)),), tuple(float(v) for v in den)


class InputGainDesign:
    """``K``, ``D(s)``, the nominal input gain and its set: the filter of the unknown-gain L1.

    Parameters
    ----------
    gain : float
        ``K`` > 0 (scalar, the same for every channel) [units of 1/D, rad/s for D = 1/s].
    D : tuple of (array_like, array_like), optional
        Keyword-only. ``D(s) = num(s) / den(s)``, strictly proper with a pole at ``s = 0``
        (so that ``C(0) = 1``); default ``1/s`` (:func:`integrator_filter`).
    nominal : float, optional
        Keyword-only. ``omega_0`` > 0 of the predictor (default 1).
    gain_set : tuple of float, optional
        Keyword-only. ``(omega_l, omega_u)``, ``0 < omega_l <= omega_0 <= omega_u``;
        default ``(nominal, nominal)``.

    Attributes
    ----------
    gain, nominal : float
        The validated ``gain`` K and ``nominal`` omega_0.
    gain_set : tuple of float
        The validated ``(omega_l, omega_u)``.
    D_num, D_den : ndarray
        Coefficients of ``D`` (highest power first, ``D_den`` monic).

    Raises
    ------
    ValueError
        If a value is out of range, ``D`` is not strictly proper or has no pole at 0, or
        ``C(s)`` is unstable for some ``omega`` in the set (the message names it).
    """

    def __init__(self, gain, *, D=None, nominal=1.0, gain_set=None) -> None:
        self.gain = check_real("gain", gain, positive=True)
        self.nominal = check_real("nominal", nominal, positive=True)
        low, high = (self.nominal, self.nominal) if gain_set is None else gain_set
        low = check_real("gain_set[0]", low, positive=True)
        high = check_real("gain_set[1]", high, positive=True)
        if not low <= self.nominal <= high:
            raise ValueError(
                f"gain_set={gain_set!r} must contain nominal={self.nominal!r}; valid: "
                "omega_l <= nominal <= omega_u"
            )
        self.gain_set = (low, high)
        num, den = integrator_filter() if D is None else D
        num = np.trim_zeros(np.asarray(num, dtype=float).ravel(), "f")
        den = np.trim_zeros(np.asarray(den, dtype=float).ravel(), "f")
        if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))) or num.size == 0:
            raise ValueError(f"D={D!r} must have finite coefficients and a nonzero numerator")
        if num.size >= den.size:
            raise ValueError(
                f"D={D!r} must be strictly proper; numerator degree {num.size - 1}, "
                f"denominator degree {den.size - 1}"
            )
        if abs(den[-1]) > _INTEGRATOR_RTOL * np.abs(den).max() or num[-1] == 0.0:
            raise ValueError(
                f"D={D!r} must have a pole at s = 0 and no zero there (then C(0) = 1); "
                f"got den(0) = {den[-1]:.3g}, num(0) = {num[-1]:.3g}"
            )
        self.D_num, self.D_den = num / den[0], np.r_[den[:-1], 0.0] / den[0]
        self._check_stable()

    def characteristic(self, omega: float) -> np.ndarray:
        """Coefficients of ``den_D(s) + omega K num_D(s)``, whose roots are C's poles.

        Parameters
        ----------
        omega : float
            The input gain.

        Returns
        -------
        numpy.ndarray
            The polynomial's coefficients, highest power first.
        """
        padded = np.zeros(self.D_den.size)
        padded[-self.D_num.size :] = self.D_num
        return self.D_den + omega * self.gain * padded  # 1 + omega K D = 0

    def filter(self, omega: float | None = None) -> LowPassFilter:
        """``C(s) = omega K D (1 + omega K D)^-1`` for the input gain ``omega`` (None: omega_0).

        Parameters
        ----------
        omega : float, optional
            The input gain, > 0; default None, the nominal gain omega_0.

        Returns
        -------
        ~uwsnake.control.filters.LowPassFilter
            The filter ``C``.
        """
        omega = self.nominal if omega is None else check_real("omega", omega, positive=True)
        return LowPassFilter(
            (omega * self.gain * self.D_num, self.characteristic(omega)), name="C"
        )

    def loop(self, omega: float | None = None) -> control.TransferFunction:
        """The loop ``omega K D(s)`` whose unity feedback gives :meth:`filter` (margins).

        Parameters
        ----------
        omega : float, optional
            The input gain, > 0; default None, the nominal gain omega_0.

        Returns
        -------
        control.TransferFunction
            The continuous-time loop transfer.
        """
        omega = self.nominal if omega is None else check_real("omega", omega, positive=True)
        import control  # python-control loads only when a system is asked for

        return control.tf(omega * self.gain * self.D_num, self.D_den)

    def _check_stable(self) -> None:
        """Raise unless C is stable for every omega in the set (exact: no axis crossing)."""
        low, high = self.gain_set
        poles = np.roots(self.characteristic(low))
        if poles.real.max() >= 0:
            raise ValueError(
                f"C(s) is unstable at omega = {low:g} (gain_set={self.gain_set!r}): pole "
                f"{complex(poles[np.argmax(poles.real)]):.4g}; valid: a smaller gain K"
            )

        # a pole crosses the imaginary axis at s = j y where den(jy) + omega K num(jy) = 0:
        # Im(den(jy) conj(num(jy))) = 0 and omega = -Re(den conj(num)) / (K |num|^2)
        def at_jy(poly: np.ndarray, sign: float) -> np.ndarray:  # poly(s) at s = +-j y
            return poly * (sign * 1j) ** np.arange(poly.size)[::-1]

        crossing = np.imag(np.polymul(at_jy(self.D_den, 1.0), at_jy(self.D_num, -1.0)))
        crossing = np.trim_zeros(crossing, "f")
        for y in np.roots(crossing) if crossing.size > 1 else ():
            if abs(y.imag) > 1e-9 * max(1.0, abs(y)) or y.real <= 0:
                continue
            a, b = np.polyval(self.D_den, 1j * y.real), np.polyval(self.D_num, 1j * y.real)
            omega = -(a * np.conj(b)).real / (self.gain * abs(b) ** 2)
            if low <= omega <= high:
                raise ValueError(
                    f"C(s) has a pole on the imaginary axis (s = {y.real:.4g}j) at omega = "
                    f"{omega:.4g}, inside gain_set={self.gain_set!r}; valid: a smaller gain K"
                )

    def __repr__(self) -> str:
        return (
            f"InputGainDesign(gain={self.gain!r}, D=({self.D_num.tolist()}, "
            f"{self.D_den.tolist()}), nominal={self.nominal!r}, gain_set={self.gain_set!r})"
        )
