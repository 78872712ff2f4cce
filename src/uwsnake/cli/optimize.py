"""``uwsnake optimize SCENARIO --vary KEY=uniform(lo,hi) ... --minimize METRIC``."""

from __future__ import annotations

import argparse
from pathlib import Path

from uwsnake.cli._common import add_budget_options, add_parallel_options, budget_limits

__all__ = ["add_parser", "command"]


def command(args: argparse.Namespace) -> int:
    """Run the optimisation of ``args``, write its files, print the best; return 0.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``uwsnake optimize`` options (:func:`add_parser`).

    Returns
    -------
    int
        The exit status: 0 once the result files are written.
    """
    from uwsnake.experiments.budget import check_budget
    from uwsnake.experiments.optimize import optimize_scenario, parse_constraint
    from uwsnake.experiments.optimize_files import write_optimization
    from uwsnake.experiments.scenario import load_scenario
    from uwsnake.experiments.sweep.design import parse_factor
    from uwsnake.experiments.sweep.run import evaluate_points
    from uwsnake.experiments.sweep.writers import format_number

    scenario = load_scenario(args.scenario)
    if args.set:
        scenario = scenario.with_overrides(list(args.set))
    if not args.vary:
        raise ValueError("optimize: give the keys with --vary KEY=uniform(lo,hi) (or loguniform)")
    factors = tuple(parse_factor(text) for text in args.vary)
    constraints = tuple(parse_constraint(text) for text in args.constraint or ())
    check_budget(scenario, **budget_limits(args))
    out = Path(args.out) if args.out else Path("results") / f"optimize-{scenario['name']}"

    def progress(entry: dict) -> None:
        keys = ", ".join(f"{f.key}={format_number(entry[f.key])}" for f in factors)
        state = "" if entry["feasible"] else " (infeasible)"
        print(
            f"generation {entry['generation']:3d}: {args.minimize} "
            f"{format_number(entry['best'])}{state} at {keys} ({entry['evaluations']} runs)"
        )

    result = optimize_scenario(
        scenario,
        factors,
        minimize=args.minimize,
        constraints=constraints,
        seed=args.seed,
        population=args.population,
        generations=args.generations,
        out_dir=out,
        fresh=args.fresh,
        workers=args.workers,
        scheduler=args.scheduler,
        connect_timeout=args.connect_timeout,
        progress=progress,
    )
    baseline = evaluate_points(scenario, [{}], workers=1)[0]
    write_optimization(
        result,
        out,
        scenario=scenario,
        minimize=args.minimize,
        constraints=constraints,
        baseline=baseline,
        plots=not args.no_plots,
    )
    best = ", ".join(f"{key}={format_number(value)}" for key, value in result.best.items())
    print(
        f"best {args.minimize} {format_number(result.best_metrics[args.minimize])} at {best}"
        f"{'' if result.feasible else ' (violates a constraint)'}; the scenario as given: "
        f"{format_number(baseline[args.minimize])} ({result.evaluations} runs, "
        f"{result.resumed} from the journal)"
    )
    print(f"results written to {out.resolve()}")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``optimize`` subcommand to ``subparsers`` (of :func:`uwsnake.cli.build_parser`).

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What :meth:`argparse.ArgumentParser.add_subparsers` returned (in
        :func:`uwsnake.cli.build_parser`).

    Returns
    -------
    argparse.ArgumentParser
        The ``optimize`` parser; its ``func`` default is :func:`command`.
    """
    parser = subparsers.add_parser(
        "optimize",
        help="minimise a metric over scenario keys (differential evolution)",
        description="Minimise a run metric over the --vary keys with scipy's differential "
        "evolution, a population at a time through the batch engine; seeded and resumable.",
    )
    parser.add_argument("scenario", help="built-in scenario name or path to a .toml file")
    parser.add_argument(
        "--vary",
        action="append",
        metavar="KEY=SPEC",
        help="a key and its bounds: uniform(lo,hi) or loguniform(lo,hi)",
    )
    parser.add_argument("--minimize", required=True, metavar="METRIC", help="the objective")
    parser.add_argument(
        "--constraint",
        action="append",
        metavar="METRIC>=VALUE",
        help="e.g. mean_forward_speed>=0.1",
    )
    parser.add_argument("--seed", type=int, default=0, help="the evolution's seed (default 0)")
    parser.add_argument("--population", type=int, default=8, help="population per key (default 8)")
    parser.add_argument(
        "--generations", type=int, default=20, help="most generations (default 20)"
    )
    parser.add_argument("--out", help="results directory (default results/optimize-<name>)")
    parser.add_argument("--fresh", action="store_true", help="discard the journal in --out")
    parser.add_argument("--no-plots", action="store_true", help="skip convergence.png")
    add_parallel_options(parser)
    add_budget_options(parser)
    parser.set_defaults(func=command)
    return parser
