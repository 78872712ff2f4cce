"""Scenarios to simulations: one built scenario becomes one :class:`~uwsnake.sim.Simulation`.

:func:`run_scenarios` runs many through the planner (:func:`uwsnake.sim.run_many`): copies of
one scenario that differ only in the plant, the seed and the initial state (a Monte Carlo
sweep) run as one compiled batch when their components allow it, the rest one by one.
"""

from __future__ import annotations

from uwsnake.experiments.scenario import Scenario, setup_run
from uwsnake.sim import Actuators, Result, Simulation, SimulationDiverged, run_many

__all__ = ["run_scenarios", "simulation_of"]


def simulation_of(setup) -> Simulation:
    """The :class:`~uwsnake.sim.Simulation` of a built scenario (a ``RunSetup``)."""
    scenario = setup.scenario
    return Simulation(
        model=setup.model,
        controller=setup.controller,
        reference=setup.reference,
        duration=scenario["duration"],
        x0=setup.x0,
        actuators=Actuators(
            torque_limit=scenario["simulation.torque_limit"],
            efficiency=setup.actuator_efficiency,
        ),
        sensors=() if setup.sensor is None else (setup.sensor,),
        disturbance=setup.disturbance,
        plant_schedule=setup.plant_schedule,
        integrator=scenario["simulation.integrator"],
        substeps=scenario["simulation.substeps"],
        seed=scenario["seed"],
        metadata={"scenario": scenario["name"], "transient": setup.transient},
    )


def run_scenarios(scenarios: list[Scenario]) -> list[Result | SimulationDiverged]:
    """Run ``scenarios``, batched where the planner can (module docstring).

    Returns
    -------
    list
        Per scenario, its post-processed :class:`~uwsnake.sim.Result`, or the
        :class:`~uwsnake.sim.SimulationDiverged` with the post-processed partial result. A
        batched run logs the disturbance's signals and the controller's
        :attr:`LinearForm.logged` signals, not the controller's internal ones.
    """
    setups = [setup_run(scenario) for scenario in scenarios]
    outcomes = run_many([simulation_of(setup) for setup in setups])
    finished = []
    for setup, outcome in zip(setups, outcomes, strict=True):
        if isinstance(outcome, SimulationDiverged):
            outcome.result = setup.finish(outcome.result)
            finished.append(outcome)
        else:
            finished.append(setup.finish(outcome))
    return finished
