"""State feedback of the joint dynamics (paper Sec. 3.1): ``u_bar = -K x + u``.

With the joint state ``x = [phi; dphi]`` of :class:`uwsnake.models.simplified.SimplifiedModel`,
``dx = A_p x + b u_bar``, the feedback gives the Hurwitz reference system
``dx = A_m x + b u`` with ``A_m = A_p - b K`` that the L1 adaptive controller is built on.
The paper only says the poles "must be larger than omega" (the gait frequency); the default
here decouples the joints (docs/open-choices.md).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import KW_ONLY, dataclass
from typing import TYPE_CHECKING

import numpy as np

from uwsnake.models.simplified import SimplifiedModel
from uwsnake.validation import check_real

if TYPE_CHECKING:
    import control

__all__ = [
    "DEFAULT_BANDWIDTH",
    "DEFAULT_DAMPING",
    "JointStateFeedback",
    "check_design_model",
    "decoupled_gain",
    "pole_placement_gain",
]

#: Largest closed-loop bandwidth [rad/s] a design accepts: far beyond any sampled controller,
#: and small enough that the gains (~ w^2) stay finite.
MAX_BANDWIDTH = 1e12

#: Default natural frequency w of every joint of the reference system [rad/s]: 3 x the gait
#: frequency omega = pi of the paper's Cases 1-3 (Sec. 4), see :func:`decoupled_gain`.
DEFAULT_BANDWIDTH = 3.0 * math.pi
#: Default damping ratio zeta of every joint of the reference system, see :func:`decoupled_gain`.
DEFAULT_DAMPING = 0.9


@dataclass(frozen=True, eq=False)
class JointStateFeedback:
    """A state feedback ``u_bar = -K x + u`` of the joint dynamics and its closed loop.

    Attributes
    ----------
    K : ndarray, shape (n - 1, 2n - 2)
        Feedback gain [N m/rad, N m s/rad].
    A_m : ndarray, shape (2n - 2, 2n - 2)
        ``A_p - b K`` (Sec. 3.1), Hurwitz.
    b_m : ndarray, shape (2n - 2, n - 1)
        Input matrix of the closed loop (the plant's ``b``).
    c : ndarray, shape (n - 1, 2n - 2)
        Output matrix ``[I, 0]`` (``y = phi``).
    """

    K: np.ndarray
    A_m: np.ndarray
    _: KW_ONLY
    b_m: np.ndarray
    c: np.ndarray

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A_m``, shape (2n - 2,), sorted by real then imaginary part.

        Real parts are compared after rounding to 9 significant digits, so that repeated
        poles group by the sign of their imaginary part despite round-off.
        """
        poles = np.linalg.eigvals(self.A_m)
        scale = max(1.0, float(np.abs(poles).max()))
        return poles[np.lexsort((poles.imag, np.round(poles.real / scale, 9)))]

    def reference_gain(self) -> np.ndarray:
        """Return the prefilter ``K_g = -(c A_m^{-1} b_m)^{-1}`` (Sec. 3.1), shape (n-1, n-1).

        It makes the static gain of ``y = H_m K_g r`` the identity.

        Returns
        -------
        numpy.ndarray
            ``K_g``, shape (n - 1, n - 1).
        """
        return -np.linalg.inv(self.c @ np.linalg.solve(self.A_m, self.b_m))  # Sec. 3.1: K_g

    def closed_loop(self) -> control.StateSpace:
        """Return ``dx = A_m x + b_m u``, ``y = c x`` as a python-control system.

        Returns
        -------
        control.StateSpace
            Inputs ``u[i]``, states ``phi[i]``, ``dphi[i]``, outputs ``phi[i]`` (the names
            of :meth:`SimplifiedModel.state_space`, docs/interop.md).
        """
        k = self.b_m.shape[1]
        import control  # python-control loads only when a system is asked for

        return control.ss(
            np.array(self.A_m),
            np.array(self.b_m),
            np.array(self.c),
            np.zeros((k, k)),
            inputs=[f"u[{i}]" for i in range(k)],
            states=[f"phi[{i}]" for i in range(k)] + [f"dphi[{i}]" for i in range(k)],
            outputs=[f"phi[{i}]" for i in range(k)],
            name="snake_joints_closed_loop",
        )


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.flags.writeable = False
    return array


def check_design_model(model: object) -> SimplifiedModel:
    """Return ``model`` if it is a :class:`SimplifiedModel` (a controller's design model).

    Parameters
    ----------
    model : object
        The value to check.

    Returns
    -------
    ~uwsnake.models.simplified.SimplifiedModel
        ``model``.

    Raises
    ------
    ValueError
        Naming ``model`` and its value otherwise.
    """
    if not isinstance(model, SimplifiedModel):
        raise ValueError(
            f"model={model!r} is not a SimplifiedModel; valid: the simplified design model"
        )
    return model


def _feedback(model: SimplifiedModel, K: np.ndarray) -> JointStateFeedback:
    A_m = model.A_p - model.b @ K  # Sec. 3.1: A_m = A_p - b K
    return JointStateFeedback(
        _read_only(K), _read_only(A_m), b_m=_read_only(model.b), c=_read_only(model.c)
    )


def decoupled_gain(
    model: SimplifiedModel,
    bandwidth: float = DEFAULT_BANDWIDTH,
    *,
    damping: float = DEFAULT_DAMPING,
) -> JointStateFeedback:
    """Return the decoupling state feedback of docs/open-choices.md.

    ``K = J1 [w^2 I - M_v1, (2 zeta w - mu) I]`` cancels the coupling ``M_v1`` and places
    every joint at ``s^2 + 2 zeta w s + w^2``:
    ``A_m = [[0, I], [-w^2 I, -2 zeta w I]]``, each pole ``(n-1)``-fold with ``n-1``
    independent eigenvectors, and ``H_m(s) = J1^{-1} / (s^2 + 2 zeta w s + w^2)``.

    Parameters
    ----------
    model : SimplifiedModel
        The joint dynamics (``A_p``, ``b``).
    bandwidth : float, optional
        Natural frequency ``w`` > 0 [rad/s]. Default ``3 pi``.
    damping : float, optional
        Damping ratio ``zeta`` > 0 [-], keyword-only. Default 0.9.

    Returns
    -------
    JointStateFeedback
        The gain ``K`` and the reference model ``A_m = A_p - b K`` it gives.

    Raises
    ------
    ValueError
        If ``model`` is not a :class:`SimplifiedModel` or ``bandwidth`` / ``damping`` is not
        finite and > 0.

    Notes
    -----
    Choice of the defaults. The paper requires the poles to be "larger than omega" so that
    the reference gait is not suppressed; the gait frequency is ``omega = pi`` rad/s in
    Cases 1-3 and ``0.3 pi`` in Figs. 7-8. With ``w = 3 omega`` and ``zeta = 0.9`` the
    reference model passes the gait with gain ``1/sqrt((1 - r^2)^2 + (2 zeta r)^2)`` =
    0.933 and a lag of 34 deg at ``r = omega/w = 1/3`` (0.994 and 10 deg at ``0.3 pi``);
    the step response has 0.15 % overshoot and settles (2 %) in about ``4/(zeta w)`` =
    0.47 s, so the steps of ``varphi_0`` in Figs. 7-8 do not excite oscillation. ``zeta =
    1/sqrt(2)`` would give a flatter magnitude at ``omega = pi`` (0.996) but 4.3 %
    overshoot; the residual attenuation is what the optional inversion of the reference
    model (docs/open-choices.md) removes. ``w`` is kept well below the sampling rate of the L1 law
    (``w T = 0.094`` for ``T = 0.01`` s) and, since ``K`` scales with ``J1 w^2``, the
    feedback torques stay small (paper robot: eigenvalues of ``J1`` in 5e-4..0.27 kg m^2,
    largest gain entry 6.7 N m/rad). The open loop ``A_p`` is unstable for ``v_ref > 0``
    (``M_v1`` has imaginary eigenvalues, up to +-18i 1/s^2 for the paper's robot), which the
    feedback removes exactly.
    """
    model = check_design_model(model)
    w = check_real("bandwidth", bandwidth, positive=True, maximum=MAX_BANDWIDTH, unit="rad/s")
    zeta = check_real("damping", damping, positive=True)
    eye = np.eye(model.n - 1)
    # docs/open-choices.md: K = J1 [w^2 I - M_v1, (2 zeta w - mu) I]
    K = model.J1 @ np.hstack([w**2 * eye - model.Mv1, (2.0 * zeta * w - model.mu) * eye])
    return _feedback(model, K)


def _multiplicities(poles: np.ndarray) -> int:
    """Largest number of poles that coincide (within a relative tolerance)."""
    scale = np.maximum(1.0, np.abs(poles))
    close = np.abs(poles[:, None] - poles[None, :]) <= 1e-8 * np.maximum(scale[:, None], scale)
    return int(close.sum(axis=1).max())


def pole_placement_gain(model: SimplifiedModel, poles: object) -> JointStateFeedback:
    """Return a state feedback placing the eigenvalues of ``A_m = A_p - b K`` at ``poles``.

    Uses :func:`scipy.signal.place_poles` (Tits-Yang, robust placement; the closed loop is
    diagonalisable).

    Parameters
    ----------
    model : SimplifiedModel
        The design model whose ``A_p`` and ``b`` the feedback is computed for.
    poles : array_like, shape (2n - 2,)
        Desired closed-loop poles [rad/s]: finite, in the open left half plane, complex poles
        in conjugate pairs, no pole repeated more than ``rank(b) = n - 1`` times.

    Returns
    -------
    JointStateFeedback
        The gain ``K`` and the reference model ``A_m = A_p - b K`` with the given poles.

    Raises
    ------
    ValueError
        If ``model`` is not a :class:`SimplifiedModel` or ``poles`` violates a condition above.
    RuntimeError
        If the placed eigenvalues differ from ``poles`` (relative error > 1e-6).
    """
    model = check_design_model(model)
    k = model.n - 1
    try:
        p = np.asarray(poles, dtype=complex)
    except (TypeError, ValueError):
        raise ValueError(f"poles={poles!r} is not an array of numbers") from None
    if p.ndim != 1 or p.shape[0] != 2 * k:
        raise ValueError(
            f"poles has shape {p.shape}; expected ({2 * k},) = 2(n - 1) poles for n = {model.n}"
        )
    if not np.all(np.isfinite(p)):
        raise ValueError(f"poles has non-finite entries at {np.flatnonzero(~np.isfinite(p))}")
    if np.any(p.real >= 0.0):
        raise ValueError(
            f"poles {p[p.real >= 0.0]} are not in the open left half plane (Re < 0); A_m must "
            "be Hurwitz"
        )
    tol = 1e-8 * np.maximum(1.0, np.abs(p))
    p = np.where(np.abs(p.imag) <= tol, p.real, p)
    if not np.allclose(np.sort_complex(p), np.sort_complex(p.conj()), rtol=1e-8, atol=0.0):
        raise ValueError(
            "poles must contain complex poles in conjugate pairs (a real gain K needs them)"
        )
    multiplicity = _multiplicities(p)
    if multiplicity > k:
        raise ValueError(
            f"a pole is repeated {multiplicity} times; place_poles allows at most rank(b) = "
            f"n - 1 = {k} (use decoupled_gain for critically damped joints)"
        )
    # imported here: scipy.signal and scipy.optimize add ~0.5 s to every command's start
    from scipy.optimize import linear_sum_assignment
    from scipy.signal import place_poles

    placed = p.real if np.all(p.imag == 0.0) else p
    with warnings.catch_warnings():
        # YT iterates on the conditioning of the eigenvectors and warns when that criterion
        # stalls (typical for repeated poles); the placed poles are verified below instead.
        warnings.filterwarnings(
            "ignore", message="Convergence was not reached", category=UserWarning
        )
        result = place_poles(np.array(model.A_p), np.array(model.b), placed, method="YT")
    feedback = _feedback(model, np.asarray(result.gain_matrix, dtype=float))
    got = feedback.poles
    want = np.sort_complex(p)
    distance = np.abs(got[:, None] - want[None, :]) / np.maximum(1.0, np.abs(want))[None, :]
    rows, cols = linear_sum_assignment(distance)
    err = float(distance[rows, cols].max())
    if err > 1e-6:
        raise RuntimeError(
            f"pole placement reached poles {got} instead of {want} (relative error {err:.2e})"
        )
    return feedback
