"""``uwsnake identify --plan --base ROBOT --out DIR``: which runs to log (D-optimal).

The candidates (a default grid or ``--candidates``) are simulated on the design robot and
ranked by the information their logs would carry about each coefficient; the plan is the
fewest runs under which every coefficient is identifiable at ``--threshold``
(:mod:`uwsnake.identification.plan`, docs/identification.md).
"""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path

from uwsnake.cli.identify_inputs import coefficient_names, noise_levels
from uwsnake.experiments import load_scenario
from uwsnake.experiments.assembly import robot_params
from uwsnake.identification.plan import DEFAULT_CANDIDATES, Candidate, plan_experiment
from uwsnake.io.files import ensure_directory, write_json

__all__ = ["add_plan_arguments", "parse_candidates", "plan_command"]

_FIELDS = ("amplitude", "frequency", "offset", "duration")


def parse_candidates(text: str | None) -> tuple[Candidate, ...]:
    """``--candidates``: a TOML file of ``[[candidate]]`` tables, or ``A,omega,gamma,T;...``.

    Parameters
    ----------
    text : str or None
        None: :data:`~uwsnake.identification.plan.DEFAULT_CANDIDATES`.

    Returns
    -------
    tuple of Candidate
        The candidate runs, in the order given.

    Raises
    ------
    ValueError
        An unreadable file or a malformed candidate, one line naming it.
    """
    if text is None:
        return DEFAULT_CANDIDATES
    if text.endswith(".toml"):
        try:
            data = tomllib.loads(Path(text).read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
            raise ValueError(f"--candidates {text}: not a readable TOML file ({error})") from None
        rows = data.get("candidate")
        if not isinstance(rows, list) or not rows:
            raise ValueError(
                f"--candidates {text}: no [[candidate]] tables; valid: tables with "
                f"{', '.join(_FIELDS)}"
            )
        out = []
        for k, row in enumerate(rows):
            missing = [name for name in _FIELDS if name not in row]
            if missing:
                raise ValueError(f"--candidates {text}: candidate {k + 1} lacks {missing}")
            out.append(Candidate(*(float(row[name]) for name in _FIELDS)))
        return tuple(out)
    out = []
    for part in filter(None, (p.strip() for p in text.split(";"))):
        values = part.split(",")
        try:
            numbers = [float(v) for v in values]
        except ValueError:
            numbers = []
        if len(numbers) != 4:
            raise ValueError(
                f"--candidates {part!r}; valid: amplitude [rad], frequency [rad/s], offset "
                "[rad], duration [s] as four numbers, candidates separated by ';'"
            )
        out.append(Candidate(*numbers))
    if not out:
        raise ValueError(f"--candidates {text!r} names no candidate")
    return tuple(out)


def _width(value: float) -> str:
    return "unbounded" if value == float("inf") else f"{100 * value:.2f} %"


def plan_command(args: argparse.Namespace) -> int:
    """Plan the experiment ``args`` describe, print it and write ``plan.json``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``uwsnake identify --plan`` options (``base``, ``fit``, ``candidates``,
        ``window``, the noise levels, ``threshold``, ``max_runs``, ``out``).

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    ValueError
        Bad input (DATA given, ``--base`` missing, bad candidates), one line naming it.
    """
    if args.data:
        raise ValueError(
            f"--plan takes no DATA (got {args.data[0]!r}); it plans the runs to log for "
            "--base ROBOT"
        )
    if not args.base:
        raise ValueError("--plan needs --base ROBOT: the design robot the runs are planned for")
    scenario = load_scenario(args.base)
    design = robot_params(scenario)
    names = coefficient_names(args.fit)
    candidates = parse_candidates(args.candidates)
    plan = plan_experiment(
        design,
        candidates,
        coefficients=names,
        window=args.window,
        noise=noise_levels(args),
        threshold=args.threshold,
        max_runs=args.max_runs,
        sample_time=scenario.sample_time,
    )
    print(
        f"{len(candidates)} candidate runs (lateral undulation under joint PD) on the robot "
        f"of {args.base}, ranked by log det of their information:"
    )
    shown = names[:8]
    print(f"  {'log det':>8s}  {'candidate':44s} " + " ".join(f"{n:>9s}" for n in shown))
    for info in plan.ranked:
        widths = " ".join(f"{_width(info.half_widths[n]):>9s}" for n in shown)
        print(f"  {info.log_det:8.1f}  {info.candidate.label:44s} {widths}")
    print(
        f"plan (95 % relative half-widths after each run; threshold {100 * plan.threshold:g} %):"
    )
    for k, (run, widths) in enumerate(zip(plan.runs, plan.predicted, strict=True), start=1):
        row = " ".join(f"{_width(widths[n]):>9s}" for n in shown)
        print(f"  run {k}: {run.label:44s} {row}")
    if plan.complete:
        print(f"every coefficient identifiable after {len(plan.runs)} run(s)")
    else:
        left = [n for n, w in plan.predicted[-1].items() if w > plan.threshold]
        print(
            f"not every coefficient identifiable within --max-runs {args.max_runs}: "
            f"{', '.join(left)} stay above the threshold (longer runs or other candidates)"
        )
    out = ensure_directory(args.out)
    record = {
        "base": args.base,
        "threshold": plan.threshold,
        "coefficients": list(plan.names),
        "complete": plan.complete,
        "runs": [
            {name: getattr(run, name) for name in _FIELDS} | {"predicted_half_widths": widths}
            for run, widths in zip(plan.runs, plan.predicted, strict=True)
        ],
        "candidates": [
            {name: getattr(info.candidate, name) for name in _FIELDS}
            | {"log_det": info.log_det, "half_widths": info.half_widths}
            for info in plan.ranked
        ],
    }
    write_json(out / "plan.json", record)
    print(f"plan written to {(out / 'plan.json').resolve()}")
    return 0


def add_plan_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--plan``, ``--candidates`` and ``--max-runs`` to the identify parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The ``identify`` subcommand's parser.
    """
    parser.add_argument(
        "--plan",
        action="store_true",
        help="plan the experiment instead: rank candidate gaits by their information and "
        "propose the fewest runs making every coefficient identifiable (needs --base)",
    )
    parser.add_argument(
        "--candidates",
        metavar="SPEC",
        help="--plan: a TOML file of [[candidate]] tables (amplitude, frequency, offset, "
        "duration) or 'A,omega,gamma,T;...' (default: a grid of 12 gaits of 10 s)",
    )
    parser.add_argument(
        "--max-runs", type=int, default=8, metavar="N", help="--plan: most runs (default 8)"
    )
