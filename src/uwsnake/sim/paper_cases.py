"""The disturbances of the paper's Cases 1-3 (Sec. 4.1) on the full model, and eq. (12).

The paper adds ``noise = [n1; n2]`` (each n - 1) to the joint state equation
``dx = A_p x + b u_bar + sigma(t)``, ``x = [phi; dphi]``. A literal co-simulation with a
separate linear plant diverges (docs/open-choices.md, pitfalls), so the plant is the full nonlinear
model itself and the noise enters it so that the measured joint state obeys the paper's
equation:

* the matched part ``n2`` (rad/s^2) enters as the joint torque ``J1 n2``;
* the unmatched part ``n1`` (rad/s) perturbs the joint-angle kinematics:
  ``dtheta/dt = dtheta_state + T n1``, so ``dphi/dt = dphi + n1`` with ``D T = I`` and the
  heading untouched (``e^T T = 0``).

The unmodeled dynamics are the full model's departure from the simplified one. The true
total uncertainty ``sigma(t) = dx/dt - (A_p x + b u_bar)`` is evaluated from the full model at
every sample and logged as ``sigma_true`` for the ideal signals of eq. (12).
"""

from __future__ import annotations

import numpy as np

from uwsnake._compiled import njit
from uwsnake.control.filters import zoh_discretize
from uwsnake.control.joint_l1 import JointL1Controller
from uwsnake.deprecation import keyword_only_after
from uwsnake.models.chain import chain_matrices
from uwsnake.models.compiled import accelerations_along
from uwsnake.models.full import FullModel
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.sim.disturbance import Disturbance
from uwsnake.sim.result import Result

__all__ = ["PAPER_CASES", "PaperCaseDisturbance", "ideal_rows", "ideal_signals"]

#: Case 1: white noise (rand(2n-2, 1) per sample) and unmodeled dynamics; Case 2: constant plus
#: high-frequency sinusoid on the matched channel and unmodeled dynamics; Case 3: unmodeled
#: dynamics only (paper Sec. 4.1).
PAPER_CASES = (1, 2, 3)


class PaperCaseDisturbance(Disturbance):
    """Noise of the paper's Case 1, 2 or 3 (Sec. 4.1), added to the full model.

    Parameters
    ----------
    case : {1, 2, 3}
        Which case.
    design : SimplifiedModel
        The design model (its ``J1`` scales the matched noise into a torque, its ``A_p``,
        ``b`` define ``sigma_true``).

    Notes
    -----
    Case 1 draws ``rand(2n - 2)`` uniform on [0, 1) per component once per sample period from
    the run's seeded generator; Case 2 is ``[0; sin(5 pi t + pi/4) + 3.7]``; Case 3 is zero.
    Logged: ``noise`` (2n - 2) per sample and, after the run, ``sigma_true`` (2n - 2).
    """

    def __init__(self, case: int, design: SimplifiedModel) -> None:
        if case not in PAPER_CASES:
            raise ValueError(f"case={case!r}; valid: {PAPER_CASES}")
        self.case = case
        self.design = design
        self._signals: dict[str, np.ndarray] = {}

    def fresh(self) -> PaperCaseDisturbance:
        """The same case on the same design model (which the runs only read).

        Returns
        -------
        PaperCaseDisturbance
            A new, unbound disturbance of the same case.
        """
        return PaperCaseDisturbance(self.case, self.design)

    def reset(self, model: FullModel, rng: np.random.Generator) -> None:
        """Bind to the plant and the run's generator."""
        if model.n_links != self.design.n:
            raise ValueError(
                f"plant has {model.n_links} links but the design model {self.design.n}"
            )
        self.model = model
        self.rng = rng
        n = model.n_links
        self._n = n
        self._T = np.array(chain_matrices(n).T)
        self._measure_d = np.array(chain_matrices(n).D)

    def noise(self, t: float) -> np.ndarray:
        """The paper's noise vector [n1; n2] at time ``t``, shape (2n - 2,).

        Parameters
        ----------
        t : float
            The sample instant [s].

        Returns
        -------
        ndarray, shape (2n - 2,)
            ``[n1; n2]`` (case 1 draws it from the run's generator).
        """
        noise: np.ndarray = self.noise_rows(np.array([t]))[0]
        return noise

    def noise_rows(self, times: np.ndarray) -> np.ndarray:
        """The noise at every time in ``times`` (one draw per sample), shape (N, 2n - 2).

        Case 1 draws from the run's generator in the same order as successive :meth:`noise`
        calls, so a tabulated run and a sampled run see the same numbers.

        Parameters
        ----------
        times : ndarray, shape (N,)
            The sample instants [s].

        Returns
        -------
        ndarray, shape (N, 2n - 2)
            The rows ``[n1; n2]``, one a sample.
        """
        k = self._n - 1
        if self.case == 1:
            return self.rng.random((len(times), 2 * k))  # Sec. 4.1, Case 1: rand(2n - 2, 1)
        noise = np.zeros((len(times), 2 * k))
        if self.case == 2:
            # Sec. 4.1, Case 2: [zeros; ones sin(5 pi t + pi/4) + 3.7 ones]
            noise[:, k:] = (np.sin(5 * np.pi * np.asarray(times) + np.pi / 4) + 3.7)[:, None]
        return noise  # Case 3: zero

    def tabulate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Torque, state-rate term and logged signals for every sample (the compiled loop).

        Parameters
        ----------
        times : ndarray, shape (N,)
            The sample instants [s].

        Returns
        -------
        torque : ndarray, shape (N, n - 1)
            The noise torque ``J1 n2`` held over each period [N m].
        rate : ndarray, shape (N, 2n + 4)
            The state-derivative term ``[T n1; 0]`` held over each period.
        signals : dict
            ``noise`` (N, 2n - 2).
        """
        noise = self.noise_rows(times)
        torque, rate = self.inputs(noise)
        return torque, rate, {"noise": noise}

    def inputs(self, noise: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The torque ``J1 n2`` and the state-rate term ``[T n1; 0]`` for noise rows (N, 2n - 2).

        Parameters
        ----------
        noise : ndarray, shape (N, 2n - 2)
            Noise rows ``[n1; n2]`` (:meth:`noise_rows`).

        Returns
        -------
        torque : ndarray, shape (N, n - 1)
            ``J1 n2`` [N m].
        rate : ndarray, shape (N, 2n + 4)
            ``[T n1; 0]``, added to the state derivative.
        """
        n, k = self._n, self._n - 1
        rate = np.zeros((len(noise), 2 * n + 4))
        rate[:, :n] = _rows_times(noise[:, :k], self._T)
        return _rows_times(noise[:, k:], self.design.J1), rate

    @keyword_only_after
    def sigma_true(
        self, states: np.ndarray, torques: np.ndarray, *, noise: np.ndarray
    ) -> np.ndarray:
        """The total uncertainty ``sigma = dx/dt - (A_p x + b u_bar)`` along rows (N, 2n - 2).

        ``states`` (N, 2n + 4) are the plant's, ``torques`` (N, n - 1) the actuators'
        (before the noise torque is added), ``noise`` (N, 2n - 2) the noise rows.

        Parameters
        ----------
        states : ndarray, shape (N, 2n + 4)
            The plant's states.
        torques : ndarray, shape (N, n - 1)
            The actuators' torques before the noise torque is added [N m].
        noise : ndarray, shape (N, 2n - 2)
            Keyword-only. The noise rows.

        Returns
        -------
        ndarray, shape (N, 2n - 2)
            ``sigma`` along the rows: the unmatched part ``n1``, then the joint accelerations'
            departure from the design model's prediction [rad/s^2].
        """
        n, k = self._n, self._n - 1
        torque, _ = self.inputs(noise)
        acceleration = np.empty((len(states), n + 2))
        accelerations_along(
            states,
            torques + torque,
            self.model.coefficient_vector,
            self.model.geometry,
            acceleration,
        )
        d = self._measure_d
        phi, dphi = self.model.layout.joint_angles(states), self.model.layout.joint_rates(states)
        # paper Sec. 3.1: the joint model's prediction ddphi = -M_v1 phi - mu dphi + J1^-1 u
        model = -phi @ self.design.Mv1.T - self.design.mu * dphi + torques @ self.design.J1_inv.T
        return np.hstack([noise[:, :k], acceleration[:, :n] @ d.T - model])

    def sample(self, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the torque ``J1 n2`` and the kinematic term ``T n1`` (module docstring)."""
        noise = self.noise(t)
        self._signals = {"noise": noise}
        torque, rate = self.inputs(noise[None, :])
        return torque[0], rate[0]

    def signals(self) -> dict[str, np.ndarray]:
        """``noise`` of the last sample.

        Returns
        -------
        dict of str to ndarray
            ``{"noise": [n1; n2]}``, shape (2n - 2,).
        """
        return self._signals

    def post(self, result: Result, torques: np.ndarray) -> dict[str, np.ndarray]:
        """``sigma_true`` along the run, from its states, delivered torques and noise.

        Parameters
        ----------
        result : Result
            The recorded run; its signals include ``noise``.
        torques : ndarray, shape (N, n - 1)
            The torques the actuators delivered [N m].

        Returns
        -------
        dict of str to ndarray
            ``{"sigma_true": ...}``, shape (N, 2n - 2) (:meth:`sigma_true`).
        """
        return {
            "sigma_true": self.sigma_true(result.states, torques, noise=result.signals["noise"])
        }


def ideal_signals(controller: JointL1Controller, result: Result) -> dict[str, np.ndarray]:
    """The ideal output and torque of paper eq. (12) for a run with logged ``sigma_true``.

    ``y_id = H_m K_g r`` is the reference system driven by the controller's (held) ``r``,
    discretised exactly, starting from the measured initial joint state. The ideal L1 input
    ``u_id = K_g r - delta_m - H_m^-1 H_um delta_um`` with ``[delta_m; delta_um] =
    [b_m, b_um]^-1 sigma_true``, where ``H_m^-1 H_um = B2^-1 ((sI + A22) R)`` for
    ``b_um = [R; 0]``; ``sigma_true`` is piecewise constant, so the derivative term is zero
    inside each period and its impulses at the sample instants are left out. The ideal
    torque is ``u_bar_id = -K x_id + u_id`` with the ideal state
    ``x_id = [y_id; dy_id - R delta_um]`` (the unmatched noise moves the rate state).

    Parameters
    ----------
    controller : JointL1Controller
        The controller of the run (its design, not its state, is used).
    result : Result
        A run whose signals include ``r`` (from the controller) and ``sigma_true``.

    Returns
    -------
    dict
        ``y_id`` (N, n - 1) [rad] and ``u_id`` (N, n - 1) [N m] (the ideal total torque);
        ``sigma_true_m`` [N m] and ``sigma_true_um`` [rad/s] (N, n - 1 each): ``delta_m``,
        ``delta_um``, the true uncertainty in the coordinates of the estimates
        ``sigma_hat_m``, ``sigma_hat_um``.
    """
    for name in ("r", "sigma_true"):
        if name not in result.signals:
            raise ValueError(f"result has no signal {name!r}; signals: {sorted(result.signals)}")
    signals, _ = ideal_rows(
        controller,
        result.signals["r"],
        sigma_true=result.signals["sigma_true"],
        x_first=controller.joint_state(result.states[0]),
        sample_time=result.sample_time,
    )
    return signals


@keyword_only_after
def ideal_rows(
    controller: JointL1Controller,
    r: np.ndarray,
    *,
    sigma_true: np.ndarray,
    x_first: np.ndarray,
    sample_time: float,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The signals of :func:`ideal_signals` over consecutive rows of a run (any row range).

    Parameters
    ----------
    controller : JointL1Controller
        The run's controller (its design).
    r, sigma_true : ndarray, shape (N, n - 1) and (N, 2n - 2)
        The logged signals of the rows.
    x_first : ndarray, shape (2n - 2,)
        The ideal reference-system state at the first row: the measured initial joint
        state for a run's first row, else the ``x_next`` of the rows before.
    sample_time : float
        The run's sample period [s].

    Returns
    -------
    signals : dict
        As :func:`ideal_signals`, for these rows. Computed row by row in one order, so rows
        taken in chunks give the same bits as all rows at once.
    x_next : ndarray, shape (2n - 2,)
        The ideal state at the row after the last (``x_first`` of the next rows).
    """
    l1 = controller.l1
    k = l1.b_m.shape[1]
    r = np.ascontiguousarray(r, dtype=float)
    sigma_true = np.ascontiguousarray(sigma_true, dtype=float)
    if r.ndim != 2 or r.shape[1] != k or sigma_true.shape != (len(r), 2 * k):
        raise ValueError(
            f"r and sigma_true must have shapes (N, {k}) and (N, {2 * k}); "
            f"got {r.shape} and {sigma_true.shape}"
        )
    if np.shape(x_first) != (2 * k,):
        raise ValueError(f"x_first has shape {np.shape(x_first)}; valid: ({2 * k},)")
    a_d, b_d = zoh_discretize(l1.A_m, l1.b_m @ l1.K_g, sample_time=sample_time)
    x_id = np.empty((len(r) + 1, 2 * k))
    x_id[0] = x_first
    out = np.empty((len(r), 4 * k))
    g = _ideal_map(controller)
    rows, columns = np.nonzero(g)  # 40 % of G for n = 9: its zeros are skipped
    starts = np.searchsorted(rows, np.arange(len(g) + 1))
    _ideal_into(a_d, b_d, g[rows, columns], starts, columns, r, sigma_true, x_id, out)
    names = ("y_id", "u_id", "sigma_true_m", "sigma_true_um")
    signals = {name: out[:, i * k : (i + 1) * k].copy() for i, name in enumerate(names)}
    return signals, x_id[-1].copy()


def _ideal_map(controller: JointL1Controller) -> np.ndarray:
    """``G`` with ``[y_id; u_id; delta_m; delta_um] = G [x_id; r; sigma_true]`` (eq. 12).

    ``delta = [b_m, b_um]^-1 sigma_true``; ``u_id = K_g r - delta_m - B2^-1 A22 R delta_um
    - K (x_id - [0; R delta_um])`` (:func:`ideal_signals`).
    """
    l1 = controller.l1
    k = l1.b_m.shape[1]
    inverse = np.linalg.inv(np.hstack([l1.b_m, l1.b_um]))
    big_r = l1.b_um[:k]
    b2_inv = np.linalg.inv(l1.b_m[k:])
    a22 = -l1.A_m[k:, k:]
    gain = controller.K
    from_delta = np.hstack([-np.eye(k), (gain[:, k:] - b2_inv @ a22) @ big_r])
    g = np.zeros((4 * k, 5 * k))
    g[:k, :k] = np.eye(k)
    g[k : 2 * k, : 2 * k] = -gain
    g[k : 2 * k, 2 * k : 3 * k] = l1.K_g
    g[k : 2 * k, 3 * k :] = from_delta @ inverse
    g[2 * k :, 3 * k :] = inverse
    return g


@njit(cache=True)
def _ideal_into(
    a_d: np.ndarray,
    b_d: np.ndarray,
    values: np.ndarray,
    starts: np.ndarray,
    columns: np.ndarray,
    r: np.ndarray,
    sigma: np.ndarray,
    x: np.ndarray,
    out: np.ndarray,
) -> None:
    """Row by row: ``out[i] = G [x[i]; r[i]; sigma[i]]``, ``x[i + 1] = a_d x[i] + b_d r[i]``.

    The reference system of eq. (12) (``y_id = H_m K_g r``, ZOH-exact) and the map ``G`` of
    :func:`_ideal_map` by its nonzeros (``values`` at ``columns``, row ``p`` from
    ``starts[p]``); one fixed order of sums per row, whatever the rows around it.
    """
    size, inputs = a_d.shape[0], b_d.shape[1]
    stacked = np.empty(size + inputs + sigma.shape[1])
    for i in range(r.shape[0]):
        stacked[:size] = x[i]
        stacked[size : size + inputs] = r[i]
        stacked[size + inputs :] = sigma[i]
        for p in range(out.shape[1]):
            acc = 0.0
            for e in range(starts[p], starts[p + 1]):
                acc += values[e] * stacked[columns[e]]
            out[i, p] = acc
        for p in range(size):
            acc = 0.0
            for q in range(size):
                acc += a_d[p, q] * stacked[q]
            for q in range(inputs):
                acc += b_d[p, q] * stacked[size + q]
            x[i + 1, p] = acc


def _rows_times(rows: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``rows @ matrix.T``, each row rounded alike however many rows there are.

    A BLAS product blocks the rows, and a row in a remainder block can round differently
    (1 ulp): a run tabulated in chunks would then not be the bits of the run in one piece.
    """
    # no BLAS: the same loop for every row
    product: np.ndarray = np.einsum("ij,kj->ik", rows, matrix)
    return product
