"""The optimiser: Levenberg-Marquardt with the window starts eliminated window by window.

Multiple shooting has few global unknowns ``theta`` (the log-coefficients, the current) and
many local ones ``s`` (the state at every window start, each moving only its own window's
residuals). With the Jacobian ``J = [J_g, J_s]``, one step solves the damped Gauss-Newton
problem::

    min |r + J_g d_theta + J_s d_s|^2 + lambda |D d|^2,    D^2 = diag(J^T J)

(Levenberg 1944, Marquardt 1963) with the window starts eliminated first, the condensing of
multiple-shooting parameter estimation (Bock 1983): their block of ``J^T J`` is block
diagonal, one ``(2n + 4)``-square block per window, so the damped normal equations reduce
to a ``g x g`` Schur complement for ``d_theta``, and each window's ``d_s`` follows from its
own block. Undamped, the same step comes from per-window QR factors ``J_s = Q R``:
``A = P J_g`` with ``P = I - Q Q^T``, ``d_theta`` from ``A``, then
``d_s = -R^{-1} Q^T (r + J_g d_theta)``. A step that lowers the cost is taken (then
lambda / 10); otherwise lambda x 10 and the step is recomputed with the same Jacobian; no
step moves a global unknown by more than :data:`MAX_STEP`. Each iteration costs one
Jacobian (``n_global + 2n + 4`` replays) and one replay per trial step.

``scipy.optimize.least_squares`` on the same problem (``trf`` with the sparse Jacobian and
``lsmr``) reached the same optimum 10 to 20 times slower: its iterative inner solves with
hundreds of unknowns dominate (docs/identification.md).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.linalg import qr, solve_triangular
from scipy.sparse import issparse, spmatrix

from uwsnake._deprecation import UwsnakeDeprecationWarning
from uwsnake.identification.problem import FitProblem, Linearisation

__all__ = [
    "COST_TOLERANCE",
    "MAX_STEP",
    "STEP_TOLERANCE",
    "Solution",
    "continuation",
    "reduced_jacobian",
    "solve",
]

#: Converged when the next step moves no global unknown by more than this many of its
#: standard deviations ...
STEP_TOLERANCE = 0.02
#: ... and the window-start part of the step lowers the cost by less than this fraction.
COST_TOLERANCE = 1e-6
#: Converged too when the RMS weighted residual is below this: round-off level (noise-free
#: output of this very model), where no step tolerance in standard deviations is meaningful.
ROUND_OFF_RMS = 1e-5
#: Largest change of a global unknown in one step (log units: a factor e).
MAX_STEP = 1.0
#: Starting damping, and the range it is kept in.
_DAMPING, _DAMPING_RANGE = 1e-3, (1e-9, 1e9)


@dataclass(frozen=True)
class Solution:
    """Where :func:`solve` stopped.

    Attributes
    ----------
    z : ndarray
        The unknowns (:class:`~uwsnake.identification.problem.FitProblem`).
    reduced : ndarray, shape (m, n_global)
        The reduced Jacobian at ``z`` (:func:`reduced_jacobian`).
    residual : ndarray
        The weighted residual at ``z``.
    iterations : int
        Jacobians computed.
    replays : int
        Torque replays run (residuals and Jacobian columns).
    converged : bool
        The tolerances were met within the iteration limit.
    message : str
    """

    z: np.ndarray
    reduced: np.ndarray
    residual: np.ndarray
    iterations: int
    replays: int
    converged: bool
    message: str


def _cost(residual: np.ndarray) -> float:
    return 0.5 * float(residual @ residual) if np.all(np.isfinite(residual)) else np.inf


def reduced_jacobian(problem: FitProblem, linearisation: Linearisation) -> np.ndarray:
    """``P J_g``: the global columns with each window's start columns projected out, (m, g).

    ``(P J_g)^T (P J_g)`` is the Schur complement of the window-start block of ``J^T J``: the
    information about the global unknowns that is left once the window starts are fitted.

    Parameters
    ----------
    problem : FitProblem
        The problem (its number of global unknowns g).
    linearisation : Linearisation
        Its Jacobian at one point
        (:meth:`~uwsnake.identification.problem.FitProblem.linearise`); a sparse (m, size)
        Jacobian (:meth:`~uwsnake.identification.problem.FitProblem.jacobian`) still works,
        with a DeprecationWarning.

    Returns
    -------
    ndarray, shape (m, g)
        The reduced Jacobian ``J_r`` (residuals in noise units, unknowns scaled).
    """
    if issparse(linearisation):
        warnings.warn(
            "reduced_jacobian(problem, sparse_jacobian) is deprecated; pass problem.linearise(z)",
            UwsnakeDeprecationWarning,
            stacklevel=2,
        )
        linearisation = _from_sparse(problem, linearisation)
    return _Eliminated(problem, linearisation).reduced


def _from_sparse(problem: FitProblem, jacobian: spmatrix) -> Linearisation:
    """The Linearisation of a sparse (m, size) Jacobian (the deprecated form, no residual)."""
    jac = jacobian.tocsr()
    return Linearisation(
        np.zeros(jac.shape[0]), jac[:, : problem.n_global].toarray(), problem.blocks_of(jac)
    )


class _Eliminated:
    """The Jacobian at one point with the window starts eliminated (module docstring)."""

    def __init__(
        self, problem: FitProblem, linearisation: Linearisation, *, consume: bool = False
    ) -> None:
        self.problem = problem
        self.blocks = problem.row_blocks()
        # consume: factor the blocks in place (the caller does not keep them; memory)
        self.bases = [
            qr(block, mode="economic", overwrite_a=consume) for block in linearisation.blocks
        ]
        self.global_columns = linearisation.global_columns
        residual = linearisation.residual
        self.residual = residual
        self.reduced = self.project(self.global_columns)
        self.projected = self.project(residual)
        self.information = self.reduced.T @ self.reduced
        self.gradient = self.reduced.T @ self.projected
        # normal-equation blocks for the damped step: J_g^T J_g, J_g^T r and, per window,
        # J_s^T J_s = R^T R, C = J_s^T J_g = R^T Q^T J_g and e = J_s^T r = R^T Q^T r
        self.outer = self.global_columns.T @ self.global_columns
        self.outer_gradient = self.global_columns.T @ residual
        self.local = []
        for rows, (q, r) in zip(self.blocks, self.bases, strict=True):
            coupling = r.T @ (q.T @ self.global_columns[rows])
            self.local.append((r.T @ r, coupling, r.T @ (q.T @ residual[rows])))

    def project(self, values: np.ndarray) -> np.ndarray:
        """``P values`` window by window (``values``: (m,) or (m, k))."""
        out = np.array(values, dtype=float)
        for rows, (q, _) in zip(self.blocks, self.bases, strict=True):
            out[rows] -= q @ (q.T @ out[rows])
        return out

    def step(self, damping: float) -> np.ndarray:
        """The Levenberg-Marquardt step ``[d_theta, d_s]`` with damping ``lambda``.

        ``(J^T J + lambda diag(J^T J)) d = -J^T r``, solved with the window starts
        eliminated (their blocks of ``J^T J`` are block diagonal).
        """
        if damping == 0.0:
            d_theta = -np.linalg.lstsq(self.information, self.gradient, rcond=None)[0]
            predicted = self.residual + self.global_columns @ d_theta
            d_s = [
                -solve_triangular(r, q.T @ predicted[rows])
                for rows, (q, r) in zip(self.blocks, self.bases, strict=True)
            ]
            return np.concatenate([d_theta, *d_s])
        schur = self.outer + damping * np.diag(np.diag(self.outer))
        rhs = self.outer_gradient.copy()
        solved = []
        for normal, coupling, gradient in self.local:
            h = normal + damping * np.diag(np.diag(normal))
            inv_coupling, inv_gradient = np.split(
                np.linalg.solve(h, np.column_stack([coupling, gradient])), [coupling.shape[1]], 1
            )
            schur -= coupling.T @ inv_coupling
            rhs -= coupling.T @ inv_gradient[:, 0]
            solved.append((inv_coupling, inv_gradient[:, 0]))
        d_theta = -np.linalg.lstsq(schur, rhs, rcond=None)[0]
        d_s = [-(inv_gradient + inv_coupling @ d_theta) for inv_coupling, inv_gradient in solved]
        return np.concatenate([d_theta, *d_s])

    def standard_deviations(self) -> np.ndarray:
        """Gauss-Newton standard deviations of the global unknowns at this point."""
        r = self.residual
        scale2 = float(r @ r) / self.problem.dof()
        return np.sqrt(scale2 * np.abs(np.diag(np.linalg.pinv(self.information, hermitian=True))))

    def local_gain(self) -> float:
        """Fraction of the cost that the window starts alone can still remove."""
        removable = float(np.sum((self.residual - self.projected) ** 2))
        return removable / max(float(self.residual @ self.residual), 1e-300)


def solve(
    problem: FitProblem,
    *,
    max_iterations: int = 30,
    start: np.ndarray | None = None,
    step_tolerance: float = STEP_TOLERANCE,
) -> Solution:
    """Minimise the weighted residual of ``problem`` (see the module docstring).

    Parameters
    ----------
    problem : FitProblem
        The weighted least-squares problem (residuals and Jacobian of the replay).
    max_iterations : int
        Most Jacobians (keyword-only, as the rest).
    start : ndarray, optional
        Starting unknowns (default ``problem.start()``).
    step_tolerance : float
        Converged when no global unknown would move by more than this many of its standard
        deviations (and the window starts are settled, :data:`COST_TOLERANCE`).

    Returns
    -------
    Solution
        The unknowns where it stopped, the reduced Jacobian and residual there, the status.
    """
    g = problem.n_global
    z = problem.start() if start is None else np.array(start, dtype=float)
    damping = _DAMPING
    first = problem.replays
    residual = problem.residual(z)
    cost = _cost(residual)
    for iteration in range(1, max_iterations + 1):
        here = None  # the last point's blocks go before the next are built (memory)
        here = _Eliminated(problem, problem.linearise(z), consume=True)
        std = here.standard_deviations()
        newton = here.step(0.0)[:g]
        settled = np.all(np.abs(newton) <= step_tolerance * std)
        round_off = math.sqrt(2.0 * cost / max(residual.size, 1)) < ROUND_OFF_RMS
        if round_off or (settled and here.local_gain() < COST_TOLERANCE):
            message = f"converged in {iteration - 1} iteration(s)"
            return Solution(
                z, here.reduced, residual, iteration, problem.replays - first, True, message
            )
        while True:
            step = here.step(damping)
            largest = float(np.max(np.abs(step[:g]), initial=0.0))
            if largest > MAX_STEP:  # a trust region on the global unknowns
                step *= MAX_STEP / largest
            trial = z + step
            trial_residual = problem.residual(trial)
            trial_cost = _cost(trial_residual)
            if trial_cost < cost:
                z, residual, cost = trial, trial_residual, trial_cost
                damping = max(damping / 10.0, _DAMPING_RANGE[0])
                break
            damping *= 10.0
            if damping > _DAMPING_RANGE[1]:
                message = f"no step lowers the cost after {iteration} iteration(s)"
                replays = problem.replays - first  # z has not moved: ``here`` is at z
                return Solution(z, here.reduced, residual, iteration, replays, False, message)
    here = None
    reduced = _Eliminated(problem, problem.linearise(z), consume=True).reduced
    message = f"stopped after max_iterations={max_iterations} without converging"
    return Solution(z, reduced, residual, max_iterations, problem.replays - first, False, message)


def _transfer(previous: FitProblem, z: np.ndarray, following: FitProblem) -> np.ndarray:
    """Start ``following`` (longer windows) where the fit of ``previous`` ended.

    A window start of ``following`` that is one of ``previous`` keeps its fitted state; any
    other takes the state ``previous`` replays there (the estimate where that is not finite).
    """
    trajectory = previous.simulate(z)[0]
    rows = previous.sample_rows()
    fitted = previous.window_starts(z)
    where = {int(k): j for j, k in enumerate(previous.windows.starts)}
    default = following.window_starts(following.start())
    states = np.array(
        [
            fitted[where[k]] if k in where else trajectory[rows[k]]
            for k in map(int, following.windows.starts)
        ]
    )
    bad = ~np.all(np.isfinite(states), axis=1)
    states[bad] = default[bad]
    return following.unknowns(z[: previous.n_global], states)


def continuation(
    problems: list[FitProblem],
    *,
    max_iterations: int = 30,
    stage_tolerance: float = 0.5,
) -> Solution:
    """Solve ``problems`` (one log, windows growing) in turn, each from the last one's fit.

    Short windows make the fit nearly linear in the window starts, so it converges from far;
    longer windows hold more information about the slow dynamics (docs/identification.md).
    Intermediate stages stop at ``stage_tolerance`` standard deviations; the last at
    :data:`STEP_TOLERANCE`.

    Parameters
    ----------
    problems : list of FitProblem
        The same log and unknowns, windows in increasing order.
    max_iterations : int
        Most iterations of each stage (keyword-only, as the rest).
    stage_tolerance : float
        Step tolerance of the intermediate stages [standard deviations].

    Returns
    -------
    Solution
        Of the last problem; ``iterations`` and ``replays`` summed over the stages.
    """
    if not problems:
        raise ValueError("problems is empty; valid: at least one FitProblem")
    z, iterations, replays, solution = None, 0, 0, None
    for index, problem in enumerate(problems):
        if solution is not None:
            z = _transfer(problems[index - 1], solution.z, problem)
            replays += 1
            solution = None  # the last stage's reduced Jacobian goes first (memory)
        last = index == len(problems) - 1
        solution = solve(
            problem,
            max_iterations=max_iterations,
            start=z,
            step_tolerance=STEP_TOLERANCE if last else stage_tolerance,
        )
        iterations += solution.iterations
        replays += solution.replays
    assert solution is not None  # problems is not empty
    return Solution(
        solution.z,
        solution.reduced,
        solution.residual,
        iterations,
        replays,
        solution.converged,
        solution.message,
    )
