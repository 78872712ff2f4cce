"""``uwsnake/Swim-v0``: a Gymnasium environment of the full nonlinear underwater snake model."""

from __future__ import annotations

import dataclasses
from collections import deque
from typing import TYPE_CHECKING, Any

import gymnasium
import numpy as np
from gymnasium import spaces

from uwsnake.deprecation import keyword_only_after
from uwsnake.envs.batch import SwimBatch, checked_actions
from uwsnake.envs.kernel import FACT_REWARD, pack_settings
from uwsnake.envs.loop import agent_simulation, python_step
from uwsnake.envs.rewards import (
    CROSS_TRACK_WEIGHT,
    CTRL_COST_WEIGHT,
    FORWARD_REWARD_WEIGHT,
    Reward,
)
from uwsnake.envs.spaces import (
    ACTION_TYPES,
    MAX_SAMPLE_TIME,
    ActionScale,
    episode_options,
    initial_state,
    observation_bound,
    physics_substeps,
    plant_params,
    step_options,
)
from uwsnake.models.full import FullModel
from uwsnake.params import SnakeParams
from uwsnake.sim import SampledLoop
from uwsnake.validation import check_integer, check_real

if TYPE_CHECKING:
    from uwsnake.envs.render import SwimRenderer

__all__ = ["SwimEnv"]

TRAIL_LENGTH = 4000  #: Number of CM positions kept for the rendered trail.


class SwimEnv(gymnasium.Env):
    r"""Swim a planar underwater snake robot forward, or along a straight path.

    ## Description

    The robot is the n-link planar underwater snake of the paper (Sec. 2 and App. A), simulated
    with the full nonlinear model of :class:`uwsnake.models.FullModel`: n identical links of
    length 2l joined by n - 1 actuated revolute joints, linear and quadratic fluid drag, added
    mass and added inertia (Kelasidi et al. 2014), and an optional constant ocean current.
    Link 1 is the tail, link n the head; ``theta_i`` is the absolute angle of link i and
    ``phi_i = theta_i - theta_{i+1}`` the angle of joint i. The default robot is the paper's
    (n = 9, 2l = 0.125 m, 0.75 kg per link, body length 1.125 m). Like Gymnasium's Swimmer, the
    robot moves by pushing against the fluid; the goal is to swim as fast as possible along the
    target direction (``reward_type="forward"``), or to follow the straight line through the
    origin along that direction (``reward_type="path"``).

    One environment step is one control period ``dt = sample_time`` (default 0.05 s, 20 Hz):
    the action is held while the model is integrated with ``substeps`` classical RK4 steps of
    ``dt / substeps`` <= 0.01 s by the compiled kernel that :func:`uwsnake.simulate` uses (or,
    with ``compiled=False``, by :class:`uwsnake.sim.SampledLoop`): the simulator's plant.

    ## Action Space

    ``Box(-1, 1, (k,), float32)`` in both action types (actions outside are clipped); the
    environment scales the action ``a`` to physical units and reports them in ``info``.

    ``action_type="torque"`` (default, k = n - 1): the joint torques held over the period,
    ``u = torque_limit * a``, in ``info["torque"]`` [N m] (default: :mod:`uwsnake.envs.spaces`):

    | Num       | Action                                   | Min | Max | Physical value [N m] |
    |-----------|------------------------------------------|-----|-----|----------------------|
    | 0 .. n-2  | torque u_{i+1} of joint i + 1 (tail      | -1  | 1   | torque_limit * a_i   |
    |           | first): +u on link i + 1, -u on link i+2 |     |     |                      |

    ``action_type="gait"`` (k = 3): the parameters of the lateral undulation
    ``phi_ref,i = A sin(psi + (i - 1) pi/4) + gamma``
    (:class:`uwsnake.references.commanded.CommandedUndulation`) with phase
    ``dpsi/dt = 2 pi f``, in ``info["gait"] = (A [rad], f [Hz], gamma [rad])``. An internal
    :class:`uwsnake.control.JointPD` (default gains) tracks it at every RK4 step (the rate
    its gains are designed for); its torques are saturated at ``torque_limit``
    (``info["torque"]``: those of the last RK4 step). The phase is integrated, so it is
    continuous when the frequency changes; it starts at 0 on reset.

    | Num | Action                                 | Min | Max | Physical value     | Unit |
    |-----|----------------------------------------|-----|-----|--------------------|------|
    | 0   | amplitude A in [0, pi/4]               | -1  | 1   | A = (1 + a_0) pi/8 | rad  |
    | 1   | frequency f in [0, 1] (omega = 2 pi f) | -1  | 1   | f = (1 + a_1) / 2  | Hz   |
    | 2   | joint offset gamma (turns the robot)   | -1  | 1   | gamma = a_2 pi/8   | rad  |

    The action 0 is the middle gait A = pi/8, f = 0.5 Hz, gamma = 0; (-1, -1, 0) holds the
    robot straight; the paper's gait A = pi/8, f = 0.15 Hz is (0, -0.7, 0).
    :meth:`normalised_action` maps physical values to actions, :meth:`physical_action` back.

    ## Observation Space

    ``Box(low, high, (2n + 2,), float64)`` (``(2n + 4,)`` with ``include_position=True``),
    finite bounds that hold by construction (rates are bounded by the divergence check):

    | Num          | Observation                                       | Min   | Max  | Unit  |
    |--------------|---------------------------------------------------|-------|------|-------|
    | 0 .. n-2     | joint angles phi_1 .. phi_{n-1}, wrapped          | -pi   | pi   | rad   |
    | n-1 .. 2n-3  | joint rates dphi_1 .. dphi_{n-1}                  | -2000 | 2000 | rad/s |
    | 2n-2         | heading varphi = mean(theta), wrapped             | -pi   | pi   | rad   |
    | 2n-1         | heading rate dvarphi                              | -1000 | 1000 | rad/s |
    | 2n           | forward speed: CM velocity along the heading      | -1414 | 1414 | m/s   |
    | 2n+1         | lateral speed: CM velocity 90 deg left of heading | -1414 | 1414 | m/s   |
    | 2n+2, 2n+3   | CM position p_x, p_y (``include_position`` only)  | -1e4  | 1e4  | m     |

    Angles are wrapped to [-pi, pi). The body-frame velocity is the CM velocity ``dp``
    rotated by ``-varphi``. The CM position is always in ``info`` (unclipped).

    ## Rewards

    With ``d = (cos target_heading, sin target_heading)``, ``dp_step`` the displacement of
    the CM over the step and ``u`` the applied joint torques (in gait mode the mean of
    ``sum(u^2)`` over the RK4 steps):

    - ``reward_forward = forward_reward_weight * (d . dp_step) / dt`` (speed along ``d``);
    - ``reward_ctrl = -ctrl_cost_weight * sum(u^2)``;
    - ``reward_type="path"`` only: ``reward_cross_track = -cross_track_weight * |e|`` with
      ``e`` the signed distance [m] of the CM from the line through the origin along ``d``
      (left positive; ``e = p_y`` for the default ``target_heading=0``, the line y = 0).

    The reward is the sum of the ``info["reward_*"]`` terms: ``reward_forward + reward_ctrl``
    (forward) or ``reward_forward + reward_cross_track + reward_ctrl`` (path; the forward term
    is then the along-track progress rate). Default weights (:mod:`uwsnake.envs.rewards` says
    why): 1 (m/s) per m/s; 0.01 (m/s)/(N m)^2 (the paper's gait nets 0.102 per step);
    1 (m/s)/m (0.1 m of cross-track error cancels the paper gait's forward reward).

    ``info`` also holds ``torque`` [N m] and ``gait`` (step only; see Action Space),
    ``x_position``, ``y_position``, ``distance_from_origin`` [m], ``x_velocity``,
    ``y_velocity`` (displacement / dt) and ``forward_speed``, ``lateral_speed`` (body frame,
    as observed) [m/s], ``heading`` [rad], ``time`` [s], ``diverged``,
    ``joint_limit_exceeded`` (step only) and, for path, ``cross_track_error`` [m].

    ## Starting State

    A straight robot at rest with its CM at the origin: heading varphi uniform in
    ``[-reset_noise_scale, reset_noise_scale]`` rad and joint angles uniform in
    ``[-0.1 reset_noise_scale, 0.1 reset_noise_scale]`` rad, drawn from ``self.np_random``
    (seeded by ``reset(seed=...)``); all rates zero. Same seed and actions: bit-identical rollouts.

    ## Episode End

    ### Termination
    When the state becomes non-finite or a link rate or CM velocity component exceeds
    1e3 (the divergence bound of :func:`uwsnake.simulate`): ``terminated=True``,
    ``info["diverged"]=True``; the state stays at the start of the diverging step, the
    forward reward is 0 and the control cost is still charged.

    With ``joint_limit`` set: when a joint angle leaves ``[-joint_limit, joint_limit]``:
    ``terminated=True``, ``info["joint_limit_exceeded"]=True`` (the step is kept).

    After a termination, as before the first :meth:`reset`, :meth:`step` raises
    ``gymnasium.error.ResetNeeded`` (Gymnasium's ``Env.step`` needs a reset after an end).

    The model has no joint limits: links may pass through each other (random torques wind
    them up within seconds; :mod:`uwsnake.envs.spaces`). Set ``joint_limit`` (e.g. pi/2) to
    end such episodes, as Gymnasium's locomotion tasks end "unhealthy" ones.

    ### Truncation
    Registered with ``max_episode_steps=1000`` (50 s at the default dt; 7.5 paper gait periods).

    ## Arguments

    See Parameters; e.g. ``gymnasium.make("uwsnake.envs:uwsnake/Swim-v0", action_type="gait")``.

    ## Version History

    - v0: Initial version.

    Parameters
    ----------
    params : SnakeParams, optional
        Robot and fluid parameters; default the paper's robot, ``SnakeParams()``.
    sample_time : float
        Duration dt of one step, the control period [s], in (0, 1]; default 0.05.
    substeps : int, optional
        RK4 steps per control period, such that ``sample_time / substeps <= 0.01`` s;
        default the smallest such number (5 for dt = 0.05 s).
    torque_limit : float
        Joint torque bound [N m], finite and > 0; default 0.5.
    action_type : {"torque", "gait"}
        See Action Space; default ``"torque"``.
    reward_type : {"forward", "path"}
        See Rewards; default ``"forward"``.
    forward_reward_weight : float
        Weight of the forward (along-track) term, >= 0; default 1.
    ctrl_cost_weight : float
        Weight of the torque cost [(m/s)/(N m)^2], >= 0; default 0.01.
    cross_track_weight : float
        Weight of the cross-track term [(m/s)/m], >= 0 (path reward only); default 1.
    target_heading : float
        Direction of the target (forward) or of the path (path) [rad], finite; default 0 (+x).
    reset_noise_scale : float
        Bound of the initial heading [rad], in [0, pi]; default 0.1.
    include_position : bool
        Append the CM position to the observation; default False.
    current : tuple of float, optional
        Ocean current (V_x, V_y) [m/s]; overrides ``params.current``.
    joint_limit : float, optional
        Terminate when ``|phi_i| > joint_limit`` [rad], in (0, pi]; default None (never).
    render_mode : {None, "rgb_array"}
        ``"rgb_array"``: :meth:`render` returns a (height, width, 3) uint8 image.
    width, height : int
        Size of the rendered image [pixels], integers >= 16; default 480 x 480.
    compiled : bool
        Step by the compiled kernel (:mod:`uwsnake.envs.kernel`, default) or by the
        pipeline's :class:`uwsnake.sim.SampledLoop` (False): the same loop, the same results
        to round-off (bit for bit in torque mode), the latter several times slower.
    sincos : {"libm", "polynomial"}
        The plant's sines and cosines: the C library's (default) or a polynomial (compiled
        only): the plant in vector lanes, rounded differently: docs/interop.md.

    Attributes
    ----------
    model : FullModel
        The plant.
    reward : Reward
        The reward's type, direction and weights.
    substeps : int
        RK4 steps per control period.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}
    action_space: spaces.Box
    observation_space: spaces.Box

    @keyword_only_after
    def __init__(
        self,
        params: SnakeParams | None = None,
        sample_time: float = 0.05,
        *,
        substeps: int | None = None,
        torque_limit: float = 0.5,
        action_type: str = "torque",
        reward_type: str = "forward",
        forward_reward_weight: float = FORWARD_REWARD_WEIGHT,
        ctrl_cost_weight: float = CTRL_COST_WEIGHT,
        cross_track_weight: float = CROSS_TRACK_WEIGHT,
        target_heading: float = 0.0,
        reset_noise_scale: float = 0.1,
        include_position: bool = False,
        current: tuple[float, float] | None = None,
        joint_limit: float | None = None,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        compiled: bool = True,
        sincos: str = "libm",
    ) -> None:
        params = plant_params(params, current)
        self.sample_time = check_real(
            "sample_time", sample_time, positive=True, maximum=MAX_SAMPLE_TIME, unit="s"
        )
        self.substeps = physics_substeps(self.sample_time, substeps)
        self.torque_limit = check_real("torque_limit", torque_limit, positive=True, unit="N m")
        if action_type not in ACTION_TYPES:
            raise ValueError(f"action_type={action_type!r}; valid: {ACTION_TYPES}")
        self.action_type = action_type
        self.reward = Reward(
            reward_type,
            target_heading,
            forward_weight=forward_reward_weight,
            ctrl_weight=ctrl_cost_weight,
            cross_track_weight=cross_track_weight,
        )
        self.reset_noise_scale, self.joint_limit, self.include_position = episode_options(
            reset_noise_scale, joint_limit, include_position=include_position
        )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode={render_mode!r}; valid: None or {self.metadata['render_modes']}"
            )
        self.render_mode = render_mode
        self.width = check_integer("width", width, minimum=16)
        self.height = check_integer("height", height, minimum=16)
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.sample_time))}
        self.compiled, self.sincos = step_options(compiled, sincos, n_links=params.n_links)
        self.model = FullModel(params)
        self._h = self.sample_time / self.substeps
        self._layout = self.model.layout
        limit = self.torque_limit
        self._scale = ActionScale.for_action(action_type, params.n_links, torque_limit=limit)
        self.action_space = spaces.Box(-1.0, 1.0, self._scale.centre.shape, dtype=np.float32)
        self._controller, self._gait, self._simulation = agent_simulation(
            self.model,
            action_type,
            sample_time=self.sample_time,
            substeps=self.substeps,
            torque_limit=self.torque_limit,
        )
        self._loop: SampledLoop | None = None  # the Python path's loop (compiled=False)
        high = observation_bound(params.n_links, include_position=self.include_position)
        self.observation_space = spaces.Box(-high, high, dtype=np.float64)
        self._batch = self.new_batch(1)
        self._state = self._batch.states[0]  # a view: the batch steps it in place
        self._steps = 0
        self._ended: str | None = "no episode has started"  # step refuses to run until reset
        self._trail: deque = deque(maxlen=TRAIL_LENGTH)
        self._renderer: SwimRenderer | None = None

    @property
    def dt(self) -> float:
        """Duration of one step, the control period [s]."""
        return self.sample_time

    @property
    def physics_step(self) -> float:
        """RK4 step ``sample_time / substeps`` [s]."""
        return self._h

    @property
    def reward_type(self) -> str:
        """``"forward"`` or ``"path"`` (see Rewards)."""
        return self.reward.reward_type

    @property
    def target_heading(self) -> float:
        """Direction of the target or of the path [rad]."""
        return self.reward.target_heading

    @property
    def state(self) -> np.ndarray:
        """A copy of the full-model state ``[theta, p, dtheta, dp]`` (see FullModel)."""
        return self._state.copy()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode from a straight robot at rest at the origin (see Starting State).

        Parameters
        ----------
        seed : int, optional
            Seed of ``self.np_random``.
        options : dict, optional
            Unused.

        Returns
        -------
        observation : ndarray
            The first observation (see Observation Space).
        info : dict
            State information (see Rewards; no reward terms).
        """
        super().reset(seed=seed)
        state = initial_state(self.np_random, self.model.n_links, scale=self.reset_noise_scale)
        self._batch.reset_rows([0], state[None])
        self._steps, self._ended = 0, None
        if not self.compiled:
            self._gait.reset()
            self._loop = SampledLoop(dataclasses.replace(self._simulation, x0=state), record=False)
        self._trail.clear()
        if self.render_mode is not None:
            self._trail.append(state[self._layout.position].copy())
        return self._batch.obs[0].copy(), self._batch.state_info(0, 0.0)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold the action over one control period and integrate the model.

        Parameters
        ----------
        action : array_like
            In [-1, 1] (clipped): scaled torques (n - 1,) or gait (3,); :meth:`physical_action`.

        Returns
        -------
        observation : ndarray
            The observation at the period's end (see Observation Space).
        reward : float
            The sum of the ``info["reward_*"]`` terms (see Rewards).
        terminated : bool
            True when the simulation diverged or a joint left ``joint_limit`` (Episode End).
        truncated : bool
            Always False (the registered TimeLimit truncates).
        info : dict
            Reward terms and state information (see Rewards).
        """
        if self._ended is not None:
            raise gymnasium.error.ResetNeeded(f"{self._ended}: call reset() before step()")
        action = checked_actions(action, self.action_space.shape)
        batch = self._batch
        if self._loop is None:
            batch.step(action[None])
        else:
            physical = self._scale.physical(action)
            loop, gait, substeps = self._loop, self._gait, self.substeps
            diverged, effort = python_step(
                loop, self._controller, gait=gait, physical=physical, substeps=substeps
            )
            if batch.gait:
                batch.physical[0] = physical
            batch.conclude(0, loop.state, torque=loop.torque, effort=effort, diverged=diverged)
            self._loop.state = self._state.copy()  # the start of a diverging step
        self._steps += 1
        info = batch.step_info(0, self._steps * self.sample_time, path=self.reward_type == "path")
        diverged = info["diverged"]
        if self.render_mode is not None and not diverged:
            self._trail.append(self._state[self._layout.position].copy())
        terminated = diverged or info["joint_limit_exceeded"]
        if terminated:  # Gymnasium's Env.step: the next call must be reset()
            self._ended = f"the episode ended at t = {info['time']:g} s (diverged={diverged})"
        return batch.obs[0].copy(), float(batch.facts[0, FACT_REWARD]), terminated, False, info

    def render(self) -> np.ndarray | None:
        """Return an RGB image (H, W, 3) uint8 of the robot, camera on its CM.

        Returns
        -------
        ndarray or None
            None (with a warning) when ``render_mode`` is None.
        """
        if self.render_mode is None:
            gymnasium.logger.warn(
                "render() was called without a render mode; pass render_mode='rgb_array' "
                'to gymnasium.make("uwsnake.envs:uwsnake/Swim-v0", render_mode="rgb_array")'
            )
            return None
        if self._renderer is None:
            from uwsnake.envs.render import SwimRenderer

            path = self.target_heading if self.reward_type == "path" else None
            size = {"width": self.width, "height": self.height}
            self._renderer = SwimRenderer(self.model, **size, path_heading=path)
        return self._renderer.render(
            self._state, np.array(self._trail), time=self._steps * self.sample_time
        )

    def new_batch(self, size: int) -> SwimBatch:
        """``size`` robots of this configuration, stepped together (the vector env's core).

        Parameters
        ----------
        size : int
            Number of robots B.

        Returns
        -------
        SwimBatch
            Their loop state and step outputs (reset them before stepping).
        """
        return SwimBatch(
            size,
            self._simulation,
            scale=self._scale,
            settings=pack_settings(
                sample_time=self.sample_time,
                substeps=self.substeps,
                joint_limit=self.joint_limit,
                reward=self.reward,
                include_position=self.include_position,
                gait=self.action_type == "gait",
                sincos=self.sincos,
            ),
            observation_size=self.observation_space.shape[0],
        )

    def physical_action(self, action: np.ndarray) -> np.ndarray:
        """Torques [N m] or (A [rad], f [Hz], gamma [rad]) of ``action`` (clipped to +-1).

        Parameters
        ----------
        action : ndarray, shape (k,)
            An action of ``action_space``.

        Returns
        -------
        ndarray, shape (k,)
            Its physical value (see Action Space).
        """
        return self._scale.physical(action)

    def normalised_action(self, physical: np.ndarray) -> np.ndarray:
        """The float32 action of physical torques or gait parameters (inverse of the above).

        Parameters
        ----------
        physical : ndarray, shape (k,)
            Torques [N m] or (A [rad], f [Hz], gamma [rad]).

        Returns
        -------
        ndarray of float32, shape (k,)
            The action (not clipped).
        """
        return self._scale.normalised(physical).astype(np.float32)

    def close(self) -> None:
        """Release the renderer (safe to call twice)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
