"""The stated API conventions, checked on every public name (python-control's meta-tests).

In the style of python-control's ``kwargs_test.py`` and ``docstrings_test.py``: the public
API is walked (every module's ``__all__``), each rule lists its offenders precisely, and the
exceptions to a rule are written here with their reason. The rules (docs/architecture.md,
"Conventions that hold everywhere"):

1. Public functions, methods and constructors take keyword-only arguments after the first
   two. Restated with its exceptions: records (dataclasses and named tuples, whose fields
   are positional by construction), exceptions (raised by the package), and the callbacks of
   a contract, whose argument order is the contract (``Controller.reset(t0, x0,
   reference)``, ``update(t, x, reference)``, ``Disturbance.sample(t, x, torque)``,
   ``rhs(t, x, torque)``, as python-control's ``(t, x, u, params)``); and the names a
   deprecated alias still serves, which keep their old call form until the alias is removed
   (``DEPRECATED_FORM``).
2. A public function of two or more arguments has a numpydoc ``Parameters`` section
   (a method may inherit its contract's).
3. A value in Hz has a name ending in ``_hz`` (angular frequencies are rad/s): parameters
   documented in Hz, scenario keys in Hz, and the Hz locals at the env boundary.
"""

import ast
import dataclasses
import importlib
import inspect
import pkgutil
import re
import warnings
from pathlib import Path

import pytest

import uwsnake
from uwsnake.control.base import Controller
from uwsnake.sim.disturbance import Disturbance

SOURCE = Path(uwsnake.__file__).parent


def _modules():
    modules = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the moved-name shims
        for info in pkgutil.walk_packages(uwsnake.__path__, "uwsnake."):
            try:
                modules.append(importlib.import_module(info.name))
            except ImportError as error:  # an optional extra that is not installed
                if (error.name or "").startswith("uwsnake"):
                    raise
    return modules


def _public():
    """``{qualified name: object}`` of the public functions, classes and their methods."""
    found = {}
    for module in _modules():
        for name in getattr(module, "__all__", ()):
            value = getattr(module, name, None)
            if not (inspect.isfunction(value) or inspect.isclass(value)):
                continue
            if not getattr(value, "__module__", "").startswith("uwsnake"):
                continue
            found.setdefault(f"{value.__module__}.{value.__qualname__}", value)
    for qualified, value in list(found.items()):
        if inspect.isclass(value):
            for name, member in vars(value).items():
                if isinstance(member, staticmethod | classmethod):
                    member = member.__func__
                if not name.startswith("_") and inspect.isfunction(member):
                    found[f"{qualified}.{name}"] = member
    return found


PUBLIC = _public()


def _is_record(value) -> bool:
    return inspect.isclass(value) and (
        dataclasses.is_dataclass(value)
        or issubclass(value, tuple)
        or issubclass(value, BaseException)
    )


def _is_contract_callback(qualified: str) -> bool:
    """A method whose argument order is a contract's (module docstring, rule 1)."""
    owner_name, _, method = qualified.rpartition(".")
    owner = PUBLIC.get(owner_name)
    if not inspect.isclass(owner):
        return False
    for contract in (Controller, Disturbance):
        if issubclass(owner, contract) and method in vars(contract):
            return True
    return method == "rhs"  # the dynamics f(t, x, u) of a model


def _parameters(value):
    try:
        signature = inspect.signature(value)
    except (TypeError, ValueError):
        return None
    return [p for p in signature.parameters.values() if p.name not in ("self", "cls")]


def _offenders(rule) -> list[str]:
    return sorted(name for name, value in PUBLIC.items() if rule(name, value))


def _check(offenders: list[str], what: str) -> None:
    new = sorted(set(offenders))
    assert not new, f"{len(new)} public names break the rule ({what}):\n  " + "\n  ".join(new)


# -- 1. keyword-only after the first two ---------------------------------------------------


#: Signatures whose positional order is a contract or a standard form (rule 1's exceptions).
POSITIONAL_BY_DESIGN = {
    "uwsnake.sim.planner.simulate": "the closed loop (plant, controller, reference), as "
    "scipy's solve_ivp(fun, t_span, y0)",
    "uwsnake.control.actuator_model.allocate": "a box (command, low, high), as numpy.clip",
    "uwsnake.sim.recorder.read_rows": "a row slice (array, start, stop)",
    "uwsnake.sim.recorder.MemoryStore.write": "the store contract write(name, start, rows)",
    "uwsnake.sim.recorder.DiskStore.write": "the store contract write(name, start, rows)",
    "uwsnake.sim.python_loop.PlantSide.apply": "a step of the sample period, (k, t, x, u)",
    "uwsnake.sim.python_loop.PlantSide.integrate": "the plant's dynamics order (t, x, u, rate)",
    "uwsnake.models.simplified.SimplifiedModel.heading_acceleration": "dynamics (x, dx, u)",
}

#: Names a deprecated alias serves: their signature is the one the alias promised, kept for its
#: last release (a name defined in a private module is still checked like any other: the
#: private modules' ``__all__`` are the package's internal API, and this one is reached from a
#: public module).
DEPRECATED_FORM = {
    "uwsnake.sim._batch_runs.run_linear_form": "the 0.1.x uwsnake.sim.batch_runs form "
    "(model, form, reference); the alias is removed in the next release",
    "uwsnake.sim._batch_runs.simulate_batch": "the 0.1.x uwsnake.sim.batch_runs form "
    "(model, controller, reference); the alias is removed in the next release",
}


def _too_many_positional(name, value) -> bool:
    if _is_record(value) or _is_contract_callback(name):
        return False
    if name in POSITIONAL_BY_DESIGN or name in DEPRECATED_FORM:
        return False
    parameters = _parameters(value)
    if parameters is None:
        return False
    kinds = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return sum(p.kind in kinds for p in parameters) > 2


def test_keyword_only_after_the_first_two():
    _check(_offenders(_too_many_positional), "keyword-only after two")


# -- 2. a Parameters section ---------------------------------------------------------------


def _documents(value) -> bool:
    return bool(re.search(r"^Parameters\n-{3,}$", inspect.getdoc(value) or "", re.M))


def _undocumented(name, value) -> bool:
    if inspect.isclass(value) and _is_record(value):
        return False  # a record documents its fields as Attributes
    parameters = _parameters(value)
    if parameters is None:
        return False
    if len([p for p in parameters if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]) < 2:
        return False
    if _documents(value):
        return False
    owner = PUBLIC.get(name.rpartition(".")[0])
    if inspect.isclass(owner):  # a method may inherit its contract's section
        method = name.rpartition(".")[2]
        for base in owner.__mro__[1:]:
            if method in vars(base) and _documents(vars(base)[method]):
                return False
    return True


def test_public_functions_of_two_or_more_arguments_have_a_parameters_section():
    _check(_offenders(_undocumented), "a numpydoc Parameters section")


# -- 3. Hz names end in _hz ----------------------------------------------------------------


def _hz_parameters(value) -> list[str]:
    """The parameters ``value``'s docstring gives in Hz."""
    doc = inspect.getdoc(value) or ""
    match = re.search(r"^Parameters\n-{3,}\n(.*?)(?:\n\n[A-Z][a-z]+\n-{3,}|\Z)", doc, re.M | re.S)
    if match is None:
        return []
    found, names = [], []
    for line in match.group(1).splitlines():
        header = re.match(r"^(\w[\w, ]*?)\s*:", line)
        if header and not line.startswith(" "):
            names = [name.strip() for name in header.group(1).split(",")]
        elif re.search(r"\[Hz\]|\bHz\b", line) and not re.search(r"\[(?!Hz\])[^]]*\]", line):
            found.extend(names)  # in Hz, and no other unit on the line
    return found


def test_parameters_in_hz_end_in_hz():
    offenders = sorted(
        f"{name}({parameter})"
        for name, value in PUBLIC.items()
        for parameter in _hz_parameters(value)
        if not parameter.endswith("_hz")
    )
    assert not offenders, "parameters documented in Hz:\n  " + "\n  ".join(offenders)


def test_scenario_keys_in_hz_end_in_hz():
    from uwsnake.experiments import SCHEMA

    offenders = [
        path for path, key in SCHEMA.items() if key.unit == "Hz" and not path.endswith("_hz")
    ]
    assert not offenders, offenders
    assert any(key.unit == "Hz" for key in SCHEMA.values())  # the rule has a case to check


def test_hz_locals_at_the_env_boundary_end_in_hz():
    """In ``envs/`` a gait frequency comes from the action in Hz: no local is ``frequency``."""
    offenders = set()
    for path in sorted((SOURCE / "envs").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                if "frequency" in node.id and not node.id.endswith("_hz"):
                    offenders.add(f"envs/{path.name}:{node.lineno} {node.id}")
    _check(sorted(offenders), "Hz locals end in _hz")


# -- the deprecation shim the fixes use ----------------------------------------------------


def test_the_former_positional_form_still_works_with_a_warning():
    from uwsnake.deprecation import keyword_only_after

    @keyword_only_after
    def scaled(a, b, *, c=1.0, d=0.0):
        return (a + b) * c + d

    assert str(inspect.signature(scaled)) == "(a, b, *, c=1.0, d=0.0)"
    assert scaled(1, 2, c=2.0) == 6.0
    with pytest.warns(DeprecationWarning, match=r"passing c, d by position is deprecated"):
        assert scaled(1, 2, 2.0, 1.0) == 7.0
    with pytest.raises(TypeError, match="multiple values for c"):
        scaled(1, 2, 2.0, c=3.0)
    with pytest.raises(TypeError, match="takes 4 arguments; 5 were given"):
        scaled(1, 2, 3, 4, 5)
