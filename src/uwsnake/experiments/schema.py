"""The scenario schema: every key with its type, unit, default and valid range.

Scenarios are TOML documents whose tables and keys are listed in :data:`SCHEMA` (dotted paths
such as ``gait.amplitude``). Numbers may be written as arithmetic on ``pi``
(``"pi/8"``, ``"0.3*pi"``). An unknown key, a wrong type or a value out of range is a
:class:`ScenarioError` naming the key and, for unknown keys, the closest valid one.
"""

from __future__ import annotations

import ast
import difflib
import math
import operator
import tomllib
from dataclasses import dataclass

__all__ = [
    "SCHEMA",
    "Key",
    "ScenarioError",
    "flatten",
    "parse_number",
    "register",
    "schema_markdown",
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
    choices : tuple of str, optional
        Valid values of a ``"str"`` key.
    size : int
        Length of a ``"vector"`` (0: any).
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

    def validate(self, value: object) -> object:
        """Return ``value`` converted to this key's type, or raise :class:`ScenarioError`."""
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
        return value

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


_OPERATORS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
    ast.USub: operator.neg,
    ast.UAdd: operator.pos,
}


def parse_number(text: str) -> float:
    """Evaluate arithmetic on numbers and ``pi`` (``"pi/8"``, ``"0.3*pi"``, ``"-1e-3"``)."""

    def evaluate(node: ast.AST) -> float:
        if isinstance(node, ast.Expression):
            return evaluate(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id == "pi":
            return math.pi
        if isinstance(node, ast.BinOp) and type(node.op) in _OPERATORS:
            return _OPERATORS[type(node.op)](evaluate(node.left), evaluate(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _OPERATORS:
            return _OPERATORS[type(node.op)](evaluate(node.operand))
        raise ValueError("only numbers, pi and + - * / ** are allowed")

    try:
        return evaluate(ast.parse(text.strip(), mode="eval"))
    except (SyntaxError, ZeroDivisionError, OverflowError) as error:
        raise ValueError(f"not a number expression ({error})") from None


#: Every valid scenario key by dotted path (extended by :func:`register`).
SCHEMA: dict[str, Key] = {}


def register(*keys: Key) -> None:
    """Add keys to :data:`SCHEMA` (controllers and studies register their own tables)."""
    for key in keys:
        if key.path in SCHEMA:
            raise ValueError(f"scenario key {key.path!r} is registered twice")
        SCHEMA[key.path] = key


def flatten(table: dict, prefix: str = "") -> dict[str, object]:
    """Flatten nested TOML tables into dotted paths, checking every path against the schema."""
    flat: dict[str, object] = {}
    for name, value in table.items():
        path = f"{prefix}{name}"
        if isinstance(value, dict):
            if not any(k.startswith(path + ".") for k in SCHEMA):
                raise ScenarioError(_unknown(path))
            flat.update(flatten(value, path + "."))
        elif path not in SCHEMA:
            raise ScenarioError(_unknown(path))
        else:
            flat[path] = value
    return flat


def _unknown(path: str) -> str:
    close = difflib.get_close_matches(path, list(SCHEMA), n=1, cutoff=0.5)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return f"unknown scenario key {path!r}{hint} (`uwsnake show SCENARIO` lists the keys)"


def parse_override(text: str) -> tuple[str, object]:
    """Parse a ``--set key=value`` override; the value is read as a TOML value or a string."""
    if "=" not in text:
        raise ScenarioError(f"--set {text!r} must look like key=value (e.g. gait.amplitude=pi/8)")
    path, raw = (part.strip() for part in text.split("=", 1))
    if path not in SCHEMA:
        raise ScenarioError(_unknown(path))
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return path, value


# -- the keys of every scenario -------------------------------------------------------------

_ROBOT_DOCS = {
    "n_links": ("int", "-", "number of links n (link 1 the tail)", {"minimum": 2}),
    "link_length": ("float", "m", "full length 2l of one link", {"positive": True}),
    "mass": ("float", "kg", "mass of one link", {"positive": True}),
    "c_t": ("float", "N s/m", "linear tangential drag per link", {"minimum": 0.0}),
    "c_n": ("float", "N s/m", "linear normal drag per link", {"minimum": 0.0}),
    "c_t2": ("float", "N s^2/m^2", "nonlinear tangential drag (default c_t)", {"minimum": 0.0}),
    "c_n2": ("float", "N s^2/m^2", "nonlinear normal drag (default c_n)", {"minimum": 0.0}),
    "mu_t": ("float", "kg", "tangential added mass per link", {"minimum": 0.0}),
    "mu_n": ("float", "kg", "normal added mass per link", {"minimum": 0.0}),
    "lambda1": ("float", "kg m^2", "added inertia (default mu_n l^2/3)", {"minimum": 0.0}),
    "lambda2": ("float", "N m s", "linear fluid torque (default c_n l^2/3)", {"minimum": 0.0}),
    "lambda3": (
        "float",
        "N m s^2",
        "quadratic fluid torque (default c_n2 l^3/4)",
        {"minimum": 0.0},
    ),
}

register(
    Key("name", "str", "unnamed", "-", "scenario name (results go to results/<name>)"),
    Key("description", "str", "", "-", "one-line description"),
    Key("controller", "str", "pd", "-", "controller (one of uwsnake.experiments.CONTROLLERS)"),
    Key(
        "duration",
        "float",
        120.0,
        "s",
        "simulated time (a multiple of sample_time)",
        positive=True,
    ),
    Key("sample_time", "float", 0.01, "s", "controller period T", positive=True),
    Key("seed", "int", 0, "-", "seed of the run's random generator", minimum=0),
    Key("robot.preset", "str", "paper", "-", "base parameter set", choices=("paper",)),
    Key("robot.current", "vector", [0.0, 0.0], "m/s", "ocean current (V_x, V_y)", size=2),
    Key(
        "robot.current_added_mass",
        "str",
        "kelasidi",
        "-",
        "added-mass form in a current (kelasidi: published; invariant: Galilean invariant)",
        choices=("kelasidi", "invariant"),
    ),
    *(
        Key(f"robot.{name}", kind, None, unit, doc, **bounds)
        for name, (kind, unit, doc, bounds) in _ROBOT_DOCS.items()
    ),
    Key(
        "gait.kind",
        "str",
        "lateral_undulation",
        "-",
        "gait pattern",
        choices=("lateral_undulation", "eel_like"),
    ),
    Key("gait.amplitude", "float", math.pi / 8, "rad", "joint amplitude A", minimum=0.0),
    Key(
        "gait.frequency", "float", 0.3 * math.pi, "rad/s", "angular frequency omega", positive=True
    ),
    Key("gait.phase_shift", "float", math.pi / 4, "rad", "phase shift delta between joints"),
    Key("gait.offset", "float", 0.0, "rad", "joint offset gamma"),
    Key(
        "simulation.integrator",
        "str",
        "rk4",
        "-",
        "plant integrator (rk4: compiled fixed step; solve_ivp: DOP853 for verification)",
        choices=("rk4", "solve_ivp"),
    ),
    Key("simulation.substeps", "int", 1, "-", "RK4 steps per sample period", minimum=1),
    Key("simulation.torque_limit", "float", None, "N m", "actuator saturation", positive=True),
    Key(
        "simulation.transient", "float", 2.0, "s", "left out of the tracking metrics", minimum=0.0
    ),
    Key(
        "plant.drag_scale",
        "float",
        1.0,
        "-",
        "plant drag / design drag (c_t, c_n, c_t2, c_n2, lambda2, lambda3)",
        positive=True,
    ),
    Key(
        "plant.added_mass_scale",
        "float",
        1.0,
        "-",
        "plant added mass / design added mass (mu_t, mu_n, lambda1)",
        positive=True,
    ),
    Key(
        "plant.normal_drag_oscillation",
        "float",
        0.0,
        "-",
        "relative amplitude a of c_n(t) = c_n (1 + a sin 2 pi f t)",
        minimum=0.0,
        maximum=0.99,
    ),
    Key(
        "plant.normal_drag_oscillation_frequency",
        "float",
        0.1,
        "Hz",
        "frequency f of the normal-drag oscillation",
        positive=True,
    ),
    Key(
        "plant.actuator_efficiency",
        "vector",
        None,
        "-",
        "fraction (0, 1] of the commanded torque each joint delivers",
    ),
    Key(
        "sensor.joint_angle_noise",
        "float",
        0.0,
        "rad",
        "std of the joint-angle readings",
        minimum=0.0,
    ),
    Key(
        "sensor.joint_rate_noise",
        "float",
        0.0,
        "rad/s",
        "std of the joint-rate readings",
        minimum=0.0,
    ),
    Key("initial.heading", "float", 0.0, "rad", "initial heading (all links at this angle)"),
    Key("initial.position", "vector", [0.0, 0.0], "m", "initial CM position", size=2),
    Key("initial.velocity", "vector", [0.0, 0.0], "m/s", "initial CM velocity", size=2),
)


def schema_markdown() -> str:
    """Return the Markdown table of every scenario key (kept in ``docs/scenarios.md``)."""
    lines = ["| key | type | unit | default | description |", "|---|---|---|---|---|"]
    for path in sorted(SCHEMA):
        key = SCHEMA[path]
        kind = key.kind + (f"[{key.size}]" if key.size else "")
        if key.choices:
            kind += ": " + ", ".join(f"`{c}`" for c in key.choices)
        default = "unset" if key.default is None else f"`{key.default!r}`"
        bounds = []
        if key.positive:
            bounds.append("> 0")
        if key.minimum is not None:
            bounds.append(f">= {key.minimum:g}")
        if key.maximum is not None:
            bounds.append(f"<= {key.maximum:g}")
        doc = key.doc + (f" ({', '.join(bounds)})" if bounds else "")
        lines.append(f"| `{path}` | {kind} | {key.unit} | {default} | {doc} |")
    return "\n".join(lines) + "\n"
