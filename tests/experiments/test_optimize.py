"""``uwsnake optimize`` and ``uwsnake study --vary``: seeded, resumable, constrained, plotted."""

import json

import pytest

from uwsnake.cli import main
from uwsnake.experiments import load_scenario
from uwsnake.experiments.key_study import key_profile
from uwsnake.experiments.optimize import optimize_scenario, parse_constraint
from uwsnake.experiments.sweep import parse_factor


def short():
    return load_scenario("paper-case1").with_overrides({"duration": 1.0})


AMPLITUDE = parse_factor("gait.amplitude=uniform(0.1,0.5)")


def test_the_optimum_is_seeded_resumable_and_on_the_active_constraint(tmp_path):
    # over this 1 s the work grows with the gait's amplitude and the rms torque (of the start's
    # transient) falls: unconstrained, the least amplitude wins; a most torque forces the
    # amplitude up to where that constraint holds with equality (about 0.3 rad)
    free = optimize_scenario(short(), (AMPLITUDE,), minimize="energy", population=4, generations=2)
    assert free.best["gait.amplitude"] < 0.15 and free.feasible
    bound = parse_constraint("rms_torque<=1.0")
    kept = optimize_scenario(
        short(),
        (AMPLITUDE,),
        minimize="energy",
        constraints=(bound,),
        population=4,
        generations=3,
        out_dir=tmp_path,
    )
    assert kept.feasible and kept.best_metrics["rms_torque"] <= 1.0
    assert 0.25 < kept.best["gait.amplitude"] < 0.4
    again = optimize_scenario(
        short(),
        (AMPLITUDE,),
        minimize="energy",
        constraints=(bound,),
        population=4,
        generations=3,
        out_dir=tmp_path,
    )
    assert again.resumed == kept.evaluations  # every run from the journal
    assert again.best == kept.best and again.history == kept.history
    with pytest.raises(ValueError, match="holds another optimisation"):
        optimize_scenario(
            short(), (AMPLITUDE,), minimize="rms_torque", out_dir=tmp_path, generations=1
        )


@pytest.mark.parametrize(
    ("text", "message"),
    [("speed>=1", "unknown metric 'speed'"), ("rms_torque=1", "METRIC>=VALUE"),
     ("rms_torque>=nan", "not a finite number")],
)  # fmt: skip
def test_bad_constraints_are_refused(text, message):
    with pytest.raises(ValueError, match=message):
        parse_constraint(text)


def test_optimize_needs_bounds():
    with pytest.raises(ValueError, match="needs bounds"):
        optimize_scenario(short(), (parse_factor("gait.amplitude=0.1,0.2"),), minimize="energy")


def test_cli_optimize_writes_the_best_scenario_and_the_history(tmp_path, capsys):
    out = tmp_path / "opt"
    argv = ["optimize", "paper-case1", "--set", "duration=1", "--vary"]
    argv += ["gait.amplitude=uniform(0.1,0.5)", "--minimize", "energy", "--population", "3"]
    argv += ["--generations", "2", "--workers", "1", "--out", str(out), "--no-plots"]
    assert main(argv) == 0
    best = load_scenario(str(out / "best.toml"))
    summary = json.loads((out / "optimize.json").read_text())
    assert best["gait.amplitude"] == summary["best"]["gait.amplitude"]
    assert summary["best_metrics"]["energy"] < summary["baseline_metrics"]["energy"]
    assert (out / "history.csv").read_text().startswith("generation,evaluations,best,")
    assert "best energy" in capsys.readouterr().out


def test_cli_study_of_two_keys_plots_heat_maps(tmp_path):
    out = tmp_path / "study"
    argv = ["study", "paper-case1", "--set", "duration=0.5", "--vary", "plant.drag_scale=0.8,1.2"]
    argv += ["--vary", "plant.added_mass_scale=lognormal(0,0.2)", "--samples", "3"]
    assert main(argv + ["--workers", "1", "--out", str(out)]) == 0
    assert (out / "study.png").stat().st_size > 10_000 and (out / "samples.csv").exists()
    text = (out / "study.md").read_text()
    assert "## Against plant.drag_scale" in text and "## Against plant.added_mass_scale" in text


def test_a_profile_is_the_median_and_quartiles_per_level():
    rows = [
        {"k": k, "diverged": d, "m": m}
        for k, d, m in [(1, False, 1.0), (1, False, 3.0), (1, True, 99.0), (2, False, 5.0)]
    ]
    profile = key_profile(rows, "k", metric="m")
    assert profile["levels"] == [1, 2] and profile["median"] == [2.0, 5.0]
    assert profile["p25"] == [1.5, 5.0] and profile["count"] == [2, 1]
