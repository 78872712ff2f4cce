"""numpydoc's validation of every public docstring (as python-control's docstring test does).

Every public class, function, method and property of uwsnake (the names the API reference
documents: each public module's ``__all__``, at its canonical home) is run through
:func:`numpydoc.validate.validate`. Every check applies except the three numpy itself leaves
optional: SA01 (See Also), EX01 (Examples; the front door's are run as doctests), ES01 (an
extended summary), and SS05 (a summary starting with a verb in the infinitive): the project's
summaries may be noun phrases, "Rows ``start..stop - 1`` as a Result", as ruff's pydocstyle
settings allow (D401 off in pyproject.toml). Conventions on top of numpydoc's:

- ``__init__`` is documented by its class's docstring (numpydoc's own convention), so it needs
  no docstring of its own; a dataclass's or a NamedTuple's fields may be documented under
  Attributes instead of Parameters (they are both);
- a property is documented as an attribute: no Returns section;
- a method that overrides a uwsnake base-class method with the same parameters (e.g. each
  controller's ``update``, the contract of :class:`uwsnake.control.Controller`) may say only
  what it does differently: PR01, RT01 and RT03 are excused when the base method's own
  docstring meets them.

Every public docstring passes; the failure message lists each offender as
``name: CODE message``.
"""

import dataclasses
import importlib
import inspect
import pathlib
import re
import sys

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")
from numpydoc.docscrape import NumpyDocString  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import api_pages  # noqa: E402  (docs/_ext: the reference's list of public names)

OPTIONAL = {"SA01", "EX01", "ES01", "SS05"}
#: What an override may leave to the base method it overrides (parameters and returns).
INHERITABLE = {"PR01", "RT01", "RT03"}


def _documented_base_method(owner, member: str):
    """The validated name of the uwsnake base-class method ``member`` overrides, if any."""
    mine = inspect.signature(getattr(owner, member))
    for base in inspect.getmro(owner)[1:]:
        if not base.__module__.startswith("uwsnake.") or member not in vars(base):
            continue
        theirs = inspect.signature(getattr(base, member))
        if list(theirs.parameters) == list(mine.parameters):
            return f"{base.__module__}.{base.__qualname__}.{member}"
    return None


def public_objects():
    """(dotted name, kind, owner) of every documented class, function, method, property.

    The owner is the object itself for a class or a function, its class for a member.
    """
    for page in api_pages.collect().values():
        module = importlib.import_module(page.name)
        for attr, directive in page.owned.items():
            if directive == "data":
                continue
            obj = getattr(module, attr)
            name = f"{page.name}.{attr}"
            yield name, "class" if inspect.isclass(obj) else "function", obj
            if not inspect.isclass(obj):
                continue
            for member, value in vars(obj).items():
                if member.startswith("_"):
                    continue
                if isinstance(value, property):
                    yield f"{name}.{member}", "property", obj
                elif inspect.isfunction(value) or isinstance(value, classmethod | staticmethod):
                    yield f"{name}.{member}", "method", obj


def _documented_fields(cls) -> set[str]:
    doc = NumpyDocString(inspect.getdoc(cls) or "")
    return {
        part.strip()
        for section in ("Parameters", "Other Parameters", "Attributes")
        for entry in doc[section]
        for part in entry.name.split(",")
    }


def _fields_documented(cls) -> bool:
    """A dataclass or NamedTuple whose every constructor argument is documented."""
    if not (dataclasses.is_dataclass(cls) or hasattr(cls, "_fields")):
        return False
    arguments = set(inspect.signature(cls).parameters) - {"self", "args", "kwargs"}
    return arguments <= _documented_fields(cls)


def offenders() -> list[str]:
    """Every ``name: CODE message`` line that the conventions above do not excuse."""
    found = []
    for name, kind, obj in public_objects():
        base = _documented_base_method(obj, name.rsplit(".", 1)[1]) if kind == "method" else None
        base_codes = (
            {code for code, _ in numpydoc_validate.validate(base)["errors"]} if base else set()
        )
        for code, message in numpydoc_validate.validate(name)["errors"]:
            if code in OPTIONAL:
                continue
            if code == "PR01" and kind == "class" and _fields_documented(obj):
                continue
            if code in ("RT01", "RT03") and kind == "property":
                continue
            if base and code in INHERITABLE and code not in base_codes:
                continue
            found.append(f"{name}: {code} {_sorted_sets(message)}")
    return found


def _sorted_sets(message: str) -> str:
    """numpydoc's message with its sets of names in sorted order (stable from run to run)."""
    return re.sub(
        r"\{([^{}]*)\}",
        lambda m: "{" + ", ".join(sorted(p.strip() for p in m.group(1).split(","))) + "}",
        message,
    )


@pytest.fixture(scope="module")
def found():
    return offenders()


def test_every_public_docstring_passes_numpydoc_validation(found):
    assert not found, (
        f"{len(found)} numpydoc validation errors in public docstrings (fix the docstring; "
        "tests/test_numpydoc.py says which checks apply):\n" + "\n".join(found)
    )


def test_reference_has_classes_functions_and_methods():
    kinds = {kind for _, kind, _ in public_objects()}
    assert kinds == {"class", "function", "method", "property"}


if __name__ == "__main__":  # PYTHONPATH=src python tests/test_numpydoc.py: every offender
    print("\n".join(offenders()))
