"""Line-of-sight path-following guidance: plain and integral LOS, straight lines and waypoints.

Kelasidi, Pettersen, Gravdahl (2014), "Integral line-of-sight for path following of underwater
snake robots" (IEEE CCA), after Børhaug, Pavlov, Pettersen (2008). For a path along the x axis
the heading reference and the integral state are

    varphi_ref = -arctan((p_y + sigma y_int) / Delta),
    dy_int/dt  = Delta p_y / ((p_y + sigma y_int)^2 + Delta^2),

with look-ahead distance ``Delta`` [m] and integral gain ``sigma`` [-] (``sigma = 0``: plain
LOS). A segment from waypoint ``w_k`` to ``w_{k+1}`` is handled in its own frame: path angle
``alpha_k = atan2(w_{k+1} - w_k)``, cross-track error ``e = -(p_x - x_k) sin alpha_k +
(p_y - y_k) cos alpha_k`` (left of the path positive) and ``varphi_ref = alpha_k -
arctan((e + sigma y_int) / Delta)``.

Sensor: the guidance uses the **measured CM position** ``p = (p_x, p_y)`` of the full state
given to the controller (assumed available, e.g. from acoustic positioning), sampled with the
controller's period T. The guidance supplies ``reference.heading`` to a direction controller
(:class:`~uwsnake.control.orientation.OrientationL1Controller` or
:class:`~uwsnake.control.heading.HeadingController`) through
:class:`~uwsnake.control.guided.GuidedController`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from uwsnake.validation import check_array, check_real

__all__ = [
    "LOOKAHEAD_RANGE",
    "StraightLineLOS",
    "WaypointLOS",
    "integral_step",
    "los_heading",
]

#: Valid look-ahead distances [m]: the ILOS integral step cubes it, which must stay a normal
#: float (far wider than any robot needs).
LOOKAHEAD_RANGE = (1e-100, 1e100)


def los_heading(cross_track: float, integral: float, *, lookahead: float, sigma: float) -> float:
    """Return the (I)LOS heading relative to the path, ``-arctan((e + sigma y_int)/Delta)``.

    Parameters
    ----------
    cross_track : float
        Cross-track error ``e`` [m] (left of the path positive).
    integral : float
        Integral state ``y_int`` [m].
    lookahead : float
        ``Delta`` [m], > 0.
    sigma : float
        Integral gain, >= 0.

    Returns
    -------
    float
        Heading relative to the path direction [rad], in ``(-pi/2, pi/2)``.
    """
    return -math.atan((cross_track + sigma * integral) / lookahead)  # Kelasidi 2014 ILOS


def integral_step(
    integral: float, cross_track: float, *, lookahead: float, sigma: float, dt: float
) -> float:
    """Advance ``dy_int/dt = Delta e / ((e + sigma y_int)^2 + Delta^2)`` by ``dt``, exactly.

    The cross-track error is held over the step (sampled guidance). With ``z = e + sigma
    y_int``, ``d(z^3/3 + Delta^2 z)/dt = sigma Delta e`` is constant, so ``z(t + dt)`` is the
    real root of ``z^3 + 3 Delta^2 z = Q`` with ``Q = z^3 + 3 Delta^2 z + 3 sigma Delta e dt``:
    ``z = 2 Delta sinh(asinh(Q / (2 Delta^3)) / 3)``. For ``sigma = 0``, ``z`` is constant and
    ``y_int`` grows linearly.

    Parameters
    ----------
    integral : float
        ``y_int`` [m] at the start of the step.
    cross_track : float
        Cross-track error ``e`` [m], held.
    lookahead : float
        ``Delta`` [m], > 0.
    sigma : float
        Integral gain, >= 0.
    dt : float
        Step [s].

    Returns
    -------
    float
        ``y_int`` [m] at the end of the step.
    """
    e, delta = cross_track, lookahead
    if sigma == 0.0:
        return integral + dt * delta * e / (e * e + delta * delta)  # Kelasidi 2014 ILOS, sigma=0
    z = e + sigma * integral
    try:
        q = z**3 + 3.0 * delta**2 * z + 3.0 * sigma * delta * e * dt  # d(z^3/3 + D^2 z) = s D e dt
        z_next = 2.0 * delta * math.sinh(math.asinh(q / (2.0 * delta**3)) / 3.0)  # cubic root
    except (OverflowError, ZeroDivisionError):
        raise ValueError(
            f"ILOS integral step: lookahead={delta!r} m with cross-track error {e!r} m and "
            f"integral {integral!r} m is beyond floating point; valid: lengths within about "
            "1e-100 to 1e100 m"
        ) from None
    return (z_next - e) / sigma


class WaypointLOS:
    """(I)LOS guidance along the segments of a waypoint list.

    Parameters
    ----------
    waypoints : array_like, shape (m, 2)
        Waypoints [m], m >= 2, consecutive ones distinct.
    lookahead : float
        Look-ahead distance ``Delta`` [m], within :data:`LOOKAHEAD_RANGE`.
    sigma : float
        Integral gain (0: plain LOS), >= 0.
    acceptance_radius : float
        Radius ``R`` [m] of the circle of acceptance, > 0.

    Notes
    -----
    Segment switching: the guidance follows segment k (from waypoint k to k + 1) until the
    measured CM is within ``R`` of waypoint k + 1, then switches to segment k + 1 and resets the
    integral state to 0 (the integral compensates a disturbance in the old segment's frame).
    At the last waypoint: once within ``R`` of it, ``finished`` becomes True and the guidance
    keeps steering along the last segment's direction, onto its extension beyond the last
    waypoint (the robot swims on along that line; there is no station keeping).
    """

    def __init__(
        self,
        waypoints: Sequence[Sequence[float]] | np.ndarray,
        lookahead: float,
        *,
        sigma: float = 0.0,
        acceptance_radius: float = 0.5,
    ) -> None:
        shape = np.shape(waypoints)
        if len(shape) != 2 or shape[1] != 2 or shape[0] < 2:
            raise ValueError(
                f"waypoints={waypoints!r} has shape {shape}; valid: shape (m >= 2, 2) [m]"
            )
        points = check_array("waypoints", waypoints, shape=shape, unit="m")
        steps = np.diff(points, axis=0)
        if np.any(np.hypot(steps[:, 0], steps[:, 1]) == 0):
            raise ValueError(
                f"waypoints={points.tolist()!r} repeats a point; valid: consecutive waypoints "
                "distinct"
            )
        self.waypoints = points
        shortest, longest = LOOKAHEAD_RANGE  # the ILOS step cubes it: keep a normal float
        self.lookahead = check_real(
            "lookahead", lookahead, minimum=shortest, maximum=longest, unit="m"
        )
        self.sigma = check_real("sigma", sigma, minimum=0.0)
        self.acceptance_radius = check_real(
            "acceptance_radius", acceptance_radius, positive=True, unit="m"
        )
        self.path_angles = np.arctan2(steps[:, 1], steps[:, 0])
        self.reset()

    def reset(self, position: Sequence[float] | np.ndarray | None = None) -> None:
        """Start on the first segment with a zero integral state.

        Parameters
        ----------
        position : sequence of float or ndarray, optional
            The CM position (x, y) [m] at the start; unused here (the state starts the same
            anywhere), accepted so every guidance law resets alike.
        """
        self.segment = 0
        self.integral = 0.0
        self.finished = False
        self.cross_track = 0.0
        self.integral_used = 0.0

    def cross_track_error(self, position: Sequence[float] | np.ndarray) -> float:
        """Return the cross-track error [m] of ``position`` to the active segment's line.

        Parameters
        ----------
        position : sequence of float or ndarray
            The CM position (x, y) [m].

        Returns
        -------
        float
            The signed distance [m] to the line through the segment (left of it positive).
        """
        x0, y0 = self.waypoints[self.segment]
        alpha = self.path_angles[self.segment]
        # cross-track error in the segment frame (left positive)
        return -(position[0] - x0) * math.sin(alpha) + (position[1] - y0) * math.cos(alpha)

    def step(self, position: Sequence[float] | np.ndarray, dt: float) -> float:
        """Return the heading reference [rad] for ``position``; advance the state by ``dt``.

        Parameters
        ----------
        position : sequence of float or ndarray
            The CM position (x, y) [m].
        dt : float
            The time to the next call [s].

        Returns
        -------
        float
            The heading reference ``varphi_ref`` [rad]: the segment's angle plus the (I)LOS
            correction.
        """
        last = len(self.waypoints) - 1
        target = self.waypoints[self.segment + 1]
        if math.hypot(position[0] - target[0], position[1] - target[1]) <= self.acceptance_radius:
            if self.segment + 1 < last:
                self.segment += 1
                self.integral = 0.0
            else:
                self.finished = True
        e = self.cross_track_error(position)
        self.cross_track = e
        alpha = float(self.path_angles[self.segment])
        self.integral_used = self.integral
        heading = alpha + los_heading(e, self.integral, lookahead=self.lookahead, sigma=self.sigma)
        self.integral = integral_step(
            self.integral, e, lookahead=self.lookahead, sigma=self.sigma, dt=dt
        )
        return heading


class StraightLineLOS(WaypointLOS):
    """(I)LOS guidance for the straight path along the x axis (``y = 0``, towards +x).

    ``varphi_ref = -arctan((p_y + sigma y_int) / Delta)`` (Kelasidi et al. 2014); never
    finishes.

    Parameters
    ----------
    lookahead : float
        Look-ahead distance ``Delta`` [m], > 0.
    sigma : float
        Integral gain (0: plain LOS), >= 0.
    """

    def __init__(self, lookahead: float, sigma: float = 0.0) -> None:
        super().__init__([[0.0, 0.0], [1.0, 0.0]], lookahead, sigma=sigma, acceptance_radius=1.0)

    def step(self, position: Sequence[float] | np.ndarray, dt: float) -> float:
        """Return ``varphi_ref`` [rad] for ``position``; advance ``y_int`` by ``dt``.

        Parameters
        ----------
        position : sequence of float or ndarray
            The CM position (x, y) [m]; ``y`` is the cross-track error.
        dt : float
            The time to the next call [s].

        Returns
        -------
        float
            The heading reference ``varphi_ref`` [rad].
        """
        e = float(position[1])  # cross-track error of the x axis
        self.cross_track = e
        self.integral_used = self.integral
        heading = los_heading(e, self.integral, lookahead=self.lookahead, sigma=self.sigma)
        self.integral = integral_step(
            self.integral, e, lookahead=self.lookahead, sigma=self.sigma, dt=dt
        )
        return heading
