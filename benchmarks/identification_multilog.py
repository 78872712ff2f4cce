"""Generate the multi-log and planned-experiment tables of docs/identification.md.

One robot (the paper's, its coefficients 30 % off as in case A of the measured tables),
three logs of it with the default sensor noise: a slow gait, a fast gait, and a third run
logged by encoders and torques only (no pose). Each log is fitted alone and all three
together, every fit from the design robot (the paper's coefficients). Then the plan for the
design robot (``uwsnake identify --plan``), and the planned runs simulated on the true robot
and fitted together: the half-widths the plan predicted against the ones the fit reports.
The tables replace the text between ``<!-- BEGIN MULTILOG -->`` and ``<!-- END MULTILOG -->``.

    MPLBACKEND=Agg .venv/bin/python benchmarks/identification_multilog.py

Takes a few minutes on two shared cores.
"""

from __future__ import annotations

import argparse
import dataclasses
import pathlib
import re
import sys

from uwsnake.identification import COEFFICIENTS, identify, log_from_result
from uwsnake.identification.plan import plan_experiment
from uwsnake.identification.synthetic import noisy_log, perturbed, synthetic_run
from uwsnake.io.files import atomic_write
from uwsnake.params import SnakeParams

PAGE = pathlib.Path(__file__).resolve().parents[1] / "docs" / "identification.md"
MARKERS = ("<!-- BEGIN MULTILOG -->\n", "<!-- END MULTILOG -->")
PAPER = SnakeParams.paper()
UP = dict(c_t=1.3, c_n=0.7, mu_n=1.3, c_t2=0.7, c_n2=1.3, lambda1=0.7, lambda2=1.3, lambda3=0.7)
TRUTH = perturbed(PAPER, UP)
WINDOW = 2.0
#: (label, segments (duration, amplitude, frequency, offset), pose logged)
LOGS = (
    ("slow gait", ((12.0, 0.785, 1.57, 0.0),), True),
    ("fast gait", ((12.0, 0.785, 6.28, 0.0),), True),
    ("turning, encoders only", ((12.0, 0.5, 3.14, 0.2),), False),
)


def _log(label: str, segments: tuple, pose: bool, seed: int):
    run = synthetic_run(TRUTH, duration=sum(s[0] for s in segments), segments=segments)
    log = log_from_result(noisy_log(run, seed=seed, recorded=PAPER), label)
    if not pose:
        log = dataclasses.replace(log, has_pose=False)
    return log


def _cell(item) -> str:
    if item.unbounded:
        return f"{item.value:.4g} (unbounded)"
    low, high = item.interval
    mark = "" if item.identifiable else " ✗"
    return f"{item.value:.4g} [{low:.4g}, {high:.4g}]{mark}"


def _width(value: float) -> str:
    return "unbounded" if value == float("inf") else f"{100 * value:.2f} %"


def multilog_section() -> list[str]:
    """The fit table (per log and joint) and the contributions of each log."""
    logs = [_log(label, segments, pose, seed) for seed, (label, segments, pose) in enumerate(LOGS)]
    alone = [identify(log, window=WINDOW, initial=PAPER) for log in logs]
    joint = identify(logs, window=WINDOW, initial=PAPER)
    header = " | ".join(f"log {k}: {log.source}" for k, log in enumerate(logs, start=1))
    lines = [
        "Three logs of 12 s of one robot (the paper's, 30 % off as in case A below), noise as "
        "below: log 1 a slow gait (A = 0.785 rad, ω = 1.57 rad/s), log 2 a fast one "
        "(ω = 6.28 rad/s), log 3 a turning gait (A = 0.5 rad, ω = 3.14 rad/s, γ = 0.2 rad) "
        "logged by the encoders and torques only. Every fit starts from the design robot "
        "(the paper's coefficients); ✗: not identifiable at 2 %.",
        "",
        f"| quantity | true | {header} | joint fit | error of the joint fit |",
        "|---|---|" + "---|" * len(logs) + "---|---|",
    ]
    for k, name in enumerate(COEFFICIENTS):
        true = getattr(TRUTH, name)
        cells = " | ".join(_cell(fit.estimates[k]) for fit in alone)
        item = joint.estimates[k]
        lines.append(
            f"| `{name}` | {true:.4g} | {cells} | {_cell(item)} | "
            f"{100 * (item.value / true - 1):+.2f} % |"
        )
    lines += [
        "",
        "What each log contributed to the joint fit: the 95 % relative half-width from the "
        "log alone (at the joint optimum), and the joint half-width without the log over the "
        "joint one (how much the log narrowed the interval).",
        "",
        "| coefficient | "
        + " | ".join(f"log {k} alone | narrowed by log {k}" for k in range(1, len(logs) + 1))
        + " | joint |",
        "|---|" + "---|---|" * len(logs) + "---|",
    ]
    for item in joint.estimates:
        parts = []
        for fit in joint.logs:
            factor = fit.narrowing[item.name]
            shown = "∞" if factor == float("inf") else f"{factor:.2f} x"
            parts.append(f"{_width(fit.alone[item.name])} | {shown}")
        lines.append(f"| `{item.name}` | {' | '.join(parts)} | {_width(item.half_width)} |")
    rms = "; ".join(
        f"log {k}: "
        + ", ".join(
            f"{name} {value:.3f}" for name, value in fit.normalised_rms.items() if value == value
        )
        for k, fit in enumerate(joint.logs, start=1)
    )
    lines += [
        "",
        f"Joint fit: {joint.n_windows} windows, {joint.iterations} iterations, "
        f"{joint.seconds:.1f} s; residual RMS / noise per log: {rms}. Log 3 alone: "
        f"{alone[2].note or 'every coefficient identifiable'}.",
        "",
    ]
    return lines


def plan_section() -> list[str]:
    """The plan for the design robot, and the planned runs fitted on the true robot."""
    plan = plan_experiment(PAPER, window=WINDOW)
    names = plan.names
    lines = [
        "`uwsnake identify --plan --base pd-lateral-undulation` (the paper's robot as "
        "designed; the default grid of 12 gaits of 10 s; 95 % relative half-widths each "
        "run would give alone):",
        "",
        "| rank | gait | log det I | " + " | ".join(f"`{n}`" for n in names) + " |",
        "|---|---|---|" + "---|" * len(names),
    ]
    for k, info in enumerate(plan.ranked, start=1):
        widths = " | ".join(_width(info.half_widths[n]) for n in names)
        lines.append(f"| {k} | {info.candidate.label} | {info.log_det:.1f} | {widths} |")
    lines += [
        "",
        f"The plan (D-optimal, greedy; threshold {100 * plan.threshold:g} %), predicted "
        "half-widths after each run:",
        "",
        "| run | gait | " + " | ".join(f"`{n}`" for n in names) + " |",
        "|---|---|" + "---|" * len(names),
    ]
    for k, (run, widths) in enumerate(zip(plan.runs, plan.predicted, strict=True), start=1):
        shown = " | ".join(_width(widths[n]) for n in names)
        lines.append(f"| {k} | {run.label} | {shown} |")
    logs = [
        _log(
            f"planned run {k}",
            ((run.duration, run.amplitude, run.frequency, run.offset),),
            True,
            10 + k,
        )
        for k, run in enumerate(plan.runs, start=1)
    ]
    fitted = identify(logs, window=WINDOW, initial=PAPER)
    lines += [
        "",
        "The planned runs simulated on the true robot (30 % off the design) with noise and "
        "fitted together:",
        "",
        "| coefficient | predicted half-width | fitted half-width | true | fitted | error |",
        "|---|---|---|---|---|---|",
    ]
    for item in fitted.estimates:
        true = getattr(TRUTH, item.name)
        lines.append(
            f"| `{item.name}` | {_width(plan.predicted[-1][item.name])} | "
            f"{_width(item.half_width)} | {true:.4g} | {item.value:.4g} | "
            f"{100 * (item.value / true - 1):+.2f} % |"
        )
    lines.append("")
    return lines


def main() -> int:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    lines = ["### Several logs, one robot", "", *multilog_section()]
    lines += ["### A planned experiment", "", *plan_section()]
    text = PAGE.read_text(encoding="utf-8")
    pattern = re.compile(re.escape(MARKERS[0]) + ".*?" + re.escape(MARKERS[1]), re.S)
    if not pattern.search(text):
        print(f"{PAGE} lost its markers {MARKERS}", file=sys.stderr)
        return 2
    block = MARKERS[0] + "\n".join(lines) + "\n" + MARKERS[1]
    print("\n".join(lines))
    with atomic_write(PAGE) as handle:
        handle.write(pattern.sub(lambda _: block, text))
    print(f"{PAGE} updated")
    return 0


if __name__ == "__main__":
    sys.exit(main())
