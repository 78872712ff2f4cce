"""The scenario schema: every key with its type, unit, default and valid range.

Scenarios are TOML documents whose tables and keys are listed in :data:`SCHEMA` (dotted paths
such as ``gait.amplitude``). :data:`SCHEMA` is derived from the typed sections of the registry
(:func:`uwsnake.experiments.registry.sections`), so it follows
:func:`~uwsnake.experiments.registry.register_controller`. Numbers may be written as arithmetic
on ``pi`` (``"pi/8"``, ``"0.3*pi"``). An unknown key, a wrong type or a value out of range is a
:class:`ScenarioError` naming the key and, for unknown keys, the closest valid one.
"""

from __future__ import annotations

import difflib
import functools
import tomllib
from collections.abc import Iterator, Mapping

from uwsnake.experiments.registry import registered_choices, sections
from uwsnake.experiments.settings import Key, ScenarioError, parse_number, section_keys

__all__ = [
    "SCHEMA",
    "Key",
    "ScenarioError",
    "flatten",
    "parse_number",
    "parse_override",
    "schema_markdown",
]


@functools.lru_cache(maxsize=8)
def _derive(sections: tuple, choices: tuple) -> dict[str, Key]:
    keys: dict[str, Key] = {}
    for section, config in sections:
        for key in section_keys(config, section, choices=dict(choices)):
            if key.path in keys:
                raise ValueError(f"scenario key {key.path!r} is declared twice")
            keys[key.path] = key
    return keys


class _Schema(Mapping):
    """Every valid scenario key by dotted path (a live view of the registry's sections)."""

    def _keys(self) -> dict[str, Key]:
        choices = tuple(sorted(registered_choices().items()))
        return _derive(tuple(sections().items()), choices)

    def __getitem__(self, path: str) -> Key:
        return self._keys()[path]

    def __iter__(self) -> Iterator[str]:
        return iter(self._keys())

    def __len__(self) -> int:
        return len(self._keys())

    def __repr__(self) -> str:
        return f"SCHEMA({len(self)} keys)"


#: Every valid scenario key by dotted path.
SCHEMA: Mapping[str, Key] = _Schema()


def flatten(table: dict, prefix: str = "") -> dict[str, object]:
    """Flatten nested TOML tables into dotted paths, checking every path against the schema.

    Parameters
    ----------
    table : dict
        Nested tables of keys (as TOML reads them).
    prefix : str, optional
        The dotted path of ``table`` itself, with a trailing dot; default ``""`` (the top).

    Returns
    -------
    dict of str to object
        The values by dotted path (``"gait.amplitude"``), not yet validated.

    Raises
    ------
    ScenarioError
        For a path that is not a key of the schema (with the closest one), or a table where
        a key is expected.
    """
    flat: dict[str, object] = {}
    for name, value in table.items():
        path = f"{prefix}{name}"
        if isinstance(value, dict):
            if path in SCHEMA:
                raise ScenarioError(
                    f"{path}={value!r}: {path!r} is a key ({SCHEMA[path].kind}), not a table"
                )
            if not _keys_inside(path):
                raise ScenarioError(_unknown(path))
            flat.update(flatten(value, path + "."))
        elif path not in SCHEMA:
            raise ScenarioError(_not_a_key(path, value))
        else:
            flat[path] = value
    return flat


def _keys_inside(table: str) -> list[str]:
    return [path for path in SCHEMA if path.startswith(table + ".")]


def _not_a_key(path: str, value: object) -> str:
    """The message for a value given to ``path``, which is a table or unknown."""
    inside = _keys_inside(path)
    if not inside:
        return _unknown(path)
    shown = ", ".join(inside[:3]) + (", ..." if len(inside) > 3 else "")
    return f"{path}={value!r}: {path!r} is a table of keys ({shown}), not a value"


def _unknown(path: str) -> str:
    close = difflib.get_close_matches(path, list(SCHEMA), n=1, cutoff=0.5)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return f"unknown scenario key {path!r}{hint} (`uwsnake show SCENARIO` lists the keys)"


def parse_override(text: str) -> tuple[str, object]:
    """Parse a ``--set key=value`` override; the value is read as a TOML value or a string.

    Parameters
    ----------
    text : str
        ``"key=value"``, e.g. ``"gait.amplitude=pi/8"``.

    Returns
    -------
    tuple of (str, object)
        The dotted path and the value (not yet validated).

    Raises
    ------
    ScenarioError
        Without ``=``, or for an unknown key (with the closest one).
    """
    if "=" not in text:
        raise ScenarioError(f"--set {text!r} must look like key=value (e.g. gait.amplitude=pi/8)")
    path, raw = (part.strip() for part in text.split("=", 1))
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    if path not in SCHEMA:
        raise ScenarioError(_not_a_key(path, value))
    return path, value


def schema_markdown() -> str:
    """Return the Markdown table of every scenario key (kept in ``docs/scenarios.md``).

    Returns
    -------
    str
        The table: key, type, unit, default and description (with the range), a row a key.
    """
    lines = ["| key | type | unit | default | description |", "|---|---|---|---|---|"]
    for path in sorted(SCHEMA):
        key = SCHEMA[path]
        kind = key.kind + (f"[{key.size}]" if key.size else "")
        if key.choices:
            kind += ": " + ", ".join(f"`{c}`" for c in key.choices)
        default = "unset" if key.default is None else f"`{key.default!r}`"
        bounds = key.bounds()
        doc = key.doc + (f" ({', '.join(bounds)})" if bounds else "")
        lines.append(f"| `{path}` | {kind} | {key.unit} | {default} | {doc} |")
    return "\n".join(lines) + "\n"
