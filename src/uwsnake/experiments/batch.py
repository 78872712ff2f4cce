"""Many scenarios at once: their simulations through the planner, batched where they allow it.

Copies of one scenario that differ only in the plant, the seed and the initial state (a Monte
Carlo sweep) share the controller's linear form, the reference and the timing, so
:func:`uwsnake.sim.run_many` runs them as one compiled batch; the rest run one by one.

They also share the design: the controllers are designed on the nominal robot (the ``robot``
table), never on the simulated plant, so scenarios whose values differ only in
:data:`SAMPLE_KEYS` get one controller, reference and post-processing, built once by
:func:`~uwsnake.experiments.assembly.setup_run`, each with its own plant, disturbance and
seed. The key is the scenario's values, not the objects: two equal scenarios loaded apart
share a design too. Only runs the compiled executor takes share one (there the controller is
its linear form, which has no state); the others get their own.
"""

from __future__ import annotations

import copy
import dataclasses
import json

from uwsnake.experiments.assembly import plant_parts, setup_run
from uwsnake.experiments.parts import RunSetup
from uwsnake.experiments.scenario import Scenario
from uwsnake.sim import Result, SimulationDiverged, compiled_obstacles, run_many

__all__ = ["KEPT_DESIGNS", "SAMPLE_KEYS", "run_scenarios", "setups"]

#: The keys a sweep draws per sample, which the design does not read: the plant's drag and
#: added-mass scales and the run's seed.
SAMPLE_KEYS = frozenset({"seed", "plant.drag_scale", "plant.added_mass_scale"})
#: Most designs a ``designs`` dict of :func:`setups` keeps.
KEPT_DESIGNS = 8


def run_scenarios(
    scenarios: list[Scenario],
    *,
    post_process: bool = True,
    designs: dict | None = None,
    signals: bool = True,
) -> list[Result | SimulationDiverged]:
    """Run ``scenarios``, batched where the planner can (module docstring).

    Parameters
    ----------
    scenarios : list of Scenario
        The runs.
    post_process : bool
        Add the signals derived from a whole run: the scenarios' post-processing (e.g. the
        ideal response of paper eq. (12)) and the disturbance's (the true uncertainty); a
        caller that reads only the states, torques and references (a sweep's metrics) skips
        that work with False.
    designs : dict, optional
        Designs kept between calls (:func:`setups`).
    signals : bool
        Record the logged signals (:func:`uwsnake.sim.run_many`); False, for a caller that
        reads only the states, torques and references, needs ``post_process=False``.

    Returns
    -------
    list
        Per scenario, its (post-processed) :class:`~uwsnake.sim.Result`, or the
        :class:`~uwsnake.sim.SimulationDiverged` with the (post-processed) partial result. A
        batched run logs the disturbance's signals and the controller's
        :attr:`LinearForm.logged` signals, not the controller's internal ones.
    """
    built = setups(scenarios, designs)
    simulations = [setup.simulation for setup in built]
    outcomes = run_many(simulations, derived=post_process, signals=signals)
    if not post_process:
        return outcomes
    finished: list[Result | SimulationDiverged] = []
    for setup, outcome in zip(built, outcomes, strict=True):
        if isinstance(outcome, SimulationDiverged):
            outcome.result = setup.finish(outcome.result)
            finished.append(outcome)
        else:
            finished.append(setup.finish(outcome))
    return finished


def setups(scenarios: list[Scenario], designs: dict | None = None) -> list[RunSetup]:
    """:func:`~uwsnake.experiments.assembly.setup_run` of each scenario, designs shared.

    A scenario whose values equal an earlier one's outside :data:`SAMPLE_KEYS`, and whose
    run the compiled executor takes, reuses that one's design (module docstring).
    ``designs`` (filled here) keeps them for later calls: a sweep's worker designs once
    for all its tasks. It holds at most :data:`KEPT_DESIGNS`, the newest.

    Parameters
    ----------
    scenarios : list of Scenario
        The runs.
    designs : dict, optional
        Designs kept between calls (filled here).

    Returns
    -------
    list of RunSetup
        One set-up a scenario, in order.
    """
    built: list[RunSetup] = []
    designs = {} if designs is None else designs
    for scenario in scenarios:
        key = _design_key(scenario)
        template = designs.get(key)
        if template is None:
            setup = setup_run(scenario)
            if not compiled_obstacles(setup.simulation):
                designs[key] = setup
                while len(designs) > KEPT_DESIGNS:
                    del designs[next(iter(designs))]  # the oldest
        else:
            setup = _with_samples(template, scenario)
        built.append(setup)
    return built


def _design_key(scenario: Scenario) -> str:
    """The scenario's values outside :data:`SAMPLE_KEYS`, as exact text (floats by repr)."""
    values = {path: v for path, v in scenario.values.items() if path not in SAMPLE_KEYS}
    return json.dumps(values, sort_keys=True, default=repr)


def _with_samples(template: RunSetup, scenario: Scenario) -> RunSetup:
    """``template``'s design with the plant, disturbance and seed of ``scenario``.

    ``scenario`` differs from ``template.scenario`` only in :data:`SAMPLE_KEYS`; what
    :func:`~uwsnake.experiments.assembly.setup_run` builds from those keys is built again
    here, the same way (``tests/experiments/test_parallel_sweep.py`` checks that the runs are
    bit-identical); the controller, reference, disturbance (a fresh one of the same
    configuration) and post-processing are the template's, which the builders make from the
    design keys alone.
    """
    plant = plant_parts(scenario, template.nominal)
    disturbance = template.simulation.disturbance  # built from the design keys alone
    # A copy of the template's simulation, not a new one (dataclasses.replace would check it
    # again and compute its linear form and reference table again, a third of a sample's
    # set-up): the template passed every check of Simulation, and a sample changes only the
    # plant's coefficients (SAMPLE_KEYS leave the robot's size and links alone), the
    # disturbance's draws and the seed; the cached linear form and reference table are those
    # of the same controller and reference.
    simulation = copy.copy(template.simulation)
    for name, value in (
        ("model", plant.model),
        ("plant_schedule", plant.schedule),
        ("disturbance", None if disturbance is None else disturbance.fresh()),
        ("seed", scenario.seed),
        ("metadata", dict(template.simulation.metadata)),  # its own, as Simulation makes it
    ):
        object.__setattr__(simulation, name, value)  # a frozen dataclass's own fields
    return dataclasses.replace(template, scenario=scenario, simulation=simulation)
