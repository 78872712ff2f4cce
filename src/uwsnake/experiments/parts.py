"""What a controller builder receives and returns, and the frozen set-up of one run.

A controller builder is a pure function ``build(scenario, context) -> ControllerParts``: it
reads its typed section of the scenario (``scenario.l1``, ...) and the :class:`BuildContext`
(the models and the gait built before it) and returns the controller with what it adds to the
run. :func:`uwsnake.experiments.setup_run` composes the parts into a :class:`RunSetup`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from uwsnake.control.base import Controller
from uwsnake.models.full import FullModel
from uwsnake.params import SnakeParams
from uwsnake.sim.disturbance import Disturbance
from uwsnake.sim.result import Result

__all__ = ["BuildContext", "ControllerParts", "RunSetup"]


@dataclass(frozen=True)
class BuildContext:
    """The parts of a run built before its controller.

    Attributes
    ----------
    model : FullModel
        The simulated plant.
    nominal : SnakeParams
        The robot the controllers are designed with (the plant may depart from it).
    reference : callable
        The gait, ``reference(t) -> Reference``.
    disturbance : Disturbance or None
        The plant disturbance of ``disturbance.kind``.
    """

    model: FullModel
    nominal: SnakeParams
    reference: Callable
    disturbance: Disturbance | None


@dataclass(frozen=True)
class ControllerParts:
    """What a controller builder returns.

    Attributes
    ----------
    controller : Controller
        The controller.
    reference : callable, optional
        Replaces the gait as the run's reference (e.g. a heading schedule around it).
    post : tuple of callable
        ``post(result) -> dict`` of extra signals (N, k) added to the result after the run.
    figures : tuple of callable
        ``figure(result) -> dict`` of extra figures (name -> Figure) for the run directory.
    metrics : tuple of callable
        ``metric(result) -> dict`` of extra scalar metrics for ``summary.json``.
    """

    controller: Controller
    reference: Callable | None = None
    post: tuple[Callable, ...] = ()
    figures: tuple[Callable, ...] = ()
    metrics: tuple[Callable, ...] = ()


@dataclass(frozen=True)
class RunSetup:
    """Everything :func:`uwsnake.sim.simulate` needs for one scenario.

    Attributes
    ----------
    scenario : Scenario
        The scenario it was built from.
    model : FullModel
        The simulated plant.
    controller : Controller
        The controller.
    reference : callable
        ``reference(t) -> Reference``: the gait, or what the controller builder put instead.
    x0 : ndarray, shape (2n + 4,)
        Initial state.
    disturbance : Disturbance or None
        The plant disturbance.
    sensor : callable or None
        Measurement noise of the joint readings.
    actuator_efficiency : ndarray, shape (n - 1,), or None
        Fraction of the commanded torque each joint delivers.
    plant_schedule : callable or None
        ``t -> SnakeParams`` of a time-varying plant.
    transient : float
        Left out of the tracking metrics [s].
    nominal : SnakeParams
        The robot the controllers are designed with (the plant may depart from it).
    post, figures, metrics : tuple of callable
        As in :class:`ControllerParts`.
    """

    scenario: object
    model: FullModel
    controller: Controller
    reference: Callable
    x0: np.ndarray
    disturbance: Disturbance | None
    sensor: Callable | None
    actuator_efficiency: np.ndarray | None
    plant_schedule: Callable | None
    transient: float
    nominal: SnakeParams
    post: tuple[Callable, ...] = ()
    figures: tuple[Callable, ...] = ()
    metrics: tuple[Callable, ...] = ()

    def finish(self, result: Result) -> Result:
        """Return ``result`` with the post-processed signals added."""
        signals = dict(result.signals)
        for function in self.post:
            signals.update(function(result))
        return dataclasses.replace(result, signals=signals)
