"""The least-squares problem: unknowns, weighted simulation residuals and their Jacobian.

Unknowns ``z``, all scaled to order one:

- ``log(c / c_0)`` for every fitted coefficient ``c`` (:data:`COEFFICIENTS`): positive by
  construction, and a unit of ``z`` is a relative change;
- optionally the current ``(V_x, V_y) = V_0 + CURRENT_SCALE z``;
- per window, the offset of its starting state from the estimate, in window coordinates
  ``[phi, dphi, heading, p, heading rate, v]`` and in units of the noise (joint readings)
  or of :data:`POSE_SCALES`: the nuisance unknowns of multiple shooting.

Residuals: ``(simulated - measured) / std`` of the joint angles, joint rates, heading and
CM position at every compared sample (:data:`~uwsnake.identification.data.CHANNELS`). The
Jacobian is by forward differences; a window start moves only that window's residuals, so
one replay perturbs the same entry of every window's start at once (column grouping,
Curtis, Powell & Reid 1974), and a Jacobian costs ``n_global + 2n + 4`` replays, run as one
parallel batch.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

from uwsnake.identification.data import LogError, MeasuredLog, NoiseLevels
from uwsnake.identification.replay import (
    initial_poses,
    make_windows,
    replay_windows,
    window_coordinates,
    window_states,
)
from uwsnake.models.full import CURRENT_ADDED_MASS_FORMS, FullModel
from uwsnake.models.layout import StateLayout
from uwsnake.params import SnakeParams
from uwsnake.references.angles import wrap_angle
from uwsnake.validation import check_integer, check_real

__all__ = ["COEFFICIENTS", "CURRENT_NAMES", "CURRENT_SCALE", "POSE_SCALES", "FitProblem"]

#: The coefficients the fit can estimate (SnakeParams fields; docs/model.md).
COEFFICIENTS = ("c_t", "c_n", "mu_n", "c_t2", "c_n2", "lambda1", "lambda2", "lambda3")
#: Names of the current's two components.
CURRENT_NAMES = ("V_x", "V_y")
#: One unit of the current's fit variable [m/s].
CURRENT_SCALE = 0.05
#: One unit of each pose offset: [rad, m, m, rad/s, m/s, m/s]
#: (:data:`~uwsnake.identification.replay.POSE_NAMES`).
POSE_SCALES = np.array([0.01, 0.005, 0.005, 0.05, 0.01, 0.01])
#: Forward-difference step in the scaled unknowns.
_STEP = 1e-6


class FitProblem:
    """Weighted residuals and Jacobian of one log (minimised by :mod:`.solve`).

    Parameters
    ----------
    log : MeasuredLog
        The checked log.
    coefficients : sequence of str
        Which of :data:`COEFFICIENTS` to fit (keyword-only, as the rest); the others stay at
        their values in ``initial``.
    fit_current : bool
        Also fit a constant current (V_x, V_y).
    window : float
        Multiple-shooting window W [s] (at least two samples, at most half the log).
    noise : NoiseLevels
        Sensor noise; the residual weights are its inverse.
    initial : SnakeParams, optional
        Starting point (default ``log.params``); its geometry and mass must match the log's.
    current_added_mass : {"kelasidi", "invariant"}
        The plant's added-mass form in a current (:class:`~uwsnake.models.FullModel`).
    substeps : int
        RK4 steps per sample of the replay.
    """

    def __init__(
        self,
        log: MeasuredLog,
        *,
        coefficients=COEFFICIENTS,
        fit_current: bool = False,
        window: float = 2.0,
        noise: NoiseLevels | None = None,
        initial: SnakeParams | None = None,
        current_added_mass: str = "kelasidi",
        substeps: int = 1,
    ) -> None:
        names = tuple(coefficients)
        unknown = sorted(set(names) - set(COEFFICIENTS))
        if unknown or len(set(names)) != len(names):
            raise ValueError(
                f"coefficients={list(names)!r} has unknown or repeated names {unknown}; "
                f"valid: distinct names among {list(COEFFICIENTS)}"
            )
        if not names and not fit_current:
            raise ValueError("nothing to fit: give at least one coefficient or fit_current")
        if current_added_mass not in CURRENT_ADDED_MASS_FORMS:
            raise ValueError(
                f"current_added_mass={current_added_mass!r}; valid: {CURRENT_ADDED_MASS_FORMS}"
            )
        initial = log.params if initial is None else initial
        if not isinstance(initial, SnakeParams):
            raise ValueError(f"initial={initial!r} is not a SnakeParams")
        geometry = ("n_links", "link_length", "mass")
        if any(getattr(initial, g) != getattr(log.params, g) for g in geometry):
            raise ValueError(
                "initial parameters must keep the log's geometry and mass "
                f"(n_links, link_length, mass) = {tuple(getattr(log.params, g) for g in geometry)}"
            )
        for name in names:
            if getattr(initial, name) <= 0.0:
                raise ValueError(
                    f"initial {name}={getattr(initial, name)!r} is not positive; the fit works "
                    "on log(coefficient), so give a positive starting value"
                )
        T = log.sample_time
        window = check_real("window", window, positive=True, unit="s")
        steps = int(round(window / T))
        if steps < 2 or window > log.duration / 2 + 1e-9:
            raise LogError(
                f"{log.source}: window={window:g} s does not fit a {log.duration:.6g} s log "
                f"sampled at {T:g} s; valid: {2 * T:g} s <= window <= {log.duration / 2:.6g} s"
            )
        self.log = log
        self.names = names
        self.fit_current = bool(fit_current)
        self.window = steps * T
        self.noise = NoiseLevels() if noise is None else noise
        self.substeps = check_integer("substeps", substeps, minimum=1)
        # every coefficient explicit, so that none is re-derived from a fitted one
        explicit = {name: getattr(initial, name) for name in COEFFICIENTS}
        self.initial = initial.replace(**explicit)
        self.model = FullModel(self.initial, current_added_mass=current_added_mass)
        self.layout = StateLayout(log.n_links)
        self.windows = make_windows(log.n_samples, steps)
        joints, poses = initial_poses(log, self.windows)
        #: Estimated window starts in window coordinates [phi, dphi, pose] (n_windows, 2n + 4).
        self.estimates = np.hstack([joints, poses])
        k = self.layout.n_joints
        #: One unit of each window-start offset (its noise level, or POSE_SCALES).
        self.start_scales = np.concatenate(
            [np.full(k, self.noise.joint_angle), np.full(k, self.noise.joint_rate), POSE_SCALES]
        )
        self.measured = log.measurements()[1:]
        self.weights = self.noise.channel_weights(k)
        self.n_global = len(names) + (2 if self.fit_current else 0)
        self.width = self.estimates.shape[1]
        self.size = self.n_global + self.width * self.windows.count
        self.n_channels = self.measured.shape[1]
        #: Number of replays run so far (one per residual evaluation or Jacobian column).
        self.replays = 0
        self._last: tuple[np.ndarray, np.ndarray] | None = None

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
        offsets = z[self.n_global :].reshape(self.windows.count, self.width)
        values = self.estimates + offsets * self.start_scales
        k = self.layout.n_joints
        return window_states(self.layout.n_links, values[:, : 2 * k], values[:, 2 * k :])

    def unknowns(self, global_values: np.ndarray, states: np.ndarray) -> np.ndarray:
        """The unknowns ``z`` of given global unknowns and window-start states (n_windows, 2n + 4).

        For starting from another fit (e.g. one with shorter windows).
        """
        values = window_coordinates(self.layout.n_links, states)
        offsets = (values - self.estimates) / self.start_scales
        return np.concatenate([np.asarray(global_values, dtype=float), offsets.ravel()])

    # -- simulation and residuals --------------------------------------------------------------

    def simulate(self, zs: np.ndarray) -> np.ndarray:
        """Replayed states at samples 1 .. N - 1 of each row of ``zs``, (B, N - 1, 2n + 4)."""
        zs = np.atleast_2d(zs)
        self.replays += len(zs)
        coefficients = np.array([self.model.coefficients(self.params(z)) for z in zs])
        starts = np.array([self.window_starts(z) for z in zs])
        return replay_windows(
            self.model,
            coefficients,
            starts=starts,
            windows=self.windows,
            torques=self.log.torques,
            sample_time=self.log.sample_time,
            substeps=self.substeps,
        )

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
        """Simulated minus measured channels (heading difference wrapped), (N - 1, 2n + 1)."""
        return self._errors(np.asarray(z, dtype=float)[None])[0]

    def _errors(self, zs: np.ndarray) -> np.ndarray:
        difference = self.channels(self.simulate(zs)) - self.measured
        heading = 2 * self.layout.n_joints
        difference[..., heading] = wrap_angle(difference[..., heading])
        return difference

    def residual(self, z: np.ndarray) -> np.ndarray:
        """Weighted residual vector, shape (m,) with ``m = (N - 1) (2n + 1)``."""
        z = np.asarray(z, dtype=float)
        if self._last is not None and np.array_equal(self._last[0], z):
            return self._last[1].copy()
        value = (self.errors(z) * self.weights).ravel()
        self._last = (z.copy(), value)
        return value.copy()

    def jacobian(self, z: np.ndarray) -> sparse.csr_matrix:
        """Forward-difference Jacobian of :meth:`residual`, sparse (m, size).

        One batch of ``n_global + 2n + 4`` replays: one per global unknown, and one per
        window-start entry, perturbed in every window at once.
        """
        global_columns, blocks = self._columns(np.asarray(z, dtype=float))
        m = global_columns.shape[0]
        rows = [np.tile(np.arange(m), self.n_global)]
        cols = [np.repeat(np.arange(self.n_global), m)]
        values = [global_columns.T.ravel()]
        for j, (block, columns) in enumerate(zip(self.row_blocks(), blocks, strict=True)):
            first = self.n_global + j * self.width
            rows_j = np.arange(block.start, block.stop)
            rows.append(np.repeat(rows_j, self.width))
            cols.append(np.tile(np.arange(first, first + self.width), rows_j.size))
            values.append(columns.ravel())
        jac = sparse.coo_matrix(
            (np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))),
            shape=(m, self.size),
        )
        return jac.tocsr()

    def _columns(self, z: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """Global columns (m, n_global) and each window's start block (rows_j, 2n + 4)."""
        base = self.residual(z)
        g = self.n_global
        trials = np.repeat(z[None], g + self.width, axis=0)
        trials[np.arange(g), np.arange(g)] += _STEP
        for c in range(self.width):
            trials[g + c, g + c :: self.width] += _STEP
        columns = ((self._errors(trials) * self.weights).reshape(len(trials), -1) - base) / _STEP
        blocks = [columns[g:, rows].T.copy() for rows in self.row_blocks()]
        return columns[:g].T, blocks

    def row_blocks(self) -> list[slice]:
        """The rows of the residual vector that belong to each window."""
        c = self.n_channels
        return [slice(b.start * c, b.stop * c) for b in self.windows.row_blocks()]

    def start_columns(self, jac: sparse.csr_matrix) -> list[np.ndarray]:
        """Each window's block of ``jac``: its rows, its window-start columns (dense)."""
        blocks = []
        for j, rows in enumerate(self.row_blocks()):
            first = self.n_global + j * self.width
            blocks.append(jac[rows, first : first + self.width].toarray())
        return blocks
