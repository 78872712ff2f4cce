"""``uwsnake identify DATA --out DIR``: fluid coefficients from a logged run.

DATA is a run directory (or its ``timeseries.csv``), an MCAP file or a rosbag2 directory. The
method, the report and the ROS 2 topics: docs/identification.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from uwsnake.experiments import load_scenario
from uwsnake.experiments.assembly import robot_params
from uwsnake.identification import (
    COEFFICIENTS,
    NoiseLevels,
    identify,
    is_ros_log,
    load_log,
    load_ros_log,
)
from uwsnake.identification.fit import DEFAULT_THRESHOLD, DEFAULT_WINDOW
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


def _coefficients(text: str | None) -> tuple[str, ...]:
    if text is None:
        return COEFFICIENTS
    names = tuple(name.strip() for name in text.split(",") if name.strip())
    unknown = [name for name in names if name not in COEFFICIENTS]
    if not names or unknown:
        raise ValueError(
            f"--fit {text!r} names {unknown or 'nothing'}; valid: a comma-separated subset of "
            f"{','.join(COEFFICIENTS)}"
        )
    return names


def _initial(choice: str, log) -> SnakeParams:
    if choice == "log":
        return log.params
    paper = SnakeParams(log.n_links, log.params.link_length, mass=log.params.mass)
    return paper.replace(current=log.params.current)


def _read_log(args: argparse.Namespace):
    """The log DATA names: a run directory, or a ROS 2 log with the robot from ``--base``."""
    if is_ros_log(args.data):
        robot = robot_params(load_scenario(args.base)) if args.base else None
        return load_ros_log(
            args.data, params=robot, joint_topic=args.joint_topic, pose_topic=args.pose_topic
        )
    for option, value in (("--joint-topic", args.joint_topic), ("--pose-topic", args.pose_topic)):
        if value is not None:
            raise ValueError(
                f"{option} {value!r} given for {args.data}, which is not a ROS 2 log; valid: "
                "an .mcap or .db3 file or a rosbag2 directory (metadata.yaml)"
            )
    return load_log(args.data)


def _scenario_text(args: argparse.Namespace, result) -> str:
    """The run's (or ``--base``) scenario with the fitted robot, or a robot-only scenario."""
    data = Path(args.data)
    directory = data.parent if data.name == "timeseries.csv" else data
    base = args.base or (
        directory / "scenario.toml" if (directory / "scenario.toml").is_file() else None
    )
    if base is None:
        return robot_toml(result)
    scenario = load_scenario(base)
    overrides = robot_keys(result) | _PLANT_RESETS
    overrides["description"] = f"{scenario['description']} (robot identified from {args.data})"
    return scenario.with_overrides(overrides).to_toml()


def command(args: argparse.Namespace) -> int:
    """Identify the coefficients ``args`` describe and write DIR; return the exit status."""
    names = _coefficients(args.fit)
    noise = NoiseLevels(
        joint_angle=args.noise_angle,
        joint_rate=args.noise_rate,
        heading=args.noise_heading,
        position=args.noise_position,
    )
    try:
        log = _read_log(args)
    except ImportError as error:  # the optional packages for ROS 2 logs
        print(f"error: {error}", file=sys.stderr)
        return 2
    result = identify(
        log,
        coefficients=names,
        fit_current=args.current,
        window=args.window,
        noise=noise,
        initial=_initial(args.initial, log),
        threshold=args.threshold,
        current_added_mass=args.current_added_mass,
    )
    written = write_identification(
        result, args.out, scenario_toml=_scenario_text(args, result), figure=not args.no_plot
    )
    print(
        f"{log.source}: {log.n_samples} samples, {result.n_windows} windows of "
        f"{result.window:g} s, fitted in {result.seconds:.1f} s ({result.iterations} "
        f"iterations, {'converged' if result.converged else 'NOT converged: ' + result.message})"
    )
    print(f"{'':8s} {'initial':>11s} {'fitted':>11s} {'95 % interval':>25s}  identifiable")
    for item in result.estimates:
        low, high = item.interval
        print(
            f"{item.name:8s} {item.initial:11.5g} {item.value:11.5g} "
            f"[{low:11.5g}, {high:11.5g}]  {'yes' if item.identifiable else 'no'}"
        )
    for direction in result.poorly_determined:
        weights = sorted(direction.weights.items(), key=lambda kv: -abs(kv[1]))
        shown = " ".join(f"{w:+.2f} {name}" for name, w in weights if abs(w) >= 0.1)
        print(f"  poorly determined (+-{direction.half_width:.3g}): {shown}")
    print(
        "residual / noise RMS: "
        + ", ".join(f"{name} {value:.3g}" for name, value in result.normalised_rms.items())
    )
    files = ", ".join(path.name for path in written.values())
    print(f"results written to {Path(args.out).resolve()} ({files})")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``identify DATA --out DIR [--window W] [--fit NAMES] [--current] ...``.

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
        "identify", help="fit the fluid coefficients to a logged run (run directory or ROS 2 log)"
    )
    parser.add_argument(
        "data",
        metavar="DATA",
        help="run directory (or its timeseries.csv), .mcap file, or rosbag2 directory",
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
        choices=("log", "paper"),
        default="log",
        help="start from the log's recorded parameters (default) or the paper's coefficients",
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
        "--base",
        metavar="SCENARIO",
        help="scenario the written scenario.toml starts from; for a ROS 2 log also the robot "
        "(geometry, mass, starting coefficients) the log does not record",
    )
    for role, default, kind in (
        ("joint", DEFAULT_JOINT_TOPIC, "sensor_msgs/msg/JointState"),
        ("pose", DEFAULT_POSE_TOPIC, "PoseStamped, PoseWithCovarianceStamped or Odometry"),
    ):
        parser.add_argument(
            f"--{role}-topic",
            metavar="TOPIC",
            help=f"ROS 2 log: the {kind} topic (default {default}, or the only one of the type)",
        )
    parser.add_argument("--no-plot", action="store_true", help="skip fit.png")
    parser.set_defaults(func=command)
    return parser
