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
from typing import Any, cast

import numpy as np

from uwsnake.blas import one_blas_thread
from uwsnake.control.base import Controller, LinearForm
from uwsnake.models.full import FullModel
from uwsnake.params import SnakeParams
from uwsnake.progress import wants_progress
from uwsnake.references.gaits import Reference
from uwsnake.sim.actuators import Actuators
from uwsnake.sim.compiled_loop import run_chunks
from uwsnake.sim.disturbance import Disturbance
from uwsnake.sim.integration import Integration
from uwsnake.sim.python_loop import PROGRESS_SAMPLES, run_python, with_disturbance_post
from uwsnake.sim.recorder import MemoryStore, RowStore, read_rows
from uwsnake.sim.result import Result
from uwsnake.sim.simulation import Simulation, SimulationDiverged, integration_from_keywords
from uwsnake.sim.streaming import store_result, write_reference_rows
from uwsnake.validation import check_memory

__all__ = ["compiled_obstacles", "run_many", "run_simulation", "simulate"]


def compiled_obstacles(simulation: Simulation) -> list[str]:
    """What keeps ``simulation`` out of the compiled executor (empty: it can run there).

    Parameters
    ----------
    simulation : Simulation
        The run.

    Returns
    -------
    list of str
        One reason a line, e.g. ``"controller MRAC is not linear"``.
    """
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
    store: RowStore | None = None,
) -> Result:
    """Run one simulation in the executor the planner picks (``compiled`` forces a choice).

    Parameters
    ----------
    simulation : Simulation
        The validated run.
    compiled : bool, optional
        ``True`` demands the compiled executor (ValueError naming what prevents it,
        :func:`compiled_obstacles`), ``False`` the Python one; default: compiled when possible.
    progress : bool, optional
        Show a progress bar; default: on a terminal for runs of 5000 samples or more.
    store : MemoryStore or DiskStore, optional
        Receives the rows (:mod:`uwsnake.sim.recorder`; default in memory): a
        :class:`~uwsnake.sim.recorder.DiskStore` records a long run on disk chunk by chunk.

    Returns
    -------
    Result
        The recorded run.

    Raises
    ------
    ValueError
        ``compiled=True`` for a simulation the compiled executor cannot run (naming why).
    SimulationDiverged
        With the time, the last state and the partial result.

    Examples
    --------
    >>> from uwsnake import FullModel, LateralUndulation, SnakeParams
    >>> from uwsnake.control import JointPD
    >>> from uwsnake.sim import Simulation, compiled_obstacles, run_simulation
    >>> run = Simulation(model=FullModel(SnakeParams.paper()), controller=JointPD(9, 0.01),
    ...                  reference=LateralUndulation(8), duration=0.5)
    >>> compiled_obstacles(run)  # nothing keeps this run out of the compiled executor
    []
    >>> result = run_simulation(run)
    >>> result.states.shape
    (51, 22)
    """
    obstacles = compiled_obstacles(simulation) if compiled is not False else ["compiled=False"]
    if compiled and obstacles:
        raise ValueError(f"compiled=True cannot run this simulation: {'; '.join(obstacles)}")
    # the loop's matrices are small: BLAS threads only spin (measured 1.33x the CPU time)
    with one_blas_thread():
        if obstacles:
            return run_python(simulation, progress=progress, store=store)
        show = wants_progress(progress, simulation.n_samples, threshold=PROGRESS_SAMPLES)
        outcome = _run_compiled(
            [simulation], progress=show, stores=None if store is None else [store]
        )[0]
    if isinstance(outcome, SimulationDiverged):
        raise outcome
    return outcome


def run_many(
    simulations: Sequence[Simulation], *, derived: bool = True, signals: bool = True
) -> list[Result | SimulationDiverged]:
    """Run ``simulations``: compiled in batches where they allow it, the rest one by one.

    ``derived=False`` leaves out the signals a disturbance derives from the whole run (the
    paper cases' true uncertainty ``sigma_true``), ``signals=False`` every logged signal of a
    compiled batch (the controller's and the disturbance's), for a caller that does not read
    them: a compiled batch then computes and records only the states, torques and
    references (the same bits).

    Parameters
    ----------
    simulations : sequence of Simulation
        The runs.
    derived : bool
        Keyword-only. Add the disturbance's whole-run signals.
    signals : bool
        Keyword-only. Record the logged signals of the compiled batches (the Python loop
        always records them); False needs ``derived=False``.

    Returns
    -------
    list
        Per simulation, in order, its :class:`Result` or the :class:`SimulationDiverged`
        carrying the partial result.
    """
    if derived and not signals:
        raise ValueError("derived=True needs signals=True (derived from the logged signals)")
    outcomes: list[Result | SimulationDiverged | None] = [None] * len(simulations)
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
            batch = _run_compiled(
                [simulations[i] for i in members], derived=derived, signals=signals
            )
            for i, outcome in zip(members, batch, strict=True):
                outcomes[i] = outcome
    return cast(list[Result | SimulationDiverged], outcomes)  # every index filled


def _same_batch(a: Simulation, b: Simulation) -> bool:
    """Whether ``b`` can run in one compiled batch with ``a`` (cheapest checks first)."""
    if (
        a.sample_time,
        a.n_samples,
        a.t0,
        a.integration,
        a.model.n_links,
        a.model.params.link_length,
        a.disturbance is None,
    ) != (
        b.sample_time,
        b.n_samples,
        b.t0,
        b.integration,
        b.model.n_links,
        b.model.params.link_length,
        b.disturbance is None,
    ):
        return False
    if not all(_equal(getattr(a.actuators, f), getattr(b.actuators, f)) for f in _ACTUATOR_FIELDS):
        return False
    form_a = cast(LinearForm, a.linear_form)  # both linear: no compiled obstacle
    form_b = cast(LinearForm, b.linear_form)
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


def _references_equal(a: object, b: object) -> bool:
    """Equal reference generators (frozen dataclasses such as gaits compare by value)."""
    try:
        return type(a) is type(b) and bool(a == b)
    except (TypeError, ValueError):
        return False


_ACTUATOR_FIELDS = [f.name for f in dataclasses.fields(Actuators)]


def _equal(a: Any, b: Any) -> bool:
    if a is None or b is None:
        return a is b
    return np.shape(a) == np.shape(b) and bool(np.array_equal(a, b))


def _run_compiled(
    simulations: list[Simulation],
    *,
    progress: bool = False,
    stores: list[RowStore] | None = None,
    derived: bool = True,
    signals: bool = True,
) -> list[Result | SimulationDiverged]:
    """One compiled batch of simulations that share a batch key, recorded into ``stores``.

    The reference and the disturbances are tabulated one chunk of rows at a time (their
    draws in the order of successive samples), so a run recorded on disk holds one chunk.
    Without ``signals`` the loop computes the torque rows of ``[u; s] = C z + D v`` only.
    """
    first = simulations[0]
    form = cast(LinearForm, first.linear_form)  # compiled_obstacles: a linear controller
    k, rows = first.model.n_links - 1, first.n_samples + 1
    if not signals:  # u = C[:k] z + D[:k] v: each row's sum is the same without the others
        form = form._replace(C=form.C[:k], D=form.D[:k], logged={})
    stores = stores or [MemoryStore(rows) for _ in simulations]
    # a batch shares "has a disturbance" (_same_batch); each one can tabulate
    disturbances: list[Any] = [s.disturbance for s in simulations if s.disturbance is not None]
    for simulation, disturbance in zip(simulations, disturbances, strict=False):
        disturbance.reset(simulation.model, np.random.default_rng(simulation.seed))
    headings: list[bool] = []
    drawn_signals: list[dict[str, np.ndarray]] = []

    def inputs(start: int, stop: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        time = first.t0 + first.sample_time * np.arange(start, stop)  # = Simulation.time rows
        table = first.tabulate_reference(time)  # the planner checked that it can
        headings.extend(write_reference_rows(s, start, time=time, table=table) for s in stores)
        torque = np.zeros((len(simulations), 0, k))
        rate = np.zeros((len(simulations), 0, first.model.state_size))
        if disturbances:
            drawn = [d.tabulate(time) for d in disturbances]
            torque = np.stack([torque for torque, _, _ in drawn])
            rate = np.stack([rate for _, rate, _ in drawn])
            if signals:  # after the controller's
                drawn_signals[:] = [logged for _, _, logged in drawn]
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
        stage=first.actuator_state(),
        x0=np.stack([cast(np.ndarray, simulation.x0) for simulation in simulations]),
        coefficients=np.stack([s.model.coefficient_vector for s in simulations]),
        t0=first.t0,
        rows=rows,
        sample_time=first.sample_time,
        inputs=inputs,
        sink=sink,
        integrator=first.integration.integrator,
        substeps=first.integration.substeps,
        rtol=first.rtol,
        atol=first.atol,
        max_rate=first.integration.max_rate,
        progress=progress,
    )
    has_heading = any(headings)
    outcomes: list[Result | SimulationDiverged] = []
    for j, simulation in enumerate(simulations):
        end = rows if diverged[j] < 0 else int(diverged[j]) + 1
        result = store_result(
            simulation, stores[j], rows=end, loop="compiled", has_heading=has_heading
        )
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
    reference: Callable[[float], Reference],
    *,
    duration: float,
    x0: np.ndarray | None = None,
    t0: float = 0.0,
    integration: Integration | None = None,
    torque_limit: float | np.ndarray | None = None,
    actuator_efficiency: np.ndarray | None = None,
    actuators: Actuators | None = None,
    disturbance: Disturbance | None = None,
    sensor: Callable[..., np.ndarray] | Sequence[Callable[..., np.ndarray]] | None = None,
    plant_schedule: Callable[[float], SnakeParams] | None = None,
    seed: int = 0,
    progress: bool | None = None,
    metadata: dict[str, Any] | None = None,
    compiled: bool | None = None,
    **deprecated: Any,
) -> Result:
    """Run the sampled-data closed loop of ``controller`` on the full model.

    The simple front door to :class:`~uwsnake.sim.Simulation` (whose docstring gives the
    order of one sample period) and the planner.

    Parameters
    ----------
    model : FullModel
        The plant (n links).
    controller : Controller
        The controller; its ``sample_time`` is the period T [s].
    reference : callable
        ``reference(t) -> Reference`` with ``n - 1`` joint angles [rad] (e.g. a
        :class:`~uwsnake.references.LateralUndulation`).
    duration : float
        Simulated time [s], a whole number of periods T.
    x0 : ndarray, shape (2n + 4,), optional
        Initial state ``[theta, p, dtheta, dp]``; default straight, at rest, at the origin.
    t0 : float, optional
        Initial time [s] (default 0).
    integration : Integration, optional
        How the plant is integrated between samples (:class:`~uwsnake.sim.Integration`:
        ``integrator`` "adaptive" (default, compiled Dormand-Prince 5(4) to ``rtol``/``atol``),
        "rk4" (``substeps`` fixed steps a period) or "solve_ivp" (scipy, for verification),
        and the divergence bound ``max_rate``). The 0.1.0 keywords ``integrator=``,
        ``substeps=``, ``rtol=``, ``atol=`` and ``max_rate=`` still work, with a
        DeprecationWarning.
    torque_limit : float or ndarray, shape (n - 1,), optional
        Symmetric actuator saturation [N m] (shorthand for ``actuators``).
    actuator_efficiency : ndarray, shape (n - 1,), optional
        Fraction (0, 1] of the torque each joint delivers (shorthand for ``actuators``).
    actuators : Actuators, optional
        The whole actuator stage (saturation, rate limit, delay, efficiency).
    disturbance : Disturbance, optional
        Additive plant disturbance (forces and torques [N, N m]).
    sensor : callable or sequence of callable, optional
        ``sensor(t, x, rng) -> measured x`` (e.g. :class:`~uwsnake.sim.JointSensorNoise`),
        applied in order; default exact measurement.
    plant_schedule : callable, optional
        ``plant_schedule(t) -> SnakeParams`` held over ``[t, t + T)`` (same n and link
        length): a time-varying plant.
    seed : int, optional
        Seed of the run's ``numpy.random.Generator`` (sensor and disturbance draws; default 0).
    progress : bool, optional
        Show a progress bar; default: on a terminal for runs of 5000 samples or more.
    metadata : dict, optional
        Copied into ``Result.metadata``.
    compiled : bool, optional
        ``True`` demands the compiled executor (ValueError naming what prevents it),
        ``False`` the Python one; default: the planner's choice.
    **deprecated
        ``integrator``, ``substeps``, ``rtol``, ``atol``, ``max_rate``: the fields of
        ``integration``, accepted for one release with a DeprecationWarning.

    Returns
    -------
    Result
        The recorded run: time, states, torques, references and the controller's signals.

    Raises
    ------
    SimulationDiverged
        With the time, the last state and the partial result.

    See Also
    --------
    uwsnake.sim.Simulation : The same run as a validated object (the order of a sample period).
    uwsnake.experiments.run_scenario : A run described by a scenario (TOML keys).

    Examples
    --------
    The paper's robot under joint PD, tracking lateral undulation for two seconds:

    >>> import numpy as np
    >>> from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
    >>> from uwsnake.control import JointPD
    >>> model = FullModel(SnakeParams.paper())
    >>> gait = LateralUndulation(8, amplitude=np.pi / 8, frequency=0.3 * np.pi)
    >>> result = simulate(model, JointPD(9, sample_time=0.01), gait, duration=2.0)
    >>> result.time.shape, result.joint_angles.shape
    ((201,), (201, 8))
    >>> late = result.after(1.0)  # the second second, after the start-up transient
    >>> error = result.joint_angles[late] - result.joint_references[late]
    >>> round(float(np.sqrt(np.mean(error**2))), 3)  # RMS joint tracking error [rad]
    0.049
    """
    integration = integration_from_keywords(integration, deprecated, caller="simulate")
    if deprecated:
        raise TypeError(
            f"simulate() got an unexpected keyword argument {next(iter(deprecated))!r}"
        )
    if actuators is not None and (torque_limit is not None or actuator_efficiency is not None):
        raise ValueError("give torque_limit and actuator_efficiency inside actuators, not beside")
    if actuators is None:
        actuators = Actuators(torque_limit=torque_limit, efficiency=actuator_efficiency)
    sensors: Any = () if sensor is None else sensor  # one or a sequence (Simulation checks)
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
        integration=Integration() if integration is None else integration,
        seed=seed,
        metadata=metadata or {},
    )
    # the rows it records in memory: time, state, torques, joint references (at least)
    floats = 1 + simulation.model.state_size + 2 * (simulation.model.n_links - 1)
    check_memory(duration, simulation.sample_time, row_bytes=8 * floats)
    return run_simulation(simulation, compiled=compiled, progress=progress)
