"""The state vector's layout, named once: ``x = [theta (n), p (2), dtheta (n), dp (2)]``."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from uwsnake.deprecation import keyword_only_after
from uwsnake.validation import check_integer

__all__ = ["StateLayout"]


@dataclass(frozen=True)
class StateLayout:
    """Named slices of the full state of an n-link robot (docs/conventions.md).

    Every accessor takes a state of shape ``(2n + 4,)`` or a stack ``(..., 2n + 4)`` and
    returns a view (slices) or a new array (joint quantities).

    Parameters
    ----------
    n_links : int
        Number of links n (>= 2).

    Examples
    --------
    >>> layout = StateLayout(9)
    >>> layout.size, layout.link_rates
    (22, slice(11, 20, None))
    """

    n_links: int

    def __post_init__(self) -> None:
        check_integer("n_links", self.n_links, minimum=2)

    @property
    def size(self) -> int:
        """Length ``2n + 4`` of the state."""
        return 2 * self.n_links + 4

    @property
    def n_joints(self) -> int:
        """Number of joints ``n - 1`` (the length of the torque and joint-angle vectors)."""
        return self.n_links - 1

    @property
    def link_angles(self) -> slice:
        """Absolute link angles theta [rad]."""
        return slice(0, self.n_links)

    @property
    def position(self) -> slice:
        """CM position p [m]."""
        return slice(self.n_links, self.n_links + 2)

    @property
    def link_rates(self) -> slice:
        """Link angular rates dtheta [rad/s]."""
        return slice(self.n_links + 2, 2 * self.n_links + 2)

    @property
    def velocity(self) -> slice:
        """CM velocity dp [m/s]."""
        return slice(2 * self.n_links + 2, 2 * self.n_links + 4)

    @property
    def rates(self) -> slice:
        """Every rate entry ``[dtheta, dp]`` (what the divergence bound watches)."""
        return slice(self.n_links + 2, 2 * self.n_links + 4)

    @cached_property
    def joint_matrix(self) -> np.ndarray:
        """Difference matrix D (n - 1, n): ``phi = D theta`` (joint i between links i, i + 1)."""
        n = self.n_links
        return np.eye(n - 1, n) - np.eye(n - 1, n, 1)

    def joint_angles(self, x: np.ndarray) -> np.ndarray:
        """Joint angles ``phi = D theta`` [rad], shape (..., n - 1).

        Parameters
        ----------
        x : ndarray, shape (..., 2n + 4)
            Full state(s).

        Returns
        -------
        ndarray, shape (..., n - 1)
            ``phi`` [rad].
        """
        phi: np.ndarray = np.asarray(x)[..., self.link_angles] @ self.joint_matrix.T
        return phi

    def joint_rates(self, x: np.ndarray) -> np.ndarray:
        """Joint rates ``dphi = D dtheta`` [rad/s], shape (..., n - 1).

        Parameters
        ----------
        x : ndarray, shape (..., 2n + 4)
            Full state(s).

        Returns
        -------
        ndarray, shape (..., n - 1)
            ``dphi`` [rad/s].
        """
        dphi: np.ndarray = np.asarray(x)[..., self.link_rates] @ self.joint_matrix.T
        return dphi

    def joint_state(self, x: np.ndarray) -> np.ndarray:
        """What the joint encoders read: ``[phi; dphi]``, shape (..., 2n - 2).

        Parameters
        ----------
        x : ndarray, shape (..., 2n + 4)
            Full state(s).

        Returns
        -------
        ndarray, shape (..., 2n - 2)
            ``[phi; dphi]`` [rad, rad/s].
        """
        return np.concatenate([self.joint_angles(x), self.joint_rates(x)], axis=-1)

    def heading(self, x: np.ndarray) -> np.ndarray | float:
        """Heading ``varphi = e^T theta / n`` [rad] (docs/errata.md, erratum 1).

        Parameters
        ----------
        x : ndarray, shape (..., 2n + 4)
            Full state(s).

        Returns
        -------
        float or ndarray, shape (...)
            ``varphi`` [rad] of each state.
        """
        varphi: np.ndarray | float = np.asarray(x)[..., self.link_angles].mean(axis=-1)
        return varphi

    @keyword_only_after
    def straight(
        self,
        heading: float = 0.0,
        *,
        position: Sequence[float] = (0.0, 0.0),
        velocity: Sequence[float] = (0.0, 0.0),
    ) -> np.ndarray:
        """A straight robot at rest in its joints: every link at ``heading`` [rad].

        Parameters
        ----------
        heading : float
            Every link's angle [rad].
        position : tuple of float
            Keyword-only. CM position (x, y) [m].
        velocity : tuple of float
            Keyword-only. CM velocity [m/s].

        Returns
        -------
        ndarray, shape (2n + 4,)
            The state (joint angles and rates zero).
        """
        x = np.zeros(self.size)
        x[self.link_angles] = heading
        x[self.position] = position
        x[self.velocity] = velocity
        return x
