"""The scenario value: load and validate a scenario, address its keys, write it back.

A :class:`Scenario` holds every key by dotted path (``scenario["gait.amplitude"]``, what
overrides and sweeps address) and the same values as typed, frozen sections
(``scenario.gait.amplitude``, ``scenario.section("l1")``), which the builders read.
Assembling a run from it is :mod:`uwsnake.experiments.assembly` (:func:`setup_run`);
running it, :mod:`uwsnake.experiments.running` (:func:`run_scenario`). Those names still
load from here, with a DeprecationWarning, for one release.
"""

from __future__ import annotations

import difflib
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

from uwsnake._lazy import moved_exports
from uwsnake.experiments.builtin import builtin_names, builtin_text
from uwsnake.experiments.registry import CONTROLLERS, SECTIONS, sections
from uwsnake.experiments.schema import SCHEMA, ScenarioError, flatten, parse_override
from uwsnake.experiments.settings import section_config
from uwsnake.io.files import MAX_SCENARIO_BYTES, read_regular

__all__ = ["Scenario", "builtin_names", "load_scenario"]

#: The names that moved out of this module, by their new module (loaded by ``__getattr__``).
_MOVED = {
    **dict.fromkeys(
        (
            "actuator_efficiency",
            "actuators",
            "gait",
            "initial_state",
            "joint_sensors",
            "normal_drag_schedule",
            "plant_params",
            "robot_params",
            "setup_run",
        ),
        "uwsnake.experiments.assembly",
    ),
    **dict.fromkeys(("run_scenario", "simulate_setup"), "uwsnake.experiments.running"),
}
__getattr__, __dir__ = moved_exports(__name__, _MOVED)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: every schema key resolved to its value or default.

    Attributes
    ----------
    values : dict of str to object
        Value of every key in :data:`uwsnake.experiments.schema.SCHEMA` by dotted path.
    explicit : frozenset of str
        The keys the scenario (or an override) set explicitly.
    _sections : dict of str to object, optional
        Internal: typed tables :meth:`with_values` carries over (the rest are built from
        ``values``); leave it out.

    Notes
    -----
    ``scenario.<section>`` is the frozen config of a table (``scenario.gait``,
    ``scenario.l1``; vectors as tuples) and ``scenario.<key>`` a top-level key
    (``scenario.duration``); :meth:`section` gives the same by name.
    """

    values: dict
    explicit: frozenset
    # the typed tables, of which with_values passes the ones it keeps (so dataclasses.replace
    # of values would keep stale ones: use with_values or with_overrides)
    _sections: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        known = self._sections
        typed = {
            name: known[name]
            if name in known
            else section_config(config, name, values=self.values)
            for name, config in sections().items()
        }
        object.__setattr__(self, "_sections", typed)

    @classmethod
    def from_dict(cls, table: dict) -> Scenario:
        """Validate a nested TOML-like table.

        Parameters
        ----------
        table : dict
            Nested tables of keys as TOML reads them (``{"gait": {"amplitude": 0.4}}``).

        Returns
        -------
        Scenario
            The scenario, every key not in ``table`` at its default.

        Raises
        ------
        ScenarioError
            For an unknown key, a wrong type or a value out of range.
        """
        flat = flatten(table)
        values = {path: key.default for path, key in SCHEMA.items()}
        for path, value in flat.items():
            values[path] = SCHEMA[path].validate(value)
        return cls(values, frozenset(flat))

    def __getitem__(self, path: str) -> object:
        """Value of the key ``path``."""
        return self.values[path]

    def section(self, name: str) -> Any:
        """The typed config of the table ``name`` (``""``: the top-level keys).

        Parameters
        ----------
        name : str
            The table's name, e.g. ``"gait"`` or ``"l1"``.

        Returns
        -------
        object
            The table's frozen config dataclass, e.g.
            :class:`~uwsnake.experiments.config.GaitConfig`.

        Raises
        ------
        ScenarioError
            If ``name`` is not a table of the schema.
        """
        if name not in self._sections:
            raise ScenarioError(f"no scenario table {name!r}; valid: {sorted(self._sections)}")
        return self._sections[name]

    def __getattr__(self, name: str) -> Any:
        typed = self.__dict__.get("_sections")
        if typed is None or name.startswith("_"):  # during unpickling, or a private name
            raise AttributeError(name)
        if name in typed:
            return typed[name]
        try:
            return getattr(typed[""], name)
        except AttributeError:
            raise AttributeError(
                f"Scenario has no table or top-level key {name!r}; tables: {sorted(typed)}"
            ) from None

    def with_values(self, values: dict) -> Scenario:
        """A copy with the validated ``values`` (by path) set explicitly.

        Equal to ``with_overrides(values)``; only the tables of ``values`` are typed again
        (a sweep makes a scenario per sample).

        Parameters
        ----------
        values : dict of str to object
            Validated values by dotted path.

        Returns
        -------
        Scenario
            The new scenario.
        """
        tables = {path.rpartition(".")[0] for path in values}
        known = {name: typed for name, typed in self._sections.items() if name not in tables}
        return Scenario({**self.values, **values}, self.explicit | frozenset(values), known)

    def with_overrides(self, overrides: Sequence[str] | dict[str, Any]) -> Scenario:
        """Return a copy with ``key=value`` strings (or a dict of paths) applied.

        Parameters
        ----------
        overrides : sequence of str or dict of str to object
            ``"key=value"`` strings (``--set``) or values by dotted path.

        Returns
        -------
        Scenario
            The new scenario, validated again.

        Raises
        ------
        ScenarioError
            For an unknown key (with the closest valid one) or a bad value.
        """
        items = (
            overrides.items() if isinstance(overrides, dict) else map(parse_override, overrides)
        )
        table = self.to_dict()
        for path, value in items:
            if path not in SCHEMA:
                parse_override(f"{path}=0")  # raises the unknown-key error with a suggestion
            node = table
            *parents, leaf = path.split(".")
            for part in parents:
                node = node.setdefault(part, {})
            node[leaf] = value
        return Scenario.from_dict(table)

    def to_dict(self, explicit_only: bool = True) -> dict:
        """Nested table of the (explicit) keys, suitable for TOML.

        Parameters
        ----------
        explicit_only : bool, optional
            Only the explicitly set keys (default True); False: every key. Unset keys (``None``)
            are left out.

        Returns
        -------
        dict
            Nested tables of keys by path component.
        """
        table: dict = {}
        for path in sorted(self.explicit if explicit_only else self.values):
            value = self.values[path]
            if value is None:
                continue
            node = table
            *parents, leaf = path.split(".")
            for part in parents:
                node = node.setdefault(part, {})
            node[leaf] = value
        return table

    def used_sections(self) -> frozenset[str]:
        """The tables this scenario's run reads: the scenario-wide ones and its controllers'.

        The scenario-wide tables (:data:`~uwsnake.experiments.registry.SECTIONS`, ``""`` for
        the top-level keys) always; then the table of ``controller``
        (:data:`~uwsnake.experiments.registry.CONTROLLERS`) and the tables of the controllers
        it wraps (each entry's ``wraps``): ``orientation_l1`` reads ``l1``; ``heading_p`` the
        ``orientation`` schedule and ``heading.joint``'s; ``los`` ``los.direction``'s.

        Returns
        -------
        frozenset of str
            The table names (``""`` for the top-level keys).
        """
        used = set(SECTIONS)
        name, outermost = self.controller, True
        while name in CONTROLLERS:
            entry = CONTROLLERS[name]
            if entry.config is not None:
                used.add(entry.section)
            if entry.wraps is None:
                break
            name, extra = entry.wraps(self, outermost)
            used.update(extra)
            outermost = False
        return frozenset(used)

    def settings_text(self) -> str:
        """The keys this scenario sets (its name and description left out), as one line.

        Returns
        -------
        str
            ``"the scenario sets key=value, ..."`` (or ``"... sets no keys"``).
        """
        shown = [
            f"{path}={self[path]!r}"
            for path in sorted(self.explicit)
            if path not in ("name", "description")
        ]
        return "the scenario sets " + (", ".join(shown) if shown else "no keys")

    def to_toml(self, *, every_section: bool = False) -> str:
        """Return the scenario as run: every key of :meth:`used_sections`, resolved.

        Unset keys (``None``) are omitted. Loading the text gives back the same values: the
        tables left out are those of controllers the run does not use, at their defaults
        unless the scenario set them. ``every_section=True`` writes every table (``uwsnake
        show``, the identity of a sweep).

        Parameters
        ----------
        every_section : bool, optional
            Keyword-only. Write every table (default False: only :meth:`used_sections`).

        Returns
        -------
        str
            The TOML text.
        """
        table = self.to_dict(explicit_only=False)
        if not every_section:
            used = self.used_sections()
            table = {
                key: value
                for key, value in table.items()
                if (key if isinstance(value, dict) else "") in used
            }
        return tomli_w.dumps(table)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a built-in scenario by name or a TOML file by path.

    Parameters
    ----------
    name_or_path : str or Path
        A name of :func:`~uwsnake.experiments.builtin.builtin_names`, or a ``.toml`` file.

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ScenarioError
        For an unknown name (with the closest built-in), an unreadable file or bad keys.
    """
    text = None
    candidate = Path(name_or_path)
    if str(name_or_path) in builtin_names():
        text = builtin_text(str(name_or_path))
    elif candidate.suffix == ".toml" or candidate.exists():
        try:
            text = read_regular(candidate, limit=MAX_SCENARIO_BYTES).decode("utf-8")
        except OSError as error:
            raise ScenarioError(
                f"scenario file {str(candidate)!r} cannot be read: {error}"
            ) from None
        except UnicodeDecodeError as error:
            raise ScenarioError(
                f"scenario file {str(candidate)!r} is not UTF-8 text (byte "
                f"{error.object[error.start]:#04x} at offset {error.start}); TOML files are UTF-8"
            ) from None
    else:
        close = difflib.get_close_matches(str(name_or_path), builtin_names(), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ScenarioError(
            f"unknown scenario {str(name_or_path)!r}{hint}; built-in: {builtin_names()} "
            "or give a path to a .toml file"
        )
    try:
        table = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError) as error:  # RecursionError: nested deep
        raise ScenarioError(f"scenario {str(name_or_path)!r} is not valid TOML: {error}") from None
    table.pop("sweep", None)  # the sweep's design (uwsnake.experiments.sweep.design), not a key
    return Scenario.from_dict(table)
