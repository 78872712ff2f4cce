"""The Python executor: the sampled-data loop of :class:`~uwsnake.sim.Simulation`, step by step.

:class:`PlantSide` is the part of a sample period after the controller (actuators,
disturbance, plant integration, divergence check); the Python executor and the Gymnasium
environment both step it, so the loop's logic exists once.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.integrate import solve_ivp

from uwsnake.models.compiled import state_derivative
from uwsnake.progress import progress_bar, wants_progress
from uwsnake.references.gaits import Reference
from uwsnake.sim.result import Result
from uwsnake.sim.simulation import Simulation, SimulationDiverged

__all__ = ["PlantSide", "SampledLoop", "run_python"]

#: Runs at least this long show a progress bar by default when stderr is a terminal.
PROGRESS_SAMPLES = 5000


class PlantSide:
    """Steps 4-7 of a sample period (:class:`~uwsnake.sim.Simulation`) for one run.

    Parameters
    ----------
    simulation : Simulation
        The run.
    rng : numpy.random.Generator
        The run's generator (the disturbance draws from it).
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
        self._coefficients = None  # the model's own unless the schedule changes them
        self.step_size = simulation.sample_time / simulation.substeps
        self.failure: str | None = None  # why the last integration failed, if it did

    def apply(self, k: int, t: float, x: np.ndarray, command: np.ndarray):
        """Steps 4-5: return ``(recorded torque, applied torque, state rate, signals)``."""
        if self.ideal_actuators:
            limited = delivered = command
        else:
            limited, delivered = self.actuators.step(k, command)
            limited = limited.copy()
        if self.disturbance is None:
            return limited, delivered, self._no_rate, {}
        torque, rate = self.disturbance.sample(t, x, delivered)
        return limited, delivered + torque, rate, self.disturbance.signals()

    def integrate(self, t: float, x: np.ndarray, applied: np.ndarray, rate: np.ndarray):
        """Step 7: the state at ``t + T`` (non-finite if the integration failed).

        A failure of the adaptive integrator (too many steps) is kept in :attr:`failure`.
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

    def _solve_interval(self, t, x, applied, rate) -> np.ndarray:
        model, simulation = self.model, self.simulation
        coef = model.coefficient_vector if self._coefficients is None else self._coefficients
        geometry, out = model.geometry, np.empty_like(x)

        def rhs(_t, y):
            state_derivative(y, applied, rate, coef, geometry, out)
            return out.copy()

        span = (t, t + simulation.sample_time)
        sol = solve_ivp(rhs, span, x, method="DOP853", rtol=simulation.rtol, atol=simulation.atol)
        return sol.y[:, -1] if sol.success else np.full_like(x, np.nan)

    def delivered_along(self, torques: np.ndarray) -> np.ndarray:
        """The torques the plant received along a recorded run (N, n - 1)."""
        return torques if self.ideal_actuators else self.actuators.delivered_along(torques)


class _Recorder:
    """Preallocated storage for the sampled signals of a run."""

    def __init__(self, n_rows: int, n_links: int) -> None:
        self.n_rows = n_rows
        self.states = np.empty((n_rows, 2 * n_links + 4))
        self.torques = np.empty((n_rows, n_links - 1))
        self.joint_ref = np.empty((n_rows, n_links - 1))
        self.heading_ref = np.empty(n_rows)
        self.signals: dict[str, np.ndarray] = {}
        self.count = 0

    def record(self, x, u, reference: Reference, signals: dict) -> None:
        k = self.count
        self.states[k] = x
        self.torques[k] = u
        self.joint_ref[k] = reference.joint_angles
        self.heading_ref[k] = reference.heading
        for name, value in signals.items():
            if name not in self.signals:
                if k != 0:
                    raise ValueError(
                        f"signal {name!r} appeared at sample {k}; rule 4 of Controller"
                    )
                self.signals[name] = np.full((self.n_rows, np.size(value)), np.nan)
            self.signals[name][k] = value
        self.count = k + 1

    def result(self, simulation: Simulation, plant: PlantSide) -> Result:
        k = self.count
        heading = self.heading_ref[:k]
        result = Result(
            time=simulation.time[:k],
            states=self.states[:k].copy(),
            torques=self.torques[:k].copy(),
            joint_references=self.joint_ref[:k].copy(),
            heading_references=None if np.all(np.isnan(heading)) else heading.copy(),
            signals={name: value[:k].copy() for name, value in self.signals.items()},
            params=simulation.model.params,
            sample_time=simulation.sample_time,
            metadata=simulation.run_metadata("python"),
        )
        return with_disturbance_post(result, simulation, plant.delivered_along(result.torques))


def with_disturbance_post(result: Result, simulation: Simulation, delivered) -> Result:
    """``result`` with the signals its disturbance computes from the whole run (rule 3)."""
    if simulation.disturbance is None:
        return result
    extra = simulation.disturbance.post(result, delivered)
    return dataclasses.replace(result, signals={**result.signals, **extra}) if extra else result


def _references(simulation: Simulation, time: np.ndarray):
    """The reference at each sample: tabulated once when the generator can, else per call."""
    reference = simulation.reference
    if not hasattr(reference, "tabulate"):
        return lambda k: reference(time[k])
    table = reference.tabulate(time)
    heading = np.broadcast_to(table.heading, time.shape)
    return lambda k: Reference(
        table.joint_angles[k], table.joint_rates[k], table.joint_accelerations[k], heading[k]
    )


class SampledLoop:
    """The sampled-data loop of one simulation, one sample period per :meth:`step`.

    The Python executor steps it ``n_samples`` times; the Gymnasium environment steps it as
    long as an episode lasts (``record=False``).

    Parameters
    ----------
    simulation : Simulation
        The run.
    record : bool
        Keep every sample for :meth:`result` (at most ``n_samples + 1`` of them).
    """

    def __init__(self, simulation: Simulation, *, record: bool = True) -> None:
        self.simulation = simulation
        self.rng = np.random.default_rng(simulation.seed)
        self.plant = PlantSide(simulation, self.rng)
        self.reference_at = _references(simulation, simulation.time) if record else None
        self.recorder = (
            _Recorder(simulation.n_samples + 1, simulation.model.n_links) if record else None
        )
        self.n_joints = simulation.model.n_links - 1
        self.state = simulation.x0
        self.count = 0
        self.torque = np.zeros(self.n_joints)

    @property
    def time(self) -> float:
        """The current sample instant ``t0 + k T`` [s]."""
        return self.simulation.t0 + self.count * self.simulation.sample_time

    def sample(self) -> tuple[np.ndarray, np.ndarray]:
        """Steps 1-6 at the current instant: return ``(applied torque, state rate)``.

        The recorded torque is kept in :attr:`torque`.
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
        """
        applied, rate = self.sample()
        x_next = self.plant.integrate(self.time, self.state, applied, rate)  # 7
        reason = self.plant.failure or self.simulation.diverged(x_next)
        if reason is None:
            self.state = x_next
            self.count += 1
        return reason

    def result(self) -> Result:
        """The recorded run so far, with the disturbance's post-processed signals."""
        return self.recorder.result(self.simulation, self.plant)


def run_python(simulation: Simulation, *, progress: bool | None = None) -> Result:
    """Run ``simulation`` in the Python loop (any controller, sensor, plant schedule).

    Raises
    ------
    SimulationDiverged
        With the time, the last state and the partial result.
    ValueError
        If the controller returns a torque of the wrong shape or a non-finite one.
    """
    loop = SampledLoop(simulation)
    n_samples = simulation.n_samples
    show = wants_progress(progress, n_samples, threshold=PROGRESS_SAMPLES)
    with progress_bar(n_samples, unit="T", show=show) as bar:
        try:
            for _ in range(n_samples):
                reason = loop.step()
                if reason is not None:
                    raise SimulationDiverged(loop.time, loop.state, loop.result(), reason)
                bar.update()
        except KeyboardInterrupt as interrupt:
            interrupt.time = loop.time  # where the run stopped, for the caller's message
            raise
    loop.sample()  # the last instant is recorded, not integrated
    return loop.result()
