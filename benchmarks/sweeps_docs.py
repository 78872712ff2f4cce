"""The figures and numbers of docs/sweeps.md's worked examples: a two-key study, an optimisation.

``python benchmarks/sweeps_docs.py`` (a few minutes on two cores) runs

1. the study ``uwsnake study paper-case1 --vary gait.amplitude=... --vary gait.frequency=...``
   (a 6 x 6 grid of the lateral-undulation gait of the paper's robot, 20 s each) and writes
   its heat maps to docs/figures/study-gait.png;
2. ``uwsnake optimize paper-case1 --vary gait.amplitude=uniform(0.1,0.8) --vary
   gait.frequency=uniform(1,8) --vary gait.phase_shift=uniform(0.2,1.4) --minimize
   energy_per_metre --constraint mean_forward_speed>=0.1`` and writes its convergence plot to
   docs/figures/optimize-gait.png,

and replaces the text between the markers ``<!-- sweeps_docs:begin -->`` and
``<!-- sweeps_docs:end -->`` of docs/sweeps.md with the figures' numbers.
"""

from __future__ import annotations

import pathlib
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "sweeps.md"
BEGIN, END = "<!-- sweeps_docs:begin -->", "<!-- sweeps_docs:end -->"
AMPLITUDES = "0.1,0.2,0.3,0.4,0.5,0.6"
FREQUENCIES = "1,2,3,4,5,6"
OPTIMISED = (
    "gait.amplitude=uniform(0.1,0.8)",
    "gait.frequency=uniform(1,8)",
    "gait.phase_shift=uniform(0.2,1.4)",
)
CONSTRAINT = "mean_forward_speed>=0.1"
POPULATION, GENERATIONS, SEED = 6, 15, 0


def _study(scenario, workers: int) -> list[dict]:
    from uwsnake.experiments.key_study import study_figure
    from uwsnake.experiments.sweep import Design, parse_factor, run_sweep
    from uwsnake.plots.figures import save_figure

    design = Design(
        (
            parse_factor(f"gait.amplitude={AMPLITUDES}"),
            parse_factor(f"gait.frequency={FREQUENCIES}"),
        )
    )
    rows = run_sweep(scenario, design=design, workers=workers, plots=False).rows
    keys = ["gait.amplitude", "gait.frequency"]
    save_figure(
        study_figure(rows, keys, title="paper-case1: 36 gaits"),
        ROOT / "docs/figures/study-gait.png",
    )
    return rows


def _optimise(scenario, workers: int):
    from uwsnake.experiments.optimize import optimize_scenario, parse_constraint
    from uwsnake.experiments.optimize_files import convergence_figure
    from uwsnake.experiments.sweep import parse_factor
    from uwsnake.experiments.sweep.run import evaluate_points
    from uwsnake.plots.figures import save_figure

    with tempfile.TemporaryDirectory() as journal:
        result = optimize_scenario(
            scenario,
            tuple(parse_factor(text) for text in OPTIMISED),
            minimize="energy_per_metre",
            constraints=(parse_constraint(CONSTRAINT),),
            seed=SEED,
            population=POPULATION,
            generations=GENERATIONS,
            out_dir=journal,
            workers=workers,
        )
    baseline = evaluate_points(scenario, [{}], workers=1)[0]
    save_figure(
        convergence_figure(result, "energy_per_metre", baseline=baseline),
        ROOT / "docs/figures/optimize-gait.png",
    )
    return result, baseline


def _text(rows: list[dict], result, baseline: dict) -> str:
    best_row = min(
        (r for r in rows if r["mean_forward_speed"] >= 0.1), key=lambda r: r["energy_per_metre"]
    )
    fastest = max(rows, key=lambda r: r["mean_forward_speed"])
    metrics = result.best_metrics
    keys = ", ".join(f"`{key}` = {value:.3f}" for key, value in result.best.items())
    return "\n".join(
        [
            "![Every metric against gait amplitude and frequency](figures/study-gait.png)",
            "",
            "Of the 36 gaits of the grid, the fastest is amplitude "
            f"{fastest['gait.amplitude']:g} rad at "
            f"{fastest['gait.frequency']:g} rad/s ({fastest['mean_forward_speed']:.3f} m/s, "
            f"{fastest['energy_per_metre']:.1f} J/m); the cheapest at >= 0.1 m/s is amplitude "
            f"{best_row['gait.amplitude']:g} rad at {best_row['gait.frequency']:g} rad/s "
            f"({best_row['mean_forward_speed']:.3f} m/s, {best_row['energy_per_metre']:.1f} J/m).",
            "",
            "![Best energy per metre per generation](figures/optimize-gait.png)",
            "",
            f"The optimisation ({POPULATION} x 3 = {3 * POPULATION} gaits a generation, "
            f"{len(result.history)} generations, {result.evaluations} runs, seed {SEED}) finds "
            f"{keys}: {metrics['energy_per_metre']:.2f} J/m at "
            f"{metrics['mean_forward_speed']:.3f} m/s "
            f"(cost of transport {metrics['cost_of_transport']:.3f}, mean power "
            f"{metrics['mean_power']:.3f} W), against the paper's gait (amplitude pi/10, "
            f"pi rad/s, phase shift pi/4): {baseline['energy_per_metre']:.2f} J/m at "
            f"{baseline['mean_forward_speed']:.3f} m/s (cost of transport "
            f"{baseline['cost_of_transport']:.3f}, mean power {baseline['mean_power']:.3f} W).",
        ]
    )


def main() -> None:
    """Run both examples, save the figures, rewrite the section of docs/sweeps.md."""
    from uwsnake.experiments import load_scenario

    scenario = load_scenario("paper-case1")
    rows = _study(scenario, workers=2)
    result, baseline = _optimise(scenario, workers=2)
    page = PAGE.read_text(encoding="utf-8")
    head, _, rest = page.partition(BEGIN)
    _, _, tail = rest.partition(END)
    PAGE.write_text(
        f"{head}{BEGIN}\n{_text(rows, result, baseline)}\n{END}{tail}", encoding="utf-8"
    )
    print(_text(rows, result, baseline))


if __name__ == "__main__":
    main()
