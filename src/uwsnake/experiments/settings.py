"""Declaring scenario settings: typed config fields and the schema keys derived from them.

A scenario section is a frozen dataclass whose fields are declared with :func:`setting`
(default, unit, one-line doc, bounds, choices). :func:`section_keys` turns such a class into
the :class:`Key` entries of the schema (dotted path, type, default, unit, range) that validate
TOML values, ``--set`` overrides and sweeps; :func:`section_config` builds the typed section
from validated values. Numbers may be written as arithmetic on ``pi`` (``"pi/8"``,
``"0.3*pi"``). A wrong type or a value out of range is a :class:`ScenarioError` naming the key.
"""

from __future__ import annotations

import ast
import dataclasses
import difflib
import math
import operator
import re
import textwrap
import types
import typing
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

from uwsnake.deprecation import keyword_only_after
from uwsnake.validation import subnormal

__all__ = [
    "MAX_EXPRESSION_LENGTH",
    "Key",
    "ScenarioError",
    "attributes_doc",
    "parse_number",
    "section_config",
    "section_keys",
    "setting",
]


class ScenarioError(ValueError):
    """A scenario key is unknown, of the wrong type, or out of range."""


@dataclass(frozen=True)
class Key:
    """One scenario key.

    Attributes
    ----------
    path : str
        Dotted path, e.g. ``"gait.amplitude"``.
    kind : {"float", "int", "str", "bool", "vector"}
        Value type; ``"vector"`` is a list of floats (``size`` entries, or any length if 0).
    default : object
        Value when the scenario omits the key (``None``: not set).
    unit : str
        SI unit, or ``"-"``.
    doc : str
        One line for ``docs/scenarios.md`` and ``uwsnake show``.
    minimum, maximum : float, optional
        Inclusive bounds; ``positive`` makes the lower bound exclusive at 0.
    positive : bool
        Values must be > 0.
    choices : tuple of str, optional
        Valid values of a ``"str"`` key.
    size : int
        Length of a ``"vector"`` (0: any).
    check : callable, optional
        ``check(value) -> str | None``: what is wrong with a ``"str"`` value (None if
        nothing), e.g. :func:`uwsnake.io.paths.name_problem` for a name that becomes a path.
    """

    path: str
    kind: str
    default: object
    unit: str
    doc: str
    minimum: float | None = None
    maximum: float | None = None
    positive: bool = False
    choices: tuple[str, ...] | None = None
    size: int = 0
    check: Callable[[str], str | None] | None = field(default=None, compare=False, repr=False)

    def validate(self, value: object) -> object:
        """Return ``value`` converted to this key's type, or raise :class:`ScenarioError`.

        Parameters
        ----------
        value : object
            The value as TOML or ``--set`` gives it (``None``: unset); a float key also takes a
            string of arithmetic on ``pi`` (:func:`parse_number`).

        Returns
        -------
        object
            The value as the key's type (a list of float for a vector), or ``None``.
        """
        if value is None:
            return None
        if self.kind == "vector":
            if not isinstance(value, list | tuple):
                raise ScenarioError(
                    f"{self.path}={value!r} must be a list of numbers [{self.unit}]"
                )
            if self.size and len(value) != self.size:
                raise ScenarioError(f"{self.path}={value!r} must have {self.size} entries")
            return [self._number(v, f"{self.path}[{i}]") for i, v in enumerate(value)]
        if self.kind == "float":
            return self._number(value, self.path)
        if self.kind == "int":
            if isinstance(value, bool) or not isinstance(value, int):
                raise ScenarioError(f"{self.path}={value!r} must be an integer")
            self._check_range(value, self.path)
            return value
        if self.kind == "bool":
            if not isinstance(value, bool):
                raise ScenarioError(f"{self.path}={value!r} must be true or false")
            return value
        if not isinstance(value, str):
            raise ScenarioError(f"{self.path}={value!r} must be a string")
        if self.choices is not None and value not in self.choices:
            close = difflib.get_close_matches(value, self.choices, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ScenarioError(f"{self.path}={value!r} is not one of {list(self.choices)}{hint}")
        problem = self.check(value) if self.check is not None else None
        if problem:
            raise ScenarioError(f"{self.path}={value!r} {problem}")
        return value

    def bounds(self) -> list[str]:
        """The key's range as text (``["> 0", "<= 0.99"]``; empty when unbounded).

        Returns
        -------
        list of str
            The bounds, lower first.
        """
        text = ["> 0"] if self.positive else []
        if self.minimum is not None:
            text.append(f">= {self.minimum:g}")
        if self.maximum is not None:
            text.append(f"<= {self.maximum:g}")
        return text

    def _number(self, value: object, name: str) -> float:
        if isinstance(value, str):
            try:
                value = parse_number(value)
            except ValueError as error:
                raise ScenarioError(f"{name}={value!r}: {error}") from None
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ScenarioError(f"{name}={value!r} must be a number [{self.unit}]")
        value = float(value)
        if not math.isfinite(value):
            raise ScenarioError(f"{name}={value!r} must be finite [{self.unit}]")
        self._check_range(value, name)
        return value

    def _check_range(self, value: float, name: str) -> None:
        if self.positive and value <= 0:
            raise ScenarioError(f"{name}={value!r} must be > 0 [{self.unit}]")
        if self.minimum is not None and value < self.minimum:
            raise ScenarioError(f"{name}={value!r} must be >= {self.minimum} [{self.unit}]")
        if self.maximum is not None and value > self.maximum:
            raise ScenarioError(f"{name}={value!r} must be <= {self.maximum} [{self.unit}]")
        if (problem := subnormal(value)) is not None:
            raise ScenarioError(f"{name}={value!r} {problem} [{self.unit}]")


#: Longest number expression :func:`parse_number` evaluates (the parser's recursion is bounded).
MAX_EXPRESSION_LENGTH = 200

_BINARY: dict[type[ast.operator], Callable[[float, float], float]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_UNARY: dict[type[ast.unaryop], Callable[[float], float]] = {
    ast.USub: operator.neg,
    ast.UAdd: operator.pos,
}


def parse_number(text: str) -> float:
    """Evaluate arithmetic on numbers and ``pi`` (``"pi/8"``, ``"0.3*pi"``, ``"-1e-3"``).

    Parameters
    ----------
    text : str
        The expression: numbers, ``pi``, ``+ - * / **`` and parentheses.

    Returns
    -------
    float
        Its value.

    Raises
    ------
    ValueError
        For anything else, an expression over :data:`MAX_EXPRESSION_LENGTH` characters, or a
        complex result.
    """

    def evaluate(node: ast.AST) -> float:
        if isinstance(node, ast.Expression):
            return evaluate(node.body)
        if (
            isinstance(node, ast.Constant)
            and isinstance(node.value, int | float)
            and not isinstance(node.value, bool)
        ):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id == "pi":
            return math.pi
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](evaluate(node.left), evaluate(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _UNARY[type(node.op)](evaluate(node.operand))
        raise ValueError("only numbers, pi and + - * / ** are allowed")

    text = text.strip()
    if len(text) > MAX_EXPRESSION_LENGTH:
        raise ValueError(
            f"not a number expression: {len(text)} characters, at most "
            f"{MAX_EXPRESSION_LENGTH} are allowed"
        )
    try:
        value = evaluate(ast.parse(text, mode="eval"))
    except (SyntaxError, ZeroDivisionError, OverflowError, RecursionError, MemoryError) as error:
        raise ValueError(f"not a number expression ({error or type(error).__name__})") from None
    if isinstance(value, complex):  # a negative number to a fractional power
        raise ValueError(f"not a real number ({value})")
    return value


_T = typing.TypeVar("_T")


@keyword_only_after
def setting(
    default: _T,
    unit: str,
    *,
    doc: str,
    key: str | None = None,
    minimum: float | None = None,
    maximum: float | None = None,
    positive: bool = False,
    choices: tuple[str, ...] | None = None,
    size: int = 0,
    check: Callable[[str], str | None] | None = None,
) -> _T:
    """Declare one field of a config section (the arguments are those of :class:`Key`).

    Parameters
    ----------
    default : object
        Value when the scenario omits the key; a tuple for a vector, ``None`` for "not set".
    unit : str
        SI unit, or ``"-"``.
    doc : str
        Keyword-only. One line for ``docs/scenarios.md`` and ``uwsnake show``.
    key : str, optional
        The TOML key when it differs from the field name (``lambda`` is a Python keyword).
    minimum, maximum : float, optional
        Inclusive bounds; ``positive`` makes the lower bound exclusive at 0.
    positive : bool, optional
        Values must be > 0; default False.
    choices : tuple of str, optional
        Valid values of a string field.
    size : int
        Length of a vector field (0: any).
    check : callable, optional
        ``check(value) -> str | None`` for a string field: what is wrong, or None.

    Returns
    -------
    dataclasses.Field
        Typed as its default's type, as :func:`dataclasses.field` is, so that a checker
        reads ``gain: float = setting(2.0, ...)`` as a float field.
    """
    metadata = {
        "unit": unit,
        "doc": doc,
        "key": key,
        "minimum": minimum,
        "maximum": maximum,
        "positive": positive,
        "choices": choices,
        "size": size,
        "check": check,
    }
    declared: _T = dataclasses.field(default=default, metadata=metadata)
    return declared


_KINDS: dict[object, str] = {float: "float", int: "int", str: "str", bool: "bool", tuple: "vector"}


def _kind(config: type, name: str, annotation: object) -> str:
    options = [a for a in typing.get_args(annotation) if a is not type(None)]
    if isinstance(annotation, types.UnionType) and len(options) == 1:
        annotation = options[0]
    kind = _KINDS.get(typing.get_origin(annotation) or annotation)
    if kind is None:
        raise TypeError(
            f"{config.__name__}.{name}: {annotation!r} is not a setting type "
            "(float, int, str, bool or tuple[float, ...], optionally | None)"
        )
    return kind


def _path(section: str, item: dataclasses.Field) -> str:
    name = item.metadata["key"] or item.name
    return f"{section}.{name}" if section else name


def _settings(config: type) -> tuple[dataclasses.Field, ...]:
    items = dataclasses.fields(config)
    for item in items:
        if "unit" not in item.metadata:
            raise TypeError(f"{config.__name__}.{item.name} is not declared with setting()")
    return items


def section_keys(
    config: type, section: str, *, choices: Mapping[str, Sequence[str]] | None = None
) -> list[Key]:
    """Return the schema keys of the config dataclass ``config`` under ``section``.

    Parameters
    ----------
    config : type
        A dataclass whose fields are declared with :func:`setting`.
    section : str
        The TOML table (``"gait"``); ``""`` for top-level keys.
    choices : mapping of str to sequence of str, optional
        Valid values by dotted path that replace the declared ones (the names of a registry
        table: controllers, disturbances, gaits).

    Returns
    -------
    list of Key
        In field order.
    """
    hints = typing.get_type_hints(config)
    keys = []
    for item in _settings(config):
        meta = item.metadata
        path = _path(section, item)
        kind = _kind(config, item.name, hints[item.name])
        default = item.default
        if kind == "vector" and isinstance(default, tuple):  # setting() declares vectors as tuples
            default = list(default)
        valid = meta["choices"]
        if choices is not None and path in choices:
            valid = tuple(choices[path])
        keys.append(
            Key(
                path,
                kind,
                default,
                meta["unit"],
                meta["doc"],
                minimum=meta["minimum"],
                maximum=meta["maximum"],
                positive=meta["positive"],
                choices=valid,
                size=meta["size"],
                check=meta.get("check"),
            )
        )
    return keys


def section_config(config: type, section: str, *, values: Mapping[str, object]) -> object:
    """Build the frozen ``config`` section from validated ``values`` (by dotted path).

    Vectors become tuples; the values are not checked again (:meth:`Key.validate` did).

    Parameters
    ----------
    config : type
        A dataclass whose fields are declared with :func:`setting`.
    section : str
        The TOML table (``"gait"``); ``""`` for the top-level keys.
    values : mapping of str to object
        Validated values by dotted path (every key of the section).

    Returns
    -------
    object
        The ``config`` instance.
    """
    fields = {}
    for item in _settings(config):
        value = values[_path(section, item)]
        fields[item.name] = tuple(value) if isinstance(value, list) else value
    return config(**fields)


def _default_text(value: object) -> str:
    if isinstance(value, tuple):
        comma = "," if len(value) == 1 else ""
        return "(" + ", ".join(f"{entry:g}" for entry in value) + comma + ")"
    if isinstance(value, str):
        return f'``"{value}"``'
    return f"{value:g}" if isinstance(value, float) else str(value)


def attributes_doc(config: type) -> str:
    """The numpydoc Attributes section of a config dataclass, from its fields' settings.

    A section class appends it to its docstring (``Config.__doc__ += attributes_doc(Config)``)
    so that its documentation and the schema (:func:`section_keys`) come from one place.

    Parameters
    ----------
    config : type
        A dataclass whose fields are declared with :func:`setting`.

    Returns
    -------
    str
        Two newlines, then the section: per field its type, doc, unit and default.
    """
    hints = typing.get_type_hints(config)
    lines = ["", "", "Attributes", "----------"]
    for item in dataclasses.fields(config):
        hint = hints[item.name]
        kind = hint.__name__ if isinstance(hint, type) else str(hint)
        kind = re.sub(r"tuple\[(\w+), \.\.\.\]", r"tuple of \1", kind).replace(" | ", " or ")
        unit = item.metadata["unit"]
        unit = f" [{unit}]" if unit != "-" else ""
        default = "unset" if item.default is None else f"default {_default_text(item.default)}"
        text = f"{item.metadata['doc']}{unit}; {default}.".replace("|", r"\|")  # not RST's |sub|
        lines += [
            f"{item.name} : {kind}",
            textwrap.fill(text, 88, initial_indent="    ", subsequent_indent="    "),
        ]
    return "\n".join(lines) + "\n"
