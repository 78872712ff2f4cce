"""Scenarios: load and validate, build the plant, controller and reference, and run.

A :class:`Scenario` holds every key by dotted path (``scenario["gait.amplitude"]``, what
overrides and sweeps address) and the same values as typed, frozen sections
(``scenario.gait.amplitude``, ``scenario.section("l1")``), which the builders read.
:func:`setup_run` composes the parts of a run in one place and returns a frozen
:class:`~uwsnake.experiments.parts.RunSetup`.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tomli_w

from uwsnake.blas import one_blas_thread
from uwsnake.experiments.builtin import builtin_names, builtin_text
from uwsnake.experiments.parts import BuildContext, RunSetup
from uwsnake.experiments.registry import CONTROLLERS, DISTURBANCES, GAITS, SECTIONS, sections
from uwsnake.experiments.schema import SCHEMA, ScenarioError, flatten, parse_override
from uwsnake.experiments.settings import section_config
from uwsnake.models.full import FullModel
from uwsnake.models.layout import StateLayout
from uwsnake.params import SnakeParams
from uwsnake.sim import (
    Actuators,
    JointQuantiser,
    JointSensorNoise,
    Simulation,
    SimulationDiverged,
    run_simulation,
)
from uwsnake.sim.result import Result
from uwsnake.sim.streaming import post_signals

__all__ = [
    "Scenario",
    "builtin_names",
    "load_scenario",
    "run_scenario",
    "setup_run",
    "simulate_setup",
]


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: every schema key resolved to its value or default.

    Attributes
    ----------
    values : dict of str to object
        Value of every key in :data:`uwsnake.experiments.schema.SCHEMA` by dotted path.
    explicit : frozenset of str
        The keys the scenario (or an override) set explicitly.

    Notes
    -----
    ``scenario.<section>`` is the frozen config of a table (``scenario.gait``,
    ``scenario.l1``; vectors as tuples) and ``scenario.<key>`` a top-level key
    (``scenario.duration``); :meth:`section` gives the same by name.
    """

    values: dict
    explicit: frozenset
    # the typed tables, of which with_values passes the ones it keeps (so dataclasses.replace
    # of values would keep stale ones: use with_values or with_overrides)
    _sections: dict | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        known = self._sections or {}
        typed = {
            name: known[name] if name in known else section_config(config, name, self.values)
            for name, config in sections().items()
        }
        object.__setattr__(self, "_sections", typed)

    @classmethod
    def from_dict(cls, table: dict) -> Scenario:
        """Validate a nested TOML-like table."""
        flat = flatten(table)
        values = {path: key.default for path, key in SCHEMA.items()}
        for path, value in flat.items():
            values[path] = SCHEMA[path].validate(value)
        return cls(values, frozenset(flat))

    def __getitem__(self, path: str) -> object:
        """Value of the key ``path``."""
        return self.values[path]

    def section(self, name: str) -> object:
        """The typed config of the table ``name`` (``""``: the top-level keys).

        Raises
        ------
        ScenarioError
            If ``name`` is not a table of the schema.
        """
        if name not in self._sections:
            raise ScenarioError(f"no scenario table {name!r}; valid: {sorted(self._sections)}")
        return self._sections[name]

    def __getattr__(self, name: str) -> object:
        typed = self.__dict__.get("_sections")
        if typed is None or name.startswith("_"):  # during unpickling, or a private name
            raise AttributeError(name)
        if name in typed:
            return typed[name]
        try:
            return getattr(typed[""], name)
        except AttributeError:
            raise AttributeError(
                f"Scenario has no table or top-level key {name!r}; tables: {sorted(typed)}"
            ) from None

    def with_values(self, values: dict) -> Scenario:
        """A copy with the validated ``values`` (by path) set explicitly.

        Equal to ``with_overrides(values)``; only the tables of ``values`` are typed again
        (a sweep makes a scenario per sample).
        """
        tables = {path.rpartition(".")[0] for path in values}
        known = {name: typed for name, typed in self._sections.items() if name not in tables}
        return Scenario({**self.values, **values}, self.explicit | frozenset(values), known)

    def with_overrides(self, overrides: list[str] | dict) -> Scenario:
        """Return a copy with ``key=value`` strings (or a dict of paths) applied."""
        items = (
            overrides.items() if isinstance(overrides, dict) else map(parse_override, overrides)
        )
        table = self.to_dict()
        for path, value in items:
            if path not in SCHEMA:
                parse_override(f"{path}=0")  # raises the unknown-key error with a suggestion
            node = table
            *parents, leaf = path.split(".")
            for part in parents:
                node = node.setdefault(part, {})
            node[leaf] = value
        return Scenario.from_dict(table)

    def to_dict(self, explicit_only: bool = True) -> dict:
        """Nested table of the (explicit) keys, suitable for TOML."""
        table: dict = {}
        for path in sorted(self.explicit if explicit_only else self.values):
            value = self.values[path]
            if value is None:
                continue
            node = table
            *parents, leaf = path.split(".")
            for part in parents:
                node = node.setdefault(part, {})
            node[leaf] = value
        return table

    def used_sections(self) -> frozenset[str]:
        """The tables this scenario's run reads: the scenario-wide ones and its controllers'.

        The scenario-wide tables (:data:`~uwsnake.experiments.registry.SECTIONS`, ``""`` for
        the top-level keys) always; then the table of ``controller``
        (:data:`~uwsnake.experiments.registry.CONTROLLERS`) and the tables of the controllers
        it wraps (:data:`_WRAPPED`): ``orientation_l1`` reads ``l1``; ``heading_p`` the
        ``orientation`` schedule and ``heading.joint``'s; ``los`` ``los.direction``'s.
        """
        used = set(SECTIONS)
        name, outermost = self.controller, True
        while name in CONTROLLERS:
            entry = CONTROLLERS[name]
            if entry.config is not None:
                used.add(entry.section)
            wrapped = _WRAPPED.get(name)
            if wrapped is None:
                break
            name, extra = wrapped(self, outermost)
            used.update(extra)
            outermost = False
        return frozenset(used)

    def to_toml(self, *, every_section: bool = False) -> str:
        """Return the scenario as run: every key of :meth:`used_sections`, resolved.

        Unset keys (``None``) are omitted. Loading the text gives back the same values: the
        tables left out are those of controllers the run does not use, at their defaults
        unless the scenario set them. ``every_section=True`` writes every table (``uwsnake
        show``, the identity of a sweep).
        """
        table = self.to_dict(explicit_only=False)
        if not every_section:
            used = self.used_sections()
            table = {
                key: value
                for key, value in table.items()
                if (key if isinstance(value, dict) else "") in used
            }
        return tomli_w.dumps(table)


def _heading_wraps(scenario: Scenario, outermost: bool) -> tuple[str, tuple[str, ...]]:
    # build_heading reads the orientation schedule; under LOS (_heading) it does not
    return scenario.heading.joint, ("orientation",) if outermost else ()


#: ``name -> wraps(scenario, outermost) -> (wrapped controller, further tables read)``: the
#: direction controllers of :mod:`uwsnake.experiments.direction` and what they build on.
_WRAPPED = {
    "orientation_l1": lambda scenario, outermost: ("l1", ()),
    "heading_p": _heading_wraps,
    "los": lambda scenario, outermost: (scenario.los.direction, ()),
}


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a built-in scenario by name or a TOML file by path.

    Raises
    ------
    ScenarioError
        For an unknown name (with the closest built-in), an unreadable file or bad keys.
    """
    text = None
    candidate = Path(name_or_path)
    if str(name_or_path) in builtin_names():
        text = builtin_text(str(name_or_path))
    elif candidate.suffix == ".toml" or candidate.exists():
        try:
            text = candidate.read_text(encoding="utf-8")
        except OSError as error:
            raise ScenarioError(
                f"scenario file {str(candidate)!r} cannot be read: {error}"
            ) from None
        except UnicodeDecodeError as error:
            raise ScenarioError(
                f"scenario file {str(candidate)!r} is not UTF-8 text (byte "
                f"{error.object[error.start]:#04x} at offset {error.start}); TOML files are UTF-8"
            ) from None
    else:
        close = difflib.get_close_matches(str(name_or_path), builtin_names(), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ScenarioError(
            f"unknown scenario {str(name_or_path)!r}{hint}; built-in: {builtin_names()} "
            "or give a path to a .toml file"
        )
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(f"scenario {str(name_or_path)!r} is not valid TOML: {error}") from None
    table.pop("sweep", None)  # the sweep's design (uwsnake.experiments.sweep.design), not a key
    return Scenario.from_dict(table)


# -- building the run -----------------------------------------------------------------------


def robot_params(scenario: Scenario) -> SnakeParams:
    """Return the design robot's :class:`SnakeParams` from the ``robot`` table."""
    robot = scenario.robot
    fields = {
        item.name: getattr(robot, item.name)
        for item in dataclasses.fields(robot)
        if item.name not in ("preset", "current_added_mass")
        and getattr(robot, item.name) is not None
    }
    try:
        return SnakeParams(**fields)
    except ValueError as error:
        raise ScenarioError(f"robot: {error}") from None


def gait(scenario: Scenario, n_links: int):
    """Return the gait reference of ``gait.kind`` from the ``gait`` table."""
    config = scenario.gait
    return GAITS[config.kind](
        n_links - 1,
        amplitude=config.amplitude,
        frequency=config.frequency,
        phase_shift=config.phase_shift,
        offset=config.offset,
    )


def initial_state(scenario: Scenario, n_links: int) -> np.ndarray:
    """Straight robot at ``initial.heading``, ``initial.position``, ``initial.velocity``."""
    initial = scenario.initial
    return StateLayout(n_links).straight(initial.heading, initial.position, initial.velocity)


def plant_params(scenario: Scenario, nominal: SnakeParams) -> SnakeParams:
    """Return the simulated plant: the nominal robot with the ``plant`` scales applied.

    ``plant.drag_scale`` multiplies c_t, c_n, c_t2, c_n2, lambda2, lambda3;
    ``plant.added_mass_scale`` multiplies mu_t, mu_n, lambda1.
    """
    plant = scenario.plant
    scales = (
        (plant.drag_scale, ("c_t", "c_n", "c_t2", "c_n2", "lambda2", "lambda3")),
        (plant.added_mass_scale, ("mu_t", "mu_n", "lambda1")),
    )
    changes = {
        name: scale * getattr(nominal, name)
        for scale, names in scales
        if scale != 1.0
        for name in names
    }
    return nominal.replace(**changes) if changes else nominal


def normal_drag_schedule(scenario: Scenario, plant: SnakeParams):
    """Return ``t -> params`` with c_n, c_n2 (and their torques) scaled by ``1 + a sin(2 pi f t)``.

    ``a = plant.normal_drag_oscillation``, ``f = plant.normal_drag_oscillation_frequency_hz``; the
    coefficients are held over each sample period. ``None`` when ``a = 0``.
    """
    amplitude = scenario.plant.normal_drag_oscillation
    if amplitude == 0.0:
        return None
    frequency = scenario.plant.normal_drag_oscillation_frequency_hz
    names = ("c_n", "c_n2", "lambda2", "lambda3")  # lambda2, lambda3 are normal drag (erratum 5)

    def schedule(t: float) -> SnakeParams:
        factor = 1.0 + amplitude * math.sin(2.0 * math.pi * frequency * t)
        return plant.replace(**{name: factor * getattr(plant, name) for name in names})

    return schedule


def actuator_efficiency(scenario: Scenario, n_links: int) -> np.ndarray | None:
    """Return ``plant.actuator_efficiency`` as an array of n - 1 entries (``None``: all 1)."""
    efficiency = scenario.plant.actuator_efficiency
    if efficiency is None:
        return None
    if len(efficiency) != n_links - 1:
        raise ScenarioError(
            f"plant.actuator_efficiency has {len(efficiency)} entries; "
            f"expected n - 1 = {n_links - 1}"
        )
    return np.asarray(efficiency)


def joint_sensors(scenario: Scenario, n_links: int) -> tuple:
    """The sensor stage of the ``sensor`` table: encoder noise, then quantisation."""
    sensor, stages = scenario.sensor, []
    if sensor.joint_angle_noise or sensor.joint_rate_noise:
        stages.append(JointSensorNoise(n_links, sensor.joint_angle_noise, sensor.joint_rate_noise))
    if sensor.joint_angle_resolution is not None:
        stages.append(
            JointQuantiser(n_links, sensor.joint_angle_resolution, sensor.joint_rate_resolution)
        )
    elif sensor.joint_rate_resolution is not None:
        raise ScenarioError("sensor.joint_rate_resolution needs sensor.joint_angle_resolution")
    return tuple(stages)


def actuators(scenario: Scenario, n_links: int) -> Actuators:
    """The actuator stage of the ``simulation`` table and ``plant.actuator_efficiency``."""
    simulation = scenario.simulation
    return Actuators(
        torque_limit=simulation.torque_limit,
        rate_limit=simulation.torque_rate_limit,
        delay=simulation.actuator_delay,
        efficiency=actuator_efficiency(scenario, n_links),
    )


def setup_run(scenario: Scenario) -> RunSetup:
    """Build the model, controller, reference and initial state of ``scenario``.

    The ``robot`` table is what the controllers are designed with; the simulated plant is
    that robot with the ``plant`` table's departures (drag scale, drag oscillation, actuator
    efficiency) and is measured through the ``sensor`` table's noise. In order: the design
    robot and the plant, the gait, the disturbance (``disturbance.kind``), then the
    controller (``controller``), whose parts may replace the reference and add
    post-processing, figures and metrics.

    Raises
    ------
    ScenarioError
        If a table is inconsistent with the robot or a builder refuses its keys.
    """
    nominal = robot_params(scenario)
    plant = plant_params(scenario, nominal)
    model = FullModel(plant, current_added_mass=scenario.robot.current_added_mass)
    n = nominal.n_links
    reference = gait(scenario, n)
    disturbance = DISTURBANCES[scenario.disturbance.kind](scenario, nominal)
    if scenario.controller not in CONTROLLERS:  # unregistered since the scenario was loaded
        raise ScenarioError(
            f"controller={scenario.controller!r} is not one of {list(CONTROLLERS)}"
        )
    context = BuildContext(
        model=model, nominal=nominal, reference=reference, disturbance=disturbance
    )
    parts = CONTROLLERS[scenario.controller].builder(scenario, context)
    try:
        simulation = Simulation(
            model=model,
            controller=parts.controller,
            reference=reference if parts.reference is None else parts.reference,
            duration=scenario.duration,
            x0=initial_state(scenario, n),
            actuators=actuators(scenario, n),
            sensors=joint_sensors(scenario, n),
            disturbance=disturbance,
            plant_schedule=normal_drag_schedule(scenario, plant),
            integrator=scenario.simulation.integrator,
            rtol=scenario.simulation.rtol,
            atol=scenario.simulation.atol,
            substeps=scenario.simulation.substeps,
            seed=scenario.seed,
            metadata={"scenario": scenario.name, "transient": scenario.simulation.transient},
        )
    except ValueError as error:
        raise ScenarioError(f"scenario {scenario.name!r}: {error}") from None
    return RunSetup(
        scenario=scenario,
        simulation=simulation,
        nominal=nominal,
        transient=scenario.simulation.transient,
        post=parts.post,
        figures=parts.figures,
        metrics=parts.metrics,
    )


def run_scenario(
    scenario: Scenario, *, progress: bool | None = None, compiled: bool | None = None
) -> Result:
    """Build and simulate ``scenario`` (``compiled`` as in :func:`uwsnake.sim.simulate`).

    Raises
    ------
    uwsnake.sim.SimulationDiverged
        With the time, the state and the partial result.
    """
    with one_blas_thread():  # small matrices: threads only spin
        return simulate_setup(setup_run(scenario), progress=progress, compiled=compiled)


def _settings_text(scenario: Scenario) -> str:
    """The keys ``scenario`` sets (its name and description left out), as one line."""
    shown = [
        f"{path}={scenario[path]!r}"
        for path in sorted(scenario.explicit)
        if path not in ("name", "description")
    ]
    return "the scenario sets " + (", ".join(shown) if shown else "no keys")


def simulate_setup(
    setup: RunSetup,
    *,
    progress: bool | None = None,
    compiled: bool | None = None,
    store=None,
) -> Result:
    """Simulate a built scenario and apply its post-processing (e.g. ideal signals).

    ``store`` receives the rows (:mod:`uwsnake.sim.recorder`; default in memory); a run
    recorded on disk is post-processed window by window
    (:func:`uwsnake.sim.streaming.post_signals`).

    Raises
    ------
    uwsnake.sim.SimulationDiverged
        With the time, the state and the partial (post-processed) result.
    ScenarioError
        If the executor refuses the run (e.g. the controller's torque is not finite), or a
        post-processing cannot be computed window by window; the message lists the keys the
        scenario sets.
    """
    try:
        result = run_simulation(
            setup.simulation, compiled=compiled, progress=progress, store=store
        )
    except SimulationDiverged as error:
        error.result = _finish(setup, error.result, store)
        raise
    except ValueError as error:  # e.g. a non-finite torque: name what the scenario set
        raise ScenarioError(
            f"scenario {setup.scenario.name!r}: {error}; {_settings_text(setup.scenario)}"
        ) from None
    return _finish(setup, result, store)


def _finish(setup: RunSetup, result: Result, store) -> Result:
    """``result`` with the scenario's post-processed signals (``RunSetup.post``)."""
    try:
        with one_blas_thread():
            for function in setup.post:
                result = post_signals(result, function, store)
    except ValueError as error:  # a post-processing that a run on disk cannot window
        raise ScenarioError(
            f"scenario {setup.scenario.name!r}: {error}; {_settings_text(setup.scenario)}"
        ) from None
    return result
