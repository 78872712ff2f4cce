"""SISO low-pass filters for the L1 adaptive controller, and exact zero-order-hold discretisation.

The L1 controller filters piecewise-constant estimates (paper Sec. 3.1, ``C1(s)``, ``C2(s)``).
Because the filter input is held constant over each sample period, the zero-order-hold (ZOH)
discretisation is exact: the discrete filter reproduces the continuous filter at the sample
instants, with no approximation.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, TypeAlias, TypeGuard

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from uwsnake.validation import check_integer, check_real

if TYPE_CHECKING:
    import control

__all__ = ["LowPassFilter", "is_transfer_function", "zoh_discretize"]

#: A SISO continuous-time transfer function as the designs take it: a python-control
#: ``TransferFunction`` or ``(num, den)`` coefficient lists, highest power first.
TransferFunctionLike: TypeAlias = "control.TransferFunction | Sequence[ArrayLike]"

#: Tolerance on the DC gain: a low-pass filter of the L1 controller must have C(0) = 1.
DC_GAIN_TOL = 1e-9


def zoh_discretize(
    a: np.ndarray, b: np.ndarray, *, sample_time: float
) -> tuple[np.ndarray, np.ndarray]:
    r"""Return the exact ZOH discretisation ``(e^{a T}, int_0^T e^{a s} ds b)``.

    Parameters
    ----------
    a : ndarray, shape (n, n)
        Continuous-time state matrix.
    b : ndarray, shape (n, m)
        Continuous-time input matrix.
    sample_time : float
        Hold period T [s], finite and > 0 (keyword-only).

    Returns
    -------
    a_d : ndarray, shape (n, n)
        ``e^{a T}``.
    b_d : ndarray, shape (n, m)
        ``int_0^T e^{a s} ds b``, so that ``x((k+1)T) = a_d x(kT) + b_d u_k`` for an input
        held at ``u_k`` on ``[kT, (k+1)T)``.

    Notes
    -----
    One matrix exponential of the augmented matrix (Van Loan 1978, Theorem 1):

    .. math:: \exp\left(\begin{bmatrix} a & b \\ 0 & 0 \end{bmatrix} T\right)
              = \begin{bmatrix} e^{aT} & \int_0^T e^{as}\,ds\, b \\ 0 & I \end{bmatrix}
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    n, m = a.shape[0], b.shape[1]
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = a * sample_time
    aug[:n, n:] = b * sample_time
    # Van Loan (1978), Thm. 1: expm of the augmented [[a, b], [0, 0]] T gives (e^{aT}, Phi b)
    e = scipy.linalg.expm(aug)
    return e[:n, :n].copy(), e[:n, n:].copy()


def is_transfer_function(system: object) -> TypeGuard[control.TransferFunction]:
    """Whether ``system`` is a ``control.TransferFunction`` (without importing python-control).

    A program that has not imported python-control cannot hold one of its objects, so the
    check costs no import (python-control and its plotting take about 0.5 s to load).

    Parameters
    ----------
    system : object
        Any value.

    Returns
    -------
    bool
        True for a ``control.TransferFunction``.
    """
    control = sys.modules.get("control")
    return control is not None and isinstance(system, control.TransferFunction)


def _coefficients(system: object, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Return (num, den) of a SISO continuous-time filter given in any accepted form."""
    if isinstance(system, LowPassFilter):
        return system.num, system.den
    if is_transfer_function(system):
        if system.ninputs != 1 or system.noutputs != 1:
            raise ValueError(
                f"{name} must be a SISO transfer function; got {system.noutputs} outputs x "
                f"{system.ninputs} inputs"
            )
        if system.isdtime(strict=True):
            raise ValueError(f"{name} must be continuous-time (dt = 0); got dt={system.dt!r}")
        return (
            np.asarray(system.num[0][0], dtype=float).ravel(),
            np.asarray(system.den[0][0], dtype=float).ravel(),
        )
    if isinstance(system, tuple | list) and len(system) == 2:
        try:
            num = np.asarray(system[0], dtype=float)
            den = np.asarray(system[1], dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"{name}=(num, den) must be two lists of real coefficients: {exc}"
            ) from None
        if num.ndim != 1 or den.ndim != 1 or num.size == 0 or den.size == 0:
            raise ValueError(
                f"{name}=(num, den) must be two non-empty 1-d coefficient lists (highest power "
                f"first); got shapes {num.shape} and {den.shape}"
            )
        return num, den
    raise ValueError(
        f"{name}={system!r} is not a filter; valid: a SISO control.TransferFunction or a "
        "(num, den) tuple of coefficient lists"
    )


class LowPassFilter:
    """A stable, strictly proper SISO low-pass filter ``C(s) = num(s) / den(s)`` with C(0) = 1.

    Parameters
    ----------
    system : control.TransferFunction or tuple of (array_like, array_like) or LowPassFilter
        The filter: a SISO continuous-time transfer function, or ``(num, den)`` coefficient
        lists with the highest power first (as in ``control.tf``).
    name : str, optional
        Name used in error messages (e.g. ``"C1"``), default ``"filter"``.

    Raises
    ------
    ValueError
        If a coefficient is not finite, the filter is not strictly proper, a pole is not in
        the open left half-plane, or the DC gain differs from 1 by more than 1e-9.
    TypeError
        If ``system`` is of another type.

    Notes
    -----
    The denominator is normalised to be monic, ``den(s) = s^n + a_1 s^{n-1} + ... + a_n``.
    The state-space realisation is the controllable canonical form with the state
    ``q = [w, w', ..., w^{(n-1)}]``, ``w = v / den(s)`` (``v`` the input). Filtering ``M``
    signals means ``M`` identical parallel channels (``C(s) I_M``).

    Examples
    --------
    >>> f = LowPassFilter(([75.0], [1.0, 20.0, 75.0]), name="C1")
    >>> f.relative_degree, f.dc_gain
    (2, 1.0)
    """

    def __init__(
        self, system: LowPassFilter | TransferFunctionLike, *, name: str = "filter"
    ) -> None:
        num, den = _coefficients(system, name)
        if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
            raise ValueError(
                f"{name} coefficients must be finite; got num={num.tolist()}, den={den.tolist()}"
            )
        num = np.trim_zeros(num, "f")
        den = np.trim_zeros(den, "f")
        if den.size == 0:
            raise ValueError(f"{name} denominator must not be identically zero")
        if num.size == 0:
            raise ValueError(f"{name} numerator is identically zero: DC gain 0, must be 1")
        if num.size >= den.size:
            raise ValueError(
                f"{name} must be strictly proper (numerator degree < denominator degree); got "
                f"numerator degree {num.size - 1} and denominator degree {den.size - 1}"
            )
        num = num / den[0]
        den = den / den[0]
        poles = np.roots(den)
        worst = poles[np.argmax(poles.real)]
        if worst.real >= 0:
            raise ValueError(
                f"{name} must be stable (all poles in the open left half-plane); pole "
                f"{complex(worst):.6g} has real part {worst.real:.6g} >= 0"
            )
        # a stable filter has den(0) != 0; C(0) = num(0) / den(0)
        dc = num[-1] / den[-1]
        if not abs(dc - 1.0) <= DC_GAIN_TOL:
            raise ValueError(
                f"{name} must have DC gain C(0) = 1 (within {DC_GAIN_TOL:g}); got C(0) = {dc:.12g}"
            )
        self.name = name
        self._num = num
        self._den = den
        self._poles = poles
        self._dc = float(dc)

    @property
    def num(self) -> np.ndarray:
        """Numerator coefficients, ndarray (n_num,), highest power first (den monic)."""
        return self._num.copy()

    @property
    def den(self) -> np.ndarray:
        """Monic denominator, ndarray of shape (order + 1,): coefficients, highest power first."""
        return self._den.copy()

    @property
    def order(self) -> int:
        """Number of states of one channel (degree of the denominator)."""
        return self._den.size - 1

    @property
    def relative_degree(self) -> int:
        """Relative degree: denominator degree minus numerator degree (>= 1, strictly proper)."""
        return self._den.size - self._num.size

    @property
    def poles(self) -> np.ndarray:
        """Poles, complex ndarray of shape (order,) (all in the open left half-plane)."""
        return self._poles.copy()

    @property
    def dc_gain(self) -> float:
        """DC gain C(0) (float), equal to 1 within 1e-9."""
        return self._dc

    def as_transfer_function(self) -> control.TransferFunction:
        """Return the filter as a python-control SISO transfer function.

        Returns
        -------
        control.TransferFunction
            ``num(s) / den(s)`` with a monic denominator.
        """
        import control  # python-control loads only when a system is asked for

        return control.tf(self._num, self._den)

    def controllable_canonical(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return the controllable canonical realisation ``(A, B, C, D)`` of one channel.

        Returns
        -------
        A : ndarray, shape (order, order)
            Companion matrix: ``q_i' = q_{i+1}``, ``q_n' = -a_n q_1 - ... - a_1 q_n + v``.
        B : ndarray, shape (order, 1)
            ``e_n``.
        C : ndarray, shape (1, order)
            Numerator coefficients, lowest power first, zero-padded.
        D : ndarray, shape (1, 1)
            Zero (strictly proper).
        """
        n = self.order
        a = np.zeros((n, n))
        a[:-1, 1:] = np.eye(n - 1)
        # controllable canonical form: last row -[a_n, ..., a_1] (Kailath 1980, Sec. 2.1)
        a[-1, :] = -self._den[:0:-1]
        b = np.zeros((n, 1))
        b[-1, 0] = 1.0
        c = np.zeros((1, n))
        c[0, : self._num.size] = self._num[::-1]
        return a, b, c, np.zeros((1, 1))

    def output_derivative_maps(self, max_order: int) -> tuple[np.ndarray, np.ndarray]:
        """Return maps from (state, input) to the output's time derivatives.

        For ``j <= max_order <= relative_degree``, with zero initial state,
        ``d^j y / dt^j = H[j] @ q + d[j] * v`` (Markov parameters: ``H[j] = C A^j``,
        ``d[j] = C A^{j-1} B``, which is zero for ``j < relative_degree``).

        Parameters
        ----------
        max_order : int
            Highest derivative wanted, ``0 <= max_order <= relative_degree``.

        Returns
        -------
        H : ndarray, shape (max_order + 1, order)
            Rows mapping the state of the controllable canonical form.
        d : ndarray, shape (max_order + 1,)
            Direct feedthrough of the input.

        Raises
        ------
        ValueError
            If ``max_order`` exceeds the relative degree (the derivative would need the
            input's derivatives).
        """
        if not 0 <= max_order <= self.relative_degree:
            raise ValueError(
                f"max_order={max_order} must be in [0, relative_degree={self.relative_degree}] "
                f"of {self.name}"
            )
        a, b, c, _ = self.controllable_canonical()
        h = np.zeros((max_order + 1, self.order))
        d = np.zeros(max_order + 1)
        h[0] = c[0]
        for j in range(1, max_order + 1):
            # y^{(j)} = C A^j q + C A^{j-1} B v, valid while the lower feedthroughs vanish
            d[j] = h[j - 1] @ b[:, 0]
            h[j] = h[j - 1] @ a
        return h, d

    def discretize_zoh(
        self, sample_time: float, channels: int = 1
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return the exact ZOH discretisation of ``channels`` identical parallel channels.

        Parameters
        ----------
        sample_time : float
            Hold period T [s], finite and > 0.
        channels : int, optional
            Number of parallel channels M (default 1); channel i uses states
            ``i*order:(i+1)*order``.

        Returns
        -------
        A_d : ndarray, shape (channels*order, channels*order)
            Discrete state matrix.
        B_d : ndarray, shape (channels*order, channels)
            Discrete input matrix.
        C : ndarray, shape (channels, channels*order)
            Output matrix.
        D : ndarray, shape (channels, channels)
            ``q_{k+1} = A_d q_k + B_d v_k`` and ``y(kT) = C q_k + D v_k`` (``D = 0``) for inputs
            held on ``[kT, (k+1)T)``; exact at the sample instants.
        """
        sample_time = check_real("sample_time", sample_time, positive=True, unit="s")
        channels = check_integer("channels", channels, minimum=1)
        a, b, c, d = self.controllable_canonical()
        a_d, b_d = zoh_discretize(a, b, sample_time=sample_time)
        eye = np.eye(channels)
        # parallel identical channels: block-diagonal, exact since expm is per block
        return np.kron(eye, a_d), np.kron(eye, b_d), np.kron(eye, c), np.kron(eye, d)

    def __repr__(self) -> str:
        return f"LowPassFilter(({self._num.tolist()}, {self._den.tolist()}), name={self.name!r})"
