"""``uwsnake list`` and ``uwsnake show SCENARIO``: the built-in scenarios and their keys."""

from __future__ import annotations

import argparse

from uwsnake.cli._common import load_scenario_args

__all__ = ["add_list_parser", "add_show_parser", "list_builtin", "show"]


def list_builtin(args: argparse.Namespace) -> int:
    """Print every built-in scenario with its description; return 0.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``uwsnake list`` options (none are read).

    Returns
    -------
    int
        The exit status, 0.
    """
    from uwsnake.experiments.builtin import builtin_description, builtin_names

    for name in builtin_names():
        print(f"{name:28s} {builtin_description(name)}")
    return 0


def show(args: argparse.Namespace) -> int:
    """Print the scenario with every key resolved (and every valid key); return 0.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``uwsnake show`` options: ``scenario``, ``set`` (``KEY=VALUE`` overrides)
        and ``keys`` (also list every valid key).

    Returns
    -------
    int
        The exit status, 0.
    """
    from uwsnake.experiments import SCHEMA

    scenario = load_scenario_args(args)
    print(f"# {scenario['name']}: {scenario['description']}")
    print(scenario.to_toml(every_section=True))
    if args.keys:
        print("# keys (type, unit, default; range or choices): description")
        for path, key in SCHEMA.items():
            valid = key.bounds() + ([f"one of {list(key.choices)}"] if key.choices else [])
            valid_text = "; " + ", ".join(valid) if valid else ""
            print(f"# {path} ({key.kind}, {key.unit}, {key.default!r}{valid_text}): {key.doc}")
    return 0


def add_list_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``list``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What :meth:`argparse.ArgumentParser.add_subparsers` returned (in
        :func:`uwsnake.cli.build_parser`).

    Returns
    -------
    argparse.ArgumentParser
        The ``list`` parser; its ``func`` default is :func:`list_builtin`.
    """
    listing = subparsers.add_parser("list", description="The built-in scenarios.")
    listing.set_defaults(func=list_builtin)
    return listing


def add_show_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``show SCENARIO [--set K=V ...] [--keys]``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What :meth:`argparse.ArgumentParser.add_subparsers` returned (in
        :func:`uwsnake.cli.build_parser`).

    Returns
    -------
    argparse.ArgumentParser
        The ``show`` parser; its ``func`` default is :func:`show`.
    """
    parser = subparsers.add_parser("show", description="A scenario with every key resolved.")
    parser.add_argument("scenario")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE")
    parser.add_argument("--keys", action="store_true", help="also list every valid key")
    parser.set_defaults(func=show)
    return parser
