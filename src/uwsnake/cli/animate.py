"""``uwsnake animate RUN_DIR``: the swimming robot of a run directory as MP4 or GIF."""

from __future__ import annotations

import argparse
from pathlib import Path

from uwsnake.plots.animation import VIEWS, animate_run

__all__ = ["add_parser", "command"]


def command(args: argparse.Namespace) -> int:
    """Render the animation ``args`` describe; return the exit status.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``uwsnake animate`` options (:func:`add_parser`).

    Returns
    -------
    int
        The exit status: 0 once the animation is written.
    """
    out = Path(args.out) if args.out else Path(args.run_dir) / "animation.mp4"
    path = animate_run(
        args.run_dir, out, fps=args.fps, speed=args.speed, trail=args.trail, view=args.view
    )
    print(f"animation written to {path.resolve()}")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``animate RUN_DIR [--out FILE] [--fps N] [--speed X] [--trail S] [--view V]``.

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
        "animate", help="render a run directory's swimming robot to MP4 or GIF"
    )
    parser.add_argument("run_dir", metavar="RUN_DIR", help="run directory (uwsnake run --out)")
    parser.add_argument(
        "--out", metavar="FILE", help="output .mp4 or .gif (default RUN_DIR/animation.mp4)"
    )
    parser.add_argument("--fps", type=float, default=25.0, help="frames per second (default 25)")
    parser.add_argument(
        "--speed", type=float, default=1.0, help="playback speed vs real time (default 1)"
    )
    parser.add_argument(
        "--trail", type=float, default=None, help="CM trail length [s] (default: whole path)"
    )
    parser.add_argument(
        "--view", choices=VIEWS, default="follow", help="axes follow the robot or fit the path"
    )
    parser.set_defaults(func=command)
    return parser
