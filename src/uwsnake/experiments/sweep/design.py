"""The keys a sweep varies and how their values are drawn: ``--vary KEY=SPEC`` and ``--design``.

A :class:`Factor` is a scenario key and its specification: a list of values (``a,b,c``; the full
grid over every listed key) or a distribution: ``uniform(lo,hi)``, ``loguniform(lo,hi)``,
``normal(mu,sd)``, ``lognormal(mu,sd)`` (of the log) or ``choice(a,b,...)``. A :class:`Design`
draws ``samples`` points of the unit cube (``random``: point ``j`` from ``SeedSequence(seed,
spawn_key=(j,))``, independent of the number of points; ``lhs``, ``sobol``: scrambled
:mod:`scipy.stats.qmc` sequences seeded with ``SeedSequence(seed)``) and maps each coordinate
through the inverse CDF (Devroye, *Non-Uniform Random Variate Generation*, 1986, Sec. 2.1).
Sample ``g * samples + j`` is grid point ``g`` (the last grid key fastest) with draw ``j``.

``sensitivity=True`` (Sobol' design only) lays the draws out for Saltelli's estimator
(:mod:`~uwsnake.experiments.sweep.sensitivity`): ``samples`` base points of two independent
matrices A and B (the halves of a ``2 d``-dimensional Sobol' sequence) give the runs of A, of B
and of every ``AB_i`` (A with column ``i`` from B), ``samples (d + 2)`` in all.
"""

from __future__ import annotations

import itertools
import math
import re
import tomllib
from dataclasses import dataclass, field

import numpy as np

from uwsnake.experiments.schema import SCHEMA, parse_override
from uwsnake.validation import check_integer

__all__ = [
    "DESIGNS",
    "DISTRIBUTIONS",
    "Design",
    "Factor",
    "check_design_values",
    "parse_factor",
]

#: How a design draws the points of the unit cube.
DESIGNS = ("random", "lhs", "sobol")
#: Distributions of a factor and the number of their parameters (None: any number >= 1).
DISTRIBUTIONS = {
    "uniform": 2,
    "loguniform": 2,
    "normal": 2,
    "lognormal": 2,
    "choice": None,
}
_CALL = re.compile(r"^\s*([a-z]+)\s*\((.*)\)\s*$", re.DOTALL)


def _split_top_level(text: str) -> list[str]:
    """``text`` split at the commas outside brackets (``[0,1],[2,3]`` -> two items)."""
    items, depth, start = [], 0, 0
    for position, char in enumerate(text):
        depth += {"[": 1, "]": -1}.get(char, 0)
        if char == "," and depth == 0:
            items.append(text[start:position])
            start = position + 1
    items.append(text[start:])
    return [item.strip() for item in items]


def _value(key: str, text: str) -> object:
    """One value of ``key`` as ``--set`` reads it (a TOML value, else a string)."""
    return parse_override(f"{key}={text}")[1]


@dataclass(frozen=True)
class Factor:
    """One varied scenario key.

    Parameters
    ----------
    key : str
        The scenario key (dotted path of :data:`~uwsnake.experiments.schema.SCHEMA`).
    kind : str
        ``"grid"`` or one of :data:`DISTRIBUTIONS`.
    parameters : tuple
        The grid's values, the choices, or the distribution's two parameters.
    """

    key: str
    kind: str
    parameters: tuple

    def __post_init__(self) -> None:
        if self.key not in SCHEMA:
            parse_override(f"{self.key}=0")  # the unknown-key error, with a suggestion
        if self.kind != "grid" and self.kind not in DISTRIBUTIONS:
            raise ValueError(
                f"--vary {self.key}: unknown distribution {self.kind!r}; valid: "
                f"{sorted(DISTRIBUTIONS)} or a list of values a,b,c"
            )
        if not self.parameters:
            raise ValueError(f"--vary {self.key}: no values given")
        expected = DISTRIBUTIONS.get(self.kind)
        if expected is not None:
            self._check_parameters(expected)

    def _check_parameters(self, expected: int) -> None:
        spec = f"{self.kind}({', '.join(map(repr, self.parameters))})"
        if len(self.parameters) != expected or not all(
            isinstance(p, int | float) and not isinstance(p, bool) and math.isfinite(p)
            for p in self.parameters
        ):
            raise ValueError(f"--vary {self.key}={spec}: needs {expected} finite numbers")
        first, second = self.parameters
        if self.kind in ("uniform", "loguniform") and not first < second:
            raise ValueError(f"--vary {self.key}={spec}: needs lo < hi")
        if self.kind == "loguniform" and first <= 0:
            raise ValueError(f"--vary {self.key}={spec}: needs 0 < lo < hi")
        if self.kind in ("normal", "lognormal") and second <= 0:
            raise ValueError(f"--vary {self.key}={spec}: needs sd > 0")

    @property
    def is_grid(self) -> bool:
        """Whether the factor is a list of values (a grid axis)."""
        return self.kind == "grid"

    def spec(self) -> str:
        """The factor as ``--vary`` spells it.

        Returns
        -------
        str
            ``key=a,b,c`` for a grid, ``key=name(p1,p2)`` for a distribution.
        """
        if self.is_grid:
            return f"{self.key}=" + ",".join(_text(v) for v in self.parameters)
        return f"{self.key}={self.kind}(" + ",".join(_text(v) for v in self.parameters) + ")"

    def transform(self, unit: np.ndarray) -> list:
        """The values at the points ``unit`` of [0, 1) (the inverse CDF of the distribution).

        Parameters
        ----------
        unit : numpy.ndarray
            Shape ``(n,)``, in [0, 1).

        Returns
        -------
        list
            ``n`` values (floats, or the choices' own values).
        """
        from scipy.special import ndtri

        a, b = (self.parameters + (None, None))[:2]
        if self.kind == "choice":  # value k on [k / m, (k + 1) / m)
            count = len(self.parameters)
            picks = np.minimum((unit * count).astype(int), count - 1)
            return [self.parameters[k] for k in picks]
        if self.kind == "uniform":
            values = a + (b - a) * unit
        elif self.kind == "loguniform":  # log-uniform: log x uniform on [log lo, log hi)
            values = np.exp(math.log(a) + (math.log(b) - math.log(a)) * unit)
        elif self.kind == "normal":  # x = mu + sd Phi^-1(u)
            values = a + b * ndtri(unit)
        else:  # lognormal: log x = mu + sd Phi^-1(u)
            values = np.exp(a + b * ndtri(unit))
        return [float(v) for v in values]


def _text(value: object) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, list):
        return "[" + ",".join(_text(v) for v in value) + "]"
    return repr(value) if isinstance(value, float) else str(value).lower()


def parse_factor(text: str) -> Factor:
    """Parse ``KEY=SPEC`` (``--vary``).

    Parameters
    ----------
    text : str
        ``key=a,b,c`` (values read as ``--set`` reads them; lists in brackets) or
        ``key=name(p1,p2,...)`` with a name of :data:`DISTRIBUTIONS`.

    Returns
    -------
    Factor
        The key, the kind (``"grid"`` or a distribution's name) and its parameters.

    Raises
    ------
    ValueError
        Naming the key and what is wrong.
    """
    if "=" not in text:
        raise ValueError(f"--vary {text!r} must look like KEY=SPEC (e.g. gait.amplitude=0.3,0.5)")
    key, spec = (part.strip() for part in text.split("=", 1))
    if key not in SCHEMA:
        parse_override(f"{key}=0")
    call = _CALL.match(spec)
    if call is not None and call.group(1) in DISTRIBUTIONS:
        name, inner = call.groups()
        values = tuple(_value(key, item) for item in _split_top_level(inner) if item)
        return Factor(key, name, values)
    if call is not None:
        raise ValueError(
            f"--vary {key}={spec}: unknown distribution {call.group(1)!r}; valid: "
            f"{sorted(DISTRIBUTIONS)} or a list of values a,b,c"
        )
    return Factor(key, "grid", tuple(_value(key, item) for item in _split_top_level(spec)))


def factor_from_toml(key: str, value: object) -> Factor:
    """A factor of a scenario file's ``[sweep.vary]`` table: a list (grid) or a SPEC string.

    Parameters
    ----------
    key : str
        The scenario key.
    value : list or str
        The grid's values, or a SPEC as ``--vary`` takes it.
    """
    if isinstance(value, list):
        return Factor(key, "grid", tuple(value))
    if isinstance(value, str):
        return parse_factor(f"{key}={value}")
    raise ValueError(
        f"[sweep.vary] {key}={value!r}: give a list of values or a distribution string "
        'such as "uniform(0.3, 0.7)"'
    )


@dataclass(frozen=True)
class Design:
    """The factors of a sweep and how their values are drawn (module docstring).

    Parameters
    ----------
    factors : tuple of Factor
        The varied keys (each at most once).
    method : str
        One of :data:`DESIGNS` (used by the distributions).
    samples : int
        Draws of the distributions (the base points of a sensitivity design); 1 when every
        factor is a grid.
    sensitivity : bool
        Lay the draws out for Saltelli's estimator (``method="sobol"`` only).
    zipped : bool
        Pair the lists (point ``g`` takes value ``g`` of every list, all of one length)
        instead of crossing them: keys that vary together (a preset's filter poles).
    """

    factors: tuple
    method: str = "random"
    samples: int = 1
    sensitivity: bool = False
    zipped: bool = False
    _grid: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        keys = [factor.key for factor in self.factors]
        if not keys:
            raise ValueError("a design needs at least one --vary KEY=SPEC")
        repeated = sorted({key for key in keys if keys.count(key) > 1})
        if repeated:
            raise ValueError(f"--vary: key {repeated[0]!r} is given twice")
        if self.method not in DESIGNS:
            raise ValueError(f"--design {self.method!r} is not one of {list(DESIGNS)}")
        check_integer("samples", self.samples, minimum=1)
        if self.method == "sobol" and self.drawn_factors and self.samples & (self.samples - 1):
            low = 1 << (self.samples.bit_length() - 1)
            raise ValueError(
                f"--design sobol: --samples {self.samples} is not a power of 2, which the "
                f"balance of Sobol' points needs; use {low} or {2 * low}"
            )
        if self.sensitivity and (self.method != "sobol" or self.grid_factors):
            raise ValueError(
                "--sensitivity needs --design sobol and distributions only (no grid lists)"
            )
        axes = [factor.parameters for factor in self.grid_factors]
        if self.zipped and len({len(axis) for axis in axes}) > 1:
            raise ValueError(f"zipped lists need one length; got {[len(a) for a in axes]}")
        grid = zip(*axes, strict=True) if self.zipped else itertools.product(*axes)
        object.__setattr__(self, "_grid", tuple(grid))

    @property
    def grid_factors(self) -> tuple:
        """The factors that are lists of values."""
        return tuple(factor for factor in self.factors if factor.is_grid)

    @property
    def drawn_factors(self) -> tuple:
        """The factors that are distributions."""
        return tuple(factor for factor in self.factors if not factor.is_grid)

    @property
    def draws(self) -> int:
        """Points drawn per grid point: ``samples`` (times ``d + 2`` for sensitivity)."""
        if not self.drawn_factors:
            return 1
        if self.sensitivity:
            return self.samples * (len(self.drawn_factors) + 2)
        return self.samples

    @property
    def size(self) -> int:
        """Samples of the sweep: grid points times draws."""
        return len(self._grid) * self.draws

    def keys(self) -> list[str]:
        """The varied keys, in the order given.

        Returns
        -------
        list of str
            The factors' dotted paths.
        """
        return [factor.key for factor in self.factors]

    def unit_points(self, seed: int) -> np.ndarray:
        """The draws' points of the unit cube, shape ``(draws, len(drawn_factors))``.

        Parameters
        ----------
        seed : int
            The sweep's seed (>= 0).

        Returns
        -------
        numpy.ndarray
            Points in [0, 1), shape ``(draws, len(drawn_factors))``; ``(1, 0)`` when nothing is
            drawn.
        """
        from scipy.stats import qmc

        count = len(self.drawn_factors)
        if count == 0:
            return np.zeros((1, 0))
        if self.method == "random":
            return np.array(
                [
                    np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(j,))).random(
                        count
                    )
                    for j in range(self.samples)
                ]
            )
        rng = np.random.default_rng(np.random.SeedSequence(seed))
        if self.method == "lhs":
            return qmc.LatinHypercube(count, scramble=True, rng=rng).random(self.samples)
        width = 2 * count if self.sensitivity else count
        points = qmc.Sobol(width, scramble=True, rng=rng).random(self.samples)
        if not self.sensitivity:
            return points
        from uwsnake.experiments.sweep.sensitivity import saltelli_points

        return saltelli_points(points[:, :count], points[:, count:])

    def points(self, seed: int) -> list[dict]:
        """Every sample's values by key: ``size`` dicts, sample ``g * draws + j`` at a time.

        Parameters
        ----------
        seed : int
            The sweep's seed (>= 0).

        Returns
        -------
        list of dict
            Per sample, its values by dotted path (the grid's and the drawn keys').
        """
        unit = self.unit_points(seed)
        columns = [factor.transform(unit[:, k]) for k, factor in enumerate(self.drawn_factors)]
        drawn = [
            {
                factor.key: column[j]
                for factor, column in zip(self.drawn_factors, columns, strict=True)
            }
            for j in range(self.draws)
        ]
        grid_keys = [factor.key for factor in self.grid_factors]
        return [
            {**dict(zip(grid_keys, point, strict=True)), **values}
            for point in self._grid
            for values in drawn
        ]

    def describe(self) -> list[str]:
        """The design as Markdown bullet lines.

        Returns
        -------
        list of str
            A line per factor, then how the draws and the grid are made.
        """
        lines = [f"- {factor.spec()}" for factor in self.factors]
        if self.drawn_factors:
            how = {
                "random": "independent uniforms, draw j from SeedSequence(seed, spawn_key=(j,))",
                "lhs": "scrambled Latin hypercube (scipy.stats.qmc), seeded: SeedSequence(seed)",
                "sobol": "scrambled Sobol' sequence (scipy.stats.qmc), seeded: SeedSequence(seed)",
            }[self.method]
            lines.append(f"- {self.samples} draws: {how}, through each inverse CDF")
        if self.sensitivity:
            lines.append("- Saltelli layout: A, AB_1 .. AB_d, B per base point")
        if self.grid_factors:
            how = "the lists paired:" if self.zipped else "full grid of"
            lines.append(f"- {how} {len(self._grid)} points over the lists")
        lines.append("- every other key (the run's seed too) as the scenario sets it")
        return lines

    def to_json(self) -> dict:
        """The design as ``sweep.json`` records it (:meth:`from_json` reads it back).

        Returns
        -------
        dict
            ``method``, ``samples``, ``sensitivity``, ``factors``, ``spec`` and ``size``.
        """
        return {
            "method": self.method,
            "samples": self.samples,
            "sensitivity": self.sensitivity,
            "factors": [
                {"key": f.key, "kind": f.kind, "parameters": list(f.parameters)}
                for f in self.factors
            ],
            "spec": [factor.spec() for factor in self.factors],
            "size": self.size,
            **({"zipped": True} if self.zipped else {}),  # older journals stay valid
        }

    @classmethod
    def from_json(cls, table: dict) -> Design:
        """The design :meth:`to_json` wrote.

        Parameters
        ----------
        table : dict
            The ``design`` entry of ``sweep.json`` (:meth:`to_json`).

        Returns
        -------
        Design
            The design it records.
        """
        factors = tuple(
            Factor(f["key"], f["kind"], tuple(f["parameters"])) for f in table["factors"]
        )
        return cls(
            factors,
            table["method"],
            table["samples"],
            table["sensitivity"],
            zipped=table.get("zipped", False),
        )


def sweep_table(path: str) -> dict | None:
    """The ``[sweep]`` table of the scenario file ``path`` (None if it has none or is no file).

    Parameters
    ----------
    path : str
        A scenario file (a built-in name gives None).
    """
    try:
        with open(path, "rb") as handle:
            table = tomllib.load(handle)
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError):
        return None
    sweep = table.get("sweep")
    return sweep if isinstance(sweep, dict) else None


def check_design_values(points: list[dict]) -> list[dict]:
    """Validate every sample's values by the schema before anything runs.

    Parameters
    ----------
    points : list of dict
        Per sample, its values by key (:meth:`Design.points`).

    Returns
    -------
    list of dict
        The values converted to the keys' types.

    Raises
    ------
    ValueError
        At the first bad value: ``sample I: KEY=VALUE ...`` with the schema's reason.
    """
    checked = []
    for index, values in enumerate(points):
        row = {}
        for key, value in values.items():
            try:
                row[key] = SCHEMA[key].validate(value)
            except ValueError as error:
                raise ValueError(f"sample {index}: {key}={value!r} is refused: {error}") from None
        checked.append(row)
    return checked
