"""Command-line options shared by the subcommands that run many simulations in parallel."""

from __future__ import annotations

import argparse

from uwsnake.experiments.budget import DEFAULT_MAX_TIME, MEMORY_ENV, TIME_ENV, resolve_limits
from uwsnake.experiments.parallel import DEFAULT_CONNECT_TIMEOUT, check_connect_timeout

__all__ = ["add_budget_options", "add_parallel_options", "budget_limits"]


def add_budget_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--max-memory`` and ``--max-time`` (:mod:`uwsnake.experiments.budget`) to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The parser of a subcommand that runs simulations.
    """
    parser.add_argument(
        "--max-memory",
        metavar="SIZE",
        help=f"refuse a run estimated to need more memory (512M, 8G, none; default ${MEMORY_ENV} "
        "or half the physical memory)",
    )
    parser.add_argument(
        "--max-time",
        metavar="SECONDS",
        help=f"refuse a run estimated to take longer (none: no limit; default ${TIME_ENV} or "
        f"{DEFAULT_MAX_TIME:g})",
    )


def budget_limits(args: argparse.Namespace) -> dict:
    """The keywords ``memory_bytes``, ``seconds`` of ``check_budget`` from ``args``.

    Raises
    ------
    ValueError
        Naming the option (or environment variable) whose value is not a size or a time.
    """
    return resolve_limits(args.max_memory, args.max_time)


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
        type=_connect_timeout,
        default=DEFAULT_CONNECT_TIMEOUT,
        metavar="SECONDS",
        help=f"wait this long for the scheduler (default {DEFAULT_CONNECT_TIMEOUT:g})",
    )
    parser.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key")


def _connect_timeout(text: str) -> float:
    """``--connect-timeout``'s value, validated (argparse reports the error, exit status 2)."""
    try:
        return check_connect_timeout(float(text))
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def load_scenario_args(args: argparse.Namespace):
    """The scenario of ``args.scenario`` with ``--set`` (and ``--seed``) applied."""
    from uwsnake.experiments.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    overrides = list(args.set or [])
    if getattr(args, "seed", None) is not None:
        overrides.append(f"seed={args.seed}")
    return scenario.with_overrides(overrides) if overrides else scenario
