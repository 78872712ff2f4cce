"""Orientation (heading) control by an auxiliary joint bias on the L1 joint controller.

Paper Sec. 3.2, eqs. (5)-(11), with the corrections of docs/errata.md (erratum 4,
erratum 8 and the orientation pitfalls). The joints are steered to ``phi = vartheta + beta nu``
(eq. 5): a slow common bias ``nu`` along ``beta`` (default ``e``) turns the robot. Eliminating
the torque between eqs. (1) and (2) (erratum 4) gives

    ddvarphi + mu dvarphi = q_v^T (ddphi + mu dphi) + b^T phi,   b = M_v1^T q_v - p_v^T,

so with ``phi = beta nu`` slow, ``ddvarphi + mu dvarphi ~ (b^T beta) nu``. For the paper's
robot ``b^T e = -11.1 1/s^2 < 0``: **a positive common joint offset turns the robot clockwise
(the heading decreases)** -- pinned on the full model in ``tests/control/test_orientation.py``
(``gamma = 0.1 rad`` under joint PD turns the heading at about -0.086 rad/s).

Sign and unit conventions: angles [rad], heading ``varphi = mean(theta)`` (counter-clockwise
positive), ``nu`` [rad] (a joint angle), torques [N m].
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from uwsnake.control.base import Controller
from uwsnake.control.filters import TransferFunctionLike, zoh_discretize
from uwsnake.control.heading import finite_heading
from uwsnake.control.joint_l1 import JointL1Controller
from uwsnake.control.orientation_design import (
    heading_loop_roots,
    second_order_generator,
    stable_kappa,
)
from uwsnake.models.layout import StateLayout
from uwsnake.references.angles import wrap_angle
from uwsnake.references.gaits import Reference
from uwsnake.validation import check_array, check_real

__all__ = [
    "BIAS_FORMS",
    "DEFAULT_ETA1",
    "DEFAULT_ETA2",
    "INJECTIONS",
    "REDUCED_TOL",
    "OrientationL1Controller",
]

#: Default ``eta1`` [1/s^2] of the nu-dynamics (Sec. 3.2), chosen on the full model with the
#: paper's Fig. 7 set-up (A = pi/8, omega = 0.3 pi, varphi_0 = 0 -> pi/6 -> 0 at 40 s and 80 s,
#: T = 0.01 s, closed-loop injection, ``eta2 = 1``). Settling time of the heading's one-period
#: running mean into +-5 % of the step after the +pi/6 / -pi/6 steps: eta1 = 3: 8.9 / 10.8 s;
#: 4: 6.1 / 8.4 s; 5: 4.9 / 7.2 s; 6: 4.3 / 7.1 s; 8: 3.7 / 13.9 s. Overshoot 0, 0.004, 0.013,
#: 0.018, 0.017 rad; largest bias 0.16, 0.22, 0.29, 0.38, 1.09 rad; steady rms torque 0.037 to
#: 0.055 N m. At eta1 = 8 the heading oscillation doubles and at 10 the robot curls up (the
#: bias exceeds the gait amplitude); eta1 = 20 diverges -- although the linear design loop is
#: stable up to eta1 = mu^2 = 54. 4 is the fastest gain with < 1 % overshoot and half the gain
#: at which the full-model loop degrades.
DEFAULT_ETA1 = 4.0
#: Default ``eta2`` [s] of the heading filter ``eta2 dvarphi_hat/dt = varphi - varphi_hat``
#: (same sweep, eta1 = 4): eta2 = 0.5: 7.7 / 9.5 s, no overshoot; 0.75: 6.9 / 9.0 s; 1.0: 6.1 /
#: 8.4 s, 0.004 rad; 1.25: 5.5 / 7.8 s, 0.015 rad; larger eta2 lags (eta2 = 3 with eta1 = 5:
#: 0.19 rad overshoot, 19 s; one gait period 6.7 s: never settles). 1.0 attenuates the gait's
#: heading oscillation (+-0.1 rad at omega = 0.3 pi) by 1.4 in nu.
DEFAULT_ETA2 = 1.0

#: ``"dynamic"``: the nu-dynamics of Sec. 3.2 with the heading filter (default);
#: ``"static"``: the static approximation eq. (10),
#: ``nu = -eta1 (varphi - varphi_0) / (b^T beta)``.
BIAS_FORMS = ("dynamic", "static")
#: How the bias becomes a torque: ``"closed_loop"`` (default, departure from the paper)
#: ``J1 H_m^{-1}(s) beta nu``; ``"paper"`` the literal eq. (8) (dynamic) or (9) (static).
INJECTIONS = ("closed_loop", "paper")

#: ``|q_v^T beta| <= REDUCED_TOL |b^T beta|`` selects the reduced (first-order) nu-law.
REDUCED_TOL = 1e-9


class OrientationL1Controller(Controller):
    r"""The paper's modified L1 controller: joint L1 tracking plus an auxiliary heading bias.

    Paper Sec. 3.2, eqs. (5)-(11). The bias ``nu`` is generated from the measured heading
    ``varphi = mean(theta)`` and the reference ``varphi_0 = reference.heading``, turned into a
    torque ``u_nu`` and passed to :meth:`JointL1Controller.update` as ``feedforward``, so that
    the state predictor sees it (eq. 11).

    Bias laws (``q = q_v``, ``b = b_v``, ``beta`` the bias direction, erratum 8):

    * ``bias_form="dynamic"``, eta-law (default): heading filter
      ``eta2 dvarphi_hat/dt = varphi - varphi_hat`` and nu-dynamics
      ``q^T beta (ddnu + mu dnu) + b^T beta nu + eta1 (varphi_hat - varphi_0) = 0`` (Sec. 3.2).
      If ``|q^T beta| <= 1e-9 |b^T beta|`` (always for ``beta = e``: head/tail symmetry makes
      ``q^T e = 0``) the reduced form ``nu = -eta1 (varphi_hat - varphi_0) / (b^T beta)`` is
      used, with ``dnu = -eta1 dvarphi_hat / (b^T beta)`` and
      ``ddnu = -eta1 (dvarphi - dvarphi_hat) / (eta2 b^T beta)`` from the measured heading rate
      ``dvarphi = mean(dtheta)``. Otherwise the second-order dynamics are integrated exactly
      per sample (state ``[nu, dnu]``, input held).
    * ``bias_form="static"``: eq. (10), ``nu = -eta1 (varphi - varphi_0) /
      ((q^T M_v1 - M_v2) beta)`` (no filter; the denominator equals ``b^T beta``).
    * ``kappa`` given: ``nu = kappa(s) xi`` with ``xi = q^T (phi - vartheta) - (varphi -
      varphi_0)`` (eq. 6), discretised exactly for ``xi`` held (ZOH).

    Heading errors ``varphi_hat - varphi_0`` (``varphi - varphi_0``) are wrapped to
    ``[-pi, pi)`` so that the robot turns the short way.

    Injection (``u_nu``, added to the L1 input ``u``; ``J1``, ``A21``, ``A22`` from
    ``joint.model`` and ``joint.feedback.A_m = [[0, I], [-A21, -A22]]``):

    * ``"closed_loop"`` (default; a **departure from the paper**): ``u_nu = J1 (beta ddnu +
      A22 beta dnu + A21 beta nu)`` (dynamic) or ``J1 A21 beta nu`` (static). This is the exact
      analogue of eq. (8)/(9) for the system the L1 input actually drives, the reference system
      ``A_m = A_p - b K``: ``u_nu = H_m^{-1}(s) beta nu`` gives ``phi = vartheta + beta nu``.
      The paper derives (8) for the open-loop plant (1) (stiffness ``M_v1``, damping ``mu``);
      behind the state feedback ``-K x`` its torque holds the joints at
      ``phi ~ A21^{-1} M_v1 beta nu`` instead of ``beta nu``.
    * ``"paper"``: eq. (8), ``u_nu = J1 (beta (ddnu + mu dnu) + M_v1 beta nu)`` (dynamic), or
      eq. (9), ``u_nu = J1 M_v1 beta nu`` (static). For ``beta = e``, ``M_v1 e`` is
      antisymmetric (head/tail), so ``b^T A21^{-1} M_v1 e = 0``: the literal torque does not
      turn the robot at first order (measured in ``docs/``).

    Parameters
    ----------
    joint : JointL1Controller
        The joint controller (its ``model`` is the design model, its ``sample_time`` T).
    eta1 : float, optional
        ``eta1`` [1/s^2], ``0 < eta1 <= mu^2`` (Sec. 3.2; ``eta1 = 0`` is refused: it leaves a
        closed-loop pole at ``s = 0``, no heading control). Default :data:`DEFAULT_ETA1`.
    eta2 : float, optional
        Heading filter time constant ``eta2`` [s], > 0 (unused by the static form). Default
        :data:`DEFAULT_ETA2`.
    beta : array_like, shape (n - 1,), optional
        Bias direction (default ``e``, Sec. 4.1), finite with ``b^T beta != 0``.
    kappa : control.TransferFunction or (num, den), optional
        A user ``kappa(s)`` (proper, stable) replacing the eta-law; then ``eta1`` and
        ``eta2`` must not be given and ``bias_form`` must be ``"dynamic"``. For the
        dynamic injection, ``dnu`` and ``ddnu`` come from its state and ``dxi`` (measured
        rates and the gait's rates): exact for a strictly proper ``kappa``; for a biproper one
        the unmeasured ``ddxi`` is taken as 0.
    bias_form : {"dynamic", "static"}
        See :data:`BIAS_FORMS`.
    injection : {"closed_loop", "paper"}
        See :data:`INJECTIONS`.
    nu_max : float, optional
        Clip ``|nu| <= nu_max`` [rad] (then ``dnu = ddnu = 0``); default None, the paper's
        linear law. Not needed for heading errors up to pi/3; for initial errors of 2-3 rad the
        linear law (eta1 = 4) asks for 0.7-1.1 rad on every joint, which curls the robot: it
        still converges, but the long way round (to varphi_0 + 2 pi); ``nu_max = 0.4`` keeps
        the turn the short way (measured, full model).

    Raises
    ------
    ValueError
        For a parameter out of range, a ``beta`` of the wrong shape / not finite / without
        turning authority, an unstable or improper ``kappa``, an unstable or too stiff
        second-order nu generator (poles of ``q^T beta (s^2 + mu s) + b^T beta``,
        ``|s| T <= 1`` required), or an unstable closed loop (roots of
        :func:`~uwsnake.control.orientation_design.closed_loop_polynomial`); the message
        names the parameters and the root.

    Notes
    -----
    The bound ``mu^2 >= eta1 >= 0`` of the paper is necessary, not sufficient
    (docs/open-choices.md): the closed loop's characteristic polynomial is checked for the
    values actually chosen.
    For the eta-law the Routh conditions are ``eta1 > 0``, ``eta2 > 0`` and
    ``(1 + mu eta2) mu > eta2 eta1`` (implied by ``eta1 <= mu^2``). On the full model the
    effective turning gain is about 0.58 of the design model's ``b^T e / mu`` (the robot swims
    at ~0.1 m/s, the design speed is 0.2 m/s), so the heading loop is slower than the design
    polynomial predicts, never less damped.

    Logged signals (besides the joint controller's): ``nu`` (1,) [rad], ``heading_filtered``
    (1,) [rad] (``varphi_hat``; the measured heading for the static form and for ``kappa``)
    and ``bias_torque`` (n - 1,) [N m] (``u_nu``).
    """

    def __init__(
        self,
        joint: JointL1Controller,
        *,
        eta1: float | None = None,
        eta2: float | None = None,
        beta: Sequence[float] | np.ndarray | None = None,
        kappa: TransferFunctionLike | None = None,
        bias_form: str = "dynamic",
        injection: str = "closed_loop",
        nu_max: float | None = None,
    ) -> None:
        if not isinstance(joint, JointL1Controller):
            raise ValueError(f"joint={joint!r} is not a JointL1Controller")
        if bias_form not in BIAS_FORMS:
            raise ValueError(f"bias_form={bias_form!r} is not valid; valid: {BIAS_FORMS}")
        if injection not in INJECTIONS:
            raise ValueError(f"injection={injection!r} is not valid; valid: {INJECTIONS}")
        model = joint.model
        self.joint = joint
        self.sample_time = joint.sample_time
        self.bias_form = bias_form
        self.injection = injection
        self.nu_max = None if nu_max is None else check_real("nu_max", nu_max, positive=True)
        n, k = model.n, model.n - 1
        self._layout = StateLayout(n)
        beta = np.ones(k) if beta is None else check_array("beta", beta, shape=(k,))
        self.beta = beta
        mu = model.mu
        self.mu = mu
        bb = model.bias_gain(beta)  # Sec. 3.2: b^T beta
        qb = float(model.qv @ beta)  # Sec. 3.2: q_v^T beta
        scale = float(np.linalg.norm(model.b_v) * np.linalg.norm(beta))
        if not abs(bb) > 1e-9 * scale:
            raise ValueError(
                f"beta={beta.tolist()} has no turning authority: b^T beta = {bb:.3g} "
                "(b = M_v1^T q_v - p_v^T); use beta = e (default)"
            )
        self.bias_gain, self.qv_beta = bb, qb
        self.kappa = None
        if kappa is not None:
            if eta1 is not None or eta2 is not None:
                raise ValueError("give either kappa or eta1/eta2, not both")
            if bias_form != "dynamic":
                raise ValueError(f"kappa needs bias_form='dynamic'; got {bias_form!r}")
            self.kappa = stable_kappa(kappa)
            self.eta1 = self.eta2 = None
            self._mode = "kappa"
        else:
            eta1 = check_real("eta1", DEFAULT_ETA1 if eta1 is None else eta1, unit="1/s^2")
            if not 0.0 <= eta1 <= mu * mu:
                raise ValueError(
                    f"eta1={eta1!r} is out of range; valid: mu^2 >= eta1 >= 0 (Sec. 3.2), "
                    f"mu^2 = {mu * mu:.6g} [1/s^2]"
                )
            if eta1 == 0.0:
                raise ValueError(
                    "eta1=0 leaves the closed-loop root s = 0 (eta2 s^3 + (1 + mu eta2) s^2 + "
                    "mu s + eta1): the heading is not controlled; choose eta1 > 0"
                )
            self.eta1 = eta1
            self.eta2 = check_real(
                "eta2", DEFAULT_ETA2 if eta2 is None else eta2, positive=True, unit="s"
            )
            if bias_form == "static":
                self._mode = "static"
            elif abs(qb) <= REDUCED_TOL * abs(bb):
                self._mode = "reduced"
            else:
                self._mode = "second_order"
        self.closed_loop_roots = heading_loop_roots(
            mu, bb, eta1=self.eta1, eta2=self.eta2, kappa=self.kappa, bias_form=bias_form
        )
        self._setup_generator()
        # injection maps u_nu = g0 nu + g1 dnu + g2 ddnu
        j1 = model.J1
        a_m = joint.feedback.A_m
        a21, a22 = -a_m[k:, :k], -a_m[k:, k:]
        if injection == "closed_loop":
            g0 = j1 @ (a21 @ beta)  # analogue of eq. (8)/(9) for A_m: J1 A21 beta nu
            g1 = j1 @ (a22 @ beta)  # J1 A22 beta dnu
        else:
            g0 = j1 @ (model.Mv1 @ beta)  # eq. (8)/(9): J1 M_v1 beta nu
            g1 = mu * (j1 @ beta)  # eq. (8): J1 beta mu dnu
        g2 = j1 @ beta  # eq. (8): J1 beta ddnu
        static = bias_form == "static"
        self._g0, self._g1, self._g2 = g0, 0.0 * g1 if static else g1, 0.0 * g2 if static else g2
        self._signals: dict[str, np.ndarray] = {}
        self._vh = 0.0
        self._z = np.zeros(0)

    def _setup_generator(self) -> None:
        """Discretise the nu generator (second-order nu-dynamics or kappa) exactly for T."""
        sample_time = self.sample_time
        # heading filter eta2 dvarphi_hat/dt = varphi - varphi_hat, exact for varphi held
        self._a = math.exp(-sample_time / self.eta2) if self.eta2 is not None else 0.0
        if self._mode == "second_order":
            # Sec. 3.2: q^T beta (ddnu + mu dnu) + b^T beta nu = -eta1 (varphi_hat - varphi_0)
            self._gen_a, self._gen_b = second_order_generator(
                self.qv_beta, self.bias_gain, mu=self.mu, sample_time=sample_time
            )
            self._gen_c = np.eye(2)
        elif self._mode == "kappa":
            assert self.kappa is not None  # set with mode "kappa"
            num, den = self.kappa
            from scipy.signal import tf2ss  # here: scipy.signal adds ~0.3 s to a start

            a, b, c, dd = tf2ss(num, den)
            self._gen_a, self._gen_b, self._gen_c = a, b, c
            self._gen_d = float(np.ravel(dd)[0]) if np.size(dd) else 0.0
        else:
            return
        self._ad, self._bd = zoh_discretize(self._gen_a, self._gen_b, sample_time=sample_time)

    # ------------------------------------------------------------------ Controller contract
    def reset(self, t0: float, x0: np.ndarray, reference: Reference) -> None:
        """Clear the bias state; start the heading filter at the measured heading."""
        self._check_heading(reference)
        self.joint.reset(t0, x0, reference)
        self._vh = float(self._layout.heading(x0))
        stateful = self._mode in ("second_order", "kappa")
        self._z = np.zeros(self._gen_a.shape[0] if stateful else 0)
        self._signals = {}

    @staticmethod
    def _check_heading(reference: Reference) -> float:
        return finite_heading(reference, controller="OrientationL1Controller")

    def bias(self, x: np.ndarray, reference: Reference) -> tuple[float, float, float]:
        """Return ``(nu, dnu, ddnu)`` for the measured state and advance the bias state.

        Parameters
        ----------
        x : ndarray, shape (2n + 4,)
            The measured state.
        reference : Reference
            The reference; its ``heading`` is the heading schedule [rad].

        Returns
        -------
        nu : float
            The bias [rad].
        dnu : float
            Its rate [rad/s].
        ddnu : float
            Its acceleration [rad/s^2].
        """
        layout = self._layout
        target = self._check_heading(reference)
        varphi = float(layout.heading(x))  # docs/conventions.md: varphi = e^T theta / n (measured)
        dvarphi = float(np.mean(x[layout.link_rates]))  # measured heading rate
        bb, mode = self.bias_gain, self._mode
        if mode == "kappa":
            phi, dphi = layout.joint_angles(x), layout.joint_rates(x)  # measured
            q = self.joint.model.qv
            xi = q @ (phi - reference.joint_angles) - wrap_angle(varphi - target)  # eq. (6)
            dxi = q @ (dphi - reference.joint_rates) - dvarphi
            a, b, c, d = self._gen_a, self._gen_b[:, 0], self._gen_c[0], self._gen_d
            z = self._z
            nu = c @ z + d * xi  # nu = kappa(s) xi
            dz = a @ z + b * xi
            dnu = c @ dz + d * dxi
            ddnu = c @ (a @ dz) + (c @ b) * dxi  # ddxi taken as 0 (not measured)
            self._z = self._ad @ z + self._bd[:, 0] * xi  # ZOH-exact for xi held
            self._filtered = varphi
            return float(nu), float(dnu), float(ddnu)
        eta1, eta2 = self.eta1, self.eta2
        assert eta1 is not None and eta2 is not None  # the eta-law's gains: mode is not "kappa"
        if mode == "static":
            nu = -eta1 * wrap_angle(varphi - target) / bb  # eq. (10), denominator b^T beta
            self._filtered = varphi
            return nu, 0.0, 0.0
        vh = self._vh
        dvh = (varphi - vh) / eta2  # Sec. 3.2: eta2 dvarphi_hat = varphi - varphi_hat
        self._filtered = vh
        self._vh = self._a * vh + (1.0 - self._a) * varphi  # exact for varphi held over T
        error = wrap_angle(vh - target)
        if mode == "reduced":
            nu = -eta1 * error / bb  # Sec. 3.2 with q_v^T beta = 0
            dnu = -eta1 * dvh / bb
            ddnu = -eta1 * (dvarphi - dvh) / (eta2 * bb)
            return nu, dnu, ddnu
        w = eta1 * error
        z = self._z
        ddnu = -self.mu * z[1] - (bb * z[0] + w) / self.qv_beta  # Sec. 3.2 nu-dynamics
        nu, dnu = float(z[0]), float(z[1])
        self._z = self._ad @ z + self._bd[:, 0] * w
        return nu, dnu, float(ddnu)

    def update(self, t: float, x: np.ndarray, reference: Reference) -> np.ndarray:
        """Return the joint torques [N m]: joint L1 with the bias torque fed forward (eq. 11)."""
        nu, dnu, ddnu = self.bias(x, reference)
        if self.nu_max is not None and abs(nu) > self.nu_max:
            nu, dnu, ddnu = math.copysign(self.nu_max, nu), 0.0, 0.0  # clipped: held bias
        torque = self._g0 * nu + self._g1 * dnu + self._g2 * ddnu  # eq. (8)/(9) or analogue
        u = self.joint.update(t, x, reference, feedforward=torque)
        self._signals = {
            **self.joint.signals(),
            "nu": np.array([nu]),
            "heading_filtered": np.array([self._filtered]),
            "bias_torque": torque,
        }
        return u

    def signals(self) -> dict[str, np.ndarray]:
        """The joint controller's signals plus ``nu``, ``heading_filtered``, ``bias_torque``."""
        return self._signals
