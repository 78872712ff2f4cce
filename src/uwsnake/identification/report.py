"""The identification's outputs: ``identified.json``, the fitted robot as TOML, the figure.

Every file is written atomically (:mod:`uwsnake.io`): a reader never sees half a file.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import tomli_w
from matplotlib.figure import Figure

from uwsnake import __version__
from uwsnake.identification.coefficients import COEFFICIENTS, UNITS
from uwsnake.identification.data import CHANNELS
from uwsnake.identification.fit import Identification
from uwsnake.identification.problem import CURRENT_SCALE
from uwsnake.io.files import atomic_write, ensure_directory, write_json
from uwsnake.io.png import save_figure
from uwsnake.plots.style import MEASURED, OVERLAY_STYLES, axes_legend, new_figure, style_axes

__all__ = [
    "FILES",
    "UNITS",
    "fit_figure",
    "identification_record",
    "robot_keys",
    "robot_toml",
    "write_identification",
]

#: The files :func:`write_identification` writes, by role.
FILES = {"report": "identified.json", "scenario": "scenario.toml", "figure": "fit.png"}
_CHANNEL_UNITS = {"joint_angles": "rad", "joint_rates": "rad/s", "heading": "rad", "position": "m"}


def identification_record(identification: Identification) -> dict:
    """The content of ``identified.json`` (a JSON-ready dict).

    Keys: ``source``; ``coefficients`` (per name: value, unit, initial, interval_95,
    relative_half_width, identifiable) and ``current`` when fitted; ``identifiability``
    (threshold, singular values, the right singular vectors, the poorly determined
    combinations); ``residual_rms`` and ``normalised_rms`` per channel; ``note`` and
    ``needs_pose``; ``logs`` (per log: residuals, the half-widths from it alone, and how much
    it narrowed each interval: the half-width without it over the joint one; null:
    unbounded); ``fit`` (window, windows, residuals, noise scale, iterations, replays,
    converged, message, seconds).

    Parameters
    ----------
    identification : Identification
        The result of :func:`~uwsnake.identification.identify`.

    Returns
    -------
    dict
        The record; every infinite or NaN float is None (null: unbounded, not measured).
    """
    ident = identification
    coefficients, current = {}, {}
    for item in ident.estimates:
        entry = {
            "value": item.value,
            "unit": UNITS[item.name],
            "initial": item.initial,
            "interval_95": list(item.interval),
            "unbounded": item.unbounded,
            "identifiable": item.identifiable,
        }
        if item.name in COEFFICIENTS:
            coefficients[item.name] = entry | {"relative_half_width": item.half_width}
        else:
            current[item.name] = entry | {"half_width": item.half_width}
    record = {
        "source": ident.source,
        "uwsnake_version": __version__,
        "coefficients": coefficients,
    }
    if current:
        record["current"] = current
    record["fixed"] = {
        name: getattr(ident.params, name) for name in COEFFICIENTS if name not in coefficients
    }
    record["identifiability"] = {
        "threshold": ident.threshold,
        "current_threshold": ident.current_threshold,
        "rule": (
            "identifiable when the 95 % interval's relative half-width (coefficients) or "
            "half-width [m/s] (current) is at most the threshold"
        ),
        "unknowns": list(ident.names),
        "units_of_unknowns": (
            f"log(coefficient / initial); current in units of {CURRENT_SCALE} m/s"
        ),
        "singular_values": ident.singular_values.tolist(),
        "right_singular_vectors": ident.singular_vectors.tolist(),
        "poorly_determined": [
            {
                "singular_value": d.singular_value,
                "half_width_95": d.half_width,
                "combination": d.weights,
            }
            for d in ident.poorly_determined
        ],
    }
    record["residual_rms"] = {
        name: {"value": ident.residual_rms[name], "unit": _CHANNEL_UNITS[name]}
        for name in CHANNELS
    }
    record["normalised_rms"] = dict(ident.normalised_rms)
    record["note"] = ident.note
    record["needs_pose"] = list(ident.needs_pose)
    record["logs"] = [
        {
            "source": fit.source,
            "samples": fit.n_samples,
            "windows": fit.n_windows,
            "has_pose": fit.has_pose,
            "normalised_rms": dict(fit.normalised_rms),
            "half_width_alone": dict(fit.alone),
            "narrowing": dict(fit.narrowing),
        }
        for fit in ident.logs
    ]
    record["fit"] = {
        "window": ident.window,
        "windows": ident.n_windows,
        "residuals": ident.n_residuals,
        "noise_scale": ident.noise_scale,
        "iterations": ident.iterations,
        "replays": ident.replays,
        "converged": ident.converged,
        "message": ident.message,
        "seconds": ident.seconds,
    }
    return _finite(record)


def _finite(value):
    """``value`` with every infinite or NaN float as None (JSON null: unbounded, not measured)."""
    if isinstance(value, dict):
        return {key: _finite(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(item) for item in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def robot_keys(identification: Identification) -> dict:
    """The fitted robot as scenario keys ``robot.*`` (``uwsnake show --keys``), every one set.

    Parameters
    ----------
    identification : Identification
        The result of :func:`~uwsnake.identification.identify`.

    Returns
    -------
    dict
        Dotted key (``robot.c_t``, ...) to value, in SI units.
    """
    params = identification.params
    keys = {
        "robot.n_links": params.n_links,
        "robot.link_length": params.link_length,
        "robot.mass": params.mass,
        "robot.mu_t": params.mu_t,
        **{f"robot.{name}": float(getattr(params, name)) for name in COEFFICIENTS},
        "robot.current": [float(v) for v in params.current],
        "robot.current_added_mass": identification.current_added_mass,
    }
    return keys


def robot_toml(identification: Identification) -> str:
    """A scenario TOML holding the fitted robot; every other key takes its default.

    Parameters
    ----------
    identification : Identification
        The result of :func:`~uwsnake.identification.identify`.

    Returns
    -------
    str
        The TOML text: ``name``, ``description`` and the ``[robot]`` table of
        :func:`robot_keys`.
    """
    table: dict = {
        "name": "identified",
        "description": f"robot identified from {identification.source}",
    }
    for path, value in robot_keys(identification).items():
        section, key = path.split(".")
        table.setdefault(section, {})[key] = value
    return tomli_w.dumps(table)


def fit_figure(identification: Identification, *, joints: tuple[int, ...] | None = None) -> Figure:
    """Measured against fitted: joint angles, one joint rate, the heading and the CM path.

    The fitted lines are the replays of the final fit, restarted at every window start
    (thin vertical lines).

    Parameters
    ----------
    identification : Identification
        The result of :func:`~uwsnake.identification.identify`.
    joints : tuple of int, optional
        1-based joints whose angles are drawn (default: tail, middle and head joints).

    Returns
    -------
    matplotlib.figure.Figure
        Three rows: joint angles, a joint rate, then the heading and the CM path.
    """
    ident = identification
    k = (ident.measured.shape[1] - 3) // 2
    joints = joints or tuple(sorted({1, (k + 1) // 2, k}))
    bad = [j for j in joints if not 1 <= j <= k]
    if bad:
        raise ValueError(f"joints={joints!r} has {bad}; valid: 1 .. {k}")
    fig = new_figure(7.5)
    grid = fig.add_gridspec(3, 2)
    t = ident.time
    angle_ax = fig.add_subplot(grid[0, :])
    for index, j in enumerate(joints):
        color = f"C{index}"
        angle_ax.plot(t, ident.measured[:, j - 1], color=color, linewidth=0.6, alpha=0.5)
        angle_ax.plot(
            t,
            ident.fitted[:, j - 1],
            color=color,
            linestyle="--",
            linewidth=1.0,
            label=f"joint {j}",
        )
    angle_ax.set_ylabel("joint angle [rad]")
    rate_ax = fig.add_subplot(grid[1, :], sharex=angle_ax)
    j = joints[-1]
    rate_ax.plot(t, ident.measured[:, k + j - 1], **MEASURED, label="measured")
    rate_ax.plot(t, ident.fitted[:, k + j - 1], **OVERLAY_STYLES[0], label="fitted")
    rate_ax.set_ylabel(f"joint {j} rate [rad/s]")
    heading_ax = fig.add_subplot(grid[2, 0])
    heading_ax.plot(t, ident.measured[:, 2 * k], **MEASURED, label="measured")
    heading_ax.plot(t, ident.fitted[:, 2 * k], **OVERLAY_STYLES[0], label="fitted")
    heading_ax.set_ylabel("heading [rad]")
    for ax in (angle_ax, rate_ax, heading_ax):
        for start in ident.window_starts[1:]:
            ax.axvline(start, color="0.8", linewidth=0.5, zorder=0)
        ax.set_xlabel("t [s]")
        style_axes(ax)
    path_ax = fig.add_subplot(grid[2, 1])
    path_ax.plot(
        ident.measured[:, 2 * k + 1], ident.measured[:, 2 * k + 2], **MEASURED, label="measured"
    )
    path_ax.plot(
        ident.fitted[:, 2 * k + 1], ident.fitted[:, 2 * k + 2], **OVERLAY_STYLES[0], label="fitted"
    )
    path_ax.set_xlabel("p_x [m]")
    path_ax.set_ylabel("p_y [m]")
    path_ax.set_aspect("equal", adjustable="datalim")
    style_axes(path_ax, tight_x=False)
    for ax in (angle_ax, rate_ax, heading_ax, path_ax):
        axes_legend(ax)
    rms = ident.normalised_rms
    fig.suptitle(
        f"{ident.source}: measured (solid) and fitted (dashed; restarts at the grey lines)\n"
        "residual RMS / noise std: " + ", ".join(f"{name} {rms[name]:.2f}" for name in CHANNELS),
        fontsize=9,
    )
    return fig


def write_identification(
    identification: Identification,
    out_dir: str | os.PathLike,
    *,
    scenario_toml: str | None = None,
    figure: bool = True,
) -> dict[str, Path]:
    """Write ``identified.json``, ``scenario.toml`` and ``fit.png`` into ``out_dir``.

    Parameters
    ----------
    identification : Identification
        The result of :func:`~uwsnake.identification.identify`.
    out_dir : str or PathLike
        Created if needed.
    scenario_toml : str, optional
        The scenario to write (keyword-only); default :func:`robot_toml`.
    figure : bool
        Write ``fit.png`` (:func:`fit_figure`).

    Returns
    -------
    dict of str to Path
        The files written, by the roles of :data:`FILES`.
    """
    out = ensure_directory(out_dir)
    written = {"report": out / FILES["report"], "scenario": out / FILES["scenario"]}
    write_json(written["report"], identification_record(identification))
    with atomic_write(written["scenario"]) as handle:
        handle.write(robot_toml(identification) if scenario_toml is None else scenario_toml)
    if figure:
        written["figure"] = save_figure(fit_figure(identification), out / FILES["figure"])
    return written
