"""The labelled time series every simulation returns."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from uwsnake.models.layout import StateLayout
from uwsnake.params import SnakeParams

__all__ = ["Result"]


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
    """

    time: np.ndarray
    states: np.ndarray
    torques: np.ndarray
    joint_references: np.ndarray | None
    heading_references: np.ndarray | None
    signals: dict[str, np.ndarray]
    params: SnakeParams
    sample_time: float
    metadata: dict = field(default_factory=dict)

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
        return self.link_angles.mean(axis=1)

    @property
    def cm_position(self) -> np.ndarray:
        """CM position p [m], shape (N, 2)."""
        return self.states[:, self.layout.position]

    @property
    def cm_velocity(self) -> np.ndarray:
        """CM velocity dp [m/s], shape (N, 2)."""
        return self.states[:, self.layout.velocity]

    def after(self, t_start: float) -> np.ndarray:
        """Boolean mask of the samples with ``time >= t_start``."""
        return self.time >= t_start - 1e-12 * max(1.0, abs(t_start))
