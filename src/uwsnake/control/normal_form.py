"""Normal form of a square LTI system and the realisation of ``C2 H_m^-1 H_um`` (L1 design).

The L1 adaptive controller's unmatched compensation ``C2(s) H_m^-1(s) H_um(s)`` is realised in
state space from the Byrnes-Isidori normal form of the reference system ``(A_m, b_m, c)``;
the same form gives the relative degree and the zeros of ``H_m`` that the design conditions of
:class:`~uwsnake.control.l1.L1AdaptiveController` check.

References
----------
.. [1] A. Isidori, *Nonlinear Control Systems*, 3rd ed., Springer, 1995, Sec. 5.1
   (normal form and zero dynamics of a square system with uniform vector relative degree;
   Byrnes and Isidori 1991).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg

from uwsnake.control.filters import LowPassFilter

__all__ = ["COND_MAX", "ZERO_RTOL", "NormalForm", "normal_form", "unmatched_filter"]

#: A Markov-type coefficient whose norm is below this fraction of its natural scale counts as 0.
ZERO_RTOL = 1e-10
#: Largest accepted condition number of an invertible design matrix (``c A^{rho-1} b_m``,
#: ``[b_m, b_um]``).
COND_MAX = 1e12


class NormalForm(NamedTuple):
    """Byrnes-Isidori normal form data of (A, b_m, c) with uniform vector relative degree.

    Attributes
    ----------
    rho : int
        The vector relative degree.
    gamma : numpy.ndarray
        The high-frequency gain ``c A^{rho-1} b_m``, shape (M, M).
    c_powers : list of numpy.ndarray
        ``[c, c A, ..., c A^rho]``, each shape (M, N).
    zero_basis : numpy.ndarray
        Orthonormal rows ``L`` with ``L b_m = 0``, shape (N - rho M, N).
    x_from_xi : numpy.ndarray
        The columns of ``T^-1`` for ``xi = [c; ...; c A^{rho-1}] x``, shape (N, rho M).
    x_from_eta : numpy.ndarray
        The columns of ``T^-1`` for ``eta = L x``, shape (N, N - rho M).
    zero_dynamics : numpy.ndarray
        ``L A T^-1[:, eta]``, shape (N - rho M, N - rho M); its eigenvalues are the zeros
        of ``H_m``.
    """

    rho: int
    gamma: np.ndarray
    c_powers: list[np.ndarray]
    zero_basis: np.ndarray
    x_from_xi: np.ndarray
    x_from_eta: np.ndarray
    zero_dynamics: np.ndarray


def normal_form(a: np.ndarray, b_m: np.ndarray, *, c: np.ndarray) -> NormalForm:
    """Return the normal form of the square system ``(a, b_m, c)`` (Isidori 1995, Sec. 5.1).

    Parameters
    ----------
    a : ndarray, shape (N, N)
        State matrix.
    b_m : ndarray, shape (N, M)
        Input matrix.
    c : ndarray, shape (M, N)
        Output matrix (keyword-only).

    Returns
    -------
    NormalForm
        The relative degree, the high-frequency gain and the coordinates.

    Raises
    ------
    ValueError
        If ``c (sI - a)^-1 b_m`` is identically zero or has no uniform vector relative degree.
    """
    n, m = b_m.shape
    norm_a, norm_b, norm_c = (np.linalg.norm(v, 2) for v in (a, b_m, c))
    c_powers = [c]
    rho = None
    for k in range(1, n + 1):
        markov = c_powers[-1] @ b_m  # c A^{k-1} b_m
        scale = norm_c * norm_a ** (k - 1) * norm_b
        if np.linalg.norm(markov, 2) > ZERO_RTOL * scale:
            if np.linalg.cond(markov) > COND_MAX:
                raise ValueError(
                    f"H_m = c (sI - A_m)^-1 b_m has no uniform vector relative degree: the first "
                    f"nonzero Markov parameter c A_m^{k - 1} b_m is singular (rank "
                    f"{np.linalg.matrix_rank(markov)} < {m}); it must be invertible"
                )
            rho = k
            break
        c_powers.append(c_powers[-1] @ a)
    if rho is None:
        raise ValueError("H_m = c (sI - A_m)^-1 b_m is identically zero; it must be invertible")
    c_powers.append(c_powers[-1] @ a)  # now c A^0 .. c A^rho
    gamma = c_powers[rho - 1] @ b_m
    # Isidori (1995) Sec. 5.1: eta = L x with L b_m = 0, L orthogonal to c A^j (j < rho - 1)
    left_null = scipy.linalg.null_space(b_m.T)  # (N, N - M), orthonormal, b_m^T . = 0
    if rho > 1:
        lower = np.vstack(c_powers[: rho - 1])  # rows already in the left null space of b_m
        zero_basis = (left_null @ scipy.linalg.null_space(lower @ left_null)).T
    else:
        zero_basis = left_null.T
    n_eta = n - rho * m
    if zero_basis.shape[0] != n_eta:
        raise ValueError(
            f"normal form of (A_m, b_m, c) failed: expected {n_eta} zero-dynamics states, found "
            f"{zero_basis.shape[0]} (rows of [c; c A_m; ...] are linearly dependent)"
        )
    t = np.vstack([*c_powers[:rho], zero_basis])  # x -> [xi; eta]
    t_inv = np.linalg.inv(t)
    x_from_xi, x_from_eta = t_inv[:, : rho * m], t_inv[:, rho * m :]
    # Isidori (1995) Sec. 5.1: eta' = L A_m x (L b_m = 0); on xi = 0: eta' = L A_m T^-1 eta
    zero_dynamics = zero_basis @ a @ x_from_eta
    return NormalForm(rho, gamma, c_powers, zero_basis, x_from_xi, x_from_eta, zero_dynamics)


def unmatched_filter(
    a: np.ndarray, b_um: np.ndarray, *, form: NormalForm, c2: LowPassFilter
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Realise ``C2(s) H_m^{-1}(s) H_um(s)`` in state space without any cancellation.

    ``z = H_m^-1 H_um v`` is the input that keeps the output of
    ``x' = A x + b_m z - b_um v`` at zero. Since ``C2`` is scalar it commutes with the
    transfer matrix, so the inverse system is driven by ``v_f = C2 v`` whose derivatives up to
    C2's relative degree are read off C2's controllable canonical state. The realisation has
    the states ``[q (C2 per channel); eta (zero dynamics)]`` and poles = C2 poles and zeros of
    ``H_m``, by construction. Without zero dynamics (``N = rho M``) it reduces to the
    polynomial ``sum_j P_j s^j C2(s)`` read off the states of C2 (Markov-type identities).

    Parameters
    ----------
    a : ndarray, shape (N, N)
        ``A_m``.
    b_um : ndarray, shape (N, N - M)
        Unmatched input directions.
    form : NormalForm
        :func:`normal_form` of ``(A_m, b_m, c)``.
    c2 : LowPassFilter
        The unmatched low-pass filter ``C2``.

    Returns
    -------
    A : ndarray
        State matrix of the continuous-time realisation (M outputs x (N - M) inputs).
    B : ndarray
        Its input matrix.
    C : ndarray
        Its output matrix.
    D : ndarray
        Its feedthrough matrix, shape (M, N - M).

    Raises
    ------
    ValueError
        If C2's relative degree is too low for ``C2 H_m^-1 H_um`` to be proper.
    """
    m = form.gamma.shape[0]
    n_um = b_um.shape[1]
    rho, cp = form.rho, form.c_powers
    n_der = rho  # derivatives v_f^(0) .. v_f^(rho - 1) can appear
    # xi_k = c A^k x = sum_{j<k} c A^{k-1-j} b_um v_f^(j) on the zero-output trajectory
    xi = np.zeros((rho * m, n_der * n_um))
    for k in range(rho):
        for j in range(k):
            xi[k * m : (k + 1) * m, j * n_um : (j + 1) * n_um] = cp[k - 1 - j] @ b_um
    direct = np.hstack([cp[rho - 1 - j] @ b_um for j in range(n_der)])
    gamma_inv = np.linalg.inv(form.gamma)
    # y^(rho) = c A^rho x + Gamma z - sum_j c A^{rho-1-j} b_um v_f^(j) = 0 -> z (Isidori 5.1)
    out_v = -gamma_inv @ (cp[rho] @ form.x_from_xi @ xi - direct)
    out_eta = -gamma_inv @ cp[rho] @ form.x_from_eta
    # eta' = L A x - L b_um v_f  (L b_m = 0)
    select0 = np.zeros((n_um, n_der * n_um))
    select0[:, :n_um] = np.eye(n_um)
    eta_v = form.zero_basis @ (a @ form.x_from_xi @ xi - b_um @ select0)
    # highest derivative of v_f that really appears -> required relative degree of C2
    coeff = np.vstack([out_v, eta_v])
    norms = [np.linalg.norm(coeff[:, j * n_um : (j + 1) * n_um]) for j in range(n_der)]
    top = max(norms)
    needed = max((j for j in range(n_der) if norms[j] > ZERO_RTOL * top), default=0)
    if c2.relative_degree < needed:
        raise ValueError(
            f"C2 has relative degree {c2.relative_degree}, but C2 H_m^-1 H_um is proper only if "
            f"C2 has relative degree >= {needed} (H_m^-1 H_um has polynomial degree {needed})"
        )
    width = (needed + 1) * n_um
    out_v, eta_v = out_v[:, :width], eta_v[:, :width]
    # v_f^(j) = (I kron H[j]) q + d[j] v  (Markov parameters of C2, filters.py)
    h, d = c2.output_derivative_maps(needed)
    eye = np.eye(n_um)
    der_q = np.vstack([np.kron(eye, h[j]) for j in range(needed + 1)])
    der_v = np.vstack([d[j] * eye for j in range(needed + 1)])
    a_c, b_c, _, _ = c2.controllable_canonical()
    n_q = n_um * c2.order
    n_eta = form.zero_dynamics.shape[0]
    a_f = np.zeros((n_q + n_eta, n_q + n_eta))
    a_f[:n_q, :n_q] = np.kron(eye, a_c)
    a_f[n_q:, :n_q] = eta_v @ der_q
    a_f[n_q:, n_q:] = form.zero_dynamics
    b_f = np.vstack([np.kron(eye, b_c), eta_v @ der_v])
    c_f = np.hstack([out_v @ der_q, out_eta])
    d_f = out_v @ der_v
    return a_f, b_f, c_f, d_f
