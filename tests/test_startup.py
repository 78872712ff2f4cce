"""Start-up: ``import uwsnake`` and the CLI's help load none of the heavy dependencies."""

import subprocess
import sys

import pytest

HEAVY = ("numba", "control", "matplotlib", "scipy.signal", "scipy.integrate", "gymnasium")


def loaded_after(code: str) -> set[str]:
    probe = f"{code}\nimport sys\nprint(' '.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return set(out.stdout.split())


def test_import_uwsnake_loads_nothing_heavy():
    assert not loaded_after("import uwsnake") & set(HEAVY)


@pytest.mark.slow
def test_a_public_name_loads_what_it_needs():
    assert "numba" in loaded_after("from uwsnake import simulate")


@pytest.mark.parametrize("argv", [["--help"], ["list"]])
def test_the_cli_help_and_list_load_nothing_heavy(argv):
    code = (
        "import contextlib, io\n"
        "from uwsnake.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        f"        main({argv!r})\n"
        "    except SystemExit:\n"
        "        pass\n"
    )
    assert not loaded_after(code) & set(HEAVY)


@pytest.mark.slow
def test_a_sweep_of_a_paper_case_loads_only_what_it_simulates_with():
    # the work of each sample, in the process that runs it: the parser, the scenario, the
    # design and a short run (no figures); scipy.signal/optimize/integrate load ~0.8 s more
    code = (
        "from uwsnake.cli import build_parser\n"
        "from uwsnake.experiments import load_scenario, run_scenario\n"
        "build_parser('sweep')\n"
        "run_scenario(load_scenario('paper-case1').with_overrides({'duration': 0.1}))\n"
    )
    unused = {"control", "matplotlib", "scipy.signal", "scipy.integrate", "scipy.optimize"}
    assert not loaded_after(code) & unused
