"""Run many scenarios in one compiled batch when they differ only in the plant and the seed.

A Monte Carlo sweep runs copies of one scenario with perturbed plant coefficients, currents,
seeds and initial states: the controller, the reference and the sampling are the same. When
the controller is linear (:meth:`uwsnake.control.Controller.linear_form`) and the rest is
tabulable (a paper-case disturbance or none, no sensor noise, a constant plant), the copies
run through :func:`uwsnake.sim.batch.simulate_batch`; otherwise one by one.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from uwsnake.experiments.scenario import Scenario, setup_run, simulate_setup
from uwsnake.sim.batch import batch_result, simulate_batch
from uwsnake.sim.result import Result
from uwsnake.sim.simulator import SimulationDiverged

__all__ = ["VARYING_KEYS", "run_scenarios"]

#: Keys (or key prefixes ending in ".") that may differ within one batch.
VARYING_KEYS = ("seed", "robot.current", "plant.drag_scale", "plant.added_mass_scale", "initial.")


def _varies(path: str) -> bool:
    return any(path == key or (key.endswith(".") and path.startswith(key)) for key in VARYING_KEYS)


def _batchable(setups) -> bool:
    first = setups[0].scenario.values
    same = all(
        value == setup.scenario.values[path]
        for setup in setups[1:]
        for path, value in first.items()
        if not _varies(path)
    )
    return same and all(
        setup.controller.linear_form() is not None
        and setup.sensor is None
        and setup.plant_schedule is None
        and setup.actuator_efficiency is None
        and setup.scenario["simulation.integrator"] == "rk4"
        and hasattr(setup.reference, "tabulate")
        and (setup.disturbance is None or hasattr(setup.disturbance, "tabulate"))
        for setup in setups
    )


def run_scenarios(scenarios: list[Scenario]) -> list[Result | SimulationDiverged]:
    """Run ``scenarios``; in one compiled batch when they allow it (module docstring).

    Returns
    -------
    list
        Per scenario, its post-processed :class:`~uwsnake.sim.Result`, or the
        :class:`~uwsnake.sim.SimulationDiverged` with the partial result. A batched run logs
        the disturbance's signals and the controller's :attr:`LinearForm.logged` signals,
        not the controller's internal ones.
    """
    setups = [setup_run(scenario) for scenario in scenarios]
    if not setups:
        return []
    if not _batchable(setups):
        return [_single(setup) for setup in setups]
    first = setups[0]
    scenario = first.scenario
    period = scenario["sample_time"]
    time = period * np.arange(round(scenario["duration"] / period) + 1)
    torque_d = rate_d = None
    tabulated = []
    if first.disturbance is not None:
        for setup in setups:
            setup.disturbance.reset(setup.model, np.random.default_rng(setup.scenario["seed"]))
            tabulated.append(setup.disturbance.tabulate(time))
        torque_d = np.stack([torque for torque, _, _ in tabulated])
        rate_d = np.stack([rate for _, rate, _ in tabulated])
    batch = simulate_batch(
        first.model,
        first.controller,
        first.reference,
        duration=scenario["duration"],
        x0=np.stack([setup.x0 for setup in setups]),
        coefficients=np.stack([setup.model._coef for setup in setups]),
        torque_disturbance=torque_d,
        rate_disturbance=rate_d,
        substeps=scenario["simulation.substeps"],
        torque_limit=scenario["simulation.torque_limit"],
    )
    logged = first.controller.linear_form().logged
    outcomes = []
    for j, setup in enumerate(setups):
        meta = {
            "seed": setup.scenario["seed"],
            "integrator": "rk4",
            "substeps": scenario["simulation.substeps"],
            "loop": "compiled",
            "scenario": scenario["name"],
            "transient": setup.transient,
        }
        result = batch_result(batch, j, setup.model.params, setup.reference, logged, meta)
        if setup.disturbance is not None:
            rows = len(result.time)
            result = _with_signals(result, {k: v[:rows] for k, v in tabulated[j][2].items()})
            result = _with_signals(result, setup.disturbance.post(result, result.torques))
        result = setup.finish(result)
        if np.isfinite(batch.diverged_at[j]):
            error = SimulationDiverged(
                float(batch.diverged_at[j]), result.states[-1], result, "batched run diverged"
            )
            outcomes.append(error)
        else:
            outcomes.append(result)
    return outcomes


def _with_signals(result: Result, signals: dict) -> Result:
    return dataclasses.replace(result, signals={**result.signals, **signals})


def _single(setup) -> Result | SimulationDiverged:
    try:
        return simulate_setup(setup, progress=False)
    except SimulationDiverged as error:
        return error
