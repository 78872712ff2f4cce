"""Plan the experiment: which gaits, run how often, make every coefficient identifiable.

A candidate run is a lateral-undulation gait under joint PD (amplitude, frequency, offset,
duration; :class:`Candidate`) on the design robot. Its Fisher information about the global
unknowns is ``I = J_r^T J_r``, with ``J_r`` the reduced Jacobian of the fit's own weighted
simulation error (:mod:`uwsnake.identification.problem`; residuals in units of the sensor
noise, so ``s = 1``) at the design point: the information that is left once every
window's start is fitted. Independent runs add their information (each has its own window
starts: their Schur complements add). The plan is D-optimal and greedy (Fedorov 1972): it
adds, run by run, the candidate that most increases ``log det I`` (a candidate may be run
again), until every coefficient's predicted 95 % relative half-width ``sinh(1.96 std)``
is at most the threshold, or ``max_runs`` is reached.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uwsnake.blas import one_blas_thread
from uwsnake.identification.coefficients import COEFFICIENTS
from uwsnake.identification.data import NoiseLevels, log_from_result
from uwsnake.identification.problem import FitProblem
from uwsnake.identification.solve import reduced_jacobian
from uwsnake.identification.statistics import log_interval, stds_from_information
from uwsnake.identification.synthetic import synthetic_run
from uwsnake.params import SnakeParams
from uwsnake.validation import check_integer, check_real

__all__ = ["DEFAULT_CANDIDATES", "Candidate", "CandidateInformation", "Plan", "plan_experiment"]


@dataclass(frozen=True)
class Candidate:
    """One candidate run: ``phi_i = A sin(omega t + i delta) + gamma`` under joint PD.

    Parameters
    ----------
    amplitude : float
        Amplitude A [rad].
    frequency : float
        Angular frequency omega [rad/s].
    offset : float
        Joint offset gamma [rad] (a turn).
    duration : float
        Length of the run [s].
    """

    amplitude: float
    frequency: float
    offset: float
    duration: float

    def __post_init__(self) -> None:
        check_real("candidate.amplitude", self.amplitude, positive=True, maximum=1.5, unit="rad")
        check_real("candidate.frequency", self.frequency, positive=True, maximum=50.0)
        check_real("candidate.offset", self.offset, minimum=-1.0, maximum=1.0, unit="rad")
        check_real("candidate.duration", self.duration, positive=True, maximum=600.0, unit="s")

    @property
    def label(self) -> str:
        """``A=0.39 rad, omega=3.14 rad/s, gamma=0, 10 s``."""
        return (
            f"A={self.amplitude:.3g} rad, omega={self.frequency:.3g} rad/s, "
            f"gamma={self.offset:.3g} rad, {self.duration:g} s"
        )


#: The default grid: two amplitudes, three frequencies, straight and turning, 10 s each.
DEFAULT_CANDIDATES = tuple(
    Candidate(amplitude, frequency, offset, 10.0)
    for amplitude in (math.pi / 8, math.pi / 4)
    for frequency in (0.5 * math.pi, math.pi, 2.0 * math.pi)
    for offset in (0.0, 0.2)
)


@dataclass(frozen=True)
class CandidateInformation:
    """A candidate's information about the global unknowns.

    Attributes
    ----------
    candidate : Candidate
    information : ndarray, shape (g, g)
        ``J_r^T J_r`` (residuals in noise units).
    log_det : float
        ``log det`` of it (-inf: it alone leaves a direction undetermined).
    half_widths : dict of str to float
        Predicted 95 % relative half-widths from this run alone (inf: unbounded).
    """

    candidate: Candidate
    information: np.ndarray
    log_det: float
    half_widths: dict


@dataclass(frozen=True)
class Plan:
    """The result of :func:`plan_experiment`.

    Attributes
    ----------
    names : tuple of str
        The coefficients planned for.
    ranked : tuple of CandidateInformation
        Every candidate, most informative (largest ``log det``) first.
    runs : tuple of Candidate
        The proposed runs, in the order chosen.
    predicted : tuple of dict
        After each run added, the predicted half-widths of every coefficient.
    threshold : float
    complete : bool
        Every coefficient identifiable after ``runs``.
    """

    names: tuple
    ranked: tuple
    runs: tuple
    predicted: tuple
    threshold: float
    complete: bool


def _log_det(information: np.ndarray) -> float:
    values = np.linalg.eigvalsh(0.5 * (information + information.T))
    top = float(values.max(initial=0.0))
    if top <= 0.0 or values.min() <= top * 1e-12:
        return -math.inf
    return float(np.sum(np.log(values)))


def _half_widths(names: tuple, information: np.ndarray) -> dict:
    std = stds_from_information(information, 1.0)
    return {name: log_interval(1.0, s)[2] for name, s in zip(names, std, strict=True)}


def candidate_information(
    design: SnakeParams,
    candidate: Candidate,
    *,
    coefficients=COEFFICIENTS,
    window: float = 2.0,
    noise: NoiseLevels | None = None,
    sample_time: float = 0.01,
) -> CandidateInformation:
    """Simulate ``candidate`` on ``design`` and take its information (module docstring).

    Parameters
    ----------
    design : SnakeParams
        The design robot (where the information is evaluated).
    candidate : Candidate
        The gait run simulated.
    coefficients : sequence of str
        The coefficients fitted (keyword-only, as the rest).
    window : float
        The fit's window [s].
    noise : NoiseLevels, optional
        The sensor noise of the planned runs.
    sample_time : float
        The log's sample time [s].

    Returns
    -------
    CandidateInformation
        Its information about the coefficients at ``design``, ``log det`` and half-widths.
    """
    segments = ((candidate.duration, candidate.amplitude, candidate.frequency, candidate.offset),)
    run = synthetic_run(
        design, duration=candidate.duration, sample_time=sample_time, segments=segments
    )
    log = log_from_result(run, f"candidate {candidate.label}")
    problem = FitProblem(log, coefficients=coefficients, window=window, noise=noise)
    reduced = reduced_jacobian(problem, problem.linearise(problem.start()))
    information = reduced.T @ reduced
    names = problem.global_names
    return CandidateInformation(
        candidate, information, _log_det(information), _half_widths(names, information)
    )


def plan_experiment(
    design: SnakeParams,
    candidates=DEFAULT_CANDIDATES,
    *,
    coefficients=COEFFICIENTS,
    window: float = 2.0,
    noise: NoiseLevels | None = None,
    threshold: float = 0.02,
    max_runs: int = 8,
    sample_time: float = 0.01,
) -> Plan:
    """Rank candidate runs by their information and propose the fewest that suffice.

    Parameters
    ----------
    design : SnakeParams
        The design robot.
    candidates : sequence of Candidate
        The runs to choose from (default :data:`DEFAULT_CANDIDATES`).
    coefficients : sequence of str
        The coefficients to make identifiable (keyword-only, as the rest).
    window : float
        The fit's window [s].
    noise : NoiseLevels, optional
        The sensor noise.
    threshold : float
        Largest 95 % relative half-width of an identifiable coefficient.
    max_runs : int
        Most runs proposed.
    sample_time : float
        The logs' sample time [s].

    Returns
    -------
    Plan
        The candidates ranked, and the runs proposed with the half-widths predicted.
    """
    candidates = tuple(candidates)
    if not candidates:
        raise ValueError("candidates is empty; valid: at least one Candidate")
    threshold = check_real("threshold", threshold, positive=True, maximum=1.0)
    max_runs = check_integer("max_runs", max_runs, minimum=1)
    names = tuple(coefficients)
    # the per-window blocks are small: BLAS threads only spin on them (uwsnake.blas)
    with one_blas_thread():
        infos = [
            candidate_information(
                design,
                c,
                coefficients=names,
                window=window,
                noise=noise,
                sample_time=sample_time,
            )
            for c in candidates
        ]
    ranked = tuple(sorted(infos, key=lambda info: -info.log_det))
    total = np.zeros((len(names), len(names)))
    # a ridge far below any run's information makes log det finite for the first pick
    ridge = 1e-9 * max(float(np.trace(info.information)) for info in infos) * np.eye(len(names))
    runs: list[Candidate] = []
    predicted: list = []
    complete = False
    while len(runs) < max_runs and not complete:
        best = max(infos, key=lambda info: _log_det(total + info.information + ridge))
        total = total + best.information
        runs.append(best.candidate)
        widths = _half_widths(names, total)
        predicted.append(widths)
        complete = all(width <= threshold for width in widths.values())
    return Plan(names, ranked, tuple(runs), tuple(predicted), threshold, complete)
