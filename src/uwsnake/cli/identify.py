"""``uwsnake identify``: fluid coefficients from logged runs (``DATA --out DIR``); ``--plan``.

DATA is any mix of run directories (or their ``timeseries.csv``), CSV logs, MCAP files and
rosbag2 directories of one robot: one set of coefficients is fitted to all of them.
``--plan --base ROBOT`` instead proposes the runs to log. The method, the report and the
inputs: docs/identification.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from uwsnake.cli.identify_inputs import Inputs, coefficient_names, noise_levels, read_inputs
from uwsnake.cli.identify_plan import add_plan_arguments, plan_command
from uwsnake.experiments.scenario import ScenarioError
from uwsnake.identification import COEFFICIENTS, NoiseLevels, identify
from uwsnake.identification.fit import DEFAULT_THRESHOLD, DEFAULT_WINDOW, Identification
from uwsnake.identification.report import robot_keys, robot_toml, write_identification
from uwsnake.identification.roslog import DEFAULT_JOINT_TOPIC, DEFAULT_POSE_TOPIC
from uwsnake.params import SnakeParams

__all__ = ["add_parser", "command"]

#: Plant keys that rescale the coefficients; the written scenario resets them, so that the
#: simulated plant is the fitted robot.
_PLANT_RESETS = {
    "plant.drag_scale": 1.0,
    "plant.added_mass_scale": 1.0,
    "plant.normal_drag_oscillation": 0.0,
}


def _initial(choice: str, inputs: Inputs) -> tuple[SnakeParams, str]:
    first = inputs.logs[0]
    if choice == "log":
        return first.params, f"the parameters {first.source} records"
    if choice == "paper":
        paper = SnakeParams(first.n_links, first.params.link_length, mass=first.params.mass)
        return paper.replace(current=first.params.current), "the paper's coefficients"
    return inputs.design, inputs.design_source


def _scenario_text(args: argparse.Namespace, inputs: Inputs, result: Identification) -> str:
    """The run's (or ``--base``) scenario with the fitted robot, or a robot-only scenario."""
    scenario = inputs.scenario
    if scenario is None:
        return robot_toml(result)
    overrides = robot_keys(result) | _PLANT_RESETS
    overrides["description"] = (
        f"{scenario['description']} (robot identified from {', '.join(args.data)})"
    )
    return scenario.with_overrides(overrides).to_toml()


def _width(value: float, relative: bool) -> str:
    if value == float("inf"):
        return "unbounded"
    return f"{100 * value:.2f} %" if relative else f"{1000 * value:.2f} mm/s"


def _print_fit(result: Identification, inputs: Inputs, start: str) -> None:
    logs = inputs.logs
    samples = sum(log.n_samples for log in logs)
    print(
        f"{result.source}: {samples} samples, {result.n_windows} windows of "
        f"{result.window:g} s, fitted in {result.seconds:.1f} s ({result.iterations} "
        f"iterations, {'converged' if result.converged else 'NOT converged: ' + result.message})"
    )
    print(f"start: {start}")
    print(f"{'':8s} {'initial':>11s} {'fitted':>11s} {'95 % interval':>25s}  identifiable")
    for item in result.estimates:
        low, high = item.interval
        shown = f"{'unbounded':>25s}" if item.unbounded else f"[{low:11.5g}, {high:11.5g}]"
        print(
            f"{item.name:8s} {item.initial:11.5g} {item.value:11.5g} {shown}  "
            f"{'yes' if item.identifiable else 'no'}"
        )
    for direction in result.poorly_determined:
        weights = sorted(direction.weights.items(), key=lambda kv: -abs(kv[1]))
        shown = " ".join(f"{w:+.2f} {name}" for name, w in weights if abs(w) >= 0.1)
        print(f"  poorly determined (+-{direction.half_width:.3g}): {shown}")
    print(
        "residual / noise RMS: "
        + ", ".join(f"{name} {value:.3g}" for name, value in result.normalised_rms.items())
    )
    if len(result.logs) > 1:
        _print_logs(result)
    if result.note:
        print(f"note: {result.note}")


def _print_logs(result: Identification) -> None:
    """Per log: residuals, and the half-widths from it alone and without it."""
    print("per log: residual / noise RMS (joint angles, joint rates, heading, position)")
    for k, fit in enumerate(result.logs, start=1):
        rms = ", ".join(
            "-" if value != value else f"{value:.3g}" for value in fit.normalised_rms.values()
        )
        print(f"  [{k}] {fit.source}: {fit.n_samples} samples, {rms}")
    labels = [f"[{k}] alone" for k in range(1, len(result.logs) + 1)]
    print(
        "95 % half-widths: "
        + " ".join(f"{label:>11s}" for label in labels)
        + f" {'joint':>11s}   narrowed by each log (without it / joint)"
    )
    for item in result.estimates:
        relative = item.name in COEFFICIENTS
        alone = " ".join(f"{_width(fit.alone[item.name], relative):>11s}" for fit in result.logs)
        narrowed = ", ".join(
            "inf"
            if fit.narrowing[item.name] == float("inf")
            else f"{fit.narrowing[item.name]:.2f}x"
            for fit in result.logs
        )
        print(
            f"  {item.name:8s}       {alone} {_width(item.half_width, relative):>11s}   {narrowed}"
        )


def command(args: argparse.Namespace) -> int:
    """Identify the coefficients ``args`` describe (or plan the experiment, ``--plan``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``uwsnake identify`` options (:func:`add_parser`).

    Returns
    -------
    int
        The exit status: 0, or 2 for a ROS 2 log without the ``ros`` extra.

    Raises
    ------
    ValueError
        Bad input (missing DATA, an unreadable log or scenario), one line naming it.
    """
    if args.plan:
        return plan_command(args)
    if not args.data:
        raise ValueError("DATA is missing: give one or more logs (or --plan --base ROBOT)")
    names = coefficient_names(args.fit)
    noise = noise_levels(args)
    try:
        inputs = read_inputs(args)
    except ImportError as error:  # the optional packages for ROS 2 logs
        print(f"error: {error}", file=sys.stderr)
        return 2
    except ScenarioError as error:
        raise ValueError(f"--base or a run's scenario.toml: {error}") from None
    initial, start = _initial(args.initial, inputs)
    result = identify(
        inputs.logs,
        coefficients=names,
        fit_current=args.current,
        window=args.window,
        noise=noise,
        initial=initial,
        threshold=args.threshold,
        current_added_mass=args.current_added_mass,
        max_iterations=args.max_iterations,
    )
    written = write_identification(
        result,
        args.out,
        scenario_toml=_scenario_text(args, inputs, result),
        figure=not args.no_plot,
    )
    _print_fit(result, inputs, start)
    files = ", ".join(path.name for path in written.values())
    print(f"results written to {Path(args.out).resolve()} ({files})")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``identify`` subcommand (``DATA [DATA ...] --out DIR``, ``--window``, ``--plan``).

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What :meth:`argparse.ArgumentParser.add_subparsers` returned.

    Returns
    -------
    argparse.ArgumentParser
        The subcommand's parser; its ``func`` default is :func:`command` (errors are raised
        as ValueError, which ``uwsnake``'s ``main`` reports with exit status 2).
    """
    parser = subparsers.add_parser(
        "identify",
        help="fit the fluid coefficients to logged runs (run directories, CSV, MCAP, rosbag2), "
        "or plan the runs to log",
    )
    parser.add_argument(
        "data",
        metavar="DATA",
        nargs="*",
        help="logs of one robot: run directories (or their timeseries.csv), CSV files, .mcap "
        "files, rosbag2 directories",
    )
    parser.add_argument("--out", metavar="DIR", required=True, help="output directory")
    parser.add_argument(
        "--window",
        type=float,
        default=DEFAULT_WINDOW,
        metavar="SECONDS",
        help=f"multiple-shooting window (default {DEFAULT_WINDOW:g})",
    )
    parser.add_argument(
        "--fit",
        metavar="NAMES",
        help=f"coefficients to fit (default all: {','.join(COEFFICIENTS)})",
    )
    parser.add_argument("--current", action="store_true", help="also fit a constant current")
    parser.add_argument(
        "--current-added-mass",
        choices=("kelasidi", "invariant"),
        default="kelasidi",
        help="added-mass form in a current (default kelasidi)",
    )
    parser.add_argument(
        "--initial",
        choices=("design", "log", "paper"),
        default="design",
        help="start from the design robot (default: --base's robot table, or the run's "
        "scenario.toml), the log's recorded parameters, or the paper's coefficients",
    )
    default = NoiseLevels()
    for name, unit, value in (
        ("angle", "rad", default.joint_angle),
        ("rate", "rad/s", default.joint_rate),
        ("heading", "rad", default.heading),
        ("position", "m", default.position),
    ):
        parser.add_argument(
            f"--noise-{name}",
            type=float,
            default=value,
            metavar="STD",
            help=f"sensor noise std of the {name} readings [{unit}] (default {value:g})",
        )
    parser.add_argument(
        "--threshold",
        type=float,
        default=DEFAULT_THRESHOLD,
        help="largest relative 95 %% half-width of an identifiable coefficient "
        f"(default {DEFAULT_THRESHOLD:g})",
    )
    parser.add_argument(
        "--max-iterations",
        type=int,
        default=30,
        metavar="N",
        help="most iterations of each stage of the optimiser (default 30)",
    )
    parser.add_argument(
        "--base",
        metavar="SCENARIO",
        help="the design robot (its robot table: geometry, mass, the coefficients the fit "
        "starts from) and the scenario the written scenario.toml starts from",
    )
    parser.add_argument(
        "--columns",
        metavar="MAP",
        action="append",
        help="CSV logs: a TOML file, or KEY=COLUMN[UNIT] pairs (t, phi, dphi, u, heading, "
        "p_x, p_y, pose_delay; {i} for the joint number), e.g. 'phi=enc{i}[deg],t=ms[ms]'",
    )
    for role, default_topic, kind in (
        ("joint", DEFAULT_JOINT_TOPIC, "sensor_msgs/msg/JointState"),
        ("pose", DEFAULT_POSE_TOPIC, "PoseStamped, PoseWithCovarianceStamped or Odometry"),
    ):
        parser.add_argument(
            f"--{role}-topic",
            metavar="TOPIC",
            help=f"ROS 2 log: the {kind} topic (default {default_topic}, or the only one of "
            "the type)",
        )
    parser.add_argument("--no-plot", action="store_true", help="skip fit.png")
    add_plan_arguments(parser)
    parser.set_defaults(func=command)
    return parser
