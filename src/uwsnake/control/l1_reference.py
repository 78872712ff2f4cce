"""The reference system of an L1 adaptive controller, checked against the design conditions.

:class:`~uwsnake.control.l1.L1AdaptiveController` is built on an LTI reference system
``(A_m, b_m, c)`` and unmatched input directions ``b_um``. :func:`check_reference_system`
validates them (shapes, finiteness, a Hurwitz ``A_m``, a square ``H_m`` with a uniform vector
relative degree and no zero in the closed right half-plane, ``b_um`` orthogonal to ``b_m`` with
``[b_m, b_um]`` invertible) and returns them as float matrices with the normal form the
controller's unmatched compensation is realised from.

References
----------
.. [1] N. Hovakimyan and C. Cao, *L1 Adaptive Control Theory*, SIAM, 2010, Sec. 3.3
   (the assumptions on the reference system with unmatched uncertainties).
.. [2] A. Isidori, *Nonlinear Control Systems*, 3rd ed., Springer, 1995, Sec. 5.1 (normal
   form and zero dynamics, uniform vector relative degree).
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from uwsnake.control.normal_form import COND_MAX, NormalForm, normal_form

__all__ = ["ReferenceSystem", "check_reference_system"]

#: Relative tolerance of the orthogonality b_m^T b_um = 0.
_ORTHO_RTOL = 1e-9


class ReferenceSystem(NamedTuple):
    """A validated reference system ``x' = A_m x + b_m u + b_um v``, ``y = c x``.

    Attributes
    ----------
    A_m : numpy.ndarray
        Hurwitz state matrix, shape (N, N).
    b_m : numpy.ndarray
        Matched input matrix, shape (N, M).
    c : numpy.ndarray
        Output matrix, shape (M, N).
    b_um : numpy.ndarray
        Unmatched input directions, shape (N, N - M), ``b_m^T b_um = 0``.
    input_directions : numpy.ndarray
        ``[b_m, b_um]``, shape (N, N), invertible.
    form : NormalForm
        The normal form of ``(A_m, b_m, c)`` (relative degree ``form.rho``).
    zeros : numpy.ndarray
        Zeros of ``H_m = c (sI - A_m)^-1 b_m`` (eigenvalues of its zero dynamics), shape
        (N - rho M,), all in the open left half-plane; complex dtype unless all are real.
    """

    A_m: NDArray[np.float64]
    b_m: NDArray[np.float64]
    c: NDArray[np.float64]
    b_um: NDArray[np.float64]
    input_directions: NDArray[np.float64]
    form: NormalForm
    zeros: NDArray[np.floating] | NDArray[np.complexfloating]


def check_reference_system(
    A_m: ArrayLike, b_m: ArrayLike, *, c: ArrayLike, b_um: ArrayLike | None = None
) -> ReferenceSystem:
    """Validate the reference system of an L1 adaptive controller (Hovakimyan & Cao, Sec. 3.3).

    Parameters
    ----------
    A_m : array_like, shape (N, N)
        Hurwitz state matrix of the reference system.
    b_m : array_like, shape (N, M)
        Input matrix (a 1-d array of length N is taken as one column).
    c : array_like, shape (M, N)
        Output matrix (a 1-d array of length N is taken as one row). Keyword-only.
    b_um : array_like, shape (N, N - M), optional
        Unmatched input directions with ``b_m^T b_um = 0`` and ``[b_m, b_um]`` invertible.
        Keyword-only. Default: an orthonormal basis of the null space of ``b_m^T``.

    Returns
    -------
    ReferenceSystem
        The matrices as finite float arrays, ``[b_m, b_um]``, the normal form and the zeros
        of ``H_m``.

    Raises
    ------
    ValueError
        If a matrix has the wrong shape or a non-finite entry, ``A_m`` is not Hurwitz, ``H_m``
        is not square, has no uniform vector relative degree or is not minimum phase, or
        ``b_um`` is not orthogonal to ``b_m`` or ``[b_m, b_um]`` is singular.

    Examples
    --------
    >>> ref = check_reference_system([[0.0, 1.0], [-4.0, -4.0]], [0.0, 1.0], c=[1.0, 0.0])
    >>> ref.form.rho, ref.b_um.shape, ref.zeros.size
    (2, (2, 1), 0)
    """
    a = _matrix("A_m", A_m, (None, None), "square N x N")
    n = a.shape[0]
    if a.shape != (n, n) or n == 0:
        raise ValueError(f"A_m has shape {a.shape}; expected a square N x N matrix, N >= 1")
    eig = np.linalg.eigvals(a)
    worst = eig[np.argmax(eig.real)]
    if worst.real >= 0:
        raise ValueError(
            f"A_m must be Hurwitz (all eigenvalues in the open left half-plane); eigenvalue "
            f"{complex(worst):.6g} has real part {worst.real:.6g} >= 0"
        )
    b = _matrix("b_m", b_m, (n, None), f"N x M with N = {n} rows, like A_m", "column")
    m = b.shape[1]
    if not 1 <= m <= n:
        raise ValueError(f"b_m has shape {b.shape}; expected N x M with 1 <= M <= N = {n}")
    out = _matrix("c", c, (None, n), f"M x N with N = {n} columns, like A_m", "row")
    if out.shape[0] != m:
        raise ValueError(
            f"H_m = c (sI - A_m)^-1 b_m must be square: c has {out.shape[0]} rows (outputs) but "
            f"b_m has {m} columns (inputs); expected c of shape ({m}, {n})"
        )
    if b_um is None:
        unmatched = scipy.linalg.null_space(b.T)  # orthonormal, b_m^T b_um = 0
    else:
        unmatched = _matrix("b_um", b_um, (n, n - m), f"N x (N - M) = {n} x {n - m}")
        ortho = np.linalg.norm(b.T @ unmatched, 2)
        if ortho > _ORTHO_RTOL * np.linalg.norm(b, 2) * np.linalg.norm(unmatched, 2):
            raise ValueError(
                f"b_um must be orthogonal to b_m (b_m^T b_um = 0 within relative tolerance "
                f"{_ORTHO_RTOL:g}); got ||b_m^T b_um|| = {ortho:.3g}"
            )
    big_b = np.hstack([b, unmatched])
    cond = np.linalg.cond(big_b)
    if not cond <= COND_MAX:
        raise ValueError(
            f"[b_m, b_um] must be invertible; its condition number is {cond:.3g} "
            f"(> {COND_MAX:.0e}; b_m needs full column rank and b_um full column rank)"
        )
    nf = normal_form(a, b, c=out)
    zeros = np.linalg.eigvals(nf.zero_dynamics)
    if zeros.size and zeros.real.max() >= 0:
        z = zeros[np.argmax(zeros.real)]
        raise ValueError(
            f"H_m = c (sI - A_m)^-1 b_m must be minimum phase (zeros in the open left "
            f"half-plane); zero {complex(z):.6g} has real part {z.real:.6g} >= 0"
        )
    return ReferenceSystem(a, b, out, unmatched, big_b, nf, zeros)


def _matrix(
    name: str,
    value: ArrayLike,
    shape: tuple[int | None, int | None],
    hint: str,
    vector: Literal["", "column", "row"] = "",
) -> NDArray[np.float64]:
    """``value`` as a finite float matrix of ``shape`` (None = any; 1-d: a ``vector``)."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real matrix ({hint}): {exc}") from None
    if arr.ndim == 1 and vector:
        arr = arr.reshape((-1, 1) if vector == "column" else (1, -1))
    if arr.ndim != 2 or any(
        s is not None and s != n for s, n in zip(shape, arr.shape, strict=True)
    ):
        want = " x ".join("any" if s is None else str(s) for s in shape)
        raise ValueError(f"{name} has shape {arr.shape}; expected ({want}) ({hint})")
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        i, j = bad[0]
        raise ValueError(f"{name} must be finite; {name}[{i}, {j}] = {arr[i, j]}")
    return arr
