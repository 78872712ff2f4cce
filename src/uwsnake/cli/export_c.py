"""``uwsnake export-c SCENARIO --out DIR``: a scenario's controller as C99 (docs/hardware.md)."""

from __future__ import annotations

import argparse
import contextlib
import os

from uwsnake.experiments import CONTROLLERS, ScenarioError, load_scenario, setup_run
from uwsnake.export import (
    EXPORTABLE,
    HEADER_NAME,
    SOURCE_NAME,
    c_controller_sources,
    exportable,
)
from uwsnake.io import atomic_write, ensure_directory

__all__ = ["add_parser", "command"]


def _exportable_names(scenario) -> list[str]:
    """The registered controllers that :mod:`uwsnake.export` can export, built on ``scenario``."""
    names = []
    for name in CONTROLLERS:
        try:
            controller = setup_run(scenario.with_overrides({"controller": name})).controller
        except (ScenarioError, ValueError):
            continue  # this scenario cannot build it
        if exportable(controller):
            names.append(name)
    return names


def command(args: argparse.Namespace) -> int:
    """Write the scenario's controller as C into ``args.out``; return the exit status.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``uwsnake export-c`` options (:func:`add_parser`).

    Returns
    -------
    int
        The exit status: 0 once the C files are written.
    """
    scenario = load_scenario(args.scenario)
    if args.set:
        scenario = scenario.with_overrides(list(args.set))
    setup = setup_run(scenario)
    controller, name = setup.controller, scenario.controller
    if not exportable(controller):
        raise ValueError(
            f"controller {name!r} ({type(controller).__name__}) of scenario {scenario.name!r} "
            f"has no C export (exportable: {EXPORTABLE}); exportable controllers: "
            f"{', '.join(_exportable_names(scenario))}"
        )
    title = f"scenario {scenario.name!r}, controller {name!r}"
    sources = c_controller_sources(controller, n_links=setup.model.n_links, title=title)
    created = not os.path.lexists(args.out)
    out = ensure_directory(args.out)
    try:  # both files or neither: each renamed into place only once both are written
        with contextlib.ExitStack() as files:
            for file_name, text in ((HEADER_NAME, sources.header), (SOURCE_NAME, sources.source)):
                files.enter_context(atomic_write(out / file_name)).write(text)
    except BaseException:
        if created:  # a failed write leaves no empty directory behind
            with contextlib.suppress(OSError):
                out.rmdir()
        raise
    summary = sources.summary
    print(
        f"{name} ({summary.controller}) of scenario {scenario.name!r}: n = {summary.n_links}, "
        f"T = {controller.sample_time:g} s, {summary.controller_states} states, step matrix "
        f"{summary.step_shape[0]} x {summary.step_shape[1]} with {summary.step_nonzeros} "
        f"non-zeros; {summary.flops_per_step} flops per step, {summary.table_bytes} bytes of "
        f"tables, {summary.struct_bytes} bytes of state"
    )
    print(f"written {(out / HEADER_NAME).resolve()} and {SOURCE_NAME}")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``export-c SCENARIO --out DIR [--set KEY=VALUE ...]`` to ``subparsers``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommand collection of the ``uwsnake`` parser.

    Returns
    -------
    argparse.ArgumentParser
        The ``export-c`` parser, which calls :func:`command`; a controller without a C export
        or an unwritable ``--out`` raises ValueError, reported by ``uwsnake``'s ``main``
        (exit 2).
    """
    parser = subparsers.add_parser(
        "export-c",
        help="write a scenario's controller as dependency-free C99 (header + source)",
    )
    parser.add_argument("scenario", help="built-in scenario name or path to a .toml file")
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key")
    parser.set_defaults(func=command)
    return parser
