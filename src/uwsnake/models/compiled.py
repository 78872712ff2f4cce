"""The public door to the compiled model, for loops compiled with numba in other packages.

A compiled closed loop (``uwsnake.sim``) calls these functions from inside its own ``@njit``
code, with the packed coefficients :attr:`uwsnake.models.FullModel.coefficient_vector` (or
:meth:`~uwsnake.models.FullModel.coefficients` of another parameter set) and the geometry
:attr:`~uwsnake.models.FullModel.geometry` (the links' half-lengths, shape (n,): a loop reads
the number of links from it). Their arguments are plain arrays; each right-hand side costs
O(n) (docs/model.md, "The O(n) formulation"):

``rk4_interval(x, u, w, h, n_steps, coef, geometry) -> x_next``
    ``n_steps`` classical RK4 steps of size ``h`` with torque ``u`` (n - 1) and
    state-rate term ``w`` (2n + 4) held.
``state_derivative(x, u, w, coef, geometry, out)``
    ``dx/dt`` into ``out`` (paper App. A; Kelasidi et al. 2014).
``accelerations_along(states, torques, coef, geometry, out)``
    The accelerations of every row of a recorded run.
``dopri_interval(x, u, w, duration, h, rtol, atol, coef, geometry) -> (x_next, h_next, steps)``
    Dormand-Prince 5(4) with error control over ``duration`` (``steps = -1``: it needed more
    than ``MAX_ADAPTIVE_STEPS``, a stiff plant).
``max_abs(x, start) -> float``
    ``max |x[start:]|`` (NaN if any entry is NaN): the divergence check.

B independent runs of one robot size at once, one run per vector lane (structure of arrays:
``x[component, run]`` (2n + 4, B), ``u[joint, run]``, ``coef[COEF_*, run]``; ``half`` is the
links' half-length, ``geometry[0]``; ``active`` (B,) bool leaves a run alone when False); each
run's result is the single-run function's, bit for bit, whatever its batch, lane or B
(robots of at most ``MAX_LANE_LINKS`` links: a block of ``LANES`` runs is kept on the stack;
a batch is best a multiple of ``LANES``, as the last block is padded with idle lanes):

``rk4_lanes(x, u, w, h, n_steps, coef, half, active)``
    :func:`rk4_interval` of every active run, ``x`` advanced in place.
``dopri_lanes(x, u, w, duration, h, rtol, atol, coef, half, active) -> steps``
    :func:`dopri_interval` of every active run, ``x`` and ``h`` (B,) advanced in place.
"""

from uwsnake.models._full_integrators import dopri_interval, rk4_interval
from uwsnake.models._full_kernel import (
    MAX_ADAPTIVE_STEPS,
    N_COEF,
    accelerations_along,
    max_abs,
    state_derivative,
)
from uwsnake.models._lane_integrators import dopri_lanes, rk4_lanes
from uwsnake.models._lane_kernel import LANES, MAX_LANE_LINKS

__all__ = [
    "LANES",
    "MAX_ADAPTIVE_STEPS",
    "MAX_LANE_LINKS",
    "N_COEF",
    "accelerations_along",
    "dopri_interval",
    "dopri_lanes",
    "max_abs",
    "rk4_interval",
    "rk4_lanes",
    "state_derivative",
]
