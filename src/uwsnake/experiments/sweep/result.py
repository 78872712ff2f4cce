"""What a sweep returns: :class:`SweepResult`, or :class:`SweepInterrupted` when it stops early."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from uwsnake.experiments.parallel import Usage

__all__ = ["SweepInterrupted", "SweepResult"]


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep.

    Attributes
    ----------
    rows : list of dict
        One per sample, by index: ``index``, ``seed``, ``drag_scale``,
        ``added_mass_scale``, ``current_x``, ``current_y`` (what the plant ran with),
        ``diverged``, ``diverged_at``, ``simulated`` and
        :data:`uwsnake.experiments.sweep.METRICS`.
    summary : dict
        :func:`uwsnake.experiments.sweep.summarise_samples` of the rows.
    config : dict
        Scenario (as run, TOML), seed and distribution: what identifies the sweep.
    resumed : int
        Samples taken from an earlier run's journal.
    out_dir : Path or None
        Where the files went.
    usage : Usage or None
        The workers that ran the samples: their number, start method and CPU time.
    cpu_s : float
        CPU seconds of the whole sweep: this process's and the workers' (NaN if unknown).
    """

    rows: list
    summary: dict
    config: dict
    resumed: int = 0
    out_dir: Path | None = field(default=None)
    usage: Usage | None = None
    cpu_s: float = math.nan


class SweepInterrupted(RuntimeError):
    """A sweep stopped before its last sample; the finished ones are in the journal.

    Parameters
    ----------
    done : int
        Samples finished (journalled).
    total : int
        Samples asked for.
    journal : Path or None
        The journal holding them (None: a sweep that writes nothing).
    cause : BaseException, optional
        What stopped the sweep, named in the message unless it is a KeyboardInterrupt.

    Attributes
    ----------
    done, total : int
        Samples finished (journalled) and asked for.
    journal : Path or None
        The journal holding them.
    """

    def __init__(
        self, done: int, total: int, journal: Path | None, cause: BaseException | None = None
    ) -> None:
        self.done, self.total, self.journal = done, total, journal
        why = (
            ""
            if cause is None or isinstance(cause, KeyboardInterrupt)
            else (f" by {type(cause).__name__}: {cause}")
        )
        where = (
            f"; the finished samples are kept in {str(journal)!r}: run the same command again "
            "(or with --resume) to complete it"
            if journal is not None
            else ""
        )
        super().__init__(f"sweep interrupted{why} after {done} of {total} samples{where}")
