"""Argument checks shared by every layer: one message format, naming parameter, value and range.

Every check raises :class:`ValueError` as ``"<name>=<value!r> <what is wrong>; valid: <range>"``
(with the unit in brackets where one is given) and returns the value converted to its type.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

__all__ = [
    "check_array",
    "check_integer",
    "check_real",
    "check_sample_count",
]


def _unit(unit: str) -> str:
    return f" [{unit}]" if unit and unit != "-" else ""


def check_real(
    name: str,
    value: object,
    *,
    positive: bool = False,
    minimum: float | None = None,
    maximum: float | None = None,
    unit: str = "",
) -> float:
    """Return ``value`` as a finite float within the bounds, or raise ValueError.

    Parameters
    ----------
    name : str
        The parameter's name, as the caller spells it.
    value : object
        What was given.
    positive : bool
        Require ``value > 0``.
    minimum, maximum : float, optional
        Inclusive bounds.
    unit : str
        Unit shown in the message.

    Examples
    --------
    >>> from uwsnake.validation import check_real
    >>> check_real("sample_time", 0.01, positive=True, unit="s")
    0.01
    >>> check_real("sample_time", -1.0, positive=True, unit="s")
    Traceback (most recent call last):
        ...
    ValueError: sample_time=-1.0 ...
    """
    bounds = _describe(positive, minimum, maximum)
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{name}={value!r} is not a real number; valid: {bounds}{_unit(unit)}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name}={value!r} is not finite; valid: {bounds}{_unit(unit)}")
    if (
        (positive and value <= 0.0)
        or (minimum is not None and value < minimum)
        or (maximum is not None and value > maximum)
    ):
        raise ValueError(f"{name}={value!r} is out of range; valid: {bounds}{_unit(unit)}")
    return value


def check_integer(name: str, value: object, *, minimum: int | None = None) -> int:
    """Return ``value`` as an int ``>= minimum`` (bools refused), or raise ValueError."""
    bounds = "an integer" + ("" if minimum is None else f" >= {minimum}")
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise ValueError(f"{name}={value!r} is not an integer; valid: {bounds}")
    if minimum is not None and value < minimum:
        raise ValueError(f"{name}={value!r} is out of range; valid: {bounds}")
    return int(value)


def check_array(
    name: str,
    value: object,
    shape: tuple[int, ...],
    *,
    positive: bool = False,
    minimum: float | None = None,
    maximum: float | None = None,
    unit: str = "",
) -> np.ndarray:
    """Return ``value`` as a finite float array of ``shape`` within the bounds.

    A scalar is broadcast to ``shape``. Raises ValueError naming the shape or the entries.
    """
    bounds = _describe(positive, minimum, maximum)
    try:
        array = np.array(np.broadcast_to(np.asarray(value, dtype=float), shape))
    except (TypeError, ValueError):
        raise ValueError(
            f"{name}={value!r} does not fit shape {shape}; valid: finite floats{_unit(unit)}"
        ) from None
    bad = ~np.isfinite(array)
    if positive:
        bad |= array <= 0.0
    if minimum is not None:
        bad |= array < minimum
    if maximum is not None:
        bad |= array > maximum
    if np.any(bad):
        raise ValueError(
            f"{name}={value!r} has entries out of range at {np.flatnonzero(bad).tolist()}; "
            f"valid: finite{'' if bounds == _ANY else ' and ' + bounds}{_unit(unit)}"
        )
    return array


def check_sample_count(duration: object, sample_time: object) -> int:
    """Return the number of sample periods in ``duration``, or raise ValueError.

    ``duration`` and ``sample_time`` must be finite and > 0, and ``duration`` a whole number
    of periods (to 1e-9 relative).
    """
    duration = check_real("duration", duration, positive=True, unit="s")
    sample_time = check_real("sample_time", sample_time, positive=True, unit="s")
    n_samples = round(duration / sample_time)
    if n_samples < 1 or abs(n_samples * sample_time - duration) > 1e-9 * duration:
        raise ValueError(
            f"duration={duration!r} s is not a whole number of sample periods "
            f"sample_time={sample_time!r} s; valid: a multiple of sample_time"
        )
    return n_samples


def _describe(positive: bool, minimum: float | None, maximum: float | None) -> str:
    parts = []
    if positive:
        parts.append("> 0")
    if minimum is not None:
        parts.append(f">= {minimum:g}")
    if maximum is not None:
        parts.append(f"<= {maximum:g}")
    return " and ".join(parts) if parts else _ANY


_ANY = "any finite number"
