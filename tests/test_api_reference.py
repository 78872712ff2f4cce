"""The API reference covers every public name: each ``__all__`` entry is documented once.

The reference (``docs/api/``, written at build time by ``docs/_ext/api_pages.py``) has one
page per public module. These tests write the pages into a temporary directory and check,
independently of the generator's own bookkeeping, that every entry of every public module's
``__all__`` is either documented on that module's page (an ``auto*`` directive) or listed
there as a re-export of a name documented elsewhere; that nothing is documented twice; that
every documented class and function has a docstring of its own; and that the dotted names the
README and docs/architecture.md cite exist. Failures list each offender.
"""

import importlib
import inspect
import pathlib
import re
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import api_pages  # noqa: E402  (docs/_ext)

DIRECTIVE = re.compile(r"^\.\. auto(class|function|exception|data):: (\S+)$", re.M)


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """The written pages: module name -> reStructuredText."""
    out = tmp_path_factory.mktemp("api")
    api_pages.write(out)
    return {path.stem: path.read_text(encoding="utf-8") for path in out.glob("uwsnake*.rst")}


@pytest.fixture(scope="module")
def documented(pages):
    """Every dotted name an ``auto*`` directive documents, with the page it is on."""
    found = {}
    for page, text in pages.items():
        for _, name in DIRECTIVE.findall(text):
            found.setdefault(name, []).append(page)
    return found


def public_modules():
    return api_pages.public_modules()


def test_every_public_module_has_a_page(pages):
    missing = sorted(set(public_modules()) - set(pages))
    assert not missing, f"public modules without a reference page: {missing}"


def test_every_public_module_declares_all():
    offenders = []
    for name in public_modules():
        module = importlib.import_module(name)
        if hasattr(module, "__all__"):
            continue
        own = [
            attr
            for attr, value in vars(module).items()
            if not attr.startswith("_")
            and not inspect.ismodule(value)
            and getattr(value, "__module__", None) == name
        ]
        if own or not hasattr(module, "__path__"):
            offenders.append(f"{name} (public names: {own})")
    assert not offenders, "modules without __all__:\n" + "\n".join(offenders)


def test_every_all_entry_is_documented_once(pages, documented):
    offenders = []
    for name in public_modules():
        module = importlib.import_module(name)
        text = pages[name]
        for attr in getattr(module, "__all__", []):
            if attr == "__version__":
                continue
            if not hasattr(module, attr):
                offenders.append(f"{name}.{attr}: in __all__ but not defined")
                continue
            if f"{name}.{attr}" in documented:
                continue
            exported = re.search(rf"^   ~?(\S*\b{re.escape(attr)})$", text, re.M)
            target = exported and exported.group(1).lstrip("~")
            if target and not target.startswith("uwsnake."):
                target = f"{name}.{target}"
            if not target or target not in documented:
                offenders.append(f"{name}.{attr}: not documented on {name}'s page or elsewhere")
                continue
            if getattr(importlib.import_module(target.rsplit(".", 1)[0]), attr) is not getattr(
                module, attr
            ):
                offenders.append(f"{name}.{attr}: re-exported as {target}, another object")
    twice = sorted(f"{name} on {pages}" for name, pages in documented.items() if len(pages) > 1)
    assert not offenders and not twice, "\n".join(offenders + twice)


def test_every_documented_class_and_function_has_its_own_docstring(documented):
    offenders = []
    for name in documented:
        module_name, attr = name.rsplit(".", 1)
        obj = getattr(importlib.import_module(module_name), attr)
        if inspect.isclass(obj):
            own = obj.__dict__.get("__doc__")
        elif callable(obj):
            own = getattr(obj, "__doc__", None)
        else:
            continue  # data: documented by its #: comment
        if not (own and own.strip()):
            offenders.append(name)
    assert not offenders, "public names without a docstring:\n" + "\n".join(offenders)


def test_the_reference_holds_the_front_door(documented):
    # the names the README's Python snippet and quick start use, at their canonical homes
    for name in (
        "uwsnake.sim.planner.simulate",
        "uwsnake.models.full.FullModel",
        "uwsnake.params.SnakeParams",
        "uwsnake.references.gaits.LateralUndulation",
        "uwsnake.control.pd.JointPD",
        "uwsnake.control.l1.L1AdaptiveController",
        "uwsnake.experiments.running.run_scenario",
    ):
        assert name in documented, name


def test_dotted_names_in_readme_and_architecture_exist():
    text = (ROOT / "README.md").read_text() + (ROOT / "docs" / "architecture.md").read_text()
    offenders = []
    for dotted in sorted(set(re.findall(r"`(uwsnake(?:\.[A-Za-z_][A-Za-z_0-9]*)+)", text))):
        parts = dotted.split(".")
        for cut in range(len(parts), 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:cut]))
            except ImportError:
                continue
            try:
                for part in parts[cut:]:
                    obj = getattr(obj, part)
            except AttributeError:
                offenders.append(dotted)
            break
    assert not offenders, (
        f"names cited in README.md / docs/architecture.md that do not exist: {offenders}"
    )
