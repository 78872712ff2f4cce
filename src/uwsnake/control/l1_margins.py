"""Gain and time-delay margins per joint of a sampled joint controller, and a filter proposal.

The loop is the design's linear closed loop: the simplified plant (paper Sec. 3.1,
``dx = A_p x + b Omega u``, ``Omega`` the actuator efficiencies) sampled with a zero-order
hold at the controller's period T, and the controller in its exact discrete LTI form
(:meth:`~uwsnake.control.base.Controller.as_state_space`). The loop is broken at joint i's
actuator, the other joints closed: ``L_i(z)``, from the torque applied at joint i to the
torque commanded there with the negative-feedback sign, so the loop is ``1 / (1 + L_i)``;
all in discrete time (no sampling approximation).

The margins of that loop, by :func:`~uwsnake.control.discrete_margins.loop_margins`:

- Gain margins: the range ``(k_low, k_high)`` of a gain on joint i's actuator keeping the loop
  stable (Nyquist real-axis crossings confirmed by eigenvalues; not python-control's
  ``stability_margins``, whose polynomial method finds spurious crossings: docs/l1-margins.md).
- Delay margin: ``min_c PM_c / omega_c`` over the gain crossovers (Astrom & Murray,
  *Feedback Systems*, section on stability margins): exact for whole sample periods
  (``z^-d``); a fractional delay is the phase ``e^{-j omega tau}`` on the sampled loop
  (:func:`delayed_loop` gives the exact sampled-data loop).

A controller told its actuators' torque and rate limits (``JointL1Controller(...,
actuators=...)``, e.g. ``controller = "l1_tracking"``) is nonlinear, but below the limits it
sends every command unchanged and drives its predictor with it: there it is the same design
without the actuator model (:func:`linear_regime`). The margins are those of that linear
regime (``Margins.regime``); at the limits the loop is not linear and they do not apply.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import control
import numpy as np
from numpy.typing import ArrayLike

from uwsnake.control.base import Controller
from uwsnake.control.discrete_margins import REGIMES, Margins, loop_margins
from uwsnake.control.filters import zoh_discretize
from uwsnake.control.joint_l1 import PAPER_FILTER, JointL1Controller
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.validation import check_array, check_integer, check_real

__all__ = [
    "REGIMES",
    "Margins",
    "delayed_loop",
    "joint_loop",
    "joint_margins",
    "linear_regime",
    "loop_margins",
    "redesign",
]

#: The controller's feedback in state space, ``(A_c, B_c, C_c, D_c)``.
_Feedback = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def redesign(controller: JointL1Controller, **changes: Any) -> JointL1Controller:
    """The same :class:`JointL1Controller` design with some constructor arguments changed.

    Parameters
    ----------
    controller : JointL1Controller
        The design: its model, sample time, feedback, filters (or input-gain architecture),
        law, reference mode, ``b_um`` and actuator model are kept unless changed.
    **changes
        Constructor arguments to replace (``C1``/``C2``, ``input_gain``, ``actuators``, ...).

    Returns
    -------
    JointL1Controller
        A new controller; ``controller`` is unchanged.
    """
    if not isinstance(controller, JointL1Controller):
        raise ValueError(f"controller={controller!r} is not a JointL1Controller")
    l1 = controller.l1
    if controller.input_gain is None:
        arguments: dict[str, Any] = {"C1": l1.C1, "C2": l1.C2}
    else:  # C2 only says whether the unmatched part is on (it is then the same filter)
        arguments = {
            "input_gain": controller.input_gain,
            "C2": None if l1.C2 is None else PAPER_FILTER,
        }
    arguments.update(
        feedback=controller.feedback,
        law=l1.law,
        reference_mode=controller.reference_mode,
        b_um=l1.b_um,
        actuators=controller.actuators,
    )
    arguments.update(changes)
    return JointL1Controller(controller.model, controller.sample_time, **arguments)


def linear_regime(controller: Controller) -> tuple[Controller, str]:
    """``(controller, regime)``: the linear controller whose margins describe ``controller``.

    A controller without an actuator model that limits is returned as it is (``"linear"``).
    A :class:`JointL1Controller` whose actuator model only limits (torque, rate) sends a
    command inside the actuators' box unchanged and drives its predictor with it, so below
    the limits it is :func:`redesign` with ``actuators=None`` (``"below the actuator limits"``).

    Parameters
    ----------
    controller : ~uwsnake.control.base.Controller
        The joint controller.

    Returns
    -------
    controller : ~uwsnake.control.base.Controller
        The linear controller (``controller`` itself, or its redesign).
    regime : str
        An entry of :data:`REGIMES`.

    Raises
    ------
    ValueError
        If the actuator model delays the torque: its predictor is then driven by the delayed
        torque, a loop this module does not form.
    """
    if not getattr(controller, "nonlinear", False):
        return controller, REGIMES[0]
    actuators = getattr(controller, "actuators", None)
    if (
        not isinstance(controller, JointL1Controller)
        or actuators is None
        or actuators.delay_samples
    ):
        raise ValueError(
            f"actuators={actuators!r} delay the torque: the margins of a predictor driven by "
            "the delayed torque are not formed; valid: a model without delay (actuator_delay "
            "= 0, or the controller's actuator_model = false)"
        )
    return redesign(controller, actuators=None), REGIMES[1]


def _efficiency(
    value: ArrayLike | None, k: int
) -> np.ndarray:  # Omega, 1 on every joint when not given
    return check_array("efficiency", 1.0 if value is None else value, shape=(k,), positive=True)


def _joint(name: str, value: object, k: int) -> int:
    """A joint number 1 .. k as a 0-based index, or ValueError naming ``name``."""
    joint = check_integer(name, value, minimum=1)
    if joint > k:
        raise ValueError(f"{name}={value!r} is out of range; valid: a joint 1 .. {k}")
    return joint - 1


def _loop_parts(
    controller: Controller, plant: object, efficiency: ArrayLike | None
) -> tuple[np.ndarray, np.ndarray, _Feedback]:
    """Sampled plant ``(Phi, Gamma)`` and the controller's feedback ``(A_c, B_c, C_c, D_c)``."""
    if not isinstance(plant, SimplifiedModel):
        raise ValueError(f"plant={plant!r} is not a SimplifiedModel; valid: the design model")
    system = linear_regime(controller)[0].as_state_space()
    k = plant.n - 1
    if system.noutputs != k or system.ninputs < 2 * k:
        raise ValueError(
            f"controller has {system.noutputs} outputs and {system.ninputs} inputs; the plant "
            f"has {k} joints (expected {k} torques from [phi; dphi; reference])"
        )
    gamma_in = np.asarray(plant.b) * _efficiency(efficiency, k)  # b Omega
    phi, gamma = zoh_discretize(plant.A_p, gamma_in, sample_time=controller.sample_time)
    a_c, b_c = np.asarray(system.A), np.asarray(system.B)[:, : 2 * k]
    c_c, d_c = np.asarray(system.C), np.asarray(system.D)[:, : 2 * k]
    return phi, gamma, (a_c, b_c, c_c, d_c)


def _broken_loop(
    phi: np.ndarray, gamma: np.ndarray, ctrl: _Feedback, joint: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C)`` of ``v -> u_cmd[joint]`` with the applied torque at ``joint`` equal to v."""
    a_c, b_c, c_c, d_c = ctrl
    k = gamma.shape[1]
    others = np.eye(k)
    others[joint, joint] = 0.0
    # x+ = Phi x + Gamma (G u_cmd + e_i v), z+ = A_c z + B_c x, u_cmd = C_c z + D_c x
    a = np.block([[phi + gamma @ others @ d_c, gamma @ others @ c_c], [b_c, a_c]])
    b = np.concatenate([gamma[:, joint], np.zeros(a_c.shape[0])])[:, None]
    c = np.concatenate([d_c[joint], c_c[joint]])[None, :]
    return a, b, c


def joint_loop(
    controller: Controller,
    plant: SimplifiedModel | None = None,
    *,
    joint: int,
    efficiency: ArrayLike | None = None,
) -> control.StateSpace:
    """The sampled loop ``L_i`` broken at ``joint``'s actuator, the other joints closed.

    Parameters
    ----------
    controller : Controller
        A joint controller with a linear form (e.g. :class:`JointL1Controller`), or one with
        actuator limits (its :func:`linear_regime`).
    plant : SimplifiedModel, optional
        The linear plant (default: ``controller.model``, the design model).
    joint : int
        Keyword-only. Joint number 1 .. n - 1 (1 = tail).
    efficiency : float or array_like, shape (n - 1,), optional
        Keyword-only. Actuator efficiencies ``Omega`` of the plant (default 1).

    Returns
    -------
    control.StateSpace
        Discrete (``dt = T``) SISO ``L_i``: from the torque applied at the joint to minus the
        torque commanded there (the loop is ``1 / (1 + L_i)``).
    """
    plant = getattr(controller, "model", None) if plant is None else plant
    phi, gamma, ctrl = _loop_parts(controller, plant, efficiency)
    a, b, c = _broken_loop(phi, gamma, ctrl, _joint("joint", joint, gamma.shape[1]))
    return control.ss(a, b, -c, 0.0, controller.sample_time)


def joint_margins(
    controller: Controller,
    plant: SimplifiedModel | None = None,
    *,
    joints: Iterable[int] | None = None,
    efficiency: ArrayLike | None = None,
    gains: bool = True,
) -> dict[int, Margins]:
    """:func:`loop_margins` of :func:`joint_loop` at each joint.

    Parameters
    ----------
    controller : Controller
        A joint controller with a linear form (e.g. :class:`JointL1Controller`), or one with
        actuator limits (its :func:`linear_regime`).
    plant : SimplifiedModel, optional
        The linear plant (default: ``controller.model``, the design model).
    joints : sequence of int, optional
        Keyword-only. Joint numbers 1 .. n - 1 (default: all).
    efficiency : float or array_like, shape (n - 1,), optional
        Keyword-only. Actuator efficiencies ``Omega`` of the plant (default 1).
    gains : bool, optional
        Keyword-only. Compute the gain limits (default True; False: NaN, only the delay
        margin, as in :func:`loop_margins`).

    Returns
    -------
    dict of int to Margins
        By joint number; ``regime`` says whether they are of the linear regime of a
        controller with actuator limits (:func:`linear_regime`).

    Raises
    ------
    ValueError
        If the controller has no linear form or does not fit the plant, a joint is out of
        range or an efficiency is not > 0.

    Examples
    --------
    >>> from uwsnake import SimplifiedModel, SnakeParams
    >>> from uwsnake.control import JointL1Controller
    >>> from uwsnake.control.l1_margins import joint_margins
    >>> l1 = JointL1Controller(SimplifiedModel(SnakeParams.paper(), v_ref=0.2), sample_time=0.01)
    >>> margins = joint_margins(l1, joints=[4])  # joint 4's loop, the other joints closed
    >>> round(float(margins[4].phase_margin), 1)  # [deg]
    62.8
    """
    plant = getattr(controller, "model", None) if plant is None else plant
    k = plant.n - 1 if isinstance(plant, SimplifiedModel) else 0
    chosen = range(1, k + 1) if joints is None else joints
    linear, regime = linear_regime(controller)
    return {
        j: loop_margins(
            joint_loop(linear, plant, joint=j, efficiency=efficiency), gains=gains
        )._replace(regime=regime)
        for j in chosen
    }


def delayed_loop(
    controller: Controller,
    plant: SimplifiedModel | None = None,
    *,
    joint: int,
    delay: float,
    efficiency: ArrayLike | None = None,
) -> np.ndarray:
    """The exact sampled-data closed loop with a transport delay at one joint's actuator.

    The torque of ``joint`` reaches the plant ``delay`` seconds late (any delay >= 0, not
    only whole periods): with ``delay = d T + eps``, ``0 <= eps < T``, the sampled plant is
    ``x+ = Phi x + Gamma_0 u_{k-d} + Gamma_1 u_{k-d-1}`` on that input, ``Gamma_0 =
    int_0^{T-eps} e^{As} ds b_i``, ``Gamma_1 = e^{A(T-eps)} int_0^eps e^{As} ds b_i``
    (Astrom & Wittenmark, *Computer-Controlled Systems*, 3rd ed., ch. 2).

    Parameters
    ----------
    controller : Controller
        A joint controller with a linear form (e.g. :class:`JointL1Controller`), or one with
        actuator limits (its :func:`linear_regime`).
    plant : SimplifiedModel, optional
        The linear plant (default: ``controller.model``, the design model).
    joint : int
        Keyword-only. The delayed joint, 1 .. n - 1.
    delay : float
        Keyword-only. The delay [s], >= 0.
    efficiency : float or array_like, shape (n - 1,), optional
        Keyword-only. Actuator efficiencies ``Omega`` of the plant (default 1).

    Returns
    -------
    ndarray, shape (q, q)
        The closed loop's transition matrix (plant, controller, delay line): it is stable
        if and only if its spectral radius is < 1.
    """
    plant = getattr(controller, "model", None) if plant is None else plant
    phi, gamma, ctrl = _loop_parts(controller, plant, efficiency)
    assert isinstance(plant, SimplifiedModel)  # checked by _loop_parts
    k = gamma.shape[1]
    i = _joint("joint", joint, k)
    tau = check_real("delay", delay, minimum=0.0, unit="s")
    period = controller.sample_time
    whole = int(math.floor(tau / period + 1e-12))
    eps = max(tau - whole * period, 0.0)
    b_i = np.asarray(plant.b)[:, i : i + 1] * _efficiency(efficiency, k)[i]
    e_rest, g_0 = zoh_discretize(plant.A_p, b_i, sample_time=period - eps)
    g_1 = e_rest @ zoh_discretize(plant.A_p, b_i, sample_time=eps)[1] if eps > 0 else 0 * b_i
    a_c, b_c, c_c, d_c = ctrl
    n, q, lag = phi.shape[0], a_c.shape[0], whole + 1
    size = n + q + lag
    big = np.zeros((size, size))
    others = np.eye(k)
    others[i, i] = 0.0
    big[:n, :n] = phi + gamma @ others @ d_c
    big[:n, n : n + q] = gamma @ others @ c_c
    big[n : n + q, :n], big[n : n + q, n : n + q] = b_c, a_c
    # delay line w = [u_{k-1}, ..., u_{k-d-1}] of joint i's commanded torque
    line = n + q
    big[line, :n], big[line, n : n + q] = d_c[i], c_c[i]
    big[line + 1 : size, line : size - 1] = np.eye(lag - 1)
    now = [d_c[i], c_c[i]]  # u_k itself when d = 0
    if whole == 0:
        big[:n, :n] += g_0 @ now[0][None, :]
        big[:n, n : n + q] += g_0 @ now[1][None, :]
    else:
        big[:n, line + whole - 1 : line + whole] += g_0
    big[:n, line + whole : line + whole + 1] += g_1
    return big
