"""``uwsnake export RUN_DIR --format mcap|mat``: a run directory as MCAP or a MATLAB file."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from uwsnake.io.load import load_run

__all__ = ["FORMATS", "add_parser", "command"]

#: Format name to file suffix (also the default output RUN_DIR/timeseries.<suffix>).
FORMATS = {"mcap": ".mcap", "mat": ".mat"}


def _format(args: argparse.Namespace) -> str:
    valid = ", ".join(FORMATS)
    if args.format is not None:
        if args.format not in FORMATS:
            raise ValueError(f"--format={args.format!r} is not a known format; valid: {valid}")
        return args.format
    if args.out is not None:
        suffix = Path(args.out).suffix.lower()
        for name, known in FORMATS.items():
            if suffix == known:
                return name
    raise ValueError(
        f"give --format (valid: {valid}) or an --out file ending in "
        f"{' or '.join(FORMATS.values())}"
    )


def command(args: argparse.Namespace) -> int:
    """Export the run directory ``args.run_dir``; return the exit status.

    Errors (not a run directory, an unknown format, an output that cannot be written, the
    ``mcap`` package missing) print one line on stderr and return 2.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``uwsnake export`` options (:func:`add_parser`).

    Returns
    -------
    int
        The exit status: 0 once the file is written, 2 on an error above.
    """
    fmt = _format(args)
    run_dir = Path(args.run_dir)
    out = Path(args.out) if args.out else run_dir / f"timeseries{FORMATS[fmt]}"
    result = load_run(run_dir)  # RunDirectoryError (a ValueError) names the file
    try:
        if fmt == "mcap":
            from uwsnake.io.mcap import write_mcap

            path = write_mcap(result, out, start_time_ns=args.start_time_ns)
        else:
            from uwsnake.io.mat import write_mat

            path = write_mat(result, out)
    except ImportError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"{fmt} written to {path.resolve()}")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``export RUN_DIR [--format mcap|mat] [--out FILE] [--start-time-ns NS]``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What :meth:`argparse.ArgumentParser.add_subparsers` returned (in
        :func:`uwsnake.cli.build_parser`).

    Returns
    -------
    argparse.ArgumentParser
        The new subcommand's parser; its ``func`` default is :func:`command` (errors are
        raised as ValueError, which ``uwsnake``'s ``main`` reports).
    """
    parser = subparsers.add_parser(
        "export",
        help="write a run directory as MCAP (Foxglove, PlotJuggler) or a MATLAB .mat file",
    )
    parser.add_argument("run_dir", metavar="RUN_DIR", help="run directory (uwsnake run --out)")
    parser.add_argument(
        "--format",
        metavar="FORMAT",
        help=f"one of {', '.join(FORMATS)} (default: from the --out suffix)",
    )
    parser.add_argument(
        "--out", metavar="FILE", help="output file (default RUN_DIR/timeseries.mcap or .mat)"
    )
    parser.add_argument(
        "--start-time-ns",
        type=int,
        default=0,
        metavar="NS",
        help="MCAP log time of run time 0 [ns since the Unix epoch] (default 0)",
    )
    parser.set_defaults(func=command)
    return parser
