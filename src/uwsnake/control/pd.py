"""Joint PD control tracking a gait: the paper's comparison baseline (Sec. 1, Sec. 4.2)."""

from __future__ import annotations

import numpy as np

from uwsnake.control.base import Controller, LinearForm
from uwsnake.models.chain import chain_matrices
from uwsnake.references.gaits import Reference
from uwsnake.validation import check_integer, check_real

__all__ = ["DEFAULT_PD_GAINS", "JointPD"]

#: Default gains (N m/rad, N m s/rad) for the paper's robot at T = 0.01 s. The plant's joint
#: modes are slow (linearised eigenvalues near -7.2 1/s) and light, so the derivative gain is
#: limited by the sample-and-hold loop: the sampled closed loop (linearised about straight
#: swimming) leaves the unit circle for k_d > 0.09 N m s/rad whatever k_p in [0.5, 3]; 0.05
#: keeps a margin. k_p = 1.5 gives 0.026 rad RMS tracking of the pi/8, 0.3 pi rad/s gait and
#: about 0.10 m/s forward speed (benchmarks/bench_simulation.py).
DEFAULT_PD_GAINS = (1.5, 0.05)


class JointPD(Controller):
    """Decentralised PD joint control ``u = k_p (phi_ref - phi) + k_d (dphi_ref - dphi)``.

    Kelasidi et al. (2014) and Liljebäck et al. (2012), joint PD tracking of a gait reference.

    Parameters
    ----------
    n_links : int
        Number of links n (the controller drives n - 1 joints).
    sample_time : float
        Period T [s].
    proportional_gain, derivative_gain : float
        Gains k_p [N m/rad] and k_d [N m s/rad], each >= 0, keyword-only; default
        :data:`DEFAULT_PD_GAINS`.

    Notes
    -----
    :meth:`as_state_space` is the static system ``[phi; dphi; phi_ref; dphi_ref] -> u``
    (inputs ``phi[i]``, ``dphi[i]``, ``phi_ref[i]``, ``dphi_ref[i]``, outputs ``u[i]``).
    Around the simplified model the static gain from ``phi_ref`` to ``phi`` is
    ``k_p (k_p I + J1 M_v1)^-1``, the identity only at ``v_ref = 0`` (docs/interop.md).

    Examples
    --------
    >>> import numpy as np
    >>> from uwsnake import LateralUndulation
    >>> from uwsnake.control import JointPD
    >>> pd = JointPD(9, sample_time=0.01)  # gains: DEFAULT_PD_GAINS
    >>> gait = LateralUndulation(8)
    >>> pd.reset(0.0, np.zeros(22), gait(0.0))
    >>> pd.update(0.0, np.zeros(22), gait(0.0)).shape  # n - 1 joint torques [N m]
    (8,)
    """

    reference_signals = ("phi_ref", "dphi_ref")
    system_name = "joint_pd"

    def __init__(
        self,
        n_links: int,
        sample_time: float,
        *,
        proportional_gain: float = DEFAULT_PD_GAINS[0],
        derivative_gain: float = DEFAULT_PD_GAINS[1],
    ) -> None:
        self.n_links = check_integer("n_links", n_links, minimum=2)
        self.sample_time = check_real("sample_time", sample_time, positive=True, unit="s")
        self.proportional_gain = check_real(
            "proportional_gain", proportional_gain, minimum=0.0, unit="N m/rad"
        )
        self.derivative_gain = check_real(
            "derivative_gain", derivative_gain, minimum=0.0, unit="N m s/rad"
        )
        d = chain_matrices(n_links).D
        # u = k_p (phi_ref - D theta) + k_d (dphi_ref - D dtheta) = gain x + k_p phi_ref + ...
        self._state_gain = np.zeros((n_links - 1, 2 * n_links + 4))
        self._state_gain[:, :n_links] = -self.proportional_gain * d
        self._state_gain[:, n_links + 2 : 2 * n_links + 2] = -self.derivative_gain * d

    def reset(self, t0: float, x0: np.ndarray, reference: Reference) -> None:
        """Nothing to clear: PD control has no internal state."""

    def linear_form(self) -> LinearForm:
        """Static gain on ``[phi; dphi; phi_ref; dphi_ref]`` (rule 6 of Controller)."""
        k = self.n_links - 1
        eye = np.eye(k)
        kp, kd = self.proportional_gain, self.derivative_gain
        gain = np.hstack([-kp * eye, -kd * eye, kp * eye, kd * eye])
        return LinearForm(
            np.zeros((0, 0)),
            np.zeros((0, 4 * k)),
            np.zeros((k, 0)),
            gain,
            lambda ref: np.concatenate([ref.joint_angles, ref.joint_rates], axis=-1),
            {},
            lambda y0: np.zeros(0),
        )

    def update(self, t: float, x: np.ndarray, reference: Reference) -> np.ndarray:
        """Return the PD torques [N m] from the measured joint angles and rates."""
        return (
            self._state_gain @ x
            + self.proportional_gain * reference.joint_angles
            + self.derivative_gain * reference.joint_rates
        )
