"""B robots of one ``uwsnake/Swim-v0`` configuration, stepped together by one compiled call.

:class:`SwimBatch` holds the loop state of each robot (plant state, sample count, actuator
memory, commanded gait) and preallocated outputs (observations, ``info`` facts, torques).
The single environment is a batch of one; the vector environment a batch of ``num_envs``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uwsnake.deprecation import keyword_only_after
from uwsnake.envs.kernel import (
    FACT_CROSS_TRACK,
    FACT_DIVERGED,
    FACT_FOLDED,
    FACT_REWARD_CROSS_TRACK,
    FACT_REWARD_CTRL,
    FACT_REWARD_FORWARD,
    FACT_VX,
    FACT_VY,
    FACTS,
    SET_GAIT,
    SET_SINCOS,
    SET_STEP,
    SET_SUBSTEPS,
    STATE_FACTS,
    all_finite,
    conclude,
    describe,
    step_rows,
    step_rows_threaded,
)
from uwsnake.envs.spaces import GAIT_PHASE_SHIFT, ActionScale
from uwsnake.models.compiled import MAX_LANE_LINKS
from uwsnake.sim import Simulation

__all__ = ["SwimBatch", "checked_actions"]


def checked_actions(actions: Any, shape: tuple[int, ...]) -> np.ndarray:
    """``actions`` as a float64 array of ``shape`` with finite entries, else a ValueError.

    Parameters
    ----------
    actions : array_like
        The agent's action(s).
    shape : tuple of int
        The action space's shape, (k,) or (B, k).

    Returns
    -------
    ndarray
        ``actions`` as float64, of ``shape``.
    """
    try:
        array = np.asarray(actions, dtype=np.float64)
    except (TypeError, ValueError):
        array = None  # not numbers: refused below, naming the action
    if array is None or array.shape != shape or not all_finite(array.reshape(-1, shape[-1])):
        raise ValueError(f"action={actions!r} must be finite numbers of shape {shape}")
    return array


def _state_entries(values: list[float], time: float) -> dict[str, Any]:
    """The state's ``info`` entries from one row of facts."""
    info = dict(zip(FACTS[:STATE_FACTS], values[:STATE_FACTS], strict=True))
    info["time"] = time
    info["diverged"] = values[FACT_DIVERGED] != 0.0
    return info


class SwimBatch:
    """The loop state and step outputs of ``size`` robots of one configuration.

    Parameters
    ----------
    size : int
        Number of robots B.
    simulation : Simulation
        One sample period of the agent's loop (``uwsnake.envs.loop.agent_simulation``): its
        plant, controller (a held torque, or the joint PD whose linear form is used),
        actuators and divergence bound.
    scale : ActionScale
        The action's map to physical units.
    settings : ndarray
        The packed settings of :func:`uwsnake.envs.kernel.pack_settings`.
    observation_size : int
        Length of one observation.

    Attributes
    ----------
    states : ndarray, shape (B, 2n + 4)
        Plant states.
    obs : ndarray, shape (B, m)
        Observations of the last reset or step (overwritten by the next).
    facts : ndarray, shape (B, len(FACTS))
        ``info`` values of the last reset or step, columns :data:`~uwsnake.envs.kernel.FACTS`.
    torque : ndarray, shape (B, n - 1)
        Torques [N m] of the last sample of the last step.
    physical : ndarray, shape (B, 3)
        The last gait action's physical value (A [rad], f [Hz], gamma [rad]; gait only).
    threads : int
        Threads that step the batch, each a group of whole lane blocks (``LANES`` = 16 robots;
        :func:`~uwsnake.envs.kernel.step_rows_threaded`); default 1, the calling thread alone.
        It changes no number.
    """

    def __init__(
        self,
        size: int,
        simulation: Simulation,
        *,
        scale: ActionScale,
        settings: np.ndarray,
        observation_size: int,
    ) -> None:
        model = simulation.model
        k = model.n_links - 1
        stage = simulation.actuator_state()
        self.size, self.scale, self.settings = size, scale, settings
        self.gait = settings[SET_GAIT] != 0.0
        self._step = settings[SET_STEP]
        samples = int(settings[SET_SUBSTEPS]) if self.gait else 0
        self._offsets = np.arange(samples)
        self.states = np.zeros((size, model.state_size))
        self.counts = np.zeros(size, dtype=np.int64)
        self.torque = np.zeros((size, k))
        self.obs = np.zeros((size, observation_size))
        self.facts = np.zeros((size, len(FACTS)))
        self.physical = np.zeros((size, 3))
        self._memory = (np.zeros((size, k)), np.zeros((size, stage.delay_samples, k)))
        self._angles = np.zeros((size, samples, k))
        self._rates = np.zeros((size, samples, k))
        gain = np.zeros((k, 0))
        if self.gait:
            form = simulation.controller.linear_form()
            if form is None:  # agent_simulation's JointPD has one
                raise ValueError(
                    f"simulation.controller={simulation.controller!r} has no linear form; "
                    "valid: the gait agent's JointPD (uwsnake.envs.loop.agent_simulation)"
                )
            gain = form.D
        self._shared = (
            scale.centre,
            scale.half_range,
            stage.limit,
            stage.rate_step,
            stage.efficiency,
            np.ascontiguousarray(gain),
            self._angles,
            self._rates,
            model.coefficient_vector,
            model.geometry,
        )
        # each robot's CommandedUndulation as arrays over the robots: phase psi_k [rad] at
        # the command time t_k [s] of the current frequency omega_k [rad/s] (gait only)
        self._phases = np.arange(k) * GAIT_PHASE_SHIFT
        self._gait_phase, self._gait_since, self._gait_frequency = np.zeros((3, size))
        self._everyone = np.ones(size, dtype=bool)
        self.threads = 1
        lanes = size > 1 or settings[SET_SINCOS] != 0.0  # as step_rows chooses
        self._lanes = lanes and model.n_links <= MAX_LANE_LINKS

    def reset_rows(
        self, rows: Sequence[int] | NDArray[np.intp], states: NDArray[np.float64]
    ) -> None:
        """Start the robots ``rows`` (indices) at ``states``: actuators at rest, gait still.

        Parameters
        ----------
        rows : ndarray of int
            The robots to reset.
        states : ndarray, shape (len(rows), 2n + 4)
            Their initial plant states.
        """
        previous, queue = self._memory
        for row, state in zip(rows, states, strict=True):
            self.states[row] = state
            self.counts[row] = 0
            previous[row] = 0.0
            queue[row] = 0.0
            self.torque[row] = 0.0
            self.facts[row] = 0.0
            self._gait_phase[row] = self._gait_since[row] = self._gait_frequency[row] = 0.0
            describe(self.states[row], self.settings, self.obs[row], self.facts[row])

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> None:
        """One control period of the ``active`` rows (all by default) under checked actions.

        Parameters
        ----------
        actions : ndarray, shape (B, k)
            The actions (:func:`checked_actions`).
        active : ndarray of bool, shape (B,), optional
            The rows to step; default all.
        """
        active = self._everyone if active is None else active
        if self.gait:
            self._command(actions, active)
        arguments = (
            actions,
            active,
            self.states,
            self.counts,
            self.torque,
            self._memory,
            self._shared,
            self.settings,
            self.obs,
            self.facts,
        )
        if self.threads > 1 and self._lanes:
            step_rows_threaded(*arguments, self.threads)
        else:
            step_rows(*arguments)

    def _command(self, actions: np.ndarray, active: np.ndarray) -> None:
        """Command the active rows' gaits and tabulate them at the step's samples.

        :class:`~uwsnake.references.commanded.CommandedUndulation`'s ``command`` and call for
        every row at once, in its order of operations (so its bits: tests/envs/): the phase
        stays continuous, ``psi(t) = psi_k + omega_k (t - t_k)``, and joint i follows
        ``A sin(psi + i delta) + gamma`` (Kelasidi et al. 2014, lateral undulation).
        """
        active_rows = np.flatnonzero(active)
        rows: slice | NDArray[np.intp] = active_rows
        if len(active_rows) == self.size:
            rows = slice(None)  # every row: views, no copies
        physical = self.scale.physical(actions[rows])
        self.physical[rows] = physical
        amplitude, frequency_hz, offset = physical.T[:, :, None, None]
        omega = 2.0 * math.pi * frequency_hz  # the action's f [Hz] to rad/s
        counts = self.counts[rows]
        now = counts * self._step
        phase, since = self._gait_phase[rows], self._gait_since[rows]
        previous = self._gait_frequency[rows]
        changed = omega[:, 0, 0] != previous  # keep the phase continuous at the command time
        if changed.any():
            phase[changed] += previous[changed] * (now[changed] - since[changed])
            since[changed] = now[changed]
            previous[changed] = omega[changed, 0, 0]
        if not isinstance(rows, slice):  # fancy indexing copied them
            self._gait_phase[rows], self._gait_since[rows] = phase, since
            self._gait_frequency[rows] = previous
        times = ((counts[:, None] + self._offsets) * self._step)[:, :, None]
        omega = previous[:, None, None]
        angle = phase[:, None, None] + omega * (times - since[:, None, None]) + self._phases
        self._angles[rows] = amplitude * np.sin(angle) + offset
        self._rates[rows] = amplitude * omega * np.cos(angle)

    @keyword_only_after  # torque, effort, diverged positional until the next release
    def conclude(
        self,
        row: int,
        state: NDArray[np.float64],
        *,
        torque: NDArray[np.float64],
        effort: float,
        diverged: bool,
    ) -> bool:
        """Record a step of row ``row`` stepped elsewhere (the Python path); True if it ended.

        Parameters
        ----------
        row : int
            The robot.
        state : ndarray, shape (2n + 4,)
            Its state at the step's end.
        torque : ndarray, shape (n - 1,)
            Keyword-only. Its last torque [N m].
        effort : float
            Keyword-only. Mean ``sum(u^2)`` of the step's samples [(N m)^2].
        diverged : bool
            Keyword-only. Whether the plant diverged (then the state stays as it was).

        Returns
        -------
        bool
            Whether the episode ended (diverged or joint limit exceeded).
        """
        before = self.states[row].copy()
        self.states[row] = before if diverged else state
        self.torque[row] = torque
        return conclude(
            before,
            self.states[row],
            effort,
            diverged,
            self.settings,
            self.obs[row],
            self.facts[row],
        )

    def state_info(self, row: int, time: float) -> dict[str, Any]:
        """The ``info`` of a reset: position, speeds, heading, time, diverged (False).

        Parameters
        ----------
        row : int
            The robot.
        time : float
            Its time [s].

        Returns
        -------
        dict
            The entries by name.
        """
        return _state_entries(self.facts[row].tolist(), time)

    def step_info(self, row: int, time: float, *, path: bool) -> dict[str, Any]:
        """The ``info`` of a step (SwimEnv's Rewards lists the entries).

        Parameters
        ----------
        row : int
            The robot.
        time : float
            Its time [s].
        path : bool
            Keyword-only. Add the path-following entries.

        Returns
        -------
        dict
            The entries by name.
        """
        values = self.facts[row].tolist()
        info = _state_entries(values, time)
        info["joint_limit_exceeded"] = values[FACT_FOLDED] != 0.0
        info["x_velocity"] = values[FACT_VX]
        info["y_velocity"] = values[FACT_VY]
        info["torque"] = self.torque[row].copy()
        info["reward_forward"] = values[FACT_REWARD_FORWARD]
        info["reward_ctrl"] = values[FACT_REWARD_CTRL]
        if path:
            info["cross_track_error"] = values[FACT_CROSS_TRACK]
            info["reward_cross_track"] = values[FACT_REWARD_CROSS_TRACK]
        if self.gait:
            info["gait"] = tuple(self.physical[row].tolist())
        return info
