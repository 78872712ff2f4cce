"""Monte Carlo robustness sweeps of a scenario.

A sweep runs ``N`` perturbed copies of one scenario and reports the spread of the metrics
of :data:`METRICS`. Sample ``i`` depends only on ``(seed, i)`` and on the distribution,
never on ``N``, on the number of workers or on where it runs, so a sweep gives identical
results on one core, on all cores and on a Dask distributed cluster
(``scheduler="tcp://host:port"``; the executor is :mod:`uwsnake.experiments.parallel`).

The distribution
----------------
Sample ``i`` of a sweep with seed ``S`` draws from
``numpy.random.default_rng(numpy.random.SeedSequence(S, spawn_key=(i,)))`` (the same stream
as ``numpy.random.SeedSequence(S).spawn(N)[i]`` for every ``N > i``), always in this order
and whatever is enabled:

1. ``z_d, z_a ~ N(0, 1)``: the plant's drag family (``c_t``, ``c_n``, ``c_t2``, ``c_n2``,
   ``lambda2``, ``lambda3``) is scaled by the log-normal factor ``exp(drag_sigma z_d)``,
   applied as ``plant.drag_scale`` (times the scenario's own value); the plant's added
   mass (``mu_t``, ``mu_n``, ``lambda1``) by ``exp(added_mass_sigma z_a)`` as
   ``plant.added_mass_scale``. Median 1, ``sigma = 0.1`` by default: about +-10 % at one
   standard deviation. The design model (the ``robot`` table) is not perturbed.
2. ``u_s, u_d ~ U[0, 1)``: with ``current_speed > 0`` an ocean current of speed
   ``current_speed u_s`` [m/s] towards the direction ``2 pi u_d`` [rad] replaces
   ``robot.current`` (off by default).
3. The run's ``seed`` (sensor noise, paper-case disturbances): an integer in ``[0, 2**32)``.

Every finished sample is appended to ``journal.jsonl`` in the output directory
(:class:`uwsnake.io.journal.Journal`: a line per sample, one ``write`` and one ``fsync`` per
finished task); a sweep interrupted by Ctrl-C or a crash keeps them, and running it again
into the same directory (``resume``) runs only the missing samples.

Any other keys: ``design=Design(...)`` (:mod:`~.design`, ``uwsnake sweep --vary KEY=SPEC``)
varies only the keys it lists, on a grid or drawn from distributions (random, Latin
hypercube or Sobol'), every value validated before the first run; with ``sensitivity`` the
sweep reports Sobol' indices (:mod:`~.sensitivity`).

Modules: :mod:`~.distributions` (the default draws), :mod:`~.design` (any key),
:mod:`~.evaluation` (the metrics of one run), :mod:`~.statistics` (their spread),
:mod:`~.sensitivity`, :mod:`~.run` (:func:`run_sweep`), :mod:`~.result`, :mod:`~.writers`
(the files) and :mod:`~.table` (:func:`load_sweep`).
"""

from uwsnake.experiments.parallel import DEFAULT_CONNECT_TIMEOUT, SchedulerError, run_parallel
from uwsnake.experiments.sweep.design import DESIGNS, DISTRIBUTIONS, Design, Factor, parse_factor
from uwsnake.experiments.sweep.distributions import Distribution, draw_sample, sample_scenario
from uwsnake.experiments.sweep.evaluation import METRIC_UNITS, METRICS, evaluate
from uwsnake.experiments.sweep.result import SweepInterrupted, SweepResult
from uwsnake.experiments.sweep.run import DEFAULT_BATCH_SIZE, JOURNAL, run_sweep
from uwsnake.experiments.sweep.sensitivity import sobol_indices
from uwsnake.experiments.sweep.statistics import PERCENTILES, summarise_samples
from uwsnake.experiments.sweep.table import load_sweep
from uwsnake.experiments.sweep.writers import write_csv, write_sweep

__all__ = [
    "DEFAULT_BATCH_SIZE",
    "DEFAULT_CONNECT_TIMEOUT",
    "DESIGNS",
    "DISTRIBUTIONS",
    "JOURNAL",
    "METRICS",
    "METRIC_UNITS",
    "PERCENTILES",
    "Design",
    "Distribution",
    "Factor",
    "SchedulerError",
    "SweepInterrupted",
    "SweepResult",
    "draw_sample",
    "evaluate",
    "load_sweep",
    "parse_factor",
    "run_parallel",
    "run_sweep",
    "sample_scenario",
    "sobol_indices",
    "summarise_samples",
    "write_csv",
    "write_sweep",
]
