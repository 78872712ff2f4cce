"""The contract of an additive plant disturbance."""

from __future__ import annotations

import copy
from abc import ABC, abstractmethod

import numpy as np

from uwsnake.models.full import FullModel
from uwsnake.sim.result import Result

__all__ = ["Disturbance"]


class Disturbance(ABC):
    """An additive plant disturbance, sampled once per period and held.

    Rules a disturbance keeps:

    1. :meth:`reset` is called once with the plant model and the run's random generator.
    2. :meth:`sample` is called at every sample instant with the true state and the torque
       the actuators deliver, and returns a joint torque added to it and a state-derivative
       term added to the plant's ``dx/dt``, both held over the period.
    3. :meth:`post` computes signals once from the recorded run (optional).
    4. A disturbance whose draws do not depend on the state may provide
       ``tabulate(times) -> (torque (N, n - 1), rate (N, 2n + 4), signals)``, drawing in the
       order of successive :meth:`sample` calls; the compiled executor then runs it.

    A disturbance is part of the simulated world: it may use the true state, a controller
    never does.
    """

    def fresh(self) -> Disturbance:
        """A disturbance of the same configuration for another run (each run resets its own).

        By default a deep copy; a subclass shares what its runs only read (a sweep's batch
        takes one per sample).

        Returns
        -------
        Disturbance
            A new disturbance of the same type and configuration.
        """
        return copy.deepcopy(self)

    @abstractmethod
    def reset(self, model: FullModel, rng: np.random.Generator) -> None:
        """Prepare for a run.

        Parameters
        ----------
        model : FullModel
            The simulated plant.
        rng : numpy.random.Generator
            The run's random generator (seeded by ``Simulation.seed``).
        """

    @abstractmethod
    def sample(self, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(torque (n - 1,), state_rate (2n + 4,))`` held over ``[t, t + T)``.

        Parameters
        ----------
        t : float
            The sample instant [s].
        x : ndarray, shape (2n + 4,)
            The plant's true state.
        u : ndarray, shape (n - 1,)
            The torque the actuators deliver [N m].
        """

    def signals(self) -> dict[str, np.ndarray]:
        """Return the signals to log at the last sample (none by default).

        Returns
        -------
        dict of str to ndarray
            Signal name to its value at the last :meth:`sample` (an array of fixed shape).
        """
        return {}

    def post(self, result: Result, torques: np.ndarray) -> dict[str, np.ndarray]:
        """Return signals (N, k) computed once from the recorded run (none by default).

        Parameters
        ----------
        result : Result
            The recorded run.
        torques : ndarray, shape (N, n - 1)
            The torques the actuators delivered [N m].

        Returns
        -------
        dict of str to ndarray
            Signal name to its rows, shape (N, k).
        """
        return {}
