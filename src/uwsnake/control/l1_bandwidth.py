"""A filter bandwidth proposed for a target time-delay margin (bisection on the filter scale).

Faster L1 filters bring the closed loop closer to its ideal reference system (better
tracking) and cost robustness: the time-delay margin falls as the bandwidth grows (Hovakimyan
& Cao, *L1 Adaptive Control Theory*, SIAM 2010, ch. 2). :func:`propose_bandwidth`
finds the fastest time scale of the design's filters that still meets a delay margin.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import control
import numpy as np

from uwsnake.control.input_gain import InputGainDesign
from uwsnake.control.joint_l1 import JointL1Controller
from uwsnake.control.l1_condition import UncertaintySet, l1_condition
from uwsnake.control.l1_margins import joint_margins, redesign
from uwsnake.validation import check_real

__all__ = ["BandwidthProposal", "filter_bandwidth", "propose_bandwidth", "scaled_filters"]


def _time_scaled(num: np.ndarray, den: np.ndarray, scale: float) -> tuple:
    """``F(s / scale)`` as ``(num, den)``, both multiplied by ``scale^order`` (den monic stays)."""
    order = den.size - 1
    powers = scale ** np.arange(order + 1)  # den(s / a) a^order: coefficient i times a^i
    return num * scale ** (order - num.size + 1 + np.arange(num.size)), den * powers


def scaled_filters(controller: JointL1Controller, scale: float) -> JointL1Controller:
    """The same design with its filters time-scaled, ``C(s) -> C(s / scale)``.

    Fixed filters: every pole of C1 and C2 is multiplied by ``scale``; the -3 dB bandwidth
    scales by it and the DC gain stays 1. Input-gain architecture (``controller.input_gain``):
    ``K D(s) -> K D(s / scale)``, written as ``K -> scale K`` and ``D(s) -> D(s / scale) /
    scale``. Then ``C(s; omega) = omega K D / (1 + omega K D)`` becomes ``C(s / scale;
    omega)`` for every ``omega`` of the set, so the filter is time-scaled at every gain and
    stays stable over the whole set (its poles are multiplied by ``scale``). For ``D = 1/s``
    this is ``K -> scale K`` with ``D`` unchanged (the scenario key ``<section>.filter_gain``);
    ``D``'s extra poles (``<section>.d_poles``) are multiplied by ``scale``.

    Parameters
    ----------
    controller : JointL1Controller
        The design.
    scale : float
        The time scale (> 0): filter poles and bandwidths are multiplied by it.

    Returns
    -------
    JointL1Controller
        A new controller; ``controller`` is unchanged.
    """
    if not isinstance(controller, JointL1Controller):
        raise ValueError(f"controller={controller!r} is not a JointL1Controller")
    alpha = check_real("scale", scale, positive=True)
    design = controller.input_gain
    if design is not None:
        num, den = _time_scaled(design.D_num, design.D_den, alpha)
        scaled = InputGainDesign(
            alpha * design.gain,
            D=(num / alpha, den),
            nominal=design.nominal,
            gain_set=design.gain_set,
        )
        return redesign(controller, input_gain=scaled)
    l1 = controller.l1
    c2 = None if l1.C2 is None else _time_scaled(l1.C2.num, l1.C2.den, alpha)
    return redesign(controller, C1=_time_scaled(l1.C1.num, l1.C1.den, alpha), C2=c2)


def filter_bandwidth(controller: JointL1Controller) -> float:
    """The -3 dB bandwidth of the design's ``C1`` [rad/s] (python-control ``bandwidth``).

    Parameters
    ----------
    controller : ~uwsnake.control.joint_l1.JointL1Controller
        The design.

    Returns
    -------
    float
        The bandwidth of its matched filter ``C1`` [rad/s].
    """
    return float(control.bandwidth(controller.l1.C1.as_transfer_function()))


class BandwidthProposal(NamedTuple):
    """Result of :func:`propose_bandwidth`.

    Attributes
    ----------
    scale : float
        Time scale of the filters relative to the given design.
    bandwidth : float
        -3 dB bandwidth of the proposed ``C1`` [rad/s].
    delay_margin : float
        Smallest delay margin over the joints at that bandwidth [s] (>= the target).
    controller : JointL1Controller
        The design with the proposed filters.
    condition : L1Condition or None
        Its L1-norm condition (when an uncertainty set was given).
    """

    scale: float
    bandwidth: float
    delay_margin: float
    controller: JointL1Controller
    condition: object


def _min_delay(controller, plant) -> float:
    return min(m.delay_margin for m in joint_margins(controller, plant, gains=False).values())


def propose_bandwidth(
    controller: JointL1Controller,
    target: float,
    *,
    plant=None,
    uncertainty: UncertaintySet | None = None,
    scales=(1.0 / 16.0, 64.0),
    rtol: float = 1e-3,
) -> BandwidthProposal:
    """The fastest filter (largest bandwidth) whose delay margin meets ``target`` at every joint.

    Bisection on the filter's time scale (:func:`scaled_filters`), in log scale, between
    ``scales``: the low end must meet the target; if the high end does, it is returned.

    Parameters
    ----------
    controller : JointL1Controller
        The design whose filters are scaled.
    target : float
        Smallest acceptable delay margin [s], > 0.
    plant : SimplifiedModel, optional
        Keyword-only. As in :func:`joint_margins`.
    uncertainty : UncertaintySet, optional
        Keyword-only. If given, the proposal reports its L1-norm condition.
    scales : (float, float)
        Keyword-only. The search interval of the time scale, 0 < low < high.
    rtol : float
        Keyword-only. Relative width of the final bracket of the scale.

    Returns
    -------
    BandwidthProposal
        The scale, bandwidth, delay margin and controller of the proposal.

    Raises
    ------
    ValueError
        If ``target`` is not > 0, ``scales`` is not an increasing pair > 0, or even the
        slowest filter misses the target (the message gives its margin).
    """
    target = check_real("target", target, positive=True, unit="s")
    rtol = check_real("rtol", rtol, positive=True, maximum=1.0)
    try:
        low, high = (float(v) for v in scales)
    except (TypeError, ValueError):
        raise ValueError(f"scales={scales!r} must be a pair (low, high)") from None
    if not 0 < low < high < math.inf:
        raise ValueError(f"scales={scales!r} is out of range; valid: 0 < low < high, finite")
    plant = controller.model if plant is None else plant

    def margin(scale: float) -> float:
        return _min_delay(scaled_filters(controller, scale), plant)

    slowest = margin(low)
    if slowest < target:
        raise ValueError(
            f"target={target:g} s is not reachable: at the slowest filter scale {low:g} the "
            f"delay margin is {slowest:.4g} s"
        )
    if margin(high) >= target:
        low = high
    while high / low > 1.0 + rtol:
        mid = math.sqrt(low * high)
        low, high = (mid, high) if margin(mid) >= target else (low, mid)
    chosen = scaled_filters(controller, low)
    condition = None if uncertainty is None else l1_condition(chosen, uncertainty)
    return BandwidthProposal(
        low, filter_bandwidth(chosen), _min_delay(chosen, plant), chosen, condition
    )
