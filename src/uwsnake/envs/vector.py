"""``uwsnake/Swim-v0`` vectorised: N robots stepped by one compiled call per step.

``gymnasium.make_vec("uwsnake/Swim-v0", num_envs=N, vectorization_mode="vector_entry_point")``
builds a :class:`SwimVectorEnv`. It behaves as ``gymnasium.make_vec(..., vectorization_mode=
"sync")`` over N :class:`~uwsnake.envs.swim.SwimEnv` (same seeds, actions, observations,
rewards, terminations, truncations and ``info`` entries with their ``_key`` masks), but its
Python cost per step is paid once for the batch, not once per robot.
"""

from __future__ import annotations

from collections.abc import Sequence
from numbers import Integral
from typing import Any

import gymnasium
import numba
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from uwsnake.envs.batch import checked_actions
from uwsnake.envs.kernel import (
    FACT_DIVERGED,
    FACT_FOLDED,
    FACT_REWARD,
    FACTS,
    STATE_FACTS,
)
from uwsnake.envs.spaces import initial_state
from uwsnake.envs.swim import SwimEnv
from uwsnake.validation import check_integer

__all__ = ["SwimVectorEnv"]

#: The numeric ``info`` entries of a step that a reset does not report (``FACTS`` columns).
_STEP_FACTS = ("x_velocity", "y_velocity", "reward_forward", "reward_ctrl")
_PATH_FACTS = ("cross_track_error", "reward_cross_track")


class SwimVectorEnv(VectorEnv):
    """N independent robots of one ``uwsnake/Swim-v0`` configuration.

    Sub-environment ``i`` is ``SwimEnv(**kwargs)`` under Gymnasium's ``TimeLimit``: seeded
    with ``seed + i`` by ``reset(seed=seed)`` (or by ``seed[i]`` from a list), reset from its
    own generator afterwards. ``info`` holds every entry of SwimEnv's ``info`` as an array
    over the robots with its boolean mask ``"_" + key`` (the gait as an (N, 3) array).

    Parameters
    ----------
    num_envs : int
        Number of robots N, >= 1.
    max_episode_steps : int, optional
        Truncate an episode after this many steps (``make_vec`` passes the registered 1000).
    autoreset_mode : gymnasium.vector.AutoresetMode or str
        ``NEXT_STEP`` (default: the step after an episode's end resets that robot, with reward
        0 and no termination), ``SAME_STEP`` (the ending step resets it and reports
        ``final_obs`` and ``final_info``) or ``DISABLED`` (``reset(options={"reset_mask":
        mask})`` resets the chosen robots; stepping an ended one raises ``ResetNeeded``).
    num_threads : int, optional
        Threads that step the robots (default 1): each steps a group of whole lane blocks
        (``uwsnake.models.compiled.LANES`` robots each;
        :func:`~uwsnake.envs.kernel.step_rows_threaded`), on numba's thread pool (at
        most ``NUMBA_NUM_THREADS``, the machine's cores by default). The numbers are the same
        for any value. Each step waits for its slowest thread: more threads pay only on cores
        that nothing else uses (docs/performance.md, "The vector env").
    **kwargs
        The arguments of :class:`~uwsnake.envs.swim.SwimEnv` (validated by it), except
        ``render_mode`` (no rendering; render a single env) and ``compiled`` (always);
        ``sincos="polynomial"`` makes each row bit-identical to a single env with that option
        (docs/interop.md, "Sines and cosines").
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        num_threads: int = 1,
        **kwargs: Any,
    ) -> None:
        self.num_envs = check_integer("num_envs", num_envs, minimum=1)
        self.num_threads = check_integer("num_threads", num_threads, minimum=1)
        if self.num_threads > numba.config.NUMBA_NUM_THREADS:
            raise ValueError(
                f"num_threads={num_threads} is out of range; valid: 1 to numba's "
                f"{numba.config.NUMBA_NUM_THREADS} threads (NUMBA_NUM_THREADS)"
            )
        if max_episode_steps is not None:
            check_integer("max_episode_steps", max_episode_steps, minimum=1)
        self.max_episode_steps = max_episode_steps
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            valid = [m.value for m in AutoresetMode]
            raise ValueError(f"autoreset_mode={autoreset_mode!r}; valid: {valid}") from None
        for name, allowed in (("render_mode", None), ("compiled", True)):
            if kwargs.get(name, allowed) is not allowed:
                raise ValueError(f"{name}={kwargs[name]!r}; valid: {allowed} in the vector env")
        self.prototype = SwimEnv(**kwargs)  # every robot's configuration (validated)
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode
        self.single_action_space = self.prototype.action_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._action_shape = (self.num_envs, *self.prototype.action_space.shape)  # Box's
        self.single_observation_space = self.prototype.observation_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._batch = self.prototype.new_batch(self.num_envs)
        self._batch.threads = self.num_threads
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._started = False
        path = self.prototype.reward_type == "path"
        keys = _STEP_FACTS + (_PATH_FACTS if path else ())
        self._step_rows = tuple((key, FACTS.index(key)) for key in keys)
        self._everyone = np.ones(self.num_envs, dtype=bool)  # never handed out (infos copy)

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every robot, or those of ``options["reset_mask"]``.

        Parameters
        ----------
        seed : int or list, optional
            ``seed + i`` for robot i, or one seed (or None) per robot.
        options : dict, optional
            ``reset_mask``: bool array (N,), the robots to reset.

        Returns
        -------
        observations : ndarray, shape (N, m)
            Each robot's observation (a robot not reset keeps its last).
        infos : dict
            The :class:`~uwsnake.envs.SwimEnv` reset ``info`` entries as arrays of shape
            (N,), each with its ``_``-prefixed mask of the robots reset.
        """
        seeds: Sequence[int | None]
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int | Integral):  # int: Integral at run time, spelt for mypy
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = seed
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed={seeds!r}: give {self.num_envs} seeds, one per robot")
        rows = np.ones(self.num_envs, dtype=bool)
        if options is not None and "reset_mask" in options:
            rows = np.asarray(options["reset_mask"])
            if rows.shape != (self.num_envs,) or rows.dtype != np.bool_ or not rows.any():
                raise ValueError(
                    f"reset_mask={rows!r}; valid: a bool array of shape ({self.num_envs},) "
                    "with at least one True"
                )
        self._reset_rows(rows, seeds)
        self._started = True
        return self._batch.obs.copy(), self._infos(rows, np.zeros_like(rows))

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One control period of every robot (see the autoreset modes).

        Parameters
        ----------
        actions : array_like, shape (N, k)
            One action per robot, finite (clipped to [-1, 1]).

        Returns
        -------
        observations : ndarray, shape (N, m)
            Each robot's observation, as :meth:`uwsnake.envs.SwimEnv.step`'s.
        rewards : ndarray, shape (N,)
            Each robot's reward (0 for one not stepped).
        terminations : ndarray of bool, shape (N,)
            Diverged or past ``joint_limit``.
        truncations : ndarray of bool, shape (N,)
            Reached ``max_episode_steps``.
        infos : dict
            The ``info`` entries as arrays of shape (N, ...) with their masks; with
            ``SAME_STEP`` autoreset also ``final_obs`` and ``final_info`` of the robots that
            ended.
        """
        if not self._started:
            raise gymnasium.error.ResetNeeded("no episode has started: call reset() first")
        actions = checked_actions(actions, self._action_shape)
        mode = self.autoreset_mode
        ended = self._ended
        stepping = self._everyone  # every robot steps (the common case): no new mask
        if np.count_nonzero(ended) and mode == AutoresetMode.NEXT_STEP:
            stepping = ~ended
            self._reset_rows(ended, [None] * self.num_envs)
        elif np.count_nonzero(ended) and mode == AutoresetMode.DISABLED:
            raise gymnasium.error.ResetNeeded(
                f"robots {np.flatnonzero(ended).tolist()} ended their episodes: reset "
                "them with reset(options={'reset_mask': mask}) before step()"
            )
        self._batch.step(actions, stepping)
        facts = self._batch.facts
        self._steps += stepping
        rewards = np.where(stepping, facts[:, FACT_REWARD], 0.0)
        terminated = stepping & ((facts[:, FACT_DIVERGED] != 0) | (facts[:, FACT_FOLDED] != 0))
        truncated = np.zeros(self.num_envs, dtype=bool)
        if self.max_episode_steps is not None:
            truncated = stepping & (self._steps >= self.max_episode_steps)
        self._ended = terminated | truncated
        if mode == AutoresetMode.SAME_STEP and np.count_nonzero(self._ended):
            return self._same_step_reset(rewards, terminated, truncated)
        infos = self._infos(self._everyone, stepping)
        return self._batch.obs.copy(), rewards, terminated, truncated, infos

    def _same_step_reset(
        self,
        rewards: NDArray[np.float64],
        terminated: NDArray[np.bool_],
        truncated: NDArray[np.bool_],
    ) -> tuple[
        NDArray[np.float64],
        NDArray[np.float64],
        NDArray[np.bool_],
        NDArray[np.bool_],
        dict[str, Any],
    ]:
        """SAME_STEP: the ended robots' final observation and info, then their reset."""
        ended = self._ended.copy()
        final_obs = np.full(self.num_envs, None, dtype=object)
        for row in np.flatnonzero(ended):
            final_obs[row] = self._batch.obs[row].copy()
        final_info = self._infos(ended, ended)
        self._reset_rows(ended, [None] * self.num_envs)
        infos = {
            "final_obs": final_obs,
            "_final_obs": ended,
            "final_info": final_info,
            "_final_info": ended.copy(),
        }
        infos.update(self._infos(np.ones_like(ended), ~ended))
        return self._batch.obs.copy(), rewards, terminated, truncated, infos

    def _reset_rows(self, rows: NDArray[np.bool_], seeds: Sequence[int | None]) -> None:
        """New episodes for the robots ``rows`` (bool mask), from their own generators."""
        indices = np.flatnonzero(rows)
        if indices.size == 0:
            return
        states = []
        for i in indices.tolist():
            rng = self._rngs[i]
            if seeds[i] is not None or rng is None:
                rng = self._rngs[i] = seeding.np_random(seeds[i])[0]
            n = self.prototype.model.n_links
            states.append(initial_state(rng, n, scale=self.prototype.reset_noise_scale))
        self._batch.reset_rows(indices, np.array(states))
        self._steps[indices] = 0
        self._ended[indices] = False

    def _infos(self, described: np.ndarray, stepped: np.ndarray) -> dict[str, Any]:
        """The batched ``info``: state entries of ``described`` rows, step entries of ``stepped``.

        Entries of rows outside their mask are zero; the masks are shared between entries.
        """
        batch, infos = self._batch, {}
        block = batch.facts.T.copy()  # one row per entry of FACTS
        described_count = np.count_nonzero(described)
        if described_count:
            mask = described.copy()
            if described_count < self.num_envs:
                block[:, ~mask] = 0.0
                time = self._steps * self.prototype.sample_time * mask
            else:
                time = self._steps * self.prototype.sample_time  # times 1: the same values
            state = dict(zip(FACTS[:STATE_FACTS], block[:STATE_FACTS], strict=True))
            state["time"] = time
            state["diverged"] = block[FACT_DIVERGED] != 0.0
            infos.update(_masked(state, mask))
        stepped_count = np.count_nonzero(stepped)
        if not stepped_count:
            return infos
        mask = stepped.copy()
        partial = stepped_count < self.num_envs
        if partial:  # the rows not stepped were reset: no step entries, not diverged
            block[STATE_FACTS:, ~mask] = 0.0
        step = {key: block[index] for key, index in self._step_rows}
        step["joint_limit_exceeded"] = block[FACT_FOLDED] != 0.0
        # all rows stepped: copies, the values the mask's product (times 1) would give
        step["torque"] = batch.torque * mask[:, None] if partial else batch.torque.copy()
        if batch.gait:
            step["gait"] = batch.physical * mask[:, None] if partial else batch.physical.copy()
        infos.update(_masked(step, mask))
        return infos


def _masked(entries: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, np.ndarray]:
    """``entries`` with each key's mask ``"_" + key`` (Gymnasium's vector ``info`` layout)."""
    out = {}
    for key, value in entries.items():
        out[key] = value
        out["_" + key] = mask
    return out
