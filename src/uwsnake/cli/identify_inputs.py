"""What ``uwsnake identify`` reads: the logs, the design robot the fit starts from, the scenario.

The design robot is the ``robot`` table of ``--base`` or, for a run directory, of the run's
own ``scenario.toml``: what the robot was meant to be, never the plant that produced a
simulated log (``summary.json`` records that one). A log without either starts from the
paper's coefficients for its geometry. A run whose plant the torque replay cannot represent
(its scenario's actuator efficiency, a drag that oscillates in time, a disturbance on the
joints) is refused in one line.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from uwsnake.experiments import load_scenario
from uwsnake.experiments.assembly import robot_params
from uwsnake.experiments.scenario import Scenario
from uwsnake.identification.coefficients import COEFFICIENTS
from uwsnake.identification.data import LogError, MeasuredLog, NoiseLevels
from uwsnake.identification.sources import is_run_directory, read_log
from uwsnake.identification.tables import parse_columns
from uwsnake.params import SnakeParams

__all__ = ["Inputs", "coefficient_names", "noise_levels", "read_inputs", "run_scenario_file"]


@dataclass(frozen=True)
class Inputs:
    """The logs of one fit and where its start and its scenario come from.

    Attributes
    ----------
    logs : tuple of MeasuredLog
        The checked logs, in the order given.
    design : SnakeParams
        The robot the default fit starts from.
    design_source : str
        Where ``design`` came from (for the printed header).
    scenario : Scenario or None
        The scenario the written ``scenario.toml`` starts from (``--base`` or the first
        run directory's).
    """

    logs: tuple
    design: SnakeParams
    design_source: str
    scenario: Scenario | None


def coefficient_names(text: str | None) -> tuple[str, ...]:
    """The ``--fit`` list (default every coefficient), checked.

    Parameters
    ----------
    text : str or None
        Comma-separated names of :data:`~uwsnake.identification.COEFFICIENTS`; None: all.

    Returns
    -------
    tuple of str
        The names, in the order given.

    Raises
    ------
    ValueError
        If a name is unknown or none is given.
    """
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


def noise_levels(args: argparse.Namespace) -> NoiseLevels:
    """The ``--noise-*`` options as :class:`NoiseLevels`.

    Parameters
    ----------
    args : argparse.Namespace
        With ``noise_angle`` [rad], ``noise_rate`` [rad/s], ``noise_heading`` [rad] and
        ``noise_position`` [m].

    Returns
    -------
    NoiseLevels
        The sensor noise standard deviations (checked positive).
    """
    return NoiseLevels(
        joint_angle=args.noise_angle,
        joint_rate=args.noise_rate,
        heading=args.noise_heading,
        position=args.noise_position,
    )


def run_scenario_file(path: str | Path) -> Path | None:
    """The ``scenario.toml`` of the run directory ``path`` (or of its ``timeseries.csv``).

    Parameters
    ----------
    path : str or Path
        A DATA argument of ``uwsnake identify``.

    Returns
    -------
    Path or None
        The file, or None if ``path`` is not a run directory or has no ``scenario.toml``.
    """
    path = Path(path)
    directory = path.parent if path.name == "timeseries.csv" else path
    candidate = directory / "scenario.toml"
    return candidate if is_run_directory(path) and candidate.is_file() else None


def _check_replayable(scenario: Scenario, source: str) -> None:
    """Refuse a run whose plant the replay of logged torques does not represent."""
    plant = scenario.plant
    efficiency = plant.actuator_efficiency
    if efficiency is not None and any(value != 1.0 for value in efficiency):
        raise LogError(
            f"{source}: its scenario sets plant.actuator_efficiency={list(efficiency)}, so the "
            "logged torque is not what the joints delivered; identify from a run with ideal "
            "actuators"
        )
    if plant.normal_drag_oscillation != 0.0:
        raise LogError(
            f"{source}: its scenario sets plant.normal_drag_oscillation="
            f"{plant.normal_drag_oscillation:g}: the drag varies in time, which constant "
            "coefficients cannot represent"
        )


def _design(args: argparse.Namespace, base: Scenario | None, first: Path) -> tuple:
    if base is not None:
        return robot_params(base), f"the robot table of --base {args.base}"
    own = run_scenario_file(first)
    if own is not None:
        return robot_params(load_scenario(own)), f"the robot table of {own}"
    return None, ""


def read_inputs(args: argparse.Namespace) -> Inputs:
    """Read every DATA of ``args`` with the robot and columns it names.

    Parameters
    ----------
    args : argparse.Namespace
        ``data`` (paths), ``base``, ``columns``, ``joint_topic``, ``pose_topic``.

    Returns
    -------
    Inputs
        The checked logs, the robot the fit starts from and the scenario to write.

    Raises
    ------
    LogError
        A log that cannot be read, or one of another robot, or one the replay cannot
        represent (one line naming the file).
    """
    base = load_scenario(args.base) if args.base else None
    paths = [Path(item) for item in args.data]
    spec = args.columns
    if spec and len(spec) == 1 and spec[0].endswith(".toml"):
        spec = spec[0]
    columns = parse_columns(spec) if spec else None
    design, design_source = _design(args, base, paths[0])
    logs: list[MeasuredLog] = []
    for path in paths:
        robot = design
        if robot is None and logs:
            robot = logs[0].params
        log = read_log(
            path,
            params=robot,
            columns=columns,
            joint_topic=args.joint_topic,
            pose_topic=args.pose_topic,
        )
        own = run_scenario_file(path)
        if own is not None and columns is None:
            _check_replayable(load_scenario(own), log.source)
        logs.append(log)
    first = logs[0]
    if design is None:
        design = SnakeParams(first.n_links, first.params.link_length, mass=first.params.mass)
        design = design.replace(current=first.params.current, mu_t=first.params.mu_t)
        design_source = "the paper's coefficients for the log's geometry (no --base, no scenario)"
    scenario = base
    if scenario is None:
        own = run_scenario_file(paths[0])
        scenario = load_scenario(own) if own is not None else None
    return Inputs(tuple(logs), design, design_source, scenario)
