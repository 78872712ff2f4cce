"""Release hygiene: the version on the command line, py.typed in the wheel, old call forms."""

import importlib.metadata
import pathlib
import re
import shutil
import subprocess
import sys
import warnings
import zipfile

import numpy as np
import pytest

from uwsnake.cli import main
from uwsnake.control.l1 import L1AdaptiveController

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_version_option_prints_the_distribution_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"uwsnake {importlib.metadata.version('uwsnake')}"


def test_wheel_ships_py_typed_and_the_builtin_scenarios(tmp_path):
    # the wheel is built from a copy of the sources, so the worktree gets no build/ directory
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, tmp_path / name)
    shutil.copytree(ROOT / "src", tmp_path / "src", ignore=shutil.ignore_patterns("__pycache__"))
    try:
        setuptools_major = int(importlib.metadata.version("setuptools").split(".")[0])
    except importlib.metadata.PackageNotFoundError:  # a venv of Python >= 3.12 has none
        setuptools_major = 0
    # the venv's own setuptools when it is new enough (no download), else an isolated build
    isolation = ["--no-build-isolation"] if setuptools_major >= 77 else []
    done = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", ".", "--no-deps", "-q", "-w", "dist", *isolation],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    (wheel,) = (tmp_path / "dist").glob("uwsnake-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "uwsnake/py.typed" in names
    builtin = {p.name for p in (ROOT / "src/uwsnake/experiments/builtin").glob("*.toml")}
    assert {f"uwsnake/experiments/builtin/{name}" for name in builtin} <= names


A = np.array([[0.0, 1.0], [-4.0, -4.0]])
FILTER = ([100.0], [1.0, 20.0, 100.0])


def test_l1_constructor_keeps_the_0_1_positional_form_with_a_deprecation_warning():
    new = L1AdaptiveController(A, [0.0, 1.0], c=[1.0, 0.0], sample_time=0.01, C1=FILTER, C2=FILTER)
    with pytest.warns(DeprecationWarning, match=r"c, Ts, C1, C2 .*sample_time="):
        old = L1AdaptiveController(A, [0.0, 1.0], [1.0, 0.0], 0.01, FILTER, FILTER)
    with pytest.warns(DeprecationWarning, match="Ts"):
        renamed = L1AdaptiveController(
            A, [0.0, 1.0], c=[1.0, 0.0], Ts=0.01, C1=FILTER, C2=FILTER, law="exact"
        )
    x, r = np.array([0.1, -0.2]), np.array([0.3])
    for ctrl in (new, old, renamed):
        ctrl.reset(np.zeros(2))
    expected = [new.update(x, r) for _ in range(3)]
    for ctrl in (old, renamed):
        assert np.array_equal([ctrl.update(x, r) for _ in range(3)], expected)


def test_l1_constructor_new_form_does_not_warn_and_rejects_clashes():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        L1AdaptiveController(A, [0.0, 1.0], c=[1.0, 0.0], sample_time=0.01, C1=FILTER, C2=None)
    with pytest.raises(TypeError, match="multiple values for argument 'c'"):
        L1AdaptiveController(A, [0.0, 1.0], [1.0, 0.0], c=[1.0, 0.0])
    with pytest.raises(TypeError, match="both 'Ts' and 'sample_time'"):
        L1AdaptiveController(A, [0.0, 1.0], c=[1.0, 0.0], Ts=0.01, sample_time=0.01)
    with pytest.raises(TypeError, match="at most 8 positional"):
        L1AdaptiveController(A, [0.0, 1.0], *range(7))


def test_readme_pictures_are_in_the_repository_and_small():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for name in ("swimming.gif", "tracking.png"):
        path = ROOT / "docs" / "_static" / name
        assert f"docs/_static/{name}" in readme, name
        assert 0 < path.stat().st_size < 400_000, (name, path.stat().st_size)
    from PIL import Image

    with Image.open(ROOT / "docs" / "_static" / "swimming.gif") as gif:
        assert gif.n_frames >= 20  # an animation, not a still
    # drawn by a script in the repository, from a named scenario
    assert "paper-case1" in (ROOT / "docs" / "readme_figures.py").read_text(encoding="utf-8")


def test_changelog_keeps_a_changelog_with_an_unreleased_section():
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert "## [Unreleased]" in text and "## [0.1.0]" in text
    assert "keepachangelog.com" in text
    assert "L1AdaptiveController" in text.split("### Deprecated", 1)[1]


def test_make_demo_says_which_scenario_it_runs_and_installs_the_runtime_only():
    makefile = (ROOT / "Makefile").read_text(encoding="utf-8")
    demo = makefile.split("\ndemo:", 1)[1].split("\n\n", 1)[0]
    scenario = re.search(r"^DEMO_SCENARIO := (\S+)$", makefile, re.M).group(1)
    assert scenario == "paper-case1"  # the scenario the README's Use section is about
    assert "$(RUNTIME_STAMP)" in demo.splitlines()[0] and "echo" in demo
    test = makefile.split("\ntest:", 1)[1].splitlines()[0]
    assert "$(STAMP)" in test and '".[dev]"' in makefile.split("$(STAMP): ", 1)[1]
