"""The actuator stage: saturation, rate limit, transport delay and per-joint efficiency.

Order of one sample (the same in every executor, because every executor calls
:func:`actuator_stage`): the controller's command is saturated at ``torque_limit``, then
limited to change by at most ``rate_limit * sample_time`` from the previous sample (the
actuators start at zero torque); that is the torque *recorded* (``Result.torques``). The plant
receives it ``delay`` later (whole samples; zero torque before), scaled by ``efficiency``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uwsnake._compiled import njit
from uwsnake.deprecation import keyword_only_after
from uwsnake.validation import MAX_SAMPLES, check_array, check_real

__all__ = ["ActuatorState", "Actuators", "actuator_stage"]


@njit(cache=True)
def actuator_stage(
    command: np.ndarray,
    limit: np.ndarray,
    rate_step: np.ndarray,
    efficiency: np.ndarray,
    previous: np.ndarray,
    queue: np.ndarray,
    k: int,
    limited: np.ndarray,
    delivered: np.ndarray,
) -> None:
    """One sample of the actuator stage (module docstring): fill ``limited`` and ``delivered``.

    ``limit`` and ``rate_step`` hold ``inf`` where there is no bound; ``previous`` (n - 1) is
    the last limited torque and ``queue`` (d, n - 1) the torques in transit (d = delay in
    samples), both updated in place; ``k`` is the sample index.

    Parameters
    ----------
    command : ndarray, shape (n - 1,)
        The controller's torque [N m].
    limit : ndarray, shape (n - 1,)
        Symmetric saturation [N m] (``inf``: none).
    rate_step : ndarray, shape (n - 1,)
        Largest change from the previous sample [N m] (``inf``: none).
    efficiency : ndarray, shape (n - 1,)
        Fraction of the torque each joint delivers.
    previous : ndarray, shape (n - 1,)
        The last limited torque [N m]; overwritten with this sample's.
    queue : ndarray, shape (d, n - 1)
        The limited torques in transit [N m], a ring indexed by ``k % d``; updated in place.
    k : int
        The sample index.
    limited : ndarray, shape (n - 1,)
        Output: the saturated, rate-limited torque [N m] (the one recorded).
    delivered : ndarray, shape (n - 1,)
        Output: the torque the plant receives now [N m] (delayed, times ``efficiency``).
    """
    depth = queue.shape[0]
    for i in range(command.shape[0]):
        u = min(max(command[i], -limit[i]), limit[i])
        u = min(max(u, previous[i] - rate_step[i]), previous[i] + rate_step[i])
        previous[i] = u
        limited[i] = u
        out = u
        if depth > 0:
            slot = k % depth
            out = queue[slot, i]
            queue[slot, i] = u
        delivered[i] = efficiency[i] * out


@dataclass(frozen=True)
class Actuators:
    """The joint actuators between the controller and the plant.

    Parameters
    ----------
    torque_limit : float or ndarray, shape (n - 1,), optional
        Symmetric saturation [N m] (> 0); none by default.
    rate_limit : float or ndarray, shape (n - 1,), optional
        Largest torque rate [N m/s] (> 0); none by default.
    delay : float
        Transport delay [s] (>= 0), a whole number of sample periods.
    efficiency : float or ndarray, shape (n - 1,), optional
        Fraction (0, 1] of the torque each joint delivers; 1 by default.

    Examples
    --------
    >>> from uwsnake.sim import Actuators
    >>> Actuators().ideal
    True
    >>> Actuators(torque_limit=0.5, delay=0.02).ideal
    False
    """

    torque_limit: float | np.ndarray | None = None
    rate_limit: float | np.ndarray | None = None
    delay: float = 0.0
    efficiency: float | np.ndarray | None = None

    def __post_init__(self) -> None:
        check_real("delay", self.delay, minimum=0.0, unit="s")

    @property
    def ideal(self) -> bool:
        """True when the stage passes the command through unchanged."""
        return (
            self.torque_limit is None
            and self.rate_limit is None
            and self.delay == 0.0
            and self.efficiency is None
        )

    def bind(self, n_joints: int, sample_time: float) -> ActuatorState:
        """Return the stage's arrays for ``n_joints`` joints at ``sample_time`` [s].

        Parameters
        ----------
        n_joints : int
            Number of joints n - 1.
        sample_time : float
            The sample period [s].

        Returns
        -------
        ActuatorState
            The stage's arrays and memory, at rest.

        Raises
        ------
        ValueError
            Naming the entry whose shape or range does not fit, or a delay that is not a
            whole number of sample periods or whose queue does not fit in memory.
        """
        shape = (n_joints,)
        inf = np.full(shape, math.inf)
        limit = inf
        if self.torque_limit is not None:
            limit = check_array(
                "torque_limit", self.torque_limit, shape=shape, positive=True, unit="N m"
            )
        rate_step = inf
        if self.rate_limit is not None:
            rate = check_array(
                "rate_limit", self.rate_limit, shape=shape, positive=True, unit="N m/s"
            )
            rate_step = rate * sample_time
        efficiency = np.ones(shape)
        if self.efficiency is not None:
            efficiency = check_array(
                "actuator_efficiency", self.efficiency, shape=shape, positive=True, maximum=1.0
            )
        ratio = self.delay / sample_time
        if not ratio <= MAX_SAMPLES:
            raise ValueError(
                f"delay={self.delay!r} s is {ratio:.3g} sample periods of sample_time="
                f"{sample_time!r} s; valid: at most {MAX_SAMPLES:.0e} periods [s]"
            )
        samples = round(ratio)
        if abs(samples * sample_time - self.delay) > 1e-9 * max(self.delay, sample_time):
            raise ValueError(
                f"delay={self.delay!r} s is not a whole number of sample periods "
                f"sample_time={sample_time!r} s; valid: a multiple of sample_time"
            )
        try:
            return ActuatorState(limit, rate_step, efficiency=efficiency, delay_samples=samples)
        except (MemoryError, ValueError):  # the queue of torques in transit cannot be made
            raise ValueError(
                f"delay={self.delay!r} s is {samples:.3g} sample periods: its queue of "
                f"{samples:.3g} x {n_joints} torques does not fit in memory; valid: a shorter "
                "delay"
            ) from None


class ActuatorState:
    """The bound stage of one run: its parameters as arrays and its memory.

    Made by :meth:`Actuators.bind`.

    Parameters
    ----------
    limit, rate_step : ndarray, shape (n - 1,)
        Saturation [N m] and largest change per sample [N m] (``inf``: none).
    efficiency : ndarray, shape (n - 1,)
        Keyword-only. Fraction of the torque each joint delivers.
    delay_samples : int
        Keyword-only. Transport delay in samples.

    Attributes
    ----------
    limit, rate_step, efficiency : ndarray, shape (n - 1,)
        As given.
    delay_samples : int
        As given.
    """

    @keyword_only_after
    def __init__(
        self,
        limit: np.ndarray,
        rate_step: np.ndarray,
        *,
        efficiency: np.ndarray,
        delay_samples: int,
    ) -> None:
        self.limit, self.rate_step, self.efficiency = limit, rate_step, efficiency
        self.delay_samples = delay_samples
        self.reset()

    def reset(self) -> None:
        """Actuators at rest: zero torque, nothing in transit."""
        size = self.limit.shape[0]
        self.previous = np.zeros(size)
        self.queue = np.zeros((self.delay_samples, size))
        self.limited = np.zeros(size)
        self.delivered = np.zeros(size)

    def step(self, k: int, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(limited, delivered)`` torques of sample ``k`` (views, overwritten next).

        Parameters
        ----------
        k : int
            The sample index.
        command : ndarray, shape (n - 1,)
            The controller's torque [N m].

        Returns
        -------
        limited : ndarray, shape (n - 1,)
            The saturated, rate-limited torque [N m] (recorded as ``Result.torques``).
        delivered : ndarray, shape (n - 1,)
            The torque the plant receives in this sample [N m].
        """
        actuator_stage(
            command,
            self.limit,
            self.rate_step,
            self.efficiency,
            self.previous,
            self.queue,
            k,
            self.limited,
            self.delivered,
        )
        return self.limited, self.delivered

    def delivered_along(self, limited: np.ndarray) -> np.ndarray:
        """The torques the plant received, from a recorded run's limited torques (N, n - 1).

        Parameters
        ----------
        limited : ndarray, shape (N, n - 1)
            The limited torques of a run's N samples [N m], from its first sample.

        Returns
        -------
        ndarray, shape (N, n - 1)
            The delivered torques [N m]: ``limited`` delayed by ``delay_samples`` (zero before)
            and scaled by ``efficiency``.
        """
        d = self.delay_samples
        shifted: np.ndarray = np.vstack([np.zeros((d, limited.shape[1])), limited])
        delivered: np.ndarray = shifted[: len(limited)] * self.efficiency
        return delivered
