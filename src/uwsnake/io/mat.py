"""Write a run as a MATLAB ``.mat`` file (version 5, :func:`scipy.io.savemat`).

``S = load('timeseries.mat')`` gives one variable per quantity, each sample a row (N rows):

================ =============== ===================================================
variable         size            content
================ =============== ===================================================
``t``            N x 1           sample instants [s]
``states``       N x (2n + 4)    the full state ``[theta, p, dtheta, dp]``
``theta``        N x n           link angles [rad] (link 1 is the tail)
``p``, ``dp``    N x 2           CM position [m] and velocity [m/s]
``dtheta``       N x n           link rates [rad/s]
``heading``      N x 1           heading ``mean(theta)`` [rad]
``phi``          N x (n - 1)     joint angles [rad] (joint i between links i, i + 1)
``dphi``         N x (n - 1)     joint rates [rad/s]
``u``            N x (n - 1)     joint torques [N m]
``phi_ref``      N x (n - 1)     joint-angle references [rad] (where the run has them)
``heading_ref``  N x 1           heading reference [rad] (where the run has one)
``signals``      struct          every logged signal, N x k, under a valid MATLAB name
``signal_names`` struct          per field of ``signals``, the signal's name in the run
``params``       struct          the :class:`~uwsnake.params.SnakeParams` fields
                                 (``current`` 1 x 2, ``derived`` a cell of names)
``units``        struct          the unit of each variable; ``units.params`` per parameter
``info``         struct          scenario, seed, sample time, n_links, joint names, ...
================ =============== ===================================================

A signal name that is not a valid MATLAB name (``isvarname``: a letter first, then letters,
digits and ``_``, at most 63 characters, not a keyword) is made one: other characters become
``_``, a leading non-letter or a keyword gets an ``x`` prefix, and a clash a ``_2``, ``_3``
suffix. ``None`` metadata (e.g. no seed) is left out.
"""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path

import numpy as np

from uwsnake.io._export import (
    PARAMETER_UNITS,
    QUANTITY_UNITS,
    atomic_output,
    joint_names,
    run_info,
)
from uwsnake.sim.result import Result

__all__ = ["MATLAB_NAME_LENGTH", "matlab_name", "mat_variables", "write_mat"]

#: MATLAB's ``namelengthmax``.
MATLAB_NAME_LENGTH = 63
#: MATLAB's reserved words (``iskeyword``), not valid as names.
_KEYWORDS = frozenset(
    "break case catch classdef continue else elseif end for function global if otherwise "
    "parfor persistent return spmd switch try while".split()
)
_STATE_LAYOUT = "states = [theta_1..theta_n, p_x, p_y, dtheta_1..dtheta_n, dp_x, dp_y]"


def matlab_name(name: str, taken: set[str] | frozenset[str] = frozenset()) -> str:
    """Return ``name`` as a valid MATLAB variable or field name not in ``taken``.

    Parameters
    ----------
    name : str
        Any name (e.g. a signal's).
    taken : set of str
        Names already used; a clash gets the suffix ``_2``, ``_3``, ...

    Returns
    -------
    str
        ``name`` itself when it is valid and free (module docstring for the rules).
    """
    valid = re.sub(r"[^A-Za-z0-9_]", "_", str(name))
    if not valid or not valid[0].isascii() or not valid[0].isalpha() or valid in _KEYWORDS:
        valid = "x" + valid
    valid = valid[:MATLAB_NAME_LENGTH]
    candidate, k = valid, 1
    while candidate in taken:
        k += 1
        suffix = f"_{k}"
        candidate = valid[: MATLAB_NAME_LENGTH - len(suffix)] + suffix
    return candidate


def _column(values: np.ndarray) -> np.ndarray:
    return np.asarray(values, dtype=float).reshape(-1, 1)


def _cell(strings: list[str]) -> np.ndarray:
    """A 1 x k cell array of char (savemat writes object arrays as cells)."""
    cell = np.empty((1, len(strings)), dtype=object)
    for i, text in enumerate(strings):
        cell[0, i] = text
    return cell


def mat_variables(result: Result) -> dict:
    """Return the variables of the ``.mat`` file (module docstring), for ``scipy.io.savemat``.

    Parameters
    ----------
    result : Result
        The run.

    Returns
    -------
    dict
        Variable name to ndarray or (for a struct) dict.
    """
    layout = result.layout
    states = np.asarray(result.states, dtype=float)
    variables: dict = {
        "t": _column(result.time),
        "states": states,
        "theta": states[:, layout.link_angles],
        "p": states[:, layout.position],
        "dtheta": states[:, layout.link_rates],
        "dp": states[:, layout.velocity],
        "heading": _column(result.heading),
        "phi": result.joint_angles,
        "dphi": result.joint_rates,
        "u": np.asarray(result.torques, dtype=float),
    }
    if result.joint_references is not None:
        variables["phi_ref"] = np.asarray(result.joint_references, dtype=float)
    if result.heading_references is not None:
        variables["heading_ref"] = _column(result.heading_references)

    signals: dict = {}
    signal_names: dict = {}
    for name, values in result.signals.items():
        field = matlab_name(name, set(signals))
        signals[field] = np.asarray(values, dtype=float).reshape(result.time.size, -1)
        signal_names[field] = str(name)
    variables["signals"] = signals
    variables["signal_names"] = signal_names

    params = dataclasses.asdict(result.params)
    params["current"] = np.asarray(params["current"], dtype=float).reshape(1, 2)
    params["derived"] = _cell(sorted(result.params.derived))
    variables["params"] = params

    units: dict[str, str | dict[str, str]] = {
        name: QUANTITY_UNITS[name] for name in variables if name in QUANTITY_UNITS
    }
    units["states"] = "rad, m, rad/s, m/s (info.state_layout)"
    units["sample_time"] = QUANTITY_UNITS["sample_time"]
    fields = [field.name for field in dataclasses.fields(result.params) if field.init]
    units["params"] = {name: PARAMETER_UNITS.get(name, "") for name in fields}
    variables["units"] = units

    info = run_info(result)
    info["joint_names"] = _cell(joint_names(result.n_links))
    info["state_layout"] = _STATE_LAYOUT
    variables["info"] = info
    return variables


def write_mat(result: Result, path: str | os.PathLike) -> Path:
    """Write ``result`` as a MATLAB ``.mat`` file (the variables of the module docstring).

    Parameters
    ----------
    result : Result
        The run, e.g. :func:`uwsnake.io.load.load_run` of a run directory.
    path : str or PathLike
        The ``.mat`` file; its directory must exist. Written atomically.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        If ``path`` cannot be written; the message names it.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from scipy.io import loadmat
    >>> from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
    >>> from uwsnake.control import JointPD
    >>> from uwsnake.io.mat import write_mat
    >>> result = simulate(FullModel(SnakeParams.paper()), JointPD(9, 0.01), LateralUndulation(8),
    ...                   duration=0.5)
    >>> path = write_mat(result, pathlib.Path(tempfile.mkdtemp()) / "run.mat")
    >>> S = loadmat(path, simplify_cells=True)  # structs as dicts, columns as 1-d arrays
    >>> S["t"].shape, S["phi"].shape, S["units"]["phi"]
    ((51,), (51, 8), 'rad')
    """
    from scipy.io import savemat

    variables = mat_variables(result)
    with atomic_output(path) as handle:
        savemat(handle, variables, long_field_names=True, do_compression=True, oned_as="column")
    return Path(path)
