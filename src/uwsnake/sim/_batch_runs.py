"""Many runs of one linear controller as arrays (private): simulate_batch, run_linear_form.

The array interface of the compiled executor (:mod:`uwsnake.sim.compiled_loop`): B runs of
one controller, reference and actuators, that differ in the plant's coefficients, the
initial state and the disturbances, in one compiled loop, their rows returned as (B, N, .)
arrays. The planner (:func:`uwsnake.sim.run_many`) records into stores instead; both go
through :func:`~uwsnake.sim.compiled_loop.run_chunks`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from uwsnake.control.base import Controller, LinearForm
from uwsnake.models.compiled import N_COEF
from uwsnake.models.full import FullModel
from uwsnake.references.gaits import Reference
from uwsnake.sim.actuators import Actuators
from uwsnake.sim.compiled_loop import run_chunks
from uwsnake.sim.simulation import ADAPTIVE_ATOL, ADAPTIVE_RTOL
from uwsnake.validation import check_integer, check_real, check_sample_count

__all__ = ["BatchResult", "run_linear_form", "simulate_batch"]


class _Tabulable(Protocol):
    """A reference generator that tabulates (a gait): ``tabulate(times) -> Reference``."""

    def tabulate(self, times: np.ndarray) -> Reference: ...  # noqa: D102


@dataclass(frozen=True)
class BatchResult:
    """The runs of one :func:`simulate_batch` call.

    Attributes
    ----------
    time : ndarray, shape (N,)
        Sample instants [s].
    states : ndarray, shape (B, N, 2n + 4)
        True plant states (NaN after a divergence).
    torques : ndarray, shape (B, N, n - 1)
        The recorded torques (after saturation and rate limit) [N m].
    signals : ndarray, shape (B, N, p)
        The controller's logged outputs (:attr:`LinearForm.logged` slices them).
    reference_vector : ndarray, shape (N, m_w)
        The controller's reference inputs.
    diverged_at : ndarray, shape (B,)
        Start of the sample interval over which each run diverged [s]; NaN if it did not.
    stiff : ndarray of bool, shape (B,)
        The run stopped because the adaptive integrator needed too many steps (a stiff plant).
    """

    time: np.ndarray
    states: np.ndarray
    torques: np.ndarray
    signals: np.ndarray
    reference_vector: np.ndarray
    diverged_at: np.ndarray
    stiff: np.ndarray


def simulate_batch(
    model: FullModel,
    controller: Controller,
    reference: _Tabulable,
    *,
    duration: float,
    x0: np.ndarray,
    t0: float = 0.0,
    coefficients: np.ndarray | None = None,
    torque_disturbance: np.ndarray | None = None,
    rate_disturbance: np.ndarray | None = None,
    integrator: str = "adaptive",
    substeps: int = 1,
    rtol: float = ADAPTIVE_RTOL,
    atol: float = ADAPTIVE_ATOL,
    actuators: Actuators | None = None,
    max_rate: float = 1e3,
) -> BatchResult:
    """Simulate B runs of one linear controller and reference in one compiled loop.

    Parameters
    ----------
    model : FullModel
        The plant (its coefficients unless ``coefficients`` gives one set per run).
    controller : Controller
        A controller whose :meth:`~uwsnake.control.Controller.linear_form` is not None.
    reference : callable
        A reference generator with ``tabulate(times)`` (e.g. a gait).
    duration : float
        Simulated time [s], a whole number of the controller's periods.
    x0 : ndarray, shape (B, 2n + 4)
        Initial states.
    t0 : float
        Initial time [s].
    coefficients : ndarray, shape (B, N_COEF), optional
        Per-run plant coefficients (``model.coefficients(params)``), e.g. perturbed drag.
    torque_disturbance : ndarray, shape (B, N, n - 1), optional
        Torque added to the delivered one over each sample period (held).
    rate_disturbance : ndarray, shape (B, N, 2n + 4), optional
        State-derivative term added over each sample period (held); needs
        ``torque_disturbance`` (zeros if there is none).
    integrator : {"adaptive", "rk4"}
        Dormand-Prince 5(4) with error control (``rtol``, ``atol``) or fixed-step RK4
        (``substeps`` steps per period), as in :class:`~uwsnake.sim.Simulation`.
    substeps : int
        RK4 steps per period.
    rtol, atol : float
        Local error tolerances of ``"adaptive"``.
    actuators : Actuators, optional
        The actuator stage (ideal by default).
    max_rate : float
        Divergence bound on the rates [rad/s, m/s].

    Returns
    -------
    BatchResult
        The B runs' rows, each run's divergence time and stiff flag.
    """
    form = controller.linear_form()
    if form is None:
        raise ValueError(f"controller {type(controller).__name__} has no linear form")
    return run_linear_form(
        model,
        form,
        reference,
        sample_time=controller.sample_time,
        duration=duration,
        x0=x0,
        t0=t0,
        coefficients=coefficients,
        torque_disturbance=torque_disturbance,
        rate_disturbance=rate_disturbance,
        integrator=integrator,
        substeps=substeps,
        rtol=rtol,
        atol=atol,
        actuators=actuators,
        max_rate=max_rate,
        name=type(controller).__name__,
    )


def run_linear_form(
    model: FullModel,
    form: LinearForm,
    reference: _Tabulable,
    *,
    sample_time: float,
    duration: float,
    x0: np.ndarray,
    t0: float = 0.0,
    coefficients: np.ndarray | None = None,
    torque_disturbance: np.ndarray | None = None,
    rate_disturbance: np.ndarray | None = None,
    integrator: str = "adaptive",
    substeps: int = 1,
    rtol: float = ADAPTIVE_RTOL,
    atol: float = ADAPTIVE_ATOL,
    actuators: Actuators | None = None,
    max_rate: float = 1e3,
    name: str = "controller",
    table: Reference | None = None,
    progress: bool = False,
) -> BatchResult:
    """:func:`simulate_batch` for a controller given by its linear form ``form``.

    Parameters
    ----------
    model : FullModel
        The plant (its coefficients unless ``coefficients`` gives one set per run).
    form : LinearForm
        The controller as a discrete linear system
        (:meth:`~uwsnake.control.Controller.linear_form`).
    reference : callable
        A reference generator with ``tabulate(times)`` (e.g. a gait).
    sample_time : float
        Keyword-only. The controller's period [s].
    duration : float
        Keyword-only. Simulated time [s], a whole number of ``sample_time``.
    x0 : ndarray, shape (B, 2n + 4)
        Keyword-only. Initial states.
    t0, coefficients, torque_disturbance, rate_disturbance : optional
        Keyword-only. As in :func:`simulate_batch`; the disturbances have N = ``duration /
        sample_time + 1`` rows.
    integrator, substeps, rtol, atol, actuators, max_rate : optional
        Keyword-only. As in :func:`simulate_batch`.
    name : str, optional
        Keyword-only. The controller's name in error messages; default ``"controller"``.
    table : Reference, optional
        Keyword-only. ``reference`` tabulated at the N sample instants, if the caller has it
        already; tabulated here by default.
    progress : bool, optional
        Keyword-only. Show a progress bar; default False.

    Returns
    -------
    BatchResult
        The B runs' rows, each run's divergence time and stiff flag.

    Raises
    ------
    ValueError
        Naming the argument whose value or shape does not fit the plant, the reference or
        ``form``.
    """
    n_samples = check_sample_count(duration, sample_time)
    check_integer("substeps", substeps, minimum=1)
    check_real("max_rate", max_rate, positive=True)
    if integrator not in ("adaptive", "rk4"):
        raise ValueError(f"integrator={integrator!r}; valid for the compiled loop: adaptive, rk4")
    time = t0 + sample_time * np.arange(n_samples + 1)
    x0 = np.atleast_2d(np.asarray(x0, dtype=float))
    n, size = model.n_links, model.state_size
    if x0.ndim != 2 or x0.shape[1] != size or not np.all(np.isfinite(x0)):
        raise ValueError(f"x0 must be finite with shape (B, {size}); got {x0.shape}")
    n_batch = x0.shape[0]
    coefs = (
        np.tile(model.coefficient_vector, (n_batch, 1)) if coefficients is None else coefficients
    )
    coefs = np.ascontiguousarray(coefs, dtype=float)
    if coefs.shape != (n_batch, N_COEF):
        raise ValueError(f"coefficients must have shape ({n_batch}, {N_COEF}); got {coefs.shape}")
    rows = n_samples + 1
    torque_d = np.zeros((n_batch, 0, n - 1)) if torque_disturbance is None else torque_disturbance
    rate_d = np.zeros((n_batch, 0, size)) if rate_disturbance is None else rate_disturbance
    if torque_d.shape[1] and (
        torque_d.shape != (n_batch, rows, n - 1) or rate_d.shape != (n_batch, rows, size)
    ):
        raise ValueError(
            f"torque_disturbance and rate_disturbance must have shapes ({n_batch}, {rows}, "
            f"{n - 1}) and ({n_batch}, {rows}, {size}); got {torque_d.shape}, {rate_d.shape}"
        )
    table = reference.tabulate(time) if table is None else table
    if np.shape(table.joint_angles) != (rows, n - 1):
        raise ValueError(
            f"reference {type(reference).__name__} gives joint angles of shape "
            f"{np.shape(table.joint_angles)[1:]}; the plant with n_links={n} has {n - 1} joints"
        )
    w = np.ascontiguousarray(form.reference_vector(table), dtype=float)
    if form.B.shape[1] != 2 * (n - 1) + w.shape[1] or form.C.shape[0] < n - 1:
        raise ValueError(
            f"controller {name} takes {form.B.shape[1]} inputs and gives "
            f"{form.C.shape[0]} outputs; the plant with n_links={n} and this reference give "
            f"{2 * (n - 1) + w.shape[1]} inputs and need {n - 1} torques"
        )
    stage = (actuators or Actuators()).bind(n - 1, sample_time)
    states = np.empty((n_batch, rows, size))
    outputs = np.empty((n_batch, rows, form.C.shape[0]))
    torque_d = np.ascontiguousarray(torque_d, dtype=float)
    rate_d = np.ascontiguousarray(rate_d, dtype=float)

    def inputs(start: int, stop: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if torque_d.shape[1] == 0:
            return w[start:stop], torque_d, rate_d
        return w[start:stop], torque_d[:, start:stop], rate_d[:, start:stop]

    def sink(start: int, chunk_states: np.ndarray, chunk_outputs: np.ndarray) -> None:
        states[:, start : start + chunk_states.shape[1]] = chunk_states
        outputs[:, start : start + chunk_states.shape[1]] = chunk_outputs

    diverged, stiff = run_chunks(
        model,
        form,
        stage=stage,
        x0=x0,
        coefficients=coefs,
        t0=t0,
        rows=rows,
        sample_time=sample_time,
        inputs=inputs,
        sink=sink,
        integrator=integrator,
        substeps=substeps,
        rtol=rtol,
        atol=atol,
        max_rate=max_rate,
        progress=progress,
    )
    diverged_at = np.where(diverged >= 0, time[np.maximum(diverged, 0)], np.nan)
    k = n - 1
    return BatchResult(time, states, outputs[..., :k], outputs[..., k:], w, diverged_at, stiff)
