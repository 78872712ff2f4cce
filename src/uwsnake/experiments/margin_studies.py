"""Studies of the L1 design's margins: tracking error and margins against the filter and the gain.

``uwsnake study filter-bandwidth SCENARIO`` scales the time of the L1 filters,
``C(s) -> C(s / a)``: the poles of C1 and C2 times ``a`` for the paper's fixed filters
(``<section>.c1_poles``, ``c2_poles``), ``K -> a K`` and the poles of ``D`` times ``a`` for the
input-gain architecture (``<section>.filter_gain``, ``d_poles``; ``K D(s) -> K D(s / a)``,
:func:`~uwsnake.control.l1_bandwidth.scaled_filters`). ``uwsnake study input-gain SCENARIO``
lowers the actuators' efficiency (all joints, or one). The scenario's controller is ``l1`` or
``l1_tracking`` (the section of the same name configures it). Each point is one simulated run
(its RMS tracking error) and the margins of the design's sampled linear loop
(:mod:`uwsnake.control.l1_margins`; of its linear regime, below the actuator limits, when it
is told them) on the simplified plant with that efficiency, and the L1-norm condition
(:mod:`uwsnake.control.l1_condition`) for the design's uncertainty set.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from matplotlib.figure import Figure

from uwsnake.control.joint_l1 import JointL1Controller
from uwsnake.control.l1_bandwidth import filter_bandwidth
from uwsnake.control.l1_condition import UncertaintySet, design_filter, l1_condition
from uwsnake.control.l1_condition_filters import InputGainFilter
from uwsnake.control.l1_margins import joint_margins
from uwsnake.experiments.assembly import setup_run
from uwsnake.experiments.presets import run_preset
from uwsnake.experiments.scenario import Scenario
from uwsnake.experiments.sweep.design import Design, Factor
from uwsnake.validation import check_integer, check_real

__all__ = [
    "BANDWIDTH_SCALES",
    "EFFICIENCIES",
    "L1_CONTROLLERS",
    "MARGIN_COLUMNS",
    "MarginColumns",
    "filter_bandwidth_study",
    "input_gain_study",
    "margin_figure",
]

#: Time scales of the filters (1 = the scenario's filters; 12 = the docs' fast filter).
BANDWIDTH_SCALES = (0.5, 1.0, 2.0, 4.0, 8.0, 12.0)
#: Actuator efficiencies of the input-gain study.
EFFICIENCIES = (1.0, 0.8, 0.6, 0.5, 0.4, 0.3)
#: The table's columns after the swept variable.
MARGIN_COLUMNS = (
    "diverged",
    "rms_tracking_error",
    "delay_margin",
    "delay_margin_joint",
    "gain_lower",
    "gain_upper",
    "l1_condition",
    "regime",
)
#: The controllers a margin study accepts (each configured by the section of its name).
L1_CONTROLLERS = ("l1", "l1_tracking")


def _section(scenario: Scenario) -> str:
    """The L1 section of ``scenario`` (its controller's name), or ValueError."""
    name = scenario["controller"]
    if name not in L1_CONTROLLERS:
        raise ValueError(
            f"a margin study needs an L1 controller; got controller={name!r}; valid: "
            f"{L1_CONTROLLERS}"
        )
    return name


def _scaled(scenario: Scenario, scale: float) -> dict:
    """The overrides that time-scale the filters of ``scenario``'s L1 design by ``scale``."""
    section = _section(scenario)
    config = scenario.section(section)  # L1Config or L1TrackingConfig
    if config.architecture == "input_gain":  # K D(s) -> K D(s / a)
        return {
            f"{section}.filter_gain": scale * config.filter_gain,
            f"{section}.d_poles": [scale * p for p in config.d_poles],
        }
    return {  # C(s) -> C(s / a)
        f"{section}.c1_poles": [scale * p for p in config.c1_poles],
        f"{section}.c2_poles": [scale * p for p in config.c2_poles],
    }


def _l1_controller(scenario: Scenario) -> JointL1Controller:
    """The controller ``scenario`` builds, checked to be the joint L1 design."""
    controller = setup_run(scenario).simulation.controller
    if not isinstance(controller, JointL1Controller):  # a builder registered over l1's name
        raise ValueError(
            f"controller={scenario['controller']!r} builds a {type(controller).__name__}; a "
            "margin study needs a JointL1Controller"
        )
    return controller


def _margin_row(
    controller: JointL1Controller,
    efficiency: np.ndarray | None,
    condition: Callable[[JointL1Controller], float] | None,
) -> dict:
    """The margins of one design: the columns of :data:`MARGIN_COLUMNS` but the run's."""
    margins = joint_margins(controller, efficiency=efficiency)
    stable = [m for m in margins.values() if m.stable]
    worst = min(margins, key=lambda j: margins[j].delay_margin)
    return {
        "delay_margin": margins[worst].delay_margin,
        "delay_margin_joint": worst,
        "gain_lower": max((m.gain_lower for m in stable), default=float("nan")),
        "gain_upper": min((m.gain_upper for m in stable), default=float("nan")),
        "l1_condition": float("nan") if condition is None else condition(controller),
        "regime": margins[worst].regime,
    }


@dataclass(frozen=True)
class MarginColumns:
    """A margin preset's extra columns of a sample: the margins of its design.

    ``MarginColumns(study)(sample, outcome)``: ``bandwidth`` (filter-bandwidth study only)
    and the margins of :data:`MARGIN_COLUMNS` of the sample's L1 design, computed from its
    scenario where the sample runs (the run's own columns come from the sweep's metrics).

    Parameters
    ----------
    study : {"filter-bandwidth", "input-gain"}
        The preset: the design's own uncertainty set and filter, or the plant's actuator
        efficiencies (``plant.actuator_efficiency``) in the loop and the condition.
    """

    study: str
    post_process = False

    def __post_init__(self) -> None:
        if self.study not in ("filter-bandwidth", "input-gain"):
            raise ValueError(
                f"study={self.study!r} is not a margin preset; valid: 'filter-bandwidth', "
                "'input-gain'"
            )

    def __call__(self, sample: Scenario, outcome: object) -> dict:
        """The columns of one sample (``outcome``, its run, is not read)."""
        controller = _l1_controller(sample)
        if self.study == "filter-bandwidth":
            row = {"bandwidth": filter_bandwidth(controller)}
            return row | _margin_row(controller, None, _design_condition)
        efficiency = np.asarray(sample["plant.actuator_efficiency"], dtype=float)
        condition = None if controller.input_gain is None else _at_efficiency(efficiency)
        return _margin_row(controller, efficiency, condition)


def _study_row(variable: str, values: list, extra: tuple = ()) -> Callable[[dict], dict]:
    """A margin study's row of a sweep row: ``variable`` (value ``index`` of ``values``)."""

    def study_row(row: dict) -> dict:
        head = {variable: values[row["index"]], **{name: row[name] for name in extra}}
        margins = {name: row[name] for name in MARGIN_COLUMNS if name != "rms_tracking_error"}
        return head | margins | {"rms_tracking_error": row["rms_tracking_error"]}

    return study_row


def _design_condition(controller: JointL1Controller) -> float:
    """The L1-norm condition value of the design's own filter over its uncertainty set."""
    return l1_condition(controller, UncertaintySet.around(controller)).value


def _at_efficiency(efficiency: np.ndarray) -> Callable[[JointL1Controller], float]:
    """``controller -> condition value`` of the input-gain filter at these efficiencies."""

    def condition(controller: JointL1Controller) -> float:
        # the design's K, D(s) and C2 switch, with the set shrunk to the efficiencies
        design = design_filter(controller)
        assert isinstance(design, InputGainFilter)  # used for input-gain designs only
        gain = replace(design, omega_lower=efficiency, omega_upper=efficiency)
        bounds = UncertaintySet.around(controller, efficiency=efficiency)
        return l1_condition(controller, bounds, filter=gain).value

    return condition


def filter_bandwidth_study(
    scenario: Scenario,
    scales: Sequence[float] = BANDWIDTH_SCALES,
    *,
    progress: Callable[[dict], None] | None = None,
    engine: dict | None = None,
) -> list:
    """Run ``scenario`` with its L1 filters time-scaled by each of ``scales``.

    Parameters
    ----------
    scenario : Scenario
        An L1 scenario (``controller`` in :data:`L1_CONTROLLERS`), e.g. ``paper-case3``.
    scales : sequence of float
        Filter time scales ``a`` > 0 (see the module docstring for the keys they scale).
    progress : callable, optional
        ``progress(row)`` after each point (in the order of the rows).
    engine : dict, optional
        Keyword-only. Keyword arguments of the sweep (``out_dir`` for its journal and files,
        ``workers``, ``scheduler``, ...; :func:`uwsnake.experiments.presets.run_preset`).

    Returns
    -------
    list of dict
        ``scale``, ``bandwidth`` (-3 dB of C1 [rad/s]; for the input-gain architecture the
        nominal filter, ``omega = 1``) and :data:`MARGIN_COLUMNS`; the L1 condition uses
        :meth:`UncertaintySet.around` of the scenario's design and its own filter (for the
        input-gain architecture, over its whole gain set).
    """
    _section(scenario)
    scales = [check_real("scales", scale, positive=True) for scale in scales]
    overrides = [_scaled(scenario, scale) for scale in scales]
    design = Design(
        tuple(Factor(key, "grid", tuple(o[key] for o in overrides)) for key in overrides[0]),
        zipped=True,
    )
    return run_preset(
        scenario,
        design,
        columns=MarginColumns("filter-bandwidth"),
        study_row=_study_row("scale", scales, ("bandwidth",)),
        progress=progress,
        engine=engine,
    )


def input_gain_study(
    scenario: Scenario,
    efficiencies: Sequence[float] = EFFICIENCIES,
    *,
    joint: int | None = None,
    progress: Callable[[dict], None] | None = None,
    engine: dict | None = None,
) -> list:
    """Run ``scenario`` with the actuators at each efficiency (all joints or ``joint`` only).

    Parameters
    ----------
    scenario : Scenario
        An L1 scenario.
    efficiencies : sequence of float
        Fractions (0, 1] of the commanded torque delivered (``plant.actuator_efficiency``).
    joint : int, optional
        Keyword-only. Only this joint (1 .. n - 1) is weakened; default all of them.
    progress : callable, optional
        Keyword-only. ``progress(row)`` after each point (in the order of the rows).
    engine : dict, optional
        Keyword-only. Keyword arguments of the sweep (``out_dir`` for its journal and files,
        ``workers``, ``scheduler``, ...; :func:`uwsnake.experiments.presets.run_preset`).

    Returns
    -------
    list of dict
        ``efficiency`` and :data:`MARGIN_COLUMNS` (margins of the loop whose plant has the
        efficiencies). ``l1_condition``: for the input-gain architecture, the condition at
        these efficiencies (the filter ``C(s; omega)`` at ``omega`` = the efficiencies, the
        uncertainty of :meth:`UncertaintySet.around` with them); NaN for the fixed filters,
        whose condition has no input gain ((omega - 1) u is not Lipschitz in x).
    """
    _section(scenario)
    joints = _l1_controller(scenario).model.n - 1
    if joint is not None and not 1 <= check_integer("joint", joint, minimum=1) <= joints:
        raise ValueError(f"joint={joint!r} is out of range; valid: a joint 1 .. {joints}")
    weak = np.arange(1, joints + 1) == joint
    values = [
        check_real("efficiencies", value, positive=True, maximum=1.0) for value in efficiencies
    ]
    lists = [
        (np.full(joints, value) if joint is None else np.where(weak, value, 1.0)).tolist()
        for value in values
    ]
    design = Design((Factor("plant.actuator_efficiency", "grid", tuple(lists)),))
    return run_preset(
        scenario,
        design,
        columns=MarginColumns("input-gain"),
        study_row=_study_row("efficiency", values),
        progress=progress,
        engine=engine,
    )


def margin_figure(rows: list, variable: str, *, label: str, title: str) -> Figure:
    """RMS tracking error, smallest delay margin, worst lower gain limit against ``variable``.

    Parameters
    ----------
    rows : list of dict
        The study's rows, each with ``variable``, ``rms_tracking_error`` [rad],
        ``delay_margin`` [s] and ``gain_lower`` [-].
    variable : str
        The row key on the x axis (logarithmic for ``"bandwidth"``).
    label : str
        The x axis label.
    title : str
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        Three panels side by side.
    """
    fig = Figure(figsize=(10.0, 3.6), layout="constrained")
    axes = fig.subplots(1, 3)
    x = [row[variable] for row in rows]
    panels = (
        ("rms_tracking_error", "RMS tracking error [rad]"),
        ("delay_margin", "smallest delay margin [s]"),
        ("gain_lower", "worst lower gain limit [-]"),
    )
    for ax, (key, ylabel) in zip(axes, panels, strict=True):
        ax.plot(x, [row[key] for row in rows], "o-")
        ax.set_xlabel(label)
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
    if variable == "bandwidth":
        for ax in axes:
            ax.set_xscale("log")
    fig.suptitle(title)
    return fig
