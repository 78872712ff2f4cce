"""Figures of an L1 run: the two tracking errors, and the uncertainty estimates vs the truth.

:func:`plot_ideal_deviation` shows, per joint, y - y_id (the deviation from the ideal
response of paper eq. (12), what the L1 theory bounds) over phi - phi_ref (the gait tracking
error, which with the paper's ``r = gait`` also holds the designed lag of y_id behind the
gait), with both RMS values in the title. :func:`plot_uncertainty_estimates` shows the
adaptive law's estimates ``sigma_hat_m`` [N m] or ``sigma_hat_um`` [rad/s] against the true
values ``sigma_true_m`` / ``sigma_true_um`` (the logged ``sigma_true`` in the same coordinates,
:func:`uwsnake.sim.paper_cases.ideal_signals`) where the run has them.
:func:`l1_figures` is the set :func:`uwsnake.plots.figures.standard_figures` adds: each figure
exactly when its signals are logged.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from functools import partial

import numpy as np
from matplotlib.figure import Figure

from uwsnake.analysis.metrics import tracking_metrics
from uwsnake.plots.panels import joint_panels, select_joints
from uwsnake.plots.style import LineStyle, check_result
from uwsnake.sim.result import Result

__all__ = [
    "UNCERTAINTY_PARTS",
    "l1_figure_makers",
    "l1_figures",
    "plot_ideal_deviation",
    "plot_uncertainty_estimates",
]

#: The two parts of the L1 uncertainty: estimate signal, true signal, unit, title, panel.
UNCERTAINTY_PARTS = {
    "matched": (
        "sigma_hat_m",
        "sigma_true_m",
        "N m",
        r"Matched uncertainty $\sigma_m$ (torque-equivalent)",
        "joint {j}",
    ),
    "unmatched": (
        "sigma_hat_um",
        "sigma_true_um",
        "rad/s",
        r"Unmatched uncertainty $\sigma_{um}$ (components along $b_{um}$)",
        "component {j}",
    ),
}

#: Line of phi - phi_ref behind y - y_id.
_GAIT_ERROR: LineStyle = {"color": "0.55", "linestyle": "-", "linewidth": 0.9}


def _joint_signal(result: Result, name: str) -> np.ndarray | None:
    """The signal ``name`` if it has one column per joint, else ``None``."""
    values = result.signals.get(name)
    shape = (result.time.size, result.n_links - 1)
    return None if values is None or np.shape(values) != shape else np.asarray(values)


def plot_ideal_deviation(result: Result, joints: int | Iterable[int] | None = None) -> Figure:
    """The two tracking errors of an L1 run per joint: y - y_id and phi - phi_ref.

    Parameters
    ----------
    result : Result
        A run with the signal ``y_id`` (paper eq. (12)), shape (N, n - 1).
    joints : int or iterable of int, optional
        1-based joint numbers (tail = 1); all by default.

    Returns
    -------
    Figure
        One panel per joint against time [s], in rad: ``y - y_id`` (``C0``, gid
        ``"measured"``) over ``phi - phi_ref`` (grey, gid ``"reference"``, where the run has
        joint references); the title gives both RMS values after the transient (the
        metrics ``rms_y_minus_y_id`` and ``rms_tracking_error``). The y-axis shows the
        steady band; the start-up error beyond it is marked.

    Raises
    ------
    ValueError
        If the run has no ``y_id`` of that shape, or for a joint out of range.
    """
    result = check_result(result)
    y_id = _joint_signal(result, "y_id")
    if y_id is None:
        raise ValueError(
            f"result has no signal 'y_id' of shape (N, n - 1); signals: {sorted(result.signals)}"
        )
    selected = select_joints(result, joints)
    gait_error = None
    if result.joint_references is not None:
        gait_error = result.joint_angles - result.joint_references
    metrics = tracking_metrics(result, result.metadata.get("transient", 2.0))
    parts = [rf"$y - y_{{id}}$ {metrics['rms_y_minus_y_id']:.3g} rad"]
    if "rms_tracking_error" in metrics:
        parts.append(rf"$\phi - \phi_{{ref}}$ {metrics['rms_tracking_error']:.3g} rad")
    title = (
        "Joint tracking errors\n"
        f"rms over all joints after {metrics['transient']:.3g} s: " + ", ".join(parts)
    )
    return joint_panels(
        result,
        result.joint_angles - y_id,
        references=gait_error,
        overlays={},
        joints=selected,
        title=title,
        symbol="error",
        unit="rad",
        measured_label=r"$y - y_{id}$: deviation from the ideal response (L1 bound)",
        reference_style=_GAIT_ERROR,
        reference_label=r"$\phi - \phi_{ref}$: gait tracking error",
        robust=True,
    )


def plot_uncertainty_estimates(
    result: Result, part: str = "matched", *, joints: int | Iterable[int] | None = None
) -> Figure:
    """The L1 estimate of the matched or unmatched uncertainty, with the truth if logged.

    Parameters
    ----------
    result : Result
        A run with the signal ``sigma_hat_m`` (``part="matched"``) or ``sigma_hat_um``
        (``"unmatched"``), shape (N, n - 1); ``sigma_true_m`` / ``sigma_true_um`` are drawn
        where logged.
    part : {"matched", "unmatched"}
        Which part (:data:`UNCERTAINTY_PARTS`).
    joints : int or iterable of int, optional
        1-based panel numbers (joints for the matched part, components along ``b_um`` for the
        unmatched one); all by default.

    Returns
    -------
    Figure
        One panel each against time [s]: the estimate (``C0``, gid ``"measured"``) and the
        true value (``C1`` dotted, gid ``"overlay:true"``), in N m (matched: the
        torque-equivalent) or rad/s (unmatched); y-axis on the steady band.

    Raises
    ------
    ValueError
        For an unknown ``part``, a run without the estimate, or a joint out of range.
    """
    result = check_result(result)
    if part not in UNCERTAINTY_PARTS:
        raise ValueError(f"part={part!r} is not valid; valid: {list(UNCERTAINTY_PARTS)}")
    estimate_name, true_name, unit, title, panel_title = UNCERTAINTY_PARTS[part]
    estimate = _joint_signal(result, estimate_name)
    if estimate is None:
        raise ValueError(
            f"result has no signal {estimate_name!r} of shape (N, n - 1); "
            f"signals: {sorted(result.signals)}"
        )
    truth = _joint_signal(result, true_name)
    symbol = r"$\sigma_m$" if part == "matched" else r"$\sigma_{um}$"
    return joint_panels(
        result,
        estimate,
        references=None,
        overlays={} if truth is None else {"true": truth},
        joints=select_joints(result, joints),
        title=title + (": L1 estimate and true value" if truth is not None else ": L1 estimate"),
        symbol=symbol,
        unit=unit,
        measured_label="L1 estimate",
        panel_title=panel_title,
        robust=True,
    )


def l1_figures(result: Result) -> dict[str, Figure]:
    """The L1 figures whose signals ``result`` logs, by name.

    Parameters
    ----------
    result : ~uwsnake.sim.result.Result
        The run.

    Returns
    -------
    dict of str to Figure
        ``"ideal_deviation"`` where ``y_id`` is logged; ``"uncertainty_matched"`` and
        ``"uncertainty_unmatched"`` where ``sigma_hat_m`` and ``sigma_hat_um`` are.
    """
    figures: dict[str, Figure] = {}
    for name, make in l1_figure_makers(result).items():
        figures[name] = make(result)
    return figures


def l1_figure_makers(result: Result) -> dict[str, Callable[[Result], Figure]]:
    """The makers of :func:`l1_figures`' figures, by name, each called as ``make(result)``.

    Parameters
    ----------
    result : ~uwsnake.sim.result.Result
        The run (which signals it logs).

    Returns
    -------
    dict of str to callable
        ``name -> make`` for the figures :func:`l1_figures` draws, in its order.
    """
    makers: dict[str, Callable[[Result], Figure]] = {}
    if _joint_signal(result, "y_id") is not None:
        makers["ideal_deviation"] = plot_ideal_deviation
    for part, (estimate_name, *_rest) in UNCERTAINTY_PARTS.items():
        if _joint_signal(result, estimate_name) is not None:
            makers[f"uncertainty_{part}"] = partial(plot_uncertainty_estimates, part=part)
    return makers
