"""What the agent of ``uwsnake/Swim-v0`` sees and does: action scale, bounds, starting state.

The observation itself is computed by the compiled step (:func:`uwsnake.envs.kernel.describe`).

The default torque limit 0.5 N m is about 6 times the peak torque (0.086 N m, 0.039 N m RMS)
the package's PD baseline (:class:`uwsnake.control.JointPD`) needs to track the paper's gait
A = pi/8, omega = 0.3 pi rad/s, and 1.6 times its peak (0.31 N m, 0.13 N m RMS) for the faster
gait A = pi/10, omega = pi rad/s of the paper's Figs. 3-6. At A = pi/8 the PD's peak torque
reaches the limit near f = 0.65 Hz (0.44 N m at 0.6 Hz, 0.53 N m at 0.7 Hz; forward speed
0.10 m/s at 0.15 Hz, 0.34 m/s at 0.6 Hz).

The model has no joint limits. Under random torques at the default limit, joints pass pi/2
within 2 to 6 steps and wind up several turns within 20 s (measured); the observation wraps
the joint angles, which keeps it the true geometry, and the gait action stays within about
1.2 rad. ``joint_limit`` (e.g. pi/2, the range of typical snake robot joints) ends such
episodes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Integral

import numpy as np

from uwsnake.deprecation import keyword_only_after
from uwsnake.models.chain import chain_matrices
from uwsnake.models.compiled import MAX_LANE_LINKS, SINCOS_MODES
from uwsnake.models.layout import StateLayout
from uwsnake.params import SnakeParams
from uwsnake.sim.integration import DEFAULT_MAX_RATE
from uwsnake.validation import check_real

__all__ = [
    "ACTION_TYPES",
    "ActionScale",
    "GAIT_AMPLITUDE_MAX",
    "GAIT_FREQUENCY_MAX_HZ",
    "GAIT_OFFSET_MAX",
    "GAIT_PHASE_SHIFT",
    "JOINT_NOISE_FRACTION",
    "MAX_SAMPLE_TIME",
    "MAX_PHYSICS_STEP",
    "MAX_RATE",
    "POSITION_BOUND",
    "episode_options",
    "step_options",
    "initial_state",
    "observation_bound",
    "physics_substeps",
    "plant_params",
]

#: Action types: joint torques, or the parameters of a PD-tracked lateral undulation gait.
ACTION_TYPES = ("torque", "gait")
#: Largest RK4 step [s] (the step at which the simulator and the PD gains are designed).
MAX_PHYSICS_STEP = 0.01
#: Largest control period [s] (keeps ``metadata["render_fps"]`` >= 1).
MAX_SAMPLE_TIME = 1.0
#: Upper bound of the gait amplitude A [rad].
GAIT_AMPLITUDE_MAX = math.pi / 4
#: Upper bound of the gait frequency f [Hz] (omega = 2 pi f <= 2 pi rad/s).
GAIT_FREQUENCY_MAX_HZ = 1.0
#: Bound of the gait offset ``|gamma|`` [rad].
GAIT_OFFSET_MAX = math.pi / 8
#: Phase shift between consecutive joints of the gait [rad] (the paper's beta_ref, Sec. 4).
GAIT_PHASE_SHIFT = math.pi / 4
#: Initial joint-angle noise as a fraction of ``reset_noise_scale``.
JOINT_NOISE_FRACTION = 0.1
#: Divergence bound on every link rate [rad/s] and CM velocity component [m/s] (as simulate).
MAX_RATE = DEFAULT_MAX_RATE
#: Bound of the CM position entries of the observation [m] (the observation is clipped there).
POSITION_BOUND = 1e4


def plant_params(params: SnakeParams | None, current) -> SnakeParams:
    """The env's robot: ``params`` (the paper's by default) with ``current`` (V_x, V_y) [m/s].

    Parameters
    ----------
    params : SnakeParams or None
        The robot (``None``: the paper's).
    current : tuple of float or None
        The ocean current (V_x, V_y) [m/s] (``None``: that of ``params``).

    Returns
    -------
    SnakeParams
        The robot with the current.
    """
    if params is None:
        params = SnakeParams()
    if not isinstance(params, SnakeParams):
        raise ValueError(f"params={params!r} is not a SnakeParams")
    if current is None:
        return params
    try:
        return params.replace(current=current)
    except ValueError as error:
        raise ValueError(
            f"current={current!r} is invalid ({error}); give (V_x, V_y) in m/s"
        ) from None


def episode_options(
    reset_noise_scale: float, joint_limit: float | None, *, include_position: bool
) -> tuple[float, float | None, bool]:
    """Validated initial-heading bound [rad], joint limit [rad] or None, position flag.

    Parameters
    ----------
    reset_noise_scale : float
        Bound of the initial heading [rad] (>= 0).
    joint_limit : float or None
        Bound of the joint angles that ends an episode [rad].
    include_position : bool
        Keyword-only. Whether the observation holds the CM position.

    Returns
    -------
    tuple
        ``(reset_noise_scale, joint_limit, include_position)`` as float, float or None, bool.
    """
    scale = check_real(
        "reset_noise_scale", reset_noise_scale, minimum=0.0, maximum=math.pi, unit="rad"
    )
    if joint_limit is not None:
        joint_limit = check_real(
            "joint_limit", joint_limit, positive=True, maximum=math.pi, unit="rad"
        )
    if not isinstance(include_position, bool | np.bool_):
        raise ValueError(f"include_position={include_position!r}; valid: True or False")
    return scale, joint_limit, bool(include_position)


def step_options(compiled: bool, sincos: str, *, n_links: int) -> tuple[bool, str]:
    """Validated choice of stepping path and of the plant's sines and cosines.

    Parameters
    ----------
    compiled : bool
        Step by the compiled kernel (True) or by :class:`uwsnake.sim.SampledLoop`.
    sincos : str
        A key of ``uwsnake.models.compiled.SINCOS_MODES``: ``"libm"`` (the C library's) or
        ``"polynomial"`` (the lanes' vectorised polynomial: compiled only, at most
        ``MAX_LANE_LINKS`` links).
    n_links : int
        Keyword-only. The robot's number of links n.

    Returns
    -------
    tuple
        ``(compiled, sincos)`` as bool, str.
    """
    if not isinstance(compiled, bool | np.bool_):
        raise ValueError(f"compiled={compiled!r}; valid: True or False")
    if not isinstance(sincos, str) or sincos not in SINCOS_MODES:
        raise ValueError(f"sincos={sincos!r}; valid: {sorted(SINCOS_MODES)}")
    if SINCOS_MODES[sincos] != SINCOS_MODES["libm"] and not compiled:
        raise ValueError(f"sincos={sincos!r} with compiled=False; valid: 'libm' (SampledLoop)")
    if SINCOS_MODES[sincos] != SINCOS_MODES["libm"] and n_links > MAX_LANE_LINKS:
        raise ValueError(
            f"sincos={sincos!r} with n_links={n_links}; valid: 'libm', or at most "
            f"{MAX_LANE_LINKS} links (the vector lanes)"
        )
    return bool(compiled), sincos


def physics_substeps(sample_time: float, substeps: int | None) -> int:
    """RK4 steps per control period: the fewest with a step <= MAX_PHYSICS_STEP by default.

    Parameters
    ----------
    sample_time : float
        The control period [s].
    substeps : int or None
        RK4 steps per period (``None``: the fewest with a step <= MAX_PHYSICS_STEP).

    Returns
    -------
    int
        The validated number of steps.
    """
    minimum = max(1, math.ceil(sample_time / MAX_PHYSICS_STEP - 1e-9))
    if substeps is None:
        return minimum
    if isinstance(substeps, bool) or not isinstance(substeps, Integral) or substeps < minimum:
        raise ValueError(
            f"substeps={substeps!r}; valid: an int >= {minimum}, so that the RK4 step "
            f"sample_time / substeps <= {MAX_PHYSICS_STEP} s"
        )
    return int(substeps)


@dataclass(frozen=True)
class ActionScale:
    """The affine map from the agent's action ``a`` in [-1, 1] to physical units.

    ``physical = centre + half_range * clip(a, -1, 1)``: -1 is the lower bound, 1 the upper
    and 0 the middle of the range (a torque action is exactly ``torque_limit * a``).

    Parameters
    ----------
    centre, half_range : ndarray
        Middle and half width of each entry's physical range (``half_range > 0``).
    """

    centre: np.ndarray
    half_range: np.ndarray

    @classmethod
    @keyword_only_after
    def for_action(cls, action_type: str, n_links: int, *, torque_limit: float) -> ActionScale:
        """Joint torques [N m] in +-torque_limit, or (A [rad], f [Hz], gamma [rad]).

        Parameters
        ----------
        action_type : {'torque', 'gait'}
            The env's action type.
        n_links : int
            Number of links n.
        torque_limit : float
            Keyword-only. The joint torque bound [N m] (torque actions).
        """
        if action_type == "torque":
            return cls(np.zeros(n_links - 1), np.full(n_links - 1, torque_limit))
        half = np.array([GAIT_AMPLITUDE_MAX / 2, GAIT_FREQUENCY_MAX_HZ / 2, GAIT_OFFSET_MAX])
        return cls(np.array([half[0], half[1], 0.0]), half)

    @property
    def low(self) -> np.ndarray:
        """Physical value of the action -1."""
        return self.centre - self.half_range

    @property
    def high(self) -> np.ndarray:
        """Physical value of the action 1."""
        return self.centre + self.half_range

    def physical(self, action: np.ndarray) -> np.ndarray:
        """The physical value of ``action`` (clipped to [-1, 1] first).

        Parameters
        ----------
        action : ndarray, shape (k,)
            The agent's action, normalised.

        Returns
        -------
        ndarray, shape (k,)
            ``centre + half_range * clip(action, -1, 1)``: torques [N m] or a gait's
            (A [rad], f [Hz], gamma [rad]).
        """
        unit = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        return self.centre + self.half_range * unit

    def normalised(self, physical: np.ndarray) -> np.ndarray:
        """The action whose physical value is ``physical`` (the inverse of :meth:`physical`).

        Parameters
        ----------
        physical : ndarray, shape (k,)
            A value in physical units.

        Returns
        -------
        ndarray, shape (k,)
            ``(physical - centre) / half_range`` (not clipped).
        """
        return (np.asarray(physical, dtype=np.float64) - self.centre) / self.half_range


def observation_bound(n_links: int, *, include_position: bool) -> np.ndarray:
    """Symmetric bound of every observation entry (the Box's ``high``).

    Parameters
    ----------
    n_links : int
        Number of links n.
    include_position : bool
        Keyword-only. Whether the observation holds the CM position.

    Returns
    -------
    ndarray, shape (m,)
        The bound of each entry, in the observation's order.
    """
    speed = math.sqrt(2.0) * MAX_RATE
    return np.concatenate(
        [
            np.full(n_links - 1, math.pi),
            np.full(n_links - 1, 2.0 * MAX_RATE),
            [math.pi, MAX_RATE, speed, speed],
            [POSITION_BOUND, POSITION_BOUND] if include_position else [],
        ]
    )


@keyword_only_after
def initial_state(rng: np.random.Generator, n_links: int, *, scale: float) -> np.ndarray:
    """A straight robot at rest at the origin (SwimEnv's Starting State), drawn from ``rng``.

    Heading uniform in ``[-scale, scale]`` rad, joint angles uniform in ``[-f scale, f scale]``
    with ``f = JOINT_NOISE_FRACTION``, lifted to link angles by ``theta = T phi + e varphi``.

    Parameters
    ----------
    rng : numpy.random.Generator
        The episode's generator.
    n_links : int
        Number of links n.
    scale : float
        Keyword-only. The heading bound [rad].

    Returns
    -------
    ndarray, shape (2n + 4,)
        The initial plant state.
    """
    heading = rng.uniform(-scale, scale)
    joints = rng.uniform(-JOINT_NOISE_FRACTION * scale, JOINT_NOISE_FRACTION * scale, n_links - 1)
    layout = StateLayout(n_links)
    state = np.zeros(layout.size)
    state[layout.link_angles] = chain_matrices(n_links).T @ joints + heading
    return state
