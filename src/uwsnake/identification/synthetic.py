"""Synthetic logs for testing the identification: a varied gait under PD, with sensor noise.

The excitation is lateral undulation (Kelasidi et al. 2014) whose amplitude, frequency and
offset change every few seconds, with the phase kept continuous: slow and fast swimming,
turns both ways and a glide (zero amplitude, the PD holding the joints straight while the
robot coasts). The log records the true state plus white sensor noise on what a robot
measures: joint angles and rates (along ``T``, so the heading is untouched), the heading,
the CM position; the logged CM velocity and link-rate mean get noise too but the fit does not
use them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from uwsnake.control.pd import JointPD
from uwsnake.identification.coefficients import COEFFICIENTS
from uwsnake.identification.data import NoiseLevels
from uwsnake.models.chain import chain_matrices
from uwsnake.models.full import FullModel
from uwsnake.models.layout import StateLayout
from uwsnake.params import SnakeParams
from uwsnake.references.gaits import Reference
from uwsnake.sim.planner import simulate
from uwsnake.sim.result import Result
from uwsnake.validation import check_real

__all__ = ["DEFAULT_SEGMENTS", "GaitSchedule", "noisy_log", "perturbed", "synthetic_run"]

#: (duration [s], amplitude [rad], frequency [rad/s], offset [rad]) of the default excitation.
DEFAULT_SEGMENTS = (
    (2.5, math.pi / 8, 0.6 * math.pi, 0.0),
    (2.5, math.pi / 5, 1.2 * math.pi, 0.15),
    (2.0, 0.0, 0.6 * math.pi, 0.0),
    (2.5, math.pi / 4, 0.5 * math.pi, -0.2),
    (2.5, math.pi / 10, 2.0 * math.pi, 0.0),
)
#: Noise on the logged CM velocity [m/s] and heading rate [rad/s] (not used by the fit).
_UNUSED_NOISE = (0.02, 0.05)


@dataclass(frozen=True)
class GaitSchedule:
    """Lateral undulation in segments: ``phi_i = A_s sin(psi(t) + i delta) + gamma_s``.

    The phase ``psi`` integrates the segment frequencies, so it is continuous; amplitude and
    offset step at the segment boundaries. After the last segment the schedule repeats.

    Parameters
    ----------
    n_joints : int
        Number of joints, n - 1.
    segments : sequence of (duration, amplitude, frequency, offset)
        [s, rad, rad/s, rad] (keyword-only).
    phase_shift : float
        Phase shift delta [rad] between consecutive joints.
    """

    n_joints: int
    segments: tuple = DEFAULT_SEGMENTS
    phase_shift: float = math.pi / 4

    def __post_init__(self) -> None:
        rows = []
        for k, row in enumerate(self.segments):
            if len(row) != 4:
                raise ValueError(
                    f"segments[{k}]={row!r}; valid: (duration, amplitude, frequency, offset)"
                )
            duration, amplitude, frequency, offset = row
            rows.append(
                (
                    check_real(f"segments[{k}].duration", duration, positive=True, unit="s"),
                    check_real(f"segments[{k}].amplitude", amplitude, minimum=0.0, unit="rad"),
                    check_real(f"segments[{k}].frequency", frequency, minimum=0.0, unit="rad/s"),
                    check_real(f"segments[{k}].offset", offset, unit="rad"),
                )
            )
        if not rows:
            raise ValueError("segments is empty; valid: at least one segment")
        object.__setattr__(self, "segments", tuple(rows))

    @property
    def period(self) -> float:
        """Length of one pass through the segments [s]."""
        return float(sum(row[0] for row in self.segments))

    def tabulate(self, times: np.ndarray) -> Reference:
        """The reference at every time (the segments repeat with ``period``).

        Parameters
        ----------
        times : array_like, shape (M,)
            Times [s].

        Returns
        -------
        Reference
            Joint angles [rad], rates [rad/s] and accelerations [rad/s^2], each (M, n - 1).
        """
        times = np.atleast_1d(np.asarray(times, dtype=float))
        table = np.array(self.segments)
        edges = np.concatenate([[0.0], np.cumsum(table[:, 0])])
        # phase at each segment start: the integral of the frequency (continuous phase)
        phase0 = np.concatenate([[0.0], np.cumsum(table[:, 0] * table[:, 2])])
        cycles, local = np.divmod(times, self.period)
        s = np.clip(np.searchsorted(edges, local, side="right") - 1, 0, len(table) - 1)
        amplitude, frequency, offset = table[s, 1:2], table[s, 2:3], table[s, 3:4]
        psi = (cycles * phase0[-1] + phase0[s] + table[s, 2] * (local - edges[s]))[:, None]
        arg = psi + np.arange(self.n_joints) * self.phase_shift
        sin, cos = np.sin(arg), np.cos(arg)
        return Reference(
            amplitude * sin + offset,
            amplitude * frequency * cos,
            -amplitude * frequency**2 * sin,
        )

    def __call__(self, t: float) -> Reference:
        """The reference at time ``t`` [s], arrays (n - 1,)."""
        ref = self.tabulate(np.array([t]))
        return Reference(ref.joint_angles[0], ref.joint_rates[0], ref.joint_accelerations[0])


def perturbed(params: SnakeParams, factors: dict[str, float]) -> SnakeParams:
    """``params`` with each named coefficient multiplied by its factor, every one explicit.

    Parameters
    ----------
    params : SnakeParams
        The robot.
    factors : dict of str to float
        Factor by name of :data:`~uwsnake.identification.COEFFICIENTS`; the others are 1.

    Returns
    -------
    SnakeParams
        ``params`` with every coefficient set explicitly (none re-derived from another).

    Raises
    ------
    ValueError
        If ``factors`` names an unknown coefficient.
    """
    names = COEFFICIENTS
    unknown = sorted(set(factors) - set(names))
    if unknown:
        raise ValueError(f"factors for unknown coefficients {unknown}; valid: {list(names)}")
    return params.replace(**{n: getattr(params, n) * factors.get(n, 1.0) for n in names})


def synthetic_run(
    truth: SnakeParams,
    *,
    duration: float = 30.0,
    sample_time: float = 0.01,
    segments: tuple = DEFAULT_SEGMENTS,
    gains: tuple[float, float] = (2.0, 0.05),
    current_added_mass: str = "kelasidi",
) -> Result:
    """Simulate the excitation on the plant ``truth`` under joint PD: the noise-free run.

    Parameters
    ----------
    truth : SnakeParams
        The plant (the coefficients the fit should find).
    duration, sample_time : float
        [s] (keyword-only, as the rest).
    segments : tuple
        :class:`GaitSchedule` segments.
    gains : (float, float)
        PD gains k_p [N m/rad], k_d [N m s/rad].
    current_added_mass : {"kelasidi", "invariant"}
        The plant's added-mass form in a current.

    Returns
    -------
    Result
        True states and the applied torques (ideal actuators).
    """
    n = truth.n_links
    gait = GaitSchedule(n - 1, segments=tuple(segments))
    controller = JointPD(n, sample_time, proportional_gain=gains[0], derivative_gain=gains[1])
    model = FullModel(truth, current_added_mass=current_added_mass)
    return simulate(model, controller, gait, duration=duration, progress=False)


def noisy_log(
    run: Result,
    *,
    noise: NoiseLevels | None = None,
    seed: int = 0,
    recorded: SnakeParams | None = None,
) -> Result:
    """Add white sensor noise to a run, as a robot would log it.

    Parameters
    ----------
    run : Result
        The noise-free run (:func:`synthetic_run`).
    noise : NoiseLevels, optional
        Standard deviations (default :class:`NoiseLevels`) (keyword-only, as the rest).
    seed : int
        Seed of the noise.
    recorded : SnakeParams, optional
        The parameters the log records (e.g. the nominal robot; default the run's own).

    Returns
    -------
    Result
        Same torques; noisy states; ``params`` = ``recorded``.
    """
    noise = NoiseLevels() if noise is None else noise
    rng = np.random.default_rng(seed)
    layout = StateLayout(run.n_links)
    lift = chain_matrices(run.n_links).T
    rows, k = run.states.shape[0], layout.n_joints
    states = run.states.copy()
    states[:, layout.link_angles] += noise.joint_angle * rng.standard_normal(
        (rows, k)
    ) @ lift.T + noise.heading * rng.standard_normal((rows, 1))
    states[:, layout.position] += noise.position * rng.standard_normal((rows, 2))
    states[:, layout.link_rates] += noise.joint_rate * rng.standard_normal(
        (rows, k)
    ) @ lift.T + _UNUSED_NOISE[1] * rng.standard_normal((rows, 1))
    states[:, layout.velocity] += _UNUSED_NOISE[0] * rng.standard_normal((rows, 2))
    metadata = dict(run.metadata) | {"seed": seed, "noise": noise.__dict__}
    return replace(
        run,
        states=states,
        params=run.params if recorded is None else recorded,
        metadata=metadata,
    )
