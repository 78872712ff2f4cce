"""Command-line interface: ``uwsnake run|list|show``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from uwsnake.cli._common import add_budget_options, budget_limits
from uwsnake.experiments import (
    SCHEMA,
    ScenarioError,
    builtin_names,
    load_scenario,
    setup_run,
    simulate_setup,
)
from uwsnake.experiments.budget import check_budget
from uwsnake.sim import SimulationDiverged

__all__ = ["main"]


def _load(args: argparse.Namespace):
    scenario = load_scenario(args.scenario)
    overrides = list(args.set or [])
    if getattr(args, "seed", None) is not None:
        overrides.append(f"seed={args.seed}")
    return scenario.with_overrides(overrides) if overrides else scenario


def _mat_file(result) -> dict:
    """``uwsnake run --mat``: timeseries.mat in the run directory (uwsnake.io.mat)."""
    from uwsnake.io.mat import write_mat

    return {"timeseries.mat": lambda path: write_mat(result, path)}


def _cmd_run(args: argparse.Namespace) -> int:
    from uwsnake.io.paths import name_problem
    from uwsnake.io.rundir import check_run_target, write_run

    scenario = _load(args)
    if not args.out and (problem := name_problem(scenario["name"])):
        raise ScenarioError(f"name={scenario['name']!r} {problem}")
    out = Path(args.out) if args.out else Path("results") / scenario["name"]
    check_budget(scenario, **budget_limits(args))  # refuse a run that cannot fit, by key
    check_run_target(out, force=args.force)  # fail before a long run, not after
    start = time.perf_counter()
    try:
        setup = setup_run(scenario)
        result = simulate_setup(setup)
        diverged = None
    except SimulationDiverged as error:
        result, diverged = error.result, error
    except KeyboardInterrupt as error:
        print(_interrupted(error, scenario, time.perf_counter() - start), file=sys.stderr)
        return 130
    wall = time.perf_counter() - start
    result.metadata["diverged"] = diverged is not None
    extra_metrics = {}
    for metric in setup.metrics:
        extra_metrics.update(metric(result))
    figures = {}
    if not args.no_plots:
        from uwsnake.plots.figures import standard_figures

        figures = standard_figures(result)
        for figure in setup.figures:
            figures.update(figure(result))  # a scenario's own figures replace standard ones
    summary = write_run(
        result,
        out,
        scenario,
        figures=figures,
        extra_metrics=extra_metrics,
        extra_files=_mat_file(result) if getattr(args, "mat", False) else None,
        force=args.force,
    )
    metrics = summary["metrics"]
    print(f"scenario {scenario['name']!r}: {result.time[-1]:.6g} s simulated in {wall:.2f} s")
    from uwsnake.analysis.descriptions import summary_lines  # value, unit, meaning

    for line in summary_lines(metrics):
        print(f"  {line}")
    print(f"results written to {out.resolve()}")
    if diverged is not None:
        print(f"error: {diverged}", file=sys.stderr)
        return 3
    return 0


def _interrupted(error: KeyboardInterrupt, scenario, wall: float) -> str:
    # the simulated time where the executor stopped, if it says (attribute ``time``)
    at = getattr(error, "time", None)
    where = f"at t = {at:.4g} s" if at is not None else f"after {wall:.1f} s of wall time"
    return f"interrupted {where} of the {scenario.duration:g} s run; no results written"


def _cmd_list(args: argparse.Namespace) -> int:
    for name in builtin_names():
        print(f"{name:28s} {load_scenario(name)['description']}")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    scenario = _load(args)
    print(f"# {scenario['name']}: {scenario['description']}")
    print(scenario.to_toml(every_section=True))
    if args.keys:
        print("# keys (type, unit, default; range or choices): description")
        for path, key in SCHEMA.items():
            valid = key.bounds() + ([f"one of {list(key.choices)}"] if key.choices else [])
            valid_text = "; " + ", ".join(valid) if valid else ""
            print(f"# {path} ({key.kind}, {key.unit}, {key.default!r}{valid_text}): {key.doc}")
    return 0


def _cmd_study(args: argparse.Namespace) -> int:
    from uwsnake.experiments.studies import sample_time_study, write_study

    scenario = _load(args)
    periods = args.periods or None
    title = f"{scenario['name']}: tracking error against the sample time"
    print(f"{'law':6s} {'T [s]':>8s} {'max|y-y_id| [rad]':>18s} {'rms u-u_id [N m]':>17s}")

    def report(row):
        print(
            f"{row['law']:6s} {row['sample_time']:8.4g} {row['max_y_minus_y_id']:18.4g} "
            f"{row['rms_u_minus_u_id']:17.4g}" + ("  diverged" if row["diverged"] else "")
        )

    kwargs = {"sample_times": periods} if periods else {}
    rows = sample_time_study(scenario, progress=report, **kwargs)
    out = Path(args.out) if args.out else Path("results") / f"study-sample-time-{scenario['name']}"
    print(f"results written to {write_study(rows, out, title).resolve()}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser of ``uwsnake``."""
    parser = argparse.ArgumentParser(
        prog="uwsnake", description="Simulate and control planar underwater snake robots."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scenario and write its results directory")
    run.add_argument("scenario", help="built-in scenario name or path to a .toml file")
    run.add_argument("--out", help="results directory (default results/<name>)")
    run.add_argument("--seed", type=int, help="random seed (overrides the scenario's)")
    run.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key")
    run.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    run.add_argument(
        "--force",
        action="store_true",
        help="replace --out even if it is a non-empty directory that is not a run directory "
        "(deleting what it holds)",
    )
    run.add_argument("--mat", action="store_true", help="also write timeseries.mat (MATLAB)")
    add_budget_options(run)
    run.set_defaults(func=_cmd_run)
    listing = sub.add_parser("list", help="list the built-in scenarios")
    listing.set_defaults(func=_cmd_list)
    show = sub.add_parser("show", help="print a scenario with every key resolved")
    show.add_argument("scenario")
    show.add_argument("--set", action="append", metavar="KEY=VALUE")
    show.add_argument("--keys", action="store_true", help="also list every valid key")
    show.set_defaults(func=_cmd_show)
    from uwsnake.cli import animate, benchmark, export, export_c, report, sweep

    animate.add_parser(sub)
    report.add_parser(sub)
    benchmark.add_parser(sub)
    sweep.add_parser(sub)
    from uwsnake.cli import identify as identify_command

    identify_command.add_parser(sub)
    export.add_parser(sub)
    export_c.add_parser(sub)
    study = sub.add_parser("study", help="run a parameter study")
    study.add_argument("kind", choices=["sample-time"], help="which study")
    study.add_argument("scenario", help="an L1 scenario, e.g. paper-case1")
    study.add_argument("--out", help="results directory")
    study.add_argument("--periods", type=float, nargs="+", help="sample times [s]")
    study.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key")
    study.set_defaults(func=_cmd_study)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ScenarioError, ValueError, RuntimeError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # a command without its own message: one line, no traceback
        print(f"interrupted: uwsnake {args.command} stopped before it finished", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
