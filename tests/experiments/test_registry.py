"""A user-defined controller added through the public registry only."""

from dataclasses import dataclass

import numpy as np
import pytest

import uwsnake.experiments.benchmark as benchmark_module
from uwsnake.control.base import Controller
from uwsnake.experiments import (
    CONTROLLERS,
    JOINT_CONTROLLERS,
    SCHEMA,
    ControllerParts,
    ScenarioError,
    load_scenario,
    register_controller,
    run_scenario,
    setting,
    setup_run,
    unregister_controller,
)
from uwsnake.experiments.benchmark import run_benchmark
from uwsnake.experiments.builders.joint import PDConfig
from uwsnake.models.chain import chain_matrices


@dataclass(frozen=True)
class ToyConfig:
    gain: float = setting(2.0, "N m/rad", doc="toy proportional gain k", positive=True)


class ToyP(Controller):
    """P-only joint control ``u = k (phi_ref - phi)``."""

    def __init__(self, n_links, sample_time, gain):
        self.sample_time = sample_time
        self.gain = gain
        self._d = np.asarray(chain_matrices(n_links).D)
        self._n = n_links

    def reset(self, t0, x0, reference):
        pass

    def update(self, t, x, reference):
        return self.gain * (reference.joint_angles - self._d @ x[: self._n])


def build_toy(scenario, context):
    return ControllerParts(ToyP(context.nominal.n_links, scenario.sample_time, scenario.toy.gain))


@pytest.fixture
def toy():
    register_controller("toy", build_toy, config=ToyConfig, joint=True)
    try:
        yield
    finally:
        unregister_controller("toy")


def toy_scenario(tmp_path, body):
    path = tmp_path / "toy.toml"
    path.write_text(f'name = "toy"\ncontroller = "toy"\nduration = 1.0\n{body}')
    return load_scenario(path)


def test_toy_scenario_loads_validates_and_runs(toy, tmp_path):
    scenario = toy_scenario(tmp_path, "[toy]\ngain = 3.0\n")
    assert "toy.gain" in SCHEMA and SCHEMA["toy.gain"].unit == "N m/rad"
    assert scenario["toy.gain"] == scenario.toy.gain == scenario.section("toy").gain == 3.0
    assert isinstance(setup_run(scenario).controller, ToyP)
    result = run_scenario(scenario)
    # straight at rest at t = 0: u = k phi_ref(0)
    np.testing.assert_allclose(result.torques[0], 3.0 * result.joint_references[0])
    assert np.all(np.isfinite(result.torques))


@pytest.mark.parametrize(
    ("body", "match"),
    [
        ("[toy]\ngian = 3.0\n", "unknown scenario key 'toy.gian'; did you mean 'toy.gain'"),
        ("[toy]\ngain = -1.0\n", "toy.gain=-1.0 must be > 0"),
        ('[toy]\ngain = "fast"\n', "toy.gain='fast'"),
    ],
)
def test_toy_keys_are_checked(toy, tmp_path, body, match):
    with pytest.raises(ScenarioError, match=match):
        toy_scenario(tmp_path, body)


def test_toy_is_a_joint_controller_of_the_benchmark(toy):
    assert "toy" in CONTROLLERS and "toy" in list(JOINT_CONTROLLERS)
    assert "toy" in benchmark_module.JOINT_CONTROLLERS
    (row,) = run_benchmark(["toy"], ["paper-case3"], duration=0.5, workers=1)
    assert row["controller"] == "toy" and not row["diverged"]


def test_registering_twice_or_over_a_table_is_refused(toy):
    with pytest.raises(ValueError, match="'toy' is already registered"):
        register_controller("toy", build_toy, config=ToyConfig)
    with pytest.raises(ValueError, match="section='pd' is taken"):
        register_controller("other", build_toy, config=PDConfig, section="pd")
    with pytest.raises(ValueError, match="builder"):
        register_controller("other", None)
    assert "other" not in CONTROLLERS


def test_after_unregistering_toy_is_an_error_naming_the_choices(tmp_path):
    register_controller("toy", build_toy, config=ToyConfig)
    unregister_controller("toy")
    with pytest.raises(ScenarioError, match=r"controller='toy' is not one of \['pd', 'l1'"):
        toy_scenario(tmp_path, "")
    with pytest.raises(ScenarioError, match="unknown scenario key 'toy'"):
        toy_scenario(tmp_path, "[toy]\ngain = 3.0\n")
    assert "toy.gain" not in SCHEMA
    with pytest.raises(ValueError, match="'toy' is not registered"):
        unregister_controller("toy")


def build_toy_wrapper(scenario, context):
    return build_toy(scenario, context)


def test_a_wrapping_controller_writes_the_tables_of_the_one_it_wraps(toy):
    """The registry entry's ``wraps`` is how ``used_sections`` follows a chain of wrappers."""
    register_controller(
        "toy_wrapper", build_toy_wrapper, joint=False, wraps=lambda scenario, outer: ("toy", ())
    )
    try:
        scenario = load_scenario("pd-lateral-undulation").with_overrides(
            {"controller": "toy_wrapper", "toy.gain": 3.0}
        )
        assert "toy" in scenario.used_sections()
        assert "pd" not in scenario.used_sections()
        assert "[toy]" in scenario.to_toml()
        with pytest.raises(ValueError, match="wraps=3 is not callable"):
            register_controller("other", build_toy, wraps=3)
    finally:
        unregister_controller("toy_wrapper")


@pytest.mark.parametrize(
    ("old", "name", "new"),
    [
        ("uwsnake.experiments.scenario", "setup_run", "uwsnake.experiments.assembly"),
        ("uwsnake.experiments.scenario", "robot_params", "uwsnake.experiments.assembly"),
        ("uwsnake.experiments.scenario", "run_scenario", "uwsnake.experiments.running"),
        ("uwsnake.experiments.builders", "PDConfig", "uwsnake.experiments.builders.joint"),
        ("uwsnake.experiments.baselines", "MRACConfig", "uwsnake.experiments.builders.baselines"),
        ("uwsnake.experiments.direction", "LOSConfig", "uwsnake.experiments.builders.direction"),
    ],
)
def test_moved_names_load_from_their_old_module_with_a_deprecation_warning(old, name, new):
    import importlib

    with pytest.warns(DeprecationWarning, match=f"{old}.{name} moved to {new}.{name}"):
        value = getattr(importlib.import_module(old), name)
    assert value is getattr(importlib.import_module(new), name)
