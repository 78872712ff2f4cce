"""A gait with a piecewise-constant heading reference (paper Sec. 4.1, Fig. 7)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import KW_ONLY, dataclass, field

import numpy as np

from uwsnake.references.gaits import Reference

__all__ = ["HeadingSchedule"]


@dataclass(frozen=True)
class HeadingSchedule:
    """A gait with a piecewise-constant heading reference ``varphi_0(t)``.

    ``varphi_0 = headings[i]`` for ``times[i-1] <= t < times[i]`` (``headings[0]`` before
    ``times[0]``, ``headings[-1]`` from ``times[-1]`` on); paper Sec. 4.1, Fig. 7:
    ``HeadingSchedule(gait, (40.0, 80.0), headings=(0.0, pi/6, 0.0))``.

    Parameters
    ----------
    gait : callable
        Joint reference generator ``gait(t) -> Reference`` (e.g.
        :class:`~uwsnake.references.gaits.LateralUndulation`); its ``tabulate`` is used when
        present.
    times : sequence of float
        Switching instants [s], finite and strictly increasing (may be empty).
    headings : sequence of float
        ``len(times) + 1`` finite headings [rad] (keyword-only).
    """

    gait: Callable[[float], Reference]
    times: tuple[float, ...]
    _: KW_ONLY
    headings: tuple[float, ...]
    _times: np.ndarray = field(init=False, repr=False, compare=False)
    _headings: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not callable(self.gait):
            raise ValueError(f"gait={self.gait!r} is not a reference generator; valid: gait(t)")
        times = np.asarray(self.times, dtype=float).reshape(-1)
        headings = np.asarray(self.headings, dtype=float).reshape(-1)
        if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
            raise ValueError(
                f"times={self.times!r} is out of range; valid: finite and strictly increasing [s]"
            )
        if headings.size != times.size + 1 or not np.all(np.isfinite(headings)):
            raise ValueError(
                f"headings={self.headings!r} is out of range; valid: {times.size + 1} finite "
                f"angles [rad] (one per interval of times={self.times!r})"
            )
        object.__setattr__(self, "times", tuple(times.tolist()))
        object.__setattr__(self, "headings", tuple(headings.tolist()))
        object.__setattr__(self, "_times", times)
        object.__setattr__(self, "_headings", headings)

    def heading(self, t: float | np.ndarray) -> float | np.ndarray:
        """Return ``varphi_0(t)`` [rad] (an array for an array ``t``).

        Parameters
        ----------
        t : float or numpy.ndarray
            Time(s) [s].

        Returns
        -------
        float or numpy.ndarray
            The scheduled heading [rad]: a float for a scalar ``t``, else of ``t``'s shape.
        """
        index = np.searchsorted(self._times, t, side="right")
        value = self._headings[index]
        return float(value) if np.ndim(value) == 0 else value

    def __call__(self, t: float) -> Reference:
        """Return the gait reference at ``t`` with ``heading = varphi_0(t)``."""
        return self.gait(t)._replace(heading=self.heading(t))

    def tabulate(self, times: float | np.ndarray) -> Reference:
        """Return the references at ``times``; ``heading`` is an array of shape (len(times),).

        Parameters
        ----------
        times : float or numpy.ndarray
            Times [s], shape (len(times),).

        Returns
        -------
        Reference
            The gait's joint references, shape (len(times), n - 1), and ``heading`` [rad].
        """
        times = np.asarray(times, dtype=float)
        if hasattr(self.gait, "tabulate"):
            table = self.gait.tabulate(times)
        else:
            rows = [self.gait(t) for t in np.atleast_1d(times)]
            table = Reference(*(np.array([r[i] for r in rows]) for i in range(3)))
        return table._replace(heading=self.heading(times))
