"""``uwsnake report RUN_DIR``: a self-contained HTML report of a run directory."""

from __future__ import annotations

import argparse

from uwsnake.plots.report import write_report

__all__ = ["add_parser", "command"]


def command(args: argparse.Namespace) -> int:
    """Write the report of ``args.run_dir`` (to ``args.out`` if given); return the exit status.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``uwsnake report`` options (:func:`add_parser`).

    Returns
    -------
    int
        The exit status: 0 once the report is written.
    """
    path = write_report(args.run_dir, args.out)
    print(f"report written to {path.resolve()}")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``report RUN_DIR [--out FILE]`` to ``subparsers`` (of :func:`uwsnake.cli.build_parser`).

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommand collection of the ``uwsnake`` parser.

    Returns
    -------
    argparse.ArgumentParser
        The ``report`` parser, which calls :func:`command`; a missing or incomplete run
        directory raises ValueError, reported by ``uwsnake``'s ``main``.
    """
    parser = subparsers.add_parser(
        "report", help="write a self-contained HTML report of a run directory"
    )
    parser.add_argument("run_dir", metavar="RUN_DIR", help="run directory (uwsnake run --out)")
    parser.add_argument("--out", metavar="FILE", help="output file (default RUN_DIR/report.html)")
    parser.set_defaults(func=command)
    return parser
