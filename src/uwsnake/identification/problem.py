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

Residuals: ``(simulated - measured) / std`` of the joint angles, joint rates, heading and
CM position at every compared sample (:data:`~uwsnake.identification.data.CHANNELS`; the
pose channels weigh 0 in a log without the pose). The Jacobian is by forward differences;
a window start moves only that window's residuals, so one replay perturbs the same entry
of every window's start at once (column grouping, Curtis, Powell & Reid 1974): a Jacobian
costs ``n_global + 2n + 4`` replays, all simulated as one batch
(:func:`~uwsnake.identification.replay.replay_batch`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy import sparse

from uwsnake.identification.coefficients import COEFFICIENTS, CURRENT_NAMES
from uwsnake.identification.data import LogError, MeasuredLog, NoiseLevels
from uwsnake.identification.replay import (
    ReplayPlan,
    Windows,
    dead_reckoned_poses,
    initial_poses,
    make_windows,
    replay_batch,
    window_coordinates,
    window_states,
)
from uwsnake.models.full import CURRENT_ADDED_MASS_FORMS, FullModel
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
#: The geometry and mass every log of one fit shares.
_GEOMETRY = ("n_links", "link_length", "mass")


@dataclass(frozen=True)
class Linearisation:
    """The Jacobian of the weighted residual at one point, as its dense non-zero blocks.

    Attributes
    ----------
    residual : ndarray, shape (m,)
        The weighted residual there.
    global_columns : ndarray, shape (m, n_global)
        Its derivatives by the global unknowns.
    blocks : list of ndarray
        Per window, the derivatives of that window's rows by its own start unknowns,
        (rows_j, n_free_j).
    """

    residual: np.ndarray
    global_columns: np.ndarray
    blocks: list


def _check_names(names: tuple, fit_current: bool) -> None:
    unknown = sorted(set(names) - set(COEFFICIENTS))
    if unknown or len(set(names)) != len(names):
        raise ValueError(
            f"coefficients={list(names)!r} has unknown or repeated names {unknown}; "
            f"valid: distinct names among {list(COEFFICIENTS)}"
        )
    if not names and not fit_current:
        raise ValueError("nothing to fit: give at least one coefficient or fit_current")


def _check_initial(initial, logs: tuple, names: tuple) -> None:
    if not isinstance(initial, SnakeParams):
        raise ValueError(f"initial={initial!r} is not a SnakeParams")
    for log in logs:
        if any(getattr(initial, g) != getattr(log.params, g) for g in _GEOMETRY):
            raise ValueError(
                f"{log.source}: the robot's geometry and mass (n_links, link_length, mass) = "
                f"{tuple(getattr(log.params, g) for g in _GEOMETRY)} differ from the initial "
                f"parameters' {tuple(getattr(initial, g) for g in _GEOMETRY)}; valid: logs "
                "of one robot"
            )
    for name in names:
        if getattr(initial, name) <= 0.0:
            raise ValueError(
                f"initial {name}={getattr(initial, name)!r} is not positive; the fit works "
                "on log(coefficient), so give a positive starting value"
            )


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
        logs = (logs,) if isinstance(logs, MeasuredLog) else tuple(logs)
        if not logs:
            raise ValueError("logs is empty; valid: at least one MeasuredLog")
        names = tuple(coefficients)
        _check_names(names, fit_current)
        if current_added_mass not in CURRENT_ADDED_MASS_FORMS:
            raise ValueError(
                f"current_added_mass={current_added_mass!r}; valid: {CURRENT_ADDED_MASS_FORMS}"
            )
        initial = logs[0].params if initial is None else initial
        _check_initial(initial, logs, names)
        if fit_current:
            for log in logs:
                if not log.has_pose:
                    raise LogError(
                        f"{log.source}: a current can only be fitted from logs with the pose "
                        "(heading and CM position); this log has joint data only"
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
        self._build_windows(window)
        self._build_starts()
        self.n_channels = self.measured.shape[1]
        self.size = self.n_global + int(self.free.sum())
        #: Number of replays run so far (one per residual evaluation or Jacobian column).
        self.replays = 0
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    # -- construction -------------------------------------------------------------------------

    def _build_windows(self, window: float) -> None:
        """Every log's windows, on the samples of all logs laid end to end."""
        starts, ends, steps, owner, measured, torques = [], [], [], [], [], []
        offset = 0
        for index, log in enumerate(self.logs):
            T = log.sample_time
            count = int(round(window / T))
            if count < 2 or window > log.duration / 2 + 1e-9:
                raise LogError(
                    f"{log.source}: window={window:g} s does not fit a {log.duration:.6g} s "
                    f"log sampled at {T:g} s; valid: {2 * T:g} s <= window <= "
                    f"{log.duration / 2:.6g} s"
                )
            local = make_windows(log.n_samples, count)
            starts.append(local.starts + offset)
            ends.append(local.ends + offset)
            steps.append(np.full(local.count, T / self.substeps))
            owner.append(np.full(local.count, index))
            measured.append(log.measurements()[1 : local.ends[-1] + 1])
            torques.append(log.torques)
            offset += log.n_samples
        self.window = int(round(window / self.log.sample_time)) * self.log.sample_time
        self.windows = Windows(np.concatenate(starts), np.concatenate(ends))
        #: The log of each window.
        self.window_log = np.concatenate(owner)
        self.plan = ReplayPlan(
            windows=self.windows,
            steps=np.concatenate(steps),
            torques=np.ascontiguousarray(np.vstack(torques)),
            substeps=self.substeps,
        )
        self.measured = np.vstack(measured)
        k = self.layout.n_joints
        weights = self.noise.channel_weights(k)
        no_pose = weights.copy()
        no_pose[2 * k :] = 0.0
        row_log = np.repeat(self.window_log, self.windows.lengths)
        poses = np.array([log.has_pose for log in self.logs])
        self.weights = (
            weights if poses.all() else np.where(poses[row_log][:, None], weights, no_pose)
        )
        #: The log of every compared sample (row of ``measured``).
        self.row_log = row_log

    def _build_starts(self) -> None:
        """The estimated window starts, their units and which of their entries are fitted."""
        k = self.layout.n_joints
        estimates, free = [], []
        width = 2 * k + 6
        for index, log in enumerate(self.logs):
            mine = self.window_log == index
            first = int(np.flatnonzero(mine)[0])
            local = Windows(
                self.windows.starts[mine] - self.windows.starts[first],
                self.windows.ends[mine] - self.windows.starts[first],
            )
            mask = np.ones((local.count, width), dtype=bool)
            if log.has_pose:
                joints, poses = initial_poses(log, local)
            else:
                joints = np.hstack([log.joint_angles[local.starts], log.joint_rates[local.starts]])
                poses = dead_reckoned_poses(self.model, self.initial, log, local, joints)
                mask[:, 2 * k : 2 * k + 3] = False  # heading and position: not observed
            estimates.append(np.hstack([joints, poses]))
            free.append(mask)
        #: Estimated window starts in window coordinates [phi, dphi, pose] (n_windows, 2n + 4).
        self.estimates = np.vstack(estimates)
        #: Which window-start entries are unknowns (n_windows, 2n + 4); row-major in ``z``.
        self.free = np.vstack(free)
        self.width = width
        #: One unit of each window-start offset (its noise level, or POSE_SCALES).
        self.start_scales = np.concatenate(
            [np.full(k, self.noise.joint_angle), np.full(k, self.noise.joint_rate), POSE_SCALES]
        )
        counts = self.free.sum(axis=1)
        self._first_unknown = self.n_global + np.concatenate([[0], np.cumsum(counts)[:-1]])

    # -- unknowns ----------------------------------------------------------------------------

    @property
    def global_names(self) -> tuple[str, ...]:
        """Names of the global unknowns: the fitted coefficients, then V_x, V_y if fitted."""
        return self.names + (CURRENT_NAMES if self.fit_current else ())

    def start(self) -> np.ndarray:
        """The starting point: every unknown 0 (initial coefficients, estimated starts)."""
        return np.zeros(self.size)

    def params(self, z: np.ndarray) -> SnakeParams:
        """The parameter set of the unknowns ``z``."""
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
        """The state of every window start, shape (n_windows, 2n + 4)."""
        offsets = np.zeros(self.free.shape)
        offsets[self.free] = z[self.n_global :]
        values = self.estimates + offsets * self.start_scales
        k = self.layout.n_joints
        return window_states(self.layout.n_links, values[:, : 2 * k], values[:, 2 * k :])

    def unknowns(self, global_values: np.ndarray, states: np.ndarray) -> np.ndarray:
        """The unknowns ``z`` of given global unknowns and window-start states (n_windows, 2n + 4).

        For starting from another fit (e.g. one with shorter windows); the entries that are
        not unknowns keep their estimates.
        """
        values = window_coordinates(self.layout.n_links, states)
        offsets = (values - self.estimates) / self.start_scales
        return np.concatenate([np.asarray(global_values, dtype=float), offsets[self.free]])

    # -- simulation and residuals --------------------------------------------------------------

    def simulate(self, zs: np.ndarray) -> np.ndarray:
        """Replayed states at the compared samples of each row of ``zs``, (B, R, 2n + 4).

        Every replay of the fit (residuals and Jacobian columns) goes through this one
        batch (:func:`~uwsnake.identification.replay.replay_batch`).
        """
        zs = np.atleast_2d(zs)
        self.replays += len(zs)
        coefficients = np.array([self.model.coefficients(self.params(z)) for z in zs])
        starts = np.array([self.window_starts(z) for z in zs])
        return replay_batch(self.model, coefficients, starts=starts, plan=self.plan)

    def channels(self, states: np.ndarray) -> np.ndarray:
        """The compared channels ``[phi, dphi, heading, p]`` of states, (..., 2n + 1)."""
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
        """Simulated minus measured channels (heading difference wrapped), (R, 2n + 1)."""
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
        """Weighted residual vector, shape (m,) with ``m = R (2n + 1)``."""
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
        """The Jacobian of :meth:`residual` at ``z`` as one sparse (m, size) matrix."""
        lin = self.linearise(z)
        m = lin.residual.size
        dense = sparse.csr_matrix(lin.global_columns)
        parts = [dense]
        blocks = sparse.block_diag(lin.blocks, format="csr") if lin.blocks else None
        if blocks is not None:
            parts.append(blocks)
        jac = sparse.hstack(parts, format="csr")
        if jac.shape != (m, self.size):
            raise RuntimeError(f"Jacobian of shape {jac.shape}; expected {(m, self.size)}")
        return jac

    def sample_rows(self) -> np.ndarray:
        """The row of :meth:`simulate`'s output of every sample of the logs end to end.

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
        """The rows of the residual vector that belong to each window."""
        c = self.n_channels
        return [slice(b.start * c, b.stop * c) for b in self.windows.row_blocks()]

    def start_columns(self, jac: sparse.csr_matrix) -> list[np.ndarray]:
        """Each window's block of the sparse ``jac``: its rows, its start unknowns (dense).

        Deprecated: :meth:`linearise` returns the blocks directly.
        """
        warnings.warn(
            "FitProblem.start_columns is deprecated; use FitProblem.linearise(z).blocks",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.blocks_of(jac)

    def blocks_of(self, jac: sparse.csr_matrix) -> list[np.ndarray]:
        """Each window's block of a sparse (m, size) Jacobian such as :meth:`jacobian`'s."""
        blocks, first = [], self.n_global
        for j, rows in enumerate(self.row_blocks()):
            count = int(self.free[j].sum())
            blocks.append(jac[rows, first : first + count].toarray())
            first += count
        return blocks

    def log_rows(self, index: int) -> np.ndarray:
        """The rows of the residual vector that belong to log ``index`` (boolean, (m,))."""
        return np.repeat(self.row_log == index, self.n_channels)

    def dof(self) -> int:
        """Residuals that carry data (non-zero weight) minus unknowns (at least 1)."""
        weighted = np.broadcast_to(self.weights, self.measured.shape)
        return max(int(np.count_nonzero(weighted)) - self.size, 1)
