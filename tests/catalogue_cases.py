"""The catalogue of bad inputs: one row per input and what uwsnake must answer.

Every row names its input, where it goes in (``kind``), the outcome (a CLI exit status, an
exception type, or ``ok``) and a text the message must hold (the key, file or parameter at
fault). ``tests/test_catalogue.py`` runs every row; ``benchmarks/reliability_table.py`` writes
the table of ``docs/reliability.md`` from it.

Kinds and what ``input`` is:

``cli``
    The argument list of ``uwsnake`` (:func:`uwsnake.cli.main`). Placeholders: ``{run}`` a
    valid run directory, ``{file}`` a plain file, ``{empty}`` an empty directory, ``{foreign}``
    a non-empty directory that is no run directory, ``{cwd}`` the working directory (which
    also holds ``dir.toml``, a directory),
    ``{journal}`` a sweep directory whose journal belongs to another sweep, ``{latin1}`` a
    scenario file in Latin-1.
``toml``
    The text (or bytes) of a scenario file, run as ``uwsnake run FILE`` (the file is
    ``case.toml``) and loaded with :func:`uwsnake.experiments.load_scenario`.
``api``, ``env``
    A Python expression, evaluated in :func:`api_namespace` (``env``: :func:`env_namespace`).
``loader``
    A :class:`Load`: a run directory changed by its :class:`Edit` s, then read.
``journal``
    The bytes of a sweep journal, opened with :class:`uwsnake.io.journal.Journal`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "CASES",
    "OUTCOMES",
    "Case",
    "Edit",
    "Load",
    "api_namespace",
    "env_namespace",
    "shown_input",
]

#: The outcomes a row may expect: CLI exit statuses, exception names, or success.
OUTCOMES = (
    "exit 0",
    "exit 1",
    "exit 2",
    "exit 3",
    "ok",
    "ValueError",
    "ScenarioError",
    "RunDirectoryError",
    "JournalMismatch",
    "SimulationDiverged",
    "ResetNeeded",
)


@dataclass(frozen=True)
class Edit:
    """One change to a file of a run directory before it is loaded.

    ``action`` is ``"delete"``, ``"write"`` (``data`` replaces the file), ``"cut"`` (keep the
    first ``data`` bytes), ``"replace"`` (``data = (old, new)``, once), ``"link"`` (the
    file becomes a symbolic link to an identical copy outside the run directory) or
    ``"fifo"`` (a named pipe in its place, which a reader would wait on forever).
    """

    file: str
    action: str
    data: object = None

    def __str__(self) -> str:
        if self.action == "delete":
            return f"{self.file} deleted"
        if self.action == "cut":
            return f"{self.file} cut to {self.data} bytes"
        if self.action == "link":
            return f"{self.file} a symbolic link to a copy outside"
        if self.action == "fifo":
            return f"{self.file} a FIFO"
        if self.action == "write":
            return f"{self.file} = {_short(self.data)}"
        old, new = self.data
        return f"{self.file}: {_short(old)} -> {_short(new)}"


@dataclass(frozen=True)
class Load:
    """Read a valid run directory with ``loader`` after applying ``edits`` to it.

    ``loader`` is ``"load_run"`` or ``"load_summary"`` (:mod:`uwsnake.io.load`);
    ``directory`` replaces the run directory by a path relative to a scratch directory
    (``"missing"``: none there; ``"file"``: a plain file).
    """

    loader: str
    edits: tuple[Edit, ...] = ()
    directory: str | None = None

    def __str__(self) -> str:
        if self.directory == "missing":
            target = "a directory that does not exist"
        elif self.directory == "file":
            target = "a plain file"
        elif self.directory == "empty":
            target = "an empty directory"
        else:
            target = "run dir with " + "; ".join(str(edit) for edit in self.edits)
        return f"{self.loader}({target})"


@dataclass(frozen=True)
class Case:
    """One bad input and what uwsnake must answer.

    Attributes
    ----------
    id : str
        Unique, also the pytest id.
    kind : {"cli", "toml", "api", "env", "loader", "journal"}
        Where the input goes in (module docstring).
    input : object
        The input, as the kind says.
    outcome : str
        One of :data:`OUTCOMES`.
    name : str
        Text the message must hold (the key, parameter or file at fault); ``""`` for ``ok``.
    shown : str
        How the docs show the input (default: from ``input``).
    subprocess : bool
        Also run it as a real ``uwsnake`` process (``cli`` rows).
    fault : str
        ``"ENOSPC"``: every ``fsync`` fails with "No space left on device" while the row runs
        (in-process ``cli`` rows), as a full disk reports a write it could not keep.
    file_size_limit : int
        Run only as a real process whose files may not grow beyond this many bytes
        (``RLIMIT_FSIZE``: a write past it fails with EFBIG, "File too large").
    """

    id: str
    kind: str
    input: object
    outcome: str
    name: str
    shown: str = ""
    subprocess: bool = False
    fault: str = ""
    file_size_limit: int = 0


def _short(value: object, limit: int = 40) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def shown_input(case: Case) -> str:
    """The input of ``case`` as one line of text for the docs."""
    if case.shown:
        return case.shown
    if case.kind == "cli":
        args = list(case.input)
        for i in range(len(args) - len(QUICK), -1, -1):  # QUICK is shown as "…"
            if tuple(args[i : i + len(QUICK)]) == QUICK:
                args[i : i + len(QUICK)] = ["…"]
        shown = " ".join(["uwsnake", *(_quote(arg) for arg in args)])
        if case.fault:
            shown += f" (every fsync fails: {case.fault})"
        if case.file_size_limit:
            shown += f" (files limited to {case.file_size_limit} B)"
        return shown
    if case.kind == "toml":
        text = case.input if isinstance(case.input, str) else repr(case.input)
        return text.strip().replace("\n", " ⏎ ") if text else "(empty file)"
    return str(case.input)


def _quote(arg: str) -> str:
    if arg == "" or not arg.isprintable():
        return repr(arg)
    if len(arg) > 60:
        return _short(arg, 60)
    return f"'{arg}'" if any(c in arg for c in " ()*;") else arg


RUN = ("run", "pd-lateral-undulation")
#: A short run: tiny duration, no figures.
QUICK = ("--set", "duration=0.1", "--no-plots")


def _run(*settings: str, extra: tuple[str, ...] = ()) -> tuple[str, ...]:
    """``uwsnake run pd-lateral-undulation`` with ``--set`` of each setting, short."""
    sets = tuple(part for setting in settings for part in ("--set", setting))
    return (*RUN, *QUICK, *sets, *extra)


CLI_CASES = [
    # -- the command line itself ------------------------------------------------------------
    Case("cli-no-command", "cli", (), "exit 2", "the following arguments are required"),
    Case("cli-unknown-command", "cli", ("fly",), "exit 2", "invalid choice: 'fly'"),
    Case("run-no-scenario", "cli", ("run",), "exit 2", "scenario"),
    Case("run-unknown-scenario", "cli", ("run", "nosuch"), "exit 2", "'nosuch'", subprocess=True),
    Case("run-scenario-dotdot", "cli", ("run", "../x"), "exit 2", "'../x'"),
    Case("run-scenario-not-toml", "cli", ("run", "{file}"), "exit 2", "plain.txt"),
    Case(
        "run-scenario-latin1", "cli", ("run", "{latin1}"), "exit 2", "latin1.toml", subprocess=True
    ),
    Case("run-scenario-directory", "cli", ("run", "dir.toml"), "exit 2", "'dir.toml'"),
    Case("run-scenario-missing-file", "cli", ("run", "missing.toml"), "exit 2", "missing.toml"),
    # -- bad --set ----------------------------------------------------------------------------
    Case(
        "set-unknown-key", "cli", _run("durtion=1"), "exit 2", "'durtion'; did you mean 'duration'"
    ),
    Case("set-no-equals", "cli", (*RUN, "--set", "duration"), "exit 2", "--set 'duration'"),
    Case("set-not-a-number", "cli", _run("duration=abc"), "exit 2", "duration='abc'"),
    Case("set-negative-duration", "cli", _run("duration=-1"), "exit 2", "duration=-1.0"),
    Case("set-nan", "cli", _run("duration=nan"), "exit 2", "duration=nan", subprocess=True),
    Case("set-inf", "cli", _run("duration=inf"), "exit 2", "duration=inf"),
    Case("set-inf-string", "cli", _run('duration="inf"'), "exit 2", "duration='inf'"),
    Case("set-division-by-zero", "cli", _run("duration=1/0"), "exit 2", "duration='1/0'"),
    Case("set-overflow", "cli", _run("duration=pi**1000"), "exit 2", "duration='pi**1000'"),
    Case(
        "set-deep-expression",
        "cli",
        _run("duration=" + "-" * 100_000 + "1"),
        "exit 2",
        "at most 200",
        shown="uwsnake run ... --set duration=<100000 minus signs>1",
    ),
    Case("set-duration-not-multiple", "cli", _run("duration=0.105"), "exit 2", "duration=0.105"),
    Case("set-duration-huge", "cli", _run("duration=1e9"), "exit 2", "duration=1e+09"),
    Case("set-sample-time-zero", "cli", _run("sample_time=0"), "exit 2", "sample_time=0.0"),
    Case("set-seed-negative", "cli", _run("seed=-1"), "exit 2", "seed=-1"),
    Case("set-seed-float", "cli", _run("seed=1.5"), "exit 2", "seed=1.5"),
    Case("seed-option-negative", "cli", (*RUN, *QUICK, "--seed", "-1"), "exit 2", "seed=-1"),
    Case("set-unknown-controller", "cli", _run("controller=pid"), "exit 2", "did you mean 'pd'"),
    Case("set-unknown-gait", "cli", _run("gait.kind=sine"), "exit 2", "gait.kind='sine'"),
    Case("set-name-dotdot", "cli", _run("name=../x"), "exit 2", "name='../x'"),
    Case("set-name-hidden", "cli", _run("name=.hidden"), "exit 2", "name='.hidden'"),
    Case("set-name-nul", "cli", _run("name=a\0b"), "exit 2", "name='a\\x00b'"),
    Case("set-name-empty", "cli", _run("name="), "exit 2", "name=''"),
    Case("set-name-long", "cli", _run("name=" + "x" * 201), "exit 2", "at most 200"),
    Case("set-links-one", "cli", _run("robot.n_links=1"), "exit 2", "robot.n_links=1"),
    Case("set-links-bool", "cli", _run("robot.n_links=true"), "exit 2", "robot.n_links=True"),
    Case(
        "set-links-huge", "cli", _run("robot.n_links=1000000"), "exit 2", "robot.n_links=1000000"
    ),
    Case("set-table-as-value", "cli", _run("robot=1"), "exit 2", "'robot' is a table"),
    Case(
        "set-key-as-table",
        "cli",
        _run("robot.current={x=1}"),
        "exit 2",
        "'robot.current' is a key",
    ),
    Case("set-vector-size", "cli", _run("robot.current=[1]"), "exit 2", "robot.current=[1]"),
    Case("set-vector-scalar", "cli", _run("robot.current=1"), "exit 2", "robot.current=1"),
    Case("set-vector-entry", "cli", _run("robot.current=[1,'a']"), "exit 2", "robot.current[1]"),
    Case("set-bool-as-int", "cli", _run("l1.unmatched=1"), "exit 2", "l1.unmatched=1"),
    Case(
        "set-initial-nan", "cli", _run("initial.position=[nan,0]"), "exit 2", "initial.position[0]"
    ),
    Case(
        "set-link-length-huge",
        "cli",
        _run("robot.link_length=1e300"),
        "exit 2",
        "link_length=1e+300",
    ),
    Case(
        "set-efficiency-size",
        "cli",
        _run("plant.actuator_efficiency=[1,2]"),
        "exit 2",
        "plant.actuator_efficiency",
    ),
    Case(
        "set-efficiency-zero",
        "cli",
        _run("plant.actuator_efficiency=[0,0,0,0,0,0,0,0]"),
        "exit 2",
        "actuator_efficiency",
    ),
    Case(
        "set-rate-resolution-alone",
        "cli",
        _run("sensor.joint_rate_resolution=0.1"),
        "exit 2",
        "sensor.joint_rate_resolution",
    ),
    Case("set-substeps-adaptive", "cli", _run("simulation.substeps=4"), "exit 2", "substeps=4"),
    Case(
        "set-delay-not-multiple",
        "cli",
        _run("simulation.actuator_delay=0.015"),
        "exit 2",
        "delay=0.015",
    ),
    Case(
        "set-substeps-budget",
        "cli",
        _run("simulation.integrator=rk4", "simulation.substeps=10000000000"),
        "exit 2",
        "simulation.substeps=10000000000",
    ),
    Case(
        "set-l1-poles-shape",
        "cli",
        _run("controller=l1", "l1.poles=[-1,-2]"),
        "exit 2",
        "l1.poles",
    ),
    Case(
        "set-l1-filter-pole",
        "cli",
        _run("controller=l1", "l1.c1_poles=[1]"),
        "exit 2",
        "l1.c1_poles",
    ),
    Case(
        "set-l1-damping-tiny",
        "cli",
        _run("controller=l1", "l1.damping=1e-300"),
        "exit 2",
        "l1.damping",
    ),
    Case(
        "set-l1-bandwidth-huge",
        "cli",
        _run("controller=l1", "l1.bandwidth=1e300"),
        "exit 2",
        "bandwidth",
    ),
    Case(
        "set-mrac-bandwidth-huge",
        "cli",
        _run("controller=mrac", "mrac.bandwidth=1e300"),
        "exit 2",
        "bandwidth",
    ),
    Case(
        "set-mrac-bandwidth-tiny",
        "cli",
        _run("controller=mrac", "mrac.bandwidth=1e-7"),
        "exit 2",
        "mrac.bandwidth=1e-07",
    ),
    Case(
        "set-mrac-damping-tiny",
        "cli",
        _run("controller=mrac", "mrac.damping=1e-30"),
        "exit 2",
        "mrac.damping=1e-30",
    ),
    Case(
        "set-ct-bandwidth-huge",
        "cli",
        _run("controller=computed_torque", "computed_torque.bandwidth=1e300"),
        "exit 2",
        "bandwidth",
    ),
    Case(
        "set-schedule-lengths",
        "cli",
        _run("controller=orientation_l1", "orientation.schedule_times=[1,2]"),
        "exit 2",
        "orientation.schedule_headings",
    ),
    Case(
        "set-eta1-huge",
        "cli",
        _run("controller=orientation_l1", "orientation.eta1=1e300"),
        "exit 2",
        "orientation.eta1",
    ),
    Case(
        "set-kappa-zero",
        "cli",
        _run(
            "controller=orientation_l1", "orientation.kappa_num=[1]", "orientation.kappa_den=[0]"
        ),
        "exit 2",
        "orientation.kappa_num",
    ),
    Case(
        "set-waypoints-missing",
        "cli",
        _run("controller=los", "los.path=waypoints"),
        "exit 2",
        "los.waypoints_x",
    ),
    Case(
        "set-waypoints-repeated",
        "cli",
        _run(
            "controller=los",
            "los.path=waypoints",
            "los.waypoints_x=[0,0]",
            "los.waypoints_y=[0,0]",
        ),
        "exit 2",
        "repeats a point",
    ),
    Case(
        "set-lookahead-tiny",
        "cli",
        _run("controller=los", "los.lookahead=1e-300"),
        "exit 2",
        "lookahead=1e-300",
    ),
    Case(
        "set-link-length-tiny",
        "cli",
        _run("robot.link_length=1e-300"),
        "exit 2",
        "link_length=1e-300",
    ),
    Case(
        "set-delay-huge",
        "cli",
        _run("simulation.actuator_delay=1e12"),
        "exit 2",
        "delay=1000000000000.0",
    ),
    Case(
        "set-torque-not-finite",
        "cli",
        _run(
            "controller=computed_torque",
            "computed_torque.damping=1e100",
            "sensor.joint_rate_noise=1e300",
        ),
        "exit 2",
        "sensor.joint_rate_noise=1e+300",
    ),
    Case("set-diverges", "cli", _run("gait.amplitude=1e300"), "exit 3", "simulation diverged"),
    # -- --out and the budget options -----------------------------------------------------------
    Case("out-is-a-file", "cli", (*RUN, *QUICK, "--out", "{file}"), "exit 2", "plain.txt"),
    Case("out-under-a-file", "cli", (*RUN, *QUICK, "--out", "{file}/x"), "exit 2", "plain.txt"),
    Case("out-dev-null", "cli", (*RUN, *QUICK, "--out", "/dev/null"), "exit 2", "/dev/null"),
    Case(
        "out-unwritable",
        "cli",
        (*RUN, *QUICK, "--out", "/proc/uwsnake-x"),
        "exit 2",
        "/proc/uwsnake-x",
    ),
    Case(
        "out-foreign-directory", "cli", (*RUN, *QUICK, "--out", "{foreign}"), "exit 2", "--force"
    ),
    Case("out-holds-cwd", "cli", (*RUN, *QUICK, "--out", "{cwd}"), "exit 2", "current directory"),
    Case(
        "max-memory-word",
        "cli",
        (*RUN, *QUICK, "--max-memory", "lots"),
        "exit 2",
        "--max-memory='lots'",
    ),
    Case(
        "max-time-negative", "cli", (*RUN, *QUICK, "--max-time", "-3"), "exit 2", "--max-time='-3'"
    ),
    # -- show -------------------------------------------------------------------------------------
    Case("show-unknown", "cli", ("show", "nosuch"), "exit 2", "'nosuch'"),
    Case(
        "show-bad-set", "cli", ("show", "pd-lateral-undulation", "--set", "x=1"), "exit 2", "'x'"
    ),
    # -- sweep ------------------------------------------------------------------------------------
    Case("sweep-no-samples", "cli", ("sweep", "pd-lateral-undulation"), "exit 2", "--samples"),
    Case(
        "sweep-samples-word",
        "cli",
        ("sweep", "pd-lateral-undulation", "--samples", "abc"),
        "exit 2",
        "--samples",
    ),
    Case(
        "sweep-samples-zero",
        "cli",
        ("sweep", "pd-lateral-undulation", "--samples", "0"),
        "exit 2",
        "--samples 0",
    ),
    Case(
        "sweep-workers-zero",
        "cli",
        ("sweep", "pd-lateral-undulation", "--samples", "2", "--workers", "0", *QUICK),
        "exit 2",
        "workers=0",
    ),
    Case(
        "sweep-sigma-negative",
        "cli",
        ("sweep", "pd-lateral-undulation", "--samples", "2", "--drag-sigma", "-1", *QUICK),
        "exit 2",
        "drag_sigma=-1.0",
    ),
    Case(
        "sweep-sigma-nan",
        "cli",
        ("sweep", "pd-lateral-undulation", "--samples", "2", "--drag-sigma", "nan", *QUICK),
        "exit 2",
        "drag_sigma=nan",
    ),
    Case(
        "sweep-current-inf",
        "cli",
        ("sweep", "pd-lateral-undulation", "--samples", "2", "--current-speed", "inf", *QUICK),
        "exit 2",
        "current_speed=inf",
    ),
    Case(
        "sweep-resume-nothing",
        "cli",
        (
            "sweep",
            "pd-lateral-undulation",
            "--samples",
            "2",
            "--resume",
            "--out",
            "{empty}",
            *QUICK,
        ),
        "exit 2",
        "no journal.jsonl",
    ),
    Case(
        "sweep-journal-of-another",
        "cli",
        ("sweep", "pd-lateral-undulation", "--samples", "2", "--out", "{journal}", *QUICK),
        "exit 2",
        "holds a different sweep",
    ),
    Case(
        "sweep-out-is-a-file",
        "cli",
        ("sweep", "pd-lateral-undulation", "--samples", "2", "--out", "{file}", *QUICK),
        "exit 2",
        "plain.txt",
    ),
    # -- benchmark --------------------------------------------------------------------------------
    Case(
        "bench-unknown-controller",
        "cli",
        ("benchmark", "--controllers", "nosuch", "--duration", "0.1"),
        "exit 2",
        "'nosuch'",
    ),
    Case("bench-unknown-case", "cli", ("benchmark", "--cases", "nosuch"), "exit 2", "'nosuch'"),
    Case(
        "bench-duration-negative",
        "cli",
        ("benchmark", "--duration", "-1"),
        "exit 2",
        "duration=-1.0",
    ),
    Case(
        "bench-duration-nan", "cli", ("benchmark", "--duration", "nan"), "exit 2", "duration=nan"
    ),
    Case(
        "bench-workers-negative",
        "cli",
        ("benchmark", "--duration", "0.1", "--workers", "-2"),
        "exit 2",
        "workers=-2",
    ),
    Case(
        "bench-bad-set",
        "cli",
        ("benchmark", "--duration", "0.1", "--set", "bogus=1"),
        "exit 2",
        "'bogus'",
    ),
    Case(
        "bench-out-is-a-file",
        "cli",
        (
            "benchmark",
            "--duration",
            "0.1",
            "--controllers",
            "pd",
            "--cases",
            "paper-case1",
            "--out",
            "{file}",
        ),
        "exit 2",
        "plain.txt",
    ),
    # -- animate, report, export ------------------------------------------------------------------
    Case("animate-missing", "cli", ("animate", "nodir"), "exit 2", "nodir"),
    Case("animate-not-a-run", "cli", ("animate", "{empty}"), "exit 2", "summary.json"),
    Case("animate-fps-zero", "cli", ("animate", "{run}", "--fps", "0"), "exit 2", "fps=0.0"),
    Case(
        "animate-speed-negative",
        "cli",
        ("animate", "{run}", "--speed", "-1"),
        "exit 2",
        "speed=-1.0",
    ),
    Case(
        "animate-trail-negative",
        "cli",
        ("animate", "{run}", "--trail", "-1"),
        "exit 2",
        "trail=-1.0",
    ),
    Case("animate-suffix", "cli", ("animate", "{run}", "--out", "x.avi"), "exit 2", "'.avi'"),
    Case("animate-view", "cli", ("animate", "{run}", "--view", "top"), "exit 2", "--view"),
    Case("report-missing", "cli", ("report", "nodir"), "exit 2", "'nodir'", subprocess=True),
    Case("report-not-a-run", "cli", ("report", "{empty}"), "exit 2", "summary.json"),
    Case(
        "report-out-under-a-file",
        "cli",
        ("report", "{run}", "--out", "{file}/r.html"),
        "exit 2",
        "plain.txt",
    ),
    Case(
        "report-out-directory",
        "cli",
        ("report", "{run}", "--out", "{empty}"),
        "exit 2",
        "it is a directory",
    ),
    Case("export-missing", "cli", ("export", "nodir", "--format", "mat"), "exit 2", "'nodir'"),
    Case(
        "export-format", "cli", ("export", "{run}", "--format", "xyz"), "exit 2", "--format='xyz'"
    ),
    Case("export-no-format", "cli", ("export", "{run}"), "exit 2", "--format"),
    Case(
        "export-out-under-a-file",
        "cli",
        ("export", "{run}", "--out", "{file}/x.mat"),
        "exit 2",
        "plain.txt",
    ),
    Case(
        "export-negative-epoch",
        "cli",
        ("export", "{run}", "--format", "mcap", "--start-time-ns", "-1"),
        "exit 2",
        "start_time_ns=-1",
    ),
    # -- export-c, study --------------------------------------------------------------------------
    Case("export-c-no-out", "cli", ("export-c", "pd-lateral-undulation"), "exit 2", "--out"),
    Case("export-c-unknown", "cli", ("export-c", "nosuch", "--out", "c"), "exit 2", "'nosuch'"),
    Case(
        "export-c-out-is-a-file",
        "cli",
        ("export-c", "pd-lateral-undulation", "--out", "{file}"),
        "exit 2",
        "plain.txt",
    ),
    Case(
        "export-c-unwritable",
        "cli",
        ("export-c", "pd-lateral-undulation", "--out", "/proc/uwsnake-c"),
        "exit 2",
        "/proc/uwsnake-c",
    ),
    Case(
        "export-c-no-c",
        "cli",
        ("export-c", "pd-lateral-undulation", "--out", "c", "--set", "controller=mrac"),
        "exit 2",
        "controller 'mrac'",
    ),
    Case("study-kind", "cli", ("study", "nope", "paper-case1"), "exit 2", "'nope'"),
    Case("study-unknown", "cli", ("study", "sample-time", "nosuch"), "exit 2", "'nosuch'"),
    Case(
        "study-period-zero",
        "cli",
        ("study", "sample-time", "paper-case1", "--periods", "0", "--set", "duration=0.1"),
        "exit 2",
        "sample_time=0.0",
    ),
    Case(
        "study-not-l1",
        "cli",
        (
            "study",
            "sample-time",
            "pd-lateral-undulation",
            "--periods",
            "0.01",
            "--set",
            "duration=0.1",
        ),
        "exit 2",
        "controller = 'l1'",
    ),
]

TOML_CASES = [
    Case("toml-syntax", "toml", "duration = = 3\n", "exit 2", "case.toml' is not valid TOML"),
    Case("toml-unclosed-table", "toml", "[gait\namplitude = 0.3\n", "exit 2", "case.toml"),
    Case(
        "toml-unknown-key", "toml", "durtion = 3\n", "exit 2", "'durtion'; did you mean 'duration'"
    ),
    Case("toml-unknown-table", "toml", "[gaitt]\namplitude = 0.3\n", "exit 2", "'gaitt'"),
    Case(
        "toml-unknown-key-in-table",
        "toml",
        "[gait]\namplitud = 0.3\n",
        "exit 2",
        "'gait.amplitud'",
    ),
    Case("toml-key-as-table", "toml", "[duration]\nx = 1\n", "exit 2", "'duration' is a key"),
    Case("toml-table-as-value", "toml", "gait = 3\n", "exit 2", "'gait' is a table"),
    Case("toml-string-for-int", "toml", 'seed = "abc"\n', "exit 2", "seed='abc'"),
    Case("toml-bool-for-float", "toml", "duration = true\n", "exit 2", "duration=True"),
    Case(
        "toml-string-for-vector",
        "toml",
        'initial.position = "0, 0"\n',
        "exit 2",
        "initial.position",
    ),
    Case(
        "toml-vector-size", "toml", "initial.position = [1, 2, 3]\n", "exit 2", "initial.position"
    ),
    Case("toml-out-of-range", "toml", "duration = -1\n", "exit 2", "duration=-1.0"),
    Case(
        "toml-above-maximum",
        "toml",
        "[plant]\nnormal_drag_oscillation = 2\n",
        "exit 2",
        "plant.normal_drag_oscillation=2.0",
    ),
    Case("toml-nan-string", "toml", 'duration = "nan"\n', "exit 2", "duration='nan'"),
    Case("toml-inf-string", "toml", 'sample_time = "inf"\n', "exit 2", "sample_time='inf'"),
    Case("toml-nan-literal", "toml", "duration = nan\n", "exit 2", "duration=nan"),
    Case("toml-inf-literal", "toml", "[gait]\namplitude = inf\n", "exit 2", "gait.amplitude=inf"),
    Case("toml-unknown-choice", "toml", 'controller = "pid"\n', "exit 2", "controller='pid'"),
    Case("toml-name-dotdot", "toml", 'name = "../x"\n', "exit 2", "name='../x'"),
    Case("toml-non-utf8", "toml", b"name = '\xe9t\xe9'\n", "exit 2", "case.toml' is not UTF-8"),
    Case("toml-binary", "toml", b"\x89PNG\r\n\x1a\n\x00\x00", "exit 2", "case.toml"),
    Case("toml-empty", "toml", "", "exit 0", "", shown="(empty file: every key at its default)"),
]

API_CASES = [
    # -- simulate / Simulation --------------------------------------------------------------
    Case(
        "sim-x0-short",
        "api",
        "simulate(M, C, R, duration=0.05, x0=np.zeros(3))",
        "ValueError",
        "x0",
    ),
    Case(
        "sim-x0-nan",
        "api",
        "simulate(M, C, R, duration=0.05, x0=np.full(10, np.nan))",
        "ValueError",
        "x0",
    ),
    Case(
        "sim-x0-text",
        "api",
        "simulate(M, C, R, duration=0.05, x0='abc')",
        "ValueError",
        "x0='abc'",
    ),
    Case(
        "sim-x0-dict", "api", "simulate(M, C, R, duration=0.05, x0={'a': 1})", "ValueError", "x0="
    ),
    Case(
        "sim-x0-ragged",
        "api",
        "simulate(M, C, R, duration=0.05, x0=[[1], [1, 2]])",
        "ValueError",
        "x0=",
    ),
    Case(
        "sim-links-controller",
        "api",
        "simulate(M, JointPD(5, 0.01), R, duration=0.05)",
        "ValueError",
        "n_links=5",
    ),
    Case(
        "sim-links-reference",
        "api",
        "simulate(M, C, LateralUndulation(5), duration=0.05)",
        "ValueError",
        "n_links=3",
    ),
    Case(
        "sim-links-sensor",
        "api",
        "simulate(M, C, R, duration=0.05, sensor=JointSensorNoise(5, 0.1, rate_std=0.1))",
        "ValueError",
        "n_links=5",
    ),
    Case("sim-duration-zero", "api", "simulate(M, C, R, duration=0)", "ValueError", "duration=0"),
    Case(
        "sim-duration-inf",
        "api",
        "simulate(M, C, R, duration=math.inf)",
        "ValueError",
        "duration=inf",
    ),
    Case(
        "sim-duration-none",
        "api",
        "simulate(M, C, R, duration=None)",
        "ValueError",
        "duration=None",
    ),
    Case(
        "sim-duration-not-multiple",
        "api",
        "simulate(M, C, R, duration=0.015)",
        "ValueError",
        "duration=0.015",
    ),
    Case("sim-sample-time-zero", "api", "JointPD(3, 0)", "ValueError", "sample_time=0"),
    Case("sim-sample-time-nan", "api", "JointPD(3, math.nan)", "ValueError", "sample_time=nan"),
    Case("sim-sample-time-text", "api", "JointPD(3, '0.01')", "ValueError", "sample_time='0.01'"),
    Case(
        "sim-integrator",
        "api",
        "simulate(M, C, R, duration=0.05, integration=Integration(integrator='euler'))",
        "ValueError",
        "integrator='euler'",
    ),
    Case(
        "sim-integrator-none",
        "api",
        "simulate(M, C, R, duration=0.05, integration=Integration(integrator=None))",
        "ValueError",
        "integrator=None",
    ),
    Case(
        "sim-rtol-zero",
        "api",
        "simulate(M, C, R, duration=0.05, integration=Integration(rtol=0))",
        "ValueError",
        "rtol=0",
    ),
    Case(
        "sim-atol-nan",
        "api",
        "simulate(M, C, R, duration=0.05, integration=Integration(atol=math.nan))",
        "ValueError",
        "atol=nan",
    ),
    Case(
        "sim-rtol-text",
        "api",
        "simulate(M, C, R, duration=0.05, integration=Integration(rtol='1e-6'))",
        "ValueError",
        "rtol='1e-6'",
    ),
    Case(
        "sim-substeps-zero",
        "api",
        "simulate(M, C, R, duration=0.05, integration=Integration(integrator='rk4', substeps=0))",
        "ValueError",
        "substeps=0",
    ),
    Case(
        "sim-substeps-adaptive",
        "api",
        "simulate(M, C, R, duration=0.05, integration=Integration(substeps=4))",
        "ValueError",
        "substeps=4",
    ),
    Case(
        "sim-torque-limit-zero",
        "api",
        "simulate(M, C, R, duration=0.05, torque_limit=0)",
        "ValueError",
        "torque_limit=0",
    ),
    Case(
        "sim-torque-limit-shape",
        "api",
        "simulate(M, C, R, duration=0.05, torque_limit=np.ones(5))",
        "ValueError",
        "torque_limit=",
    ),
    Case(
        "sim-efficiency-above-one",
        "api",
        "simulate(M, C, R, duration=0.05, actuator_efficiency=np.full(2, 2.0))",
        "ValueError",
        "actuator_efficiency=",
    ),
    Case(
        "sim-actuators-and-limit",
        "api",
        "simulate(M, C, R, duration=0.05, actuators=Actuators(), torque_limit=1.0)",
        "ValueError",
        "torque_limit",
    ),
    Case(
        "sim-actuators-type",
        "api",
        "simulate(M, C, R, duration=0.05, actuators='x')",
        "ValueError",
        "actuators='x'",
    ),
    Case("sim-delay-negative", "api", "Actuators(delay=-1)", "ValueError", "delay=-1"),
    Case(
        "sim-delay-not-multiple",
        "api",
        "simulate(M, C, R, duration=0.05, actuators=Actuators(delay=0.015))",
        "ValueError",
        "delay=0.015",
    ),
    Case(
        "sim-model-type",
        "api",
        "simulate('model', C, R, duration=0.05)",
        "ValueError",
        "model='model'",
    ),
    Case(
        "sim-controller-type",
        "api",
        "simulate(M, 'controller', R, duration=0.05)",
        "ValueError",
        "controller='controller'",
    ),
    Case(
        "sim-reference-type",
        "api",
        "simulate(M, C, 'gait', duration=0.05)",
        "ValueError",
        "reference='gait'",
    ),
    Case(
        "sim-reference-junk",
        "api",
        "simulate(M, C, lambda t: 3, duration=0.05)",
        "ValueError",
        "returned 3",
    ),
    Case(
        "sim-sensor-type",
        "api",
        "simulate(M, C, R, duration=0.05, sensor=3)",
        "ValueError",
        "sensors[0]=3",
    ),
    Case(
        "sim-disturbance-type",
        "api",
        "simulate(M, C, R, duration=0.05, disturbance='x')",
        "ValueError",
        "disturbance='x'",
    ),
    Case(
        "sim-schedule-type",
        "api",
        "simulate(M, C, R, duration=0.05, plant_schedule='x')",
        "ValueError",
        "plant_schedule='x'",
    ),
    Case(
        "sim-metadata-type",
        "api",
        "simulate(M, C, R, duration=0.05, metadata=3)",
        "ValueError",
        "metadata=3",
    ),
    Case(
        "sim-seed-negative",
        "api",
        "simulate(M, C, R, duration=0.05, seed=-1)",
        "ValueError",
        "seed=-1",
    ),
    Case(
        "sim-t0-nan",
        "api",
        "simulate(M, C, R, duration=0.05, t0=math.nan)",
        "ValueError",
        "t0=nan",
    ),
    Case(
        "sim-compiled-nonlinear",
        "api",
        "simulate(M, SlidingModeController(SM, 0.01), R, duration=0.05, compiled=True)",
        "ValueError",
        "compiled=True",
    ),
    Case(
        "sim-torque-text",
        "api",
        "simulate(M, ReturnsText(), R, duration=0.05)",
        "ValueError",
        "ReturnsText",
    ),
    Case(
        "sim-torque-nan",
        "api",
        "simulate(M, ReturnsNaN(), R, duration=0.05)",
        "ValueError",
        "ReturnsNaN",
    ),
    Case(
        "sim-torque-shape",
        "api",
        "simulate(M, ReturnsTwoManyTorques(), R, duration=0.05)",
        "ValueError",
        "ReturnsTwoManyTorques",
    ),
    Case(
        "sim-diverges",
        "api",
        "simulate(M, JointPD(3, 0.01, proportional_gain=1e300), R, duration=0.05)",
        "SimulationDiverged",
        "diverged",
    ),
    Case(
        "simulation-missing-model",
        "api",
        "Simulation(model=None, controller=C, reference=R, duration=0.05)",
        "ValueError",
        "model=None",
    ),
    # -- parameters, models, gaits ----------------------------------------------------------------
    Case("params-links-one", "api", "SnakeParams(n_links=1)", "ValueError", "n_links=1"),
    Case("params-links-float", "api", "SnakeParams(n_links=2.5)", "ValueError", "n_links=2.5"),
    Case("params-links-text", "api", "SnakeParams(n_links='9')", "ValueError", "n_links='9'"),
    Case("params-length-zero", "api", "SnakeParams(link_length=0)", "ValueError", "link_length=0"),
    Case(
        "params-length-nan",
        "api",
        "SnakeParams(link_length=math.nan)",
        "ValueError",
        "link_length=nan",
    ),
    Case(
        "params-length-huge",
        "api",
        "SnakeParams(link_length=1e300)",
        "ValueError",
        "link_length=1e+300",
    ),
    Case("params-mass-negative", "api", "SnakeParams(mass=-1)", "ValueError", "mass=-1"),
    # masses whose products leave floating point (the joint-force system squares them)
    Case("params-mass-huge", "api", "SnakeParams(mass=1e300)", "ValueError", "mass=1e+300"),
    Case("params-mass-tiny", "api", "SnakeParams(mass=1e-300)", "ValueError", "mass=1e-300"),
    Case("params-added-mass-huge", "api", "SnakeParams(mu_n=1e200)", "ValueError", "mu_n=1e+200"),
    Case(
        "params-inertia-tiny",
        "api",
        "SnakeParams(link_length=1e-100)",
        "ValueError",
        "moment of inertia",
    ),
    Case("set-mass-huge", "cli", _run("robot.mass=1e300"), "exit 2", "mass=1e+300"),
    Case("params-drag-text", "api", "SnakeParams(c_n='x')", "ValueError", "c_n='x'"),
    Case("params-current-short", "api", "SnakeParams(current=(1,))", "ValueError", "current=(1,)"),
    Case("params-current-scalar", "api", "SnakeParams(current=3)", "ValueError", "current=3"),
    Case(
        "params-current-inf",
        "api",
        "SnakeParams(current=(math.inf, 0))",
        "ValueError",
        "current[0]=inf",
    ),
    Case("params-replace-unknown", "api", "P.replace(lenght=1)", "ValueError", "'lenght'"),
    Case(
        "model-links-huge", "api", "FullModel(SnakeParams(n_links=10**9))", "ValueError", "n_links"
    ),
    Case("model-params-type", "api", "FullModel('x')", "ValueError", "params='x'"),
    Case(
        "model-added-mass",
        "api",
        "FullModel(P, current_added_mass='x')",
        "ValueError",
        "current_added_mass='x'",
    ),
    Case(
        "simplified-speed-negative",
        "api",
        "SimplifiedModel(P, v_ref=-1)",
        "ValueError",
        "v_ref=-1",
    ),
    Case("gait-joints-zero", "api", "LateralUndulation(0)", "ValueError", "n_joints=0"),
    Case(
        "gait-amplitude-negative",
        "api",
        "LateralUndulation(3, amplitude=-1)",
        "ValueError",
        "amplitude=-1",
    ),
    Case("gait-frequency-zero", "api", "EelLike(3, frequency=0)", "ValueError", "frequency=0"),
    Case("gait-offset-inf", "api", "EelLike(3, offset=math.inf)", "ValueError", "offset=inf"),
    Case(
        "gait-phase-text",
        "api",
        "LateralUndulation(3, phase_shift='x')",
        "ValueError",
        "phase_shift='x'",
    ),
    Case(
        "sensor-noise-negative",
        "api",
        "JointSensorNoise(3, -1, rate_std=0)",
        "ValueError",
        "angle_std=-1",
    ),
    Case(
        "sensor-step-zero",
        "api",
        "JointQuantiser(3, 0, rate_step=None)",
        "ValueError",
        "angle_step=0",
    ),
    Case("sensor-std-text", "api", "GaussianSensorNoise('x')", "ValueError", "std='x'"),
    Case("los-lookahead-tiny", "api", "StraightLineLOS(1e-300)", "ValueError", "lookahead=1e-300"),
    # -- controllers ------------------------------------------------------------------------------
    Case("pd-links-one", "api", "JointPD(1, 0.01)", "ValueError", "n_links=1"),
    Case(
        "pd-gain-negative",
        "api",
        "JointPD(3, 0.01, proportional_gain=-1)",
        "ValueError",
        "proportional_gain=-1",
    ),
    Case(
        "pd-gain-nan",
        "api",
        "JointPD(3, 0.01, derivative_gain=math.nan)",
        "ValueError",
        "derivative_gain=nan",
    ),
    Case("l1-model-type", "api", "JointL1Controller(M, 0.01)", "ValueError", "model="),
    Case("l1-law", "api", "JointL1Controller(SM, 0.01, law='x')", "ValueError", "law='x'"),
    Case(
        "l1-reference-mode",
        "api",
        "JointL1Controller(SM, 0.01, reference_mode='x')",
        "ValueError",
        "reference_mode='x'",
    ),
    Case(
        "l1-b-um-shape",
        "api",
        "JointL1Controller(SM, 0.01, b_um=np.ones(2))",
        "ValueError",
        "b_um",
    ),
    Case(
        "l1-filter-type",
        "api",
        "JointL1Controller(SM, 0.01, C1='x')",
        "ValueError",
        "C1",
    ),
    Case(
        "filter-type",
        "api",
        "LowPassFilter('x')",
        "ValueError",
        "filter",
    ),
    Case(
        "ct-bandwidth-zero",
        "api",
        "ComputedTorqueController(SM, 0.01, bandwidth=0)",
        "ValueError",
        "bandwidth=0",
    ),
    Case("ct-model-type", "api", "ComputedTorqueController(P, 0.01)", "ValueError", "model="),
    Case(
        "mrac-leakage-negative",
        "api",
        "ModelReferenceAdaptiveController(SM, 0.01, leakage=-1)",
        "ValueError",
        "leakage=-1",
    ),
    Case(
        "smc-gain-zero", "api", "SlidingModeController(SM, 0.01, gain=0)", "ValueError", "gain=0"
    ),
    Case("orientation-joint-type", "api", "OrientationL1Controller(C)", "ValueError", "joint="),
    Case(
        "orientation-eta1-zero",
        "api",
        "OrientationL1Controller(J, eta1=0)",
        "ValueError",
        "eta1=0",
    ),
    Case(
        "orientation-beta-shape",
        "api",
        "OrientationL1Controller(J, beta=[1, 2, 3, 4, 5])",
        "ValueError",
        "beta=",
    ),
    Case(
        "orientation-kappa-type",
        "api",
        "OrientationL1Controller(J, kappa='x')",
        "ValueError",
        "kappa='x'",
    ),
    Case("heading-joint-type", "api", "HeadingController('x')", "ValueError", "joint='x'"),
    Case("heading-gain-zero", "api", "HeadingController(C, gain=0)", "ValueError", "gain=0"),
    Case("guided-guidance-type", "api", "GuidedController(C, 'x')", "ValueError", "guidance='x'"),
    Case(
        "l1-generic-not-hurwitz",
        "api",
        "L1AdaptiveController(np.eye(2), np.ones(2), c=np.ones(2), sample_time=0.01, "
        "C1=None, C2=None)",
        "ValueError",
        "A_m",
    ),
    # -- check_controller -------------------------------------------------------------------------
    Case(
        "check-no-sample-time",
        "api",
        "check_controller(NoSampleTime(), 3, reference=R(0))",
        "ValueError",
        "sample_time",
    ),
    Case(
        "check-shape",
        "api",
        "check_controller(ReturnsTwoManyTorques(), 3, reference=R(0))",
        "ValueError",
        "rule 3",
    ),
    Case(
        "check-nan",
        "api",
        "check_controller(ReturnsNaN(), 3, reference=R(0))",
        "ValueError",
        "rule 3",
    ),
    Case(
        "check-reset",
        "api",
        "check_controller(Forgetful(), 3, reference=R(0))",
        "ValueError",
        "rule 2",
    ),
    Case(
        "check-not-a-controller",
        "api",
        "check_controller('x', 3, reference=R(0))",
        "ValueError",
        "sample_time",
    ),
    Case(
        "check-text-torque",
        "api",
        "check_controller(ReturnsText(), 3, reference=R(0))",
        "ValueError",
        "rule 3",
    ),
    Case(
        "check-links-one",
        "api",
        "check_controller(C, 1, reference=R(0))",
        "ValueError",
        "n_links",
    ),
    Case(
        "check-links-text",
        "api",
        "check_controller(C, '3', reference=R(0))",
        "ValueError",
        "n_links",
    ),
]

ENV_CASES = [
    Case("env-params-type", "env", "SwimEnv(params='x')", "ValueError", "params='x'"),
    Case("env-sample-time-zero", "env", "SwimEnv(sample_time=0)", "ValueError", "sample_time=0"),
    Case("env-sample-time-long", "env", "SwimEnv(sample_time=2)", "ValueError", "sample_time=2"),
    Case("env-substeps-few", "env", "SwimEnv(substeps=1)", "ValueError", "substeps=1"),
    Case(
        "env-torque-limit-inf",
        "env",
        "SwimEnv(torque_limit=math.inf)",
        "ValueError",
        "torque_limit=inf",
    ),
    Case("env-action-type", "env", "SwimEnv(action_type='x')", "ValueError", "action_type='x'"),
    Case("env-reward-type", "env", "SwimEnv(reward_type='x')", "ValueError", "reward_type='x'"),
    Case(
        "env-weight-negative",
        "env",
        "SwimEnv(ctrl_cost_weight=-1)",
        "ValueError",
        "ctrl_cost_weight=-1",
    ),
    Case(
        "env-noise-large",
        "env",
        "SwimEnv(reset_noise_scale=4)",
        "ValueError",
        "reset_noise_scale=4",
    ),
    Case(
        "env-include-position",
        "env",
        "SwimEnv(include_position='yes')",
        "ValueError",
        "include_position='yes'",
    ),
    Case("env-current-short", "env", "SwimEnv(current=(1,))", "ValueError", "current=(1,)"),
    Case("env-joint-limit", "env", "SwimEnv(joint_limit=4)", "ValueError", "joint_limit=4"),
    Case(
        "env-render-mode",
        "env",
        "SwimEnv(render_mode='human')",
        "ValueError",
        "render_mode='human'",
    ),
    Case(
        "env-make-bad-kwarg",
        "env",
        "gymnasium.make('uwsnake/Swim-v0', action_type='x')",
        "ValueError",
        "action_type='x'",
    ),
    Case("env-step-before-reset", "env", "SwimEnv().step(np.zeros(8))", "ResetNeeded", "reset()"),
    Case("env-step-shape", "env", "started().step(np.zeros(3))", "ValueError", "action="),
    Case("env-step-nan", "env", "started().step(np.full(8, np.nan))", "ValueError", "action="),
    Case("env-step-none", "env", "started().step(None)", "ValueError", "action="),
    Case(
        "env-gait-step-shape",
        "env",
        "started(action_type='gait').step(np.zeros(8))",
        "ValueError",
        "action=",
    ),
    Case(
        "env-step-text",
        "env",
        "started().step('abc')",
        "ValueError",
        "action=",
    ),
    Case(
        "env-step-dict",
        "env",
        "started().step({'a': 1})",
        "ValueError",
        "action=",
    ),
]

_NO_MANIFEST = Edit("manifest.json", "delete")

LOADER_CASES = [
    Case(
        "load-missing",
        "loader",
        Load("load_run", directory="missing"),
        "RunDirectoryError",
        "does not exist",
    ),
    Case(
        "load-a-file",
        "loader",
        Load("load_run", directory="file"),
        "RunDirectoryError",
        "is not a directory",
    ),
    Case(
        "load-empty",
        "loader",
        Load("load_run", directory="empty"),
        "RunDirectoryError",
        "summary.json' is missing",
    ),
    Case(
        "load-no-summary",
        "loader",
        Load("load_summary", (Edit("summary.json", "delete"),)),
        "RunDirectoryError",
        "summary.json",
    ),
    Case(
        "load-cut-table",
        "loader",
        Load("load_run", (Edit("timeseries.csv", "cut", 1000),)),
        "RunDirectoryError",
        "timeseries.csv",
    ),
    Case(
        "load-cut-summary",
        "loader",
        Load("load_summary", (Edit("summary.json", "cut", 100),)),
        "RunDirectoryError",
        "summary.json",
    ),
    Case(
        "load-summary-not-json",
        "loader",
        Load("load_summary", (_NO_MANIFEST, Edit("summary.json", "write", b"{"))),
        "RunDirectoryError",
        "summary.json' is not valid JSON",
    ),
    Case(
        "load-summary-latin1",
        "loader",
        Load(
            "load_summary", (_NO_MANIFEST, Edit("summary.json", "write", b'{"scenario": "\xe9"}'))
        ),
        "RunDirectoryError",
        "not UTF-8",
    ),
    Case(
        "load-summary-list",
        "loader",
        Load("load_summary", (_NO_MANIFEST, Edit("summary.json", "write", b"[1, 2]"))),
        "RunDirectoryError",
        "summary.json",
    ),
    Case(
        "load-links-mismatch",
        "loader",
        Load(
            "load_run",
            (_NO_MANIFEST, Edit("summary.json", "replace", (b'"n_links": 3', b'"n_links": 5'))),
        ),
        "RunDirectoryError",
        "n_links",
    ),
    Case(
        "load-params-type",
        "loader",
        Load(
            "load_run",
            (_NO_MANIFEST, Edit("summary.json", "replace", (b'"mass": 0.75', b'"mass": "heavy"'))),
        ),
        "RunDirectoryError",
        "mass",
    ),
    Case(
        "load-params-unknown",
        "loader",
        Load(
            "load_run",
            (
                _NO_MANIFEST,
                Edit("summary.json", "replace", (b'"mass": 0.75', b'"mass": 0.75, "fins": 2')),
            ),
        ),
        "RunDirectoryError",
        "fins",
    ),
    Case(
        "load-cell-text",
        "loader",
        Load(
            "load_run", (_NO_MANIFEST, Edit("timeseries.csv", "replace", (b"\n0.01,", b"\nabc,")))
        ),
        "RunDirectoryError",
        "timeseries.csv",
    ),
    Case(
        "load-header",
        "loader",
        Load(
            "load_run",
            (_NO_MANIFEST, Edit("timeseries.csv", "replace", (b"t,theta_1", b"time,theta_1"))),
        ),
        "RunDirectoryError",
        "'t'",
    ),
    Case(
        "load-missing-column",
        "loader",
        Load("load_run", (_NO_MANIFEST, Edit("timeseries.csv", "replace", (b"u_1,", b"v_1,")))),
        "RunDirectoryError",
        "u_1",
    ),
    Case(
        "load-manifest-not-json",
        "loader",
        Load("load_run", (Edit("manifest.json", "write", b"{"),)),
        "RunDirectoryError",
        "manifest.json",
    ),
    Case(
        "load-listed-file-gone",
        "loader",
        Load("load_run", (Edit("scenario.toml", "delete"),)),
        "RunDirectoryError",
        "scenario.toml",
    ),
    Case(
        "load-scenario-not-toml",
        "loader",
        Load("load_run", (_NO_MANIFEST, Edit("scenario.toml", "write", b"[simulation\n"))),
        "RunDirectoryError",
        "scenario.toml",
    ),
]

_HEADER = b'{"format": 1, "config": {"a": 1}}\n'

JOURNAL_CASES = [
    Case(
        "journal-not-json",
        "journal",
        _HEADER + b'{"index": 0}\n{"index": 2,\n{"index": 1}\n',
        "ValueError",
        "line 3 is not JSON",
    ),
    Case(
        "journal-no-index",
        "journal",
        _HEADER + b'{"value": 1.0}\n',
        "ValueError",
        "line 2 has no integer 'index'",
    ),
    Case(
        "journal-negative-index",
        "journal",
        _HEADER + b'{"index": -1}\n',
        "ValueError",
        "line 2 has no integer 'index'",
    ),
    Case(
        "journal-not-object",
        "journal",
        _HEADER + b"[1, 2]\n",
        "ValueError",
        "line 2 is not a JSON object",
    ),
    Case(
        "journal-latin1",
        "journal",
        _HEADER + b'{"index": 0, "name": "\xe9"}\n',
        "ValueError",
        "line 2 is not UTF-8",
    ),
    Case(
        "journal-not-a-journal",
        "journal",
        b'{"format": 1}\n',
        "ValueError",
        "is not a uwsnake journal",
    ),
    Case(
        "journal-other-job",
        "journal",
        b'{"format": 1, "config": {"a": 2}}\n',
        "JournalMismatch",
        "differs in ['a']",
    ),
    Case(
        "journal-cut-mid-line",
        "journal",
        _HEADER + b'{"index": 0}\n{"index": 1, "v',
        "ok",
        "",
        shown="a journal whose last line was cut mid-write (the line is dropped, the rest kept)",
    ),
]


# -- reliability II (issue 22): what is uwsnake's, divergence, write errors, representable ----


def _out(target: str, *settings: str, extra: tuple[str, ...] = ()) -> tuple[str, ...]:
    """A short run written to ``--out target``."""
    return _run(*settings, extra=(*extra, "--out", target))


#: A 0.5 s run with figures (the divergence rows check the figures of a partial run).
FIGURES = ("--set", "duration=0.5")

OWNERSHIP_CASES = [
    # a run directory is recognised by its manifest, not by the names of its files
    Case("own-junk-manifest", "cli", _out("{junk_manifest}"), "exit 2", "not a uwsnake manifest"),
    Case(
        "own-manifest-lists-nothing",
        "cli",
        _out("{empty_manifest}"),
        "exit 2",
        "does not list summary.json",
    ),
    Case("own-summary-only", "cli", _out("{summary_only}"), "exit 2", "has no manifest.json"),
    Case(
        "own-cut-file", "cli", _out("{cut_run}"), "exit 2", "'timeseries.csv' is not of the size"
    ),
    Case(
        "own-edited-summary", "cli", _out("{edited_run}"), "exit 2", "summary.json does not match"
    ),
    Case(
        "own-listed-file-linked",
        "cli",
        _out("{linked_run}"),
        "exit 2",
        "'summary.json', listed in its manifest.json, is not a regular file",
    ),
    Case("own-force-replaces", "cli", _out("{junk_manifest}", extra=("--force",)), "exit 0", ""),
    Case("own-a-run-is-replaced", "cli", _out("{run_copy}"), "exit 0", ""),
    # a symbolic --out: refused, or resolved to a run directory uwsnake wrote
    Case("out-link-dangling", "cli", _out("{dangling}"), "exit 2", "broken symbolic link"),
    Case("out-link-loop", "cli", _out("{loop}"), "exit 2", "loop of symbolic links"),
    Case("out-link-to-foreign", "cli", _out("{link_foreign}"), "exit 2", "give the directory"),
    Case(
        "out-link-to-foreign-force",
        "cli",
        _out("{link_foreign}", extra=("--force",)),
        "exit 2",
        "writes through a link only into a run directory",
    ),
    Case("out-link-to-empty", "cli", _out("{link_empty}"), "exit 2", "is a symbolic link to"),
    Case("out-link-to-file", "cli", _out("{link_file}"), "exit 2", "it is not a directory"),
    Case("out-link-to-run", "cli", _out("{link_run}"), "exit 0", ""),
    Case(
        "out-link-stream-dangling",
        "cli",
        _out("{dangling}", extra=("--stream",)),
        "exit 2",
        "broken symbolic link",
    ),
    Case(
        "export-c-out-dangling",
        "cli",
        ("export-c", "pd-lateral-undulation", "--out", "{dangling}"),
        "exit 2",
        "broken symbolic link",
    ),
    # two writers of one --out: the second is refused, naming the first
    Case("out-locked", "cli", _out("{locked}"), "exit 2", "is being written by process"),
    Case(
        "out-locked-stream",
        "cli",
        _out("{locked}", extra=("--stream",)),
        "exit 2",
        "is being written by process",
    ),
]

DIVERGENCE_CASES = [
    # every controller: exit 3, the partial run written (checked), no crash in the metrics
    *(
        Case(
            f"diverges-{name}-at-once",
            "cli",
            _out("out", f"controller={name}", "gait.amplitude=1e300"),
            "exit 3",
            "simulation diverged in the sample interval starting at t = 0 s",
        )
        for name in ("heading_p", "los", "orientation_l1")
    ),
    *(
        Case(
            f"diverges-{name}-midway",
            "cli",
            _out(
                "out",
                f"controller={name}",
                "simulation.integrator=rk4",
                "gait.amplitude=30",
                "duration=0.5",
            ),
            "exit 3",
            "starting at t = 0.2 s",
        )
        for name in ("los", "orientation_l1")
    ),
    Case(
        "diverges-with-figures",
        "cli",
        (
            *RUN,
            "--set",
            "duration=0.5",
            "--set",
            "controller=orientation_l1",
            "--set",
            "gait.amplitude=1e300",
            "--out",
            "out",
        ),
        "exit 3",
        "simulation diverged",
    ),
    Case(
        "short-los-run-with-figures",
        "cli",
        (*RUN, "--set", "duration=0.5", "--set", "controller=los", "--out", "out"),
        "exit 0",
        "",
    ),
    Case(
        "diverged-state-one-line",
        "cli",
        (
            "run",
            "paper-case1",
            *QUICK,
            *("--set", "duration=0.5", "--set", "simulation.integrator=rk4"),
            *("--set", "gait.amplitude=30", "--out", "out"),
        ),
        "exit 3",
        "last finite state x = [",
    ),
]

WRITE_ERROR_CASES = [
    Case("enospc-run", "cli", _out("out"), "exit 2", "No space left on device", fault="ENOSPC"),
    Case(
        "enospc-replacing-a-run",
        "cli",
        _out("{run_copy}"),
        "exit 2",
        "cannot write the run directory",
        fault="ENOSPC",
    ),
    Case(
        "enospc-stream",
        "cli",
        _out("out", extra=("--stream",)),
        "exit 2",
        "cannot record the run in",
        fault="ENOSPC",
    ),
    Case(
        "enospc-export-mat",
        "cli",
        ("export", "{run}", "--format", "mat", "--out", "x.mat"),
        "exit 2",
        "x.mat",
        fault="ENOSPC",
    ),
    Case(
        "enospc-export-mcap",
        "cli",
        ("export", "{run}", "--format", "mcap", "--out", "x.mcap"),
        "exit 2",
        "x.mcap",
        fault="ENOSPC",
    ),
    Case(
        "enospc-report",
        "cli",
        ("report", "{run}", "--out", "r.html"),
        "exit 2",
        "No space left on device",
        fault="ENOSPC",
    ),
    Case(
        "enospc-export-c",
        "cli",
        ("export-c", "pd-lateral-undulation", "--out", "c"),
        "exit 2",
        "No space left on device",
        fault="ENOSPC",
    ),
    Case(
        "efbig-stream",
        "cli",
        (*RUN, "--set", "duration=3", "--no-plots", "--stream", "--out", "out"),
        "exit 2",
        "File too large",
        subprocess=True,
        file_size_limit=20_000,
    ),
    Case(
        "efbig-journal",
        "cli",
        (
            "sweep",
            "pd-lateral-undulation",
            "--samples",
            "30",
            "--workers",
            "1",
            *QUICK,
            "--out",
            "sweep",
        ),
        "exit 1",
        "cannot append to the journal",
        subprocess=True,
        file_size_limit=3_000,
    ),
    Case(
        "efbig-export-mcap",
        "cli",
        ("export", "{run}", "--format", "mcap", "--out", "x.mcap"),
        "exit 2",
        "File too large",
        subprocess=True,
        file_size_limit=3_000,
    ),
]

REPRESENTABLE_CLI_CASES = [
    Case("set-rtol-above-one", "cli", _run("simulation.rtol=2"), "exit 2", "simulation.rtol=2.0"),
    Case("set-rtol-below-eps", "cli", _run("simulation.rtol=1e-20"), "exit 2", "rtol=1e-20"),
    Case(
        "set-position-far", "cli", _run("initial.position=[1e20,0]"), "exit 2", "position[0]=1e+20"
    ),
    Case("set-position-max", "cli", _run("initial.position=[1e308,0]"), "exit 2", "position[0]"),
    Case("set-frequency-huge", "cli", _run("gait.frequency=1e300"), "exit 2", "frequency=1e+300"),
    Case(
        "set-sample-time-subnormal",
        "cli",
        _run("sample_time=5e-324"),
        "exit 2",
        "sample_time=5e-324 is subnormal",
    ),
    Case(
        "set-current-overflow",
        "cli",
        _run("robot.current=[1e200,0]"),
        "exit 2",
        "current[0]=1e+200 m/s: the quadratic drag",
    ),
    Case(
        "set-velocity-overflow",
        "cli",
        _run("initial.velocity=[0,-1e300]"),
        "exit 2",
        "x0 velocity[1]=1e+300",
    ),
    Case("set-heading-huge", "cli", _run("initial.heading=1e300"), "exit 2", "initial.heading"),
    Case("set-offset-huge", "cli", _run("gait.offset=1e300"), "exit 2", "gait.offset=1e+300"),
    Case(
        "set-schedule-heading-huge",
        "cli",
        _run("controller=heading_p", "orientation.schedule_headings=[1e300]"),
        "exit 2",
        "orientation.schedule_headings[0]",
    ),
    Case(
        "set-beta-one-entry",
        "cli",
        _run("controller=orientation_l1", "orientation.beta=[0.5]"),
        "exit 2",
        "orientation.beta",
    ),
    Case(
        "set-efficiency-one-entry",
        "cli",
        _run("plant.actuator_efficiency=[0.5]"),
        "exit 2",
        "plant.actuator_efficiency",
    ),
]

REPRESENTABLE_TOML_CASES = [
    Case("toml-rtol-above-one", "toml", "[simulation]\nrtol = 1.5\n", "exit 2", "rtol=1.5"),
    Case(
        "toml-position-far",
        "toml",
        "[initial]\nposition = [0.0, -1e19]\n",
        "exit 2",
        "position[1]",
    ),
    Case(
        "toml-deep-nesting",
        "toml",
        "description = " + "[" * 5000 + "]" * 5000 + "\n",
        "exit 2",
        "case.toml' is not valid TOML: maximum recursion depth exceeded",
        shown="description = [[[[ ... ]]]] (5000 deep)",
    ),
    Case(
        "toml-nested-vector",
        "toml",
        "[initial]\nposition = [[1, 2]]\n",
        "exit 2",
        "initial.position=[[1, 2]] must have 2 entries",
    ),
]

REPRESENTABLE_API_CASES = [
    Case(
        "sim-rtol-above-one",
        "api",
        "simulate(M, C, R, duration=0.05, integration=Integration(rtol=2))",
        "ValueError",
        "rtol=2",
    ),
    Case(
        "sim-rtol-below-eps",
        "api",
        "simulate(M, C, R, duration=0.05, integration=Integration(rtol=1e-20))",
        "ValueError",
        "rtol=1e-20",
    ),
    Case(
        "sim-rtol-solve-ivp",
        "api",
        "simulate(M, C, R, duration=0.05, "
        "integration=Integration(integrator='solve_ivp', rtol=10.0))",
        "ValueError",
        "rtol=10.0",
    ),
    Case(
        "sim-t0-huge", "api", "simulate(M, C, R, duration=0.05, t0=1e20)", "ValueError", "t0=1e+20"
    ),
    Case(
        "sim-t0-collapsing",
        "api",
        "simulate(M, C, R, duration=0.05, t0=1e12)",
        "ValueError",
        "t0=",
    ),
    Case(
        "sim-duration-beyond-memory",
        "api",
        "simulate(M, C, R, duration=1e9)",
        "ValueError",
        "duration=1000000000.0",
    ),
    Case(
        "sim-sample-count-overflow",
        "api",
        "simulate(M, C, R, duration=1e300)",
        "ValueError",
        "sample periods",
    ),
    Case(
        "sim-x0-position-far",
        "api",
        "simulate(M, C, R, duration=0.05, x0=np.r_[np.zeros(3), 1e20, 0, np.zeros(5)])",
        "ValueError",
        "position[0]=1e+20",
    ),
    Case(
        "sim-x0-velocity-overflow",
        "api",
        "simulate(M, C, R, duration=0.05, x0=np.r_[np.zeros(5), 1e300, np.zeros(4)])",
        "ValueError",
        "x0 link speed[0]=1.25e+299",
    ),
    Case(
        "sim-current-overflow",
        "api",
        "simulate(FullModel(P.replace(current=(0.0, 1e160))), C, R, duration=0.05)",
        "ValueError",
        "current[1]=1e+160",
    ),
    Case(
        "simulation-t0-huge",
        "api",
        "Simulation(model=M, controller=C, reference=R, duration=0.05, t0=-1e18)",
        "ValueError",
        "t0=-1e+18",
    ),
    Case(
        "gait-frequency-overflow",
        "api",
        "LateralUndulation(3, frequency=1e300)",
        "ValueError",
        "frequency=1e+300",
    ),
    Case(
        "gait-eel-frequency-overflow",
        "api",
        "EelLike(3, amplitude=1e200, frequency=1e100)",
        "ValueError",
        "frequency=1e+100",
    ),
    # the right culprit: a reference that turns NaN is blamed on the reference
    Case(
        "sim-reference-nan",
        "api",
        "simulate(M, C, NaNGait(2), duration=0.05)",
        "ValueError",
        "reference NaNGait gave the joint angle nan at t = 0.03 s",
    ),
    Case(
        "sim-reference-nan-python",
        "api",
        "simulate(M, C, NaNGait(2), duration=0.05, compiled=False)",
        "ValueError",
        "reference NaNGait",
    ),
    Case(
        "sim-reference-nan-l1",
        "api",
        "simulate(M, J, NaNGait(2), duration=0.05, compiled=False)",
        "ValueError",
        "reference NaNGait",
    ),
    Case(
        "sim-reference-nan-untabulated",
        "api",
        "simulate(M, C, lambda t: NaNGait(2)(t), duration=0.05)",
        "ValueError",
        "reference function gave the joint angle nan",
    ),
    # an array error is one line; a scalar is every entry (the scenario rows: a list of one
    # is refused for orientation.beta as for plant.actuator_efficiency)
    Case(
        "orientation-beta-matrix-one-line",
        "api",
        "OrientationL1Controller(J, beta=np.ones((3, 3)))",
        "ValueError",
        "beta=array([[1., 1., 1.], [1., 1., 1.], [1., 1., 1.]]) does not fit shape (2,)",
    ),
    Case(
        "sim-efficiency-long-one-line",
        "api",
        "simulate(M, C, R, duration=0.05, actuator_efficiency=np.full((40, 40), 2.0))",
        "ValueError",
        "actuator_efficiency=array([[2., 2.,",
    ),
    Case(
        "orientation-beta-scalar",
        "api",
        "OrientationL1Controller(J, beta=0.5)",
        "ok",
        "",
    ),
]

HANG_CASES = [
    # readers that would wait forever on a FIFO (or read /dev/zero without end)
    Case("run-scenario-fifo", "cli", ("run", "{fifo}", *QUICK), "exit 2", "not a regular file"),
    Case("run-scenario-device", "cli", ("run", "/dev/zero", *QUICK), "exit 2", "'/dev/zero'"),
    Case(
        "sweep-journal-fifo",
        "cli",
        ("sweep", "pd-lateral-undulation", "--samples", "2", *QUICK, "--out", "{fifo_journal}"),
        "exit 2",
        "journal.jsonl' cannot be read",
    ),
    Case(
        "load-table-fifo",
        "loader",
        Load("load_run", (_NO_MANIFEST, Edit("timeseries.csv", "fifo"))),
        "RunDirectoryError",
        "timeseries.csv' is not a regular file",
    ),
    Case(
        "load-listed-fifo",
        "loader",
        Load("load_run", (Edit("summary.json", "fifo"),)),
        "RunDirectoryError",
        "summary.json' is not a regular file",
    ),
]

MAGNITUDE_CASES = [
    # values refused by their key, not left to diverge, overflow or crawl through subnormals
    Case("set-amplitude-subnormal", "cli", _run("gait.amplitude=5e-324"), "exit 2", "subnormal"),
    Case(
        "set-ct-bandwidth-subnormal",
        "cli",
        _run("controller=computed_torque", "computed_torque.bandwidth=5e-324"),
        "exit 2",
        "computed_torque.bandwidth=5e-324 is subnormal",
    ),
    Case(
        "set-delay-overflow",
        "cli",
        _run("simulation.actuator_delay=1e308"),
        "exit 2",
        "delay=1e+308",
    ),
    Case(
        "set-eta2-subnormal",
        "cli",
        _run("controller=orientation_l1", "orientation.eta2=5e-324"),
        "exit 2",
        "orientation.eta2=5e-324",
    ),
    Case(
        "set-drag-scale-max", "cli", _run("plant.drag_scale=1e308"), "exit 2", "drag_scale=1e+308"
    ),
    Case(
        "set-mrac-q-scale-max",
        "cli",
        _run("controller=mrac", "mrac.q_scale=1e308"),
        "exit 2",
        "mrac.q_scale=1e+308",
    ),
    Case(
        "set-ct-damping-max",
        "cli",
        _run("controller=computed_torque", "computed_torque.damping=1e308"),
        "exit 2",
        "computed_torque.damping=1e+308",
    ),
    Case(
        "set-angle-noise-max",
        "cli",
        _run("sensor.joint_angle_noise=1e308"),
        "exit 2",
        "sensor.joint_angle_noise=1e+308",
    ),
    Case(
        "set-resolution-tiny",
        "cli",
        _run("sensor.joint_angle_resolution=1e-250"),
        "exit 2",
        "sensor.joint_angle_resolution=1e-250",
    ),
    Case(
        "gait-frequency-subnormal",
        "api",
        "EelLike(3, frequency=5e-324)",
        "ValueError",
        "subnormal",
    ),
    Case(
        "sim-delay-overflow",
        "api",
        "simulate(M, C, R, duration=0.05, actuators=Actuators(delay=1e308))",
        "ValueError",
        "delay=1e+308",
    ),
    Case(
        "load-sample-time-subnormal",
        "loader",
        Load(
            "load_run",
            (
                _NO_MANIFEST,
                Edit(
                    "summary.json", "replace", (b'"sample_time": 0.01', b'"sample_time": 5e-324')
                ),
            ),
        ),
        "RunDirectoryError",
        "'sample_time' must be a number > 0, finite and normal",
    ),
    Case(
        "load-sample-time-inf",
        "loader",
        Load(
            "load_run",
            (
                _NO_MANIFEST,
                Edit("summary.json", "replace", (b'"sample_time": 0.01', b'"sample_time": 1e400')),
            ),
        ),
        "RunDirectoryError",
        "not inf",
    ),
]

LINK_LOADER_CASES = [
    Case(
        "load-summary-link-out",
        "loader",
        Load("load_summary", (_NO_MANIFEST, Edit("summary.json", "link"))),
        "RunDirectoryError",
        "outside the run directory",
    ),
    Case(
        "load-table-link-out",
        "loader",
        Load("load_run", (_NO_MANIFEST, Edit("timeseries.csv", "link"))),
        "RunDirectoryError",
        "outside the run directory",
    ),
    Case(
        "load-listed-link-out",
        "loader",
        Load("load_run", (Edit("summary.json", "link"),)),
        "RunDirectoryError",
        "is a symbolic link to",
    ),
    Case(
        "load-csv-ragged-row",
        "loader",
        Load(
            "load_run",
            (_NO_MANIFEST, Edit("timeseries.csv", "replace", (b"\n0.01,", b"\n0.01,7,"))),
        ),
        "RunDirectoryError",
        "line 3 has",
    ),
    Case(
        "load-csv-word",
        "loader",
        Load(
            "load_run", (_NO_MANIFEST, Edit("timeseries.csv", "replace", (b"\n0.02,", b"\nzero,")))
        ),
        "RunDirectoryError",
        "line 4, column 't': 'zero' is not a number",
    ),
    Case(
        "load-csv-empty-cell",
        "loader",
        Load("load_run", (_NO_MANIFEST, Edit("timeseries.csv", "replace", (b"\n0.01,", b"\n,")))),
        "RunDirectoryError",
        "line 3, column 't': '' is not a number",
    ),
]


#: Every row of the catalogue, in the order of the docs.
CASES: list[Case] = [
    *CLI_CASES,
    *TOML_CASES,
    *API_CASES,
    *ENV_CASES,
    *LOADER_CASES,
    *JOURNAL_CASES,
    *OWNERSHIP_CASES,
    *DIVERGENCE_CASES,
    *WRITE_ERROR_CASES,
    *REPRESENTABLE_CLI_CASES,
    *REPRESENTABLE_TOML_CASES,
    *REPRESENTABLE_API_CASES,
    *LINK_LOADER_CASES,
    *MAGNITUDE_CASES,
    *HANG_CASES,
]


# -- the names the ``api`` and ``env`` expressions use ------------------------------------------


def api_namespace() -> dict:
    """The names the ``api`` rows are evaluated with: uwsnake's API and a 3-link robot.

    ``P`` (3 links), ``M`` (its full model), ``SM`` (its simplified model), ``C`` (a PD
    controller, T = 0.01 s), ``J`` (a joint L1 controller), ``R`` (the gait), and controllers
    that break one rule of the contract each.
    """
    import uwsnake.control as control
    from uwsnake import EelLike, FullModel, LateralUndulation, SimplifiedModel, SnakeParams
    from uwsnake.references.guidance import StraightLineLOS
    from uwsnake.sim import (
        Actuators,
        GaussianSensorNoise,
        Integration,
        JointQuantiser,
        JointSensorNoise,
        Simulation,
        simulate,
    )

    class _Broken(control.Controller):
        sample_time = 0.01

        def reset(self, t0, x0, reference):
            pass

        def update(self, t, x, reference):
            return np.zeros(2)

    class NoSampleTime(_Broken):
        sample_time = None

    class ReturnsTwoManyTorques(_Broken):
        def update(self, t, x, reference):
            return np.zeros(5)

    class ReturnsNaN(_Broken):
        def update(self, t, x, reference):
            return np.full(2, np.nan)

    class ReturnsText(_Broken):
        def update(self, t, x, reference):
            return "abc"

    class Forgetful(_Broken):
        calls = 0

        def update(self, t, x, reference):
            self.calls += 1
            return np.full(2, float(self.calls))

    class NaNGait(LateralUndulation):
        """The lateral undulation until t = 0.02 s, then NaN joint angles."""

        def tabulate(self, times):
            table = super().tabulate(times)
            angles = np.array(table.joint_angles, dtype=float)
            angles[np.asarray(times) > 0.02] = np.nan
            return table._replace(joint_angles=angles)

    params = SnakeParams(n_links=3)
    design = SimplifiedModel(params)
    names = {name: getattr(control, name) for name in control.__all__}
    names.update(
        np=np,
        math=math,
        P=params,
        M=FullModel(params),
        SM=design,
        C=control.JointPD(3, 0.01),
        J=control.JointL1Controller(design, 0.01),
        R=LateralUndulation(2),
        SnakeParams=SnakeParams,
        FullModel=FullModel,
        SimplifiedModel=SimplifiedModel,
        LateralUndulation=LateralUndulation,
        EelLike=EelLike,
        StraightLineLOS=StraightLineLOS,
        Actuators=Actuators,
        GaussianSensorNoise=GaussianSensorNoise,
        JointQuantiser=JointQuantiser,
        JointSensorNoise=JointSensorNoise,
        Integration=Integration,
        Simulation=Simulation,
        simulate=simulate,
        NoSampleTime=NoSampleTime,
        ReturnsTwoManyTorques=ReturnsTwoManyTorques,
        ReturnsNaN=ReturnsNaN,
        ReturnsText=ReturnsText,
        Forgetful=Forgetful,
        NaNGait=NaNGait,
    )
    return names


def env_namespace() -> dict:
    """The names the ``env`` rows are evaluated with (needs gymnasium).

    ``SwimEnv``, ``gymnasium`` and ``started(**kwargs)``: a ``SwimEnv`` after ``reset(seed=0)``.
    """
    import gymnasium

    from uwsnake.envs import SwimEnv

    def started(**kwargs):
        env = SwimEnv(**kwargs)
        env.reset(seed=0)
        return env

    return {"np": np, "math": math, "gymnasium": gymnasium, "SwimEnv": SwimEnv, "started": started}
