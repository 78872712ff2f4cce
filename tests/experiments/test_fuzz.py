"""Fuzz the scenario keys: any value of any key is run, refused by name, or reported diverged.

Hypothesis draws one or two keys of :data:`uwsnake.experiments.SCHEMA` and gives each a
value of the right type (ordinary, at a bound, or of extreme magnitude) or of a wrong type
(text, booleans, lists, tables, number expressions), as a Python value or as the text of a
``--set KEY=VALUE``. The scenario is a 0.1 s run of ``pd-lateral-undulation`` (``controller``
may be drawn too, so every builder is reached), checked against a small budget as the
command line does, then set up and run. Every outcome must be a result, a ValueError naming
one of the drawn keys (:class:`~uwsnake.experiments.ScenarioError` is one), or a reported
divergence (:class:`~uwsnake.sim.SimulationDiverged`): never another exception.

The draws are derandomized (the same examples on every run) and bounded, so the test takes
a few seconds. Every numeric key also gets every extreme float (1e308, -1e308, the smallest
subnormal, -0.0, nan, inf, -inf) in turn, and a few dozen draws put extreme values on two or
three keys at once; there a numpy warning is a failure too.
"""

from __future__ import annotations

import math
import warnings

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from uwsnake.experiments import SCHEMA, load_scenario, run_scenario
from uwsnake.experiments.budget import check_budget
from uwsnake.sim import SimulationDiverged

#: Magnitudes drawn within each number key's range: tiny to huge.
MAGNITUDES = [1e-300, 1e-9, 1e-3, 0.5, 1.0, 3.0, 1e3, 1e12, 1e300]
#: Values of extreme and boundary magnitude, for every number key.
EXTREMES = [0.0, -0.0, -1.0, 5e-324, 1e-300, 1e-9, 0.5, 1.0, 3.0, 1e3, 1e12, 1e300, 1e308, -1e308]
NON_FINITE = [math.nan, math.inf, -math.inf]
#: Right-typed values of the keys that set the run's length: long runs are left out (they are
#: valid, only slow); the budget refuses the extreme ones.
TIMING = {
    "duration": [0.05, 0.1, 0.2, 0.105, 0.0, -1.0, 1e-300, 1e300],
    "sample_time": [0.01, 0.02, 0.05, 0.003, 0.3, 1e-300, 0.0, -0.01, 1e300],
    "simulation.substeps": [1, 2, 4, 0, -1, 10**9],
    "robot.n_links": [2, 3, 5, 12, 1, 0, -3, 10**6],
}
#: Texts for ``--set KEY=TEXT``: TOML literals and number expressions, good and bad.
TEXTS = [
    "0",
    "1",
    "-1",
    "0.5",
    "1e300",
    "nan",
    "inf",
    '"nan"',
    "pi/8",
    "0.3*pi",
    "1/0",
    "pi**1000",
    "(-8)**(1/3)",
    "-" * 300 + "1",
    "true",
    '"text"',
    "[]",
    "[1, 2]",
    "[nan, 0]",
    "{x = 1}",
    "'../x'",
    "",
    "[",
]
#: The verification integrator (scipy's DOP853) has no step limit: on a stiff plant it runs
#: for hours rather than failing, so the fuzz leaves it out (the compiled ones report it).
INTEGRATORS = ["adaptive", "rk4"]

WRONG_TYPES = st.one_of(
    st.booleans(),
    st.text(max_size=6),
    st.lists(st.integers(-3, 3), max_size=3),
    st.dictionaries(st.sampled_from(["x", "kind"]), st.integers(0, 2), max_size=1),
)


def _valid_magnitudes(key) -> list[float]:
    """The magnitudes of :data:`MAGNITUDES` (both signs where allowed) within ``key``'s range."""
    low = 0.0 if key.positive else key.minimum
    candidates = MAGNITUDES + ([] if low is not None and low >= 0 else [-m for m in MAGNITUDES])
    valid = [
        value
        for value in candidates
        if (low is None or value >= low)
        and (key.maximum is None or value <= key.maximum)
        and not (key.positive and value <= 0)
    ]
    return valid or [key.minimum]


def _numbers(path: str):
    if path in TIMING:
        return st.sampled_from(TIMING[path])
    key = SCHEMA[path]
    return st.one_of(
        st.sampled_from(_valid_magnitudes(key)),  # in range, extreme magnitudes included
        st.sampled_from(_valid_magnitudes(key)),
        st.floats(
            -1e3 if key.minimum is None else key.minimum,
            1e3 if key.maximum is None else key.maximum,
            allow_nan=False,
        ),
        st.sampled_from(EXTREMES + NON_FINITE),  # often out of range
        st.sampled_from(["pi/8", "1e400", "nan", "2**2**2**2**2", "1/0", "(-1)**0.5"]),
    )


def values(path: str):
    """A strategy of values for the key ``path``: right type, extreme, or wrong type."""
    key = SCHEMA[path]
    if key.kind == "float":
        right = _numbers(path)
    elif key.kind == "int":
        right = (
            st.sampled_from(TIMING[path])
            if path in TIMING
            else st.one_of(st.integers(-3, 10), st.sampled_from([2**31, 2**63, -(2**63)]))
        )
    elif key.kind == "bool":
        right = st.booleans()
    elif key.kind == "vector":
        size = key.size or 4
        entries = st.one_of(st.sampled_from(EXTREMES + NON_FINITE), st.floats(-10, 10))
        right = st.lists(entries, min_size=0, max_size=size + 2)
    elif path == "simulation.integrator":
        right = st.sampled_from(INTEGRATORS)
    elif key.choices:
        right = st.sampled_from(list(key.choices))
    else:
        right = st.text(max_size=8)
    if key.kind == "str" and not key.choices:
        return right
    return st.one_of(right, right, WRONG_TYPES)  # two thirds of the right type


KEYS = sorted(SCHEMA)
#: The controller that reads a table, so that a drawn key of the table is used by the run.
READER = {
    "l1": "l1",
    "computed_torque": "computed_torque",
    "mrac": "mrac",
    "sliding_mode": "sliding_mode",
    "orientation": "orientation_l1",
    "heading": "heading_p",
    "los": "los",
}


@st.composite
def overrides(draw):
    """One or two ``(key, value)`` pairs, each a Python value or the text of a ``--set``.

    When a drawn key belongs to a controller's table, that controller is chosen half of the
    time (an override added to the drawn ones: a message must still name a drawn key).
    """
    paths = draw(st.lists(st.sampled_from(KEYS), min_size=1, max_size=2, unique=True))
    readers = [READER[p.partition(".")[0]] for p in paths if p.partition(".")[0] in READER]
    chosen = {}
    if readers and "controller" not in paths and draw(st.booleans()):
        chosen = {"controller": draw(st.sampled_from(readers))}
    if draw(st.booleans()):
        texts = [draw(st.sampled_from(TEXTS) | st.text(max_size=6)) for _ in paths]
        if "simulation.integrator" in paths:  # keep scipy's integrator out (INTEGRATORS)
            texts[paths.index("simulation.integrator")] = draw(st.sampled_from(INTEGRATORS))
        lines = [f"{path}={text}" for path, text in zip(paths, texts, strict=True)]
        return paths, [f"controller={name}" for name in chosen.values()] + lines
    drawn = {path: draw(values(path)) for path in paths}
    return paths, {**chosen, **drawn}


#: The base: a short PD run of the paper's robot.
BASE = load_scenario("pd-lateral-undulation").with_overrides({"duration": 0.1})


def names_a_key(message: str, paths: list[str]) -> bool:
    """Whether ``message`` names one of ``paths`` (its dotted path, its last part, or the
    last word of that: ``simulation.actuator_delay`` as ``delay``)."""
    for path in paths:
        leaf = path.rpartition(".")[2]
        word = leaf.rpartition("_")[2]
        if path in message or leaf in message or (len(word) >= 4 and word in message):
            return True
    return False


def outcome(paths: list[str], changes) -> str:
    """Run ``changes`` on the base; return "ok", "refused" or "diverged" (else raise)."""
    try:
        scenario = BASE.with_overrides(changes)
        check_budget(scenario, memory_bytes=2**30, seconds=2.0)
        run_scenario(scenario)
    except SimulationDiverged:
        return "diverged"
    except ValueError as error:
        kind = type(error)
        assert kind is ValueError or kind.__module__.startswith("uwsnake"), (
            f"{kind.__module__}.{kind.__name__}: {error}"
        )
        assert names_a_key(str(error), paths), f"{changes!r}: {error}"
        return "refused"
    return "ok"


@pytest.mark.slow
@settings(
    max_examples=1000,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(overrides())
def test_any_key_and_value_runs_or_is_refused_by_name(drawn):
    paths, changes = drawn
    event(outcome(paths, changes))  # --hypothesis-show-statistics shows the split


#: The extreme floats every numeric key is given: the largest, its negative, the smallest
#: subnormal, negative zero, and the non-finite ones.
EXTREME_FLOATS = [1e308, -1e308, 5e-324, -5e-324, -0.0, math.nan, math.inf, -math.inf]
NUMERIC_KEYS = [path for path in KEYS if SCHEMA[path].kind in ("float", "int", "vector")]


def _extreme(path: str, value: float):
    """``value`` as the key ``path`` takes it: every entry of a vector of the base's length."""
    if SCHEMA[path].kind != "vector":
        return value
    current = BASE[path]
    size = len(current) if isinstance(current, tuple) and current else SCHEMA[path].size or 2
    return [value] * size


@pytest.mark.parametrize("path", NUMERIC_KEYS)
def test_every_numeric_key_takes_every_extreme_value(path):
    # the controller that reads the key's table is chosen, so its builder sees the value;
    # a numpy warning is a failure (the outcome must be a result, a refusal or a divergence)
    section = path.partition(".")[0]
    chosen = {"controller": READER[section]} if section in READER else {}
    for value in EXTREME_FLOATS:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            result = outcome([path], {**chosen, path: _extreme(path, value)})
        assert result in ("ok", "refused", "diverged")


@settings(
    max_examples=100,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    st.lists(st.sampled_from(NUMERIC_KEYS), min_size=2, max_size=3, unique=True),
    st.data(),
)
def test_extreme_values_together(paths, data):
    # two or three keys at extreme values at once: products of extremes (a huge mass with a
    # huge current, a tiny step with a huge gain) are refused by name, run, or diverge
    changes = {path: _extreme(path, data.draw(st.sampled_from(EXTREME_FLOATS))) for path in paths}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        event(outcome(paths, changes))


def test_the_fuzz_reaches_every_outcome():
    # what the fuzz's property distinguishes, each checked on a known input
    assert outcome(["gait.amplitude"], {"gait.amplitude": 0.2}) == "ok"
    assert outcome(["gait.amplitude"], {"gait.amplitude": "text"}) == "refused"
    assert outcome(["gait.amplitude"], {"gait.amplitude": 1e300}) == "diverged"
    assert outcome(["robot.n_links"], ["robot.n_links=1000000"]) == "refused"  # the budget


def test_the_key_check_can_fail():
    assert names_a_key("simulation.rtol=0.0 must be > 0", ["simulation.rtol"])
    assert names_a_key("delay=0.015 s is not a whole number", ["simulation.actuator_delay"])
    assert not names_a_key("could not convert string to float: 'x'", ["gait.amplitude"])
    with pytest.raises(AssertionError, match="could not convert"):
        # a ValueError that does not name the key fails the property
        outcome(["gait.amplitude"], {"gait.amplitude": _Unconvertible()})


class _Unconvertible(float):
    """A float that numpy cannot convert: the message will not name a key."""

    def __float__(self):
        raise ValueError("could not convert string to float: 'x'")
