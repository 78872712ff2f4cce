"""The planner: which executor runs a simulation; the front doors ``simulate``, ``run_many``.

A simulation runs compiled (:mod:`uwsnake.sim.compiled_loop`) when its components declare
that they can: the controller has a :meth:`~uwsnake.control.Controller.linear_form`, the
reference and the disturbance (if any) can ``tabulate``, the integrator is RK4, there are no
sensors and the plant does not vary in time. Otherwise the Python executor
(:mod:`uwsnake.sim.python_loop`) runs it. Runs that share the controller's linear form, the
reference, the timing and the actuators run as one compiled batch.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from uwsnake.blas import one_blas_thread
from uwsnake.control.base import Controller
from uwsnake.models.full import FullModel
from uwsnake.params import SnakeParams
from uwsnake.progress import wants_progress
from uwsnake.sim.actuators import Actuators
from uwsnake.sim.compiled_loop import run_chunks
from uwsnake.sim.disturbance import Disturbance
from uwsnake.sim.python_loop import PROGRESS_SAMPLES, run_python, with_disturbance_post
from uwsnake.sim.recorder import MemoryStore, read_rows
from uwsnake.sim.result import Result
from uwsnake.sim.simulation import Simulation, SimulationDiverged
from uwsnake.sim.streaming import store_result, write_reference_rows
from uwsnake.validation import check_finite_reference, check_memory

__all__ = ["compiled_obstacles", "run_many", "run_simulation", "simulate"]


def compiled_obstacles(simulation: Simulation) -> list[str]:
    """What keeps ``simulation`` out of the compiled executor (empty: it can run there)."""
    reasons = []
    if simulation.linear_form is None:
        reasons.append(f"controller {type(simulation.controller).__name__} is not linear")
    if simulation.integrator == "solve_ivp":
        reasons.append("integrator='solve_ivp' (needs 'adaptive' or 'rk4')")
    if not hasattr(simulation.reference, "tabulate"):
        reasons.append("the reference cannot tabulate")
    if simulation.disturbance is not None and not hasattr(simulation.disturbance, "tabulate"):
        reasons.append("the disturbance cannot tabulate")
    if simulation.sensors:
        reasons.append("sensors are set")
    if simulation.plant_schedule is not None:
        reasons.append("the plant varies in time (plant_schedule)")
    return reasons


def run_simulation(
    simulation: Simulation,
    *,
    compiled: bool | None = None,
    progress: bool | None = None,
    store=None,
) -> Result:
    """Run one simulation in the executor the planner picks (``compiled`` forces a choice).

    ``store`` receives the rows (:mod:`uwsnake.sim.recorder`; default in memory): a
    :class:`~uwsnake.sim.recorder.DiskStore` records a long run on disk chunk by chunk.

    Raises
    ------
    ValueError
        ``compiled=True`` for a simulation the compiled executor cannot run (naming why).
    SimulationDiverged
        With the time, the last state and the partial result.
    """
    obstacles = compiled_obstacles(simulation) if compiled is not False else ["compiled=False"]
    if compiled and obstacles:
        raise ValueError(f"compiled=True cannot run this simulation: {'; '.join(obstacles)}")
    # the loop's matrices are small: BLAS threads only spin (measured 1.33x the CPU time)
    with one_blas_thread():
        if obstacles:
            return run_python(simulation, progress=progress, store=store)
        show = wants_progress(progress, simulation.n_samples, threshold=PROGRESS_SAMPLES)
        outcome = _run_compiled([simulation], progress=show, stores=store and [store])[0]
    if isinstance(outcome, SimulationDiverged):
        raise outcome
    return outcome


def run_many(
    simulations: Sequence[Simulation], *, derived: bool = True
) -> list[Result | SimulationDiverged]:
    """Run ``simulations``: compiled in batches where they allow it, the rest one by one.

    ``derived=False`` leaves out the signals a disturbance derives from the whole run (the
    paper cases' true uncertainty ``sigma_true``), for a caller that does not read them.

    Returns
    -------
    list
        Per simulation, in order, its :class:`Result` or the :class:`SimulationDiverged`
        carrying the partial result.
    """
    outcomes: list = [None] * len(simulations)
    batches: list[list[int]] = []
    with one_blas_thread():
        for i, simulation in enumerate(simulations):
            if compiled_obstacles(simulation):
                try:
                    outcomes[i] = run_python(simulation, progress=False, derived=derived)
                except SimulationDiverged as error:
                    outcomes[i] = error
                continue
            for members in batches:
                if _same_batch(simulations[members[0]], simulation):
                    members.append(i)
                    break
            else:
                batches.append([i])
        for members in batches:
            batch = _run_compiled([simulations[i] for i in members], derived=derived)
            for i, outcome in zip(members, batch, strict=True):
                outcomes[i] = outcome
    return outcomes


def _same_batch(a: Simulation, b: Simulation) -> bool:
    """Whether ``b`` can run in one compiled batch with ``a`` (cheapest checks first)."""
    if (
        a.sample_time,
        a.n_samples,
        a.t0,
        a.integrator,
        a.substeps,
        a.rtol,
        a.atol,
        a.max_rate,
        a.model.n_links,
        a.model.params.link_length,
        a.disturbance is None,
    ) != (
        b.sample_time,
        b.n_samples,
        b.t0,
        b.integrator,
        b.substeps,
        b.rtol,
        b.atol,
        b.max_rate,
        b.model.n_links,
        b.model.params.link_length,
        b.disturbance is None,
    ):
        return False
    if not all(_equal(getattr(a.actuators, f), getattr(b.actuators, f)) for f in _ACTUATOR_FIELDS):
        return False
    form_a, form_b = a.linear_form, b.linear_form
    if form_a.logged != form_b.logged or not all(
        _equal(p, q) for p, q in zip(form_a[:4], form_b[:4], strict=True)
    ):
        return False
    if a.reference is b.reference or _references_equal(a.reference, b.reference):
        return True
    table_a, table_b = a.reference_table, b.reference_table
    return _equal(table_a.joint_angles, table_b.joint_angles) and _equal(
        np.broadcast_to(table_a.heading, a.time.shape),
        np.broadcast_to(table_b.heading, b.time.shape),
    )


def _references_equal(a, b) -> bool:
    """Equal reference generators (frozen dataclasses such as gaits compare by value)."""
    try:
        return type(a) is type(b) and bool(a == b)
    except (TypeError, ValueError):
        return False


_ACTUATOR_FIELDS = [f.name for f in dataclasses.fields(Actuators)]


def _equal(a, b) -> bool:
    if a is None or b is None:
        return a is b
    return np.shape(a) == np.shape(b) and bool(np.array_equal(a, b))


def _run_compiled(
    simulations: list[Simulation],
    *,
    progress: bool = False,
    stores: list | None = None,
    derived: bool = True,
) -> list[Result | SimulationDiverged]:
    """One compiled batch of simulations that share a batch key, recorded into ``stores``.

    The reference and the disturbances are tabulated one chunk of rows at a time (their
    draws in the order of successive samples), so a run recorded on disk holds one chunk.
    """
    first = simulations[0]
    form, k, rows = first.linear_form, first.model.n_links - 1, first.n_samples + 1
    stores = stores or [MemoryStore(rows) for _ in simulations]
    disturbances = [s.disturbance for s in simulations if s.disturbance is not None]
    for simulation in simulations if disturbances else ():
        simulation.disturbance.reset(simulation.model, np.random.default_rng(simulation.seed))
    headings, drawn_signals = [], []

    def inputs(start: int, stop: int):
        time = first.t0 + first.sample_time * np.arange(start, stop)  # = Simulation.time rows
        table = first.reference.tabulate(time)
        check_finite_reference(first.reference, table, time)
        headings.extend(write_reference_rows(s, start, time, table) for s in stores)
        torque = np.zeros((len(simulations), 0, k))
        rate = np.zeros((len(simulations), 0, first.model.state_size))
        if disturbances:
            drawn = [d.tabulate(time) for d in disturbances]
            torque = np.stack([torque for torque, _, _ in drawn])
            rate = np.stack([rate for _, rate, _ in drawn])
            drawn_signals[:] = [signals for _, _, signals in drawn]  # after the controller's
        return form.reference_vector(table), torque, rate

    def sink(start: int, states: np.ndarray, outputs: np.ndarray) -> None:
        for j, store in enumerate(stores):
            store.write("states", start, states[j])
            store.write("torques", start, outputs[j, :, :k])
            for name, part in form.logged.items():
                store.write(f"signal.{name}", start, outputs[j, :, k:][:, part])
            for name, values in (drawn_signals[j] if drawn_signals else {}).items():
                store.write(f"signal.{name}", start, values)

    diverged, stiff = run_chunks(
        first.model,
        form,
        first.actuator_state(),
        x0=np.stack([simulation.x0 for simulation in simulations]),
        coefficients=np.stack([s.model.coefficient_vector for s in simulations]),
        t0=first.t0,
        rows=rows,
        sample_time=first.sample_time,
        inputs=inputs,
        sink=sink,
        integrator=first.integrator,
        substeps=first.substeps,
        rtol=first.rtol,
        atol=first.atol,
        max_rate=first.max_rate,
        progress=progress,
    )
    has_heading = any(headings)
    outcomes = []
    for j, simulation in enumerate(simulations):
        end = rows if diverged[j] < 0 else int(diverged[j]) + 1
        result = store_result(simulation, stores[j], end, "compiled", has_heading=has_heading)
        if derived:
            result = with_disturbance_post(result, simulation, stores[j])
        if diverged[j] >= 0:
            outcomes.append(
                SimulationDiverged(
                    first.t0 + first.sample_time * float(diverged[j]),
                    np.array(read_rows(result.states, end - 1, end)[0]),
                    result,
                    simulation.stiff_reason()
                    if stiff[j]
                    else f"a rate exceeded max_rate={simulation.max_rate:g} or the state became "
                    "non-finite",
                )
            )
        else:
            outcomes.append(result)
    return outcomes


def simulate(
    model: FullModel,
    controller: Controller,
    reference: Callable,
    *,
    duration: float,
    x0: np.ndarray | None = None,
    t0: float = 0.0,
    integrator: str = "adaptive",
    substeps: int = 1,
    rtol: float | None = None,
    atol: float | None = None,
    torque_limit: float | np.ndarray | None = None,
    actuator_efficiency: np.ndarray | None = None,
    actuators: Actuators | None = None,
    disturbance: Disturbance | None = None,
    sensor: Callable | Sequence[Callable] | None = None,
    plant_schedule: Callable[[float], SnakeParams] | None = None,
    seed: int = 0,
    max_rate: float = 1e3,
    progress: bool | None = None,
    metadata: dict | None = None,
    compiled: bool | None = None,
) -> Result:
    """Run the sampled-data closed loop of ``controller`` on the full model.

    The simple front door to :class:`~uwsnake.sim.Simulation` (whose docstring gives the
    order of one sample period) and the planner.

    Parameters
    ----------
    model, controller, reference, duration, x0, t0, integrator, substeps, rtol, atol
        As in :class:`~uwsnake.sim.Simulation`.
    torque_limit : float or ndarray, shape (n - 1,), optional
        Symmetric actuator saturation [N m] (shorthand for ``actuators``).
    actuator_efficiency : ndarray, shape (n - 1,), optional
        Fraction (0, 1] of the torque each joint delivers (shorthand for ``actuators``).
    actuators : Actuators, optional
        The whole actuator stage (saturation, rate limit, delay, efficiency).
    sensor : callable or sequence of callable, optional
        ``sensor(t, x, rng) -> measured x`` (e.g. :class:`~uwsnake.sim.JointSensorNoise`).
    disturbance, plant_schedule, seed, max_rate, metadata
        As in :class:`~uwsnake.sim.Simulation`.
    progress : bool, optional
        Show a progress bar; default: on a terminal for runs of 5000 samples or more.
    compiled : bool, optional
        ``True`` demands the compiled executor (ValueError naming what prevents it),
        ``False`` the Python one; default: the planner's choice.

    Returns
    -------
    Result

    Raises
    ------
    SimulationDiverged
        With the time, the last state and the partial result.
    """
    if actuators is not None and (torque_limit is not None or actuator_efficiency is not None):
        raise ValueError("give torque_limit and actuator_efficiency inside actuators, not beside")
    if actuators is None:
        actuators = Actuators(torque_limit=torque_limit, efficiency=actuator_efficiency)
    if sensor is None:
        sensors = ()
    else:
        sensors = sensor  # one callable or a sequence of them (Simulation checks each)
    simulation = Simulation(
        model=model,
        controller=controller,
        reference=reference,
        duration=duration,
        x0=x0,
        t0=t0,
        actuators=actuators,
        sensors=sensors,
        disturbance=disturbance,
        plant_schedule=plant_schedule,
        integrator=integrator,
        substeps=substeps,
        rtol=rtol,
        atol=atol,
        seed=seed,
        max_rate=max_rate,
        metadata=metadata or {},
    )
    # the rows it records in memory: time, state, torques, joint references (at least)
    floats = 1 + simulation.model.state_size + 2 * (simulation.model.n_links - 1)
    check_memory(duration, simulation.sample_time, 8 * floats)
    return run_simulation(simulation, compiled=compiled, progress=progress)
