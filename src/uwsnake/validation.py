"""Argument checks shared by every layer: one message format, naming parameter, value and range.

Every check raises :class:`ValueError` as ``"<name>=<value!r> <what is wrong>; valid: <range>"``
(with the unit in brackets where one is given) and returns the value converted to its type.
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from numbers import Integral, Real

import numpy as np

from uwsnake._deprecation import UwsnakeDeprecationWarning

__all__ = [
    "EPSILON",
    "MAX_ANGLE",
    "MAX_SAMPLES",
    "MAX_SCALE",
    "MIN_RESOLUTION",
    "check_array",
    "check_finite_reference",
    "check_integer",
    "check_memory",
    "check_positions",
    "check_real",
    "check_sample_count",
    "check_speeds",
    "check_time_resolution",
    "check_tolerance",
    "physical_memory",
    "subnormal",
]

#: Most sample periods a run may have (far beyond any memory, disk or lifetime budget).
MAX_SAMPLES = 10**15
#: Machine precision of a float: the smallest relative tolerance an integrator can meet.
EPSILON = float(np.finfo(float).eps)
#: A sample instant ``t0 + k T`` must be known to this fraction of the period ``T``.
TIME_RESOLUTION = 1e-4
#: Largest magnitude of an angle key [rad]: floats there are 1.2e-10 rad apart.
MAX_ANGLE = 1e6
#: Largest factor on a coefficient or gain (a drag scale, a damping ratio, a Lyapunov weight):
#: beyond, its products with the other coefficients leave floating point.
MAX_SCALE = 1e100
#: Finest resolution of a quantised reading [rad, rad/s]: a reading / resolution stays finite.
MIN_RESOLUTION = 1e-200
#: Largest product of a coefficient with squared speeds: headroom for the sums over links.
MAX_PRODUCT = 1e300
#: A position must be known to this fraction of a link's length.
POSITION_RESOLUTION = 1e-8


def _shown(value: object, limit: int = 120) -> str:
    """``repr(value)`` on one line (an array's rows joined), cut to ``limit`` characters."""
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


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
        Require ``value > 0`` (and a normal float: a subnormal one has lost its precision,
        and dividing by it overflows).
    minimum, maximum : float, optional
        Inclusive bounds.
    unit : str
        Unit shown in the message.

    Returns
    -------
    float
        ``value`` as a Python float.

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
        raise ValueError(
            f"{name}={_shown(value)} is not a real number; valid: {bounds}{_unit(unit)}"
        )
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name}={_shown(value)} is not finite; valid: {bounds}{_unit(unit)}")
    if (
        (positive and value <= 0.0)
        or (minimum is not None and value < minimum)
        or (maximum is not None and value > maximum)
    ):
        raise ValueError(f"{name}={_shown(value)} is out of range; valid: {bounds}{_unit(unit)}")
    if positive and (problem := subnormal(value)) is not None:  # 1 / value would overflow
        raise ValueError(f"{name}={_shown(value)} {problem}; valid: {bounds}{_unit(unit)}")
    return value


def subnormal(value: float) -> str | None:
    """What is wrong with a subnormal ``value`` (nonzero, below the smallest normal float).

    Such a number has lost most of its precision, and arithmetic on it is up to a hundred
    times slower; None for 0 and for normal floats.

    Parameters
    ----------
    value : float
        The number to look at.

    Returns
    -------
    str or None
        The end of an error message (``"is subnormal (below ...)..."``), or None.
    """
    if value != 0.0 and abs(value) < sys.float_info.min:
        return f"is subnormal (below {sys.float_info.min:.3g}): it has lost its precision"
    return None


def check_integer(name: str, value: object, *, minimum: int | None = None) -> int:
    """Return ``value`` as an int ``>= minimum`` (bools refused), or raise ValueError.

    Parameters
    ----------
    name : str
        The parameter's name, as the caller spells it.
    value : object
        What was given (an integral number; a float such as ``3.0`` is refused).
    minimum : int, optional
        Keyword-only. Inclusive lower bound; default none.

    Returns
    -------
    int
        ``value`` as a Python int.
    """
    bounds = "an integer" + ("" if minimum is None else f" >= {minimum}")
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise ValueError(f"{name}={_shown(value)} is not an integer; valid: {bounds}")
    if minimum is not None and value < minimum:
        raise ValueError(f"{name}={_shown(value)} is out of range; valid: {bounds}")
    return int(value)


def check_array(
    name: str,
    value: object,
    *,
    shape: tuple[int, ...],
    positive: bool = False,
    minimum: float | None = None,
    maximum: float | None = None,
    unit: str = "",
) -> np.ndarray:
    """Return ``value`` as a finite float array of ``shape`` within the bounds.

    A scalar is broadcast to ``shape`` (the same value for every entry); an array must have
    ``shape`` itself. An array of one entry is still stretched over ``shape``, with a
    DeprecationWarning: the next release refuses it, as the scenario's vector keys do.
    Raises ValueError naming the shape or the entries.

    Parameters
    ----------
    name : str
        The parameter's name, as the caller spells it.
    value : object
        What was given: a real scalar or an array-like.
    shape : tuple of int
        Keyword-only. The shape of the result.
    positive : bool, optional
        Keyword-only. Require every entry ``> 0`` (and normal); default False.
    minimum, maximum : float, optional
        Keyword-only. Inclusive bounds on every entry.
    unit : str, optional
        Keyword-only. Unit shown in the message; default none.

    Returns
    -------
    numpy.ndarray
        A new float array of ``shape``.
    """
    bounds = _describe(positive, minimum, maximum)
    try:
        given = np.asarray(value, dtype=float)
        if given.ndim and given.shape != tuple(shape) and given.size == 1:
            warnings.warn(
                f"{name}={_shown(value)} has one entry for shape {shape}: it is stretched over "
                f"every entry, which the next release refuses (as the scenario keys do); give "
                "a number for every entry, or all of them",
                UwsnakeDeprecationWarning,
                stacklevel=3,
            )
        elif given.ndim and given.shape != tuple(shape):
            raise ValueError(f"shape {given.shape}")
        array = np.array(np.broadcast_to(given, shape))
    except (TypeError, ValueError):
        raise ValueError(
            f"{name}={_shown(value)} does not fit shape {shape}; valid: one number for every "
            f"entry, or finite floats of shape {shape}{_unit(unit)}"
        ) from None
    bad = ~np.isfinite(array)
    if positive:
        bad |= array <= 0.0
    if minimum is not None:
        bad |= array < minimum
    if maximum is not None:
        bad |= array > maximum
    if np.any(bad):
        where = _shown(np.flatnonzero(bad).tolist(), 60)
        raise ValueError(
            f"{name}={_shown(value)} has entries out of range at {where}; "
            f"valid: finite{'' if bounds == _ANY else ' and ' + bounds}{_unit(unit)}"
        )
    return array


def check_sample_count(duration: object, sample_time: object) -> int:
    """Return the number of sample periods in ``duration``, or raise ValueError.

    ``duration`` and ``sample_time`` must be finite and > 0, and ``duration`` a whole number
    of periods (to 1e-9 relative).

    Parameters
    ----------
    duration : float
        The run's length [s].
    sample_time : float
        The sample period [s].

    Returns
    -------
    int
        ``round(duration / sample_time)``, the number of periods.
    """
    duration = check_real("duration", duration, positive=True, unit="s")
    sample_time = check_real("sample_time", sample_time, positive=True, unit="s")
    ratio = duration / sample_time
    if not ratio <= MAX_SAMPLES:  # inf too: a subnormal sample_time
        raise ValueError(
            f"duration={duration!r} s / sample_time={sample_time!r} s gives {ratio:.3g} "
            f"sample periods; valid: at most {MAX_SAMPLES:.0e}"
        )
    n_samples = round(ratio)
    if n_samples < 1 or abs(n_samples * sample_time - duration) > 1e-9 * duration:
        raise ValueError(
            f"duration={duration!r} s is not a whole number of sample periods "
            f"sample_time={sample_time!r} s; valid: a multiple of sample_time"
        )
    return n_samples


def check_tolerance(name: str, value: object) -> float:
    """Check a relative tolerance: finite, at least machine precision and at most 1.

    A tolerance below machine precision cannot be met (the integrator's steps shrink until it
    gives up); one above 1 accepts any step, a result that has nothing to do with the model.

    Parameters
    ----------
    name : str
        The parameter's name in the message (``rtol``).
    value : object
        The tolerance [-].

    Returns
    -------
    float
        ``value``.
    """
    value = check_real(name, value, positive=True)
    if not EPSILON <= value <= 1.0:
        raise ValueError(
            f"{name}={_shown(value)} cannot be met or means nothing; valid: between machine "
            f"precision {EPSILON:.3g} and 1"
        )
    return value


def check_time_resolution(t0: float, duration: float, *, sample_time: float) -> None:
    """Check that every sample instant ``t0 + k T`` up to ``t0 + duration`` is resolved.

    Floats near a large start time are far apart: beyond about ``1e-4 T / 2.2e-16`` (4.5e9 s
    at ``T = 0.01 s``) neighbouring sample instants collapse or drift by a sizeable part of
    the period, so the run would be integrated over intervals other than ``T``.

    Parameters
    ----------
    t0 : float
        Start time [s].
    duration : float
        Length of the run [s].
    sample_time : float
        Sample period [s].

    Raises
    ------
    ValueError
        Naming ``t0`` (and ``duration``) and the largest valid magnitude.
    """
    end = abs(t0) + abs(duration)
    if math.ulp(end) > TIME_RESOLUTION * sample_time:
        largest = TIME_RESOLUTION * sample_time / EPSILON
        raise ValueError(
            f"t0={t0!r} s with duration={duration!r} s: floats near {end:.3g} s are "
            f"{math.ulp(end):.3g} s apart, too coarse for sample_time={sample_time!r} s; valid: "
            f"|t0| + duration below about {largest:.3g} s [s]"
        )


def check_positions(name: str, positions: object, *, link_length: float) -> None:
    """Check that positions are resolved to a small part of a link (not lost to rounding).

    At ``|p| = 1e20`` m neighbouring floats are 16 km apart: the robot could not move at all.

    Parameters
    ----------
    name : str
        The positions' name in the message (``x0``, ``initial.position``).
    positions : array_like
        Positions [m], finite.
    link_length : float
        Length of one link [m].

    Raises
    ------
    ValueError
        Naming ``name``, the entry and the largest valid magnitude.
    """
    values = np.abs(np.asarray(positions, dtype=float)).ravel()
    spacing = np.spacing(values)
    bad = np.flatnonzero(spacing > POSITION_RESOLUTION * link_length)
    if bad.size:
        largest = POSITION_RESOLUTION * link_length / EPSILON
        raise ValueError(
            f"{name}[{bad[0]}]={float(values[bad[0]]):g} m: floats there are "
            f"{float(spacing[bad[0]]):.3g} m apart, too coarse for links of {link_length:g} m; "
            f"valid: positions within about {largest:.3g} m of the origin [m]"
        )


def check_speeds(name: str, speeds: object, *, drag: float) -> None:
    """Check that speeds keep the quadratic drag ``drag v^2`` within floating point.

    Parameters
    ----------
    name : str
        The speeds' name in the message (``x0 velocity``, ``current``).
    speeds : array_like
        Speeds [m/s], finite.
    drag : float
        The largest drag coefficient of the robot (at least 1) [N s^2/m^2].

    Raises
    ------
    ValueError
        Naming ``name``, the entry and the largest valid speed.
    """
    values = np.abs(np.asarray(speeds, dtype=float)).ravel()
    largest = math.sqrt(MAX_PRODUCT / drag)
    bad = np.flatnonzero(values > largest)
    if bad.size:
        raise ValueError(
            f"{name}[{bad[0]}]={float(values[bad[0]]):g} m/s: the quadratic drag "
            f"c v^2 (c = {drag:g}) leaves floating point; valid: speeds below about "
            f"{largest:.3g} m/s [m/s]"
        )


def check_finite_reference(source: object, table, *, times) -> None:
    """Check that a reference's joint angles, rates and accelerations are finite.

    Parameters
    ----------
    source : object
        The reference, named in the message (a NaN there is its fault, not the controller's).
    table : Reference
        Its values at ``times`` (arrays (N, n - 1), or (n - 1,) at one instant).
    times : float or ndarray
        The instants [s].

    Raises
    ------
    ValueError
        Naming the reference, the first instant and the quantity that is not finite.
    """
    parts = zip(("joint angle", "joint rate", "joint acceleration"), table[:3], strict=True)
    for what, values in parts:
        values = np.asarray(values, dtype=float)
        if np.isfinite(values).all():
            continue
        rows = values.reshape(np.size(times), -1) if np.ndim(times) else values.reshape(1, -1)
        row = int(np.flatnonzero(~np.isfinite(rows).all(axis=1))[0])
        at = float(np.ravel(times)[row])
        bad = float(rows[row][~np.isfinite(rows[row])][0])
        raise ValueError(
            f"reference {type(source).__name__} gave the {what} {bad!r} at t = {at:.6g} s; "
            "valid: finite angles, rates and accelerations (the reference is at fault, not "
            "the controller)"
        )


def physical_memory() -> float | None:
    """The machine's physical memory [bytes], or None where the system does not say.

    Returns
    -------
    float or None
        Page size times the number of physical pages [bytes].
    """
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, OSError, ValueError):
        return None


def check_memory(duration: float, sample_time: float, *, row_bytes: int) -> None:
    """Refuse a run whose rows cannot fit in this machine's memory, before any is allocated.

    Parameters
    ----------
    duration, sample_time : float
        The run's length and period [s].
    row_bytes : int
        Bytes recorded per sample.

    Raises
    ------
    ValueError
        Naming ``duration`` and ``sample_time``, the memory needed and the memory there is.
    """
    memory = physical_memory()
    rows = check_sample_count(duration, sample_time) + 1
    if memory is not None and rows * row_bytes > memory:
        raise ValueError(
            f"duration={duration!r} s at sample_time={sample_time!r} s records {rows:.3g} "
            f"samples of {row_bytes} B in memory: {rows * row_bytes:.3g} B, more than this "
            f"machine's {memory:.3g} B; valid: a shorter duration (or `uwsnake run --stream`, "
            "which records on disk)"
        )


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
