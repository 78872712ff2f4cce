"""How a step of ``uwsnake/Swim-v0`` runs the pipeline's sampled-data loop.

A torque action is a :class:`HeldTorque` controller held over one control period of
``substeps`` RK4 steps; a gait action is a :class:`uwsnake.control.JointPD` at the physics
rate (one RK4 step per PD sample) tracking a :class:`CommandedUndulation`, stepped
``substeps`` times. :func:`python_step` steps the pipeline's :class:`SampledLoop` so (the
env's ``compiled=False``); the compiled step (:mod:`uwsnake.envs.kernel`) runs the same
samples in one call.
"""

from __future__ import annotations

import math

import numpy as np

from uwsnake.control.base import Controller
from uwsnake.control.pd import JointPD
from uwsnake.deprecation import keyword_only_after
from uwsnake.envs.kernel import sum_squares
from uwsnake.envs.spaces import GAIT_PHASE_SHIFT, MAX_RATE
from uwsnake.models.full import FullModel
from uwsnake.references.commanded import CommandedUndulation
from uwsnake.sim import Actuators, Integration, SampledLoop, Simulation

__all__ = ["HeldTorque", "advance", "agent_simulation", "python_step"]


class HeldTorque(Controller):
    """The agent as a controller: returns the torque it was last given (``torque``, [N m]).

    Parameters
    ----------
    n_links : int
        Number of links n.
    sample_time : float
        The control period T [s].
    """

    def __init__(self, n_links: int, sample_time: float) -> None:
        self.n_links, self.sample_time = n_links, sample_time
        self.torque = np.zeros(n_links - 1)

    def reset(self, t0, x0, reference) -> None:
        """Nothing to clear: the agent holds the state."""

    def update(self, t, x, reference) -> np.ndarray:
        """Return the held torque."""
        return self.torque


def agent_simulation(
    model: FullModel,
    action_type: str,
    *,
    sample_time: float,
    substeps: int,
    torque_limit: float,
) -> tuple[Controller, CommandedUndulation, Simulation]:
    """The controller the agent drives, the gait it commands and one period's simulation.

    Parameters
    ----------
    model : FullModel
        The plant.
    action_type : {"torque", "gait"}
        What the agent commands.
    sample_time : float
        Control period [s].
    substeps : int
        RK4 steps per control period.
    torque_limit : float
        Actuator saturation [N m].

    Returns
    -------
    controller : HeldTorque or JointPD
        The held torque (``"torque"``) or the joint PD (``"gait"``).
    gait : CommandedUndulation
        The commanded gait (zero, and unused by the held torque, for ``"torque"``).
    simulation : Simulation
        One sample period of ``controller`` (``substeps`` RK4 steps for the held torque,
        one for the PD at the physics rate).
    """
    n = model.n_links
    if action_type == "torque":
        controller: Controller = HeldTorque(n, sample_time)
        gait, loop_substeps = CommandedUndulation(n - 1, 0.0), substeps
    else:
        controller = JointPD(n, sample_time / substeps)
        gait, loop_substeps = CommandedUndulation(n - 1, GAIT_PHASE_SHIFT), 1
    simulation = Simulation(
        model=model,
        controller=controller,
        reference=gait,
        duration=controller.sample_time,
        actuators=Actuators(torque_limit=torque_limit),
        # the physics step of the env's contract
        integration=Integration(integrator="rk4", substeps=loop_substeps, max_rate=MAX_RATE),
    )
    return controller, gait, simulation


def advance(loop: SampledLoop, samples: int) -> tuple[bool, float]:
    """Step ``loop`` ``samples`` periods; return (diverged, mean of ``sum(u^2)`` [(N m)^2]).

    Parameters
    ----------
    loop : SampledLoop
        The agent's loop.
    samples : int
        Sample periods to step.

    Returns
    -------
    diverged : bool
        Whether the plant diverged (the loop stops there).
    effort : float
        Mean ``sum(u^2)`` over the samples stepped [(N m)^2].
    """
    effort = 0.0
    for j in range(samples):
        diverged = loop.step() is not None
        effort += sum_squares(loop.torque)
        if diverged:
            return True, effort / (j + 1)
    return False, effort / samples


@keyword_only_after
def python_step(
    loop: SampledLoop, controller: Controller, *, gait: CommandedUndulation, physical, substeps
) -> tuple[bool, float]:
    """One env step of ``loop`` under the physical action; return (diverged, mean effort).

    Parameters
    ----------
    loop : SampledLoop
        The loop of :func:`agent_simulation`'s simulation.
    controller : HeldTorque or JointPD
        Its controller: a held torque takes ``physical`` [N m]; otherwise ``physical`` is the
        gait (A [rad], f [Hz], gamma [rad]) commanded to ``gait`` for ``substeps`` samples.
    gait : CommandedUndulation
        Its reference.
    physical : ndarray
        The action in physical units.
    substeps : int
        PD samples per env step (gait).

    Returns
    -------
    diverged : bool
        Whether the plant diverged.
    effort : float
        Mean ``sum(u^2)`` of the step's samples [(N m)^2].
    """
    if isinstance(controller, HeldTorque):
        controller.torque = physical
        return advance(loop, 1)
    amplitude, frequency_hz, offset = physical
    omega = 2.0 * math.pi * frequency_hz
    gait.command(loop.time, amplitude=amplitude, frequency=omega, offset=offset)
    return advance(loop, substeps)
