"""A simulation assembled from components, validated once at construction.

The components and their contracts: the plant (:class:`~uwsnake.models.FullModel`, possibly
time-varying through ``plant_schedule``), the actuator stage (:class:`Actuators`), the sensor
stage (callables ``sensor(t, x, rng)``), an additive :class:`Disturbance`, the controller
(:class:`~uwsnake.control.Controller`) and the reference (``reference(t) -> Reference``).
The executors (:mod:`uwsnake.sim.python_loop`, :mod:`uwsnake.sim.compiled_loop`) run a
:class:`Simulation`; :mod:`uwsnake.sim.planner` chooses between them.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from uwsnake._deprecation import UwsnakeDeprecationWarning
from uwsnake.control.base import Controller, LinearForm
from uwsnake.models.compiled import MAX_ADAPTIVE_STEPS, max_abs
from uwsnake.models.full import FullModel
from uwsnake.params import SnakeParams
from uwsnake.references.gaits import Reference
from uwsnake.sim.actuators import Actuators, ActuatorState
from uwsnake.sim.disturbance import Disturbance
from uwsnake.sim.integration import ADAPTIVE_ATOL, ADAPTIVE_RTOL, INTEGRATORS, Integration
from uwsnake.sim.result import Result
from uwsnake.validation import (
    check_finite_reference,
    check_integer,
    check_positions,
    check_real,
    check_sample_count,
    check_speeds,
    check_time_resolution,
)

__all__ = [
    "ADAPTIVE_ATOL",
    "ADAPTIVE_RTOL",
    "INTEGRATION_KEYWORDS",
    "INTEGRATORS",
    "SAMPLE_PERIOD",
    "Simulation",
    "SimulationDiverged",
]

#: The order of one sample period ``[t_k, t_k + T)``, step by step, as every executor keeps it
#: (the Python loop, the compiled loop, the env's kernel; docs/sample-period.md says why there
#: are three and ``tests/sim/test_sample_period.py`` binds each to this order).
SAMPLE_PERIOD = (
    "reference",  # 1. the reference at t_k
    "sensors",  # 2. the sensors measure the true state, in order
    "controller",  # 3. the controller updates and returns the torque command
    "actuators",  # 4. the actuator stage: recorded torque and torque delivered to the plant
    "disturbance",  # 5. the disturbance at t_k (true state, delivered torque)
    "record",  # 6. state, recorded torque, reference and signals are recorded
    "plant",  # 7. the plant is integrated to t_k + T with everything held
)

#: The former keyword arguments of :class:`Simulation` and :func:`~uwsnake.sim.simulate` that
#: are now fields of :class:`~uwsnake.sim.integration.Integration` (accepted, with a
#: DeprecationWarning, for one release).
INTEGRATION_KEYWORDS = ("integrator", "substeps", "rtol", "atol", "max_rate")


class SimulationDiverged(RuntimeError):
    """The plant state became non-finite or exceeded the divergence bound.

    Parameters
    ----------
    time : float
        Start of the sample interval over which it diverged [s].
    state : ndarray, shape (2n + 4,)
        The last finite state.
    result : Result
        Everything computed up to ``time``.
    reason : str
        Why, for the message (e.g. ``"non-finite state"``).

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
        with np.printoptions(precision=4, threshold=64, linewidth=10**6):  # one line
            super().__init__(
                f"simulation diverged in the sample interval starting at t = {time:.6g} s "
                f"({reason}); last finite state x = {state}"
            )


@dataclass(frozen=True, kw_only=True)
class Simulation:
    """One closed-loop run: its components and settings (validated on construction).

    Order of one sample period ``[t_k, t_k + T)``, ``T = controller.sample_time``, in every
    executor (:data:`SAMPLE_PERIOD`):

    1. the reference is evaluated at ``t_k``;
    2. the sensors measure the true state, in order;
    3. the controller updates from the measurement and returns the torque command;
    4. the actuator stage (:mod:`uwsnake.sim.actuators`) turns it into the recorded torque
       and the torque delivered to the plant;
    5. the disturbance is sampled at ``t_k`` (it sees the true state and the delivered torque);
    6. the state, the recorded torque, the reference and the signals are recorded;
    7. the plant is integrated to ``t_k + T`` with the torque and the disturbance held.

    Parameters
    ----------
    model : FullModel
        The plant.
    controller : Controller
        The controller; its ``sample_time`` is the period T.
    reference : callable
        ``reference(t) -> Reference`` with ``n - 1`` joint angles.
    duration : float
        Simulated time [s], a whole number of periods T.
    x0 : ndarray, shape (2n + 4,), optional
        Initial state; default straight, at rest, at the origin.
    t0 : float
        Initial time [s].
    actuators : Actuators
        The actuator stage (ideal by default).
    sensors : sequence of callable
        ``sensor(t, x, rng) -> measured x``, applied in order (none: exact measurement).
    disturbance : Disturbance, optional
        Additive plant disturbance.
    plant_schedule : callable, optional
        ``plant_schedule(t) -> SnakeParams`` held over ``[t, t + T)`` (same n and link
        length): a time-varying plant.
    integration : Integration
        How the plant is integrated (integrator, substeps, tolerances) and the divergence
        bound ``max_rate`` (default ``Integration()``: adaptive Dormand-Prince 5(4)).
        ``integrator=``, ``substeps=``, ``rtol=``, ``atol=`` and ``max_rate=`` are still
        accepted for one release (DeprecationWarning) and read as attributes.
    seed : int
        Seed of the run's ``numpy.random.Generator`` (sensor and disturbance draws).
    metadata : dict
        Copied into ``Result.metadata``.

    Examples
    --------
    >>> import numpy as np
    >>> from uwsnake import FullModel, LateralUndulation, SnakeParams
    >>> from uwsnake.control import JointPD
    >>> from uwsnake.sim import Simulation, run_simulation
    >>> run = Simulation(
    ...     model=FullModel(SnakeParams.paper()),
    ...     controller=JointPD(9, sample_time=0.01),
    ...     reference=LateralUndulation(8),
    ...     duration=1.0,
    ... )
    >>> run.n_samples
    100
    >>> float(run_simulation(run).time[-1])
    1.0
    >>> Simulation(model=run.model, controller=run.controller, reference=LateralUndulation(7),
    ...            duration=1.0)
    Traceback (most recent call last):
        ...
    ValueError: ...
    """

    model: FullModel
    controller: Controller
    reference: Callable[[float], Reference]
    duration: float
    x0: np.ndarray | None = None
    t0: float = 0.0
    actuators: Actuators = field(default_factory=Actuators)
    sensors: Sequence[Callable[..., np.ndarray]] = ()
    disturbance: Disturbance | None = None
    plant_schedule: Callable[[float], SnakeParams] | None = None
    integration: Integration = field(default_factory=Integration)
    seed: int = 0
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.model, FullModel):
            raise ValueError(f"model={self.model!r} is not a FullModel")
        if not isinstance(self.actuators, Actuators):
            raise ValueError(f"actuators={self.actuators!r} is not an Actuators")
        self._check_components()
        if not isinstance(self.integration, Integration):
            raise ValueError(
                f"integration={self.integration!r} is not an Integration; valid: "
                "uwsnake.sim.Integration(integrator=..., substeps=..., rtol=..., atol=...)"
            )
        check_integer("seed", self.seed, minimum=0)
        check_real("t0", self.t0, unit="s")
        sample_time = check_real(
            "controller.sample_time",
            getattr(self.controller, "sample_time", None),
            positive=True,
            unit="s",
        )
        check_sample_count(self.duration, sample_time)
        check_time_resolution(self.t0, self.duration, sample_time=sample_time)
        n, size = self.model.n_links, self.model.state_size
        try:
            x0 = np.zeros(size) if self.x0 is None else np.array(self.x0, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                f"x0={self.x0!r} is not an array of numbers; the plant with n_links={n} needs "
                f"a finite state of shape ({size},)"
            ) from None
        if x0.shape != (size,) or not np.all(np.isfinite(x0)):
            raise ValueError(
                f"x0 has shape {x0.shape} (finite: {bool(np.all(np.isfinite(x0)))}); "
                f"the plant with n_links={n} needs a finite state of shape ({size},)"
            )
        layout, params = self.model.layout, self.model.params
        check_positions("x0 position", x0[layout.position], link_length=params.link_length)
        drag = max(params.c_t, params.c_n, params.c_t2 or 0.0, params.c_n2 or 0.0, 1.0)
        check_speeds("x0 velocity", x0[layout.velocity], drag=drag)
        check_speeds("x0 link speed", x0[layout.link_rates] * params.link_length, drag=drag)
        check_speeds("current", params.current, drag=drag)
        object.__setattr__(self, "x0", x0)
        self._check_sizes(n)
        self.actuator_state()  # validates shapes and the delay

    def _check_components(self) -> None:
        """Each component has the methods its contract names (else ValueError naming it)."""
        for method in ("reset", "update"):
            if not callable(getattr(self.controller, method, None)):
                raise ValueError(
                    f"controller={self.controller!r} has no {method}() method; valid: a "
                    "uwsnake.control.Controller"
                )
        if not callable(self.reference):
            raise ValueError(
                f"reference={self.reference!r} is not callable; valid: reference(t) -> Reference"
            )
        if self.disturbance is not None and not all(
            callable(getattr(self.disturbance, method, None)) for method in ("reset", "sample")
        ):
            raise ValueError(
                f"disturbance={self.disturbance!r} has no reset() and sample(); valid: None or "
                "a uwsnake.sim.Disturbance"
            )
        if self.plant_schedule is not None and not callable(self.plant_schedule):
            raise ValueError(
                f"plant_schedule={self.plant_schedule!r} is not callable; valid: None or "
                "plant_schedule(t) -> SnakeParams"
            )
        given: Any = self.sensors
        sensors = (given,) if callable(given) else given
        try:
            sensors = tuple(sensors)
        except TypeError:
            sensors = (sensors,)  # refused below as not callable
        for i, sensor in enumerate(sensors):
            if not callable(sensor):
                raise ValueError(
                    f"sensors[{i}]={sensor!r} is not callable; valid: sensor(t, x, rng) -> "
                    "measured x"
                )
        object.__setattr__(self, "sensors", sensors)
        if not isinstance(self.metadata, Mapping):
            raise ValueError(f"metadata={self.metadata!r} is not a dict")
        object.__setattr__(self, "metadata", dict(self.metadata))

    def _check_sizes(self, n: int) -> None:
        """Reference, controller and sensors agree with the plant's n_links (else ValueError)."""
        first = self.reference(self.t0)
        if not hasattr(first, "joint_angles"):
            raise ValueError(
                f"reference {type(self.reference).__name__} returned {first!r} at t0; "
                "valid: a Reference (joint_angles, joint_rates, joint_accelerations, heading)"
            )
        joints = np.shape(first.joint_angles)
        if joints != (n - 1,):
            raise ValueError(
                f"reference {type(self.reference).__name__} gives joint angles of shape "
                f"{joints}; the plant with n_links={n} has {n - 1} joints"
            )
        for name, part in (
            ("controller", self.controller),
            *(("sensor", s) for s in self.sensors),
        ):
            links = getattr(part, "n_links", None)
            if links is not None and links != n:
                raise ValueError(
                    f"{name} {type(part).__name__} has n_links={links}; the plant has n_links={n}"
                )
        form = self.linear_form
        if form is not None:
            inputs = 2 * (n - 1) + np.shape(form.reference_vector(self.reference(self.t0)))[-1]
            if form.B.shape[1] != inputs or form.C.shape[0] < n - 1:
                raise ValueError(
                    f"controller {type(self.controller).__name__} takes {form.B.shape[1]} inputs "
                    f"and gives {form.C.shape[0]} outputs; the plant with n_links={n} and "
                    f"this reference give {inputs} inputs and need {n - 1} torques"
                )

    @property
    def integrator(self) -> str:
        """``integration.integrator``."""
        return self.integration.integrator

    @property
    def substeps(self) -> int:
        """``integration.substeps``."""
        return self.integration.substeps

    @property
    def rtol(self) -> float:
        """``integration.rtol``, resolved to its default."""
        return self.integration.tolerances[0]

    @property
    def atol(self) -> float:
        """``integration.atol``, resolved to its default."""
        return self.integration.tolerances[1]

    @property
    def max_rate(self) -> float:
        """``integration.max_rate``: the divergence bound [rad/s, m/s]."""
        return self.integration.max_rate

    @cached_property
    def linear_form(self) -> LinearForm | None:
        """The controller's :class:`~uwsnake.control.LinearForm` (computed once), or None."""
        form = getattr(self.controller, "linear_form", None)  # optional for duck types
        return None if form is None else form()

    @cached_property
    def reference_table(self) -> Reference:
        """The reference tabulated at :attr:`time` (computed once; needs ``tabulate``)."""
        return self.tabulate_reference(self.time)

    def tabulate_reference(self, time: np.ndarray) -> Reference:
        """The reference at the instants ``time``, checked finite (needs ``tabulate``).

        Parameters
        ----------
        time : ndarray, shape (N,)
            Sample instants [s].

        Returns
        -------
        Reference
            Joint angles, rates and accelerations, shape (N, n - 1), and the heading.
        """
        table: Reference = getattr(self.reference, "tabulate")(time)  # noqa: B009
        check_finite_reference(self.reference, table, times=time)
        return table

    @property
    def sample_time(self) -> float:
        """The controller's period T [s]."""
        return float(self.controller.sample_time)

    @property
    def n_samples(self) -> int:
        """Number of sample periods in ``duration``."""
        return check_sample_count(self.duration, self.sample_time)

    @property
    def time(self) -> np.ndarray:
        """The sample instants ``t0 + k T``, k = 0..n_samples, shape (N,)."""
        return self.t0 + self.sample_time * np.arange(self.n_samples + 1)

    def actuator_state(self) -> ActuatorState:
        """A fresh actuator stage bound to this plant and sample time.

        Returns
        -------
        ActuatorState
            :meth:`~uwsnake.sim.Actuators.bind` of ``actuators`` for n - 1 joints.
        """
        return self.actuators.bind(self.model.n_links - 1, self.sample_time)

    def run_metadata(self, loop: str) -> dict[str, Any]:
        """The Result's metadata: seed, integrator settings, the executor and the caller's.

        Parameters
        ----------
        loop : str
            The executor that ran it (``"python"``, ``"compiled"``).

        Returns
        -------
        dict
            ``seed``, ``integrator``, ``substeps``, ``rtol``, ``atol``, the entries of
            ``metadata``, and ``loop``.
        """
        return {
            "seed": self.seed,
            "integrator": self.integrator,
            "substeps": self.substeps,
            "rtol": self.rtol,
            "atol": self.atol,
            **self.metadata,
            "loop": loop,
        }

    def stiff_reason(self) -> str:
        """Why an adaptive interval failed: too many steps (a stiff plant), and what to change.

        Returns
        -------
        str
            The reason, naming the tolerances and what to change.
        """
        return (
            f"the adaptive integrator needed more than {MAX_ADAPTIVE_STEPS} steps in one sample "
            f"interval at rtol={self.rtol:g}, atol={self.atol:g}: the plant is stiff (large drag "
            "or fluid-torque coefficients such as robot.lambda2, robot.c_n); loosen rtol/atol, "
            "or use integrator='solve_ivp'"
        )

    def diverged(self, x: np.ndarray) -> str | None:
        """Why ``x`` counts as diverged (non-finite, or a rate beyond ``max_rate``), or None.

        Parameters
        ----------
        x : ndarray, shape (2n + 4,)
            A plant state.

        Returns
        -------
        str or None
            The reason, or None for a state within bounds.
        """
        fastest = max_abs(x, self.model.n_links + 2)
        if fastest <= self.max_rate:  # False for NaN
            return None
        if not math.isfinite(fastest) or not np.all(np.isfinite(x)):
            return "non-finite state"
        return f"a rate exceeded max_rate={self.max_rate:g}"


def integration_from_keywords(
    integration: Integration | None, keywords: dict[str, Any], *, caller: str
) -> Integration | None:
    """``integration`` with the deprecated ``INTEGRATION_KEYWORDS`` of ``keywords`` applied.

    Pops them from ``keywords``; warns once if any was given. ``None`` when neither was.

    Parameters
    ----------
    integration : Integration or None
        The settings given as an object, if any.
    keywords : dict
        The caller's keyword arguments (modified: the deprecated ones are removed).
    caller : str
        Named in the warning.

    Returns
    -------
    Integration or None
    """
    old = {name: keywords.pop(name) for name in INTEGRATION_KEYWORDS if name in keywords}
    if not old:
        return integration
    warnings.warn(
        f"{caller}({', '.join(f'{name}=' for name in old)}) is deprecated; pass "
        f"integration=uwsnake.sim.Integration({', '.join(f'{name}=...' for name in old)})",
        UwsnakeDeprecationWarning,
        stacklevel=3,
    )
    if integration is None:
        return Integration(**old)
    return dataclasses.replace(integration, **old)


_dataclass_init = Simulation.__init__


@functools.wraps(_dataclass_init)
def _init_accepting_integration_keywords(self: Simulation, **keywords: Any) -> None:
    integration = integration_from_keywords(
        keywords.pop("integration", None), keywords, caller="Simulation"
    )
    if integration is not None:
        keywords["integration"] = integration
    _dataclass_init(self, **keywords)


Simulation.__init__ = _init_accepting_integration_keywords  # type: ignore[method-assign]
