"""Generate the measured tables of docs/identification.md.

Synthetic logs of the default excitation (uwsnake.identification.synthetic) on robots whose
coefficients are 30 % off the paper's, some up and some down, with the default sensor noise;
each is fitted from the paper's coefficients. The tables replace the text between the
markers ``<!-- BEGIN MEASURED -->`` and ``<!-- END MEASURED -->`` of the page.

    MPLBACKEND=Agg .venv/bin/python benchmarks/identification_table.py

Takes a few minutes; exits 1 if a coefficient reported identifiable is more than 5 % off.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import re
import sys

import numpy as np

from uwsnake.identification import COEFFICIENTS, NoiseLevels, identify, log_from_result
from uwsnake.identification.synthetic import noisy_log, perturbed, synthetic_run
from uwsnake.io.files import atomic_write
from uwsnake.models import FullModel
from uwsnake.params import SnakeParams

PAGE = pathlib.Path(__file__).resolve().parents[1] / "docs" / "identification.md"
MARKERS = ("<!-- BEGIN MEASURED -->\n", "<!-- END MEASURED -->")
PAPER = SnakeParams.paper()
UP = dict(c_t=1.3, c_n=0.7, mu_n=1.3, c_t2=0.7, c_n2=1.3, lambda1=0.7, lambda2=1.3, lambda3=0.7)
DOWN = {name: 2.0 - factor for name, factor in UP.items()}
CASES = {"A": UP, "B": DOWN}
DURATION, WINDOW, SEEDS = 30.0, 2.0, (0, 1, 2)
CURRENT = (0.05, -0.03)


def excitation(truth: SnakeParams) -> str:
    """Percentiles of the speeds the default excitation reaches (what separates c_t, c_t2)."""
    run = synthetic_run(truth, duration=DURATION)
    velocity = FullModel(truth).link_velocities(run.states)
    theta = run.link_angles
    tangential = np.abs(np.cos(theta) * velocity[..., 0] + np.sin(theta) * velocity[..., 1])
    ratio = truth.c_t2 * tangential / truth.c_t
    speed = np.linalg.norm(run.cm_velocity, axis=1)

    def pct(values):
        return "/".join(f"{v:.2f}" for v in np.percentile(values, (5, 50, 95)))

    return (
        f"CM speed {pct(speed)} m/s, link tangential speed |v_t| {pct(tangential)} m/s, "
        f"quadratic / linear tangential drag c_t2 |v_t| / c_t {pct(ratio)} "
        "(5th/50th/95th percentiles)"
    )


def fit(truth: SnakeParams, seed: int, *, duration: float = DURATION, **options):
    run = synthetic_run(truth, duration=duration)
    recorded = PAPER.replace(current=(0.0, 0.0))
    log = log_from_result(noisy_log(run, seed=seed, recorded=recorded), f"case seed {seed}")
    return identify(log, **options)


def true_value(truth: SnakeParams, name: str) -> float:
    if name in ("V_x", "V_y"):
        return truth.current[("V_x", "V_y").index(name)]
    return getattr(truth, name)


def accuracy_table(result, truth) -> list[str]:
    rows = [
        "| quantity | true | fitted | 95 % interval | rel. half-width | identifiable | error |",
        "|---|---|---|---|---|---|---|",
    ]
    for item in result.estimates:
        true = true_value(truth, item.name)
        low, high = item.interval
        if item.name in COEFFICIENTS:
            width, error = (
                f"{100 * item.half_width:.2f} %",
                f"{100 * (item.value / true - 1):+.2f} %",
            )
        else:
            width, error = (
                f"{1000 * item.half_width:.2f} mm/s",
                f"{1000 * (item.value - true):+.2f} mm/s",
            )
        rows.append(
            f"| `{item.name}` | {true:.5g} | {item.value:.5g} | [{low:.5g}, {high:.5g}] | "
            f"{width} | {'yes' if item.identifiable else 'no'} | {error} |"
        )
    return rows


def directions(result) -> list[str]:
    lines = []
    for d in result.poorly_determined:
        terms = sorted(d.weights.items(), key=lambda kv: -abs(kv[1]))
        shown = " ".join(f"{w:+.2f} log {n}" for n, w in terms if abs(w) >= 0.1)
        lines.append(
            f"- {shown} (95 % half-width {d.half_width:.3f}, "
            f"singular value {d.singular_value:.3g})"
        )
    return lines or ["- none"]


def fit_line(result) -> str:
    rms = ", ".join(f"{name} {value:.3f}" for name, value in result.normalised_rms.items())
    return (
        f"{result.n_windows} windows of {result.window:g} s, {result.iterations} iterations, "
        f"{result.replays} replays, {result.seconds:.1f} s; residual RMS / noise: {rms}; "
        f"singular values {', '.join(f'{s:.3g}' for s in result.singular_values)}"
    )


def main() -> int:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    noise = NoiseLevels()
    lines = [
        f"Logs of {DURATION:g} s at T = 0.01 s, noise {noise.joint_angle} rad (joint angles), "
        f"{noise.joint_rate} rad/s (joint rates), {noise.heading} rad (heading), "
        f"{1000 * noise.position:g} mm (position); window {WINDOW:g} s, threshold 2 %. "
        "Case A: c_t, mu_n, c_n2, lambda2 at 1.3 x the paper's, the others at 0.7 x; case B "
        "the other way round. Every fit starts from the paper's coefficients.",
        "",
    ]
    results = {
        name: [fit(perturbed(PAPER, f), seed, window=WINDOW) for seed in SEEDS]
        for name, f in CASES.items()
    }
    for name, f in CASES.items():
        truth = perturbed(PAPER, f)
        first = results[name][0]
        lines += [f"### Case {name}, seed {SEEDS[0]}", "", *accuracy_table(first, truth), ""]
        lines += [f"Excitation: {excitation(truth)}.", ""]
        lines += [
            fit_line(first) + ".",
            "",
            "Poorly determined combinations:",
            "",
            *directions(first),
            "",
        ]
    lines += [
        f"### Over seeds {', '.join(map(str, SEEDS))} (both cases: {2 * len(SEEDS)} fits)",
        "",
        "| coefficient | identifiable in | largest error when identifiable | largest error | "
        "truth inside the 95 % interval | mean rel. half-width |",
        "|---|---|---|---|---|---|",
    ]
    worst_identified = 0.0
    for coefficient in COEFFICIENTS:
        errors, flagged, inside, widths = [], [], 0, []
        for name, f in CASES.items():
            truth = perturbed(PAPER, f)
            for result in results[name]:
                item = result.estimate(coefficient)
                error = abs(item.value / getattr(truth, coefficient) - 1)
                errors.append(error)
                widths.append(item.half_width)
                if item.identifiable:
                    flagged.append(error)
                inside += item.interval[0] <= getattr(truth, coefficient) <= item.interval[1]
        worst_identified = max([worst_identified, *flagged])
        shown = f"{100 * max(flagged):.2f} %" if flagged else "-"
        lines.append(
            f"| `{coefficient}` | {len(flagged)} / {len(errors)} | {shown} | "
            f"{100 * max(errors):.2f} % | {inside} / {len(errors)} | "
            f"{100 * np.mean(widths):.2f} % |"
        )
    seconds = [r.seconds for rs in results.values() for r in rs]
    lines += [
        "",
        f"Largest error of a coefficient reported identifiable: {100 * worst_identified:.2f} % "
        f"(requirement: 5 %). Fit time {min(seconds):.1f} to {max(seconds):.1f} s "
        "(2 cores, shared).",
        "",
        "### The window",
        "",
        "Case A, seed 0, the same log fitted with windows W (relative 95 % half-widths):",
        "",
        "| W [s] | " + " | ".join(f"`{c}`" for c in COEFFICIENTS) + " | iterations | seconds |",
        "|---" * (len(COEFFICIENTS) + 3) + "|",
    ]
    truth = perturbed(PAPER, UP)
    for window in (1.0, 2.0, 4.0):
        result = results["A"][0] if window == WINDOW else fit(truth, SEEDS[0], window=window)
        widths = " | ".join(f"{100 * e.half_width:.2f} %" for e in result.estimates)
        lines.append(f"| {window:g} | {widths} | {result.iterations} | {result.seconds:.1f} |")
    truth = perturbed(PAPER, UP).replace(current=CURRENT)
    result = fit(truth, SEEDS[0], window=WINDOW, fit_current=True)
    lines += [
        "",
        f"### With a current (V_x, V_y) = {CURRENT} m/s, fitted (case A, seed 0)",
        "",
        *accuracy_table(result, truth),
        "",
        fit_line(result) + ".",
        "",
    ]
    text = PAGE.read_text(encoding="utf-8")
    pattern = re.compile(re.escape(MARKERS[0]) + ".*?" + re.escape(MARKERS[1]), re.S)
    if not pattern.search(text):
        print(f"{PAGE} lost its markers {MARKERS}", file=sys.stderr)
        return 2
    block = MARKERS[0] + "\n".join(lines) + "\n" + MARKERS[1]
    new = pattern.sub(lambda _: block, text)
    print("\n".join(lines))
    with atomic_write(PAGE) as handle:
        handle.write(new)
    print(f"{PAGE} updated")
    return 0 if worst_identified < 0.05 and not math.isnan(worst_identified) else 1


if __name__ == "__main__":
    sys.exit(main())
