"""``uwsnake study sample-time SCENARIO``: tracking error against the sample time."""

from __future__ import annotations

import argparse
from pathlib import Path

from uwsnake.cli._common import load_scenario_args

__all__ = ["add_parser", "command"]


def command(args: argparse.Namespace) -> int:
    """Run the study of ``args`` and write its tables and figure; return 0."""
    from uwsnake.experiments.studies import sample_time_study, write_study

    scenario = load_scenario_args(args)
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


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``study sample-time SCENARIO [--out DIR] [--periods T ...] [--set K=V ...]``."""
    study = subparsers.add_parser("study", description="A parameter study.")
    study.add_argument("kind", choices=["sample-time"], help="which study")
    study.add_argument("scenario", help="an L1 scenario, e.g. paper-case1")
    study.add_argument("--out", help="results directory")
    study.add_argument("--periods", type=float, nargs="+", help="sample times [s]")
    study.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key")
    study.set_defaults(func=command)
    return study
