"""The API reference, generated from the package at build time: one page per public module.

Every public module (no part of its dotted name starts with ``_``) gets a page: its docstring,
a summary table of the names its ``__all__`` lists, and the documentation of each name it owns.
A name is *owned* by one module only (its canonical home): the public module it is defined in
(``obj.__module__``), or, for a name defined in a private module or for data without a
``__module__``, the deepest public module listing it. Packages that re-export names list them
in their table, linked to the canonical home. ``tests/test_api_reference.py`` checks that every
``__all__`` entry of every public module lands on exactly one page.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import pathlib
import pkgutil
import re
from dataclasses import dataclass, field

PACKAGE = "uwsnake"
#: Package pages in the order of the architecture's layers (docs/architecture.md), top first.
LAYERS = (
    "uwsnake",
    "uwsnake.cli",
    "uwsnake.envs",
    "uwsnake.experiments",
    "uwsnake.identification",
    "uwsnake.plots",
    "uwsnake.io",
    "uwsnake.analysis",
    "uwsnake.export",
    "uwsnake.sim",
    "uwsnake.control",
    "uwsnake.references",
    "uwsnake.models",
    "uwsnake.params",
    "uwsnake.validation",
    "uwsnake.progress",
    "uwsnake.blas",
)


@dataclass
class ModulePage:
    """One module's page: the names it documents and the ones it re-exports."""

    name: str
    is_package: bool
    listed: list[str] = field(default_factory=list)  # its __all__, in order
    owned: dict[str, str] = field(default_factory=dict)  # name -> directive
    reexported: dict[str, str] = field(default_factory=dict)  # name -> canonical dotted path


def public_modules() -> list[str]:
    """Dotted names of every public module of the package, the package first."""
    root = importlib.import_module(PACKAGE)
    found = [PACKAGE]
    for info in pkgutil.walk_packages(root.__path__, PACKAGE + "."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            found.append(info.name)
    return sorted(found)


def _directive(obj) -> str:
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if inspect.isfunction(obj) or inspect.isbuiltin(obj) or hasattr(obj, "py_func"):
        return "function"
    return "data"


@functools.cache
def collect() -> dict[str, ModulePage]:
    """Every public module's page, keyed by module name (modules without ``__all__`` empty)."""
    names = public_modules()
    modules = {name: importlib.import_module(name) for name in names}
    pages = {
        name: ModulePage(name, hasattr(module, "__path__"), list(getattr(module, "__all__", [])))
        for name, module in modules.items()
    }
    homes: dict[tuple[str, int], str] = {}  # (name, id(obj)) -> canonical module
    for name in sorted(names, key=lambda n: (-n.count("."), n)):  # deepest first
        module = modules[name]
        for attr in pages[name].listed:
            if attr == "__version__":
                continue
            obj = getattr(module, attr)
            directive = _directive(obj)
            defined_in = getattr(obj, "__module__", None) if directive != "data" else None
            if defined_in in pages and attr in pages[defined_in].listed:
                home = defined_in
            else:
                home = homes.setdefault((attr, id(obj)), name)
            if home == name:
                pages[name].owned[attr] = directive
            else:
                pages[name].reexported[attr] = f"{home}.{attr}"
    return pages


def _title(text: str, underline: str) -> list[str]:
    return [text, underline * len(text), ""]


def module_page(page: ModulePage, children: list[str]) -> str:
    """The reStructuredText of one module's page."""
    lines = _title(f"``{page.name}``", "=")
    lines += [f".. automodule:: {page.name}", "   :no-members:", ""]
    if page.reexported:
        lines += _title("Names re-exported here", "-")
        lines += [".. autosummary::", "   :nosignatures:", ""]
        lines += [f"   {_relative(path, page.name)}" for path in page.reexported.values()] + [""]
    if children:
        lines += _title("Modules", "-")
        lines += [".. toctree::", "   :maxdepth: 1", ""]
        lines += [f"   {child}" for child in children] + [""]
    if page.owned:
        if page.reexported or children:
            lines += _title("Defined here", "-")
        lines += [".. autosummary::", "   :nosignatures:", ""]
        lines += [f"   {attr}" for attr in page.owned] + [""]
        for attr, directive in page.owned.items():
            options = ["   :members:", "   :show-inheritance:"] if directive == "class" else []
            options += ["   :no-value:"] if directive == "data" else []
            lines += [f".. auto{directive}:: {page.name}.{attr}", *options, ""]
    return "\n".join(lines)


def _relative(path: str, module: str) -> str:
    """``path`` as autosummary wants it on ``module``'s page (relative below the module)."""
    return "~" + (path[len(module) + 1 :] if path.startswith(module + ".") else path)


def children_of(name: str, pages: dict[str, ModulePage]) -> list[str]:
    """Direct submodules of ``name`` (none unless it is a package)."""
    depth = name.count(".") + 1
    return [
        other
        for other in sorted(pages)
        if other.startswith(name + ".") and other.count(".") == depth and pages[name].is_package
    ]


def write(out: pathlib.Path) -> dict[str, ModulePage]:
    """Write docs/api/*.rst into ``out`` (a build-time directory) and return the pages."""
    pages = collect()
    out.mkdir(parents=True, exist_ok=True)
    wanted = {f"{name}.rst" for name in pages} | {"index.rst"}
    for stale in out.glob("*.rst"):
        if stale.name not in wanted:
            stale.unlink()
    for name, page in pages.items():
        _write_if_changed(out / f"{name}.rst", module_page(page, children_of(name, pages)))
    index = _title("API reference", "=")
    index += [
        "Every public name of uwsnake, generated from the docstrings (numpydoc format). Pages",
        "follow the layers of :doc:`../architecture`, top (command line) to bottom",
        "(validation); each module's page lists its ``__all__``.",
        "",
        ".. toctree::",
        "   :maxdepth: 1",
        "",
    ]
    index += [f"   {name}" for name in LAYERS if name in pages]
    _write_if_changed(out / "index.rst", "\n".join(index) + "\n")
    return pages


def _write_if_changed(path: pathlib.Path, text: str) -> None:
    """Write ``text`` unless the file already holds it (Sphinx then keeps its cached page)."""
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def _resolve_alias(app, env, node, contnode):
    """Resolve a Python reference that names a re-export or an unqualified uwsnake name.

    Docstrings cite names the way users import them: ``uwsnake.sim.Simulation`` (re-exported by
    the package; documented at ``uwsnake.sim.simulation.Simulation``), or, inside one package,
    ``Result`` and ``JointL1Controller.update``. The target is rewritten to the canonical name
    when exactly one documented object matches; otherwise it is left to fail (nitpicky).
    """
    if node.get("refdomain") != "py":
        return None
    domain = env.get_domain("py")
    aliases = app.config.uwsnake_aliases
    wanted = set(domain.objtypes_for_role(node["reftype"]) or ())
    target = re.sub(r"\s+", "", node["reftarget"]).lstrip("~.")
    module, cls = node.get("py:module") or "", node.get("py:class") or ""
    candidates = [target, f"{module}.{cls}.{target}", f"{module}.{target}"]
    chosen = next((c for c in map(_unalias(aliases), candidates) if c in domain.objects), None)
    if chosen is None:  # a unique match: in this module first, then anywhere in uwsnake
        matches = [
            name
            for name, entry in domain.objects.items()
            if name.endswith("." + target) and (not wanted or entry.objtype in wanted)
        ]
        for scope in (module + ".", PACKAGE + "."):
            near = [name for name in matches if name.startswith(scope)]
            if len(near) == 1:
                chosen = near[0]
                break
    if chosen is None and "." in target:  # a member of a class: inherited, or an attribute
        owner, member = target.rsplit(".", 1)
        chosen = _member(domain, owner, member, candidates=[f"{module}.{owner}", owner])
    elif chosen is None and cls:
        chosen = _member(domain, cls, target, candidates=[f"{module}.{cls}"])
    if chosen is None:
        return None
    target = chosen
    found = domain.resolve_any_xref(env, node["refdoc"], app.builder, target, node, contnode)
    return found[0][1] if found else None


def _member(domain, owner: str, member: str, *, candidates: list[str]) -> str | None:
    """``owner.member`` as documented: on a base class, or the class itself for a field.

    A method documented once on a base class (``Controller.as_state_space``) is cited from a
    subclass; a dataclass field is described in its class's numpydoc Attributes section, so
    the reference goes to the class.
    """
    matches = [c for c in candidates if c in domain.objects]
    if not matches:
        matches = [n for n in domain.objects if n.endswith("." + owner)]
        matches = [n for n in matches if n.startswith(PACKAGE + ".")]
    if len(matches) != 1 or domain.objects[matches[0]].objtype not in ("class", "exception"):
        return None
    module_name, _, qualname = matches[0].rpartition(".")
    cls = getattr(importlib.import_module(module_name), qualname, None)
    for base in inspect.getmro(cls) if inspect.isclass(cls) else ():
        inherited = f"{base.__module__}.{base.__qualname__}.{member}"
        if inherited in domain.objects:
            return inherited
    documented = re.search(
        rf"^\s*(\w+, )*{re.escape(member)}\b[^\n]*:", inspect.getdoc(cls) or "", re.M
    )
    return matches[0] if documented else None


def _unalias(aliases: dict[str, str]):
    """A function replacing the longest re-exported prefix of a dotted name by its home."""

    def canonical(target: str) -> str:
        parts = target.split(".")
        for cut in range(len(parts), 0, -1):
            head = ".".join(parts[:cut])
            if head in aliases:
                return ".".join([aliases[head], *parts[cut:]])
        return target

    return canonical


def _markdown_tables(app, what, name, obj, options, lines):
    """Turn Gymnasium-style Markdown in a docstring (tables, ``## Heading``) into reST.

    Gymnasium's environments document themselves in Markdown (its site renders them so);
    :class:`uwsnake.envs.swim.SwimEnv` follows that convention. Tables become grid tables and
    headings rubrics, in place, so the docstring stays Gymnasium's.
    """
    out, i = [], 0
    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        heading = re.match(r"^(#{2,4}) (.+)$", stripped)
        if heading:
            out += [line[: len(line) - len(line.lstrip())] + f".. rubric:: {heading.group(2)}", ""]
            i += 1
            continue
        if stripped.startswith("|") and i + 1 < len(lines) and _RULE.match(lines[i + 1].strip()):
            indent = line[: len(line) - len(line.lstrip())]
            block = []
            while i < len(lines) and lines[i].strip().startswith("|"):
                block.append(lines[i].strip())
                i += 1
            border = "+" + "+".join("-" * len(cell) for cell in block[1].split("|")[1:-1]) + "+"
            out += [indent + border, indent + block[0], indent + border.replace("-", "=")]
            out += [indent + row for row in block[2:]] + [indent + border]
            continue
        out.append(line)
        i += 1
    lines[:] = out


_RULE = re.compile(r"^\|(-+\|)+$")


def setup(app):
    """Sphinx extension: the alias resolver above (the pages are written by conf.py)."""
    pages = collect()
    aliases = {
        f"{page.name}.{attr}": path
        for page in pages.values()
        for attr, path in page.reexported.items()
    }
    app.add_config_value("uwsnake_aliases", aliases, "env")
    app.connect("missing-reference", _resolve_alias)
    app.connect("autodoc-process-docstring", _markdown_tables)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
