"""One Integration settings object: defaults named once, old keywords deprecated, same numbers."""

import dataclasses

import numpy as np
import pytest

from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
from uwsnake.control import JointPD
from uwsnake.sim import Integration, Simulation, run_many
from uwsnake.sim.integration import (
    ADAPTIVE_ATOL,
    ADAPTIVE_RTOL,
    DEFAULT_MAX_RATE,
    SOLVE_IVP_ATOL,
    SOLVE_IVP_RTOL,
)

MODEL = FullModel(SnakeParams(n_links=4))
GAIT = LateralUndulation(3, np.pi / 8, frequency=0.6 * np.pi, phase_shift=np.pi / 4)


def test_tolerances_resolve_to_the_named_defaults_of_each_integrator():
    assert Integration().tolerances == (ADAPTIVE_RTOL, ADAPTIVE_ATOL)
    assert Integration(integrator="solve_ivp").tolerances == (SOLVE_IVP_RTOL, SOLVE_IVP_ATOL)
    assert Integration(integrator="rk4", substeps=4).rtol == SOLVE_IVP_RTOL
    assert Integration().max_rate == DEFAULT_MAX_RATE
    assert Integration(rtol=1e-6) == Integration(rtol=1e-6, atol=ADAPTIVE_ATOL)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"integrator": "euler"}, "integrator='euler'; valid"),
        ({"substeps": 3}, "substeps=3 is for integrator='rk4'"),
        ({"integrator": "rk4", "substeps": 0}, "substeps"),
        ({"rtol": -1.0}, "rtol"),
        ({"max_rate": 0.0}, "max_rate"),
    ],
)
def test_bad_settings_name_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Integration(**kwargs)


def test_simulation_refuses_what_is_not_an_integration():
    with pytest.raises(ValueError, match="integration='rk4' is not an Integration"):
        Simulation(
            model=MODEL,
            controller=JointPD(4, 0.01),
            reference=GAIT,
            duration=0.1,
            integration="rk4",
        )


@pytest.mark.parametrize("compiled", [False, True])
def test_the_old_keywords_warn_and_give_the_same_numbers(compiled):
    settings = Integration(integrator="rk4", substeps=2, max_rate=500.0)
    new = simulate(
        MODEL,
        JointPD(4, 0.01),
        reference=GAIT,
        duration=0.5,
        integration=settings,
        compiled=compiled,
    )
    with pytest.warns(DeprecationWarning, match=r"simulate\(integrator=, substeps=, max_rate="):
        old = simulate(
            MODEL,
            JointPD(4, 0.01),
            reference=GAIT,
            duration=0.5,
            integrator="rk4",
            substeps=2,
            max_rate=500.0,
            compiled=compiled,
        )
    np.testing.assert_array_equal(old.states, new.states)
    assert old.metadata == new.metadata
    with pytest.raises(TypeError, match="unexpected keyword argument 'rtoll'"):
        simulate(MODEL, JointPD(4, 0.01), reference=GAIT, duration=0.5, rtoll=1e-6)


def test_simulation_keywords_and_replace_agree_with_the_object():
    with pytest.warns(DeprecationWarning, match=r"Simulation\(integrator=, substeps="):
        old = Simulation(
            model=MODEL,
            controller=JointPD(4, 0.01),
            reference=GAIT,
            duration=0.2,
            integrator="rk4",
            substeps=3,
        )
    assert old.integration == Integration(integrator="rk4", substeps=3)
    assert (old.integrator, old.substeps, old.rtol) == ("rk4", 3, SOLVE_IVP_RTOL)
    # dataclasses.replace keeps the settings object (no warning) ...
    again = dataclasses.replace(old, seed=1)
    assert again.integration == old.integration
    # ... and runs that share one batch in the compiled executor
    first, second = run_many([old, again])
    np.testing.assert_array_equal(first.states, second.states)
