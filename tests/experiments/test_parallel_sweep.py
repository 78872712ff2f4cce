"""Sweeps on both cores: shared designs, balanced batches, forked workers, CPU accounting."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from uwsnake.experiments import load_scenario, run_scenario
from uwsnake.experiments.batch import KEPT_DESIGNS, run_scenarios, setups
from uwsnake.experiments.registry import sections
from uwsnake.experiments.sweep import Distribution, draw_sample, run_sweep, sample_scenario
from uwsnake.experiments.sweep.evaluation import evaluate, outcome_metrics
from uwsnake.experiments.sweep.run import balanced_chunks


def samples(name, count, overrides=None, distribution=None):
    base = load_scenario(name).with_overrides({"duration": 1.0, **(overrides or {})})
    distribution = distribution or Distribution(added_mass_sigma=0.2)
    return [sample_scenario(base, draw_sample(distribution, 3, index=i)) for i in range(count)]


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("paper-case1", {}),
        ("paper-case2", {"l1.reference": "inverse"}),
        ("pd-lateral-undulation", {}),
    ],
)
def test_shared_designs_give_the_bits_of_one_setup_per_scenario(name, overrides):
    scenarios = samples(name, 4, overrides)
    assert len({s["plant.drag_scale"] for s in scenarios}) == 4  # the plants differ
    for batched, scenario in zip(run_scenarios(scenarios), scenarios, strict=True):
        single = run_scenario(scenario)
        assert np.array_equal(batched.states, single.states)
        assert np.array_equal(batched.torques, single.torques)
        shared = set(single.signals) & set(batched.signals)
        assert {"noise", "sigma_true", "y_id", "u_id"} <= shared or name.startswith("pd")
        for signal in shared:
            assert np.array_equal(batched.signals[signal], single.signals[signal]), signal


def test_a_design_is_shared_by_value_and_only_by_compiled_runs():
    first, second = samples("paper-case1", 2)
    other = first.with_overrides({"l1.bandwidth": 3.0})
    again = load_scenario("paper-case1").with_overrides({"duration": 1.0, "seed": 9})
    built = setups([first, second, other, again])
    assert built[1].controller is built[0].controller  # drawn plants, one design
    assert built[3].controller is built[0].controller  # equal values, loaded apart
    assert built[2].controller is not built[0].controller  # another bandwidth
    assert built[1].model.params.c_n != built[0].model.params.c_n
    assert built[1].simulation.seed == second["seed"] != built[0].simulation.seed
    assert built[1].disturbance is not built[0].disturbance
    mrac = setups(samples("paper-case3", 2, {"controller": "mrac"}))  # the Python loop
    assert mrac[1].controller is not mrac[0].controller


def test_kept_designs_serve_later_calls_and_stay_bounded():
    first, second = samples("paper-case1", 2)
    kept = {}
    one = setups([first], kept)[0]
    two = setups([second], kept)[0]  # another call: the design of the first
    assert two.controller is one.controller and len(kept) == 1
    for bandwidth in range(1, KEPT_DESIGNS + 3):
        setups([first.with_overrides({"l1.bandwidth": float(bandwidth)})], kept)
    assert len(kept) == KEPT_DESIGNS
    assert setups([second], kept)[0].controller is not one.controller  # the oldest went
    alone = run_scenario(second)
    again = run_scenarios([second], designs=kept)[0]
    assert np.array_equal(again.states, alone.states)


@pytest.mark.parametrize(
    "distribution", [Distribution(), Distribution(added_mass_sigma=0.0, current_speed=0.3)]
)
def test_a_sample_is_the_scenario_with_the_perturbed_keys_overridden(distribution):
    base = load_scenario("paper-case2").with_overrides({"duration": 1.0, "plant.drag_scale": 1.5})
    for i in range(3):
        draw = draw_sample(distribution, 11, index=i)
        sample = sample_scenario(base, draw)
        overrides = {"seed": draw["seed"], "plant.drag_scale": 1.5 * draw["drag_factor"]}
        if distribution.perturbs_added_mass:
            overrides["plant.added_mass_scale"] = draw["added_mass_factor"]
        if draw["current"] is not None:
            overrides["robot.current"] = draw["current"]
        expected = base.with_overrides(overrides)
        assert sample.values == expected.values and sample.explicit == expected.explicit
        assert isinstance(sample.explicit, frozenset)
        assert all(sample.section(name) == expected.section(name) for name in sections())


@pytest.mark.slow
def test_sweep_rows_do_not_depend_on_workers_or_batch_size():
    scenario = load_scenario("paper-case1").with_overrides({"duration": 1.0})
    runs = [
        run_sweep(scenario, 7, seed=4, workers=workers, batch_size=size)
        for workers, size in ((1, 1), (1, 7), (2, 1), (2, 3), (2, 10))
    ]
    texts = {json.dumps(run.rows) for run in runs}  # bit for bit (floats by repr)
    assert len(texts) == 1
    assert [row["index"] for row in runs[0].rows] == list(range(7))
    assert runs[3].usage.workers == 2 and runs[0].usage.start_method == "in-process"
    with pytest.raises(ValueError, match="batch_size=0"):
        run_sweep(scenario, 2, workers=1, batch_size=0)


@pytest.mark.parametrize("name", ["paper-case1", "paper-orientation", "los-waypoints"])
def test_sweep_metrics_need_no_post_processing(name):
    # a sweep skips the derived signals (ideal response, true uncertainty): its metrics
    # must be those of the fully post-processed run
    scenario = load_scenario(name).with_overrides({"duration": 4.0})
    full = outcome_metrics(scenario, run_scenarios([scenario])[0])
    bare = run_scenarios([scenario], post_process=False)[0]
    assert outcome_metrics(scenario, bare) == full
    assert not {"sigma_true", "y_id", "u_id"} & set(bare.signals)  # the work was skipped
    assert evaluate(scenario) == full
    assert not math.isnan(full["rms_tracking_error"])


@pytest.mark.parametrize(
    ("count", "batch", "workers", "sizes"),
    [
        (200, 10, 2, [10] * 20),
        (15, 10, 2, [8, 7]),
        (25, 10, 2, [7, 6, 6, 6]),
        (3, 10, 4, [1, 1, 1]),
        (7, 1, 2, [1] * 7),
        (9, 4, 1, [3, 3, 3]),
        (0, 10, 2, []),
    ],
)
def test_balanced_chunks(count, batch, workers, sizes):
    indices = list(range(100, 100 + count))
    chunks = balanced_chunks(indices, batch, workers=workers)
    assert [len(chunk) for chunk in chunks] == sizes
    assert [i for chunk in chunks for i in chunk] == indices


#: In a fresh process (no thread of another test): a tqdm bar starts tqdm's monitor thread,
#: which outlives it; the pool must still fork, and count its workers' CPU time.
FORK_PAST_TQDM = """
import json, threading, time
from tqdm import tqdm
from uwsnake.experiments.parallel import Usage, run_parallel


def burn(seconds):
    start = time.process_time()
    while time.process_time() - start < seconds:
        pass
    return seconds


tqdm(total=1, disable=True).close()
threads = threading.active_count()
pool, here = Usage(), Usage()
values = run_parallel(burn, [0.1] * 4, workers=2, usage=pool)
run_parallel(burn, [0.05] * 2, workers=1, usage=here)
print(json.dumps([threads, values, vars(pool), vars(here)]))
"""


@pytest.mark.slow
def test_pool_forks_past_tqdm_monitor_and_counts_the_workers_cpu():
    done = subprocess.run(
        [sys.executable, "-c", FORK_PAST_TQDM], capture_output=True, text=True, check=True
    )
    threads, values, pool, here = json.loads(done.stdout)
    assert threads == 2 and values == [0.1] * 4
    assert pool["start_method"] == "fork" and pool["workers"] == 2
    assert pool["remote_cpu_s"] == pool["task_cpu_s"] >= 0.4
    assert here["start_method"] == "in-process" and here["remote_cpu_s"] == 0.0
    assert here["task_cpu_s"] >= 0.1


def test_sweep_cpu_counts_the_workers():
    result = run_sweep(
        load_scenario("paper-case1").with_overrides({"duration": 1.0}), 4, workers=2
    )
    assert result.usage.workers == 2 and result.usage.remote_cpu_s > 0
    assert result.cpu_s >= result.usage.remote_cpu_s
