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
from scipy.signal import savgol_filter

from uwsnake.control.base import Controller
from uwsnake.identification._replay_kernel import FEWEST_IN_LANES, chunk_pairs, replay_pairs
from uwsnake.identification.data import MeasuredLog
from uwsnake.models.chain import chain_matrices
from uwsnake.models.full import FullModel
from uwsnake.models.layout import StateLayout
from uwsnake.references.gaits import Reference
from uwsnake.validation import check_array, check_integer, check_real

__all__ = [
    "POSE_NAMES",
    "ReplayPlan",
    "ReplayTorques",
    "Windows",
    "dead_reckoned_poses",
    "initial_poses",
    "make_windows",
    "replay_batch",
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
        self.torques = check_array("torques", torques, shape=torques.shape)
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
        The sample at which each window starts and ends.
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
        """The residual samples of each window as slices of the compared samples 1 .. N - 1.

        Returns
        -------
        list of slice
            Window j's rows ``sum(lengths[:j]) .. sum(lengths[:j + 1]) - 1``, in order.
        """
        edges = np.concatenate([[0], np.cumsum(self.lengths)])
        return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]


def make_windows(n_samples: int, samples_per_window: int) -> Windows:
    """Split the samples 0 to ``n_samples - 1`` into windows of ``samples_per_window`` steps.

    A last window shorter than half a window is merged into the one before it.

    Parameters
    ----------
    n_samples : int
        Number of samples N of the log (at least 2).
    samples_per_window : int
        Sample intervals per window (at least 1).

    Returns
    -------
    Windows
        Covering samples 0 .. N - 1, each window ending where the next starts.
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

    Parameters
    ----------
    log : MeasuredLog
        The log, with the pose.
    windows : Windows
        Windows on the log's samples (:func:`make_windows`).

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


def window_states(n_links: int, joints: np.ndarray, *, poses: np.ndarray) -> np.ndarray:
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
        One full state ``[theta, p, dtheta, dp]`` per row [rad, m, rad/s, m/s].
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
    """The inverse of :func:`window_states`: ``[phi, dphi, pose]`` of full states, per row.

    Parameters
    ----------
    n_links : int
        Number of links n.
    states : ndarray, shape (W, 2n + 4) or (2n + 4,)
        Full states ``[theta, p, dtheta, dp]``.

    Returns
    -------
    ndarray, shape (W, 2n + 4)
        ``[phi, dphi, heading, p_x, p_y, heading rate, v_x, v_y]`` per row [rad, rad/s, rad,
        m, m, rad/s, m/s, m/s]; the heading rate is the mean link rate.
    """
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


@dataclass(frozen=True)
class ReplayPlan:
    """What every replay of a fit shares: the windows, their time steps and the torques.

    Attributes
    ----------
    windows : Windows
        On the samples of all logs laid end to end (no window crosses from one log into
        the next).
    steps : ndarray, shape (n_windows,)
        The RK4 step of each window [s] (its log's sample time / ``substeps``).
    torques : ndarray, shape (N, n - 1)
        The logged torques of every sample, held from ``t_k`` to ``t_{k+1}`` [N m].
    substeps : int
        RK4 steps per sample.
    """

    windows: Windows
    steps: np.ndarray
    torques: np.ndarray
    substeps: int = 1


def replay_batch(
    model: FullModel, coefficients: np.ndarray, *, starts: np.ndarray, plan: ReplayPlan
) -> np.ndarray:
    """Replay the torques over every window, for a batch of parameter sets and window starts.

    The one function through which every simulation of the identification runs (a fit's
    residuals and Jacobian columns, the plan's information): B runs, each a packed
    coefficient vector and the start state of every window. The plant is the compiled
    model of :class:`~uwsnake.models.FullModel` (classical RK4, ``plan.substeps`` steps per
    sample, the same integration as ``FullModel.advance``), called through
    :mod:`uwsnake.models.compiled`: the (run, window) pairs that share a time step advance
    together in vector lanes (``rk4_lanes``), each pair's states bit for bit those of the
    pair replayed alone, and the chunks of pairs run in parallel threads
    (:mod:`uwsnake.identification._replay_kernel`).

    Parameters
    ----------
    model : FullModel
        The plant (its geometry; the coefficients are ``coefficients``).
    coefficients : ndarray, shape (B, N_COEF)
        Packed coefficients of each run (:meth:`FullModel.coefficients`).
    starts : ndarray, shape (B, n_windows, 2n + 4)
        Initial state of each window of each run (keyword-only, as the rest).
    plan : ReplayPlan
        The windows, time steps and torques every run shares.

    Returns
    -------
    ndarray, shape (B, R, 2n + 4)
        The simulated state at every compared sample (window j's samples ``starts[j] + 1 ..
        ends[j]``, the windows in order; a window whose replay blew up is NaN).
    """
    coefficients = np.atleast_2d(np.asarray(coefficients, dtype=float))
    starts = np.asarray(starts, dtype=float)
    windows = plan.windows
    if starts.shape != (coefficients.shape[0], windows.count, model.state_size):
        raise ValueError(
            f"starts has shape {starts.shape}; expected ({coefficients.shape[0]}, "
            f"{windows.count}, {model.state_size})"
        )
    edges = np.concatenate([[0], np.cumsum(windows.lengths)])
    out = np.empty((coefficients.shape[0], int(edges[-1]), model.state_size))
    steps = np.ascontiguousarray(plan.steps, dtype=float)
    pairs, chunk_edges = chunk_pairs(steps, windows.lengths, runs=coefficients.shape[0])
    replay_pairs(
        np.ascontiguousarray(coefficients),
        np.ascontiguousarray(starts),
        windows.starts,
        windows.ends,
        edges[:-1].astype(np.int64),
        steps,
        np.ascontiguousarray(plan.torques, dtype=float),
        plan.substeps,
        model.geometry,
        (pairs, chunk_edges, FEWEST_IN_LANES),
        out,
    )
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        bad = ~np.isfinite(out[:, a:b]).all(axis=(1, 2))
        out[bad, a:b] = np.nan
    return out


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
    """Replay the torques of one log over every window from its initial state.

    :func:`replay_batch` for one log whose windows cover samples 1 .. N - 1.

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
        The simulated state at samples 1 .. N - 1 (a window whose replay blew up is NaN).
    """
    single = np.ndim(coefficients) == 1
    coefficients = np.atleast_2d(np.asarray(coefficients, dtype=float))
    starts = np.asarray(starts, dtype=float)
    starts = starts[None] if starts.ndim == 2 else starts
    plan = ReplayPlan(
        windows=windows,
        steps=np.full(windows.count, sample_time / substeps),
        torques=np.asarray(torques, dtype=float),
        substeps=substeps,
    )
    out = replay_batch(model, coefficients, starts=starts, plan=plan)
    return out[0] if single else out


def dead_reckoned_poses(
    model: FullModel, params, *, log: MeasuredLog, windows: Windows, joints: np.ndarray
) -> np.ndarray:
    """Window-start poses of a log without the pose, replayed from rest window after window.

    The robot is taken at rest at the first sample (heading 0, CM at the origin); each
    window is replayed with ``params`` from the logged joint state and that pose, and its
    end gives the next window's pose (heading, CM position and their rates): the joint
    readings are kept, the unmeasured velocities carried over.

    Parameters
    ----------
    model : FullModel
        The plant's geometry.
    params : SnakeParams
        The coefficients replayed (the fit's start).
    log : MeasuredLog
        The log (its torques and sample time).
    windows : Windows
        Its windows (sample indices of this log).
    joints : ndarray, shape (n_windows, 2n - 2)
        ``[phi, dphi]`` at each window start, as logged.

    Returns
    -------
    ndarray, shape (n_windows, 6)
        :data:`POSE_NAMES` at each window start.
    """
    k = log.n_links - 1
    coefficients = model.coefficients(params)[None]
    poses = np.zeros((windows.count, 6))
    for j in range(windows.count - 1):
        one = Windows(windows.starts[j : j + 1], windows.ends[j : j + 1])
        start = window_states(log.n_links, joints[j : j + 1], poses=poses[j : j + 1])
        plan = ReplayPlan(
            windows=one,
            steps=np.array([log.sample_time]),
            torques=log.torques,
        )
        end = replay_batch(model, coefficients, starts=start[None], plan=plan)[0, -1]
        pose = window_coordinates(log.n_links, end)[0, 2 * k :]
        poses[j + 1] = pose if np.all(np.isfinite(pose)) else 0.0
    return poses
