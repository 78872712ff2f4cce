"""The Gymnasium env: steps/s of ``uwsnake/Swim-v0`` against MuJoCo's Swimmer-v5, and make_vec.

Like with like: every env is created by ``gymnasium.make`` (OrderEnforcing, PassiveEnvChecker,
TimeLimit) and stepped with random actions sampled from its action space (the sampling is in
the time, as in a training loop), resetting when an episode ends. Steps/s is the best of
:data:`REPEATS` runs of :data:`STEPS` steps after a warm-up; the envs take turns in one
process, so the ratio is measured side by side on the shared machine. Target: the torque
mode at least as fast as Swimmer-v5 (skipped, with the reason, when mujoco is not
importable). The vector env (``gymnasium.make_vec(..., vectorization_mode=
"vector_entry_point")``) is timed for N = 1, 4, 16, 64 in env-steps per second, and at
N = 64 with ``num_threads`` = the machine's cores (numba's thread pool, at most
:data:`MAX_THREADS`), every N taking turns in one process; and with ``sincos="polynomial"``
(the lanes' vectorised sines and cosines) at N = 64, one thread and threaded, against N = 1
with the same option (a single robot's plant in the lanes too, so that it is bit-identical
to a row of the batch).
"""

from __future__ import annotations

import time

from performance_page import row

REPEATS = 5
STEPS = 2000  #: single-env steps per timed run
WARM_UP = 200
BATCHES = (1, 4, 16, 64)
VECTOR_ENV_STEPS = 4000  #: env-steps per timed run of the vector env (at least 20 steps)
ENV_ID = "uwsnake/Swim-v0"
MAX_THREADS = 2  #: threads of the threaded N = 64 row (fewer on a machine with fewer cores)


def _single_runner(env):
    """A function stepping ``env`` ``count`` times with random actions (resets included)."""
    env.reset(seed=0)
    env.action_space.seed(0)

    def run(count: int) -> None:
        for _ in range(count):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                env.reset()

    run(WARM_UP)
    return run


def _vector_runner(envs):
    """A function stepping the vector env ``count`` times (it autoresets itself)."""
    envs.reset(seed=0)
    envs.action_space.seed(0)

    def run(count: int) -> None:
        for _ in range(count):
            envs.step(envs.action_space.sample())

    run(20)
    return run


def best_rates(runners: dict, counts: dict) -> dict:
    """Best steps/s of each runner over REPEATS rounds, the runners taking turns."""
    best = dict.fromkeys(runners, 0.0)
    for _ in range(REPEATS):
        for name, run in runners.items():
            start = time.perf_counter()
            run(counts[name])
            best[name] = max(best[name], counts[name] / (time.perf_counter() - start))
    return best


def _swimmer():
    """Swimmer-v5 made by gymnasium, or the reason it cannot be."""
    import gymnasium

    try:
        import mujoco  # noqa: F401

        return gymnasium.make("Swimmer-v5"), None
    except (ImportError, gymnasium.error.DependencyNotInstalled) as error:
        return None, f"mujoco is not importable ({error}); pip install 'gymnasium[mujoco]'"


def single_env_rates() -> tuple[dict, str | None]:
    """Steps/s of the uwsnake env's modes, its SampledLoop path and Swimmer-v5."""
    import gymnasium

    import uwsnake.envs  # noqa: F401  (registers the env)

    envs = {
        "torque": gymnasium.make(ENV_ID),
        "gait": gymnasium.make(ENV_ID, action_type="gait"),
        "torque, SampledLoop": gymnasium.make(ENV_ID, compiled=False),
    }
    swimmer, skipped = _swimmer()
    if swimmer is not None:
        envs["Swimmer-v5"] = swimmer
    runners = {name: _single_runner(env) for name, env in envs.items()}
    return best_rates(runners, dict.fromkeys(runners, STEPS)), skipped


def vector_threads() -> int:
    """Threads of the threaded row: the machine's cores for numba, at most MAX_THREADS."""
    import numba

    return min(MAX_THREADS, numba.config.NUMBA_NUM_THREADS)


def vector_rates() -> dict:
    """Env-steps/s of ``make_vec``: each N of BATCHES, ``"threads"`` (N = 64 threaded) and
    ``"polynomial 1"``, ``"polynomial"``, ``"polynomial threads"`` (``sincos="polynomial"``
    at N = 1, at N = 64 and at N = 64 threaded)."""
    import gymnasium

    import uwsnake.envs  # noqa: F401

    configurations = {n: {"num_envs": n} for n in BATCHES}
    configurations["threads"] = {"num_envs": BATCHES[-1], "num_threads": vector_threads()}
    polynomial = {"sincos": "polynomial"}
    configurations["polynomial 1"] = {"num_envs": 1, **polynomial}
    configurations["polynomial"] = {"num_envs": BATCHES[-1], **polynomial}
    configurations["polynomial threads"] = {
        "num_envs": BATCHES[-1],
        "num_threads": vector_threads(),
        **polynomial,
    }
    runners, counts = {}, {}
    for name, kwargs in configurations.items():
        envs = gymnasium.make_vec(ENV_ID, vectorization_mode="vector_entry_point", **kwargs)
        runners[name] = _vector_runner(envs)
        counts[name] = max(20, VECTOR_ENV_STEPS // kwargs["num_envs"])
    steps = best_rates(runners, counts)
    return {name: steps[name] * kwargs["num_envs"] for name, kwargs in configurations.items()}


def rows(single: dict, skipped: str | None, vector: dict, *, threads: int) -> list[dict]:
    """The table rows (ratios: bigger is faster)."""
    swimmer = single.get("Swimmer-v5")
    torque = single["torque"]
    same = (
        "bit-identical to the SampledLoop path over 600 steps (tests/envs/test_envs_compiled.py)"
    )
    out = [
        row(
            "`Swim-v0` torque mode, `gymnasium.make`, random actions",
            torque,
            "steps/s",
            peer="Swimmer-v5" if skipped is None else f"Swimmer-v5: skipped, {skipped}",
            peer_value=swimmer,
            target=">= 1x",
            holds=None if swimmer is None else torque >= swimmer,
            accuracy=same,
        ),
        row(
            "`Swim-v0` gait mode (PD at 100 Hz), random actions",
            single["gait"],
            "steps/s",
            peer="Swimmer-v5" if skipped is None else f"Swimmer-v5: skipped, {skipped}",
            peer_value=swimmer,
            accuracy="1e-11 of the SampledLoop path over 400 steps",
        ),
        row(
            "`Swim-v0` torque mode, compiled step",
            torque,
            "steps/s",
            peer="`compiled=False` (SampledLoop)",
            peer_value=single["torque, SampledLoop"],
            accuracy=same,
        ),
    ]
    largest = BATCHES[-1]
    names = [(n, f"`make_vec` N = {n}, torque mode") for n in BATCHES[1:]]
    names.append(("threads", f"`make_vec` N = {largest}, torque mode, `num_threads={threads}`"))
    for name, label in names:
        last = name in (largest, "threads")
        out.append(
            row(
                label,
                vector[name],
                "env-steps/s",
                peer="`make_vec` N = 1",
                peer_value=vector[1],
                target=">= 20x" if last else None,
                holds=vector[name] >= 20.0 * vector[1] if last else None,
                accuracy="each row bit-identical to a single env (tests/envs/test_envs_vector.py)"
                if name != "threads"
                else "bit-identical to `num_threads=1` (tests/envs/test_envs_vector.py)",
            )
        )
    same_rows = (
        "each row bit-identical to a single env with `sincos='polynomial'`, any N and "
        "`num_threads` (tests/envs/test_envs_sincos.py); sines within 1 ulp of the C "
        "library's, so a run departs from the default's in its last bits"
    )
    label = f"`make_vec` N = {largest}, torque mode, `sincos='polynomial'`"
    same = "`make_vec` N = 1, `sincos='polynomial'`"
    default = "`make_vec` N = 1, `sincos='libm'` (the default, faster at N = 1)"
    polynomial_rows = (  # figure, peer, value's and peer's names in ``vector``, target
        (label, f"{same} (the same option)", "polynomial", "polynomial 1", ">= 20x"),
        (label, default, "polynomial", 1, ">= 20x"),
        (f"{label}, `num_threads={threads}`", same, "polynomial threads", "polynomial 1", None),
    )
    for figure, peer, name, peer_name, target in polynomial_rows:
        value, peer_value = vector[name], vector[peer_name]
        out.append(
            row(
                figure,
                value,
                "env-steps/s",
                peer=peer,
                peer_value=peer_value,
                target=target,
                holds=None if target is None else value >= 20.0 * peer_value,
                accuracy=same_rows,
            )
        )
    return out


def main() -> dict:
    """Print and return the steps/s figures and the table rows."""
    single, skipped = single_env_rates()
    vector = vector_rates()
    print(f"Gymnasium env steps/s, best of {REPEATS} x {STEPS} steps, envs taking turns:")
    for name, rate in single.items():
        print(f"  {name:22s} {rate:9.0f} steps/s")
    if skipped is not None:
        print(f"  Swimmer-v5 skipped: {skipped}")
    threads = vector_threads()
    print("make_vec (vector_entry_point), torque mode:")
    labels = {
        "threads": f"N = {BATCHES[-1]}, {threads} threads",
        "polynomial 1": "N =   1, sincos='polynomial'",
        "polynomial": f"N = {BATCHES[-1]}, sincos='polynomial'",
        "polynomial threads": f"N = {BATCHES[-1]}, sincos='polynomial', {threads} threads",
    }
    for name, rate in vector.items():
        label = labels.get(name, f"N = {name:3}")
        print(f"  {label:38s} {rate:9.0f} env-steps/s  ({1e6 / rate:6.1f} us per env-step)")
    print(
        f"  N = {BATCHES[-1]} polynomial / N = 1 libm (the default): "
        f"{vector['polynomial'] / vector[1]:.1f}x"
    )
    return {
        "single_steps_per_s": single,
        "swimmer_skipped": skipped,
        "vector_env_steps_per_s": {str(name): rate for name, rate in vector.items()},
        "vector_threads": threads,
        "rows": rows(single, skipped, vector, threads=threads),
    }


if __name__ == "__main__":
    main()
