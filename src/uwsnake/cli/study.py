"""``uwsnake study SCENARIO --vary KEY=SPEC ...``, or a preset ``uwsnake study KIND SCENARIO``.

With ``--vary`` (or a scenario file's ``[sweep]`` table) the study is a sweep of those keys
(the batch engine, the journal, resume, Dask) and plots every metric against each key
(:mod:`uwsnake.experiments.key_study`). The presets, sweeps of their keys on the same engine
(:mod:`uwsnake.experiments.presets`): ``sample-time`` (error against the sample time),
``filter-bandwidth`` and ``input-gain`` (the L1 filters' time scale and the actuators'
efficiency, docs/l1-margins.md).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from uwsnake.cli._common import (
    add_budget_options,
    add_parallel_options,
    budget_limits,
    load_scenario_args,
)
from uwsnake.cli._design import add_design_options, design_budget, design_from_args, sweep_seed

__all__ = ["PRESETS", "add_parser", "command"]

#: The preset studies, ``uwsnake study KIND SCENARIO``.
PRESETS = ("sample-time", "filter-bandwidth", "input-gain")


def _engine(args: argparse.Namespace) -> dict:
    """The sweep engine's options of a study: its journal in ``args.out``, the workers."""
    return {
        "out_dir": args.out,
        "workers": args.workers,
        "scheduler": args.scheduler,
        "connect_timeout": args.connect_timeout,
        "resume": True if args.resume else None,
        "fresh": args.fresh,
    }


def _sample_time(args: argparse.Namespace, scenario) -> tuple:
    from uwsnake.experiments.studies import sample_time_study

    print(f"{'law':6s} {'T [s]':>8s} {'max|y-y_id| [rad]':>18s} {'rms u-u_id [N m]':>17s}")

    def report(row):
        print(
            f"{row['law']:6s} {row['sample_time']:8.4g} {row['max_y_minus_y_id']:18.4g} "
            f"{row['rms_u_minus_u_id']:17.4g}" + ("  diverged" if row["diverged"] else "")
        )

    kwargs = {"sample_times": args.periods} if args.periods else {}
    rows = sample_time_study(scenario, progress=report, engine=_engine(args), **kwargs)
    return rows, "tracking error against the sample time", {}


def _margins(args: argparse.Namespace, scenario) -> tuple:
    from uwsnake.experiments import margin_studies as studies

    bandwidth = args.kind == "filter-bandwidth"
    variable = "scale" if bandwidth else "efficiency"
    print(f"{variable:>10s} {'rms error [rad]':>16s} {'delay margin [s]':>17s} gain limits")

    def report(row):
        print(
            f"{row[variable]:10.4g} {row['rms_tracking_error']:16.4g} {row['delay_margin']:17.4g}"
            f" {row['gain_lower']:7.3g} {row['gain_upper']:8.3g}"
            + ("  diverged" if row["diverged"] else "")
        )

    values = {"scales" if bandwidth else "efficiencies": args.values} if args.values else {}
    if bandwidth:
        rows = studies.filter_bandwidth_study(
            scenario, progress=report, engine=_engine(args), **values
        )
        x, label, what = "bandwidth", "C1 bandwidth (-3 dB) [rad/s]", "the filter bandwidth"
    else:
        rows = studies.input_gain_study(
            scenario, joint=args.joint, progress=report, engine=_engine(args), **values
        )
        where = "all joints" if args.joint is None else f"joint {args.joint}"
        x, label, what = "efficiency", f"actuator efficiency ({where}) [-]", "the input gain"
    title = f"{scenario['name']}: error and margins against {what}"
    columns = [variable, *(["bandwidth"] if bandwidth else []), *studies.MARGIN_COLUMNS]
    figure = studies.margin_figure(rows, x, label=label, title=title)
    return rows, title, {"columns": columns, "figure": figure}


def _check_budget(args: argparse.Namespace, scenario) -> None:
    """Refuse the study before its first run if one of its runs exceeds the budget."""
    from uwsnake.experiments.budget import check_budget
    from uwsnake.experiments.studies import SAMPLE_TIMES

    periods = (args.periods or SAMPLE_TIMES) if args.kind == "sample-time" else (None,)
    limits = budget_limits(args)
    for period in periods:  # the filter and gain studies keep the scenario's sample time
        run = scenario if period is None else scenario.with_overrides({"sample_time": period})
        check_budget(run, **limits)


def _interrupted(error: Exception) -> int:
    """Report a study's interrupted sweep; its exit status (130 for Ctrl-C, else 1)."""
    print(f"error: {error}", file=sys.stderr)
    return 130 if isinstance(error.__cause__, KeyboardInterrupt) else 1


def _key_study(args: argparse.Namespace) -> int:
    """The study of ``--vary``: a sweep, then every metric against each key."""
    from uwsnake.experiments.budget import check_samples
    from uwsnake.experiments.key_study import study_figure, study_lines
    from uwsnake.experiments.scenario import load_scenario
    from uwsnake.experiments.sweep import SweepInterrupted, run_sweep
    from uwsnake.experiments.sweep.run import key_columns
    from uwsnake.io import atomic_write
    from uwsnake.plots.figures import save_figure

    scenario = load_scenario(args.scenario)
    if args.set:
        scenario = scenario.with_overrides(list(args.set))
    design = design_from_args(args, args.scenario)
    if design is None:
        raise ValueError(
            f"study {args.scenario!r}: give --vary KEY=SPEC (or a [sweep] table), or a preset "
            f"KIND first: {list(PRESETS)}"
        )
    limits, seed = budget_limits(args), sweep_seed(args, args.scenario)
    estimate = design_budget(scenario, design, seed=seed, copies=1, limits=limits)
    check_samples(design.size, estimate, **limits)
    out = Path(args.out) if args.out else Path("results") / f"study-{scenario['name']}"
    try:
        args.out = out
        result = run_sweep(scenario, design=design, seed=seed, plots=False, **_engine(args))
    except SweepInterrupted as error:
        return _interrupted(error)
    first = design.points(0)[0]
    keys = [next(iter(key_columns(key, first[key]))) for key in design.keys()]
    title = f"{scenario['name']}: {design.size} samples"
    save_figure(study_figure(result.rows, keys, title=title), out / "study.png")
    with atomic_write(out / "study.md") as handle:
        handle.write("\n".join([f"# Study of {title}", "", *study_lines(result.rows, keys)]))
    print(f"study of {', '.join(keys)}: {design.size} samples; results written to {out.resolve()}")
    return 0


def command(args: argparse.Namespace) -> int:
    """Run the study of ``args`` and write its tables and figure; return 0.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``uwsnake study`` options (:func:`add_parser`).

    Returns
    -------
    int
        The exit status: 0 once the tables and figure are written.
    """
    from uwsnake.experiments.studies import write_study
    from uwsnake.experiments.sweep import SweepInterrupted

    if len(args.target) == 1:
        args.scenario = args.target[0]
        return _key_study(args)
    if len(args.target) != 2 or args.target[0] not in PRESETS:
        raise ValueError(
            f"study: {args.target[0]!r} is not a preset; valid: {list(PRESETS)} (study KIND "
            "SCENARIO), or study SCENARIO --vary KEY=SPEC"
        )
    args.kind, args.scenario = args.target
    if args.vary or args.seed is not None:
        raise ValueError(f"study {args.kind}: --vary and --seed are for studies without a preset")
    scenario = load_scenario_args(args)
    _check_budget(args, scenario)
    out = Path(args.out) if args.out else Path("results") / f"study-{args.kind}-{scenario['name']}"
    args.out = out
    run = _sample_time if args.kind == "sample-time" else _margins
    try:
        rows, title, extra = run(args, scenario)
    except SweepInterrupted as error:
        return _interrupted(error)
    if args.kind == "sample-time":
        title = f"{scenario['name']}: {title}"
    print(f"results written to {write_study(rows, out, title=title, **extra).resolve()}")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``study SCENARIO --vary KEY=SPEC ...`` and ``study KIND SCENARIO [options]``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What :meth:`argparse.ArgumentParser.add_subparsers` returned (in
        :func:`uwsnake.cli.build_parser`).

    Returns
    -------
    argparse.ArgumentParser
        The ``study`` parser; its ``func`` default is :func:`command`.
    """
    study = subparsers.add_parser(
        "study",
        description="A parameter study: every metric against each --vary key, or a preset "
        f"({', '.join(PRESETS)}) of an L1 scenario.",
    )
    study.add_argument(
        "target",
        nargs="+",
        metavar="[KIND] SCENARIO",
        help="a scenario (with --vary), or a preset KIND and an L1 scenario (controller l1 or "
        "l1_tracking, e.g. --set controller=l1_tracking)",
    )
    study.add_argument("--out", help="results directory")
    add_design_options(study, sensitivity=False)
    study.add_argument("--samples", type=int, help="draws of the --vary distributions")
    study.add_argument("--seed", type=int, help="the design's seed (default 0)")
    study.add_argument("--periods", type=float, nargs="+", help="sample times [s]")
    study.add_argument(
        "--values",
        type=float,
        nargs="+",
        help="filter time scales (filter-bandwidth) or actuator efficiencies (input-gain)",
    )
    study.add_argument("--joint", type=int, help="input-gain: weaken only this joint (1 = tail)")
    add_parallel_options(study)
    add_budget_options(study)
    study.add_argument(
        "--resume", action="store_true", help="complete the study journalled in --out"
    )
    study.add_argument("--fresh", action="store_true", help="discard a journal in --out")
    study.set_defaults(func=command)
    return study
