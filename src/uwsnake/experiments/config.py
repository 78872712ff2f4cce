"""The scenario-wide sections: one frozen, typed dataclass per TOML table.

Each field is declared with :func:`~uwsnake.experiments.settings.setting`; the schema
(:data:`uwsnake.experiments.schema.SCHEMA`) is derived from these classes and from the
controllers' own sections (next to their builders). The top-level keys are
:class:`RunConfig`. The ``robot`` table is the robot the controllers are designed with; the
``plant`` table says how the simulated plant departs from it and ``sensor`` adds measurement
noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, make_dataclass

from uwsnake.experiments.settings import setting
from uwsnake.io.paths import name_problem
from uwsnake.params import COEFFICIENTS, Coefficient, coefficient_names
from uwsnake.validation import EPSILON, MAX_ANGLE, MAX_SCALE, MIN_RESOLUTION

__all__ = [
    "DesignConfig",
    "DisturbanceConfig",
    "GaitConfig",
    "InitialConfig",
    "PlantConfig",
    "RobotConfig",
    "RunConfig",
    "SensorConfig",
    "SimulationConfig",
]


@dataclass(frozen=True)
class RunConfig:
    """The top-level keys: what is run, for how long, at which sample time.

    Attributes
    ----------
    name : str
        Scenario name, one path component (results go to results/<name>); default
        ``"unnamed"``.
    description : str
        One-line description; default ``""``.
    controller : str
        Controller (see uwsnake.experiments.registry); default ``"pd"``.
    duration : float
        Simulated time (a multiple of sample_time) [s]; default 120.
    sample_time : float
        Controller period T [s]; default 0.01.
    seed : int
        Seed of the run's random generator; default 0.
    """

    name: str = setting(
        "unnamed",
        "-",
        doc="scenario name, one path component (results go to results/<name>)",
        check=name_problem,
    )
    description: str = setting("", "-", doc="one-line description")
    controller: str = setting("pd", "-", doc="controller (see uwsnake.experiments.registry)")
    duration: float = setting(
        120.0, "s", doc="simulated time (a multiple of sample_time)", positive=True
    )
    sample_time: float = setting(0.01, "s", doc="controller period T", positive=True)
    seed: int = setting(0, "-", doc="seed of the run's random generator", minimum=0)


@dataclass(frozen=True)
class _RobotBody:
    """The ``robot`` keys that are not fluid coefficients (:class:`RobotConfig`)."""

    preset: str = setting("paper", "-", doc="base parameter set", choices=("paper",))
    current: tuple[float, ...] = setting((0.0, 0.0), "m/s", doc="ocean current (V_x, V_y)", size=2)
    current_added_mass: str = setting(
        "kelasidi",
        "-",
        doc="added-mass form in a current (kelasidi: published; invariant: Galilean invariant)",
        choices=("kelasidi", "invariant"),
    )
    n_links: int | None = setting(None, "-", doc="number of links n (link 1 the tail)", minimum=2)
    link_length: float | None = setting(None, "m", doc="full length 2l of one link", positive=True)
    mass: float | None = setting(None, "kg", doc="mass of one link", positive=True)


def _coefficient_key(item: Coefficient) -> tuple[str, object, object]:
    """The ``robot.<coefficient>`` field of one row of :data:`uwsnake.params.COEFFICIENTS`."""
    doc = item.description
    if item.derivation is not None:
        doc = f"{doc} (default {item.derivation})"
    return item.name, float | None, setting(None, item.unit, doc=doc, minimum=0.0)


_ROBOT_DOC = """``robot.*``: the design robot (:class:`~uwsnake.params.SnakeParams`).

Attributes
----------
preset : str
    Base parameter set; default ``"paper"``.
current : tuple of float
    Ocean current (V_x, V_y) [m/s]; default (0, 0).
current_added_mass : str
    Added-mass form in a current (kelasidi: published; invariant: Galilean invariant);
    default ``"kelasidi"``.
n_links : int or None
    Number of links n (link 1 the tail); unset: the preset's.
link_length : float or None
    Full length 2l of one link [m]; unset: the preset's.
mass : float or None
    Mass of one link [kg]; unset: the preset's.
"""


def _coefficient_doc(item: Coefficient) -> str:
    """The Attributes entry of ``robot.<coefficient>`` (its row of the coefficient table)."""
    derived = f"; unset: {item.derivation}" if item.derivation else "; unset: the preset's"
    text = item.description[:1].upper() + item.description[1:]
    return f"{item.name} : float or None\n    {text} [{item.unit}]{derived}.\n"


#: ``robot.*``: the design robot (:class:`uwsnake.params.SnakeParams`; unset: the preset);
#: one key per fluid coefficient of :data:`uwsnake.params.COEFFICIENTS`.
RobotConfig = make_dataclass(
    "RobotConfig",
    [_coefficient_key(item) for item in COEFFICIENTS],
    bases=(_RobotBody,),
    frozen=True,
    namespace={
        "__doc__": _ROBOT_DOC + "".join(_coefficient_doc(item) for item in COEFFICIENTS),
        "__module__": __name__,
    },
)


@dataclass(frozen=True)
class GaitConfig:
    """``gait.*``: the joint reference (paper eq. (13); kinds in the registry).

    Attributes
    ----------
    kind : str
        Gait pattern; default ``"lateral_undulation"``.
    amplitude : float
        Joint amplitude A [rad]; default pi/8.
    frequency : float
        Angular frequency omega [rad/s]; default 0.3*pi.
    phase_shift : float
        Phase shift delta between joints [rad]; default pi/4.
    offset : float
        Joint offset gamma [rad]; default 0.
    """

    kind: str = setting("lateral_undulation", "-", doc="gait pattern")
    amplitude: float = setting(math.pi / 8, "rad", doc="joint amplitude A", minimum=0.0)
    frequency: float = setting(
        0.3 * math.pi, "rad/s", doc="angular frequency omega", positive=True
    )
    phase_shift: float = setting(
        math.pi / 4,
        "rad",
        doc="phase shift delta between joints",
        minimum=-MAX_ANGLE,  # beyond, floats are too far apart to hold an angle
        maximum=MAX_ANGLE,
    )
    offset: float = setting(
        0.0, "rad", doc="joint offset gamma", minimum=-MAX_ANGLE, maximum=MAX_ANGLE
    )


@dataclass(frozen=True)
class SimulationConfig:
    """``simulation.*``: how the plant is integrated and what the metrics leave out.

    Attributes
    ----------
    integrator : str
        Plant integrator (adaptive: compiled Dormand-Prince 5(4) with error control; rk4:
        compiled fixed step; solve_ivp: DOP853 for verification); default ``"adaptive"``.
    substeps : int
        RK4 steps per sample period (rk4 only); default 1.
    rtol : float or None
        Relative local error tolerance (adaptive: 1e-8, solve_ivp: 1e-10); unset by default.
    atol : float or None
        Absolute local error tolerance (adaptive: 1e-10, solve_ivp: 1e-12) [SI]; unset by
        default.
    torque_limit : float or None
        Actuator saturation [N m]; unset by default.
    torque_rate_limit : float or None
        Largest rate of change of each actuator's torque [N m/s]; unset by default.
    actuator_delay : float
        Actuator transport delay (a multiple of sample_time) [s]; default 0.
    transient : float
        Left out of the tracking metrics [s]; default 2.
    """

    integrator: str = setting(
        "adaptive",
        "-",
        doc="plant integrator (adaptive: compiled Dormand-Prince 5(4) with error control; "
        "rk4: compiled fixed step; solve_ivp: DOP853 for verification)",
        choices=("adaptive", "rk4", "solve_ivp"),
    )
    substeps: int = setting(1, "-", doc="RK4 steps per sample period (rk4 only)", minimum=1)
    rtol: float | None = setting(
        None,
        "-",
        doc="relative local error tolerance (adaptive: 1e-8, solve_ivp: 1e-10)",
        minimum=EPSILON,  # below machine precision it cannot be met
        maximum=1.0,  # above 1 any step passes
    )
    atol: float | None = setting(
        None,
        "SI",
        doc="absolute local error tolerance (adaptive: 1e-10, solve_ivp: 1e-12)",
        positive=True,
    )
    torque_limit: float | None = setting(None, "N m", doc="actuator saturation", positive=True)
    torque_rate_limit: float | None = setting(
        None, "N m/s", doc="largest rate of change of each actuator's torque", positive=True
    )
    actuator_delay: float = setting(
        0.0, "s", doc="actuator transport delay (a multiple of sample_time)", minimum=0.0
    )
    transient: float = setting(2.0, "s", doc="left out of the tracking metrics", minimum=0.0)


@dataclass(frozen=True)
class PlantConfig:
    """``plant.*``: how the simulated plant departs from the design robot.

    Attributes
    ----------
    drag_scale : float
        Plant drag / design drag (c_t, c_n, c_t2, c_n2, lambda2, lambda3); default 1.
    added_mass_scale : float
        Plant added mass / design added mass (mu_t, mu_n, lambda1); default 1.
    normal_drag_oscillation : float
        Relative amplitude a of c_n(t) = c_n (1 + a sin 2 pi f t); default 0.
    normal_drag_oscillation_frequency_hz : float
        Frequency f of the normal-drag oscillation [Hz]; default 0.1.
    actuator_efficiency : tuple of float or None
        Fraction (0, 1] of the commanded torque each joint delivers; unset by default.
    """

    drag_scale: float = setting(
        1.0,
        "-",
        doc=f"plant drag / design drag ({', '.join(coefficient_names(family='drag'))})",
        positive=True,
        maximum=MAX_SCALE,  # the scaled coefficients stay finite
    )
    added_mass_scale: float = setting(
        1.0,
        "-",
        doc="plant added mass / design added mass "
        f"({', '.join(coefficient_names(family='added_mass'))})",
        positive=True,
        maximum=MAX_SCALE,
    )
    normal_drag_oscillation: float = setting(
        0.0,
        "-",
        doc="relative amplitude a of c_n(t) = c_n (1 + a sin 2 pi f t)",
        minimum=0.0,
        maximum=0.99,
    )
    normal_drag_oscillation_frequency_hz: float = setting(
        0.1, "Hz", doc="frequency f of the normal-drag oscillation", positive=True
    )
    actuator_efficiency: tuple[float, ...] | None = setting(
        None, "-", doc="fraction (0, 1] of the commanded torque each joint delivers"
    )


@dataclass(frozen=True)
class SensorConfig:
    """``sensor.*``: white noise on the joint readings the controller sees.

    Attributes
    ----------
    joint_angle_noise : float
        Std of the joint-angle readings [rad]; default 0.
    joint_rate_noise : float
        Std of the joint-rate readings [rad/s]; default 0.
    joint_angle_resolution : float or None
        Encoder resolution of the joint angles (unset: exact) [rad]; unset by default.
    joint_rate_resolution : float or None
        Resolution of the joint-rate readings (unset: exact) [rad/s]; unset by default.
    """

    joint_angle_noise: float = setting(
        0.0, "rad", doc="std of the joint-angle readings", minimum=0.0, maximum=MAX_ANGLE
    )
    joint_rate_noise: float = setting(
        0.0, "rad/s", doc="std of the joint-rate readings", minimum=0.0, maximum=MAX_ANGLE
    )
    joint_angle_resolution: float | None = setting(
        None,
        "rad",
        doc="encoder resolution of the joint angles (unset: exact)",
        minimum=MIN_RESOLUTION,  # finer, a reading / resolution overflows
        maximum=MAX_ANGLE,
    )
    joint_rate_resolution: float | None = setting(
        None,
        "rad/s",
        doc="resolution of the joint-rate readings (unset: exact)",
        minimum=MIN_RESOLUTION,
        maximum=MAX_ANGLE,
    )


@dataclass(frozen=True)
class InitialConfig:
    """``initial.*``: the initial state (a straight robot).

    Attributes
    ----------
    heading : float
        Initial heading (all links at this angle) [rad]; default 0.
    position : tuple of float
        Initial CM position [m]; default (0, 0).
    velocity : tuple of float
        Initial CM velocity [m/s]; default (0, 0).
    """

    heading: float = setting(
        0.0,
        "rad",
        doc="initial heading (all links at this angle)",
        minimum=-MAX_ANGLE,
        maximum=MAX_ANGLE,
    )
    position: tuple[float, ...] = setting((0.0, 0.0), "m", doc="initial CM position", size=2)
    velocity: tuple[float, ...] = setting((0.0, 0.0), "m/s", doc="initial CM velocity", size=2)


@dataclass(frozen=True)
class DisturbanceConfig:
    """``disturbance.*``: the plant disturbance (kinds in the registry).

    Attributes
    ----------
    kind : str
        Plant disturbance: none, or the paper's Sec. 4.1 Case 1/2/3 noise on the joints;
        default ``"none"``.
    """

    kind: str = setting(
        "none",
        "-",
        doc="plant disturbance: none, or the paper's Sec. 4.1 Case 1/2/3 noise on the joints",
    )


@dataclass(frozen=True)
class DesignConfig:
    """``design.*``: the simplified design model every model-based controller uses.

    Attributes
    ----------
    v_ref : float
        Forward speed of the simplified design model [m/s]; default 0.2.
    """

    v_ref: float = setting(
        0.2, "m/s", doc="forward speed of the simplified design model", minimum=0.0
    )
