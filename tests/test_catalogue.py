"""Run the catalogue of bad inputs (``tests/catalogue_cases.py``) and check each answer.

For every row: the outcome (a CLI exit status, or the exception type: ValueError or one of
uwsnake's documented subclasses, never a bare TypeError, KeyError, ...), that the message
names what is at fault, that the command line prints one ``error:`` line and no traceback,
and that a refused command leaves the files it was given as they were. Also: the
catalogue's page ``docs/reliability.md`` is the one ``benchmarks/reliability_table.py``
writes.
"""

from __future__ import annotations

import errno
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from catalogue_cases import CASES, OUTCOMES, Case, api_namespace, env_namespace
from uwsnake.cli import main
from uwsnake.experiments import ScenarioError, load_scenario, setup_run
from uwsnake.experiments.budget import MEMORY_ENV, TIME_ENV
from uwsnake.io import load as loaders
from uwsnake.io.journal import Journal, JournalMismatch
from uwsnake.io.load import RunDirectoryError
from uwsnake.sim import SimulationDiverged

ROOT = Path(__file__).resolve().parents[1]

#: Exception types the rows may expect; a row expecting ValueError accepts ValueError itself
#: and the subclasses uwsnake defines (ScenarioError, RunDirectoryError, ...), nothing else.
EXCEPTIONS = {
    "ValueError": ValueError,
    "ScenarioError": ScenarioError,
    "RunDirectoryError": RunDirectoryError,
    "JournalMismatch": JournalMismatch,
    "SimulationDiverged": SimulationDiverged,
}


def _params(kind: str) -> list:
    return [pytest.param(case, id=case.id) for case in CASES if case.kind == kind]


def test_the_catalogue_is_well_formed():
    ids = [case.id for case in CASES]
    assert len(ids) == len(set(ids)), "duplicate ids"
    assert len(CASES) >= 80
    for case in CASES:
        assert case.outcome in OUTCOMES, case.id
        assert case.kind in {"cli", "toml", "api", "env", "loader", "journal"}, case.id
        assert bool(case.name) == (case.outcome not in ("ok", "exit 0")), case.id
        assert not case.subprocess or case.kind == "cli", case.id


# -- fixtures: a valid run directory and the scratch files the rows name ---------------------


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A valid run directory (3 links, 0.1 s), written by ``uwsnake run``; never changed."""
    out = tmp_path_factory.mktemp("catalogue") / "run"
    code = main(
        ["run", "pd-lateral-undulation", "--set", "robot.n_links=3", *_QUICK, "--out", str(out)]
    )
    assert code == 0
    return out


_QUICK = ("--set", "duration=0.1", "--no-plots")


def _scratch(tmp_path: Path, run: Path) -> dict[str, str]:
    """Create the files the placeholders name; return the placeholder values."""
    (tmp_path / "plain.txt").write_text("not a scenario\n")
    (tmp_path / "empty").mkdir()
    (tmp_path / "dir.toml").mkdir()
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "notes.txt").write_text("keep me\n")
    (tmp_path / "latin1.toml").write_bytes(b"description = 'caf\xe9'\n")
    (tmp_path / "journal").mkdir()
    (tmp_path / "journal" / "journal.jsonl").write_text('{"format": 1, "config": {"a": 1}}\n')
    return {
        "run": str(run),
        "file": str(tmp_path / "plain.txt"),
        "empty": str(tmp_path / "empty"),
        "foreign": str(tmp_path / "foreign"),
        "cwd": str(tmp_path),
        "journal": str(tmp_path / "journal"),
        "latin1": str(tmp_path / "latin1.toml"),
    }


def _copy_run(run: Path, target: Path, edit=None) -> Path:
    shutil.copytree(run, target)
    if edit is not None:
        edit(target)
    return target


def _relink(file: Path, outside: Path) -> None:
    """Replace ``file`` by a symbolic link to an identical copy at ``outside``."""
    shutil.copyfile(file, outside)
    file.unlink()
    file.symlink_to(outside)


def _same_size_edit(file: Path) -> None:
    data = file.read_bytes()
    file.write_bytes(data.replace(b'"duration": 0.1', b'"duration": 0.2', 1))


#: Placeholders made only for the rows that name them: (tmp_path, valid run) -> path.
LAZY = {
    "junk_manifest": lambda tmp, run: _dir(tmp / "junk", {"manifest.json": b"{}", "notes": b"x"}),
    "empty_manifest": lambda tmp, run: _dir(
        tmp / "fake", {"manifest.json": b'{"format": 1, "files": {}}', "notes": b"x"}
    ),
    "summary_only": lambda tmp, run: _dir(tmp / "old", {"summary.json": b"{}", "notes": b"x"}),
    "cut_run": lambda tmp, run: _copy_run(
        run, tmp / "cut", lambda d: (d / "timeseries.csv").write_bytes(b"t\n")
    ),
    "edited_run": lambda tmp, run: _copy_run(
        run, tmp / "edited", lambda d: _same_size_edit(d / "summary.json")
    ),
    "linked_run": lambda tmp, run: _copy_run(
        run, tmp / "linked", lambda d: _relink(d / "summary.json", tmp / "elsewhere.json")
    ),
    "run_copy": lambda tmp, run: _copy_run(run, tmp / "copy"),
    "dangling": lambda tmp, run: _link(tmp / "dangling", tmp / "nowhere"),
    "loop": lambda tmp, run: _link(tmp / "loop", tmp / "loop"),
    "link_foreign": lambda tmp, run: _link(tmp / "to-foreign", tmp / "foreign"),
    "link_empty": lambda tmp, run: _link(tmp / "to-empty", tmp / "empty"),
    "link_file": lambda tmp, run: _link(tmp / "to-file", tmp / "plain.txt"),
    "link_run": lambda tmp, run: _link(tmp / "to-run", _copy_run(run, tmp / "real-run")),
    "fifo": lambda tmp, run: _fifo(tmp / "fifo.toml"),
    "fifo_journal": lambda tmp, run: _fifo(_dir(tmp / "sweep", {}) / "journal.jsonl").parent,
}


def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def _dir(path: Path, files: dict[str, bytes]) -> Path:
    path.mkdir()
    for name, data in files.items():
        (path / name).write_bytes(data)
    return path


def _link(path: Path, target: Path) -> Path:
    path.symlink_to(target)
    return path


def _lazy(argv: tuple[str, ...], tmp_path: Path, run: Path) -> dict[str, str]:
    """The lazy placeholders ``argv`` names, made now."""
    text = " ".join(argv)
    return {key: str(make(tmp_path, run)) for key, make in LAZY.items() if f"{{{key}}}" in text}


def _fill(argv: tuple[str, ...], values: dict[str, str]) -> list[str]:
    """``argv`` with the placeholders ``{run}``, ``{file}``, ... replaced."""
    filled = []
    for arg in argv:
        for key, value in values.items():
            arg = arg.replace("{" + key + "}", value)
        filled.append(arg)
    return filled


def _snapshot(*roots: Path) -> dict[str, bytes | None]:
    """Every path under ``roots`` with its content (None for a directory)."""
    seen = {}
    for root in roots:
        for top, dirs, files in os.walk(root):  # links are not followed (a loop, a dangling one)
            for name in sorted(dirs + files):
                path = Path(top) / name
                if path.is_symlink():
                    seen[str(path)] = ("link", os.readlink(path))
                elif path.is_fifo():
                    seen[str(path)] = "fifo"
                else:
                    seen[str(path)] = None if path.is_dir() else path.read_bytes()
    return seen


def _leftovers(root: Path) -> list[str]:
    """Temporary files or directories of uwsnake's writers under ``root``."""
    return [
        os.path.join(top, name)
        for top, dirs, files in os.walk(root)
        for name in dirs + files
        if ".partial-" in name or ".old-" in name or ".tmp" in name or name.endswith(".lock")
    ]


@pytest.fixture
def lock_holder(tmp_path):
    """Start a process holding the writer lock of ``tmp_path/locked``; yield its pid."""
    code = (
        "import sys; from pathlib import Path; from uwsnake.io.lock import writer_lock\n"
        f"with writer_lock(Path({str(tmp_path / 'locked')!r})):\n"
        "    print('held', flush=True); sys.stdin.read()"
    )
    process = subprocess.Popen(
        [sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        assert process.stdout.readline().strip() == "held"
        yield process.pid
    finally:
        process.communicate("", timeout=30)


def _expected_exit(case: Case) -> int:
    return int(case.outcome.removeprefix("exit "))


def _check_cli_answer(case: Case, code: object, err: str) -> None:
    assert "Traceback" not in err, err
    assert code == _expected_exit(case), (code, err)
    if code == 0:
        return
    lines = err.strip().splitlines()
    assert lines, "no message on stderr"
    assert case.name in err, (case.name, err)
    assert "error:" in lines[-1], err


def _run_cli(argv: list[str], capsys) -> tuple[object, str, bool]:
    """``main(argv)`` in-process: (exit status, stderr, whether argparse stopped it).

    Warnings are added to stderr as a real process would print them (pytest captures them).
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        try:
            code = main(argv)
            by_argparse = False
        except SystemExit as stop:  # argparse: usage and one error line, status 2
            code, by_argparse = stop.code, True
    shown = "".join(
        warnings.formatwarning(w.message, w.category, w.filename, w.lineno) for w in caught
    )
    return code, shown + capsys.readouterr().err, by_argparse


@pytest.fixture(autouse=True)
def default_budget(monkeypatch):
    """The default memory and time budget, whatever the environment sets."""
    for name in (MEMORY_ENV, TIME_ENV):
        monkeypatch.delenv(name, raising=False)


def _no_space(fd):
    raise OSError(errno.ENOSPC, "No space left on device")


def _check_partial_run(argv: list[str]) -> None:
    """A diverged run's directory holds its partial result, marked diverged."""
    if "--out" in argv:
        out = Path(argv[argv.index("--out") + 1])
        assert loaders.load_summary(out)["diverged"] is True
        assert loaders.load_run(out).time.size >= 1


@pytest.mark.parametrize("case", [c for c in _params("cli") if not c.values[0].file_size_limit])
def test_cli(case, run_dir, tmp_path, monkeypatch, capsys, request):
    monkeypatch.chdir(tmp_path)
    values = _scratch(tmp_path, run_dir) | _lazy(case.input, tmp_path, run_dir)
    if "{locked}" in " ".join(case.input):
        values["locked"] = str(tmp_path / "locked")
        holder = request.getfixturevalue("lock_holder")
    argv = _fill(case.input, values)
    before = _snapshot(tmp_path, run_dir)
    with pytest.MonkeyPatch.context() as patch:
        if case.fault == "ENOSPC":
            patch.setattr(os, "fsync", _no_space)
        code, err, by_argparse = _run_cli(argv, capsys)
    _check_cli_answer(case, code, err)
    if code != 0 and not by_argparse:  # uwsnake's own errors: exactly one line
        assert len(err.strip().splitlines()) == 1, err
    if "{locked}" in " ".join(case.input):
        assert f"process {holder}" in err, err  # the first writer, named
    if code == 2:
        now = _snapshot(tmp_path, run_dir)
        if "{locked}" in " ".join(case.input):  # the holder's lock file is its own
            now = {k: v for k, v in now.items() if not k.endswith(".locked.lock")}
            before = {k: v for k, v in before.items() if not k.endswith(".locked.lock")}
        assert now == before, "a refused command changed files"
    if code == 3:
        _check_partial_run(argv)
    if case.fault:
        assert _leftovers(tmp_path) == [], "a failed write left temporary files"


_MAIN = "import sys; from uwsnake.cli import main; sys.exit(main())"
SUBPROCESS_CASES = [pytest.param(case, id=case.id) for case in CASES if case.subprocess]


@pytest.mark.slow
@pytest.mark.parametrize("case", SUBPROCESS_CASES)
def test_cli_in_a_real_process(case, run_dir, tmp_path):
    values = _scratch(tmp_path, run_dir) | _lazy(case.input, tmp_path, run_dir)
    argv = _fill(case.input, values)
    env = {k: v for k, v in os.environ.items() if k not in (MEMORY_ENV, TIME_ENV)}
    env["MPLBACKEND"] = "Agg"
    script = Path(sys.executable).with_name("uwsnake")  # the installed command
    command = [str(script)] if script.is_file() else [sys.executable, "-c", _MAIN]
    before = _snapshot(tmp_path, run_dir)
    done = subprocess.run(
        [*command, *argv],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=_file_size_limit(case.file_size_limit),  # noqa: PLW1509 - one call, no threads
    )
    _check_cli_answer(case, done.returncode, done.stderr)
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert done.stderr.startswith("error: ")
    if case.file_size_limit:
        assert _leftovers(tmp_path) == [], "a failed write left temporary files"
        if done.returncode == 2:
            assert _snapshot(tmp_path, run_dir) == before, "a failed write changed files"


def _file_size_limit(limit: int):
    """A ``preexec_fn`` limiting the files of the child to ``limit`` bytes (0: none)."""
    if not limit:
        return None

    def limit_files():
        import resource

        resource.setrlimit(
            resource.RLIMIT_FSIZE, (limit, resource.getrlimit(resource.RLIMIT_FSIZE)[1])
        )

    return limit_files


# -- scenario files ---------------------------------------------------------------------------


@pytest.mark.parametrize("case", _params("toml"))
def test_toml(case, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "case.toml"
    data = case.input.encode("utf-8") if isinstance(case.input, str) else case.input
    path.write_bytes(data)
    out = tmp_path / "out"
    code, err, _ = _run_cli(["run", str(path), *_QUICK, "--out", str(out)], capsys)
    _check_cli_answer(case, code, err)
    if code == 0:
        assert (out / "manifest.json").is_file()
        return
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists()
    # the same file through the Python API: a ScenarioError with the same message
    with pytest.raises(ScenarioError) as info:
        setup_run(load_scenario(path))
    assert case.name in str(info.value)


# -- the Python API and the Gymnasium environment ---------------------------------------------


def _check_raised(case: Case, run) -> None:
    if case.outcome == "ok":
        run()
        return
    expected = EXCEPTIONS.get(case.outcome)
    if expected is None:  # ResetNeeded: gymnasium's own, documented by Env.step
        import gymnasium

        expected = gymnasium.error.ResetNeeded
    with pytest.raises(Exception) as info:
        run()
    error = info.value
    assert isinstance(error, expected), f"{type(error).__name__}: {error}"
    if expected is ValueError:  # ValueError itself or a subclass uwsnake defines
        assert type(error) is ValueError or type(error).__module__.startswith("uwsnake"), (
            f"{type(error).__module__}.{type(error).__name__}: {error}"
        )
    assert case.name in str(error), str(error)
    assert "\n" not in str(error), "the message is not one line"


@pytest.fixture(scope="module")
def api():
    return api_namespace()


@pytest.mark.parametrize("case", _params("api"))
def test_api(case, api):
    _check_raised(case, lambda: eval(case.input, dict(api)))  # noqa: S307 - the table's own text


@pytest.mark.parametrize("case", _params("env"))
def test_env(case):
    pytest.importorskip("gymnasium")
    names = env_namespace()
    _check_raised(case, lambda: eval(case.input, names))  # noqa: S307 - the table's own text


# -- loaders and the sweep journal ------------------------------------------------------------


def _edited_run(case: Case, run: Path, tmp_path: Path) -> Path:
    spec = case.input
    if spec.directory == "missing":
        return tmp_path / "missing"
    if spec.directory == "file":
        (tmp_path / "plain.txt").write_text("x\n")
        return tmp_path / "plain.txt"
    if spec.directory == "empty":
        (tmp_path / "empty").mkdir()
        return tmp_path / "empty"
    target = tmp_path / "run"
    shutil.copytree(run, target)
    for edit in spec.edits:
        file = target / edit.file
        if edit.action == "delete":
            file.unlink()
        elif edit.action == "write":
            file.write_bytes(edit.data)
        elif edit.action == "cut":
            file.write_bytes(file.read_bytes()[: edit.data])
        elif edit.action == "link":
            _relink(file, tmp_path / f"outside-{edit.file}")
        elif edit.action == "fifo":
            file.unlink()
            os.mkfifo(file)
        else:
            old, new = edit.data
            data = file.read_bytes()
            assert old in data, f"{edit}: {old!r} not in {edit.file}"
            file.write_bytes(data.replace(old, new, 1))
    return target


@pytest.mark.parametrize("case", _params("loader"))
def test_loader(case, run_dir, tmp_path):
    path = _edited_run(case, run_dir, tmp_path)
    loader = getattr(loaders, case.input.loader)
    _check_raised(case, lambda: loader(path))
    if case.outcome != "ok":  # uwsnake's words, not numpy's advice
        with pytest.raises(Exception) as info:
            loader(path)
        assert "usecols" not in str(info.value)


@pytest.mark.parametrize("case", _params("journal"))
def test_journal(case, tmp_path):
    path = tmp_path / "journal.jsonl"
    path.write_bytes(case.input)

    def open_journal():
        Journal(path, {"a": 1}).close()

    _check_raised(case, open_journal)
    if case.outcome != "ok":
        assert path.read_bytes() == case.input, "a refused journal was changed"


def test_a_valid_run_directory_loads(run_dir):
    # the loader rows fail because of their edits, not because the fixture is broken
    result = loaders.load_run(run_dir)
    assert result.params.n_links == 3
    assert json.loads((run_dir / "summary.json").read_text())["parameters"]["n_links"] == 3


# -- the page ---------------------------------------------------------------------------------


def _generator():
    spec = importlib.util.spec_from_file_location(
        "reliability_table", ROOT / "benchmarks" / "reliability_table.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_reliability_page_is_generated_from_the_catalogue():
    page = (ROOT / "docs" / "reliability.md").read_text(encoding="utf-8")
    assert page == _generator().render(), (
        "run `python benchmarks/reliability_table.py` to update docs/reliability.md"
    )


def test_the_page_lists_every_row():
    table = _generator().table()
    for case in CASES:
        assert f"`{case.id}`" in table, case.id
