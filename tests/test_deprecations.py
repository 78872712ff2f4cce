"""The suite's deprecation guard: uwsnake calling its own deprecated API is an error.

pyproject's ``filterwarnings`` turns a :class:`~uwsnake.deprecation.UwsnakeDeprecationWarning`
whose caller is a uwsnake module into an error, and nothing else: a test (or a user) calling
a deprecated form gets a warning, and a library's DeprecationWarning reached from uwsnake's
code stays a warning. The callers below are code compiled with the ``__name__`` of the module
it stands for, which is what the warnings machinery attributes a warning to.
"""

import warnings

import pytest

from uwsnake.deprecation import UwsnakeDeprecationWarning, keyword_only_after


@keyword_only_after
def _scaled(value, factor=1.0, *, offset=0.0):
    return value * factor + offset


def _call_from(module, source):
    """Run ``source`` as code of the module named ``module``; the warnings it left."""
    code = compile(source, f"<{module}>", "exec")
    with warnings.catch_warnings(record=True) as caught:  # the suite's filters stay in force
        exec(code, {"__name__": module, "_scaled": _scaled, "warnings": warnings})
    return [(w.category, str(w.message)) for w in caught]


@pytest.mark.parametrize("module", ["uwsnake", "uwsnake.sim.planner", "uwsnake.experiments.x"])
def test_uwsnake_calling_its_own_deprecated_form_is_an_error(module):
    with pytest.raises(UwsnakeDeprecationWarning, match="passing offset by position"):
        _call_from(module, "_scaled(1.0, 2.0, 3.0)")
    assert _call_from(module, "_scaled(1.0, 2.0, offset=3.0)") == []  # the current form


@pytest.mark.parametrize("module", ["test_something", "uwsnake_contrib", "mypackage.uwsnake"])
def test_another_caller_of_a_deprecated_form_gets_a_warning(module):
    caught = _call_from(module, "assert _scaled(1.0, 2.0, 3.0) == 5.0")
    assert [category for category, _ in caught] == [UwsnakeDeprecationWarning]


def test_a_library_deprecation_reached_from_uwsnake_stays_a_warning():
    caught = _call_from(
        "uwsnake.sim.planner", 'warnings.warn("numpy.foo is deprecated", DeprecationWarning)'
    )
    assert caught == [(DeprecationWarning, "numpy.foo is deprecated")]
