"""The actuators as a controller knows them: saturation, rate limit and transport delay.

A controller that is told its actuators' limits (a design input, like the robot's inertia)
can predict the torque the joints receive from its own commands: the actuator stage of the
simulator (:mod:`uwsnake.sim.actuators`, same order: saturation, then rate limit, then
delay) is deterministic given the commands. The efficiency of each joint is not part of the
model: the controller assumes its nominal value 1 and treats a departure as an uncertain
input gain.

:func:`allocate` chooses the command inside the box the actuators can deliver this sample
that comes closest to the wanted one in a given metric (for the snake's joints: the joint
accelerations, ``J1^-1`` of paper eq. (1)), instead of letting each joint clip on its own.
"""

from __future__ import annotations

import math

import numpy as np

from uwsnake.deprecation import keyword_only_after
from uwsnake.validation import check_array, check_integer, check_real

__all__ = ["MAX_DELAY_SAMPLES", "ActuatorModel", "allocate", "limit_command"]

#: Longest modelled delay, in sample periods (the queue of torques in transit).
MAX_DELAY_SAMPLES = 100_000


class ActuatorModel:
    """The applied torque predicted from the commanded one, one sample at a time.

    Parameters
    ----------
    n_joints : int
        Number of actuated joints (>= 1).
    sample_time : float
        Period T [s] of the commands (> 0).
    torque_limit : float or array_like, shape (n_joints,), optional
        Keyword-only. Symmetric saturation [N m] (> 0); none by default.
    rate_limit : float or array_like, shape (n_joints,), optional
        Keyword-only. Largest torque rate [N m/s] (> 0); none by default.
    delay : float
        Keyword-only. Transport delay [s] (>= 0), a whole number of sample periods.

    Raises
    ------
    ValueError
        Naming the parameter whose value or shape is out of range.

    Notes
    -----
    Sample ``k``: ``v_k = clip(clip(u_k, -limit, limit), v_{k-1} - rate T, v_{k-1} + rate T)``
    with ``v_{-1} = 0`` (the actuators start at rest), and the joints receive
    ``v_{k - d}`` over ``[kT, (k+1)T)`` (zero before), ``d = delay / T``.
    """

    def __init__(
        self,
        n_joints: int,
        sample_time: float,
        *,
        torque_limit=None,
        rate_limit=None,
        delay: float = 0.0,
    ) -> None:
        n = check_integer("n_joints", n_joints, minimum=1)
        period = check_real("sample_time", sample_time, positive=True, unit="s")
        shape = (n,)
        self.n_joints = n
        self.torque_limit = (
            None
            if torque_limit is None
            else check_array("torque_limit", torque_limit, shape=shape, positive=True, unit="N m")
        )
        self.rate_limit = (
            None
            if rate_limit is None
            else check_array("rate_limit", rate_limit, shape=shape, positive=True, unit="N m/s")
        )
        self.delay = check_real("delay", delay, minimum=0.0, unit="s")
        samples = round(self.delay / period)
        if abs(samples * period - self.delay) > 1e-9 * max(self.delay, period):
            raise ValueError(
                f"delay={delay!r} s is not a whole number of sample periods "
                f"sample_time={period!r} s; valid: a multiple of sample_time"
            )
        if samples > MAX_DELAY_SAMPLES:
            raise ValueError(
                f"delay={delay!r} s is {samples} sample periods; valid: at most "
                f"{MAX_DELAY_SAMPLES} periods"
            )
        self.delay_samples = int(samples)
        self._limit = np.full(shape, math.inf) if self.torque_limit is None else self.torque_limit
        step = math.inf if self.rate_limit is None else self.rate_limit * period
        self._step = np.broadcast_to(step, shape).astype(float)
        self.reset()

    @property
    def passes_through(self) -> bool:
        """True when the model changes no command (no limit, no delay)."""
        return self.torque_limit is None and self.rate_limit is None and not self.delay_samples

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The box ``(low, high)`` [N m] of the torques the actuators follow this sample.

        Saturation intersected with the rate limit around the last limited torque; a command
        inside it is delivered unchanged (after the delay).

        Returns
        -------
        low : numpy.ndarray
            Lower bound [N m], shape (n_joints,).
        high : numpy.ndarray
            Upper bound [N m], shape (n_joints,).
        """
        low = np.maximum(-self._limit, self._previous - self._step)
        high = np.minimum(self._limit, self._previous + self._step)
        return low, high

    def reset(self) -> None:
        """Actuators at rest: zero torque, nothing in transit."""
        size = self._limit.shape[0]
        self._previous = np.zeros(size)
        self._queue = np.zeros((self.delay_samples, size))
        self._k = 0

    def apply(self, command) -> np.ndarray:
        """Return the torque the joints receive over this period for ``command`` [N m].

        Parameters
        ----------
        command : array_like, shape (n_joints,)
            The commanded torques of this sample.

        Returns
        -------
        ndarray, shape (n_joints,)
            The delivered torque [N m]: limited, rate-limited and delayed.
        """
        u = np.clip(np.asarray(command, dtype=float), -self._limit, self._limit)
        # rate limit relative to the last limited torque (module docstring, sim/actuators.py)
        u = np.clip(u, self._previous - self._step, self._previous + self._step)
        self._previous = u
        if not self.delay_samples:
            return u.copy()
        slot = self._k % self.delay_samples
        out = self._queue[slot].copy()
        self._queue[slot] = u
        self._k += 1
        return out

    def __repr__(self) -> str:
        return (
            f"ActuatorModel(torque_limit={self.torque_limit!r}, rate_limit={self.rate_limit!r}, "
            f"delay={self.delay!r})"
        )


def allocate(command, low, high, weight: np.ndarray) -> np.ndarray:
    """Return the command in the box ``[low, high]`` closest to ``command`` in ``weight``'s metric.

    ``argmin ||W (v - command)||`` subject to ``low <= v <= high`` (bounded-variable least
    squares; constrained control allocation, Harkegard & Glad, Automatica 41, 2005, 137-144;
    Johansen & Fossen, Automatica 49, 2013, 1087-1103). With ``W = I`` it is the per-joint
    clip; with ``W = J1^-1`` the achievable joint accelerations closest to the wanted ones.

    Parameters
    ----------
    command : ndarray, shape (m,)
        The wanted command.
    low, high : ndarray, shape (m,)
        The box (``low <= high``).
    weight : ndarray, shape (m, m)
        ``W``, invertible.

    Returns
    -------
    ndarray, shape (m,)
        ``command`` itself when it is inside the box.
    """
    command = np.asarray(command, dtype=float)
    if np.all(command >= low) and np.all(command <= high):
        return command.copy()
    from scipy.optimize import lsq_linear  # here: scipy.optimize adds ~0.3 s to a start

    fit = lsq_linear(weight, weight @ command, bounds=(low, high), method="bvls")
    return np.clip(fit.x, low, high)


@keyword_only_after
def limit_command(
    actuators: ActuatorModel, command, *, weight: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Allocate ``command`` into the actuators' box and advance the model by one sample.

    Parameters
    ----------
    actuators : ActuatorModel
        The controller's model of its actuators (advanced by one sample).
    command : ndarray, shape (n - 1,)
        The torque the law asks for [N m].
    weight : ndarray, shape (n - 1, n - 1)
        Keyword-only. The metric of the allocation (:func:`allocate`).

    Returns
    -------
    command : ndarray
        :func:`allocate` of ``command`` into :meth:`ActuatorModel.bounds` (what to send).
    delivered : ndarray
        :meth:`ActuatorModel.apply` of it: what the joints receive over this period.
    """
    sent = allocate(command, *actuators.bounds(), weight)
    return sent, actuators.apply(sent)
