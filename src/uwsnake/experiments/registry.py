"""The registry: every controller, disturbance, gait and scenario section, in one table each.

The tables below are literal; the schema (:data:`uwsnake.experiments.schema.SCHEMA`) is
derived from :func:`sections` and the valid values of ``controller``, ``disturbance.kind`` and
``gait.kind`` are the names of :data:`CONTROLLERS`, :data:`DISTURBANCES` and :data:`GAITS`.
A user adds a controller by an explicit call::

    registry.register_controller("toy", build_toy, config=ToyConfig)  # keys toy.*
    ...
    registry.unregister_controller("toy")

The builder modules never import this module.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, is_dataclass
from functools import partial

from uwsnake.experiments.builders.baselines import (
    ComputedTorqueConfig,
    MRACConfig,
    SlidingModeConfig,
    build_computed_torque,
    build_mrac,
    build_sliding_mode,
)
from uwsnake.experiments.builders.direction import (
    HeadingConfig,
    LOSConfig,
    OrientationConfig,
    build_heading,
    build_los,
    build_orientation,
    heading_wraps,
    los_wraps,
    orientation_wraps,
)
from uwsnake.experiments.builders.joint import (
    L1Config,
    L1TrackingConfig,
    PDConfig,
    build_l1,
    build_pd,
    no_disturbance,
    paper_case_disturbance,
)
from uwsnake.experiments.config import (
    DesignConfig,
    DisturbanceConfig,
    GaitConfig,
    InitialConfig,
    PlantConfig,
    RobotConfig,
    RunConfig,
    SensorConfig,
    SimulationConfig,
)
from uwsnake.references.gaits import EelLike, LateralUndulation

__all__ = [
    "CONTROLLERS",
    "DISTURBANCES",
    "GAITS",
    "JOINT_CONTROLLERS",
    "SECTIONS",
    "ControllerEntry",
    "register_controller",
    "registered_choices",
    "sections",
    "unregister_controller",
]


@dataclass(frozen=True)
class ControllerEntry:
    """One controller of the registry.

    Attributes
    ----------
    builder : callable
        ``builder(scenario, context) -> ControllerParts``
        (:mod:`uwsnake.experiments.parts`).
    config : type or None
        The frozen dataclass of its own keys (``None``: it reads other sections only).
    section : str
        The TOML table of ``config`` (``scenario.<section>``).
    joint : bool
        A joint (gait-tracking) controller, the family ``uwsnake benchmark`` compares;
        direction and guidance controllers that wrap one are not.
    wraps : callable or None
        For a controller that wraps another, ``wraps(scenario, outermost) -> (name, tables)``:
        the wrapped controller's name and the further tables it reads (``outermost``: it is
        the run's ``controller``); :meth:`Scenario.used_sections
        <uwsnake.experiments.scenario.Scenario.used_sections>` follows the chain.
    """

    builder: Callable
    config: type | None
    section: str
    joint: bool
    wraps: Callable | None = None


#: The scenario-wide sections by TOML table (``""``: the top-level keys).
SECTIONS: dict[str, type] = {
    "": RunConfig,
    "robot": RobotConfig,
    "gait": GaitConfig,
    "simulation": SimulationConfig,
    "plant": PlantConfig,
    "sensor": SensorConfig,
    "initial": InitialConfig,
    "disturbance": DisturbanceConfig,
    "design": DesignConfig,
}

#: The controllers by ``controller`` name (change with :func:`register_controller`).
CONTROLLERS: dict[str, ControllerEntry] = {
    "pd": ControllerEntry(build_pd, PDConfig, "pd", joint=True),
    "l1": ControllerEntry(build_l1, L1Config, "l1", joint=True),
    "l1_tracking": ControllerEntry(
        partial(build_l1, section="l1_tracking"), L1TrackingConfig, "l1_tracking", joint=True
    ),
    "computed_torque": ControllerEntry(
        build_computed_torque, ComputedTorqueConfig, "computed_torque", joint=True
    ),
    "mrac": ControllerEntry(build_mrac, MRACConfig, "mrac", joint=True),
    "sliding_mode": ControllerEntry(
        build_sliding_mode, SlidingModeConfig, "sliding_mode", joint=True
    ),
    "orientation_l1": ControllerEntry(
        build_orientation, OrientationConfig, "orientation", joint=False, wraps=orientation_wraps
    ),
    "heading_p": ControllerEntry(
        build_heading, HeadingConfig, "heading", joint=False, wraps=heading_wraps
    ),
    "los": ControllerEntry(build_los, LOSConfig, "los", joint=False, wraps=los_wraps),
}

#: The disturbances by ``disturbance.kind``: ``build(scenario, nominal) -> Disturbance | None``.
DISTURBANCES: dict[str, Callable] = {
    "none": no_disturbance,
    "paper_case1": partial(paper_case_disturbance, case=1),
    "paper_case2": partial(paper_case_disturbance, case=2),
    "paper_case3": partial(paper_case_disturbance, case=3),
}

#: The gaits by ``gait.kind`` (paper eq. (13) and its eel-like variant).
GAITS: dict[str, type] = {"lateral_undulation": LateralUndulation, "eel_like": EelLike}


class _JointControllers(Sequence):
    """The names in :data:`CONTROLLERS` of the joint controllers, in registry order (live)."""

    def _names(self) -> list[str]:
        return [name for name, entry in CONTROLLERS.items() if entry.joint]

    def __getitem__(self, index):
        return self._names()[index]

    def __len__(self) -> int:
        return len(self._names())

    def __repr__(self) -> str:
        return repr(self._names())


#: The joint controllers' names (a live view of :data:`CONTROLLERS`).
JOINT_CONTROLLERS: Sequence[str] = _JointControllers()


def sections() -> dict[str, type]:
    """Every section of the schema: :data:`SECTIONS` and each controller's own.

    Returns
    -------
    dict of str to type
        The config dataclass of each section, by table name.
    """
    own = {e.section: e.config for e in CONTROLLERS.values() if e.config is not None}
    return {**SECTIONS, **own}


def registered_choices() -> dict[str, tuple[str, ...]]:
    """The valid values of the keys that name a registry table, by dotted path.

    Returns
    -------
    dict of str to tuple of str
        ``controller``, ``disturbance.kind`` and ``gait.kind`` -> the registered names.
    """
    return {
        "controller": tuple(CONTROLLERS),
        "disturbance.kind": tuple(DISTURBANCES),
        "gait.kind": tuple(GAITS),
    }


def register_controller(
    name: str,
    builder: Callable,
    *,
    config: type | None = None,
    section: str | None = None,
    joint: bool = True,
    wraps: Callable | None = None,
) -> None:
    """Make ``controller = "<name>"`` available in scenarios.

    Parameters
    ----------
    name : str
        The ``controller`` value.
    builder : callable
        ``builder(scenario, context) -> ControllerParts``; it reads its keys as
        ``scenario.<section>`` (a ``config`` instance).
    config : type, optional
        Frozen dataclass of the controller's own keys, declared with
        :func:`uwsnake.experiments.settings.setting`; they become ``<section>.<field>``.
    section : str, optional
        The TOML table of ``config`` (default ``name``).
    joint : bool
        A joint (gait-tracking) controller, compared by ``uwsnake benchmark``; direction and
        guidance controllers that wrap one pass ``False``.
    wraps : callable, optional
        For a controller that wraps another: ``wraps(scenario, outermost) -> (name, tables)``
        (:class:`ControllerEntry`), so that the tables of the wrapped one are written with
        the scenario.

    Raises
    ------
    ValueError
        If ``name`` is taken, ``builder`` is not callable, or ``config`` is not a dataclass or
        its section is taken.
    """
    section = name if section is None else section
    if not isinstance(name, str) or not name:
        raise ValueError(f"name={name!r} is not a controller name; valid: a non-empty string")
    if name in CONTROLLERS:
        raise ValueError(f"name={name!r} is already registered; valid: not in {list(CONTROLLERS)}")
    if not callable(builder):
        raise ValueError(f"builder={builder!r} is not callable; valid: build(scenario, context)")
    if wraps is not None and not callable(wraps):
        raise ValueError(f"wraps={wraps!r} is not callable; valid: wraps(scenario, outermost)")
    if config is not None:
        if not (isinstance(config, type) and is_dataclass(config)):
            raise ValueError(f"config={config!r} is not a dataclass; valid: a frozen dataclass")
        if not section.isidentifier() or section in sections():
            raise ValueError(
                f"section={section!r} is taken or not an identifier; valid: a new table name, "
                f"not one of {sorted(sections())}"
            )
    CONTROLLERS[name] = ControllerEntry(builder, config, section, joint=joint, wraps=wraps)


def unregister_controller(name: str) -> None:
    """Remove the controller ``name`` (and its section's keys) from the registry.

    Parameters
    ----------
    name : str
        A registered controller's name.

    Raises
    ------
    ValueError
        If ``name`` is not registered.
    """
    if name not in CONTROLLERS:
        raise ValueError(f"name={name!r} is not registered; valid: {list(CONTROLLERS)}")
    del CONTROLLERS[name]
