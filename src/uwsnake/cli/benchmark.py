"""``uwsnake benchmark``: every joint controller on every tracking case."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from uwsnake.cli._common import add_budget_options, add_parallel_options, budget_limits
from uwsnake.experiments.benchmark import CASES, benchmark_scenario, run_benchmark, write_benchmark
from uwsnake.experiments.budget import check_budget
from uwsnake.experiments.parallel import check_workers
from uwsnake.experiments.registry import JOINT_CONTROLLERS
from uwsnake.io import ensure_directory

__all__ = ["add_parser", "command"]


def command(args: argparse.Namespace) -> int:
    """Run the benchmark ``args`` describe, printing each run; return the exit status.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``uwsnake benchmark`` options (:func:`add_parser`).

    Returns
    -------
    int
        The exit status: 0 once every run is written, 130 if interrupted (Ctrl-C).
    """
    out = Path(args.out) if args.out else Path("results") / "benchmark"
    controllers = args.controllers or list(JOINT_CONTROLLERS)
    cases = args.cases or list(CASES)
    total = len(controllers) * len(cases)
    limits = budget_limits(args)
    workers = 1 if args.scheduler else min(check_workers(args.workers), total)
    for case in cases:  # every run within the budget, before the first starts
        for controller in controllers:
            scenario = benchmark_scenario(
                case, controller, duration=args.duration, overrides=args.set
            )
            check_budget(scenario, copies=workers, **limits)
    ensure_directory(out)  # fail before the runs, not after
    done = []

    def progress(row: dict) -> None:
        done.append(row)
        status = (
            "diverged" if row["diverged"] else f"rms error {row['rms_tracking_error']:.4g} rad"
        )
        print(f"[{len(done):3d}/{total}] {row['controller']:>14s} on {row['case']:18s} {status}")

    try:
        rows = run_benchmark(
            controllers,
            cases,
            duration=args.duration,
            overrides=args.set,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=progress,
            connect_timeout=args.connect_timeout,
        )
    except KeyboardInterrupt:
        print(f"interrupted after {len(done)} of {total} runs; nothing written", file=sys.stderr)
        return 130
    write_benchmark(rows, out, duration=args.duration, plots=not args.no_plots)
    print(f"results written to {out.resolve()}")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``benchmark`` subcommand to ``subparsers`` (of :func:`uwsnake.cli.build_parser`).

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What :meth:`argparse.ArgumentParser.add_subparsers` returned (in
        :func:`uwsnake.cli.build_parser`).

    Returns
    -------
    argparse.ArgumentParser
        The ``benchmark`` parser; its ``func`` default is :func:`command`.
    """
    bench = subparsers.add_parser(
        "benchmark",
        help="run every joint controller on every tracking case",
        description="The joint-controller benchmark: " + ", ".join(CASES) + ".",
    )
    bench.add_argument(
        "--controllers", nargs="+", help="default: every registered joint controller"
    )
    bench.add_argument("--cases", nargs="+", choices=list(CASES), help="default: all")
    bench.add_argument("--duration", type=float, default=20.0, help="simulated time [s]")
    bench.add_argument("--out", help="results directory (default results/benchmark)")
    add_parallel_options(bench)
    add_budget_options(bench)
    bench.add_argument("--no-plots", action="store_true", help="skip benchmark.png")
    bench.set_defaults(func=command)
    return bench
