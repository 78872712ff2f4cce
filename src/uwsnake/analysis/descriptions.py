"""What every metric of ``summary.json`` means: its unit and one line of words, written once.

:data:`METRIC_DESCRIPTIONS` holds every metric that :mod:`uwsnake.analysis.metrics` and
:mod:`uwsnake.analysis.direction` compute, by key; a key with ``{k}`` or ``{j}`` stands for
the numbered family (``window0_mean_heading``, ``window1_mean_heading``, ...). The run summary
of ``uwsnake run`` (:func:`summary_lines`), the HTML report (:mod:`uwsnake.plots.report`) and
the table in ``docs/results.md`` (:func:`metrics_markdown`) all take their words from here.

Two tracking errors are told apart everywhere, because for an L1 run with the paper's
reference ``r = gait`` they differ by design: ``rms_y_minus_y_id`` is the deviation of the
joint angles y = phi from the ideal response y_id of paper eq. (12), the quantity the L1
theory bounds; ``rms_tracking_error`` is the error to the gait itself, which then also holds
the lag of y_id = H_m K_g phi_ref behind the gait (about 0.12 rad on the paper's cases).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from uwsnake.analysis.direction import CROSS_TRACK_BAND, SETTLING_FRACTION

__all__ = [
    "METRIC_DESCRIPTIONS",
    "SUMMARY_METRICS",
    "MetricDescription",
    "describe",
    "metrics_markdown",
    "summary_lines",
]


@dataclass(frozen=True)
class MetricDescription:
    """One metric: its unit and what it means.

    Attributes
    ----------
    unit : str
        SI unit (``"-"``: none).
    meaning : str
        One line of words, with the formula where one helps.
    ideal_note : str
        Added to ``meaning`` where the run has the ideal signals of paper eq. (12) (an L1
        paper case), to tell the metric from the one L1 theory bounds (:meth:`text`).
    """

    unit: str
    meaning: str
    ideal_note: str = ""

    def text(self, *, ideal: bool = True) -> str:
        """The meaning, with :attr:`ideal_note` if ``ideal`` (the run logs ``y_id``).

        Parameters
        ----------
        ideal : bool, optional
            Whether the run logs the ideal signals ``y_id``; default True.

        Returns
        -------
        str
            The one-line meaning, with the ideal-signal note appended where it applies.
        """
        return f"{self.meaning}; {self.ideal_note}" if ideal and self.ideal_note else self.meaning


_D = MetricDescription
_BAND = f"{100 * SETTLING_FRACTION:g} %"

#: Every metric of ``summary.json`` by key (``{k}``: heading window k, ``{j}``: waypoint j).
METRIC_DESCRIPTIONS: dict[str, MetricDescription] = {
    # uwsnake.analysis.metrics.tracking_metrics
    "transient": _D(
        "s",
        "samples before it are left out of the tracking and torque metrics (at most half the run)",
    ),
    "rms_tracking_error": _D(
        "rad",
        "rms(phi - phi_ref), all joints: gait tracking error",
        "with the paper's r = gait it includes the designed lag of y_id behind the gait",
    ),
    "max_tracking_error": _D("rad", "max |phi - phi_ref| over all joints"),
    "rms_y_minus_y_id": _D(
        "rad",
        "rms(y - y_id), all joints: deviation from the ideal response y_id of paper eq. (12), "
        "what the L1 theory bounds",
    ),
    "max_y_minus_y_id": _D("rad", "max |y - y_id| over all joints (paper eq. (12))"),
    "rms_u_minus_u_id": _D(
        "N m", "rms(u - u_id), all joints: torque minus the ideal L1 torque of paper eq. (12)"
    ),
    "rms_torque": _D("N m", "rms of all joint torques"),
    "torque_total_variation": _D(
        "N m", "sum over joints of sum_k |u_{k+1} - u_k|: how much the torque chatters"
    ),
    "energy": _D("J", "actuator work int sum_i |u_i dphi_i| dt over the run, both ways positive"),
    # uwsnake.analysis.metrics.locomotion_metrics
    "window_start": _D("s", "start of the locomotion window (default: the second half)"),
    "window_end": _D("s", "end of the locomotion window"),
    "mean_forward_speed": _D("m/s", "net CM displacement over the locomotion window / its length"),
    "mean_velocity_x": _D("m/s", "mean CM velocity along x over the locomotion window"),
    "mean_velocity_y": _D("m/s", "mean CM velocity along y over the locomotion window"),
    "mean_heading": _D("rad", "mean heading mean(theta) over the locomotion window"),
    "distance_travelled": _D("m", "length of the CM path over the whole run"),
    # uwsnake.analysis.transport.transport_metrics
    "mean_power": _D("W", "actuator work over the run / the run's length"),
    "energy_per_metre": _D("J/m", "actuator work over the run / distance_travelled"),
    "cost_of_transport": _D("-", "actuator work / (total mass g distance_travelled), Tucker 1975"),
    # uwsnake.analysis.direction.window_metrics
    "heading_running_mean_period": _D(
        "s", "window of the heading's running mean: one gait period"
    ),
    "window{k}_heading_ref": _D("rad", "desired heading varphi_0 in window k of the schedule"),
    "window{k}_mean_heading": _D("rad", "mean heading over the second half of window k"),
    "window{k}_heading_error": _D(
        "rad", "mean heading - varphi_0 over the second half of window k"
    ),
    "window{k}_mean_forward_speed": _D(
        "m/s", "net CM displacement / time over the second half of window k"
    ),
    "window{k}_heading_oscillation": _D(
        "rad", "max |varphi - its one-period running mean| over the second half of window k"
    ),
    "window{k}_rms_torque": _D("N m", "rms joint torque over the second half of window k"),
    "window{k}_settling_time": _D(
        "s",
        f"from the switch until the heading's running mean stays within {_BAND} of the "
        "step (inf: never)",
    ),
    # uwsnake.analysis.direction.los_metrics
    "cross_track_settling_time": _D(
        "s",
        f"until the cross-track error's running mean stays within {CROSS_TRACK_BAND:g} m of 0 "
        "(inf: never)",
    ),
    "cross_track_steady_mean": _D("m", "mean cross-track error over the last quarter of the run"),
    "cross_track_steady_oscillation": _D(
        "m", "max |cross-track error - its running mean| over the last quarter of the run"
    ),
    "cross_track_max": _D("m", "max |cross-track error| over the run"),
    "mean_along_path_speed": _D("m/s", "CM speed along the path over the last quarter of the run"),
    "mean_speed": _D("m/s", "net CM speed over the last quarter of the run"),
    "waypoint{j}_time": _D("s", "when the circle of acceptance of waypoint j was reached"),
}

#: The metrics ``uwsnake run`` prints, in order (those the run has): for an L1 run with the
#: ideal signals, the paper's rms(y - y_id) next to the gait tracking error.
SUMMARY_METRICS = (
    "rms_y_minus_y_id",
    "rms_tracking_error",
    "max_tracking_error",
    "rms_torque",
    "mean_forward_speed",
)

#: The numbered families as (pattern, key): ``{k}`` and ``{j}`` match a number.
_FAMILIES = [
    (re.compile(re.escape(key).replace(r"\{k\}", "[0-9]+").replace(r"\{j\}", "[0-9]+")), key)
    for key in METRIC_DESCRIPTIONS
    if "{" in key
]


def describe(name: str) -> MetricDescription | None:
    """The description of the metric ``name`` (numbered families included), or ``None``.

    Parameters
    ----------
    name : str
        A key of ``summary.json``'s metrics, e.g. ``"rms_tracking_error"`` or
        ``"window1_settling_time"``.

    Returns
    -------
    MetricDescription or None
        ``None`` for a metric this table does not know (e.g. one a user's scenario adds).
    """
    if name in METRIC_DESCRIPTIONS:
        return METRIC_DESCRIPTIONS[name]
    for pattern, key in _FAMILIES:
        if pattern.fullmatch(name):
            return METRIC_DESCRIPTIONS[key]
    return None


def summary_lines(metrics: dict[str, float], names=SUMMARY_METRICS) -> list[str]:
    """One line per metric of ``names`` that ``metrics`` holds: value, unit and meaning.

    Parameters
    ----------
    metrics : dict of str to float
        ``summary.json``'s metrics.
    names : sequence of str
        The metrics to show, in order (default :data:`SUMMARY_METRICS`).

    Returns
    -------
    list of str
        ``"<name> = <value> <unit>  <meaning>"``, names padded to one width; the meanings
        carry their ideal-signal notes if ``metrics`` has ``rms_y_minus_y_id``.
    """
    shown = [name for name in names if name in metrics]
    ideal = "rms_y_minus_y_id" in metrics
    values, meanings = [], []
    for name in shown:
        description = describe(name)
        unit = "" if description is None or description.unit == "-" else f" {description.unit}"
        values.append(f"{metrics[name]:.4g}{unit}")
        meanings.append("" if description is None else f"  {description.text(ideal=ideal)}")
    name_width = max((len(name) for name in shown), default=0)
    value_width = max((len(value) for value in values), default=0)
    return [
        f"{name:<{name_width}} = {value:<{value_width}}{meaning}".rstrip()
        for name, value, meaning in zip(shown, values, meanings, strict=True)
    ]


def metrics_markdown() -> str:
    """The metric table of ``docs/results.md``: key, unit, meaning (a Markdown table).

    Returns
    -------
    str
        The Markdown table, one row per metric, ending in a newline.
    """
    rows = ["| metric | unit | meaning |", "|---|---|---|"]
    for name, description in METRIC_DESCRIPTIONS.items():
        meaning = description.text().replace("|", "\\|")
        rows.append(f"| `{name}` | {description.unit} | {meaning} |")
    return "\n".join(rows) + "\n"
