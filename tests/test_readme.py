"""The README works as written: every console command and Python snippet, in a fresh shell."""

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
BLOCK = re.compile(r"```(console|python)\n(.*?)```", re.S)
SET_UP = ("make demo", "make test")  # the set-up commands: the suite itself runs after them


def blocks(kind: str) -> list[str]:
    return [body for language, body in BLOCK.findall(README) if language == kind]


def commands() -> list[str]:
    lines = []
    for body in blocks("console"):
        for line in body.splitlines():
            command = line.split("  #", 1)[0].strip()
            if command and not command.startswith(SET_UP):
                lines.append(command)
    return lines


def test_the_readme_shows_its_commands():
    assert commands()[0] == "source .venv/bin/activate"
    assert len(commands()) >= 10 and len(blocks("python")) >= 1


@pytest.mark.slow
def test_every_console_command_runs_as_written(tmp_path):
    # one bash session, as a user types them: activation first, then each command in order
    venv = Path(sys.executable).parent.parent
    (tmp_path / ".venv").symlink_to(venv)
    script = "set -e\n" + "\n".join(
        f"echo {shlex.quote('$ ' + command)}\n{command}" for command in commands()
    )
    env = {
        key: value for key, value in os.environ.items() if key not in ("VIRTUAL_ENV", "PYTHONPATH")
    }
    env["MPLBACKEND"] = "Agg"
    done = subprocess.run(
        ["bash", "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "Traceback" not in done.stderr
    for path in ("results/paper-case1/summary.json", "results/mine/summary.json"):
        assert (tmp_path / path).is_file(), path
    assert (tmp_path / "results/paper-case1.gif").stat().st_size > 0
    assert list((tmp_path / "results/c").glob("*.c")) and list(
        (tmp_path / "results").glob("*/*.mcap")
    )


@pytest.mark.slow
@pytest.mark.parametrize("snippet", blocks("python"))
def test_every_python_snippet_runs_as_written(snippet, tmp_path):
    done = subprocess.run(
        [sys.executable, "-c", snippet], cwd=tmp_path, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr[-3000:]
    # the quick start's printed mean velocity is what its comment says: ~ [0.10, 0.00] m/s
    numbers = [float(v) for v in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", done.stdout)]
    assert len(numbers) == 2 and abs(numbers[0] - 0.10) < 0.01 and abs(numbers[1]) < 0.01
