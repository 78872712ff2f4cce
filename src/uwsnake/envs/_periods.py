"""One robot's samples in ``uwsnake/Swim-v0``'s two action types, as the compiled step runs them.

A torque action is held: ``_held_command`` is ``centre + half clip(a, -1, 1)`` and
``_torque_period`` one sample of it over ``substeps`` RK4 steps. A gait action is tracked by
the joint PD: ``_pd_command`` is its linear form's static gain ``u = D v`` and
``_gait_period`` its samples on a tabulated reference. Both pass the pipeline's actuator stage
(:func:`uwsnake.sim.actuators.actuator_stage`) and integrate with the pipeline's RK4
(:func:`uwsnake.models.compiled.rk4_interval`); ``_diverged`` is ``Simulation.diverged``.
:mod:`uwsnake.envs.kernel` runs the periods one robot at a time, and the commands of a batch
whose plants advance together in vector lanes.
"""

from __future__ import annotations

import numpy as np

from uwsnake._compiled import njit
from uwsnake.models.compiled import max_abs, rk4_interval
from uwsnake.sim.actuators import actuator_stage

__all__ = ["sum_squares"]


@njit(cache=True, inline="always")
def sum_squares(u):
    """``sum(u_i^2)`` [(N m)^2]: the effort of one sample (the Rewards' control cost).

    Parameters
    ----------
    u : ndarray, shape (n - 1,)
        The torques of the sample [N m].
    """
    total = 0.0
    for i in range(u.shape[0]):
        total += u[i] * u[i]
    return total


@njit(cache=True, inline="always")
def _diverged(x, max_rate):
    """``Simulation.diverged``: a rate beyond ``max_rate`` or a non-finite state."""
    n = (x.shape[0] - 4) // 2
    return not max_abs(x, n + 2) <= max_rate


@njit(cache=True, inline="always")
def _held_command(action, centre, half, command):
    """The held torque ``centre + half clip(a, -1, 1)`` of an action (the env's scale)."""
    for i in range(action.shape[0]):
        command[i] = centre[i] + half[i] * min(max(action[i], -1.0), 1.0)


@njit(cache=True, inline="always")
def _pd_command(x, gain, angles, rates, v, command):
    """The joint PD's torque ``u = D v`` at state ``x`` and one reference sample."""
    n = (x.shape[0] - 4) // 2
    k = n - 1
    for i in range(k):  # v = [phi; dphi; phi_ref; dphi_ref] (JointPD's LinearForm input)
        v[i] = x[i] - x[i + 1]
        v[k + i] = x[n + 2 + i] - x[n + 3 + i]
        v[2 * k + i] = angles[i]
        v[3 * k + i] = rates[i]
    for i in range(k):  # u = D v (the static gain of LinearForm)
        acc = 0.0
        for c in range(4 * k):
            acc += gain[i, c] * v[c]
        command[i] = acc


@njit(cache=True)
def _torque_period(x, action, centre, half, actuators, count, limited, delivered, model, h, sub):
    """One sample of the held torque ``centre + half clip(a)``: (state, effort ``sum(u^2)``)."""
    limit, rate_step, efficiency, previous, queue = actuators
    no_rate, coef, geometry = model
    command = np.empty(action.shape[0])
    _held_command(action, centre, half, command)
    actuator_stage(
        command, limit, rate_step, efficiency, previous, queue, count, limited, delivered
    )
    x_next = rk4_interval(x, delivered, no_rate, h, sub, coef, geometry)
    return x_next, sum_squares(limited)


@njit(cache=True)
def _gait_period(x, gain, angles, rates, actuators, count, limited, delivered, model, h, bound):
    """``len(angles)`` samples of the joint PD on the tabulated reference (one step).

    Returns (state, diverged, mean effort, samples done); the state is the last finite one.
    """
    limit, rate_step, efficiency, previous, queue = actuators
    no_rate, coef, geometry = model
    n = (x.shape[0] - 4) // 2
    k = n - 1
    v = np.empty(4 * k)
    command = np.empty(k)
    effort = 0.0
    samples = angles.shape[0]
    for j in range(samples):
        _pd_command(x, gain, angles[j], rates[j], v, command)
        actuator_stage(
            command, limit, rate_step, efficiency, previous, queue, count + j, limited, delivered
        )
        effort += sum_squares(limited)
        x_next = rk4_interval(x, delivered, no_rate, h, 1, coef, geometry)
        if _diverged(x_next, bound):
            return x, True, effort / (j + 1), j
        x = x_next
    return x, False, effort / samples, samples
