"""Sweeps of any key: grids and distributions, validated up front, tables, Sobol' indices."""

import json
import math

import numpy as np
import pytest

from uwsnake.cli import main
from uwsnake.experiments import load_scenario, load_sweep
from uwsnake.experiments.sweep import Design, parse_factor, run_sweep, sobol_indices
from uwsnake.experiments.sweep.evaluation import METRICS, evaluate
from uwsnake.experiments.sweep.sensitivity import saltelli_points


def short(duration=0.5):
    return load_scenario("paper-case1").with_overrides({"duration": duration})


def test_grid_rows_equal_single_runs_of_the_same_keys(tmp_path):
    design = Design(
        (parse_factor("gait.amplitude=0.3,0.5"), parse_factor("plant.drag_scale=0.8,1.4"))
    )
    result = run_sweep(short(), design=design, workers=1, out_dir=tmp_path, plots=False)
    assert [(r["gait.amplitude"], r["plant.drag_scale"]) for r in result.rows] == [
        (0.3, 0.8), (0.3, 1.4), (0.5, 0.8), (0.5, 1.4)
    ]  # fmt: skip
    for row in result.rows:
        single = evaluate(
            short().with_overrides(
                {
                    "gait.amplitude": row["gait.amplitude"],
                    "plant.drag_scale": row["plant.drag_scale"],
                }
            )
        )
        for name in METRICS:
            assert row[name] == pytest.approx(single[name], rel=1e-9, abs=0.0), name
        assert row["seed"] == short()["seed"]  # only the listed keys vary
    table = load_sweep(tmp_path, dataframe=False)
    assert list(table)[:4] == ["index", "seed", "gait.amplitude", "plant.drag_scale"]
    assert table["energy_per_metre"].dtype == float and table["diverged"].dtype == bool
    np.testing.assert_array_equal(table["rms_torque"], [r["rms_torque"] for r in result.rows])
    recorded = json.loads((tmp_path / "sweep.json").read_text())["design"]
    assert Design.from_json(recorded) == design


def test_a_bad_drawn_value_is_refused_before_anything_runs(tmp_path):
    design = Design((parse_factor("gait.frequency=normal(0.5,0.5)"),), "random", 800)
    values = [p["gait.frequency"] for p in design.points(0)]
    first_bad = next(i for i, v in enumerate(values) if v <= 0)
    with pytest.raises(ValueError, match=f"sample {first_bad}: gait.frequency=") as info:
        run_sweep(short(), design=design, workers=1, out_dir=tmp_path)
    assert repr(values[first_bad]) in str(info.value)
    assert not (tmp_path / "journal.jsonl").exists()  # nothing ran


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("gait.amplitud=0.1,0.2", "unknown scenario key"),
        ("gait.amplitude=uniform(0.5,0.1)", "lo < hi"),
        ("gait.amplitude=loguniform(0,1)", "0 < lo"),
        ("gait.amplitude=normal(1)", "needs 2 finite numbers"),
        ("gait.amplitude=beta(1,2)", "unknown distribution 'beta'"),
        ("gait.amplitude", "KEY=SPEC"),
    ],
)
def test_bad_specs_name_the_key(text, message):
    with pytest.raises(ValueError, match=message):
        parse_factor(text)


def test_designs_are_seeded_and_the_distributions_are_their_inverse_cdfs():
    factors = (
        parse_factor("plant.drag_scale=loguniform(0.5,2)"),
        parse_factor("gait.amplitude=normal(0.4,0.05)"),
        parse_factor("l1.law=choice(exact,euler)"),
    )
    for method in ("random", "lhs", "sobol"):
        design = Design(factors, method, 256)
        points = design.points(3)
        assert points == design.points(3) and points != design.points(4)
        drag = np.array([p["plant.drag_scale"] for p in points])
        assert 0.5 <= drag.min() and drag.max() < 2.0
        assert abs(np.median(np.log(drag))) < 0.1  # log-uniform: median 1
        amplitude = np.array([p["gait.amplitude"] for p in points])
        assert amplitude.mean() == pytest.approx(0.4, abs=0.01)
        assert amplitude.std() == pytest.approx(0.05, rel=0.15)
        assert {p["l1.law"] for p in points} == {"exact", "euler"}
    lhs = np.array(Design(factors[:1], "lhs", 10).unit_points(0))[:, 0]
    assert sorted((lhs * 10).astype(int)) == list(range(10))  # one point per stratum
    random_small = Design(factors, "random", 5).points(3)
    assert random_small == Design(factors, "random", 9).points(3)[:5]  # independent of N


def _ishigami(x, a=7.0, b=0.1):
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


def test_sobol_indices_agree_with_salib_and_the_ishigami_values():
    from SALib.analyze import sobol as salib_sobol

    rng = np.random.default_rng(0)
    base = rng.random((4096, 6))
    unit = saltelli_points(base[:, :3], base[:, 3:])
    outputs = _ishigami(-math.pi + 2 * math.pi * unit)
    ours = sobol_indices(outputs, 3, bootstrap=100)
    problem = {"num_vars": 3, "names": ["x1", "x2", "x3"], "bounds": [[-math.pi, math.pi]] * 3}
    theirs = salib_sobol.analyze(problem, outputs, calc_second_order=False, seed=0)
    np.testing.assert_allclose(ours["first"], theirs["S1"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ours["total"], theirs["ST"], rtol=1e-12, atol=1e-12)
    # the analytic indices (Saltelli et al. 2008, Global Sensitivity Analysis, Sec. 4.6)
    np.testing.assert_allclose(ours["first"], [0.3139, 0.4424, 0.0], atol=0.04)
    np.testing.assert_allclose(ours["total"], [0.5576, 0.4424, 0.2437], atol=0.04)
    for name in ("first", "total"):
        low, high = ours[f"{name}_interval"].T
        assert np.all(low <= ours[name]) and np.all(ours[name] <= high)
        assert np.all(high - low < 0.2)


def test_cli_sensitivity_sweep_and_the_sweep_table(tmp_path, capsys):
    path = tmp_path / "case.toml"
    path.write_text(
        load_scenario("paper-case1").with_overrides({"duration": 0.3}).to_toml()
        + '\n[sweep]\ndesign = "sobol"\nsamples = 4\nsensitivity = true\nseed = 2\n'
        + '[sweep.vary]\n"plant.drag_scale" = "uniform(0.7, 1.5)"\n'
        + '"plant.added_mass_scale" = "lognormal(0, 0.2)"\n'
    )
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--workers", "1", "--out", str(out), "--no-plots"]) == 0
    summary = json.loads((out / "sweep.json").read_text())
    assert summary["samples"] == 4 * (2 + 2) and summary["seed"] == 2
    indices = summary["sensitivity"]["metrics"]["rms_torque"]
    assert set(indices) == {"plant.drag_scale", "plant.added_mass_scale"}
    assert "Sobol' indices" in (out / "sweep.md").read_text()
    assert main(["run", str(path), "--no-plots", "--out", str(tmp_path / "run")]) == 0
    assert main(["sweep", str(path), "--vary", "gait.amplitude=0.1,0.2", "--samples", "3"]) == 2
    assert "every --vary is a list" in capsys.readouterr().err


def test_the_budget_covers_every_sample_that_changes_a_runs_cost(tmp_path, capsys):
    argv = ["sweep", "paper-case1", "--vary", "duration=1,1e7", "--out", str(tmp_path / "s")]
    assert main(argv) == 2
    assert "sample 1 (duration=10000000.0)" in capsys.readouterr().err
    assert not (tmp_path / "s" / "journal.jsonl").exists()


def test_parquet_beside_the_csv_holds_the_same_table(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    design = Design((parse_factor("l1.law=choice(exact,euler)"),), "random", 2)
    run_sweep(short(0.3), design=design, workers=1, out_dir=tmp_path, plots=False)
    table = load_sweep(tmp_path, dataframe=False)
    parquet = pq.read_table(tmp_path / "samples.parquet").to_pydict()
    assert list(parquet) == list(table)
    for name, column in table.items():
        assert [str(v) for v in parquet[name]] == [str(v) for v in column.tolist()], name
    assert set(table["l1.law"]) <= {"exact", "euler"} and table["l1.law"].dtype.kind == "U"
