"""The compiled executor: many runs of one linear controller in one compiled loop.

Per-run Python overhead dominates a short simulation (the compiled plant is about 20 % of a
10 s paper-case run). A controller that is linear time-invariant in the joint state and the
reference (:class:`uwsnake.control.LinearForm`: PD, the L1 controllers, computed torque) runs
inside the compiled loop with the plant, so a batch of runs that share the controller, the
reference and the actuators costs one kernel call. The loop keeps the order of
:class:`~uwsnake.sim.Simulation` and calls the same actuator stage as the Python executor;
tests check both against the same specification.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from uwsnake._compiled import njit
from uwsnake.control.base import LinearForm
from uwsnake.deprecation import keyword_only_after
from uwsnake.models.compiled import (
    MAX_LANE_LINKS,
    dopri_interval,
    dopri_lanes,
    max_abs,
    rk4_interval,
    rk4_lanes,
)
from uwsnake.models.full import FullModel
from uwsnake.progress import progress_bar
from uwsnake.sim._controller_maps import (
    BLOCK_ROWS,
    SPAN_GAP,
    Blocks,
    FloatArray,
    IntArray,
    affine_into,
    block_rows,
    sparse_rows,
)
from uwsnake.sim.actuators import ActuatorState, actuator_stage
from uwsnake.sim.recorder import spans
from uwsnake.sim.simulation import ADAPTIVE_ATOL, ADAPTIVE_RTOL

__all__ = [
    "BLOCK_ROWS",
    "CHUNK_WORK",
    "SPAN_GAP",
    "block_rows",
    "chunk_rows",
    "run_chunks",
    "sparse_rows",
]

BoolArray = NDArray[np.bool_]
#: The lane-layout buffers ``(x, u, w, coef)`` of :func:`_integrate_lanes`.
Lanes = tuple[FloatArray, FloatArray, FloatArray, FloatArray]


@njit(cache=True)
def _run_batch(
    x_now: FloatArray,
    z_now: FloatArray,
    previous: FloatArray,
    queue: FloatArray,
    h_now: FloatArray,
    start: int,
    stop: int,
    base: int,
    last_row: int,
    coefs: FloatArray,
    geometry: FloatArray,
    w: FloatArray,
    state_pattern: Blocks,
    output_pattern: Blocks,
    torque_d: FloatArray,
    rate_d: FloatArray,
    sample_time: float,
    substeps: int,
    adaptive: bool,
    rtol: float,
    atol: float,
    limit: FloatArray,
    rate_step: FloatArray,
    efficiency: FloatArray,
    max_rate: float,
    lanes: Lanes | None,
    states: FloatArray,
    outputs: FloatArray,
    diverged: IntArray,
    stiff: BoolArray,
) -> None:
    """Rows ``start..stop - 1`` of the sampled-data loop of :class:`~uwsnake.sim.Simulation`.

    ``x_now``, ``z_now`` (controller state), ``previous`` and ``queue`` (actuator memory) and
    ``h_now`` (the adaptive integrator's next trial step) hold each run's loop state at row
    ``start`` and are advanced to row ``stop`` in place. The row buffers ``w``, ``torque_d``,
    ``rate_d``, ``states`` and ``outputs`` start at row ``base``; ``last_row`` is the run's
    final row (recorded, not integrated). The plant is integrated by
    Dormand-Prince 5(4) to ``rtol``, ``atol`` (``adaptive``) or ``substeps`` RK4 steps;
    ``diverged[j] >= 0`` marks a run that diverged (it is skipped). ``outputs`` rows are
    ``[u; s]``: the recorded torque and the logged signals. The runs advance together, a
    sample at a time, so the controller's products (dense blocks, ``affine_into``) serve
    all of them at once, and their plants in vector lanes when ``lanes`` holds the lane
    buffers of :func:`_integrate_lanes` (None: one run at a time); each run's arithmetic is
    that of a run alone.
    """
    n_batch, size = states.shape[0], states.shape[2]
    n = geometry.shape[0]
    k = n - 1
    q = z_now.shape[1]
    zv = np.zeros((q + 2 * k + w.shape[1], n_batch))  # [z; v] per run, v = [phi; dphi; ref]
    y = np.empty((outputs.shape[2], n_batch))
    z_next = np.empty((q, n_batch))
    acc = np.empty((BLOCK_ROWS, n_batch))
    command = np.empty(k)
    limited = np.empty(k)
    delivered = np.empty((n_batch, k))
    no_rate = np.zeros(size)
    disturbed = torque_d.shape[1] > 0
    for j in range(n_batch):  # a run that diverged in an earlier chunk: NaN rows
        if diverged[j] >= 0:
            states[j] = np.nan
            outputs[j] = np.nan
    for r in range(start, stop):
        # 1-2. reference and measured joint state [phi; dphi] = [D theta; D dtheta]
        for j in range(n_batch):
            if diverged[j] >= 0:
                continue
            x, z = x_now[j], z_now[j]
            for i in range(q):
                zv[i, j] = z[i]
            for i in range(k):
                zv[q + i, j] = x[i] - x[i + 1]
                zv[q + k + i, j] = x[n + 2 + i] - x[n + 3 + i]
            for i in range(w.shape[1]):
                zv[q + 2 * k + i, j] = w[r - base, i]
        affine_into(y, zv, acc, *output_pattern)  # 3. [u; s] = C z + D v
        for j in range(n_batch):
            if diverged[j] >= 0:
                continue
            # 4. the actuator stage (shared with the Python executor)
            for i in range(k):
                command[i] = y[i, j]
            actuator_stage(
                command,
                limit,
                rate_step,
                efficiency,
                previous[j],
                queue[j],
                r,
                limited,
                delivered[j],
            )
            # 6. record
            for i in range(size):
                states[j, r - base, i] = x_now[j, i]
            for i in range(k):
                outputs[j, r - base, i] = limited[i]
            for i in range(k, y.shape[0]):
                outputs[j, r - base, i] = y[i, j]
        if r == last_row:
            break
        affine_into(z_next, zv, acc, *state_pattern)  # z+ = A z + B v
        for j in range(n_batch):
            if diverged[j] >= 0:
                continue
            for i in range(q):
                z_now[j, i] = z_next[i, j]
            # 5. disturbance held over the sample
            if disturbed:
                for i in range(k):
                    delivered[j, i] += torque_d[j, r - base, i]
        if lanes is not None:  # 7. every run's plant at once, one per vector lane
            _integrate_lanes(
                x_now, delivered, rate_d, r - base, h_now, lanes, diverged, stiff,
                sample_time, substeps, adaptive, rtol, atol, geometry,
            )  # fmt: skip
        for j in range(n_batch):
            if diverged[j] >= 0:
                continue
            if lanes is None:  # 7. the plant integrated to the next sample
                rate = rate_d[j, r - base] if disturbed else no_rate
                if adaptive:  # the integrators return a new state
                    x, h_now[j], steps = dopri_interval(
                        x_now[j],
                        delivered[j],
                        rate,
                        sample_time,
                        h_now[j],
                        rtol,
                        atol,
                        coefs[j],
                        geometry,
                    )
                    stiff[j] = steps < 0
                else:
                    h = sample_time / substeps
                    x = rk4_interval(x_now[j], delivered[j], rate, h, substeps, coefs[j], geometry)
                for i in range(size):
                    x_now[j, i] = x[i]
            if not max_abs(x_now[j], n + 2) <= max_rate:
                diverged[j] = r
                states[j, r + 1 - base :] = np.nan
                outputs[j, r + 1 - base :] = np.nan


@njit(cache=True)
def _integrate_lanes(
    x_now: FloatArray,
    delivered: FloatArray,
    rate_d: FloatArray,
    row: int,
    h_now: FloatArray,
    lanes: Lanes,
    diverged: IntArray,
    stiff: BoolArray,
    sample_time: float,
    substeps: int,
    adaptive: bool,
    rtol: float,
    atol: float,
    geometry: FloatArray,
) -> None:
    """Step 7 of :func:`_run_batch` for every run that has not diverged, in vector lanes.

    ``lanes = (x, u, w, coef)`` holds the lane-layout buffers (``coef`` (N_COEF, B) filled
    once per chunk); each run's result is that of the single-run integrator, bit for bit.
    """
    x, u, w, coef = lanes
    n_batch, size = x_now.shape
    disturbed = rate_d.shape[1] > 0
    active = np.empty(n_batch, dtype=np.bool_)
    for j in range(n_batch):
        active[j] = diverged[j] < 0
        for i in range(size):
            x[i, j] = x_now[j, i]
            w[i, j] = rate_d[j, row, i] if disturbed else 0.0
        for i in range(delivered.shape[1]):
            u[i, j] = delivered[j, i]
    if adaptive:
        steps = dopri_lanes(x, u, w, sample_time, h_now, rtol, atol, coef, geometry[0], active)
        for j in range(n_batch):
            if active[j]:
                stiff[j] = steps[j] < 0
    else:
        rk4_lanes(x, u, w, sample_time / substeps, substeps, coef, geometry[0], active)
    for j in range(n_batch):
        if active[j]:
            for i in range(size):
                x_now[j, i] = x[i, j]


#: Work of one compiled chunk, in RK4 steps of a 9-link robot (~0.2 s of wall time).
CHUNK_WORK = 30_000


@keyword_only_after  # substeps positional until the next release
def chunk_rows(n_links: int, n_batch: int, *, substeps: int) -> int:
    """Rows per compiled call: about :data:`CHUNK_WORK` 9-link RK4 steps (the rhs is O(n)).

    Parameters
    ----------
    n_links : int
        Number of links n of the plant.
    n_batch : int
        Number of runs B advanced together.
    substeps : int
        Keyword-only. Integrator steps per sample period.

    Returns
    -------
    int
        The number of sample rows per chunk, at least 1.
    """
    per_row = n_batch * substeps * max(1.0, n_links / 9.0)
    return max(1, int(CHUNK_WORK / per_row))


@keyword_only_after  # stage positional until the next release
def run_chunks(
    model: FullModel,
    form: LinearForm,
    *,
    stage: ActuatorState,
    x0: np.ndarray,
    coefficients: np.ndarray,
    t0: float,
    rows: int,
    sample_time: float,
    inputs: Callable[[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]],
    sink: Callable[[int, np.ndarray, np.ndarray], None],
    integrator: str = "adaptive",
    substeps: int = 1,
    rtol: float = ADAPTIVE_RTOL,
    atol: float = ADAPTIVE_ATOL,
    max_rate: float = 1e3,
    progress: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """The compiled loop of B runs over ``rows`` sample instants, one chunk of rows at a time.

    Parameters
    ----------
    model : FullModel
        The plant's geometry (n links).
    form : LinearForm
        The controller as a discrete linear system.
    stage : ActuatorState
        Keyword-only. The bound actuator stage (:meth:`~uwsnake.sim.Actuators.bind`).
    x0 : ndarray, shape (B, 2n + 4)
        Keyword-only. The initial states at ``t0``.
    coefficients : ndarray, shape (B, N_COEF)
        Keyword-only. The plant coefficients of each run.
    t0 : float
        Keyword-only. The first instant [s]; the rows are at ``t0 + k sample_time``.
    rows : int
        Keyword-only. Number of sample instants (k < ``rows``).
    sample_time : float
        Keyword-only. The controller's period [s].
    inputs : callable
        Keyword-only. ``inputs(start, stop) -> (w, torque_d, rate_d)``: rows
        ``start..stop - 1`` (c of them) of the reference vectors (c, m_w) and of the
        disturbances (B, c, n - 1) and (B, c, 2n + 4), or (B, 0, .) for none.
    sink : callable
        Keyword-only. ``sink(start, states, outputs)`` takes a chunk's rows (B, c, 2n + 4)
        and (B, c, p) (``[u; s]``; NaN after a divergence).
    integrator, substeps, rtol, atol, max_rate, progress : optional
        Keyword-only. As in :func:`uwsnake.sim._batch_runs.run_linear_form`.

    Returns
    -------
    diverged : ndarray of int, shape (B,)
        The row over whose interval each run diverged, -1 if it did not.
    stiff : ndarray of bool, shape (B,)
        Whether each run stopped because the adaptive integrator needed too many steps.
    """
    n_batch, n = x0.shape[0], model.n_links
    joint_states = model.layout.joint_state(x0)  # the encoders: y0 = [D theta0; D dtheta0]
    z0 = np.array([form.initial_state(y0) for y0 in joint_states]).reshape(
        n_batch, form.A.shape[0]
    )
    diverged = np.full(n_batch, -1, dtype=np.int64)
    stiff = np.zeros(n_batch, dtype=np.bool_)
    loop_state = (
        x0.copy(),
        np.ascontiguousarray(z0, dtype=float),
        np.zeros((n_batch, n - 1)),
        np.zeros((n_batch, stage.delay_samples, n - 1)),
        np.full(n_batch, sample_time),
    )
    patterns = (block_rows(form.A, form.B), block_rows(form.C, form.D))  # [A B], [C D]
    lanes = None  # one run alone: the single-run integrators (no lane padding)
    if n_batch > 1 and n <= MAX_LANE_LINKS:
        size = model.state_size
        lanes = (
            np.empty((size, n_batch)),
            np.empty((n - 1, n_batch)),
            np.empty((size, n_batch)),
            np.ascontiguousarray(np.asarray(coefficients, dtype=float).T),
        )
    chunk = chunk_rows(n, n_batch, substeps=substeps)
    # sample periods, as the Python loop; none without progress (no tqdm import, no thread)
    bar = progress_bar(rows - 1, unit="T", show=True) if progress else None
    start = 0
    try:
        for start, stop in spans(rows, chunk):  # Python sees Ctrl-C (and shows progress) between
            if bar is not None:
                bar.update(max(0, min(stop, rows - 1) - start))
            w, torque_d, rate_d = inputs(start, stop)
            # every row is written by the loop (NaN for the runs that diverged), so no fill
            states = np.empty((n_batch, stop - start, model.state_size))
            outputs = np.empty((n_batch, stop - start, form.C.shape[0]))
            _run_batch(
                *loop_state,
                start,
                stop,
                start,
                rows - 1,
                coefficients,
                model.geometry,
                np.ascontiguousarray(w, dtype=float),
                *patterns,
                np.ascontiguousarray(torque_d, dtype=float),
                np.ascontiguousarray(rate_d, dtype=float),
                sample_time,
                substeps,
                integrator == "adaptive",
                rtol,
                atol,
                stage.limit,
                stage.rate_step,
                stage.efficiency,
                max_rate,
                lanes,
                states,
                outputs,
                diverged,
                stiff,
            )
            sink(start, states, outputs)
    except KeyboardInterrupt as interrupt:
        vars(interrupt)["time"] = t0 + start * sample_time  # where the runs stopped
        raise
    finally:
        if bar is not None:
            bar.close()
    return diverged, stiff
