"""``uwsnake run SCENARIO``: run a scenario and write its run directory (docs/results.md)."""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from pathlib import Path

from uwsnake.cli._common import add_budget_options, budget_limits, load_scenario_args

__all__ = ["add_parser", "command"]


def _mat_file(result) -> dict:
    """``uwsnake run --mat``: timeseries.mat in the run directory (uwsnake.io.mat)."""
    from uwsnake.io.mat import write_mat

    return {"timeseries.mat": lambda path: write_mat(result, path)}


def command(args: argparse.Namespace) -> int:
    """Run the scenario of ``args`` and write its run directory; return the exit status.

    Ctrl-C at any moment before the run directory is written: one line, exit 130, nothing
    written.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``uwsnake run`` options (:func:`add_parser`).

    Returns
    -------
    int
        The exit status: 0 once the run directory is written, 3 if the run diverged,
        130 if interrupted.
    """
    start = time.perf_counter()
    known: dict[str, float] = {}
    try:
        with contextlib.ExitStack() as stack:
            renderer = None
            if not args.no_plots:  # forked first: matplotlib loads while the run's modules do
                from uwsnake.plots.render import FigureRenderer  # matplotlib in its processes

                renderer = stack.enter_context(FigureRenderer(processes=2))
            return _run(args, known, renderer)
    except KeyboardInterrupt as error:
        wall = time.perf_counter() - start
        print(_interrupted(error, known.get("duration"), wall), file=sys.stderr)
        return 130


def _run(args: argparse.Namespace, known: dict, renderer) -> int:
    from uwsnake.experiments import ScenarioError, setup_run
    from uwsnake.experiments.budget import check_budget
    from uwsnake.io.lock import writer_lock
    from uwsnake.io.paths import name_problem
    from uwsnake.io.rundir import check_run_target, open_run_directory

    scenario = load_scenario_args(args)
    known["duration"] = scenario.duration
    if not args.out and (problem := name_problem(scenario["name"])):
        raise ScenarioError(f"name={scenario['name']!r} {problem}")
    out = Path(args.out) if args.out else Path("results") / scenario["name"]
    estimate = check_budget(  # refuse a run that cannot fit, by key
        scenario, **budget_limits(args), stream=True if args.stream else None, out_dir=out
    )
    if estimate.streamed and getattr(args, "mat", False):
        raise ScenarioError(
            f"--mat: the run is recorded on disk ({estimate.rows:.3g} samples), which a MATLAB "
            "file cannot hold; drop --mat (numpy reads the run's timeseries.*.npy files) or "
            "shorten duration"
        )
    target = check_run_target(out, force=args.force)  # fail before a long run, not after
    setup = setup_run(scenario)
    if renderer is not None:  # its figures' empty axes are made while the run runs
        renderer.prepare(joints=setup.nominal.n_links - 1, extra=setup.figures)
    # a second writer of --out is refused, naming this process
    with writer_lock(target, make_parents=True):
        if not estimate.streamed:
            return _simulate_and_write(args, setup, out, None, renderer)
        with open_run_directory(out, force=args.force) as partial:
            return _simulate_and_write(args, setup, out, partial, renderer)


def _simulate_and_write(args, setup, out: Path, partial: Path | None, renderer) -> int:
    """Run ``setup`` (recorded on disk into ``partial`` if given) and write ``out``.

    ``renderer`` (a :class:`~uwsnake.plots.render.FigureRenderer`, or None for no figures)
    draws the figures.
    """
    from uwsnake.experiments import simulate_setup
    from uwsnake.io.rundir import write_run
    from uwsnake.sim import SimulationDiverged
    from uwsnake.sim.recorder import DiskStore

    scenario = setup.scenario
    store = None if partial is None else DiskStore(partial, setup.simulation.n_samples + 1)
    start = time.perf_counter()
    try:
        result = simulate_setup(setup, store=store)
        diverged = None
    except SimulationDiverged as error:
        result, diverged = error.result, error
    finally:
        if store is not None:
            store.close()
    wall = time.perf_counter() - start
    result.metadata["diverged"] = diverged is not None
    extra_metrics = {}
    for metric in setup.metrics:
        extra_metrics.update(metric(result))
    # drawn by the figure processes while the data files are written
    figures = {} if renderer is None else renderer.render_later(result)
    summary = write_run(
        result,
        out,
        scenario=scenario,
        figures=figures,
        extra_metrics=extra_metrics,
        extra_files=_mat_file(result) if getattr(args, "mat", False) else None,
        force=args.force,
        partial=partial,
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


def _interrupted(error: KeyboardInterrupt, duration: float | None, wall: float) -> str:
    # the simulated time where the executor stopped, if it says (attribute ``time``)
    at = getattr(error, "time", None)
    where = f"at t = {at:.4g} s" if at is not None else f"after {wall:.1f} s of wall time"
    run = "" if duration is None else f" of the {duration:g} s run"
    return f"interrupted {where}{run}; no results written"


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``run SCENARIO [--out DIR] [--force] [--seed N] [--set K=V] [--no-plots] ...``.

    The further options: ``--mat``, ``--stream`` and the budget's.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What :meth:`argparse.ArgumentParser.add_subparsers` returned (in
        :func:`uwsnake.cli.build_parser`).

    Returns
    -------
    argparse.ArgumentParser
        The ``run`` parser; its ``func`` default is :func:`command`.
    """
    run = subparsers.add_parser("run", description="Run a scenario and write its run directory.")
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
    run.add_argument(
        "--stream",
        action="store_true",
        help="record the run on disk while it runs (timeseries.*.npy, memory bounded); "
        "default for runs whose recording would take more than 1 GiB of memory",
    )
    add_budget_options(run)
    run.set_defaults(func=command)
    return run
