"""``uwsnake sweep``: a Monte Carlo robustness sweep of a scenario."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from uwsnake.cli._common import add_budget_options, add_parallel_options, budget_limits
from uwsnake.cli._design import add_design_options, design_budget, design_from_args, sweep_seed
from uwsnake.experiments.budget import check_samples, fitting_batch
from uwsnake.experiments.parallel import check_workers
from uwsnake.experiments.scenario import load_scenario
from uwsnake.experiments.sweep import (
    METRIC_UNITS,
    Distribution,
    SweepInterrupted,
    run_sweep,
)
from uwsnake.experiments.sweep.run import DEFAULT_BATCH_SIZE
from uwsnake.experiments.sweep.writers import format_number
from uwsnake.progress import progress_bar, wants_progress

__all__ = ["add_parser", "command"]


def command(args: argparse.Namespace) -> int:
    """Run the sweep ``args`` describe, print its summary; return the exit status.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``uwsnake sweep`` options (:func:`add_parser`).

    Returns
    -------
    int
        The exit status: 0 once the sweep is written, 1 if it stopped on an error,
        130 if interrupted.
    """
    scenario = load_scenario(args.scenario)
    if args.set:
        scenario = scenario.with_overrides(list(args.set))
    design = design_from_args(args, args.scenario)
    if design is None and args.samples is None:
        raise ValueError("--samples N is needed (or --vary KEY=SPEC, or a [sweep] table)")
    if design is not None:
        args.samples = design.size
    if args.samples < 1:
        raise ValueError(f"--samples {args.samples} must be >= 1")
    # every sample has the scenario's sizes; a worker holds one batch of them at once (the
    # batches are balanced over the workers), as many as the memory budget allows
    workers = 1 if args.scheduler else min(check_workers(args.workers), args.samples)
    limits = budget_limits(args)
    seed = sweep_seed(args, args.scenario)
    estimate = design_budget(scenario, design, seed=seed, copies=workers, limits=limits)
    most = min(DEFAULT_BATCH_SIZE, -(-args.samples // workers))
    batch = fitting_batch(estimate, most, workers=workers, memory_bytes=limits["memory_bytes"])
    check_samples(args.samples, estimate, workers=workers, **limits)  # before they are drawn
    out = Path(args.out) if args.out else Path("results") / f"sweep-{scenario['name']}"
    distribution = None
    if design is None:
        distribution = Distribution(
            drag_sigma=args.drag_sigma,
            added_mass_sigma=args.added_mass_sigma,
            current_speed=args.current_speed,
        )
    # a bar on a terminal only (tqdm not even imported otherwise), made at the first sample:
    # its monitor thread would keep workers from forking
    bars: list = []

    def progress(row: dict, done: int, total: int) -> None:
        if not bars:
            bars.append(progress_bar(total, unit="sample", show=True))
        bars[0].n = done
        bars[0].refresh()

    try:
        try:
            result = run_sweep(
                scenario,
                args.samples,
                seed=seed,
                distribution=distribution,
                design=design,
                out_dir=out,
                workers=args.workers,
                scheduler=args.scheduler,
                resume=True if args.resume else None,
                fresh=args.fresh,
                plots=not args.no_plots,
                on_sample=progress if wants_progress(None, args.samples, threshold=1) else None,
                connect_timeout=args.connect_timeout,
                batch_size=batch,
            )
        finally:  # before any message, so that it does not land on the bar's line
            for bar in bars:
                bar.close()
    except SweepInterrupted as error:
        print(f"error: {error}", file=sys.stderr)
        return 130 if isinstance(error.__cause__, KeyboardInterrupt) else 1
    summary = result.summary
    print(
        f"sweep of {scenario['name']!r}: {summary['samples']} samples "
        f"({result.resumed} from the journal), diverged {summary['diverged_fraction']:.1%}"
    )
    for name, stats in summary["metrics"].items():
        p5, p50, p95 = (format_number(stats[p]) for p in ("p5", "p50", "p95"))
        print(f"  {name:24s} p5 {p5:>10s}  p50 {p50:>10s}  p95 {p95:>10s} [{METRIC_UNITS[name]}]")
    print(f"results written to {out.resolve()}")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand to ``subparsers`` (of :func:`uwsnake.cli.build_parser`).

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What :meth:`argparse.ArgumentParser.add_subparsers` returned (in
        :func:`uwsnake.cli.build_parser`).

    Returns
    -------
    argparse.ArgumentParser
        The ``sweep`` parser; its ``func`` default is :func:`command`.
    """
    sweep = subparsers.add_parser(
        "sweep",
        help="Monte Carlo robustness sweep of a scenario",
        description="Run N perturbed copies of a scenario (by default plant drag and added "
        "mass log-normal, sigma 0.1, run seed drawn per sample; with --vary only the listed "
        "keys) and report the metrics' spread.",
    )
    sweep.add_argument("scenario", help="built-in scenario name or path to a .toml file")
    sweep.add_argument(
        "--samples", type=int, help="number of samples N (draws of the --vary distributions)"
    )
    sweep.add_argument("--seed", type=int, help="the sweep's seed (default 0)")
    add_design_options(sweep)
    sweep.add_argument("--out", help="results directory (default results/sweep-<name>)")
    add_parallel_options(sweep)
    add_budget_options(sweep)
    sweep.add_argument(
        "--resume", action="store_true", help="complete the sweep journalled in --out"
    )
    sweep.add_argument("--fresh", action="store_true", help="discard a journal in --out")
    sweep.add_argument("--no-plots", action="store_true", help="skip sweep.png")
    sweep.add_argument(
        "--drag-sigma", type=float, default=0.1, help="log-sd of the drag factor (no --vary)"
    )
    sweep.add_argument(
        "--added-mass-sigma", type=float, default=0.1, help="log-sd of the added-mass factor"
    )
    sweep.add_argument(
        "--current-speed", type=float, default=0.0, help="largest random current [m/s]"
    )
    sweep.set_defaults(func=command)
    return sweep
