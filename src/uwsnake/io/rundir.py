"""Write a run directory: timeseries.csv, summary.json, scenario.toml, figures, manifest.json.

The directory is written as a whole: every file goes into a hidden sibling, ``manifest.json``
(names, sizes, SHA-256 digests) last, and the sibling then replaces the target in one step
(:mod:`uwsnake.io.replace`). A reader sees the previous complete run or the new one; nothing
of a previous run (its figures, animation, report) survives the new one.

A long run is recorded on disk while it runs (:class:`uwsnake.sim.recorder.DiskStore`): its
arrays are written into the hidden sibling from the start (:func:`open_run_directory`) as
``timeseries.<name>.npy`` files, which take the place of ``timeseries.csv`` (the format is
in docs/long-runs.md).
"""

from __future__ import annotations

import contextlib
import dataclasses
import shutil
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Protocol

import numpy as np

from uwsnake import __version__
from uwsnake.analysis.metrics import locomotion_metrics, tracking_metrics
from uwsnake.deprecation import keyword_only_after
from uwsnake.io.files import atomic_write, write_json, write_timeseries
from uwsnake.io.lock import writer_lock
from uwsnake.io.manifest import MANIFEST, write_manifest
from uwsnake.io.png import save_figure
from uwsnake.io.replace import clean_siblings, install, new_partial, resolve_target
from uwsnake.sim.recorder import series_name
from uwsnake.sim.result import Result

__all__ = [
    "RUN_FILES",
    "ScenarioRecord",
    "check_run_target",
    "open_run_directory",
    "summarise",
    "write_run",
]

#: The data files of every run directory (the figures and ``scenario.toml`` come on top).
RUN_FILES = ("timeseries.csv", "summary.json", MANIFEST)


class ScenarioRecord(Protocol):
    """What a run directory records of a scenario (``uwsnake.experiments.Scenario`` is one).

    ``record["name"]`` and ``record["description"]`` go into ``summary.json``,
    ``record.to_toml()`` becomes ``scenario.toml``.

    Parameters
    ----------
    *args, **kwargs
        Not used: a protocol describes a type and is not instantiated.
    """

    def __getitem__(self, key: str) -> object:
        """The value of the scenario key ``key``."""
        ...

    def to_toml(self) -> str:
        """The scenario as a TOML document, every key as run."""
        ...


def summarise(
    result: Result, scenario: ScenarioRecord | None = None, **extra_metrics: float
) -> dict:
    """Return the content of ``summary.json``: scenario, parameters, seed, version, metrics.

    Parameters
    ----------
    result : ~uwsnake.sim.result.Result
        The run.
    scenario : ScenarioRecord, optional
        The scenario run (its name and description); default None.
    **extra_metrics : float
        Further metrics, merged over the tracking and locomotion ones.

    Returns
    -------
    dict
        The summary, JSON-serialisable by :func:`~uwsnake.io.files.write_json`.
    """
    transient = result.metadata.get("transient", 2.0)
    metrics = {
        **tracking_metrics(result, transient),
        **locomotion_metrics(result),
        **extra_metrics,
    }
    return {
        "scenario": None if scenario is None else scenario["name"],
        "description": None if scenario is None else scenario["description"],
        "seed": result.metadata.get("seed"),
        "uwsnake_version": __version__,
        "parameters": dataclasses.asdict(result.params)
        | {"derived": sorted(result.params.derived)},
        "sample_time": result.sample_time,
        "duration": float(result.time[-1] - result.time[0]),
        "integrator": result.metadata.get("integrator"),
        "substeps": result.metadata.get("substeps"),
        "diverged": result.metadata.get("diverged"),
        "metrics": metrics,
    }


def check_run_target(out_dir: str | Path, *, force: bool = False) -> Path:
    """Check, before a long run, that :func:`write_run` may write ``out_dir``; create nothing.

    Parameters
    ----------
    out_dir : str or Path
        The run directory: missing, empty, or a run directory (which is replaced).
    force : bool
        Also accept a non-empty directory that is not a run directory.

    Returns
    -------
    Path
        ``out_dir`` as an absolute path, symbolic links resolved.

    Raises
    ------
    ValueError
        Naming the directory and what is wrong (:func:`uwsnake.io.replace.resolve_target`).
    """
    return resolve_target(out_dir, force=force, create_parents=False)


@contextlib.contextmanager
def open_run_directory(out_dir: str | Path, *, force: bool = False) -> Iterator[Path]:
    """Yield the hidden sibling a run directory is written into; remove it if the block raises.

    For a run recorded on disk while it runs: pass the sibling to a
    :class:`~uwsnake.sim.recorder.DiskStore` and to :func:`write_run` (``partial=``), which
    puts it in place. Ctrl-C or an error inside the block leaves ``out_dir`` as it was.

    The block holds the lock of ``out_dir`` (:func:`uwsnake.io.lock.writer_lock`).

    Parameters
    ----------
    out_dir : str or Path
        The run directory to write.
    force : bool, optional
        Keyword-only. Replace an existing ``out_dir`` that is not a run directory
        (:func:`check_run_target`; default False).

    Yields
    ------
    Path
        The hidden sibling directory to write into.

    Raises
    ------
    ValueError
        If ``out_dir`` may not be replaced (:func:`check_run_target`);
        :class:`~uwsnake.io.lock.RunDirectoryBusy` if another process writes it.
    """
    target = resolve_target(out_dir, force=force)
    with writer_lock(target):
        clean_siblings(target)
        partial = new_partial(target)
        try:
            yield partial
        finally:
            shutil.rmtree(partial, ignore_errors=True)  # gone once write_run installed it


def _series_in(result: Result, partial: Path | None) -> bool:
    """Whether ``result`` is recorded on disk, in ``partial`` (else it is written as CSV)."""
    states = result.states
    if not isinstance(states, np.memmap):  # Result.streamed
        return False
    recorded = Path(str(states.filename)).parent
    if partial is None or recorded.resolve() != partial.resolve():
        raise ValueError(
            f"result is recorded on disk in {str(recorded)!r}; "
            "write_run(partial=...) needs the directory it was recorded in "
            "(open_run_directory)"
        )
    return True


@keyword_only_after
def write_run(
    result: Result,
    out_dir: str | Path,
    *,
    scenario: ScenarioRecord | None = None,
    figures: Mapping[str, object] | None = None,
    plots: bool = True,
    extra_metrics: Mapping[str, float] | None = None,
    extra_files: Mapping[str, Callable[[Path], object]] | None = None,
    force: bool = False,
    partial: Path | None = None,
) -> dict:
    """Write the run directory of ``result`` at ``out_dir``, replacing it as a whole.

    Every file is written into a hidden sibling ``.<name>.partial-<tag>-<hex>``,
    ``manifest.json`` last; the sibling then takes the place of ``out_dir`` in one step, and
    the previous directory (a run, or an empty directory) is deleted with everything in it.
    Leftovers of killed writers of ``out_dir`` are cleaned first (see
    :func:`uwsnake.io.replace.clean_siblings`).

    Parameters
    ----------
    result : Result
        The run.
    out_dir : str or Path
        The run directory (its parents are created if needed): missing, empty, or a run
        directory; any other directory only with ``force``.
    scenario : ScenarioRecord, optional
        Written as ``scenario.toml`` (every key as run); its name and description go into
        ``summary.json``.
    figures : dict of str to matplotlib.figure.Figure or bytes, or callable, optional
        The figures, each written as ``<key>.png``: a Figure by
        :func:`uwsnake.io.png.save_figure`, bytes (a PNG file already encoded) as they are.
        The standard ones are :func:`uwsnake.plots.figures.standard_figures`, or as PNG bytes
        :func:`uwsnake.plots.render.render_figures`. A callable ``figures() -> dict`` is
        called once the data files are written (e.g.
        :meth:`uwsnake.plots.render.FigureRenderer.render_later`'s, which waits for figures
        drawn meanwhile in other processes).
    plots : bool
        Write ``figures``; False writes none (the data files only).
    extra_metrics : dict, optional
        Added to ``summary.json``'s metrics.
    extra_files : dict of str to callable, optional
        More files of the run, by file name: ``writer(path)`` writes the file ``path`` (inside
        the temporary directory); they are listed in ``manifest.json`` like the others.
    force : bool
        Replace ``out_dir`` even when it is a non-empty directory that is not a run
        directory, deleting what it holds.
    partial : Path, optional
        The sibling of :func:`open_run_directory` the run was recorded into; a run
        recorded on disk (``result.streamed``) keeps its ``timeseries.<name>.npy`` files
        instead of ``timeseries.csv``.

    Returns
    -------
    dict
        The summary written to ``summary.json``.

    Raises
    ------
    ValueError
        If ``out_dir`` may not be replaced (:func:`check_run_target`), an extra file name
        is not a plain file name, or a file cannot be written (a full disk: the
        :class:`OSError` is chained); ``out_dir`` is then unchanged.
        :class:`~uwsnake.io.lock.RunDirectoryBusy` (a ValueError) if another process is
        writing ``out_dir`` (its lock, :func:`uwsnake.io.lock.writer_lock`, is held while
        the files are written and put in place).
    """
    target = resolve_target(out_dir, force=force)
    extra_files = dict(extra_files or {})
    if not callable(figures):  # a callable's names are checked when it answers
        _check_extra_names(extra_files, figures or {})
    streamed = _series_in(result, partial)
    summary = summarise(result, scenario, **(extra_metrics or {}))
    if streamed:  # the order of the logged signals, which the file names lose
        summary["signals"] = list(result.signals)
    with writer_lock(target):
        if partial is None:
            clean_siblings(target)
            partial = new_partial(target)
        _write_into(
            partial,
            target,
            result=None if streamed else result,
            summary=summary,
            scenario=scenario,
            figures=(figures or {}) if plots else {},
            extra_files=extra_files,
        )
    return summary


def _check_extra_names(extra_files: Mapping[str, object], figures: Mapping[str, object]) -> None:
    """Refuse an extra file named as a run file, a recorded array, a figure or not plainly."""
    reserved = {*RUN_FILES, "scenario.toml"} | {f"{name}.png" for name in figures}
    for name in extra_files:
        if (
            name in reserved
            or series_name(name) is not None  # a recorded array
            or Path(name).name != name
            or name.startswith(".")
            or not name
        ):
            raise ValueError(f"extra_files: {name!r} is not a free, plain file name")


def _write_into(
    partial: Path,
    target: Path,
    *,
    result: Result | None,
    summary: dict,
    scenario: ScenarioRecord | None,
    figures: Mapping[str, object] | Callable[[], Mapping[str, object]],
    extra_files: Mapping[str, Callable[[Path], object]],
) -> None:
    """Write the files of a run into ``partial``, then put it at ``target``.

    ``result`` is written as ``timeseries.csv`` (None: its arrays are in ``partial``
    already); a callable ``figures`` is called after the data files. On any error
    ``partial`` is removed; an :class:`OSError` becomes a ValueError naming ``target``.
    """
    try:
        if result is not None:
            write_timeseries(partial / "timeseries.csv", result)
        write_json(partial / "summary.json", summary)
        if scenario is not None:
            with atomic_write(partial / "scenario.toml") as handle:
                handle.write(scenario.to_toml())
        if callable(figures):  # drawn meanwhile (uwsnake.plots.render): wait for them now
            figures = figures()
            _check_extra_names(extra_files, figures)
        for name, figure in figures.items():
            if isinstance(figure, bytes):  # encoded already (uwsnake.plots.render)
                with atomic_write(partial / f"{name}.png", "wb") as handle:
                    handle.write(figure)
            else:
                save_figure(figure, partial / f"{name}.png")
        for name, writer in extra_files.items():
            writer(partial / name)
        write_manifest(partial)
        install(partial, target)
    except BaseException as error:
        shutil.rmtree(partial, ignore_errors=True)
        if isinstance(error, OSError):
            raise ValueError(f"cannot write the run directory {str(target)!r}: {error}") from error
        raise
