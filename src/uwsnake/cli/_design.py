"""Command-line options of the commands that vary scenario keys: ``--vary``, ``--design``."""

from __future__ import annotations

import argparse

from uwsnake.experiments.sweep.design import (
    DESIGNS,
    Design,
    factor_from_toml,
    parse_factor,
    sweep_table,
)

__all__ = ["add_design_options", "design_budget", "design_from_args", "sweep_seed"]

#: The keys of a scenario file's ``[sweep]`` table.
SWEEP_TABLE_KEYS = ("vary", "design", "samples", "seed", "sensitivity")


def add_design_options(parser: argparse.ArgumentParser, *, sensitivity: bool = True) -> None:
    """Add ``--vary KEY=SPEC`` (repeatable), ``--design`` (and ``--sensitivity``) to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    sensitivity : bool
        Keyword-only. Add ``--sensitivity``.
    """
    parser.add_argument(
        "--vary",
        action="append",
        metavar="KEY=SPEC",
        help="vary a scenario key: a list a,b,c (full grid) or uniform(lo,hi), "
        "loguniform(lo,hi), normal(mu,sd), lognormal(mu,sd), choice(a,b,...)",
    )
    parser.add_argument(
        "--design",
        choices=DESIGNS,
        help="how the distributions are drawn (default random; from the [sweep] table)",
    )
    if sensitivity:
        parser.add_argument(
            "--sensitivity",
            action="store_true",
            help="Sobol' indices of every metric to each key (needs --design sobol)",
        )


def design_from_args(args: argparse.Namespace, scenario_path: str) -> Design | None:
    """The design of ``--vary``/``--design``/``--samples``, else of the file's ``[sweep]`` table.

    Parameters
    ----------
    args : argparse.Namespace
        With ``vary``, ``design``, ``samples`` (and ``sensitivity``).
    scenario_path : str
        The scenario argument (a file may hold a ``[sweep]`` table).

    Returns
    -------
    Design or None
        None when neither ``--vary`` nor a ``[sweep]`` table gives keys (the default
        perturbations).

    Raises
    ------
    ValueError
        For a bad SPEC, an unknown key, a bad ``[sweep]`` table, or ``--samples`` missing
        for distributions.
    """
    table = sweep_table(scenario_path) or {}
    unknown = sorted(set(table) - set(SWEEP_TABLE_KEYS))
    if unknown:
        raise ValueError(
            f"[sweep] {unknown[0]!r} is not a key of the table; valid: {SWEEP_TABLE_KEYS}"
        )
    if args.vary:
        factors = tuple(parse_factor(text) for text in args.vary)
    elif isinstance(table.get("vary"), dict) and table["vary"]:
        factors = tuple(factor_from_toml(key, value) for key, value in table["vary"].items())
    else:
        return None
    samples = args.samples if args.samples is not None else table.get("samples")
    drawn = any(not factor.is_grid for factor in factors)
    if drawn and samples is None:
        raise ValueError("--samples N is needed to draw the distributions of --vary")
    if not drawn and samples not in (None, 1):
        raise ValueError(
            f"--samples {samples}: every --vary is a list (a grid of its own size); vary a "
            "key by a distribution to draw samples"
        )
    sensitivity = getattr(args, "sensitivity", False) or bool(table.get("sensitivity", False))
    return Design(
        factors,
        method=args.design or table.get("design", "random"),
        samples=samples if drawn and samples is not None else 1,
        sensitivity=sensitivity,
    )


def sweep_seed(args: argparse.Namespace, scenario_path: str) -> int:
    """``--seed``, else the ``[sweep]`` table's ``seed``, else 0.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options; ``args.seed`` (int or None) is read.
    scenario_path : str
        The scenario's name or path, whose ``[sweep]`` table is read.

    Returns
    -------
    int
        The sweep's seed.
    """
    if args.seed is not None:
        return args.seed
    return (sweep_table(scenario_path) or {}).get("seed", 0)


def _sizes_run(key: str) -> bool:
    """Whether ``key`` changes what a run costs (its length, rate, robot or integration)."""
    return key in ("duration", "sample_time") or key.startswith(("robot.", "simulation."))


def design_budget(scenario, design: Design | None, *, seed: int, copies: int, limits: dict):
    """Check the budget of the scenario and of every sample whose values change a run's cost.

    Parameters
    ----------
    scenario : Scenario
        The swept scenario.
    design : Design or None
        The design (None: the default perturbations, which change no run's cost).
    seed : int
        Keyword-only. The sweep's seed (the design's draws).
    copies : int
        Runs held at once (the workers).
    limits : dict
        ``memory_bytes`` and ``seconds`` (:func:`uwsnake.cli._common.budget_limits`).

    Returns
    -------
    RunEstimate
        The estimate of the costliest run in memory.

    Raises
    ------
    ValueError
        For a run over the budget, naming the sample and its values.
    """
    from uwsnake.experiments.budget import check_budget
    from uwsnake.experiments.sweep.design import check_design_values

    worst = check_budget(scenario, copies=copies, **limits)
    if design is None or not any(_sizes_run(key) for key in design.keys()):
        return worst
    seen = set()
    for index, values in enumerate(check_design_values(design.points(seed))):
        sizing = {k: v for k, v in values.items() if _sizes_run(k)}
        marker = repr(sorted(sizing.items()))
        if marker in seen:
            continue
        seen.add(marker)
        try:
            estimate = check_budget(scenario.with_values(sizing), copies=copies, **limits)
        except ValueError as error:
            shown = ", ".join(f"{k}={v!r}" for k, v in sizing.items())
            raise ValueError(f"sample {index} ({shown}): {error}") from None
        worst = max(worst, estimate, key=lambda e: e.memory_bytes)
    return worst
