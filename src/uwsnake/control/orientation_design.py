"""Design conditions of the heading loop of paper Sec. 3.2: ``kappa(s)``, roots, nu generator.

On the simplified model the joints steered to ``phi = vartheta + beta nu`` (eq. 5) give
``ddxi + mu dxi + b^T beta nu + h = 0`` (Sec. 3.2), closed by ``nu = kappa(s) xi``. The
functions here check a chosen law before :class:`~uwsnake.control.orientation.
OrientationL1Controller` runs it; each raises :class:`ValueError` naming the law and the
offending root.
"""

from __future__ import annotations

import numpy as np

from uwsnake.control.filters import TransferFunctionLike, is_transfer_function

__all__ = [
    "STIFFNESS_LIMIT",
    "closed_loop_polynomial",
    "heading_loop_roots",
    "kappa_coefficients",
    "second_order_generator",
    "stable_kappa",
]

#: Largest ``|pole| T`` of the second-order nu generator accepted (faster is "too stiff").
STIFFNESS_LIMIT = 1.0


def kappa_coefficients(kappa: TransferFunctionLike) -> tuple[np.ndarray, np.ndarray]:
    """Return (num, den) of a SISO continuous-time proper ``kappa(s)``, trimmed, ``den`` monic.

    Parameters
    ----------
    kappa : control.TransferFunction or (num, den)
        The transfer function, or coefficient lists with the highest power first.

    Returns
    -------
    num : ndarray
        Numerator coefficients, highest power first.
    den : ndarray
        Denominator coefficients, highest power first, ``den[0] = 1``.
    """
    if is_transfer_function(kappa):
        if kappa.ninputs != 1 or kappa.noutputs != 1:
            raise ValueError(f"kappa={kappa!r} is not SISO; valid: a SISO transfer function")
        if kappa.isdtime(strict=True):
            raise ValueError(
                f"kappa={kappa!r} has dt={kappa.dt!r}; valid: continuous-time (dt = 0)"
            )
        num = np.asarray(kappa.num[0][0], dtype=float).ravel()
        den = np.asarray(kappa.den[0][0], dtype=float).ravel()
    elif isinstance(kappa, tuple | list) and len(kappa) == 2:
        try:
            num = np.atleast_1d(np.asarray(kappa[0], dtype=float))
            den = np.atleast_1d(np.asarray(kappa[1], dtype=float))
        except (TypeError, ValueError) as error:
            raise ValueError(
                f"kappa={kappa!r} is not numeric ({error}); valid: (num, den) coefficient lists"
            ) from None
        if num.ndim != 1 or den.ndim != 1:
            raise ValueError(f"kappa={kappa!r}; valid: (num, den), two 1-d coefficient lists")
    else:
        raise ValueError(
            f"kappa={kappa!r} is a {type(kappa).__name__}; valid: a control.TransferFunction or "
            "a (num, den) tuple of coefficient lists (highest power first)"
        )
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
        raise ValueError(f"kappa coefficients num={num}, den={den} are not all finite")
    num, den = np.trim_zeros(num, "f"), np.trim_zeros(den, "f")
    if den.size == 0 or num.size == 0:
        raise ValueError(f"kappa={kappa!r}; valid: a non-zero numerator and denominator")
    if num.size > den.size:
        raise ValueError(
            f"kappa={kappa!r} is improper: numerator degree {num.size - 1} > denominator degree "
            f"{den.size - 1}; valid: proper"
        )
    return num / den[0], den / den[0]


def stable_kappa(kappa: TransferFunctionLike) -> tuple[np.ndarray, np.ndarray]:
    """Return :func:`kappa_coefficients` of ``kappa`` after checking that it is stable.

    Parameters
    ----------
    kappa : object
        The filter ``kappa(s)``, as :func:`kappa_coefficients` accepts it.

    Returns
    -------
    num : numpy.ndarray
        Numerator coefficients, highest power first.
    den : numpy.ndarray
        Monic denominator coefficients, highest power first.

    Raises
    ------
    ValueError
        If a pole of ``kappa`` has a real part >= 0 (Sec. 3.2 needs a stable ``kappa``).
    """
    num, den = kappa_coefficients(kappa)
    poles = np.roots(den)
    if poles.size and np.max(poles.real) >= 0:
        worst = poles[np.argmax(poles.real)]
        raise ValueError(
            f"kappa must be stable (Sec. 3.2): pole {complex(worst):.6g} has real part "
            f">= 0 (num={num.tolist()}, den={den.tolist()})"
        )
    return num, den


def closed_loop_polynomial(
    mu: float,
    bias_gain: float,
    *,
    eta1: float | None = None,
    eta2: float | None = None,
    kappa: TransferFunctionLike | None = None,
    bias_form: str = "dynamic",
) -> np.ndarray:
    """Return the characteristic polynomial of the heading loop on the simplified model.

    With ``phi = vartheta + beta nu`` (eq. 5) the simplified model gives
    ``ddxi + mu dxi + b^T beta nu + h = 0`` (Sec. 3.2), closed by ``nu = kappa(s) xi``:

    * ``kappa`` given, ``kappa = N/D``: ``D(s) (s^2 + mu s) + (b^T beta) N(s)`` (Sec. 3.2,
      ``s^2 + mu s + b^T beta kappa(s) = 0``);
    * eta-law (``bias_form="dynamic"``): ``kappa = eta1 / (b^T beta (1 + eta2 s))``, i.e.
      ``eta2 s^3 + (1 + mu eta2) s^2 + mu s + eta1`` whatever ``q_v^T beta`` (the nu-dynamics
      cancel the plant's ``q_v^T beta (s^2 + mu s) + b^T beta``; those poles stay internal);
    * static eq. (10) (``bias_form="static"``): ``s^2 + mu s + eta1``.

    Parameters
    ----------
    mu : float
        Damping ``mu`` of the simplified model [1/s].
    bias_gain : float
        ``b^T beta`` [1/s^2] (:meth:`~uwsnake.models.simplified.SimplifiedModel.bias_gain`).
    eta1, eta2 : float, optional
        Gains of the eta-law [1/s^2, s]: needed without ``kappa`` (``eta2`` not by the static
        form).
    kappa : control.TransferFunction or (num, den), optional
        A user-given ``kappa(s)`` instead of the eta-law.
    bias_form : {"dynamic", "static"}
        See :data:`~uwsnake.control.orientation.BIAS_FORMS`.

    Returns
    -------
    ndarray
        Coefficients, highest power first.

    Raises
    ------
    ValueError
        If a gain the eta-law needs is None.
    """
    if kappa is not None:
        num, den = kappa_coefficients(kappa)
        plant = np.array([1.0, mu, 0.0])
        return np.polyadd(np.polymul(den, plant), bias_gain * num)  # Sec. 3.2 stability cond.
    if eta1 is None:
        raise ValueError("eta1=None; valid without kappa: the eta-law's gain eta1 [1/s^2]")
    if bias_form == "static":
        return np.array([1.0, mu, eta1])  # eq. (10) in s^2 + mu s + b^T beta nu/xi
    if eta2 is None:
        raise ValueError("eta2=None; valid without kappa: the eta-law's time constant eta2 [s]")
    # Sec. 3.2 eta-law: (s^2 + mu s)(1 + eta2 s) + eta1 = 0
    return np.array([eta2, 1.0 + mu * eta2, mu, eta1])


def heading_loop_roots(
    mu: float,
    bias_gain: float,
    *,
    eta1: float | None = None,
    eta2: float | None = None,
    kappa: TransferFunctionLike | None = None,
    bias_form: str = "dynamic",
) -> np.ndarray:
    """Return the roots of :func:`closed_loop_polynomial`, checked to be stable.

    The paper's bound ``mu^2 >= eta1 >= 0`` is necessary, not sufficient: this checks the
    values actually chosen (same parameters as :func:`closed_loop_polynomial`).

    Parameters
    ----------
    mu : float
        The heading loop's gain mu of the paper's eq. (9) [1/s].
    bias_gain : float
        The bias law's gain.
    eta1, eta2, kappa, bias_form : optional
        Keyword-only; as in :func:`closed_loop_polynomial`.

    Returns
    -------
    ndarray
        The closed-loop roots [1/s].

    Raises
    ------
    ValueError
        If a root has a real part >= 0; the message names the law and the root.
    """
    poly = closed_loop_polynomial(
        mu, bias_gain, eta1=eta1, eta2=eta2, kappa=kappa, bias_form=bias_form
    )
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # refused just below
        roots = np.roots(poly)
    if not np.all(np.isfinite(roots)):
        raise ValueError(
            f"eta1={eta1!r}, eta2={eta2!r}: the heading loop's polynomial {poly.tolist()} has "
            "roots beyond floating point; valid: eta1 and eta2 of ordinary magnitude"
        )
    if roots.size and np.max(roots.real) >= 0:
        worst = roots[np.argmax(roots.real)]
        if kappa is not None:
            num, den = kappa_coefficients(kappa)
            what = f"kappa num={num.tolist()}, den={den.tolist()}"
        else:
            what = f"eta1={eta1!r}, eta2={eta2!r} (bias_form={bias_form!r})"
        raise ValueError(
            f"the heading loop is unstable for {what}: closed-loop root "
            f"{complex(worst):.6g} (characteristic polynomial {np.round(poly, 6).tolist()}, "
            f"Sec. 3.2: s^2 + mu s + b^T beta kappa(s) = 0)"
        )
    return roots


def second_order_generator(
    qv_beta: float, bias_gain: float, *, mu: float, sample_time: float
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(A, B)`` of the nu generator ``q^T beta (ddnu + mu dnu) + b^T beta nu = -w``.

    Sec. 3.2 nu-dynamics with ``w = eta1 (varphi_hat - varphi_0)``, state ``[nu, dnu]``.

    Parameters
    ----------
    qv_beta, bias_gain : float
        ``q_v^T beta`` (non-zero) and ``b^T beta`` [1/s^2].
    mu : float
        Damping ``mu`` [1/s].
    sample_time : float
        Period T [s] at which the generator is discretised.

    Returns
    -------
    A : numpy.ndarray
        State matrix of ``ds/dt = A s + B w`` (continuous time), ``s = [nu, dnu]``, (2, 2).
    B : numpy.ndarray
        Its input matrix, shape (2, 1).

    Raises
    ------
    ValueError
        If the generator is unstable, or too stiff for ``T`` (``|pole| T > STIFFNESS_LIMIT``).
    """
    qb, bb = qv_beta, bias_gain
    poles = np.roots([qb, qb * mu, bb])
    if np.max(poles.real) >= 0:
        raise ValueError(
            f"the nu generator q_v^T beta (s^2 + mu s) + b^T beta is unstable: pole "
            f"{complex(poles[np.argmax(poles.real)]):.6g} (q_v^T beta = {qb:.3g}, "
            f"b^T beta = {bb:.3g}); use beta = e"
        )
    fastest = float(np.max(np.abs(poles)))
    if fastest * sample_time > STIFFNESS_LIMIT:
        raise ValueError(
            f"the nu generator is too stiff for sample_time={sample_time!r} s: pole "
            f"{fastest:.3g} 1/s (|s| T > {STIFFNESS_LIMIT:g}; q_v^T beta = {qb:.3g}, "
            f"b^T beta = {bb:.3g}); use beta = e (reduced form) or a smaller sample_time"
        )
    # Sec. 3.2: ddnu = -(b^T beta / q^T beta) nu - mu dnu - w / q^T beta
    return np.array([[0.0, 1.0], [-bb / qb, -mu]]), np.array([[0.0], [-1.0 / qb]])
