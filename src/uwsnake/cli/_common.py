"""Command-line options shared by the subcommands that run many simulations in parallel."""

from __future__ import annotations

import argparse

from uwsnake.experiments.parallel import DEFAULT_CONNECT_TIMEOUT

__all__ = ["add_parallel_options"]


def add_parallel_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--workers``, ``--scheduler``, ``--connect-timeout`` and ``--set`` to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser (of ``benchmark`` or ``sweep``).
    """
    parser.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, tcp://host:port")
    parser.add_argument(
        "--connect-timeout",
        type=float,
        default=DEFAULT_CONNECT_TIMEOUT,
        metavar="SECONDS",
        help=f"wait this long for the scheduler (default {DEFAULT_CONNECT_TIMEOUT:g})",
    )
    parser.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key")
