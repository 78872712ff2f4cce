"""A controller as dependency-free C99: one header, one source, static memory, doubles.

The generated code has exactly two functions::

    void uwsnake_controller_reset(uwsnake_controller *c, const double *x0);
    void uwsnake_controller_step(uwsnake_controller *c, double t, const double *x,
                                 const double *r, double *u);

with ``x`` the measured full state in uwsnake's layout (``[theta (n), p (2), dtheta (n),
dp (2)]``, docs/conventions.md), ``r`` the reference of the sample (``[phi_ref; dphi_ref;
ddphi_ref]``, plus the desired heading for the orientation controller) and ``u`` the ``n - 1``
joint torques [N m]. Exportable:

* every controller with a :meth:`~uwsnake.control.base.Controller.linear_form` (joint PD,
  joint L1, computed torque): the form ``z+ = A z + B v``, ``[u; s] = C z + D v``,
  ``v = [phi; dphi; w]``, with its ``reference_vector`` (``w = W r``) and ``initial_state``
  (``z0 = Z0 [phi0; dphi0]``) probed into matrices, becomes one sparse step matrix
  (:func:`uwsnake.export.tables.step_matrix`);
* :class:`~uwsnake.control.orientation.OrientationL1Controller`: that step for its joint L1
  controller, with an extra input, the bias torque of the heading law
  (:mod:`uwsnake.export.orientation_c`).

The generator only writes text; :func:`write_c_controller` writes the two files atomically.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple, TextIO

import numpy as np

from uwsnake.control.base import Controller
from uwsnake.control.orientation import OrientationL1Controller
from uwsnake.export.c_text import HEADER_NAME, SOURCE_NAME, ControllerText, ExportSummary
from uwsnake.export.orientation_c import bias_law_c
from uwsnake.export.tables import (
    SparseTable,
    index_type,
    initial_state_matrix,
    step_matrix,
)
from uwsnake.models.layout import StateLayout
from uwsnake.validation import check_integer

__all__ = [
    "EXPORTABLE",
    "HEADER_NAME",
    "SOURCE_NAME",
    "CSources",
    "ExportSummary",
    "c_controller_sources",
    "exportable",
    "write_c_controller",
]

#: What can be exported, for error messages.
EXPORTABLE = (
    "a controller with a linear_form() (JointPD, JointL1Controller, "
    "ComputedTorqueController) or an OrientationL1Controller"
)


class CSources(NamedTuple):
    """The generated files' text and their :class:`~uwsnake.export.c_text.ExportSummary`.

    Attributes
    ----------
    header : str
        The text of the header file.
    source : str
        The text of the source file.
    summary : ~uwsnake.export.c_text.ExportSummary
        Sizes and costs of the export.
    """

    header: str
    source: str
    summary: ExportSummary


def exportable(controller: Controller) -> bool:
    """True if :func:`c_controller_sources` can export ``controller``.

    Parameters
    ----------
    controller : object
        Any value (a :class:`~uwsnake.control.base.Controller` to be exportable).

    Returns
    -------
    bool
        True for an orientation L1 controller or a controller with a linear form.
    """
    if isinstance(controller, OrientationL1Controller):
        return True
    return isinstance(controller, Controller) and controller.linear_form() is not None


def _controller_links(controller: Controller) -> int | None:
    """The controller's own number of links, when it says (``n_links`` or ``model.n``)."""
    if isinstance(controller, OrientationL1Controller):
        controller = controller.joint
    links = getattr(controller, "n_links", None)
    if links is None:
        links = getattr(getattr(controller, "model", None), "n", None)
    return links


def c_controller_sources(controller: Controller, *, n_links: int, title: str = "") -> CSources:
    """Generate the C header and source of ``controller`` (module docstring).

    Parameters
    ----------
    controller : Controller
        An exportable controller (:data:`EXPORTABLE`).
    n_links : int
        Number of links n of the robot it drives (keyword-only, >= 2).
    title : str
        A line for the header comment, e.g. the scenario name.

    Returns
    -------
    CSources
        The header, the source and their summary.

    Raises
    ------
    ValueError
        If the controller cannot be exported (naming its class and :data:`EXPORTABLE`), its
        number of links differs from ``n_links``, or its linear form does not fit.

    Examples
    --------
    >>> from uwsnake.control import JointPD
    >>> from uwsnake.export.c_code import c_controller_sources
    >>> sources = c_controller_sources(JointPD(9, 0.01), n_links=9)
    >>> "uwsnake_controller_step" in sources.header
    True
    """
    n = check_integer("n_links", n_links, minimum=2)
    name = type(controller).__name__
    if not exportable(controller):
        raise ValueError(
            f"controller {name} has no C export: it is not linear time-invariant "
            f"(linear_form() is None) and has no structure-specific export; exportable: "
            f"{EXPORTABLE}"
        )
    links = _controller_links(controller)
    if links is not None and links != n:
        raise ValueError(f"controller {name} has n_links={links}; n_links={n} was given")
    layout = StateLayout(n)
    k = layout.n_joints
    if not np.array_equal(layout.joint_matrix, np.eye(k, n) - np.eye(k, n, 1)):
        raise ValueError("StateLayout.joint_matrix is not phi_i = theta_i - theta_{i+1}")
    if isinstance(controller, OrientationL1Controller):
        joint = controller.joint
        form = joint.linear_form()
        feedforward = np.linalg.inv(joint.l1.K_g)  # r + K_g^-1 u_nu (JointL1Controller.update)
        bias = bias_law_c(controller)
    else:
        form, feedforward, bias = controller.linear_form(), None, None
    if form is None:
        raise ValueError(
            f"controller {name}'s actuator model limits or delays the torque: it has no linear "
            "form to export; valid: actuators=None"
        )
    q = form.A.shape[0]
    step = SparseTable.from_dense(step_matrix(form, k, feedforward=feedforward))
    reset = SparseTable.from_dense(initial_state_matrix(form.initial_state, k, n_states=q))
    index = index_type(step, reset)
    parts = ControllerText(
        controller, layout, q=q, step=step, reset=reset, index=index, bias=bias, title=title
    )
    return CSources(parts.header(), parts.source(), parts.summary())


@contextlib.contextmanager
def _atomic_text(path: Path) -> Iterator[TextIO]:
    """Yield a text file beside ``path``; rename it onto ``path`` when the block succeeds."""
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as handle:
            yield handle
        os.chmod(name, 0o644)  # mkstemp makes it 0600
        os.replace(name, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(name)
        raise


def write_c_controller(
    controller: Controller, out_dir: str | os.PathLike[str], *, n_links: int, title: str = ""
) -> tuple[Path, Path]:
    """Write :data:`HEADER_NAME` and :data:`SOURCE_NAME` of ``controller`` into ``out_dir``.

    Parameters
    ----------
    controller : Controller
        An exportable controller (:data:`EXPORTABLE`).
    out_dir : path
        Existing or new directory; each file is written atomically.
    n_links : int
        Number of links n (keyword-only).
    title : str
        A line for the header comment (keyword-only).

    Returns
    -------
    header_path : Path
        The header written, ``out_dir / HEADER_NAME``.
    source_path : Path
        The C source written, ``out_dir / SOURCE_NAME``.

    Raises
    ------
    ValueError
        As :func:`c_controller_sources`, or if ``out_dir`` cannot be created or written
        (naming it).
    """
    sources = c_controller_sources(controller, n_links=n_links, title=title)
    out = Path(out_dir)
    paths = (out / HEADER_NAME, out / SOURCE_NAME)
    try:
        out.mkdir(parents=True, exist_ok=True)
        for path, text in zip(paths, (sources.header, sources.source), strict=True):
            with _atomic_text(path) as handle:
                handle.write(text)
    except OSError as error:
        raise ValueError(f"output directory {str(out)!r} cannot be written: {error}") from None
    return paths
