"""The sampled-data loop: controller every T, torque held, plant integrated in between."""

from __future__ import annotations

import dataclasses
import math
import sys
from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from uwsnake.control.base import Controller
from uwsnake.references.gaits import Reference
from uwsnake.models import _full_kernel as kernel
from uwsnake.models.chain import chain_matrices
from uwsnake.models.full import FullModel
from uwsnake.params import SnakeParams
from uwsnake.sim.result import Result

__all__ = [
    "INTEGRATORS",
    "Disturbance",
    "GaussianSensorNoise",
    "JointSensorNoise",
    "SimulationDiverged",
    "simulate",
]

#: Plant integrators: fixed-step classical RK4 (compiled) or scipy's DOP853 for verification.
INTEGRATORS = ("rk4", "solve_ivp")


class SimulationDiverged(RuntimeError):
    """The plant state became non-finite or exceeded the divergence bound.

    Attributes
    ----------
    time : float
        Start of the sample interval over which it diverged [s].
    state : ndarray
        The last state before divergence.
    result : Result
        Everything computed up to ``time``.
    """

    def __init__(self, time: float, state: np.ndarray, result: Result, reason: str) -> None:
        self.time = time
        self.state = state
        self.result = result
        with np.printoptions(precision=4, threshold=64):
            super().__init__(
                f"simulation diverged in the sample interval starting at t = {time:.6g} s "
                f"({reason}); last finite state x = {state}"
            )


class Disturbance(ABC):
    """An additive plant disturbance, sampled once per period and held.

    Rules: :meth:`reset` is called once with the plant model and the run's random generator;
    :meth:`sample` is called at every sample instant with the true state and the actuators'
    torque, and returns a joint torque added to the actuators' and a state-derivative term
    added to the plant's ``dx/dt``. A disturbance is part of the simulated world: it may use
    the true state, a controller never does.
    """

    @abstractmethod
    def reset(self, model: FullModel, rng: np.random.Generator) -> None:
        """Prepare for a run."""

    @abstractmethod
    def sample(self, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(torque (n - 1,), state_rate (2n + 4,))`` held over ``[t, t + T)``."""

    def signals(self) -> dict[str, np.ndarray]:
        """Return the signals to log at the last sample (none by default)."""
        return {}

    def post(self, result: Result, torques: np.ndarray) -> dict[str, np.ndarray]:
        """Return signals (N, k) computed once from the recorded run (none by default).

        ``torques`` (N, n - 1) are the torques the actuators delivered.
        """
        return {}

    # A disturbance whose draws do not depend on the state may also provide
    # ``tabulate(times) -> (torque (N, n - 1), rate (N, 2n + 4), signals dict)``, drawing in
    # the order of successive ``sample`` calls: the compiled loop then runs it.


class GaussianSensorNoise:
    """Zero-mean Gaussian measurement noise on the full state.

    Parameters
    ----------
    std : float or ndarray, shape (2n + 4,)
        Standard deviation per state entry (units of the state), >= 0.
    """

    def __init__(self, std: float | np.ndarray) -> None:
        std = np.asarray(std, dtype=float)
        if not np.all(np.isfinite(std)) or np.any(std < 0):
            raise ValueError(f"std={std!r} must be finite and >= 0")
        self.std = std

    def __call__(self, t: float, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return the measured state ``x + std * N(0, 1)``."""
        return x + self.std * rng.standard_normal(x.shape)


class JointSensorNoise:
    """Zero-mean Gaussian noise of the joint encoders (angles and rates).

    The noise enters the measured link angles and rates along ``T = D^T (D D^T)^{-1}``, so
    the measured joint angles are ``phi + n_phi`` and rates ``dphi + n_dphi`` while the
    heading and its rate are measured exactly (``e^T T = 0``).

    Parameters
    ----------
    n_links : int
        Number of links.
    angle_std : float
        Standard deviation of each joint-angle reading [rad], >= 0.
    rate_std : float
        Standard deviation of each joint-rate reading [rad/s], >= 0.
    """

    def __init__(self, n_links: int, angle_std: float = 0.0, rate_std: float = 0.0) -> None:
        for name, value in (("angle_std", angle_std), ("rate_std", rate_std)):
            if not math.isfinite(value) or value < 0:
                raise ValueError(f"{name}={value!r} must be finite and >= 0")
        self.n_links = n_links
        self.angle_std, self.rate_std = float(angle_std), float(rate_std)
        self._T = np.array(chain_matrices(n_links).T)

    def __call__(self, t: float, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return the measured state."""
        n = self.n_links
        noise = rng.standard_normal(2 * (n - 1))
        measured = x.copy()
        measured[:n] += self._T @ (self.angle_std * noise[: n - 1])
        measured[n + 2 : 2 * n + 2] += self._T @ (self.rate_std * noise[n - 1 :])
        return measured


def _check_period(duration: float, sample_time: float) -> int:
    for name, value in (("duration", duration), ("sample_time", sample_time)):
        if not isinstance(value, int | float) or not math.isfinite(value) or value <= 0:
            raise ValueError(f"{name}={value!r} must be a finite number > 0 [s]")
    n_samples = round(duration / sample_time)
    if n_samples < 1 or abs(n_samples * sample_time - duration) > 1e-9 * duration:
        raise ValueError(
            f"duration={duration!r} s is not a whole number of sample periods "
            f"T={sample_time!r} s; choose a multiple of T"
        )
    return n_samples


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

    def result(self, time, params, sample_time, metadata) -> Result:
        k = self.count
        heading = self.heading_ref[:k]
        return Result(
            time=time[:k].copy(),
            states=self.states[:k].copy(),
            torques=self.torques[:k].copy(),
            joint_references=self.joint_ref[:k].copy(),
            heading_references=None if np.all(np.isnan(heading)) else heading.copy(),
            signals={name: value[:k].copy() for name, value in self.signals.items()},
            params=params,
            sample_time=sample_time,
            metadata=dict(metadata),
        )


def simulate(
    model: FullModel,
    controller: Controller,
    reference: Callable[[float], Reference],
    *,
    duration: float,
    x0: np.ndarray | None = None,
    t0: float = 0.0,
    integrator: str = "rk4",
    substeps: int = 1,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    torque_limit: float | np.ndarray | None = None,
    disturbance: Disturbance | None = None,
    sensor: Callable[[float, np.ndarray, np.random.Generator], np.ndarray] | None = None,
    actuator_efficiency: np.ndarray | None = None,
    plant_schedule: Callable[[float], SnakeParams] | None = None,
    seed: int = 0,
    max_rate: float = 1e3,
    progress: bool | None = None,
    metadata: dict | None = None,
    compiled: bool | None = None,
) -> Result:
    """Run the sampled-data closed loop of ``controller`` on the full model.

    Order of one sample period ``[t_k, t_k + T)``, ``T = controller.sample_time``:

    1. the reference is evaluated at ``t_k``;
    2. the sensor measures the true state (plus noise, if a ``sensor`` is given);
    3. the controller updates from the measurement and returns the torque;
    4. the torque is saturated at ``torque_limit`` and recorded with the true state; the
       actuators deliver ``actuator_efficiency`` times it;
    5. the disturbance is sampled at ``t_k`` (it sees the true state and the torque);
    6. the plant is integrated to ``t_k + T`` with torque and disturbance held.

    Parameters
    ----------
    model : FullModel
        The plant.
    controller : Controller
        The controller; its ``sample_time`` is the period T.
    reference : callable
        ``reference(t) -> Reference``.
    duration : float
        Simulated time [s], a whole number of periods T.
    x0 : ndarray, shape (2n + 4,), optional
        Initial state; default all zeros (straight, at rest, at the origin).
    t0 : float
        Initial time [s].
    integrator : {"rk4", "solve_ivp"}
        Fixed-step RK4 with ``substeps`` steps of T / substeps (compiled), or scipy's DOP853
        with ``rtol``, ``atol`` restarted every period (for verification).
    substeps : int
        RK4 steps per sample period (>= 1); the step divides T exactly by construction.
    rtol, atol : float
        Tolerances of the ``"solve_ivp"`` integrator.
    torque_limit : float or ndarray, shape (n - 1,), optional
        Symmetric actuator saturation [N m].
    disturbance : Disturbance, optional
        Additive plant disturbance.
    sensor : callable, optional
        ``sensor(t, x, rng) -> measured x`` (e.g. :class:`GaussianSensorNoise`).
    actuator_efficiency : ndarray, shape (n - 1,), optional
        Each joint delivers this fraction (0, 1] of the commanded (saturated) torque.
    plant_schedule : callable, optional
        ``plant_schedule(t) -> SnakeParams``: the plant's parameters over ``[t, t + T)``
        (same n and link length), e.g. a time-varying drag; the model's own by default.
    seed : int
        Seed of the run's ``numpy.random.Generator`` (sensor and disturbance draws).
    max_rate : float
        Divergence bound on every link rate [rad/s] and CM speed component [m/s].
    progress : bool, optional
        Show a progress bar; default: when stderr is a terminal and the run is long.
    metadata : dict, optional
        Copied into ``Result.metadata``.
    compiled : bool, optional
        Run the whole loop compiled, with the controller's
        :meth:`~uwsnake.control.Controller.linear_form` in place of its ``update`` (same
        numbers to round-off; several times faster). Default: when the controller is linear,
        the integrator is RK4, the reference can be tabulated, the disturbance (if any) has a
        ``tabulate`` and there is no sensor noise, actuator efficiency or plant schedule.
        ``False`` always runs the Python loop (calling ``update``).

    Returns
    -------
    Result

    Raises
    ------
    SimulationDiverged
        With the time, the last state and the partial result.
    """
    if not isinstance(model, FullModel):
        raise ValueError(f"model={model!r} is not a FullModel")
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator={integrator!r}; valid: {INTEGRATORS}")
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps={substeps!r} must be an int >= 1")
    sample_time = float(getattr(controller, "sample_time", float("nan")))
    n_samples = _check_period(duration, sample_time)
    n = model.n_links
    x = np.zeros(model.state_size) if x0 is None else np.array(x0, dtype=float)
    if x.shape != (model.state_size,) or not np.all(np.isfinite(x)):
        raise ValueError(f"x0 must be finite with shape ({model.state_size},); got {x.shape}")
    limit = None
    if torque_limit is not None:
        limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (n - 1,))
        if not np.all(np.isfinite(limit)) or np.any(limit <= 0):
            raise ValueError(f"torque_limit={torque_limit!r} must be finite and > 0 [N m]")
    efficiency = None
    if actuator_efficiency is not None:
        efficiency = np.asarray(actuator_efficiency, dtype=float)
        if efficiency.shape != (n - 1,) or not np.all((efficiency > 0) & (efficiency <= 1)):
            raise ValueError(
                f"actuator_efficiency={actuator_efficiency!r} must have shape ({n - 1},) "
                "with entries in (0, 1]"
            )
    rng = np.random.default_rng(seed)
    if disturbance is not None:
        disturbance.reset(model, rng)
    no_rate = np.zeros(model.state_size)
    time = t0 + sample_time * np.arange(n_samples + 1)
    recorder = _Recorder(n_samples + 1, n)
    meta = {"seed": seed, "integrator": integrator, "substeps": substeps, **(metadata or {})}
    linear = controller.linear_form() if compiled is not False else None
    eligible = (
        linear is not None
        and integrator == "rk4"
        and sensor is None
        and efficiency is None
        and plant_schedule is None
        and hasattr(reference, "tabulate")
        and (disturbance is None or hasattr(disturbance, "tabulate"))
    )
    if compiled and not eligible:
        raise ValueError(
            "compiled=True needs a linear controller, the rk4 integrator, a tabulable reference "
            "and disturbance, and no sensor, actuator_efficiency or plant_schedule"
        )
    if eligible:
        return _simulate_compiled(
            model,
            controller,
            linear,
            reference,
            time,
            x,
            disturbance,
            rng,
            substeps,
            limit,
            max_rate,
            {**meta, "loop": "compiled"},
        )
    meta["loop"] = "python"
    h = sample_time / substeps
    coef, lkt = model._coef, model._lkt
    plant_params = model.params
    show = progress if progress is not None else (sys.stderr.isatty() and n_samples >= 5000)
    bar = tqdm(total=n_samples, disable=not show, unit="T", leave=False)

    table = reference.tabulate(time) if hasattr(reference, "tabulate") else None

    def reference_at(k: int) -> Reference:
        if table is None:
            return reference(time[k])
        heading = table.heading if np.ndim(table.heading) == 0 else table.heading[k]
        return Reference(
            table.joint_angles[k], table.joint_rates[k], table.joint_accelerations[k], heading
        )

    ref = reference_at(0)
    measured = x if sensor is None else sensor(time[0], x, rng)
    controller.reset(time[0], measured, ref)
    # the loop's matrices are small: BLAS threads only spin (measured 1.33x the CPU time)
    limits = threadpool_limits(limits=1, user_api="blas")
    try:
        for k in range(n_samples + 1):
            t = time[k]
            if k > 0:
                ref = reference_at(k)
                measured = x if sensor is None else sensor(t, x, rng)
            u = np.asarray(controller.update(t, measured, ref), dtype=float)
            if u.shape != (n - 1,) or not math.isfinite(u.sum()):
                raise ValueError(
                    f"controller returned torque {u!r} at t = {t:.6g} s; "
                    f"expected finite ({n - 1},)"
                )
            if limit is not None:
                u = np.clip(u, -limit, limit)
            signals = controller.signals()
            delivered = u if efficiency is None else efficiency * u
            if disturbance is not None:
                torque, rate = disturbance.sample(t, x, delivered)
                signals = {**signals, **disturbance.signals()}
                applied = delivered + torque
            else:
                rate, applied = no_rate, delivered
            if plant_schedule is not None:
                plant = plant_schedule(t)
                if plant is not plant_params:
                    plant_params, coef = plant, model.coefficients(plant)
            recorder.record(x, u, ref, signals)
            if k == n_samples:
                break
            if integrator == "rk4":
                x_next = kernel.rk4_interval(x, applied, rate, h, substeps, coef, lkt)
            else:
                x_next = _solve_interval(coef, lkt, x, applied, rate, t, sample_time, rtol, atol)
            fastest = kernel.max_abs(x_next, n + 2)
            if not fastest <= max_rate:  # also catches NaN
                reason = (
                    "non-finite state"
                    if not math.isfinite(fastest)
                    else (f"a rate exceeded max_rate={max_rate:g}")
                )
                partial = _finish(
                    recorder, time, model, sample_time, meta, disturbance, efficiency
                )
                raise SimulationDiverged(t, x, partial, reason)
            x = x_next
            if show:
                bar.update()
    finally:
        bar.close()
        limits.restore_original_limits()
    return _finish(recorder, time, model, sample_time, meta, disturbance, efficiency)


def _simulate_compiled(
    model,
    controller,
    linear,
    reference,
    time,
    x0,
    disturbance,
    rng,
    substeps,
    limit,
    max_rate,
    meta,
) -> Result:
    """The loop of :func:`simulate` for a linear controller, in one compiled call."""
    from uwsnake.sim.batch import batch_result, simulate_batch

    torque_d = rate_d = None
    dist_signals = {}
    if disturbance is not None:
        disturbance.reset(model, rng)
        torque, rate, dist_signals = disturbance.tabulate(time)
        torque_d, rate_d = torque[None], rate[None]
    with threadpool_limits(limits=1, user_api="blas"):
        batch = simulate_batch(
            model,
            controller,
            reference,
            duration=time[-1] - time[0],
            x0=x0[None],
            t0=time[0],
            torque_disturbance=torque_d,
            rate_disturbance=rate_d,
            substeps=substeps,
            torque_limit=limit,
            max_rate=max_rate,
        )
        result = batch_result(batch, 0, model.params, reference, linear.logged, meta)
        rows = len(result.time)
        if dist_signals:
            signals = {**result.signals, **{k: v[:rows] for k, v in dist_signals.items()}}
            result = dataclasses.replace(result, signals=signals)
            extra = disturbance.post(result, result.torques)
            result = dataclasses.replace(result, signals={**result.signals, **extra})
    if np.isfinite(batch.diverged_at[0]):
        raise SimulationDiverged(
            float(batch.diverged_at[0]),
            result.states[-1],
            result,
            f"a rate exceeded max_rate={max_rate:g} or the state became non-finite",
        )
    return result


def _finish(recorder, time, model, sample_time, meta, disturbance, efficiency) -> Result:
    """The recorded run, with the disturbance's signals computed from it."""
    result = recorder.result(time, model.params, sample_time, meta)
    if disturbance is None:
        return result
    delivered = result.torques if efficiency is None else result.torques * efficiency
    extra = disturbance.post(result, delivered)
    return dataclasses.replace(result, signals={**result.signals, **extra}) if extra else result


def _solve_interval(coef, lkt, x, u, rate, t, period, rtol, atol) -> np.ndarray:
    out = np.empty_like(x)

    def rhs(_t, y):
        kernel.state_derivative(y, u, rate, coef, lkt, out)
        return out.copy()

    sol = solve_ivp(rhs, (t, t + period), x, method="DOP853", rtol=rtol, atol=atol)
    if not sol.success:
        return np.full_like(x, np.nan)
    return sol.y[:, -1]
