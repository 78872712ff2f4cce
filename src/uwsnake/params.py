"""Robot and fluid parameters of a planar underwater snake robot (SI units).

Notation (paper Sec. 2.1 and App. A; Kelasidi et al. 2014): ``c_t``, ``c_n`` linear
tangential/normal drag [N s/m], ``c_t2``, ``c_n2`` nonlinear drag [N s^2/m^2], ``mu_t``,
``mu_n`` added mass [kg], ``lambda1`` added inertia [kg m^2], ``lambda2`` linear fluid torque
[N m s], ``lambda3`` nonlinear fluid torque [N m s^2]; all per link.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import KW_ONLY, dataclass, field, fields
from typing import cast

from uwsnake.validation import check_integer, check_real

__all__ = [
    "COEFFICIENTS",
    "FAMILIES",
    "PARAMETER_UNITS",
    "Coefficient",
    "SnakeParams",
    "coefficient",
    "coefficient_names",
    "unit_text",
]

#: The families of fluid coefficients: what a plant scale (``plant.drag_scale``,
#: ``plant.added_mass_scale``) multiplies.
FAMILIES = ("drag", "added_mass")


@dataclass(frozen=True)
class Coefficient:
    """One fluid coefficient of :class:`SnakeParams`: the single place it is described.

    Attributes
    ----------
    name : str
        The :class:`SnakeParams` field (and the ``robot.<name>`` scenario key).
    unit : str
        SI unit, ASCII (``"N s^2/m^2"``; :func:`unit_text` for superscripts).
    family : str
        ``"drag"`` or ``"added_mass"`` (:data:`FAMILIES`).
    normal_drag : bool
        Part of the normal drag: varies with ``plant.normal_drag_oscillation`` (``lambda2``
        and ``lambda3`` follow ``c_n``: strip theory, docs/errata.md erratum 5).
    identifiable : bool
        Estimable from a run's measured motion (:mod:`uwsnake.identification`).
    description : str
        One line, for the scenario keys and reports.
    derivation : str or None
        The formula of the default when the field is left ``None`` (text), else ``None``:
        the field must be given (it has a literal default).
    derive : callable or None
        ``derive(params, l) -> float``, that formula, with ``l`` the half link length.
    """

    name: str
    unit: str
    family: str
    normal_drag: bool
    identifiable: bool
    description: str
    derivation: str | None = None
    derive: Callable[[SnakeParams, float], float] | None = None


#: The fluid coefficients, in :class:`SnakeParams` field order (paper Sec. 2.1, App. A;
#: Kelasidi et al. 2014). Units, families, derived defaults, scenario keys and report tables
#: are read from here.
COEFFICIENTS: tuple[Coefficient, ...] = (
    Coefficient("c_t", "N s/m", "drag", False, True, "linear tangential drag per link"),
    Coefficient("c_n", "N s/m", "drag", True, True, "linear normal drag per link"),
    Coefficient(
        "c_t2",
        "N s^2/m^2",
        "drag",
        False,
        True,
        "nonlinear tangential drag",
        "c_t",
        lambda p, l: p.c_t,  # erratum 7: c_t2 = c_t
    ),
    Coefficient(
        "c_n2",
        "N s^2/m^2",
        "drag",
        True,
        True,
        "nonlinear normal drag",
        "c_n",
        lambda p, l: p.c_n,  # erratum 7: c_n2 = c_n
    ),
    Coefficient("mu_t", "kg", "added_mass", False, False, "tangential added mass per link"),
    Coefficient("mu_n", "kg", "added_mass", False, True, "normal added mass per link"),
    Coefficient(
        "lambda1",
        "kg m^2",
        "added_mass",
        False,
        True,
        "added inertia",
        "mu_n l^2/3",
        lambda p, l: p.mu_n * l**2 / 3.0,  # erratum 5 (C_M = 1)
    ),
    Coefficient(
        "lambda2",
        "N m s",
        "drag",
        True,
        True,
        "linear fluid torque",
        "c_n l^2/3",
        lambda p, l: p.c_n * l**2 / 3.0,  # erratum 5, strip theory
    ),
    Coefficient(
        "lambda3",
        "N m s^2",
        "drag",
        True,
        True,
        "quadratic fluid torque",
        "c_n2 l^3/4",
        lambda p, l: p.c_n2 * l**3 / 4.0,  # erratum 5, strip theory
    ),
)

_BY_NAME = {item.name: item for item in COEFFICIENTS}
#: Range of a link's mass [kg] and inertia [kg m^2], and largest added mass: the joint-force
#: system multiplies them pairwise, so beyond about the square root of the float range their
#: products overflow or vanish (a mass of 1e160 kg or 1e-160 kg is no plant the model can hold).
MASS_RANGE = (1e-150, 1e150)
#: Units of the fields that are not fluid coefficients.
_BODY_UNITS = {"n_links": "-", "link_length": "m", "mass": "kg", "current": "m/s"}


def coefficient(name: str) -> Coefficient:
    """Return the :class:`Coefficient` called ``name``.

    Parameters
    ----------
    name : str
        A fluid coefficient's name, one of :data:`COEFFICIENTS` (e.g. ``"c_t"``).

    Returns
    -------
    Coefficient
        Its entry: name, unit, family and flags.

    Raises
    ------
    ValueError
        If ``name`` is not a fluid coefficient.
    """
    if name not in _BY_NAME:
        raise ValueError(f"name={name!r} is not a fluid coefficient; valid: {list(_BY_NAME)}")
    return _BY_NAME[name]


def coefficient_names(
    *,
    family: str | None = None,
    normal_drag: bool | None = None,
    identifiable: bool | None = None,
    derived: bool | None = None,
) -> tuple[str, ...]:
    """The names of the coefficients that match every given filter, in table order.

    Parameters
    ----------
    family : str, optional
        Only this family (:data:`FAMILIES`).
    normal_drag : bool, optional
        Only the coefficients that are (not) part of the normal drag.
    identifiable : bool, optional
        Only the (non-)identifiable ones.
    derived : bool, optional
        Only the ones with (without) a derived default.

    Returns
    -------
    tuple of str
        The matching coefficient names.

    Raises
    ------
    ValueError
        If ``family`` is not one of :data:`FAMILIES`.
    """
    if family is not None and family not in FAMILIES:
        raise ValueError(f"family={family!r} is not a coefficient family; valid: {FAMILIES}")
    return tuple(
        item.name
        for item in COEFFICIENTS
        if (family is None or item.family == family)
        and (normal_drag is None or item.normal_drag == normal_drag)
        and (identifiable is None or item.identifiable == identifiable)
        and (derived is None or (item.derive is not None) == derived)
    )


def unit_text(unit: str) -> str:
    """``unit`` with its powers as superscripts (``"N s^2/m^2"`` -> ``"N s²/m²"``), for reports.

    Parameters
    ----------
    unit : str
        An ASCII unit as in :data:`PARAMETER_UNITS`.

    Returns
    -------
    str
        The unit with ``^2`` and ``^3`` written as superscripts.
    """
    return unit.replace("^2", "\u00b2").replace("^3", "\u00b3")


@dataclass(frozen=True)
class SnakeParams:
    """Parameters of an n-link planar underwater snake robot, validated on construction.

    Defaults are the robot of the paper's Sec. 4 with the printed coefficients
    (docs/errata.md, erratum 6). Coefficients left as ``None`` are derived:
    ``c_t2 = c_t``, ``c_n2 = c_n`` (erratum 7), ``lambda1 = mu_n l^2 / 3``,
    ``lambda2 = c_n l^2 / 3``, ``lambda3 = c_n2 l^3 / 4`` with ``l = link_length / 2``
    (strip theory, erratum 5).

    Parameters
    ----------
    n_links : int
        Number of links n (>= 2). Link 1 is the tail, link n the head.
    link_length : float
        Full length 2l of one link [m].
    mass : float
        Mass m of one link [kg]. This and the following fields are keyword-only.
    c_t, c_n : float
        Linear tangential and normal drag coefficients per link [N s/m].
    c_t2, c_n2 : float, optional
        Nonlinear (quadratic) tangential and normal drag coefficients [N s^2/m^2].
    mu_t, mu_n : float
        Tangential and normal added mass per link [kg].
    lambda1, lambda2, lambda3 : float, optional
        Fluid torque coefficients: added inertia [kg m^2], linear [N m s] and quadratic
        [N m s^2] rotational drag, ``tau_i = -lambda1 ddtheta_i - lambda2 dtheta_i
        - lambda3 |dtheta_i| dtheta_i``.
    current : tuple of float
        Constant irrotational ocean current (V_x, V_y) in the global frame [m/s].

    Notes
    -----
    Use :meth:`replace` to change fields: it re-derives the coefficients that were derived.

    Examples
    --------
    >>> from uwsnake import SnakeParams
    >>> params = SnakeParams.paper()  # the paper's nine-link robot
    >>> params.n_links, params.link_length, params.c_n
    (9, 0.125, 9.375)
    >>> SnakeParams(n_links=1)
    Traceback (most recent call last):
        ...
    ValueError: n_links=1 ...
    """

    n_links: int = 9
    link_length: float = 0.125
    _: KW_ONLY
    mass: float = 6.75 / 9
    c_t: float = 0.2209
    c_n: float = 9.375
    # None: derived from the other fields in __post_init__, so a float on every instance
    c_t2: float = None  # type: ignore[assignment]
    c_n2: float = None  # type: ignore[assignment]
    mu_t: float = 0.0
    mu_n: float = 0.5522
    lambda1: float = None  # type: ignore[assignment]
    lambda2: float = None  # type: ignore[assignment]
    lambda3: float = None  # type: ignore[assignment]
    current: tuple[float, float] = (0.0, 0.0)
    derived: frozenset[str] = field(default=frozenset(), init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_links", check_integer("n_links", self.n_links, minimum=2))
        length = check_real("link_length", self.link_length, positive=True, unit="m")
        object.__setattr__(self, "link_length", length)
        low, high = MASS_RANGE
        mass = check_real("mass", self.mass, minimum=low, maximum=high, unit="kg")
        object.__setattr__(self, "mass", mass)
        try:
            inertia = self.inertia
        except OverflowError:
            inertia = math.inf
        if not low <= inertia <= high:  # the model divides by it and squares it
            raise ValueError(
                f"link_length={self.link_length!r} m with mass={self.mass!r} kg gives the moment "
                f"of inertia m (link_length/2)^2 / 3 = {inertia!r} kg m^2; valid: an inertia "
                f"within [{low:g}, {high:g}] kg m^2 (products of inertias stay in floating point)"
            )
        for name in coefficient_names(derived=False):
            upper = high if _BY_NAME[name].family == "added_mass" else None
            value = check_real(
                name, getattr(self, name), minimum=0.0, maximum=upper, unit=PARAMETER_UNITS[name]
            )
            object.__setattr__(self, name, value)
        derived = set()
        half = self.link_length / 2.0
        for name in coefficient_names(derived=True):  # in table order: lambda3 after c_n2
            if getattr(self, name) is None:
                derived.add(name)
                derive = cast(Callable[[SnakeParams, float], float], _BY_NAME[name].derive)
                try:
                    object.__setattr__(self, name, derive(self, half))
                except OverflowError:  # a huge link length: refused as not finite below
                    object.__setattr__(self, name, math.inf)
            try:
                value = check_real(
                    name, getattr(self, name), minimum=0.0, unit=PARAMETER_UNITS[name]
                )
            except ValueError as error:
                if name not in derived:
                    raise
                raise ValueError(
                    f"{error} (derived from link_length={self.link_length!r}, "
                    f"c_n={self.c_n!r}, mu_n={self.mu_n!r}, c_t={self.c_t!r}; give {name} or "
                    "smaller values)"
                ) from None
            object.__setattr__(self, name, value)
        object.__setattr__(self, "derived", frozenset(derived))
        current: tuple[float, ...] = self.current
        try:
            current = tuple(current)
        except TypeError:
            raise ValueError(
                f"current={self.current!r} is not a pair; valid: (V_x, V_y) [m/s]"
            ) from None
        if len(current) != 2:
            raise ValueError(
                f"current={self.current!r} has {len(current)} entries; valid: (V_x, V_y) [m/s]"
            )
        object.__setattr__(
            self,
            "current",
            tuple(check_real(f"current[{i}]", v, unit="m/s") for i, v in enumerate(current)),
        )

    @property
    def half_length(self) -> float:
        """Half link length l [m]."""
        return self.link_length / 2.0

    @property
    def inertia(self) -> float:
        """Moment of inertia of one link about its CM, m l^2 / 3 [kg m^2]."""
        return self.mass * self.half_length**2 / 3.0

    @property
    def total_mass(self) -> float:
        """Total mass n m of the robot [kg]."""
        return self.n_links * self.mass

    def replace(self, **changes: object) -> SnakeParams:
        """Return a copy with ``changes`` applied; derived coefficients are derived again.

        Parameters
        ----------
        **changes
            New field values by name.

        Returns
        -------
        SnakeParams
            A new, validated parameter set.
        """
        valid = {f.name for f in fields(self) if f.init}
        unknown = sorted(set(changes) - valid)
        if unknown:
            raise ValueError(f"unknown SnakeParams field(s) {unknown}; valid: {sorted(valid)}")
        values = {name: getattr(self, name) for name in valid}
        for name in self.derived:
            values[name] = None
        values.update(changes)
        return SnakeParams(**values)

    @classmethod
    def paper(cls) -> SnakeParams:
        """Return the robot of the paper's Sec. 4 (n = 9, 2l = 0.125 m, m = 0.75 kg).

        Returns
        -------
        SnakeParams
            With the printed coefficients c_t = 0.2209, c_n = 9.375, mu_n = 0.5522, mu_t = 0.

        Examples
        --------
        >>> SnakeParams.paper() == SnakeParams()
        True
        """
        return cls()

    @classmethod
    def from_physical(
        cls,
        *,
        n_links: int = 9,
        link_length: float = 0.125,
        mass: float = 6.75 / 9,
        density: float = 1000.0,
        radius: float = 0.0375,
        friction_coefficient: float = 0.03,
        drag_coefficient: float = 1.0,
        added_mass_coefficient: float = 1.0,
        added_inertia_coefficient: float = 1.0,
        current: tuple[float, float] = (0.0, 0.0),
    ) -> SnakeParams:
        """Build the coefficients from the shape of a cylindrical link (docs/errata.md, erratum 6).

        Parameters
        ----------
        n_links : int, optional
            Keyword-only, as the rest. Number of links n (>= 2; default 9).
        link_length : float, optional
            Full length 2l of one link [m] (default 0.125).
        mass : float, optional
            Mass m of one link [kg] (default 0.75).
        density : float, optional
            Fluid density rho [kg/m^3] (default 1000).
        radius : float, optional
            Link radius R [m] (default 0.0375).
        friction_coefficient, drag_coefficient : float, optional
            Skin-friction C_f and normal drag C_D coefficients [-] (defaults 0.03, 1).
        added_mass_coefficient, added_inertia_coefficient : float, optional
            C_a and C_M [-] (default 1 each).
        current : tuple of float, optional
            Constant irrotational ocean current (V_x, V_y) in the global frame [m/s]
            (default none).

        Returns
        -------
        SnakeParams
            ``c_t = 0.5 rho pi C_f R (2l)``, ``c_n = 0.5 rho C_D (2R)(2l)``,
            ``mu_n = rho pi C_a R^2 (2l)``, ``mu_t = 0``,
            ``lambda1 = C_M rho pi R^2 (2l) l^2 / 3``, ``lambda2 = c_n l^2 / 3``,
            ``lambda3 = c_n l^3 / 4`` (Kelasidi et al. 2014; docs/errata.md, errata 5, 6).

        Examples
        --------
        >>> p = SnakeParams.from_physical(radius=0.05)  # a thicker link in water
        >>> round(p.c_n, 3), round(p.mu_n, 4)
        (6.25, 0.9817)
        """
        values = {
            "density": density,
            "radius": radius,
            "friction_coefficient": friction_coefficient,
            "drag_coefficient": drag_coefficient,
            "added_mass_coefficient": added_mass_coefficient,
            "added_inertia_coefficient": added_inertia_coefficient,
        }
        for name, value in values.items():
            positive = name in ("density", "radius")
            values[name] = check_real(
                name, value, positive=positive, minimum=None if positive else 0.0
            )
        length = check_real("link_length", link_length, positive=True, unit="m")
        rho, r = values["density"], values["radius"]
        half = length / 2.0
        return cls(
            n_links=n_links,
            link_length=length,
            mass=mass,
            c_t=0.5 * rho * math.pi * values["friction_coefficient"] * r * length,
            c_n=0.5 * rho * values["drag_coefficient"] * 2.0 * r * length,
            mu_t=0.0,
            mu_n=rho * math.pi * values["added_mass_coefficient"] * r**2 * length,
            lambda1=values["added_inertia_coefficient"]
            * rho
            * math.pi
            * r**2
            * length
            * half**2
            / 3.0,
            current=current,
        )


#: Units of the :class:`SnakeParams` fields (SI; docs/conventions.md), in field order, from
#: :data:`COEFFICIENTS`; shown in error messages, exports and reports.
PARAMETER_UNITS: dict[str, str] = {
    item.name: _BY_NAME[item.name].unit if item.name in _BY_NAME else _BODY_UNITS[item.name]
    for item in fields(SnakeParams)
    if item.init
}
