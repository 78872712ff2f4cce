"""The least-squares problem: unknowns, weighted simulation residuals and their Jacobian.

One robot, one or more logs. Unknowns ``z``, all scaled to order one:

- ``log(c / c_0)`` for every fitted coefficient ``c`` (:data:`COEFFICIENTS`): positive by
  construction, and a unit of ``z`` is a relative change; shared by every log;
- optionally the current ``(V_x, V_y) = V_0 + CURRENT_SCALE z``, shared too;
- per window of every log, the offset of its starting state from the estimate, in window
  coordinates ``[phi, dphi, heading, p, heading rate, v]`` and in units of the noise (joint
  readings) or of :data:`POSE_SCALES`: the nuisance unknowns of multiple shooting. A log
  without the pose leaves its windows' heading and position out (with no current the
  joints do not depend on them: the plant is invariant to rotating and moving the robot).

Residuals: ``(simulated - measured) / std`` of the joint angles, joint rates, heading and CM
position at every compared sample (:data:`~uwsnake.identification.data.CHANNELS`; the pose
channels weigh 0 in a log without the pose). The Jacobian is by forward differences; a window
start moves only that window's residuals, so one replay perturbs the same entry of every
window's start at once (column grouping, Curtis, Powell & Reid 1974): a Jacobian costs
``n_global + 2n + 4`` replays, all simulated as one batch
(:func:`~uwsnake.identification.replay.replay_batch`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy import sparse

from uwsnake._deprecation import UwsnakeDeprecationWarning
from uwsnake.identification._stacking import checked_arguments, stack_logs, start_estimates
from uwsnake.identification.coefficients import COEFFICIENTS, CURRENT_NAMES
from uwsnake.identification.data import NoiseLevels
from uwsnake.identification.replay import replay_batch, window_coordinates, window_states
from uwsnake.models.full import FullModel
from uwsnake.models.layout import StateLayout
from uwsnake.params import SnakeParams
from uwsnake.references.angles import wrap_angle
from uwsnake.validation import check_integer, check_real

__all__ = [
    "COEFFICIENTS",
    "CURRENT_NAMES",
    "CURRENT_SCALE",
    "POSE_SCALES",
    "FitProblem",
    "Linearisation",
]

#: One unit of the current's fit variable [m/s].
CURRENT_SCALE = 0.05
#: One unit of each pose offset: [rad, m, m, rad/s, m/s, m/s]
#: (:data:`~uwsnake.identification.replay.POSE_NAMES`).
POSE_SCALES = np.array([0.01, 0.005, 0.005, 0.05, 0.01, 0.01])
#: Forward-difference step in the scaled unknowns.
_STEP = 1e-6
#: Most replayed states held at once when a batch is simulated (memory bound, floats).
_BATCH_FLOATS = 1_000_000


@dataclass(frozen=True)
class Linearisation:
    """The Jacobian of the weighted residual at one point, as its dense non-zero blocks.

    Attributes
    ----------
    residual : ndarray, shape (m,)
        The weighted residual there.
    global_columns : ndarray, shape (m, n_global)
        Its derivatives by the global unknowns.
    blocks : list of ndarray, shape (rows_j, n_free_j)
        Per window j, the derivatives of its rows by its own start unknowns.
    """

    residual: np.ndarray
    global_columns: np.ndarray
    blocks: list


class FitProblem:
    """Weighted residuals and Jacobian of one robot's logs (minimised by :mod:`.solve`).

    Parameters
    ----------
    logs : MeasuredLog or sequence of MeasuredLog
        The checked logs, of one robot (same geometry and mass).
    coefficients : sequence of str
        Which of :data:`COEFFICIENTS` to fit (keyword-only, as the rest); the others stay at
        their values in ``initial``.
    fit_current : bool
        Also fit a constant current (V_x, V_y) (needs the pose in every log).
    window : float
        Multiple-shooting window W [s] (at least two samples, at most half of each log).
    noise : NoiseLevels
        Sensor noise; the residual weights are its inverse.
    initial : SnakeParams, optional
        Starting point (default the first log's ``params``); its geometry and mass must
        match the logs'.
    current_added_mass : {"kelasidi", "invariant"}
        The plant's added-mass form in a current (:class:`~uwsnake.models.FullModel`).
    substeps : int
        RK4 steps per sample of the replay.
    """

    def __init__(
        self,
        logs,
        *,
        coefficients=COEFFICIENTS,
        fit_current: bool = False,
        window: float = 2.0,
        noise: NoiseLevels | None = None,
        initial: SnakeParams | None = None,
        current_added_mass: str = "kelasidi",
        substeps: int = 1,
    ) -> None:
        logs, names, initial = checked_arguments(
            logs, coefficients, fit_current, initial, current_added_mass
        )
        window = check_real("window", window, positive=True, unit="s")
        self.logs, self.log = logs, logs[0]
        self.names = names
        self.fit_current = bool(fit_current)
        self.noise = NoiseLevels() if noise is None else noise
        self.substeps = check_integer("substeps", substeps, minimum=1)
        # every coefficient explicit, so that none is re-derived from a fitted one
        explicit = {name: getattr(initial, name) for name in COEFFICIENTS}
        self.initial = initial.replace(**explicit)
        self.model = FullModel(self.initial, current_added_mass=current_added_mass)
        self.layout = StateLayout(logs[0].n_links)
        self.n_global = len(names) + (2 if self.fit_current else 0)
        stacked = stack_logs(logs, window, substeps=self.substeps, noise=self.noise)
        self.window, self.windows, self.plan = stacked.window, stacked.windows, stacked.plan
        self.measured, self.weights = stacked.measured, stacked.weights
        #: The log of each window.
        self.window_log = stacked.window_log
        #: The log of every compared sample (row of ``measured``).
        self.row_log = stacked.row_log
        #: Estimated window starts in window coordinates [phi, dphi, pose], and which of their
        #: entries are unknowns (row-major in ``z``), both (n_windows, 2n + 4).
        self.estimates, self.free = start_estimates(self.model, self.initial, logs, stacked)
        self.width = self.free.shape[1]
        k = self.layout.n_joints
        #: One unit of each window-start offset (its noise level, or POSE_SCALES).
        self.start_scales = np.concatenate(
            [np.full(k, self.noise.joint_angle), np.full(k, self.noise.joint_rate), POSE_SCALES]
        )
        counts = self.free.sum(axis=1)
        self._first_unknown = self.n_global + np.concatenate([[0], np.cumsum(counts)[:-1]])
        self.n_channels, self.size = self.measured.shape[1], self.n_global + int(self.free.sum())
        #: Number of replays run so far (one per residual evaluation or Jacobian column).
        self.replays = 0
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def global_names(self) -> tuple[str, ...]:
        """Names of the global unknowns: the fitted coefficients, then V_x, V_y if fitted."""
        return self.names + (CURRENT_NAMES if self.fit_current else ())

    def start(self) -> np.ndarray:
        """The starting point: every unknown 0 (initial coefficients, estimated starts).

        Returns
        -------
        ndarray, shape (size,)
            Zeros.
        """
        return np.zeros(self.size)

    def params(self, z: np.ndarray) -> SnakeParams:
        """The parameter set of the unknowns ``z``.

        Parameters
        ----------
        z : ndarray, shape (size,)
            The scaled unknowns.

        Returns
        -------
        SnakeParams
            ``initial`` with the coefficients ``c_0 exp(z_i)`` (and the current) of ``z``.
        """
        k = len(self.names)
        changes = {
            name: getattr(self.initial, name) * float(np.exp(z[i]))
            for i, name in enumerate(self.names)
        }
        if self.fit_current:
            changes["current"] = tuple(
                np.asarray(self.initial.current) + CURRENT_SCALE * z[k : k + 2]
            )
        return self.initial.replace(**changes)

    def window_starts(self, z: np.ndarray) -> np.ndarray:
        """The state of every window start.

        Parameters
        ----------
        z : ndarray, shape (size,)
            The scaled unknowns.

        Returns
        -------
        ndarray, shape (n_windows, 2n + 4)
            Full states ``[theta, p, dtheta, dp]``: the estimates plus the scaled offsets.
        """
        offsets = np.zeros(self.free.shape)
        offsets[self.free] = z[self.n_global :]
        values = self.estimates + offsets * self.start_scales
        k = self.layout.n_joints
        return window_states(self.layout.n_links, values[:, : 2 * k], poses=values[:, 2 * k :])

    def unknowns(self, global_values: np.ndarray, states: np.ndarray) -> np.ndarray:
        """The unknowns ``z`` of given global unknowns and window-start states.

        For starting from another fit (e.g. one with shorter windows); the entries that are
        not unknowns keep their estimates.

        Parameters
        ----------
        global_values : ndarray, shape (n_global,)
            The global unknowns (scaled, as in ``z``).
        states : ndarray, shape (n_windows, 2n + 4)
            Full state at each window start.

        Returns
        -------
        ndarray, shape (size,)
            The scaled unknowns.
        """
        values = window_coordinates(self.layout.n_links, states)
        offsets = (values - self.estimates) / self.start_scales
        return np.concatenate([np.asarray(global_values, dtype=float), offsets[self.free]])

    def simulate(self, zs: np.ndarray) -> np.ndarray:
        """Replayed states at the compared samples of each row of ``zs``.

        Every replay of the fit (residuals and Jacobian columns) goes through this one
        batch (:func:`~uwsnake.identification.replay.replay_batch`).

        Parameters
        ----------
        zs : ndarray, shape (B, size) or (size,)
            Scaled unknowns, one set per row.

        Returns
        -------
        ndarray, shape (B, R, 2n + 4)
            The state at each of the R compared samples (NaN in a window that blew up).
        """
        zs = np.atleast_2d(zs)
        self.replays += len(zs)
        coefficients = np.array([self.model.coefficients(self.params(z)) for z in zs])
        starts = np.array([self.window_starts(z) for z in zs])
        return replay_batch(self.model, coefficients, starts=starts, plan=self.plan)

    def channels(self, states: np.ndarray) -> np.ndarray:
        """The compared channels ``[phi, dphi, heading, p]`` of states.

        Parameters
        ----------
        states : ndarray, shape (..., 2n + 4)
            Full states.

        Returns
        -------
        ndarray, shape (..., 2n + 1)
            [rad, rad/s, rad, m, m].
        """
        layout = self.layout
        return np.concatenate(
            [
                layout.joint_angles(states),
                layout.joint_rates(states),
                np.asarray(layout.heading(states))[..., None],
                states[..., layout.position],
            ],
            axis=-1,
        )

    def errors(self, z: np.ndarray) -> np.ndarray:
        """Simulated minus measured channels (heading difference wrapped).

        Parameters
        ----------
        z : ndarray, shape (size,)
            The scaled unknowns.

        Returns
        -------
        ndarray, shape (R, 2n + 1)
            Per compared sample [rad, rad/s, rad, m, m] (the pose unweighted but present).
        """
        return self._errors(np.asarray(z, dtype=float)[None])[0]

    def _errors(self, zs: np.ndarray) -> np.ndarray:
        difference = self.channels(self.simulate(zs))
        difference -= self.measured
        heading = 2 * self.layout.n_joints
        difference[..., heading] = wrap_angle(difference[..., heading])
        return difference

    def _weighted(self, zs: np.ndarray) -> np.ndarray:
        """Weighted residual vectors of a batch of unknowns, (B, m), a bounded chunk at a time."""
        per_run = self.measured.shape[0] * self.layout.size
        chunk = max(1, _BATCH_FLOATS // per_run)
        out = np.empty((len(zs), self.measured.size))
        for first in range(0, len(zs), chunk):
            part = self._errors(zs[first : first + chunk])
            part *= self.weights
            out[first : first + chunk] = part.reshape(len(part), -1)
        return out

    def residual(self, z: np.ndarray) -> np.ndarray:
        """Weighted residual vector (the last one is cached).

        Parameters
        ----------
        z : ndarray, shape (size,)
            The scaled unknowns.

        Returns
        -------
        ndarray, shape (m,)
            ``(simulated - measured) / std``, ``m = R (2n + 1)``, sample by sample.
        """
        z = np.asarray(z, dtype=float)
        if self._last is not None and np.array_equal(self._last[0], z):
            return self._last[1].copy()
        value = self._weighted(z[None])[0]
        self._last = (z.copy(), value)
        return value.copy()

    def linearise(self, z: np.ndarray) -> Linearisation:
        """The forward-difference Jacobian at ``z`` as its non-zero blocks.

        One batch of ``n_global + 2n + 4`` replays: one per global unknown, and one per
        window-start entry, perturbed in every window at once. They are simulated a bounded
        chunk at a time, each chunk's columns stored in place (memory linear in the log).

        Parameters
        ----------
        z : ndarray, shape (size,)
            The scaled unknowns.

        Returns
        -------
        Linearisation
            The residual at ``z``, its global columns and each window's block.
        """
        z = np.asarray(z, dtype=float)
        base = self.residual(z)
        g, width = self.n_global, self.width
        trials = np.repeat(z[None], g + width, axis=0)
        trials[np.arange(g), np.arange(g)] += _STEP
        # column of window j's block that start entry c perturbs (-1: not an unknown)
        entry_column = np.cumsum(self.free, axis=1) - 1
        entry_column[~self.free] = -1
        for j in range(self.windows.count):
            entries = np.flatnonzero(self.free[j])
            trials[g + entries, self._first_unknown[j] + np.arange(entries.size)] += _STEP
        rows = self.row_blocks()
        global_columns = np.empty((base.size, g))
        blocks = [
            np.empty((b.stop - b.start, int(f.sum())), order="F")  # QR in place (solve.py)
            for b, f in zip(rows, self.free, strict=True)
        ]
        per_run = self.measured.shape[0] * self.layout.size
        chunk = max(1, _BATCH_FLOATS // per_run)
        for first in range(0, len(trials), chunk):
            part = self._weighted(trials[first : first + chunk])
            part -= base
            part /= _STEP
            for t, column in zip(range(first, first + len(part)), part, strict=True):
                if t < g:
                    global_columns[:, t] = column
                    continue
                for j, block in enumerate(rows):
                    if entry_column[j, t - g] >= 0:
                        blocks[j][:, entry_column[j, t - g]] = column[block]
        return Linearisation(base, global_columns, blocks)

    def jacobian(self, z: np.ndarray) -> sparse.csr_matrix:
        """The Jacobian of :meth:`residual` at ``z`` as one sparse matrix.

        Parameters
        ----------
        z : ndarray, shape (size,)
            The scaled unknowns.

        Returns
        -------
        scipy.sparse.csr_matrix, shape (m, size)
            The global columns, then the window blocks block-diagonally.
        """
        lin = self.linearise(z)
        m = lin.residual.size
        parts = [sparse.csr_matrix(lin.global_columns)]
        if lin.blocks:
            parts.append(sparse.block_diag(lin.blocks, format="csr"))
        jac = sparse.hstack(parts, format="csr")
        if jac.shape != (m, self.size):
            raise RuntimeError(f"Jacobian of shape {jac.shape}; expected {(m, self.size)}")
        return jac

    def sample_rows(self) -> np.ndarray:
        """The row of :meth:`simulate`'s output of every sample of the logs end to end.

        Returns
        -------
        ndarray of int, shape (N,)
            -1 for a log's first sample, which is never compared.
        """
        total = int(self.plan.torques.shape[0])
        rows = np.full(total, -1)
        edges = np.concatenate([[0], np.cumsum(self.windows.lengths)])
        for j, (first, last) in enumerate(
            zip(self.windows.starts, self.windows.ends, strict=True)
        ):
            rows[first + 1 : last + 1] = np.arange(edges[j], edges[j + 1])
        return rows

    def row_blocks(self) -> list[slice]:
        """The rows of the residual vector that belong to each window.

        Returns
        -------
        list of slice
            One per window, in order.
        """
        c = self.n_channels
        return [slice(b.start * c, b.stop * c) for b in self.windows.row_blocks()]

    def start_columns(self, jac: sparse.csr_matrix) -> list[np.ndarray]:
        """Each window's block of the sparse ``jac``: its rows, its start unknowns (dense).

        Deprecated: :meth:`linearise` returns the blocks directly.

        Parameters
        ----------
        jac : scipy.sparse.csr_matrix, shape (m, size)
            A Jacobian such as :meth:`jacobian`'s.

        Returns
        -------
        list of ndarray
            As :meth:`blocks_of`.
        """
        message = "FitProblem.start_columns is deprecated; use FitProblem.linearise(z).blocks"
        warnings.warn(message, UwsnakeDeprecationWarning, stacklevel=2)
        return self.blocks_of(jac)

    def blocks_of(self, jac: sparse.csr_matrix) -> list[np.ndarray]:
        """Each window's block of a sparse Jacobian.

        Parameters
        ----------
        jac : scipy.sparse.csr_matrix, shape (m, size)
            A Jacobian such as :meth:`jacobian`'s.

        Returns
        -------
        list of ndarray
            Per window, its rows by its own start unknowns, dense (rows_j, n_free_j).
        """
        blocks, first = [], self.n_global
        for j, rows in enumerate(self.row_blocks()):
            count = int(self.free[j].sum())
            blocks.append(jac[rows, first : first + count].toarray())
            first += count
        return blocks

    def log_rows(self, index: int) -> np.ndarray:
        """The rows of the residual vector that belong to one log.

        Parameters
        ----------
        index : int
            The log's position in ``logs``.

        Returns
        -------
        ndarray of bool, shape (m,)
            True on its rows.
        """
        return np.repeat(self.row_log == index, self.n_channels)

    def dof(self) -> int:
        """Degrees of freedom of the fit.

        Returns
        -------
        int
            Residuals that carry data (non-zero weight) minus unknowns, at least 1.
        """
        weighted = np.broadcast_to(self.weights, self.measured.shape)
        return max(int(np.count_nonzero(weighted)) - self.size, 1)
