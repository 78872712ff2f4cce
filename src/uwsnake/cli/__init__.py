"""Command-line interface: ``uwsnake COMMAND`` (``uwsnake --help`` lists them; docs/cli.md).

Each command lives in its own module with ``add_parser(subparsers)``; only the chosen
command's module is imported, so ``uwsnake --help`` and ``uwsnake list`` start in a blink.
"""

from __future__ import annotations

import argparse
import gc
import importlib
import os
import sys

__all__ = ["COMMANDS", "build_parser", "console", "main"]

#: Every command: (module, function adding its parser, one-line help).
COMMANDS = {
    "run": ("uwsnake.cli.run", "add_parser", "run a scenario and write its results directory"),
    "list": ("uwsnake.cli.scenarios", "add_list_parser", "list the built-in scenarios"),
    "show": ("uwsnake.cli.scenarios", "add_show_parser", "print a scenario with every key"),
    "study": ("uwsnake.cli.study", "add_parser", "run a parameter study"),
    "benchmark": ("uwsnake.cli.benchmark", "add_parser", "every joint controller on every case"),
    "sweep": ("uwsnake.cli.sweep", "add_parser", "Monte Carlo sweep of a scenario"),
    "optimize": ("uwsnake.cli.optimize", "add_parser", "minimise a metric over scenario keys"),
    "animate": ("uwsnake.cli.animate", "add_parser", "render a run as MP4 or GIF"),
    "report": ("uwsnake.cli.report", "add_parser", "one self-contained HTML report of a run"),
    "export": ("uwsnake.cli.export", "add_parser", "a run as MCAP or MATLAB .mat"),
    "export-c": ("uwsnake.cli.export_c", "add_parser", "a scenario's controller as C99"),
    "identify": ("uwsnake.cli.identify", "add_parser", "hydrodynamic coefficients from logs"),
}


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of ``uwsnake``; only ``command``'s arguments are loaded (all if None).

    Parameters
    ----------
    command : str or None, optional
        The subcommand whose arguments are loaded; the others are listed by name only.
        Default None: every subcommand's arguments.

    Returns
    -------
    argparse.ArgumentParser
        The ``uwsnake`` parser, one subparser a command.
    """
    parser = argparse.ArgumentParser(
        prog="uwsnake", description="Simulate and control planar underwater snake robots."
    )
    parser.add_argument("--version", action="version", version=f"uwsnake {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, adder, help_text) in COMMANDS.items():
        if command is None or name == command:
            getattr(importlib.import_module(module), adder)(_WithHelp(sub, help_text))
        else:  # listed in `uwsnake --help`, its arguments loaded only when it is chosen
            sub.add_parser(name, help=help_text)
    return parser


def _version() -> str:
    """The installed distribution's version (``uwsnake.__version__``)."""
    import uwsnake

    return uwsnake.__version__


class _WithHelp:
    """The subparsers of ``uwsnake``, giving the command its one-line help from COMMANDS."""

    def __init__(self, subparsers, help_text: str) -> None:
        self.subparsers, self.help_text = subparsers, help_text

    def add_parser(self, name: str, **kwargs) -> argparse.ArgumentParser:
        return self.subparsers.add_parser(name, **{**kwargs, "help": self.help_text})


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status.

    Parameters
    ----------
    argv : list of str or None, optional
        The arguments after ``uwsnake``; default None: ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit status: the command's own, 2 for bad input or a refused write, 130 when
        interrupted (see ``docs/reliability.md``).

    Examples
    --------
    >>> from uwsnake.cli import main
    >>> main(["list"])  # the built-in scenarios, one a line  # doctest: +ELLIPSIS
    heading-step ...
    paper-case1 ...
    0
    >>> main(["run", "no-such-scenario"])  # bad input: one line on stderr, exit status 2
    2
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    chosen = next((word for word in argv if not word.startswith("-")), None)
    parser = build_parser(chosen if chosen in COMMANDS else "")
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except BrokenPipeError:  # `uwsnake list | head`: the reader left, nothing is wrong
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the flush at exit
        return 0
    except (ValueError, RuntimeError) as error:  # ScenarioError is a ValueError
        print(f"error: {error}", file=sys.stderr)
        return 2
    except OSError as error:  # a write the system refused (full disk, file-size limit)
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # a command without its own message: one line, no traceback
        print(f"interrupted: uwsnake {args.command} stopped before it finished", file=sys.stderr)
        return 130


#: Commands whose processes each use one BLAS thread (the worker processes are the
#: parallelism: :mod:`uwsnake.experiments.parallel`, and the figure processes of ``run``,
#: :mod:`uwsnake.plots.render`, on the other core); :func:`console` starts OpenBLAS so.
_ONE_BLAS_THREAD_COMMANDS = frozenset({"sweep", "run"})
#: The variables that choose OpenBLAS's threads (pthreads build); one set is left alone.
_BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")


def _one_blas_thread_for(argv: list[str]) -> None:
    """Start OpenBLAS with one thread in a command of ``_ONE_BLAS_THREAD_COMMANDS``.

    OpenBLAS starts its threads when numpy (and scipy, with its own copy) loads it, and an
    idle thread spins for a while before it sleeps, at its start and after each call (on 2
    cores, 0.4 s of CPU of a 2-sample sweep's 1.3 s). A sweep's processes use one BLAS
    thread each anyway (its workers, and the parent while it runs the tasks itself); a
    run's matrices (a robot's links) are far below the size OpenBLAS splits between
    threads, and its figure processes draw on the other core, where the spinning threads
    of numpy's and scipy's OpenBLAS took about 0.3 s of CPU of paper-case1's run. So here
    none is started: before numpy is imported, unless the environment chooses.

    Parameters
    ----------
    argv : list of str
        The arguments after ``uwsnake`` (the command is the first that is not an option).
    """
    chosen = next((word for word in argv if not word.startswith("-")), None)
    if chosen in _ONE_BLAS_THREAD_COMMANDS and not any(
        name in os.environ for name in _BLAS_THREAD_VARIABLES
    ):
        os.environ["OPENBLAS_NUM_THREADS"] = "1"


def console() -> int:
    """The ``uwsnake`` command: :func:`main`, its process then ending without a final sweep.

    A sweep's or a run's process starts OpenBLAS with one thread
    (``_ONE_BLAS_THREAD_COMMANDS``; not when ``OPENBLAS_NUM_THREADS``, ``GOTO_NUM_THREADS``
    or ``OMP_NUM_THREADS`` is set):
    its processes use one each, and idle OpenBLAS threads spin. The interpreter's last
    garbage collection walks every object left (numba's compiler objects: about 0.1 s); the
    process ends right after, so they go to the permanent generation (:func:`gc.freeze`)
    and are released with it. Files are closed by then (every writer closes and renames its
    file before the command returns).

    Returns
    -------
    int
        The exit status of :func:`main`.
    """
    _one_blas_thread_for(sys.argv[1:])
    status = main()
    gc.freeze()
    return status


if __name__ == "__main__":
    sys.exit(console())
