"""The L1-norm stability condition of an L1 design, and the L1 norm of a stable LTI system.

For ``dx = A_m x + b_m (u + f_m(t, x)) + b_um f_um(t, x)``, the uncertainties Lipschitz in
``x`` (constants ``L_m``, ``L_um``, infinity norm), the L1 controller's closed-loop reference
system is stable if (small-gain form; Xargay, Hovakimyan & Cao, ACC 2010; Hovakimyan & Cao,
*L1 Adaptive Control Theory*, SIAM 2010, ch. 3)

    ||G_m||_L1 L_m + ||G_um||_L1 L_um < 1,
    G_m = H_xm (I - C1),  G_um = H_xum - H_xm C2 H_m^-1 H_um = (I - H_xm C2 H_m^-1 c) H_xum,

with ``H_xm = (sI - A_m)^-1 b_m``, ``H_xum = (sI - A_m)^-1 b_um``. The paper (Sec. 3.1) uses
fixed filters and cites Xargay et al. for the condition (it states none of its own). With
unknown input gain it must hold for every ``omega`` of the set
(:class:`~uwsnake.control.l1_condition_filters.InputGainFilter`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.linalg

from uwsnake.control.filters import LowPassFilter
from uwsnake.control.input_gain import InputGainDesign
from uwsnake.control.l1 import L1AdaptiveController
from uwsnake.control.l1_condition_filters import FixedFilter, InputGainFilter  # importable here
from uwsnake.control.l1_norm import l1_norm
from uwsnake.control.normal_form import normal_form, unmatched_filter
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.validation import check_array, check_real

__all__ = [
    "FixedFilter",
    "InputGainFilter",
    "L1Condition",
    "UncertaintySet",
    "design_filter",
    "l1_condition",
    "matched_system",
    "unmatched_system",
]


@dataclass(frozen=True)
class UncertaintySet:
    """Lipschitz bounds of the uncertainty in ``x`` (infinity norms), matched and unmatched.

    ``|f_m(t, x1) - f_m(t, x2)| <= L_m |x1 - x2|`` and likewise ``f_um`` with ``L_um``
    (Hovakimyan & Cao 2010, ch. 3, the Lipschitz assumption on the uncertainty).

    Attributes
    ----------
    matched, unmatched : float
        ``L_m`` and ``L_um`` (>= 0), in the units of ``f`` per unit of ``x``.
    source : str
        What the bounds were derived from (for reports).
    """

    matched: float
    unmatched: float
    source: str = "given"

    def __post_init__(self) -> None:
        check_real("matched", self.matched, minimum=0.0)
        check_real("unmatched", self.unmatched, minimum=0.0)

    @classmethod
    def from_state_matrices(cls, l1, matrices, *, source: str = "plants") -> UncertaintySet:
        """Bounds of linear uncertainties ``f(x) = B^-1 (A_k - A_m) x`` over plants ``A_k``.

        ``[f_m; f_um] = [b_m, b_um]^-1 (A_k - A_m) x`` (paper eq. (4)); a linear map's infinity-
        norm Lipschitz constant is its largest absolute row sum (Horn & Johnson, Sec. 5.6).

        Parameters
        ----------
        l1 : L1AdaptiveController
            Gives ``A_m``, ``b_m``, ``b_um``.
        matrices : sequence of array_like, shape (N, N)
            The closed-loop state matrices of the plants (with the design's state feedback).
        source : str
            Keyword-only. Stored in :attr:`source`.
        """
        big = np.hstack([l1.b_m, l1.b_um])
        m = l1.b_m.shape[1]
        bounds = np.zeros(2)
        for k, a_k in enumerate(matrices):
            a_k = np.asarray(a_k, dtype=float)
            if a_k.shape != l1.A_m.shape or not np.all(np.isfinite(a_k)):
                raise ValueError(
                    f"matrices[{k}] has shape {a_k.shape} or non-finite entries; expected a "
                    f"finite {l1.A_m.shape} state matrix"
                )
            split = np.linalg.solve(big, a_k - l1.A_m)
            norms = [np.abs(part).sum(axis=1).max(initial=0.0) for part in (split[:m], split[m:])]
            bounds = np.maximum(bounds, norms)
        return cls(float(bounds[0]), float(bounds[1]), source)

    @classmethod
    def around(
        cls, controller, *, v_ref=(0.0, 0.4), drag_scale=(0.5, 1.5), efficiency=None
    ) -> UncertaintySet:
        """Bounds over the simplified models of the design robot on a box of conditions.

        The plants: the simplified model at the corners of ``v_ref`` x ``drag_scale`` (``c_t``,
        ``c_n`` scaled) with the design's ``K``; ``A_k - A_m`` is affine in each, so the
        induced norm (convex) is largest at a corner.

        Parameters
        ----------
        controller : JointL1Controller
            The design (its ``model``, ``feedback.K`` and ``l1``).
        v_ref : (float, float)
            Keyword-only. Forward-speed range [m/s], >= 0.
        drag_scale : (float, float)
            Keyword-only. Range of the drag coefficients relative to the design, > 0.
        efficiency : float or array_like, shape (n - 1,), optional
            Keyword-only. Actuator efficiencies ``Omega`` (> 0): ``(A_p - b Omega K) x + b
            Omega u``, so ``(I - Omega) K x`` is uncertainty and ``Omega`` the input gain
            (``omega`` of :class:`~uwsnake.control.l1_condition_filters.InputGainFilter`).
            Default 1.
        """
        model, gain = controller.model, controller.feedback.K
        k = model.n - 1
        omega = np.ones(k)
        if efficiency is not None:
            omega = check_array("efficiency", efficiency, shape=(k,), positive=True)
        corners = []
        for speed, scale in itertools.product(
            _interval("v_ref", v_ref, 0.0), _interval("drag_scale", drag_scale, None)
        ):
            nominal = model.params
            params = nominal.replace(c_t=scale * nominal.c_t, c_n=scale * nominal.c_n)
            plant = SimplifiedModel(params, v_ref=speed)
            corners.append(plant.A_p - plant.b @ (omega[:, None] * gain))  # Sec. 3.1, A_p - b K
        text = f"simplified plants, v_ref in {list(v_ref)} m/s, drag scale in {list(drag_scale)}"
        if efficiency is not None:
            text += f", efficiency {omega.tolist()}"
        return cls.from_state_matrices(controller.l1, corners, source=text)


def _interval(name: str, value, minimum: float | None) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} must be a pair (low, high)") from None
    floor = -np.inf if minimum is None else minimum
    if not (np.isfinite(lo) and np.isfinite(hi) and floor <= lo <= hi) or (
        minimum is None and lo <= 0
    ):
        bound = f">= {minimum}" if minimum is not None else "> 0"
        raise ValueError(f"{name}={value!r} is out of range; valid: finite low <= high, {bound}")
    return lo, hi


class L1Condition(NamedTuple):
    """Result of :func:`l1_condition`.

    Attributes
    ----------
    value : float
        ``max over cases of ||G_m||_L1 L_m + ||G_um||_L1 L_um``; the condition holds if < 1.
    holds : bool
        ``value < 1``.
    margin : float
        ``1 - value``: by how much it holds (> 0) or fails (< 0).
    worst : str
        The case (filter / omega point) of ``value``.
    norm_matched, norm_unmatched : float
        ``||G_m||_L1`` and ``||G_um||_L1`` in that case.
    uncertainty : UncertaintySet
        The bounds used.
    cases : list of tuple
        ``(label, ||G_m||_L1, ||G_um||_L1, value)`` per case.
    """

    value: float
    holds: bool
    margin: float
    worst: str
    norm_matched: float
    norm_unmatched: float
    uncertainty: UncertaintySet
    cases: list


def _filter_bank(filters: tuple[LowPassFilter, ...]) -> tuple[np.ndarray, ...]:
    """Block-diagonal realisation of ``diag(C_i)`` (M x M)."""
    parts = [f.controllable_canonical() for f in filters]
    return tuple(scipy.linalg.block_diag(*(p[i] for p in parts)) for i in range(3))


def matched_system(l1, filters: tuple[LowPassFilter, ...]) -> tuple[np.ndarray, ...]:
    """``G_m = H_xm (I - C1)`` as ``(A, B, C, D)`` (states ``[x; q]``, output ``x``).

    Parameters
    ----------
    l1 : L1Controller
        The generic L1 controller (its state predictor's matrices).
    filters : tuple of LowPassFilter
        The matched filters C1, one per channel.

    Returns
    -------
    tuple of numpy.ndarray
        ``(A, B, C, D)`` of ``G_m``, input ``f_m`` (M), output ``x`` (N).
    """
    n, m = l1.b_m.shape
    a_c, b_c, c_c = _filter_bank(filters)
    # x' = A_m x + b_m (f_m - C1 f_m), q' = A_c q + B_c f_m
    a = np.block([[l1.A_m, -l1.b_m @ c_c], [np.zeros((a_c.shape[0], n)), a_c]])
    b = np.vstack([l1.b_m, b_c])
    c = np.hstack([np.eye(n), np.zeros((n, a_c.shape[0]))])
    return a, b, c, np.zeros((n, m))


def unmatched_system(l1, filters: tuple[LowPassFilter, ...] | None) -> tuple[np.ndarray, ...]:
    """``G_um = H_xum - H_xm C2 H_m^-1 H_um`` as ``(A, B, C, D)`` (output ``x``).

    Channels sharing a filter share one realisation of ``C2 H_m^-1 H_um`` (no cancellation,
    :func:`~uwsnake.control.normal_form.unmatched_filter`); each takes its row of it.

    Parameters
    ----------
    l1 : L1Controller
        The generic L1 controller (its state predictor's matrices).
    filters : tuple of LowPassFilter or None
        The unmatched filters C2, one per channel (``None``: no unmatched channel).

    Returns
    -------
    tuple of numpy.ndarray
        ``(A, B, C, D)`` of ``G_um``, input ``f_um`` (N - M), output ``x`` (N).
    """
    n, m = l1.b_m.shape
    n_um = n - m
    if filters is None or n_um == 0:
        return l1.A_m, l1.b_um, np.eye(n), np.zeros((n, n_um))
    form = normal_form(l1.A_m, l1.b_m, c=l1.c)
    groups: dict[tuple, list[int]] = {}
    for i, f in enumerate(filters):
        groups.setdefault((tuple(f.num), tuple(f.den)), []).append(i)
    blocks, b_rows, c_cols, d = [], [], [], np.zeros((m, n_um))
    for rows in groups.values():
        a_f, b_f, c_f, d_f = unmatched_filter(l1.A_m, l1.b_um, form=form, c2=filters[rows[0]])
        select = np.zeros((m, m))
        select[rows, rows] = 1.0
        blocks.append(a_f)
        b_rows.append(b_f)
        c_cols.append(select @ c_f)
        d += select @ d_f
    a_f, b_f, c_f = scipy.linalg.block_diag(*blocks), np.vstack(b_rows), np.hstack(c_cols)
    # x' = A_m x + b_um f_um - b_m (C_f q + D_f f_um), q' = A_f q + B_f f_um
    a = np.block([[l1.A_m, -l1.b_m @ c_f], [np.zeros((a_f.shape[0], n)), a_f]])
    b = np.vstack([l1.b_um - l1.b_m @ d, b_f])
    c = np.hstack([np.eye(n), np.zeros((n, a_f.shape[0]))])
    return a, b, c, np.zeros((n, n_um))


def _generic(design):
    l1 = getattr(design, "l1", design)
    if not isinstance(l1, L1AdaptiveController):
        raise ValueError(
            f"design={design!r} is not an L1 design; valid: an L1AdaptiveController or a "
            "controller with one as its .l1 (JointL1Controller)"
        )
    return l1


def design_filter(design) -> FixedFilter | InputGainFilter:
    """The filter a design uses: its input-gain architecture, else its fixed ``C1``, ``C2``.

    A :class:`~uwsnake.control.joint_l1.JointL1Controller` built with ``input_gain=`` (e.g.
    ``controller = "l1_tracking"``) gives
    :meth:`~uwsnake.control.l1_condition_filters.InputGainFilter.from_design` of it, so the
    condition covers its whole gain set; otherwise the controller's own filters.

    Parameters
    ----------
    design : L1AdaptiveController or JointL1Controller
        The L1 design.

    Returns
    -------
    FixedFilter or InputGainFilter
        Its filter.
    """
    l1 = _generic(design)
    architecture = getattr(design, "input_gain", None)
    if isinstance(architecture, InputGainDesign):
        return InputGainFilter.from_design(architecture, unmatched=l1.C2 is not None)
    return FixedFilter(l1.C1, l1.C2)


def l1_condition(design, uncertainty: UncertaintySet, *, filter=None, tol=1e-9) -> L1Condition:
    """Check the L1-norm condition ``||G_m||_L1 L_m + ||G_um||_L1 L_um < 1`` of a design.

    Source: Xargay, Hovakimyan & Cao (ACC 2010) (small-gain form; module docstring).

    Parameters
    ----------
    design : L1AdaptiveController or JointL1Controller
        Gives ``A_m``, ``b_m``, ``c``, ``b_um`` and, unless ``filter`` is given, the filters.
    uncertainty : UncertaintySet
        The Lipschitz bounds.
    filter : FixedFilter or InputGainFilter, optional
        Keyword-only. The filter to check (default :func:`design_filter`: the design's
        input-gain architecture over its gain set, or its own ``C1``, ``C2``).
    tol : float
        Keyword-only. Relative tolerance of each L1 norm (:func:`l1_norm`).

    Returns
    -------
    L1Condition
        The worst case's value and norms, and every case.

    Raises
    ------
    ValueError
        If ``design`` is not an L1 design, ``uncertainty`` not an :class:`UncertaintySet`,
        ``filter`` of another type or a filter invalid (unstable, not strictly proper, ...).
    """
    l1 = _generic(design)
    if not isinstance(uncertainty, UncertaintySet):
        raise ValueError(f"uncertainty={uncertainty!r} is not an UncertaintySet")
    if filter is None:
        filter = design_filter(design)
    if not isinstance(filter, FixedFilter | InputGainFilter):
        raise ValueError(f"filter={filter!r} is not a FixedFilter or an InputGainFilter")
    rows = []
    for label, c1, c2 in filter.cases(l1.b_m.shape[1]):
        norm_m = l1_norm(matched_system(l1, c1), tol=tol, name="G_m").value
        norm_um = l1_norm(unmatched_system(l1, c2), tol=tol, name="G_um").value
        value = norm_m * uncertainty.matched + norm_um * uncertainty.unmatched
        rows.append((label, norm_m, norm_um, value))
    worst = max(rows, key=lambda row: row[3])
    return L1Condition(
        worst[3], worst[3] < 1.0, 1.0 - worst[3], worst[0], worst[1], worst[2], uncertainty, rows
    )
