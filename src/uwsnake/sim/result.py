"""The labelled time series every simulation returns."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uwsnake.models.layout import StateLayout
from uwsnake.params import SnakeParams
from uwsnake.sim.recorder import read_rows, spans

__all__ = ["WINDOW_ROWS", "Result"]

#: Rows per window of :meth:`Result.windows` (what post-processing holds at once).
WINDOW_ROWS = 10_000


@dataclass(frozen=True)
class Result:
    """One simulation run, sampled at the controller's instants ``t_k = t0 + k T``.

    Attributes
    ----------
    time : ndarray, shape (N,)
        Sample instants [s].
    states : ndarray, shape (N, 2n + 4)
        True plant state ``[theta, p, dtheta, dp]`` at ``time``.
    torques : ndarray, shape (N, n - 1)
        Joint torques applied from ``t_k`` to ``t_{k+1}`` (after saturation) [N m].
    joint_references : ndarray, shape (N, n - 1), or None
        The gait's joint-angle references phi_ref [rad].
    heading_references : ndarray, shape (N,), or None
        The desired heading varphi_0 [rad], where the reference has one.
    signals : dict of str to ndarray, shape (N, k)
        What the controller (and disturbance) logged, by name.
    params : SnakeParams
        The plant's parameters.
    sample_time : float
        Controller period T [s].
    metadata : dict
        Scenario name, seed, version and anything the caller adds.

    Notes
    -----
    A run recorded on disk (:class:`uwsnake.sim.recorder.DiskStore`, ``uwsnake run`` of a
    long run) holds read-only memory maps: every property works, but takes the whole run
    into memory; :meth:`windows` and :meth:`decimated` read it a window at a time.
    """

    time: np.ndarray
    states: np.ndarray
    torques: np.ndarray
    joint_references: np.ndarray | None
    heading_references: np.ndarray | None
    signals: dict[str, np.ndarray]
    params: SnakeParams
    sample_time: float
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def n_links(self) -> int:
        """Number of links n."""
        return self.params.n_links

    @property
    def link_angles(self) -> np.ndarray:
        """Absolute link angles theta [rad], shape (N, n)."""
        return self.states[:, : self.n_links]

    @property
    def layout(self) -> StateLayout:
        """The named slices of :attr:`states`."""
        return StateLayout(self.n_links)

    @property
    def joint_angles(self) -> np.ndarray:
        """Joint angles ``phi = D theta`` [rad], shape (N, n - 1)."""
        return self.layout.joint_angles(self.states)

    @property
    def joint_rates(self) -> np.ndarray:
        """Joint rates ``dphi = D dtheta`` [rad/s], shape (N, n - 1)."""
        return self.layout.joint_rates(self.states)

    @property
    def heading(self) -> np.ndarray:
        """Heading ``varphi = mean(theta)`` [rad], shape (N,)."""
        heading: np.ndarray = self.link_angles.mean(axis=1)
        return heading

    @property
    def cm_position(self) -> np.ndarray:
        """CM position p [m], shape (N, 2)."""
        return self.states[:, self.layout.position]

    @property
    def cm_velocity(self) -> np.ndarray:
        """CM velocity dp [m/s], shape (N, 2)."""
        return self.states[:, self.layout.velocity]

    def after(self, t_start: float) -> np.ndarray:
        """Boolean mask of the samples with ``time >= t_start``.

        Parameters
        ----------
        t_start : float
            The first instant kept [s].

        Returns
        -------
        ndarray of bool, shape (N,)
            True where ``time >= t_start``.

        Examples
        --------
        >>> import numpy as np
        >>> from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
        >>> from uwsnake.control import JointPD
        >>> model = FullModel(SnakeParams.paper())
        >>> result = simulate(model, JointPD(9, 0.01), LateralUndulation(8), duration=1.0)
        >>> late = result.after(0.5)
        >>> int(late.sum()), float(result.time[late][0])
        (51, 0.5)
        """
        return self.time >= t_start - 1e-12 * max(1.0, abs(t_start))

    @property
    def streamed(self) -> bool:
        """Whether the arrays are memory maps of files (a run recorded on disk)."""
        return isinstance(self.states, np.memmap)

    def window(self, start: int, stop: int) -> Result:
        """Rows ``start..stop - 1`` as a Result held in memory (the same metadata).

        Parameters
        ----------
        start, stop : int
            The half-open row range.

        Returns
        -------
        Result
            The rows, signals included.
        """
        heading = self.heading_references
        return Result(
            time=read_rows(self.time, start, stop),
            states=read_rows(self.states, start, stop),
            torques=read_rows(self.torques, start, stop),
            joint_references=None
            if self.joint_references is None
            else read_rows(self.joint_references, start, stop),
            heading_references=None if heading is None else read_rows(heading, start, stop),
            signals={name: read_rows(v, start, stop) for name, v in self.signals.items()},
            params=self.params,
            sample_time=self.sample_time,
            metadata=self.metadata,
        )

    def windows(self, size: int | None = None) -> Iterator[tuple[int, Result]]:
        """``(start, window)``: consecutive windows of ``size`` rows covering the run.

        By default a run on disk comes in windows of :data:`WINDOW_ROWS` rows, a run in memory
        as one window (itself).

        Parameters
        ----------
        size : int, optional
            Rows per window (default: as above).

        Yields
        ------
        tuple of (int, Result)
            The first row of the window and the window as a Result.
        """
        rows = len(self.time)
        if size is None and not self.streamed:
            yield 0, self
            return
        for start, stop in spans(rows, size or WINDOW_ROWS):
            yield start, self.window(start, stop)

    def decimated(self, step: int) -> Result:
        """Every ``step``-th sample (and the last one), in memory; ``step=1``: ``self``.

        Parameters
        ----------
        step : int
            Keep one sample in ``step``.

        Returns
        -------
        Result
            The decimated run.
        """
        if step <= 1:
            return self
        parts = []
        for start, part in self.windows():
            parts.append(part.window_rows(np.arange(-start % step, len(part.time), step)))
        last = len(self.time) - 1
        if last % step:
            parts.append(self.window(last, last + 1))
        return _concatenate(parts)

    def window_rows(self, rows: np.ndarray) -> Result:
        """The samples ``rows`` (indices) of a Result in memory.

        Parameters
        ----------
        rows : ndarray of int or slice
            The row indices to keep.

        Returns
        -------
        Result
            A Result of those samples (the same parameters and metadata).
        """
        heading = self.heading_references
        return Result(
            time=self.time[rows],
            states=self.states[rows],
            torques=self.torques[rows],
            joint_references=None
            if self.joint_references is None
            else self.joint_references[rows],
            heading_references=None if heading is None else heading[rows],
            signals={name: values[rows] for name, values in self.signals.items()},
            params=self.params,
            sample_time=self.sample_time,
            metadata=self.metadata,
        )


def _concatenate(parts: list[Result]) -> Result:
    """The samples of ``parts`` (consecutive pieces of one run) as one Result."""
    first = parts[0]

    def joined(get: Callable[[Result], np.ndarray]) -> np.ndarray:
        return np.concatenate([get(part) for part in parts])

    def joined_or_none(get: Callable[[Result], np.ndarray | None]) -> np.ndarray | None:
        values = [value for value in map(get, parts) if value is not None]
        return None if get(first) is None else np.concatenate(values)

    return Result(
        time=joined(lambda p: p.time),
        states=joined(lambda p: p.states),
        torques=joined(lambda p: p.torques),
        joint_references=joined_or_none(lambda p: p.joint_references),
        heading_references=joined_or_none(lambda p: p.heading_references),
        signals={name: np.concatenate([p.signals[name] for p in parts]) for name in first.signals},
        params=first.params,
        sample_time=first.sample_time,
        metadata=first.metadata,
    )
