"""Many scenarios at once: their simulations through the planner, batched where they allow it.

Copies of one scenario that differ only in the plant, the seed and the initial state (a Monte
Carlo sweep) share the controller's linear form, the reference and the timing, so
:func:`uwsnake.sim.run_many` runs them as one compiled batch; the rest run one by one.
"""

from __future__ import annotations

from uwsnake.experiments.scenario import Scenario, setup_run
from uwsnake.sim import Result, SimulationDiverged, run_many

__all__ = ["run_scenarios"]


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
    outcomes = run_many([setup.simulation for setup in setups])
    finished = []
    for setup, outcome in zip(setups, outcomes, strict=True):
        if isinstance(outcome, SimulationDiverged):
            outcome.result = setup.finish(outcome.result)
            finished.append(outcome)
        else:
            finished.append(setup.finish(outcome))
    return finished
