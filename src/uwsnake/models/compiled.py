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

``rk4_lanes(x, u, w, h, n_steps, coef, half, active, sincos=0)``
    :func:`rk4_interval` of every active run, ``x`` advanced in place.
``dopri_lanes(x, u, w, duration, h, rtol, atol, coef, half, active, sincos=0) -> steps``
    :func:`dopri_interval` of every active run, ``x`` and ``h`` (B,) advanced in place.

The last argument, ``sincos``, chooses the links' sines and cosines: ``SINCOS_MODES["libm"]``
= 0, the default, the C library's (the single-run kernels' calls, hence their bits), which
the lanes compute in vector registers where glibc's algorithm is reproduced bit for bit
(:func:`libm_vectorised`; else they call the library, at about twice the cost per run);
``SINCOS_MODES["polynomial"]`` = 1, a polynomial within 1 ulp of the library's sine and
cosine (about 3 % of them differ, by that ulp), so a run's result differs from the library
mode's by the integration's rounding (docs/model.md, "Sines and cosines in the vector
lanes"); in both modes a run's bits do not depend on its batch, lane or B.
At n = 9 a run in lanes costs 0.15-0.18 of a run alone in the library mode (vectorised),
0.12-0.15 in the polynomial mode and 0.35-0.41 where the library is called.

``libm_vectorised() -> bool``
    Whether the library mode computes the sines and cosines in the lanes on this machine
    (x86-64 glibc 2.28 or later with FMA, measured at import), not by calling the library.
"""

from uwsnake.models._full_integrators import dopri_interval, rk4_interval
from uwsnake.models._full_kernel import (
    MAX_ADAPTIVE_STEPS,
    N_COEF,
    accelerations_along,
    max_abs,
    state_derivative,
)
from uwsnake.models._glibc_sincos import reproduces_library
from uwsnake.models._lane_integrators import dopri_lanes, rk4_lanes
from uwsnake.models._lane_kernel import LANES, MAX_LANE_LINKS

#: The lane kernels' sine and cosine, by name: the value to pass as their ``sincos``.
SINCOS_MODES: dict[str, int] = {"libm": 0, "polynomial": 1}


def libm_vectorised() -> bool:
    """Whether the lanes compute the C library's sines and cosines here, not call them.

    True where glibc's ``sincos`` is reproduced bit for bit (x86-64, glibc 2.28 or later, a
    processor with FMA; measured once per process on about 17 000 angles).

    Returns
    -------
    bool
        True if ``SINCOS_MODES["libm"]`` runs in the vector lanes on this machine.
    """
    return reproduces_library()


__all__ = [
    "LANES",
    "MAX_ADAPTIVE_STEPS",
    "MAX_LANE_LINKS",
    "N_COEF",
    "SINCOS_MODES",
    "accelerations_along",
    "dopri_interval",
    "dopri_lanes",
    "libm_vectorised",
    "max_abs",
    "rk4_interval",
    "rk4_lanes",
    "state_derivative",
]
