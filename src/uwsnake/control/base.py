"""The contract every uwsnake controller keeps, and a conformance checker for it."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from uwsnake.references.gaits import Reference
from uwsnake.validation import check_integer

if TYPE_CHECKING:
    import control

__all__ = ["Controller", "LinearForm", "check_controller", "linear_form_system", "signal_names"]


class LinearForm(NamedTuple):
    """A controller that is linear time-invariant in the joint state and the reference.

    ``z+ = A z + B v`` and ``[u; s] = C z + D v`` with ``v = [phi; dphi; w]``: the measured
    joint state (2n - 2) and the reference vector ``w = reference_vector(reference)`` of the
    sample; ``u`` (n - 1) is the torque and ``s`` the signals :meth:`Controller.signals`
    logs. :func:`uwsnake.sim.simulate` runs such a controller inside its compiled loop.

    Attributes
    ----------
    A, B, C, D : ndarray
        Discrete-time matrices, shapes (q, q), (q, 2n - 2 + m_w), (n - 1 + p, q),
        (n - 1 + p, 2n - 2 + m_w); ``q = 0`` for a static controller.
    reference_vector : callable
        ``reference_vector(reference) -> w``: shape (m_w,) for one instant, or (N, m_w) for
        a tabulated reference (arrays (N, n - 1)).
    logged : dict of str to slice
        The logged signals by name, as slices of ``s``, in the order :meth:`signals` gives.
    initial_state : callable
        ``initial_state(y0) -> z0``: the state after :meth:`Controller.reset` with the
        measured initial joint state ``y0``.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    reference_vector: Callable[[Reference], np.ndarray]
    logged: dict[str, slice]
    initial_state: Callable[[np.ndarray], np.ndarray]


def signal_names(base: str, count: int) -> list[str]:
    """Return python-control's names of a vector signal: ``base[0]`` to ``base[count - 1]``.

    ``interconnect`` accepts the base name (``"phi"``) for all of them and slices
    (``"phi[0:3]"``). Index ``i`` is joint ``i + 1`` of docs/conventions.md.

    Parameters
    ----------
    base : str
        The signal's name.
    count : int
        Its number of entries.

    Returns
    -------
    list of str
        ``["base[0]", ..., "base[count - 1]"]``.
    """
    return [f"{base}[{i}]" for i in range(count)]


def linear_form_system(
    form: LinearForm,
    sample_time: float,
    *,
    reference_signals: tuple[str, ...] = (),
    reference_map: np.ndarray | None = None,
    name: str | None = None,
) -> control.StateSpace:
    """Return the torque part of a :class:`LinearForm` as a discrete python-control system.

    Signal names (docs/interop.md): inputs ``phi[i]``, ``dphi[i]`` (the measured joint state,
    the names of :meth:`uwsnake.models.simplified.SimplifiedModel.state_space`'s outputs),
    then the reference; outputs ``u[i]`` (the joint torques, the plant's input names).

    Parameters
    ----------
    form : LinearForm
        The controller's linear form.
    sample_time : float
        Its period T [s], the system's ``dt``.
    reference_signals : tuple of str
        Keyword-only. Base names of the reference inputs, each ``n - 1`` long (e.g.
        ``("phi_ref", "dphi_ref")``); empty: the reference vector itself, named ``w[i]``.
    reference_map : ndarray, shape (m_w, len(reference_signals) (n - 1)), optional
        ``w = reference_map @ [named references]`` when the named references are not ``w``
        itself (default: identity).
    name : str, optional
        The system's name.

    Returns
    -------
    control.StateSpace
        ``z+ = A z + B [phi; dphi; ref]``, ``u = C z + D [phi; dphi; ref]``.
    """
    logged = max((s.stop for s in form.logged.values()), default=0)
    k = form.C.shape[0] - logged
    b, d = np.asarray(form.B, dtype=float), np.asarray(form.D, dtype=float)[:k]
    m_w = b.shape[1] - 2 * k
    if reference_map is not None:
        reference_map = np.asarray(reference_map, dtype=float)
        if reference_map.ndim != 2 or reference_map.shape[0] != m_w:
            raise ValueError(
                f"reference_map has shape {reference_map.shape}; expected ({m_w}, any): one "
                "row per entry of the reference vector w"
            )
        b = np.hstack([b[:, : 2 * k], b[:, 2 * k :] @ reference_map])
        d = np.hstack([d[:, : 2 * k], d[:, 2 * k :] @ reference_map])
    n_reference = b.shape[1] - 2 * k
    if reference_signals:
        if len(reference_signals) * k != n_reference:
            raise ValueError(
                f"reference_signals={reference_signals!r} name {len(reference_signals)} x {k} "
                f"inputs; the reference has {n_reference} entries"
            )
        reference = [label for base in reference_signals for label in signal_names(base, k)]
    else:
        reference = signal_names("w", n_reference)
    import control  # python-control loads only when a system is asked for

    return control.ss(
        np.asarray(form.A, dtype=float),
        b,
        np.asarray(form.C, dtype=float)[:k],
        d,
        sample_time,
        inputs=signal_names("phi", k) + signal_names("dphi", k) + reference,
        outputs=signal_names("u", k),
        name=name,
    )


class Controller(ABC):
    """A discrete-time controller run once per sample period (sample-and-hold).

    Rules a controller keeps:

    1. ``sample_time`` is its period T [s] (finite, > 0).
    2. :meth:`reset` is called once before the first update with the initial time, the
       measured initial state and the initial reference; it clears all internal state.
    3. :meth:`update` is called at ``t = t0 + k T`` with the *measured* full state
       ``x = [theta, p, dtheta, dp]`` (what the robot's sensors give) and the reference; it
       returns the joint torques (n - 1,) [N m], held until the next call.
    4. :meth:`signals` returns the signals logged after the last update, as a dict of 1-d
       arrays whose keys and lengths do not change during a run.
    5. A controller uses only its arguments: never the simulator's hidden truth.
    6. A controller that is linear time-invariant may say so in :meth:`linear_form`; its
       :meth:`update` must then agree with that form.

    Attributes
    ----------
    sample_time : float
        Period T [s].
    reference_signals : tuple of str
        Base names of the blocks of the linear form's reference vector ``w``, each ``n - 1``
        long (e.g. ``("phi_ref", "dphi_ref")``): the reference input names of
        :meth:`as_state_space` (empty: ``w[i]``).
    system_name : str or None
        The python-control name of :meth:`as_state_space` (None: the class name).
    """

    sample_time: float
    reference_signals: tuple[str, ...] = ()
    system_name: str | None = None

    @abstractmethod
    def reset(self, t0: float, x0: np.ndarray, reference: Reference) -> None:
        """Clear the internal state before a run.

        Parameters
        ----------
        t0 : float
            Initial time [s].
        x0 : ndarray, shape (2n + 4,)
            Initial (measured) state ``[theta, p, dtheta, dp]``.
        reference : Reference
            The reference at ``t0`` (n - 1 joint angles, rates, accelerations).
        """

    @abstractmethod
    def update(self, t: float, x: np.ndarray, reference: Reference) -> np.ndarray:
        """Return the joint torques to hold over ``[t, t + T)``.

        Parameters
        ----------
        t : float
            The sample instant t_k [s].
        x : ndarray, shape (2n + 4,)
            The measured state ``[theta, p, dtheta, dp]`` at ``t`` (what the sensors give,
            never the plant's truth).
        reference : Reference
            The reference at ``t``.

        Returns
        -------
        ndarray, shape (n - 1,)
            The torque command u_k [N m] (the actuator stage may limit it).
        """

    def signals(self) -> dict[str, np.ndarray]:
        """Return the signals logged at the last update (none by default).

        Returns
        -------
        dict of str to numpy.ndarray
            Signal name -> its value at the last update (a copy is not promised).
        """
        return {}

    def linear_form(self) -> LinearForm | None:
        """Return the controller's :class:`LinearForm`, or None if it is not LTI (default)."""
        return None

    def as_state_space(self, *, name: str | None = None) -> control.StateSpace:
        """Return the controller as a discrete python-control system (its linear form).

        Inputs ``phi[i]``, ``dphi[i]`` and the reference signals (:attr:`reference_signals`),
        outputs the torques ``u[i]``, ``dt = sample_time``: ``control.interconnect`` connects
        it by name to :meth:`uwsnake.models.simplified.SimplifiedModel.state_space`
        (docs/interop.md).

        Parameters
        ----------
        name : str, optional
            Keyword-only. The system's name (default :attr:`system_name`, else the class
            name).

        Returns
        -------
        control.StateSpace
            The discrete-time system, with named inputs and outputs.

        Raises
        ------
        ValueError
            If the controller is not linear time-invariant (:meth:`linear_form` is None).
        """
        form = self.linear_form()
        if form is None:
            raise ValueError(
                f"{type(self).__name__} is not linear time-invariant (linear_form() is None); "
                "only a controller with a linear form has a state-space form"
            )
        return linear_form_system(
            form,
            self.sample_time,
            reference_signals=self.reference_signals,
            name=name or self.system_name or type(self).__name__,
        )


def _torque(value: object) -> np.ndarray:
    """A controller's output as a float array (non-numbers become NaN, refused by rule 3)."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return np.full(1, np.nan)


def check_controller(controller: Controller, n_links: int, *, reference: Reference) -> None:
    """Check that ``controller`` keeps the :class:`Controller` contract.

    Parameters
    ----------
    controller : Controller
        The controller to check.
    n_links : int
        Number of links of the robot it will drive.
    reference : Reference
        A representative reference (keyword-only).

    Raises
    ------
    ValueError
        Naming the rule that is broken.

    Examples
    --------
    >>> from uwsnake import LateralUndulation
    >>> from uwsnake.control import JointPD, check_controller
    >>> check_controller(JointPD(9, 0.01), 9, reference=LateralUndulation(8)(0.0))  # passes
    """
    sample_time = getattr(controller, "sample_time", None)
    if (
        not isinstance(sample_time, int | float)
        or not math.isfinite(sample_time)
        or sample_time <= 0
    ):
        raise ValueError(f"rule 1: sample_time={sample_time!r} must be a finite float > 0")
    n_links = check_integer("n_links", n_links, minimum=2)
    x0 = np.zeros(2 * n_links + 4)
    controller.reset(0.0, x0, reference)
    first = _torque(controller.update(0.0, x0, reference))
    if first.shape != (n_links - 1,) or not np.all(np.isfinite(first)):
        raise ValueError(
            f"rule 3: update returned shape {first.shape} (finite: "
            f"{bool(np.all(np.isfinite(first)))}); expected finite ({n_links - 1},)"
        )
    keys = {k: np.shape(v) for k, v in controller.signals().items()}
    controller.update(sample_time, x0, reference)
    again = {k: np.shape(v) for k, v in controller.signals().items()}
    if keys != again:
        raise ValueError(f"rule 4: signals changed from {keys} to {again} between updates")
    controller.reset(0.0, x0, reference)
    repeat = _torque(controller.update(0.0, x0, reference))
    if not np.array_equal(first, repeat):
        raise ValueError("rule 2: reset does not clear the internal state (outputs differ)")
