import math

import pytest

from uwsnake import SnakeParams


def test_paper_preset_matches_printed_values():
    p = SnakeParams.paper()
    assert (p.n_links, p.link_length, p.mass) == (9, 0.125, 0.75)
    assert (p.c_t, p.c_n, p.mu_t, p.mu_n) == (0.2209, 9.375, 0.0, 0.5522)
    assert (p.c_t2, p.c_n2) == (p.c_t, p.c_n)
    l = 0.0625
    assert p.lambda1 == pytest.approx(0.5522 * l**2 / 3)
    assert p.lambda2 == pytest.approx(9.375 * l**2 / 3)
    assert p.lambda3 == pytest.approx(9.375 * l**3 / 4)
    assert p.inertia == pytest.approx(0.75 * l**2 / 3)


def test_physical_constructor_formulas():
    p = SnakeParams.from_physical()
    # erratum 6: c_t and mu_n match the printed values, c_n is half the printed one
    assert p.c_t == pytest.approx(0.2209, rel=1e-3)
    assert p.mu_n == pytest.approx(0.5522, rel=1e-3)
    assert p.c_n == pytest.approx(9.375 / 2)
    assert p.lambda1 == pytest.approx(p.mu_n * 0.0625**2 / 3)


def test_explicit_coefficients_and_replace_rederives():
    p = SnakeParams(c_n=4.0, lambda2=0.5)
    assert p.lambda2 == 0.5 and p.c_n2 == 4.0
    q = p.replace(c_n=8.0)
    assert q.c_n2 == 8.0  # derived again
    assert q.lambda2 == 0.5  # explicit, kept
    assert q.lambda3 == pytest.approx(8.0 * 0.0625**3 / 4)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_links": 1}, "n_links"),
        ({"n_links": 3.0}, "n_links"),
        ({"n_links": True}, "n_links"),
        ({"link_length": 0.0}, "link_length"),
        ({"mass": -1.0}, "mass"),
        ({"c_n": -0.1}, "c_n"),
        ({"c_t2": math.nan}, "c_t2"),
        ({"mu_n": math.inf}, "mu_n"),
        ({"lambda3": "big"}, "lambda3"),
        ({"current": (0.1,)}, "current"),
        ({"current": (0.1, math.nan)}, r"current\[1\]"),
        ({"current": 3.0}, "current"),
    ],
)
def test_bad_values_name_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SnakeParams(**kwargs)


def test_replace_rejects_unknown_field():
    with pytest.raises(ValueError, match="unknown SnakeParams field"):
        SnakeParams().replace(drag=1.0)


def test_the_coefficient_table_is_the_fluid_fields_of_snake_params():
    from dataclasses import fields

    from uwsnake.params import COEFFICIENTS, PARAMETER_UNITS, coefficient_names

    names = [f.name for f in fields(SnakeParams) if f.init]
    assert [c.name for c in COEFFICIENTS] == names[3:-1]  # after n_links, link_length, mass
    assert list(PARAMETER_UNITS) == names
    assert set(coefficient_names(family="drag")) | set(coefficient_names(family="added_mass")) == {
        c.name for c in COEFFICIENTS
    }
    # a derived default is derived: left None it takes its formula, given it is kept
    assert set(SnakeParams().derived) == set(coefficient_names(derived=True))
    with pytest.raises(ValueError, match="family='lift' is not a coefficient family"):
        coefficient_names(family="lift")


def test_every_coefficient_reaches_the_kernel_and_the_robot_keys():
    from uwsnake.experiments import SCHEMA
    from uwsnake.models.full import FullModel
    from uwsnake.params import COEFFICIENTS

    base = SnakeParams(c_t2=0.3, c_n2=9.0, lambda1=1e-3, lambda2=2e-3, lambda3=3e-3, mu_t=0.1)
    vector = FullModel(base).coefficients(base)
    for item in COEFFICIENTS:
        changed = base.replace(**{item.name: 2.0 * getattr(base, item.name)})
        assert not (FullModel(changed).coefficients(changed) == vector).all(), item.name
        key = SCHEMA[f"robot.{item.name}"]
        assert (key.unit, key.default, key.minimum) == (item.unit, None, 0.0)
