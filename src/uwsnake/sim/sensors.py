"""The sensor stage: what the controller measures of the true state (noise, quantisation).

A sensor is a callable ``sensor(t, x, rng) -> measured x``; a simulation applies its sensors
in the order given. Joint sensors act on the joint angles and rates ``[D theta; D dtheta]``
along ``T = D^T (D D^T)^{-1}`` (``D T = I``, ``e^T T = 0``), so the heading and its rate are
measured exactly (docs/conventions.md).
"""

from __future__ import annotations

import numpy as np

from uwsnake.deprecation import keyword_only_after
from uwsnake.models.chain import chain_matrices
from uwsnake.models.layout import StateLayout
from uwsnake.validation import check_array, check_real

__all__ = ["GaussianSensorNoise", "JointQuantiser", "JointSensorNoise"]


class GaussianSensorNoise:
    """Zero-mean Gaussian measurement noise on the full state.

    Parameters
    ----------
    std : float or ndarray, shape (2n + 4,)
        Standard deviation per state entry (units of the state), >= 0.
    """

    def __init__(self, std: float | np.ndarray) -> None:
        try:
            shape = np.shape(std)
        except ValueError:  # a ragged nesting of lists
            raise ValueError(f"std={std!r} is not an array; valid: finite floats >= 0") from None
        self.std = check_array("std", std, shape=shape, minimum=0.0)

    def __call__(self, t: float, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return the measured state ``x + std * N(0, 1)``."""
        measured: np.ndarray = x + self.std * rng.standard_normal(x.shape)
        return measured


class _JointSensor:
    """Common part of the joint sensors: the layout and the lift ``T`` to link angles."""

    def __init__(self, n_links: int) -> None:
        self.layout = StateLayout(n_links)
        self.n_links = n_links
        self._lift = np.array(chain_matrices(n_links).T)

    def _add_to_joints(self, x: np.ndarray, angles: np.ndarray, rates: np.ndarray) -> np.ndarray:
        measured = x.copy()
        measured[self.layout.link_angles] += self._lift @ angles
        measured[self.layout.link_rates] += self._lift @ rates
        return measured


class JointSensorNoise(_JointSensor):
    """Zero-mean Gaussian noise of the joint encoders (angles and rates).

    Parameters
    ----------
    n_links : int
        Number of links.
    angle_std : float
        Standard deviation of each joint-angle reading [rad], >= 0.
    rate_std : float
        Standard deviation of each joint-rate reading [rad/s], >= 0.

    Examples
    --------
    >>> import numpy as np
    >>> from uwsnake.sim import JointSensorNoise
    >>> sensor = JointSensorNoise(9, angle_std=0.01)
    >>> measured = sensor(0.0, np.zeros(22), np.random.default_rng(0))
    >>> measured.shape, bool(np.all(measured[9:] == 0.0))  # rates untouched (rate_std = 0)
    ((22,), True)
    """

    @keyword_only_after
    def __init__(self, n_links: int, angle_std: float = 0.0, *, rate_std: float = 0.0) -> None:
        super().__init__(n_links)
        self.angle_std = check_real("angle_std", angle_std, minimum=0.0, unit="rad")
        self.rate_std = check_real("rate_std", rate_std, minimum=0.0, unit="rad/s")

    def __call__(self, t: float, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return the measured state: joint readings ``phi + n_phi``, ``dphi + n_dphi``."""
        k = self.n_links - 1
        noise = rng.standard_normal(2 * k)
        return self._add_to_joints(x, self.angle_std * noise[:k], self.rate_std * noise[k:])


class JointQuantiser(_JointSensor):
    """Encoders of finite resolution: joint angles and rates rounded to their steps.

    Parameters
    ----------
    n_links : int
        Number of links.
    angle_step : float
        Resolution of a joint-angle reading [rad] (> 0), e.g. ``2 pi / 4096``.
    rate_step : float, optional
        Resolution of a joint-rate reading [rad/s] (> 0); rates exact if None.
    """

    @keyword_only_after
    def __init__(self, n_links: int, angle_step: float, *, rate_step: float | None = None) -> None:
        super().__init__(n_links)
        self.angle_step = check_real("angle_step", angle_step, positive=True, unit="rad")
        self.rate_step = (
            None if rate_step is None else check_real("rate_step", rate_step, positive=True)
        )

    def __call__(self, t: float, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return the measured state with the joint readings rounded to the steps."""
        phi, dphi = self.layout.joint_angles(x), self.layout.joint_rates(x)
        angles = self.angle_step * np.round(phi / self.angle_step) - phi
        rates = np.zeros_like(dphi)
        if self.rate_step is not None:
            rates = self.rate_step * np.round(dphi / self.rate_step) - dphi
        return self._add_to_joints(x, angles, rates)
