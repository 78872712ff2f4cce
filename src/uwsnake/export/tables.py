"""A controller's linear maps as matrices, and matrices as C tables in compressed rows.

The generated C code multiplies one sparse "step matrix" with the vector
``[z; phi; dphi; r_joint (; u_nu)]`` per sample. This module probes the callables of a
:class:`~uwsnake.control.base.LinearForm` (``reference_vector``, ``initial_state``) into
matrices, checks that they are linear, folds them into that step matrix and prints the C
arrays: every number in full precision (``repr``, which round-trips), zeros left out.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from uwsnake.control.base import LinearForm
from uwsnake.references.gaits import Reference

__all__ = [
    "SparseTable",
    "c_array",
    "c_double",
    "index_type",
    "initial_state_matrix",
    "reference_matrix",
    "step_matrix",
]

#: Relative tolerance of the linearity check of a probed callable.
LINEAR_RTOL = 1e-12


def c_double(value: float) -> str:
    """Return ``value`` as a C double literal that reads back to the same double.

    Parameters
    ----------
    value : float
        A finite number.

    Returns
    -------
    str
        The shortest literal that round-trips (``repr``).

    Raises
    ------
    ValueError
        If ``value`` is not finite (C has no literal for it).
    """
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"value={value!r} cannot be exported to C; valid: a finite number")
    return repr(value)  # shortest string that round-trips (like "%.17g", without the noise)


def c_array(name: str, values, *, ctype: str = "double", per_line: int = 4) -> str:
    """Return ``static const ctype name[N] = {...};`` (a one-element array when empty).

    Parameters
    ----------
    name : str
        C identifier.
    values : sequence of float or int
        The entries (doubles through :func:`c_double`, integers as written).
    ctype : str
        C element type, e.g. ``"double"`` or ``"unsigned short"`` (keyword-only).
    per_line : int
        Entries per source line (keyword-only).

    Returns
    -------
    str
        The C definition, ending in a newline.
    """
    text = [c_double(v) if ctype == "double" else str(int(v)) for v in values]
    if not text:  # C99 has no zero-length array: one unused entry
        text = ["0.0" if ctype == "double" else "0"]
    lines = [", ".join(text[i : i + per_line]) for i in range(0, len(text), per_line)]
    body = ",\n    ".join(lines)
    return f"static const {ctype} {name}[{len(text)}] = {{\n    {body}\n}};\n"


class SparseTable(NamedTuple):
    """A matrix in compressed rows: the non-zero entries of each row, in column order.

    Attributes
    ----------
    values : ndarray of float
        The non-zero entries, row after row.
    columns : ndarray of int
        The column of each entry.
    row_start : ndarray of int, shape (rows + 1,)
        Row ``i`` is ``values[row_start[i]:row_start[i + 1]]``.
    shape : tuple of int
        The dense shape.
    """

    values: np.ndarray
    columns: np.ndarray
    row_start: np.ndarray
    shape: tuple[int, int]

    @classmethod
    def from_dense(cls, matrix: np.ndarray) -> SparseTable:
        """Compress ``matrix`` (2-d), leaving out its exact zeros.

        Parameters
        ----------
        matrix : numpy.ndarray
            A 2-d array of finite entries.

        Returns
        -------
        SparseTable
            Its non-zero entries in compressed rows, row after row.

        Raises
        ------
        ValueError
            If an entry is not finite.
        """
        matrix = np.asarray(matrix, dtype=float)
        bad = np.argwhere(~np.isfinite(matrix))
        if bad.size:
            i, j = bad[0]
            raise ValueError(f"matrix entry [{i}, {j}] = {matrix[i, j]} is not finite")
        rows, cols = np.nonzero(matrix)  # row-major order: row after row, columns ascending
        counts = np.bincount(rows, minlength=matrix.shape[0])
        row_start = np.concatenate([[0], np.cumsum(counts)]).astype(int)
        return cls(matrix[rows, cols], cols.astype(int), row_start, matrix.shape)

    @property
    def nonzeros(self) -> int:
        """Number of stored entries."""
        return int(self.values.size)

    def to_c(self, prefix: str, *, index: str) -> str:
        """Return the C arrays ``prefix_values``, ``prefix_columns``, ``prefix_row_start``.

        ``index`` is the C type of the indices (:func:`index_type`).

        Parameters
        ----------
        prefix : str
            The C names' prefix.
        index : str
            Keyword-only. The C type of the indices.

        Returns
        -------
        str
            The three C array definitions.
        """
        return (
            c_array(f"{prefix}_values", self.values, per_line=3)
            + c_array(f"{prefix}_columns", self.columns, ctype=index, per_line=12)
            + c_array(f"{prefix}_row_start", self.row_start, ctype=index, per_line=12)
        )

    def table_bytes(self, *, index: str) -> int:
        """Bytes of the three arrays: 8 per double, 2 or 4 per index of type ``index``.

        Parameters
        ----------
        index : str
            The C type of the indices (:func:`index_type`).

        Returns
        -------
        int
            The size of the tables [bytes].
        """
        width = 2 if index == "unsigned short" else 4
        entries = max(self.nonzeros, 1)
        return 8 * entries + width * (entries + self.shape[0] + 1)


def index_type(*tables: SparseTable) -> str:
    """The smallest portable unsigned C type for the indices of every table.

    Parameters
    ----------
    *tables : SparseTable
        The tables (at least one).

    Returns
    -------
    str
        ``"unsigned short"`` if every index fits in 16 bits, else ``"unsigned long"``.
    """
    largest = max(max(t.nonzeros, t.shape[1]) for t in tables)
    return "unsigned short" if largest <= 65535 else "unsigned long"


def _linear_columns(
    function: Callable[[np.ndarray], np.ndarray], size: int, *, what: str
) -> np.ndarray:
    """Return the matrix M with ``function(p) = M p``, probed on unit vectors and checked."""
    zero = np.asarray(function(np.zeros(size)), dtype=float).ravel()
    if np.any(zero != 0.0):
        raise ValueError(f"{what} is not linear: it gives {zero.tolist()} for a zero input")
    columns = [np.asarray(function(unit), dtype=float).ravel() for unit in np.eye(size)]
    matrix = np.column_stack(columns) if columns else np.zeros((zero.size, 0))
    probe = np.random.default_rng(0).standard_normal(size)
    value = np.asarray(function(probe), dtype=float).ravel()
    scale = max(float(np.max(np.abs(matrix), initial=0.0)) * float(np.sum(np.abs(probe))), 1.0)
    if (
        value.shape != (matrix.shape[0],)
        or np.max(np.abs(value - matrix @ probe), initial=0.0) > LINEAR_RTOL * scale
    ):
        raise ValueError(f"{what} is not linear in its input; it cannot be exported to C")
    return matrix


def reference_matrix(reference_vector: Callable[[Reference], np.ndarray], n_joints: int):
    """Return W (m_w, 3 (n - 1)) with ``reference_vector(ref) = W [phi_ref; dphi_ref; ddphi_ref]``.

    Parameters
    ----------
    reference_vector : callable
        A :class:`~uwsnake.control.base.LinearForm`'s ``reference_vector``.
    n_joints : int
        Number of joints n - 1.

    Returns
    -------
    numpy.ndarray
        W, shape (m_w, 3 (n - 1)).

    Raises
    ------
    ValueError
        If ``reference_vector`` is not linear in the gait's angles, rates and accelerations.
    """
    k = n_joints

    def as_reference(p: np.ndarray) -> np.ndarray:
        return reference_vector(Reference(p[:k].copy(), p[k : 2 * k].copy(), p[2 * k :].copy()))

    return _linear_columns(as_reference, 3 * k, what="the linear form's reference_vector")


def initial_state_matrix(
    initial_state: Callable[[np.ndarray], np.ndarray], n_joints: int, *, n_states: int
) -> np.ndarray:
    """Return Z0 (q, 2 (n - 1)) with ``initial_state(y0) = Z0 y0``.

    Parameters
    ----------
    initial_state : callable
        ``initial_state(y0) -> z0`` of a :class:`~uwsnake.control.LinearForm`.
    n_joints : int
        Number of joints n - 1.
    n_states : int
        Keyword-only. The controller's state size q.

    Returns
    -------
    numpy.ndarray
        Z0, shape (q, 2 (n - 1)).

    Raises
    ------
    ValueError
        If ``initial_state`` is not linear or does not give ``n_states`` entries.
    """
    matrix = _linear_columns(initial_state, 2 * n_joints, what="the linear form's initial_state")
    if matrix.shape[0] != n_states:
        raise ValueError(
            f"the linear form's initial_state gives {matrix.shape[0]} entries; its A has "
            f"{n_states} states"
        )
    return matrix


def step_matrix(
    form: LinearForm, n_joints: int, *, feedforward: np.ndarray | None = None
) -> np.ndarray:
    """Return the step matrix of ``form``: ``[u; z+] = M [z; phi; dphi; rho (; u_nu)]``.

    ``rho = [phi_ref; dphi_ref; ddphi_ref]`` (3 (n - 1)); ``w = W rho`` (``W`` from
    :func:`reference_matrix`) is folded in, so that ``M = [[C_u, D_uy, D_uw W], [A, B_y,
    B_w W]]`` (:class:`~uwsnake.control.base.LinearForm`: ``z+ = A z + B v``, ``[u; s] = C z
    + D v``, ``v = [phi; dphi; w]``; only the torque rows ``u`` of ``C``, ``D`` are kept).

    Parameters
    ----------
    form : LinearForm
        The controller's linear form.
    n_joints : int
        Number of joints n - 1.
    feedforward : ndarray, shape (m_w, n - 1), optional
        Keyword-only. A map from an extra input ``u_nu`` to ``w``: ``w = W rho + F u_nu``
        (the orientation controller's reference shift ``K_g^-1 u_nu``); adds the columns
        ``[D_uw F; B_w F]``.

    Returns
    -------
    numpy.ndarray
        M, shape (n - 1 + q, q + 5 (n - 1)); n - 1 more columns with ``feedforward``.

    Raises
    ------
    ValueError
        If the form's sizes do not fit ``n_joints`` or a callable is not linear.
    """
    k = n_joints
    a, b, c, d = (np.asarray(m, dtype=float) for m in (form.A, form.B, form.C, form.D))
    q = a.shape[0]
    w_map = reference_matrix(form.reference_vector, k)
    m_w = w_map.shape[0]
    shapes = {
        "A": (a, (q, q)),
        "B": (b, (q, 2 * k + m_w)),
        "C": (c, (c.shape[0], q)),
        "D": (d, (c.shape[0], 2 * k + m_w)),
    }
    for name, (matrix, shape) in shapes.items():
        if matrix.shape != shape:
            raise ValueError(
                f"linear form {name} has shape {matrix.shape}; with {k} joints, {q} states and "
                f"a reference vector of {m_w} entries expected {shape}"
            )
    if c.shape[0] < k:
        raise ValueError(f"linear form C has {c.shape[0]} output rows; expected >= {k} torques")
    blocks = [np.hstack([c[:k], d[:k, : 2 * k]]), np.hstack([a, b[:, : 2 * k]])]
    on_w = [d[:k, 2 * k :], b[:, 2 * k :]]
    rows = [np.hstack([blocks[i], on_w[i] @ w_map]) for i in range(2)]
    if feedforward is not None:
        f = np.asarray(feedforward, dtype=float)
        if f.shape != (m_w, k):
            raise ValueError(f"feedforward has shape {f.shape}; expected ({m_w}, {k})")
        rows = [np.hstack([rows[i], on_w[i] @ f]) for i in range(2)]
    return np.vstack(rows)
