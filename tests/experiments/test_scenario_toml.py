"""Tests of ``scenario.toml`` in a run directory: only the tables the run uses, loads back."""

from __future__ import annotations

import tomllib

import pytest

from uwsnake.cli import main
from uwsnake.experiments import load_scenario, run_scenario
from uwsnake.experiments.registry import SECTIONS, sections
from uwsnake.io.rundir import write_run

SCENARIO_WIDE = {name for name in SECTIONS if name}


def _tables(text: str) -> set[str]:
    return {key for key, value in tomllib.loads(text).items() if isinstance(value, dict)}


def test_orientation_l1_run_writes_its_tables_only_and_loads_back(tmp_path):
    scenario = load_scenario("paper-orientation").with_overrides(["duration=0.5"])
    write_run(run_scenario(scenario), tmp_path, scenario=scenario, plots=False)
    file = tmp_path / "scenario.toml"
    tables = _tables(file.read_text(encoding="utf-8"))
    assert {"l1", "orientation"} <= tables
    assert not tables & {"mrac", "pd", "heading", "los", "sliding_mode", "computed_torque"}
    assert tables == SCENARIO_WIDE | {"l1", "orientation"}
    assert load_scenario(str(file)).values == scenario.values


@pytest.mark.parametrize(
    ("name", "overrides", "own"),
    [
        ("paper-case1", [], {"l1"}),
        ("pd-lateral-undulation", [], {"pd"}),
        ("pd-lateral-undulation", ["controller='mrac'"], {"mrac"}),
        ("heading-step", [], {"heading", "orientation", "pd"}),  # the schedule and heading.joint
        ("heading-step", ["heading.joint='l1'"], {"heading", "orientation", "l1"}),
        ("los-straight-current", [], {"los", "orientation", "l1"}),  # los.direction's
        # under LOS the heading law reads no schedule
        ("los-straight-current", ["los.direction='heading_p'"], {"los", "heading", "pd"}),
    ],
)
def test_each_controller_writes_the_tables_it_reads(name, overrides, own):
    scenario = load_scenario(name).with_overrides(overrides) if overrides else load_scenario(name)
    assert scenario.used_sections() == frozenset({"", *SCENARIO_WIDE, *own})
    text = scenario.to_toml()
    assert _tables(text) == SCENARIO_WIDE | own
    reloaded = type(scenario).from_dict(tomllib.loads(text))
    assert reloaded.values == scenario.values  # the tables left out are at their defaults


def test_a_key_set_in_an_unused_table_is_not_written():
    scenario = load_scenario("paper-case1").with_overrides(["mrac.bandwidth=7"])
    assert "mrac" not in _tables(scenario.to_toml())
    reloaded = type(scenario).from_dict(tomllib.loads(scenario.to_toml()))
    differs = {path for path in scenario.values if reloaded.values[path] != scenario.values[path]}
    assert differs == {"mrac.bandwidth"}  # the run does not read it
    assert _tables(scenario.to_toml(every_section=True)) == set(sections()) - {""}


def test_show_still_lists_every_table(capsys):
    assert main(["show", "paper-orientation"]) == 0
    printed = capsys.readouterr().out
    assert _tables(printed.split("\n", 1)[1]) == set(sections()) - {""}
