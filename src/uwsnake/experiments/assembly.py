"""Assembly of a run: the parts a scenario describes, composed into one frozen set-up.

:func:`setup_run` builds, in order, the design robot (:func:`robot_params`), the plant
(:func:`plant_parts`), the gait, the disturbance and the controller (through the registry),
and the :class:`~uwsnake.sim.Simulation` that holds them. Running it is
:mod:`uwsnake.experiments.running`; the scenario value is :mod:`uwsnake.experiments.scenario`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from uwsnake.experiments.parts import BuildContext, PlantParts, RunSetup
from uwsnake.experiments.registry import CONTROLLERS, DISTURBANCES, GAITS
from uwsnake.experiments.scenario import Scenario
from uwsnake.experiments.schema import ScenarioError
from uwsnake.models.full import FullModel
from uwsnake.models.layout import StateLayout
from uwsnake.params import SnakeParams, coefficient_names
from uwsnake.sim import Actuators, Integration, JointQuantiser, JointSensorNoise, Simulation

__all__ = [
    "actuator_efficiency",
    "actuators",
    "gait",
    "initial_state",
    "integration",
    "joint_sensors",
    "normal_drag_schedule",
    "plant_params",
    "plant_parts",
    "robot_params",
    "setup_run",
]


def robot_params(scenario: Scenario) -> SnakeParams:
    """Return the design robot's :class:`SnakeParams` from the ``robot`` table.

    Parameters
    ----------
    scenario : Scenario
        The scenario; its ``robot`` table is read (``preset`` and ``current_added_mass`` aside).

    Returns
    -------
    SnakeParams
        The robot the controllers are designed with.

    Raises
    ------
    ScenarioError
        If :class:`~uwsnake.params.SnakeParams` refuses the table's values.
    """
    robot = scenario.robot
    fields = {
        item.name: getattr(robot, item.name)
        for item in dataclasses.fields(robot)
        if item.name not in ("preset", "current_added_mass")
        and getattr(robot, item.name) is not None
    }
    try:
        return SnakeParams(**fields)
    except ValueError as error:
        raise ScenarioError(f"robot: {error}") from None


def gait(scenario: Scenario, n_links: int):
    """Return the gait reference of ``gait.kind`` from the ``gait`` table.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    n_links : int
        Number of links n.

    Returns
    -------
    LateralUndulation or EelLike
        The reference of the n - 1 joint angles [rad] (``gait.kind`` in
        :data:`uwsnake.experiments.registry.GAITS`).
    """
    config = scenario.gait
    return GAITS[config.kind](
        n_links - 1,
        amplitude=config.amplitude,
        frequency=config.frequency,
        phase_shift=config.phase_shift,
        offset=config.offset,
    )


def initial_state(scenario: Scenario, n_links: int) -> np.ndarray:
    """Straight robot at ``initial.heading``, ``initial.position``, ``initial.velocity``.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    n_links : int
        Number of links n.

    Returns
    -------
    numpy.ndarray
        The initial state, shape (2n + 4,) (:class:`~uwsnake.models.layout.StateLayout`).
    """
    initial = scenario.initial
    return StateLayout(n_links).straight(
        initial.heading, position=initial.position, velocity=initial.velocity
    )


def plant_params(scenario: Scenario, nominal: SnakeParams) -> SnakeParams:
    """Return the simulated plant: the nominal robot with the ``plant`` scales applied.

    ``plant.drag_scale`` multiplies the ``drag`` family of the coefficient table
    (:data:`uwsnake.params.COEFFICIENTS`: c_t, c_n, c_t2, c_n2, lambda2, lambda3);
    ``plant.added_mass_scale`` the ``added_mass`` family (mu_t, mu_n, lambda1).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    nominal : SnakeParams
        The design robot.

    Returns
    -------
    SnakeParams
        The plant's parameters (``nominal`` itself when both scales are 1).
    """
    plant = scenario.plant
    scales = (
        (plant.drag_scale, coefficient_names(family="drag")),
        (plant.added_mass_scale, coefficient_names(family="added_mass")),
    )
    changes = {
        name: scale * getattr(nominal, name)
        for scale, names in scales
        if scale != 1.0
        for name in names
    }
    return nominal.replace(**changes) if changes else nominal


def normal_drag_schedule(scenario: Scenario, plant: SnakeParams):
    """Return ``t -> params`` with c_n, c_n2 (and their torques) scaled by ``1 + a sin(2 pi f t)``.

    ``a = plant.normal_drag_oscillation``, ``f = plant.normal_drag_oscillation_frequency_hz``; the
    coefficients are held over each sample period. ``None`` when ``a = 0``.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    plant : SnakeParams
        The simulated plant whose normal drag oscillates.

    Returns
    -------
    callable or None
        ``t [s] -> SnakeParams``, or ``None`` when ``plant.normal_drag_oscillation`` is 0.
    """
    amplitude = scenario.plant.normal_drag_oscillation
    if amplitude == 0.0:
        return None
    frequency = scenario.plant.normal_drag_oscillation_frequency_hz
    names = coefficient_names(normal_drag=True)  # c_n, c_n2, lambda2, lambda3 (erratum 5)

    def schedule(t: float) -> SnakeParams:
        factor = 1.0 + amplitude * math.sin(2.0 * math.pi * frequency * t)
        return plant.replace(**{name: factor * getattr(plant, name) for name in names})

    return schedule


def actuator_efficiency(scenario: Scenario, n_links: int) -> np.ndarray | None:
    """Return ``plant.actuator_efficiency`` as an array of n - 1 entries (``None``: all 1).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    n_links : int
        Number of links n.

    Returns
    -------
    numpy.ndarray or None
        The efficiency of each joint, shape (n - 1,); ``None`` when the key is unset.

    Raises
    ------
    ScenarioError
        If the key does not have n - 1 entries.
    """
    efficiency = scenario.plant.actuator_efficiency
    if efficiency is None:
        return None
    if len(efficiency) != n_links - 1:
        raise ScenarioError(
            f"plant.actuator_efficiency has {len(efficiency)} entries; "
            f"expected n - 1 = {n_links - 1}"
        )
    return np.asarray(efficiency)


def joint_sensors(scenario: Scenario, n_links: int) -> tuple:
    """The sensor stage of the ``sensor`` table: encoder noise, then quantisation.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    n_links : int
        Number of links n.

    Returns
    -------
    tuple
        The :class:`~uwsnake.sim.sensors.JointSensorNoise` and
        :class:`~uwsnake.sim.sensors.JointQuantiser` stages the table asks for, in that
        order (empty: ideal sensors).

    Raises
    ------
    ScenarioError
        If ``sensor.joint_rate_resolution`` is set without ``sensor.joint_angle_resolution``.
    """
    sensor = scenario.sensor
    stages: list[JointSensorNoise | JointQuantiser] = []
    if sensor.joint_angle_noise or sensor.joint_rate_noise:
        stages.append(
            JointSensorNoise(n_links, sensor.joint_angle_noise, rate_std=sensor.joint_rate_noise)
        )
    if sensor.joint_angle_resolution is not None:
        stages.append(
            JointQuantiser(
                n_links, sensor.joint_angle_resolution, rate_step=sensor.joint_rate_resolution
            )
        )
    elif sensor.joint_rate_resolution is not None:
        raise ScenarioError("sensor.joint_rate_resolution needs sensor.joint_angle_resolution")
    return tuple(stages)


def actuators(scenario: Scenario, n_links: int) -> Actuators:
    """The actuator stage of the ``simulation`` table and ``plant.actuator_efficiency``.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    n_links : int
        Number of links n.

    Returns
    -------
    Actuators
        Torque limit [N m], torque rate limit [N m/s], delay [s] and efficiency.
    """
    simulation = scenario.simulation
    return Actuators(
        torque_limit=simulation.torque_limit,
        rate_limit=simulation.torque_rate_limit,
        delay=simulation.actuator_delay,
        efficiency=actuator_efficiency(scenario, n_links),
    )


def integration(scenario: Scenario) -> Integration:
    """The plant's :class:`~uwsnake.sim.Integration` from the ``simulation`` table.

    Parameters
    ----------
    scenario : Scenario
        The scenario; ``simulation.integrator``, ``substeps``, ``rtol`` and ``atol`` are read.

    Returns
    -------
    Integration
        The integrator settings of the plant.
    """
    simulation = scenario.simulation
    return Integration(
        integrator=simulation.integrator,
        substeps=simulation.substeps,
        rtol=simulation.rtol,
        atol=simulation.atol,
    )


def plant_parts(scenario: Scenario, nominal: SnakeParams) -> PlantParts:
    """Return the simulated plant of ``scenario``: its model and its drag schedule.

    The one place a run's plant is built from the ``plant`` and ``robot`` tables:
    :func:`setup_run` and the samples of a sweep that share a design
    (:func:`uwsnake.experiments.batch.setups`) both call it.

    Parameters
    ----------
    scenario : Scenario
        Reads ``plant.*`` and ``robot.current_added_mass``.
    nominal : SnakeParams
        The design robot (:func:`robot_params`), which the ``plant`` scales depart from.

    Returns
    -------
    PlantParts
        The :class:`~uwsnake.models.full.FullModel` and ``t -> params`` (or ``None``).
    """
    plant = plant_params(scenario, nominal)
    return PlantParts(
        model=FullModel(plant, current_added_mass=scenario.robot.current_added_mass),
        schedule=normal_drag_schedule(scenario, plant),
    )


def setup_run(scenario: Scenario) -> RunSetup:
    """Build the model, controller, reference and initial state of ``scenario``.

    The ``robot`` table is what the controllers are designed with; the simulated plant is
    that robot with the ``plant`` table's departures (drag scale, drag oscillation, actuator
    efficiency) and is measured through the ``sensor`` table's noise. In order: the design
    robot and the plant, the gait, the disturbance (``disturbance.kind``), then the
    controller (``controller``), whose parts may replace the reference and add
    post-processing, figures and metrics.

    Parameters
    ----------
    scenario : Scenario
        The scenario, overrides applied.

    Returns
    -------
    RunSetup
        The :class:`~uwsnake.sim.simulation.Simulation` and the run's post-processing, figures and
        metrics, ready for :func:`uwsnake.experiments.running.simulate_setup`.

    Raises
    ------
    ScenarioError
        If a table is inconsistent with the robot or a builder refuses its keys.
    """
    nominal = robot_params(scenario)
    plant = plant_parts(scenario, nominal)
    model = plant.model
    n = nominal.n_links
    reference = gait(scenario, n)
    disturbance = DISTURBANCES[scenario.disturbance.kind](scenario, nominal)
    if scenario.controller not in CONTROLLERS:  # unregistered since the scenario was loaded
        raise ScenarioError(
            f"controller={scenario.controller!r} is not one of {list(CONTROLLERS)}"
        )
    context = BuildContext(
        model=model, nominal=nominal, reference=reference, disturbance=disturbance
    )
    parts = CONTROLLERS[scenario.controller].builder(scenario, context)
    try:
        simulation = Simulation(
            model=model,
            controller=parts.controller,
            reference=reference if parts.reference is None else parts.reference,
            duration=scenario.duration,
            x0=initial_state(scenario, n),
            actuators=actuators(scenario, n),
            sensors=joint_sensors(scenario, n),
            disturbance=disturbance,
            plant_schedule=plant.schedule,
            integration=integration(scenario),
            seed=scenario.seed,
            metadata={"scenario": scenario.name, "transient": scenario.simulation.transient},
        )
    except ValueError as error:
        raise ScenarioError(f"scenario {scenario.name!r}: {error}") from None
    return RunSetup(
        scenario=scenario,
        simulation=simulation,
        nominal=nominal,
        transient=scenario.simulation.transient,
        post=parts.post,
        figures=parts.figures,
        metrics=parts.metrics,
    )
