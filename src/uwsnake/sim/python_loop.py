"""The Python executor: the sampled-data loop of :class:`~uwsnake.sim.Simulation`, step by step.

:class:`PlantSide` is the part of a sample period after the controller (actuators,
disturbance, plant integration, divergence check); the Python executor and the Gymnasium
environment both step it, so the loop's logic exists once.
"""

from __future__ import annotations

import math
from typing import cast

import numpy as np

from uwsnake.models.compiled import MAX_ADAPTIVE_STEPS, state_derivative
from uwsnake.progress import progress_bar, wants_progress
from uwsnake.references.gaits import Reference
from uwsnake.sim.recorder import MemoryStore, RowStore
from uwsnake.sim.result import Result
from uwsnake.sim.simulation import Simulation, SimulationDiverged
from uwsnake.sim.streaming import post_signals, store_result
from uwsnake.validation import check_finite_reference

__all__ = ["PlantSide", "SampledLoop", "run_python"]

#: Runs at least this long show a progress bar by default when stderr is a terminal.
PROGRESS_SAMPLES = 5000
#: Model evaluations ``integrator="solve_ivp"`` may spend on one sample interval: as many
#: steps as the compiled adaptive integrator (``MAX_ADAPTIVE_STEPS``), 12 stages each (DOP853).
SOLVE_IVP_WORK = 12 * MAX_ADAPTIVE_STEPS


class _TooMuchWork(Exception):
    """``solve_ivp`` passed :data:`SOLVE_IVP_WORK` in one interval."""


class PlantSide:
    """Steps 4-7 of a sample period (:class:`~uwsnake.sim.Simulation`) for one run.

    Parameters
    ----------
    simulation : Simulation
        The run.
    rng : numpy.random.Generator
        The run's generator (the disturbance draws from it).

    Attributes
    ----------
    failure : str or None
        Why the last integration failed (the adaptive integrator's work cap), None if it did not.
    """

    def __init__(self, simulation: Simulation, rng: np.random.Generator) -> None:
        self.simulation = simulation
        self.model = simulation.model
        self.actuators = simulation.actuator_state()
        self.ideal_actuators = simulation.actuators.ideal
        self.disturbance = simulation.disturbance
        if self.disturbance is not None:
            self.disturbance.reset(self.model, rng)
        self._no_rate = np.zeros(self.model.state_size)
        self._params = self.model.params
        # the model's own unless the schedule changes them
        self._coefficients: np.ndarray | None = None
        self.step_size = simulation.sample_time / simulation.substeps
        self.failure: str | None = None  # why the last integration failed, if it did

    def apply(
        self, k: int, t: float, x: np.ndarray, command: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Steps 4-5: return ``(recorded torque, applied torque, state rate, signals)``.

        Parameters
        ----------
        k : int
            The sample index.
        t : float
            The sample instant [s].
        x : ndarray, shape (2n + 4,)
            The true state.
        command : ndarray, shape (n - 1,)
            The controller's torque [N m].

        Returns
        -------
        tuple
            The torque recorded (after the actuators) and the one applied (delivered plus
            the disturbance's) [N m], shape (n - 1,) each; the disturbance's state-rate term
            (2n + 4,); and its signals (dict of str to ndarray).
        """
        if self.ideal_actuators:
            limited = delivered = command
        else:
            limited, delivered = self.actuators.step(k, command)
            limited = limited.copy()
        if self.disturbance is None:
            return limited, delivered, self._no_rate, {}
        torque, rate = self.disturbance.sample(t, x, delivered)
        return limited, delivered + torque, rate, self.disturbance.signals()

    def integrate(
        self, t: float, x: np.ndarray, applied: np.ndarray, rate: np.ndarray
    ) -> np.ndarray:
        """Step 7: the state at ``t + T`` (non-finite if the integration failed).

        A failure of the adaptive integrator (too many steps) is kept in :attr:`failure`.

        Parameters
        ----------
        t : float
            The sample instant [s].
        x : ndarray, shape (2n + 4,)
            The state at ``t``.
        applied : ndarray, shape (n - 1,)
            The torque the plant receives [N m].
        rate : ndarray, shape (2n + 4,)
            The disturbance's state-derivative term.

        Returns
        -------
        ndarray, shape (2n + 4,)
            The state at ``t + T``.
        """
        simulation = self.simulation
        schedule = simulation.plant_schedule
        if schedule is not None:
            params = schedule(t)
            if params is not self._params:
                self._params, self._coefficients = params, self.model.coefficients(params)
        if simulation.integrator == "adaptive":
            x_next, self.step_size, steps = self.model.advance_adaptive(
                x,
                applied,
                duration=simulation.sample_time,
                step=self.step_size,
                rtol=simulation.rtol,
                atol=simulation.atol,
                state_rate=rate,
                coefficients=self._coefficients,
            )
            if steps < 0:
                self.failure = simulation.stiff_reason()
        elif simulation.integrator == "rk4":
            x_next = self.model.advance(
                x,
                applied,
                step=self.step_size,
                n_steps=simulation.substeps,
                state_rate=rate,
                coefficients=self._coefficients,
            )
        else:
            x_next = self._solve_interval(t, x, applied, rate)
        return x_next

    def _solve_interval(
        self, t: float, x: np.ndarray, applied: np.ndarray, rate: np.ndarray
    ) -> np.ndarray:
        """DOP853 over one period; NaN (and :attr:`failure` set) past :data:`SOLVE_IVP_WORK`."""
        model, simulation = self.model, self.simulation
        coef = model.coefficient_vector if self._coefficients is None else self._coefficients
        geometry, out, calls = model.geometry, np.empty_like(x), [0]

        def rhs(_t: float, y: np.ndarray) -> np.ndarray:
            calls[0] += 1
            if calls[0] > SOLVE_IVP_WORK:
                raise _TooMuchWork
            state_derivative(y, applied, rate, coef, geometry, out)
            return out.copy()

        from scipy.integrate import solve_ivp  # here: scipy.integrate adds ~0.2 s to a start

        span = (t, t + simulation.sample_time)
        try:
            sol = solve_ivp(
                rhs, span, x, method="DOP853", rtol=simulation.rtol, atol=simulation.atol
            )
        except _TooMuchWork:
            self.failure = (
                f"integrator='solve_ivp' needed more than {SOLVE_IVP_WORK} evaluations of the "
                f"model in one sample interval at rtol={simulation.rtol:g}, "
                f"atol={simulation.atol:g}: the plant is stiff (large drag or fluid-torque "
                "coefficients); loosen rtol/atol or shorten sample_time"
            )
            return np.full_like(x, np.nan)
        return sol.y[:, -1] if sol.success else np.full_like(x, np.nan)


#: Rows the Python executor buffers before it writes them to the run's store.
RECORD_CHUNK = 4096


class _Recorder:
    """The sampled signals of a run, buffered and written to its store chunk by chunk."""

    def __init__(self, simulation: Simulation, store: RowStore) -> None:
        n = simulation.model.n_links
        self.simulation, self.store = simulation, store
        self.chunk = min(RECORD_CHUNK, simulation.n_samples + 1)
        self.buffers = {
            "states": np.empty((self.chunk, 2 * n + 4)),
            "torques": np.empty((self.chunk, n - 1)),
            "joint_references": np.empty((self.chunk, n - 1)),
            "heading_references": np.empty(self.chunk),
        }
        self.count = self.written = 0
        self.has_heading = False

    def record(
        self, x: np.ndarray, u: np.ndarray, reference: Reference, signals: dict[str, np.ndarray]
    ) -> None:
        k, i, buffers = self.count, self.count - self.written, self.buffers
        buffers["states"][i] = x
        buffers["torques"][i] = u
        buffers["joint_references"][i] = reference.joint_angles
        buffers["heading_references"][i] = reference.heading
        for name, value in signals.items():
            key = f"signal.{name}"
            if key not in buffers:
                if k != 0:
                    raise ValueError(
                        f"signal {name!r} appeared at sample {k}; rule 4 of Controller"
                    )
                buffers[key] = np.full((self.chunk, np.size(value)), np.nan)
            buffers[key][i] = value
        self.count = k + 1
        if self.count - self.written == self.chunk:
            self.flush()

    def flush(self) -> None:
        """Write the buffered rows to the store."""
        start, stop, simulation = self.written, self.count, self.simulation
        heading = self.buffers["heading_references"][: stop - start]
        self.has_heading = self.has_heading or not bool(np.all(np.isnan(heading)))
        time = simulation.t0 + simulation.sample_time * np.arange(start, stop)
        self.store.write("time", start, time)
        for name, values in self.buffers.items():
            self.store.write(name, start, values[: stop - start])
        self.written = stop

    def result(self, derived: bool = True) -> Result:
        self.flush()
        simulation = self.simulation
        result = store_result(
            simulation, self.store, rows=self.count, loop="python", has_heading=self.has_heading
        )
        return with_disturbance_post(result, simulation, self.store) if derived else result


def with_disturbance_post(
    result: Result, simulation: Simulation, store: RowStore | None = None
) -> Result:
    """``result`` with the signals its disturbance computes from the whole run (rule 3).

    A run recorded on disk is post-processed window by window
    (:func:`uwsnake.sim.streaming.post_signals`) into ``store``.
    """
    disturbance = simulation.disturbance
    if disturbance is None:
        return result
    stage = simulation.actuator_state()
    ideal = simulation.actuators.ideal

    def post(part: Result) -> dict[str, np.ndarray]:
        delivered = part.torques if ideal else stage.delivered_along(part.torques)
        return disturbance.post(part, delivered)

    return post_signals(result, post, store=store)


class _References:
    """The reference at each sample: tabulated a chunk at a time when the generator can."""

    def __init__(self, simulation: Simulation) -> None:
        self.simulation = simulation
        self.tabulates = hasattr(simulation.reference, "tabulate")
        self.start = self.stop = 0
        self.table: tuple[Reference, np.ndarray] | None = None

    def __call__(self, k: int) -> Reference:
        simulation = self.simulation
        if not self.tabulates:
            t = simulation.t0 + k * simulation.sample_time
            reference = simulation.reference(t)
            check_finite_reference(simulation.reference, reference, times=t)
            return reference
        if not self.start <= k < self.stop:
            self.start, self.stop = k, min(k + RECORD_CHUNK, simulation.n_samples + 1)
            time = simulation.t0 + simulation.sample_time * np.arange(self.start, self.stop)
            table = simulation.tabulate_reference(time)
            self.table = (table, np.broadcast_to(table.heading, time.shape))
        assert self.table is not None  # filled above
        (table, heading), i = self.table, k - self.start
        return Reference(
            table.joint_angles[i], table.joint_rates[i], table.joint_accelerations[i], heading[i]
        )


class SampledLoop:
    """The sampled-data loop of one simulation, one sample period per :meth:`SampledLoop.step`.

    The Python executor steps it ``n_samples`` times; the Gymnasium environment steps it as
    long as an episode lasts (``record=False``).

    Parameters
    ----------
    simulation : Simulation
        The run.
    record : bool
        Keep every sample for :meth:`result` (at most ``n_samples + 1`` of them).
    store : MemoryStore or DiskStore, optional
        Where the samples go (:mod:`uwsnake.sim.recorder`; default in memory).

    Attributes
    ----------
    state : ndarray, shape (2n + 4,)
        The plant state at the current instant.
    torque : ndarray, shape (n - 1,)
        The torque recorded at the last sample [N m] (before the disturbance).
    count : int
        The number of sample periods stepped so far.
    """

    def __init__(
        self, simulation: Simulation, *, record: bool = True, store: RowStore | None = None
    ) -> None:
        self.simulation = simulation
        self.rng = np.random.default_rng(simulation.seed)
        self.plant = PlantSide(simulation, self.rng)
        self.reference_at = _References(simulation) if record else None
        store = MemoryStore(simulation.n_samples + 1) if store is None else store
        self.recorder = _Recorder(simulation, store) if record else None
        self.n_joints = simulation.model.n_links - 1
        self.state = cast(np.ndarray, simulation.x0)  # resolved by Simulation
        self.count = 0
        self.torque = np.zeros(self.n_joints)

    @property
    def time(self) -> float:
        """The current sample instant ``t0 + k T`` [s]."""
        return self.simulation.t0 + self.count * self.simulation.sample_time

    def sample(self) -> tuple[np.ndarray, np.ndarray]:
        """Steps 1-6 at the current instant: return ``(applied torque, state rate)``.

        The recorded torque is kept in :attr:`torque`.

        Returns
        -------
        applied : ndarray, shape (n - 1,)
            The torque the plant receives over the period [N m].
        rate : ndarray, shape (2n + 4,)
            The disturbance's state-derivative term over the period.
        """
        simulation, controller, k, t, x = (
            self.simulation,
            self.simulation.controller,
            self.count,
            self.time,
            self.state,
        )
        reference = self.reference_at(k) if self.reference_at else simulation.reference(t)  # 1
        measured = x
        for sensor in simulation.sensors:  # 2
            measured = sensor(t, measured, self.rng)
        if k == 0:
            controller.reset(t, measured, reference)
        with np.errstate(over="ignore", invalid="ignore"):  # a non-finite torque: refused below
            command = controller.update(t, measured, reference)  # 3
        try:
            command = np.asarray(command, dtype=float)
        except (TypeError, ValueError):
            pass  # not numbers: refused just below, naming the controller
        if (
            not isinstance(command, np.ndarray)
            or command.shape != (self.n_joints,)
            or not math.isfinite(command.sum())
        ):
            raise ValueError(
                f"controller returned torque {command!r} at t = {t:.6g} s "
                f"({type(controller).__name__}); expected finite ({self.n_joints},)"
            )
        torque, applied, rate, disturbance_signals = self.plant.apply(k, t, x, command)  # 4-5
        self.torque = torque
        if self.recorder is not None:  # 6
            signals = controller.signals()
            if disturbance_signals:
                signals = {**signals, **disturbance_signals}
            self.recorder.record(x, torque, reference, signals)
        return applied, rate

    def step(self) -> str | None:
        """One sample period: steps 1-7. Return why the plant diverged, or None.

        On divergence the state stays at the last finite one.

        Returns
        -------
        str or None
            The divergence's (or stiff integration's) reason, None if the step succeeded.
        """
        applied, rate = self.sample()
        x_next = self.plant.integrate(self.time, self.state, applied, rate)  # 7
        reason = self.plant.failure or self.simulation.diverged(x_next)
        if reason is None:
            self.state = x_next
            self.count += 1
        return reason

    def result(self, derived: bool = True) -> Result:
        """The recorded run so far, with the disturbance's post-processed signals (``derived``).

        Parameters
        ----------
        derived : bool, optional
            Add the signals the disturbance derives from the whole run; default True.

        Returns
        -------
        Result
            The samples recorded so far.
        """
        if self.recorder is None:
            raise ValueError("this loop does not record (record=False): it has no result")
        return self.recorder.result(derived)


def run_python(
    simulation: Simulation,
    *,
    progress: bool | None = None,
    store: RowStore | None = None,
    derived: bool = True,
) -> Result:
    """Run ``simulation`` in the Python loop (any controller, sensor, plant schedule).

    ``store`` receives the rows (default in memory; :mod:`uwsnake.sim.recorder`);
    ``derived=False`` leaves out the signals the disturbance derives from the whole run.

    Parameters
    ----------
    simulation : Simulation
        The run.
    progress : bool, optional
        Show a progress bar.
    store : optional
        The store of the rows (default in memory).
    derived : bool
        Add the disturbance's whole-run signals.

    Returns
    -------
    Result
        The recorded run.

    Raises
    ------
    SimulationDiverged
        With the time, the last state and the partial result.
    ValueError
        If the controller returns a torque of the wrong shape or a non-finite one.
    """
    loop = SampledLoop(simulation, store=store)
    n_samples = simulation.n_samples
    show = wants_progress(progress, n_samples, threshold=PROGRESS_SAMPLES)
    with progress_bar(n_samples, unit="T", show=show) as bar:
        try:
            for _ in range(n_samples):
                reason = loop.step()
                if reason is not None:
                    raise SimulationDiverged(loop.time, loop.state, loop.result(derived), reason)
                bar.update()
        except KeyboardInterrupt as interrupt:
            interrupt.time = loop.time  # type: ignore[attr-defined]  # where the run stopped, for the caller's message
            raise
    loop.sample()  # the last instant is recorded, not integrated
    return loop.result(derived)
