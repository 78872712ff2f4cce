"""Running a scenario: simulate its set-up, then finish the run the one way there is.

:func:`run_scenario` builds (:func:`~uwsnake.experiments.assembly.setup_run`) and simulates;
:func:`simulate_setup` simulates a built set-up. Both end with
:meth:`RunSetup.finish <uwsnake.experiments.parts.RunSetup.finish>`, which the batched runs of
:mod:`uwsnake.experiments.batch` call too.
"""

from __future__ import annotations

from uwsnake.blas import one_blas_thread
from uwsnake.experiments.assembly import setup_run
from uwsnake.experiments.parts import RunSetup
from uwsnake.experiments.scenario import Scenario
from uwsnake.experiments.schema import ScenarioError
from uwsnake.sim import SimulationDiverged, run_simulation
from uwsnake.sim.result import Result

__all__ = ["run_scenario", "simulate_setup"]


def run_scenario(
    scenario: Scenario, *, progress: bool | None = None, compiled: bool | None = None
) -> Result:
    """Build and simulate ``scenario`` (``compiled`` as in :func:`uwsnake.sim.simulate`).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    progress : bool, optional
        Show a progress bar (default: on a terminal, for long runs).
    compiled : bool, optional
        Demand (``True``) or refuse (``False``) the compiled executor.

    Returns
    -------
    Result
        The post-processed run.

    Raises
    ------
    uwsnake.sim.SimulationDiverged
        With the time, the state and the partial result.
    """
    with one_blas_thread():  # small matrices: threads only spin
        return simulate_setup(setup_run(scenario), progress=progress, compiled=compiled)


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

    Parameters
    ----------
    setup : RunSetup
        The built scenario (:func:`~uwsnake.experiments.assembly.setup_run`).
    progress, compiled : bool, optional
        As in :func:`run_scenario`.
    store : optional
        The store of the rows (default in memory).

    Returns
    -------
    Result
        The post-processed run.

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
        error.result = setup.finish(error.result, store)
        raise
    except ValueError as error:  # e.g. a non-finite torque: name what the scenario set
        raise ScenarioError(
            f"scenario {setup.scenario.name!r}: {error}; {setup.scenario.settings_text()}"
        ) from None
    return setup.finish(result, store)
