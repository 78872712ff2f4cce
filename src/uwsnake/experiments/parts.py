"""What a controller builder receives and returns, and the frozen set-up of one run.

A controller builder is a pure function ``build(scenario, context) -> ControllerParts``: it
reads its typed section of the scenario (``scenario.l1``, ...) and the :class:`BuildContext`
(the models and the gait built before it) and returns the controller with what it adds to the
run. :func:`uwsnake.experiments.setup_run` composes the parts into a :class:`RunSetup`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from uwsnake.blas import one_blas_thread
from uwsnake.control.base import Controller
from uwsnake.experiments.settings import ScenarioError
from uwsnake.models.full import FullModel
from uwsnake.params import SnakeParams
from uwsnake.sim.disturbance import Disturbance
from uwsnake.sim.result import Result
from uwsnake.sim.simulation import Simulation
from uwsnake.sim.streaming import post_signals

__all__ = ["BuildContext", "ControllerParts", "PlantParts", "RunSetup"]


@dataclass(frozen=True)
class BuildContext:
    """The parts of a run built before its controller.

    A builder designs from ``nominal`` and its own keys, never from ``model``'s parameters
    (only its sizes): sweeps share one design between samples that differ only in the plant
    (:func:`uwsnake.experiments.batch.setups`).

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
class PlantParts:
    """The simulated plant of a run (:func:`uwsnake.experiments.assembly.plant_parts`).

    Attributes
    ----------
    model : FullModel
        The plant: the design robot with the ``plant`` table's scales.
    schedule : callable or None
        ``t -> SnakeParams`` for a time-varying plant (``plant.normal_drag_oscillation``),
        else ``None``.
    """

    model: FullModel
    schedule: Callable[[float], SnakeParams] | None = None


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
    """One built scenario: its :class:`~uwsnake.sim.Simulation` and what the run adds.

    Attributes
    ----------
    scenario : Scenario
        The scenario it was built from.
    simulation : Simulation
        Plant, actuators, sensors, disturbance, controller, reference and settings.
    nominal : SnakeParams
        The robot the controllers are designed with (the plant may depart from it).
    transient : float
        Left out of the tracking metrics [s].
    post, figures, metrics : tuple of callable
        As in :class:`ControllerParts`.
    """

    scenario: Any  # a Scenario (experiments.scenario imports this module's builders' registry)
    simulation: Simulation
    nominal: SnakeParams
    transient: float
    post: tuple[Callable, ...] = ()
    figures: tuple[Callable, ...] = ()
    metrics: tuple[Callable, ...] = ()

    @property
    def model(self) -> FullModel:
        """The simulated plant."""
        return self.simulation.model

    @property
    def controller(self) -> Controller:
        """The controller."""
        return self.simulation.controller

    @property
    def reference(self) -> Callable:
        """``reference(t) -> Reference``: the gait, or what the controller builder put instead."""
        return self.simulation.reference

    @property
    def x0(self) -> np.ndarray:
        """Initial state, shape (2n + 4,)."""
        return cast(np.ndarray, self.simulation.x0)  # resolved by Simulation

    @property
    def disturbance(self) -> Disturbance | None:
        """The plant disturbance."""
        return self.simulation.disturbance

    def finish(self, result: Result, store=None) -> Result:
        """Return ``result`` with the post-processed signals (:attr:`post`) added.

        The one way a run is finished, whichever executor ran it. A run recorded on disk
        (``store``, :mod:`uwsnake.sim.recorder`) is post-processed window by window
        (:func:`uwsnake.sim.streaming.post_signals`).

        Parameters
        ----------
        result : Result
            The run as the executor returned it (or the partial run of a divergence).
        store : optional
            The store the rows were written to; needed for a run on disk.

        Returns
        -------
        Result
            ``result`` with the signals of every function in :attr:`post` added.

        Raises
        ------
        ScenarioError
            If a post-processing cannot be computed window by window; the message lists the
            keys the scenario sets.
        """
        try:
            with one_blas_thread():
                for function in self.post:
                    result = post_signals(result, function, store=store)
        except ValueError as error:  # a post-processing that a run on disk cannot window
            raise ScenarioError(
                f"scenario {self.scenario.name!r}: {error}; {self.scenario.settings_text()}"
            ) from None
        return result
