"""Chain matrices of an n-link planar snake (paper App. A, docs/conventions.md).

Link 1 is the tail, link n the head; ``theta`` are the absolute link angles, the joint angles
are ``phi = D theta`` (``phi_i = theta_i - theta_{i+1}``) and the heading is
``varphi = e^T theta / n`` (docs/errata.md, erratum 1). The link CMs are
``X = -l K^T cos(theta) + e p_x``, ``Y = -l K^T sin(theta) + e p_y``.
"""

from __future__ import annotations

from functools import lru_cache
from numbers import Integral
from typing import NamedTuple

import numpy as np

__all__ = ["ChainMatrices", "chain_matrices", "joint_state_matrix"]


class ChainMatrices(NamedTuple):
    """Constant matrices of an n-link chain (paper App. A); all arrays are read-only.

    Attributes
    ----------
    n : int
        Number of links.
    D : ndarray, shape (n - 1, n)
        Difference matrix ``[I, 0] - [0, I]``: ``phi = D theta``.
    A : ndarray, shape (n - 1, n)
        Summation matrix ``[I, 0] + [0, I]``.
    e : ndarray, shape (n,)
        Vector of ones.
    K : ndarray, shape (n, n)
        ``K = A^T (D D^T)^{-1} D``; ``K e = 0`` and ``D K^T = A``.
    T : ndarray, shape (n, n - 1)
        ``T = D^T (D D^T)^{-1}``, the right inverse of ``D`` with ``e^T T = 0``.
    W : ndarray, shape (n, n)
        ``W = [T, e]``; ``theta = T phi + e varphi`` and ``W^{-1} = [D; e^T / n]``.
    W_inv : ndarray, shape (n, n)
        ``[D; e^T / n]`` (docs/errata.md, erratum 1).
    """

    n: int
    D: np.ndarray
    A: np.ndarray
    e: np.ndarray
    K: np.ndarray
    T: np.ndarray
    W: np.ndarray
    W_inv: np.ndarray


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array, dtype=float)
    array.flags.writeable = False
    return array


@lru_cache(maxsize=64)
def _chain(n: int) -> ChainMatrices:
    eye = np.eye(n - 1)
    zero = np.zeros((n - 1, 1))
    D = np.hstack([eye, zero]) - np.hstack([zero, eye])  # App. A: D = [I, 0] - [0, I]
    A = np.hstack([eye, zero]) + np.hstack([zero, eye])  # App. A: A = [I, 0] + [0, I]
    e = np.ones(n)  # App. A: e = [1 ... 1]^T
    DDt = D @ D.T
    K = A.T @ np.linalg.solve(DDt, D)  # App. A: K = A^T (D D^T)^{-1} D
    T = np.linalg.solve(DDt, D).T  # App. A: T = D^T (D D^T)^{-1} (D D^T symmetric)
    W = np.hstack([T, e[:, None]])  # App. A: W = [T, e]
    W_inv = np.vstack([D, e[None, :] / n])  # App. A, erratum 1 (docs/errata.md): [D; e^T/n]
    return ChainMatrices(n, *(_read_only(a) for a in (D, A, e, K, T, W, W_inv)))


def chain_matrices(n: int) -> ChainMatrices:
    """Return the chain matrices of paper App. A for ``n`` links (cached per ``n``).

    Parameters
    ----------
    n : int
        Number of links, ``n >= 2``.

    Returns
    -------
    ChainMatrices
        ``D``, ``A`` ((n-1) x n), ``e`` (n,), ``K`` (n x n), ``T`` (n x (n-1)), ``W`` and
        ``W_inv`` (n x n), as read-only arrays shared between calls.

    Raises
    ------
    ValueError
        If ``n`` is not an integer >= 2, or its matrices do not fit in memory.

    Examples
    --------
    >>> from uwsnake import chain_matrices
    >>> chain = chain_matrices(3)
    >>> chain.D  # joint angles phi = D theta
    array([[ 1., -1.,  0.],
           [ 0.,  1., -1.]])
    """
    if isinstance(n, bool) or not isinstance(n, Integral):
        raise ValueError(f"n={n!r} is not an integer; give an int >= 2")
    if n < 2:
        raise ValueError(f"n={n!r} must be an int >= 2")
    try:
        return _chain(int(n))
    except MemoryError:  # the allocation failed at once: nothing is held
        raise ValueError(
            f"n={n!r} (n_links) needs dense n x n chain matrices of {8 * n * n / 2**30:.3g} "
            "GiB each, more memory than there is; valid: fewer links"
        ) from None


def joint_state_matrix(n_links: int) -> np.ndarray:
    """Return ``S`` with ``[phi; dphi] = S x`` for a full state ``x = [theta, p, dtheta, dp]``.

    ``phi = D theta`` and ``dphi = D dtheta`` (docs/conventions.md): what the joint
    encoders measure.

    Parameters
    ----------
    n_links : int
        Number of links n.

    Returns
    -------
    ndarray, shape (2n - 2, 2n + 4)
        ``S``, read-only.
    """
    d = chain_matrices(n_links).D
    s = np.zeros((2 * n_links - 2, 2 * n_links + 4))
    s[: n_links - 1, :n_links] = d  # docs/conventions.md: phi = D theta
    s[n_links - 1 :, n_links + 2 : 2 * n_links + 2] = d  # docs/conventions.md: dphi = D dtheta
    s.flags.writeable = False
    return s
