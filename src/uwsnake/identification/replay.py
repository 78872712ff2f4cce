"""Open-loop torque replay: the windows of multiple shooting and their starting states.

The logged torques are what the plant received (ideal actuators), so a candidate parameter
set is judged by replaying them open loop and comparing the simulated channels with the
measured ones. One replay over a whole log drifts (the CM position integrates every
error); multiple shooting restarts the replay at the start of every window of ``W``
seconds, which keeps the residuals a smooth, well-conditioned function of the coefficients.

The state at a window start is estimated from the log: the joint angles and rates as
logged, the heading and CM position and their rates (the CM velocity is not measured) from
a local cubic fit. The fit then refines every window's start as nuisance unknowns
(:mod:`uwsnake.identification.problem`): restarting from the noisy logged state itself
would leave the replay offset for the whole window (an open-loop joint has no stiffness to
pull it back) and bias the coefficients.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import prange
from scipy.signal import savgol_filter

from uwsnake._compiled import njit
from uwsnake.control.base import Controller
from uwsnake.identification.data import MeasuredLog
from uwsnake.models.chain import chain_matrices
from uwsnake.models.compiled import rk4_interval
from uwsnake.models.full import FullModel
from uwsnake.models.layout import StateLayout
from uwsnake.references.gaits import Reference
from uwsnake.validation import check_array, check_integer, check_real

__all__ = [
    "POSE_NAMES",
    "ReplayTorques",
    "Windows",
    "initial_poses",
    "make_windows",
    "replay_windows",
    "window_coordinates",
    "window_states",
]

#: The pose entries of a window start after its joint angles and rates (window coordinates).
POSE_NAMES = ("heading", "p_x", "p_y", "heading_rate", "v_x", "v_y")
#: Span of the local fit of the heading and the CM position [s].
_POSE_SPAN = 0.5


class ReplayTorques(Controller):
    """A controller that returns the logged torque of each sample: open-loop replay.

    For :class:`uwsnake.sim.Simulation`: with ideal actuators the plant then receives exactly
    the torques of the log.

    Parameters
    ----------
    torques : ndarray, shape (N, n - 1)
        Torque of sample k, held over ``[t_0 + k T, t_0 + (k + 1) T)`` [N m].
    sample_time : float
        T [s].
    t0 : float
        Time of sample 0 [s] (keyword-only).
    """

    def __init__(self, torques: np.ndarray, sample_time: float, *, t0: float = 0.0) -> None:
        torques = np.asarray(torques, dtype=float)
        if torques.ndim != 2 or torques.shape[0] < 1 or torques.shape[1] < 1:
            raise ValueError(f"torques has shape {torques.shape}; expected (N, n - 1)")
        self.torques = check_array("torques", torques, torques.shape)
        self.n_links = torques.shape[1] + 1
        self.sample_time = check_real("sample_time", sample_time, positive=True, unit="s")
        self.t0 = check_real("t0", t0, unit="s")

    def reset(self, t0: float, x0: np.ndarray, reference: Reference) -> None:
        """Nothing to clear: the table is fixed."""

    def update(self, t: float, x: np.ndarray, reference: Reference) -> np.ndarray:
        """Return the torque of the sample at ``t`` (the last one after the table ends)."""
        k = int(round((t - self.t0) / self.sample_time))
        return self.torques[min(max(k, 0), len(self.torques) - 1)].copy()


@dataclass(frozen=True)
class Windows:
    """The windows of multiple shooting over a log of N samples.

    Window j is simulated from sample ``starts[j]`` to sample ``ends[j]``; its residuals are
    taken at samples ``starts[j] + 1 .. ends[j]``, and ``ends[j] = starts[j + 1]``, so every
    torque is used once and every sample but the first is compared once.

    Attributes
    ----------
    starts, ends : ndarray of int, shape (n_windows,)
    """

    starts: np.ndarray
    ends: np.ndarray

    @property
    def count(self) -> int:
        """Number of windows."""
        return int(self.starts.size)

    @property
    def lengths(self) -> np.ndarray:
        """Residual samples per window (``ends - starts``)."""
        return self.ends - self.starts

    def row_blocks(self) -> list[slice]:
        """The residual samples of each window as slices of the compared samples 1 .. N - 1."""
        edges = np.concatenate([[0], np.cumsum(self.lengths)])
        return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]


def make_windows(n_samples: int, samples_per_window: int) -> Windows:
    """Split the samples 0 to ``n_samples - 1`` into windows of ``samples_per_window`` steps.

    A last window shorter than half a window is merged into the one before it.

    Returns
    -------
    Windows
    """
    n_samples = check_integer("n_samples", n_samples, minimum=2)
    length = check_integer("samples_per_window", samples_per_window, minimum=1)
    starts = list(range(0, n_samples - 1, length))
    if len(starts) > 1 and (n_samples - 1 - starts[-1]) < length / 2:
        starts.pop()
    ends = starts[1:] + [n_samples - 1]
    return Windows(np.array(starts, dtype=int), np.array(ends, dtype=int))


def initial_poses(log: MeasuredLog, windows: Windows) -> tuple[np.ndarray, np.ndarray]:
    """Estimate the joint state and the pose at every window start from the log.

    The joint angles and rates as logged; the heading, the CM position and their rates from
    a cubic Savitzky-Golay fit over 0.5 s (Savitzky & Golay 1964; the rates are the
    derivative of the local fit).

    Returns
    -------
    joints : ndarray, shape (n_windows, 2n - 2)
        ``[phi, dphi]`` at each window start.
    poses : ndarray, shape (n_windows, 6)
        ``[heading, p_x, p_y, heading rate, v_x, v_y]`` (:data:`POSE_NAMES`).
    """
    T = log.sample_time

    def smooth(values: np.ndarray, span: float, deriv: int = 0) -> np.ndarray:
        longest = log.n_samples if log.n_samples % 2 else log.n_samples - 1
        window = min(int(round(span / T)) | 1, longest)  # an odd number of samples
        if window <= 3:
            return np.gradient(values, T, axis=0) if deriv else values
        return savgol_filter(values, window, 3, deriv=deriv, delta=T, axis=0, mode="interp")

    pose = np.column_stack([log.heading, log.position])
    at = windows.starts
    joints = np.hstack([log.joint_angles[at], log.joint_rates[at]])
    poses = np.hstack([smooth(pose, _POSE_SPAN)[at], smooth(pose, _POSE_SPAN, 1)[at]])
    return joints, poses


def window_states(n_links: int, joints: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Full states ``[theta, p, dtheta, dp]`` from joint states and poses, one per row.

    ``theta = T phi + e varphi`` (docs/conventions.md; ``T = D^T (D D^T)^{-1}``).

    Parameters
    ----------
    n_links : int
        Number of links n.
    joints : ndarray, shape (W, 2n - 2)
        ``[phi, dphi]``.
    poses : ndarray, shape (W, 6)
        :data:`POSE_NAMES`.

    Returns
    -------
    ndarray, shape (W, 2n + 4)
    """
    layout = StateLayout(n_links)
    lift = chain_matrices(n_links).T
    k = layout.n_joints
    states = np.zeros((joints.shape[0], layout.size))
    states[:, layout.link_angles] = joints[:, :k] @ lift.T + poses[:, :1]
    states[:, layout.position] = poses[:, 1:3]
    states[:, layout.link_rates] = joints[:, k:] @ lift.T + poses[:, 3:4]
    states[:, layout.velocity] = poses[:, 4:6]
    return states


def window_coordinates(n_links: int, states: np.ndarray) -> np.ndarray:
    """The inverse of :func:`window_states`: ``[phi, dphi, pose]`` of full states, per row."""
    layout = StateLayout(n_links)
    states = np.atleast_2d(states)
    return np.column_stack(
        [
            layout.joint_angles(states),
            layout.joint_rates(states),
            layout.heading(states),
            states[:, layout.position],
            states[:, layout.link_rates].mean(axis=1),
            states[:, layout.velocity],
        ]
    )


@njit(cache=True, parallel=True)
def _replay_batch(coefficients, starts, first, last, torques, step, substeps, geometry, out):
    """Every run b of the batch: windows j from ``starts[b, j]``, RK4 with torques held."""
    rate = np.zeros(starts.shape[2])
    for b in prange(starts.shape[0]):
        for j in range(first.shape[0]):
            x = starts[b, j].copy()
            for k in range(first[j], last[j]):
                x = rk4_interval(x, torques[k], rate, step, substeps, coefficients[b], geometry)
                for i in range(x.shape[0]):
                    out[b, k, i] = x[i]  # sample k + 1 is row k


def replay_windows(
    model: FullModel,
    coefficients: np.ndarray,
    *,
    starts: np.ndarray,
    windows: Windows,
    torques: np.ndarray,
    sample_time: float,
    substeps: int = 1,
) -> np.ndarray:
    """Replay the torques over every window from its initial state, for a batch of runs.

    The plant is the compiled model of :class:`~uwsnake.models.FullModel` (classical RK4 with
    ``substeps`` steps per sample, the same integration as ``FullModel.advance``), called
    through :mod:`uwsnake.models.compiled` in one compiled loop; the runs of a batch run in
    parallel threads.

    Parameters
    ----------
    model : FullModel
        The plant (its geometry; the coefficients are ``coefficients``).
    coefficients : ndarray, shape (B, N_COEF) or (N_COEF,)
        Packed coefficients of each run (:meth:`FullModel.coefficients`).
    starts : ndarray, shape (B, n_windows, 2n + 4) or (n_windows, 2n + 4)
        Initial state of each window of each run (keyword-only, as the rest).
    windows : Windows
        The multiple-shooting windows over the log (:func:`make_windows`).
    torques : ndarray, shape (N, n - 1)
        The logged torques.
    sample_time : float
        T [s].
    substeps : int
        RK4 steps per sample.

    Returns
    -------
    ndarray, shape (B, N - 1, 2n + 4) (or (N - 1, 2n + 4) for one run)
        The simulated state at samples 1 .. N - 1, each from the window that ends at or after
        it (a window whose replay blew up is NaN).
    """
    single = np.ndim(coefficients) == 1
    coefficients = np.atleast_2d(np.asarray(coefficients, dtype=float))
    starts = np.asarray(starts, dtype=float)
    starts = starts[None] if starts.ndim == 2 else starts
    if starts.shape != (coefficients.shape[0], windows.count, model.state_size):
        raise ValueError(
            f"starts has shape {starts.shape}; expected ({coefficients.shape[0]}, "
            f"{windows.count}, {model.state_size})"
        )
    out = np.empty((coefficients.shape[0], int(windows.ends[-1]), model.state_size))
    _replay_batch(
        np.ascontiguousarray(coefficients),
        np.ascontiguousarray(starts),
        windows.starts,
        windows.ends,
        np.ascontiguousarray(torques, dtype=float),
        sample_time / substeps,
        substeps,
        model.geometry,
        out,
    )
    blown = ~np.isfinite(out).all(axis=2)  # (B, N - 1)
    for first, last in zip(windows.starts, windows.ends, strict=True):
        bad = blown[:, first:last].any(axis=1)
        out[bad, first:last] = np.nan
    return out[0] if single else out
