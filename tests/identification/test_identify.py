"""Identification of the fluid coefficients from logged runs (uwsnake.identification)."""

import dataclasses
import json
import math

import numpy as np
import pytest

from uwsnake.cli import main
from uwsnake.experiments import load_scenario
from uwsnake.experiments.assembly import robot_params
from uwsnake.identification import (
    COEFFICIENTS,
    FitProblem,
    LogError,
    NoiseLevels,
    ReplayTorques,
    identify,
    load_log,
    log_from_result,
)
from uwsnake.identification.replay import (
    make_windows,
    replay_windows,
    window_coordinates,
    window_states,
)
from uwsnake.identification.report import identification_record, write_identification
from uwsnake.identification.solve import _Eliminated, reduced_jacobian
from uwsnake.identification.synthetic import GaitSchedule, noisy_log, perturbed, synthetic_run
from uwsnake.io.rundir import write_run
from uwsnake.models import FullModel, StateLayout
from uwsnake.params import SnakeParams
from uwsnake.references.gaits import LateralUndulation
from uwsnake.sim import Integration, simulate

PAPER = SnakeParams.paper()
#: 30 % off the paper's coefficients, some up, some down (the accuracy requirement).
FACTORS = dict(
    c_t=1.3, c_n=0.7, mu_n=1.3, c_t2=0.7, c_n2=1.3, lambda1=0.7, lambda2=1.3, lambda3=0.7
)
TRUTH = perturbed(PAPER, FACTORS)


@pytest.fixture(scope="module")
def clean_run():
    """10 s of the default excitation on the perturbed robot, no noise."""
    return synthetic_run(TRUTH, duration=10.0)


@pytest.fixture(scope="module")
def fitted(clean_run):
    """The default fit of a noisy log, started from the paper's coefficients."""
    log = log_from_result(noisy_log(clean_run, seed=1, recorded=PAPER), "synthetic")
    return identify(log)


# -- replay -------------------------------------------------------------------------------


@pytest.mark.slow
def test_replay_agrees_with_the_simulation_pipeline(clean_run):
    # independent path: a Simulation whose controller replays the torques (Python executor)
    n = PAPER.n_links
    model = FullModel(TRUTH)
    log = log_from_result(clean_run, "clean")
    controller = ReplayTorques(log.torques, log.sample_time)
    gait = LateralUndulation(n - 1)
    piped = simulate(
        model,
        controller,
        gait,
        duration=log.duration,
        x0=clean_run.states[0],
        integration=Integration(integrator="rk4"),
        compiled=False,
    )
    windows = make_windows(log.n_samples, log.n_samples - 1)
    replayed = replay_windows(
        model,
        model.coefficient_vector,
        starts=clean_run.states[:1],
        windows=windows,
        torques=log.torques,
        sample_time=log.sample_time,
    )
    assert np.max(np.abs(replayed - piped.states[1:])) < 1e-12
    # restarted every 2 s (the default window) from the true state, RK4 at the sample time
    # follows the run (integrated with error control) to a fraction of the sensor noise
    windows = make_windows(log.n_samples, 200)
    replayed = replay_windows(
        model,
        model.coefficient_vector,
        starts=clean_run.states[windows.starts],
        windows=windows,
        torques=log.torques,
        sample_time=log.sample_time,
    )
    layout = StateLayout(n)
    error = replayed - clean_run.states[1:]
    assert np.max(np.abs(layout.joint_angles(error))) < 0.2 * NoiseLevels().joint_angle
    assert np.max(np.abs(layout.joint_rates(error))) < 0.2 * NoiseLevels().joint_rate
    assert np.max(np.abs(error[:, layout.position])) < 0.2 * NoiseLevels().position


def test_window_coordinates_round_trip():
    rng = np.random.default_rng(0)
    n = 9
    states = rng.normal(size=(5, 2 * n + 4))
    coords = window_coordinates(n, states)
    back = window_states(n, coords[:, : 2 * (n - 1)], poses=coords[:, 2 * (n - 1) :])
    assert np.allclose(back, states, atol=1e-13)


def test_windows_cover_every_sample_once():
    windows = make_windows(1001, 300)
    assert windows.starts.tolist() == [0, 300, 600]  # the 100-step tail is merged
    assert windows.ends.tolist() == [300, 600, 1000]
    assert windows.lengths.sum() == 1000


def test_gait_schedule_is_continuous_in_phase():
    gait = GaitSchedule(4, segments=((1.0, 0.3, 2.0, 0.0), (1.0, 0.3, 5.0, 0.0)))
    t = np.array([1.0 - 1e-9, 1.0 + 1e-9, 3.0])
    ref = gait.tabulate(t)
    assert np.allclose(ref.joint_angles[0], ref.joint_angles[1], atol=1e-7)
    # psi(3 s) = one full pass (2 + 5 rad) plus 1 s at 2 rad/s
    assert np.allclose(ref.joint_angles[2], 0.3 * np.sin(9.0 + np.arange(4) * np.pi / 4))
    single = gait(1.5)
    rates = (gait(1.5 + 1e-6).joint_angles - gait(1.5 - 1e-6).joint_angles) / 2e-6
    assert np.allclose(single.joint_rates, rates, atol=1e-6)


# -- the least-squares problem --------------------------------------------------------------


def _sliced(run, samples):
    """The first ``samples`` samples of a run."""
    references = run.joint_references
    return dataclasses.replace(
        run,
        time=run.time[:samples],
        states=run.states[:samples],
        torques=run.torques[:samples],
        joint_references=None if references is None else references[:samples],
        signals={name: values[:samples] for name, values in run.signals.items()},
    )


@pytest.fixture(scope="module")
def small_problem(clean_run):
    log = log_from_result(_sliced(noisy_log(clean_run, seed=0, recorded=PAPER), 301), "short")
    return FitProblem(log, coefficients=("c_n", "mu_n", "lambda2"), window=1.0)


def test_grouped_jacobian_matches_central_differences(small_problem):
    problem = small_problem
    z = problem.start() + 0.1
    jac = problem.jacobian(z).toarray()
    w = problem.width
    # a global unknown, and entries of the second and third window's starts
    for column in (1, problem.n_global + w + 3, problem.n_global + 2 * w + w - 1):
        step = np.zeros(problem.size)
        step[column] = 1e-5
        central = (problem.residual(z + step) - problem.residual(z - step)) / 2e-5
        scale = np.max(np.abs(central))
        assert np.max(np.abs(jac[:, column] - central)) < 1e-3 * scale, column


def test_reduced_jacobian_is_the_schur_complement(small_problem):
    problem = small_problem
    lin = problem.linearise(problem.start())
    dense = problem.jacobian(problem.start()).toarray()
    g = problem.n_global
    jg, js = dense[:, :g], dense[:, g:]
    schur = jg.T @ jg - jg.T @ js @ np.linalg.solve(js.T @ js, js.T @ jg)
    reduced = reduced_jacobian(problem, lin)
    assert np.allclose(reduced.T @ reduced, schur, rtol=1e-8, atol=1e-8 * np.abs(schur).max())
    # which is the inverse of the global block of the inverse of J^T J
    block = np.linalg.inv(dense.T @ dense)[:g, :g]
    assert np.allclose(np.linalg.inv(schur), block, rtol=1e-6)


def test_damped_step_solves_the_full_normal_equations(small_problem):
    problem = small_problem
    z = problem.start()
    residual = problem.residual(z)
    here = _Eliminated(problem, problem.linearise(z))
    dense = problem.jacobian(z).toarray()
    normal = dense.T @ dense
    for damping in (1e-3, 1.0, 0.0):
        h = normal + damping * np.diag(np.diag(normal))
        expected = np.linalg.solve(h, -dense.T @ residual)
        assert np.allclose(here.step(damping), expected, rtol=1e-6, atol=1e-9), damping


def test_problem_rejects_bad_arguments(small_problem):
    log = small_problem.log
    with pytest.raises(ValueError, match="unknown or repeated names"):
        FitProblem(log, coefficients=("c_n", "drag"))
    with pytest.raises(ValueError, match="window=2.5 s does not fit"):
        FitProblem(log, window=2.5)
    with pytest.raises(ValueError, match="not positive"):
        FitProblem(log, initial=PAPER.replace(mu_n=0.0))
    with pytest.raises(ValueError, match="noise.joint_rate"):
        NoiseLevels(joint_rate=0.0)


# -- accuracy and the report ------------------------------------------------------------------


@pytest.mark.slow
def test_identified_coefficients_are_within_five_percent(fitted):
    assert fitted.converged, fitted.message
    identifiable = [e for e in fitted.estimates if e.identifiable]
    assert {"c_n", "mu_n", "c_n2", "lambda1", "lambda2"} <= {e.name for e in identifiable}
    for item in identifiable:
        truth = getattr(TRUTH, item.name)
        assert abs(item.value / truth - 1.0) < 0.05, (item.name, item.value, truth)
        assert item.half_width <= fitted.threshold
    # every fitted channel is explained down to the sensor noise
    for name, value in fitted.normalised_rms.items():
        assert 0.9 < value < 1.1, name
    assert 0.95 < fitted.noise_scale < 1.05


def test_intervals_and_identifiability_report_agree(fitted):
    inside = 0
    for item in fitted.estimates:
        low, high = item.interval
        assert low < item.value < high
        assert math.isclose(math.sqrt(low * high), item.value, rel_tol=1e-9)  # log-symmetric
        assert item.identifiable == (item.half_width <= fitted.threshold)
        inside += low <= getattr(TRUTH, item.name) <= high
        if not item.identifiable:  # a poorly determined combination leans on it
            assert any(abs(d.weights[item.name]) > 0.3 for d in fitted.poorly_determined)
    assert inside >= len(fitted.estimates) - 1
    sigma = fitted.singular_values
    assert np.all(np.diff(sigma) <= 0) and sigma.size == len(COEFFICIENTS)
    vt = fitted.singular_vectors
    assert np.allclose(vt @ vt.T, np.eye(sigma.size), atol=1e-10)


@pytest.mark.slow
def test_current_is_recovered(clean_run):
    truth = TRUTH.replace(current=(0.05, -0.03))
    run = synthetic_run(truth, duration=6.0)
    log = log_from_result(noisy_log(run, seed=2, recorded=TRUTH), "current")
    result = identify(log, coefficients=("c_n", "mu_n"), fit_current=True, window=2.0)
    for name, value in zip(("V_x", "V_y"), truth.current, strict=True):
        item = result.estimate(name)
        assert item.identifiable and abs(item.value - value) < 2e-3, item
        assert abs(item.value - value) < 1.5 * item.half_width  # about 3 sigma
    assert abs(result.estimate("c_n").value / truth.c_n - 1) < 0.01


@pytest.mark.slow
def test_written_files(fitted, tmp_path):
    written = write_identification(fitted, tmp_path / "out")
    record = json.loads(written["report"].read_text())
    assert set(record["coefficients"]) == set(COEFFICIENTS)
    assert record == json.loads(json.dumps(identification_record(fitted)))
    entry = record["coefficients"]["c_n"]
    assert entry["value"] == fitted.params.c_n and entry["unit"] == "N s/m"
    assert len(record["identifiability"]["singular_values"]) == len(COEFFICIENTS)
    assert set(record["residual_rms"]) == {"joint_angles", "joint_rates", "heading", "position"}
    scenario = load_scenario(written["scenario"])
    assert robot_params(scenario) == fitted.params
    assert written["figure"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# -- bad data -----------------------------------------------------------------------------------


def _run_dir(tmp_path, run, name, **changes):
    write_run(dataclasses.replace(run, **changes), tmp_path / name, plots=False)
    return tmp_path / name


@pytest.fixture(scope="module")
def short_run():
    return synthetic_run(TRUTH, duration=3.0)


def test_bad_logs_are_clear_errors(tmp_path, short_run):
    layout = StateLayout(PAPER.n_links)
    run = short_run
    csv = "timeseries.csv"
    cases = {}
    write_run(_sliced(run, 100), tmp_path / "short", plots=False)
    cases["too short"] = tmp_path / "short"
    cases["no excitation"] = _run_dir(
        tmp_path,
        run,
        "idle",
        states=np.tile(run.states[:1] * 0, (run.time.size, 1)),
        torques=np.zeros_like(run.torques),
    )
    nan_states = run.states.copy()
    nan_states[50, layout.position] = np.nan
    cases["NaN"] = _run_dir(tmp_path, run, "nan", states=nan_states)
    mrad = run.states.copy()
    mrad[:, layout.link_angles] *= 1000.0
    cases["mrad"] = _run_dir(tmp_path, run, "mrad", states=mrad)
    rates = run.states.copy()
    rates[:, layout.link_rates] *= 1000.0
    cases["mrad/s"] = _run_dir(tmp_path, run, "rates", states=rates)
    mm = run.states.copy()
    mm[:, layout.position] *= 1000.0
    cases["mm"] = _run_dir(tmp_path, run, "mm", states=mm)
    cases["ms"] = _run_dir(tmp_path, run, "ms", time=run.time * 1000.0)
    for problem, directory in cases.items():
        with pytest.raises(LogError, match=r"timeseries\.csv") as error:
            load_log(directory)
        assert problem.lower() in str(error.value).lower(), (problem, str(error.value))
        assert str(directory / csv) in str(error.value)
    with pytest.raises(LogError, match="does not exist"):
        load_log(tmp_path / "nowhere")


def test_cli_bad_data_exits_2_with_one_line(tmp_path, short_run, capsys):
    layout = StateLayout(PAPER.n_links)
    mrad = short_run.states.copy()
    mrad[:, layout.link_angles] *= 1000.0
    directory = _run_dir(tmp_path, short_run, "mrad", states=mrad)
    assert main(["identify", str(directory), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "mrad" in err[0]
    assert main(["identify", str(directory), "--out", str(tmp_path), "--fit", "c_x"]) == 2
    assert "--fit" in capsys.readouterr().err


@pytest.mark.slow
def test_cli_end_to_end(tmp_path, capsys):
    run = synthetic_run(TRUTH, duration=6.0)
    scenario = load_scenario("pd-lateral-undulation").with_overrides({"plant.drag_scale": 1.2})
    # the log records the true robot except for the three coefficients fitted, which start
    # at the paper's values (the fixed ones must be right: they are not fitted)
    recorded = TRUTH.replace(c_n=PAPER.c_n, mu_n=PAPER.mu_n, lambda2=PAPER.lambda2)
    write_run(
        noisy_log(run, seed=4, recorded=recorded), tmp_path / "run", scenario=scenario, plots=False
    )
    out = tmp_path / "fit"
    status = main(
        [
            "identify",
            str(tmp_path / "run"),
            "--out",
            str(out),
            "--window",
            "2",
            "--fit",
            "c_n,mu_n,lambda2",
            "--initial",
            "log",  # the fixed coefficients as the log records them (the design's are off)
        ]
    )
    assert status == 0, capsys.readouterr().err
    printed = capsys.readouterr().out
    assert "c_n" in printed and "results written to" in printed
    record = json.loads((out / "identified.json").read_text())
    assert set(record["coefficients"]) == {"c_n", "mu_n", "lambda2"}
    for name in ("c_n", "mu_n", "lambda2"):
        value = record["coefficients"][name]["value"]
        assert abs(value / getattr(TRUTH, name) - 1) < 0.05, name
    written = load_scenario(out / "scenario.toml")
    assert written["controller"] == "pd" and written["plant.drag_scale"] == 1.0
    assert written["robot.c_n"] == record["coefficients"]["c_n"]["value"]
    assert written["robot.c_t"] == recorded.c_t  # not fitted: kept at the starting value
    assert (out / "fit.png").stat().st_size > 0
