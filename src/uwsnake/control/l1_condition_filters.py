"""The filter architectures whose L1-norm condition :mod:`uwsnake.control.l1_condition` checks.

Each gives the cases the condition must hold for, a ``C1`` and a ``C2`` per channel in each:
:class:`FixedFilter`, the paper's fixed filters (one case), and :class:`InputGainFilter`, the
filter ``C(s) = omega K D(s) (I + omega K D(s))^-1`` of the unknown-input-gain architecture at
each point of its gain set (Hovakimyan & Cao, *L1 Adaptive Control Theory*, SIAM 2010, ch. 3).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import control
import numpy as np

from uwsnake.control.filters import LowPassFilter
from uwsnake.control.input_gain import InputGainDesign
from uwsnake.validation import check_integer

__all__ = ["FixedFilter", "InputGainFilter"]


def _channel_filters(filters, count: int, name: str) -> tuple[LowPassFilter, ...]:
    """One validated SISO filter per channel: a list of ``count`` filters, or one for all."""
    if isinstance(filters, list):
        if len(filters) != count:
            raise ValueError(f"{name} has {len(filters)} channel filters; expected {count}")
        return tuple(LowPassFilter(f, name=f"{name}[{i}]") for i, f in enumerate(filters))
    return (LowPassFilter(filters, name=name),) * count


@dataclass(frozen=True)
class FixedFilter:
    """The paper's architecture: fixed filters ``C1`` (matched) and ``C2`` (unmatched).

    Attributes
    ----------
    C1 : filter
        A SISO low-pass filter (any form
        :class:`~uwsnake.control.filters.LowPassFilter` accepts) applied to every
        channel, or a ``list`` of M of them (one per channel).
    C2 : filter or None
        Likewise for the unmatched compensation; None switches it off (``G_um = H_xum``).
    """

    C1: object
    C2: object = None

    def cases(self, channels: int) -> list[tuple[str, tuple, tuple | None]]:
        """The one case of a fixed filter: ``C1`` and ``C2`` on each channel.

        Parameters
        ----------
        channels : int
            Input channels M of the design (columns of ``b_m``; ``n - 1`` joints).

        Returns
        -------
        list of (str, tuple of LowPassFilter, tuple of LowPassFilter or None)
            ``[("fixed", C1 per channel, C2 per channel or None)]``, each tuple M long.

        Raises
        ------
        ValueError
            If a list of filters is not M long or a filter is invalid.
        """
        c1 = _channel_filters(self.C1, channels, "C1")
        c2 = None if self.C2 is None else _channel_filters(self.C2, channels, "C2")
        return [("fixed", c1, c2)]


@dataclass(frozen=True)
class InputGainFilter:
    """The unknown-input-gain architecture ``u = -K D(s) eta_hat`` with ``omega`` in a set.

    ``C(s) = omega K D(s) (I + omega K D(s))^-1`` (Hovakimyan & Cao 2010, ch. 3); channel i
    is ``omega_i k_i D / (1 + omega_i k_i D)`` (diagonal ``K``, SISO ``D(s)``). The condition
    is evaluated at ``grid`` uniform ``omega`` (all joints alike) from ``omega_lower`` to
    ``omega_upper``, and at every vertex of the box if ``2^M <= max_vertices``, else at the
    vertices with one joint at one end, the others at the other; each distinct point once.

    Attributes
    ----------
    K : float or array_like, shape (M,) or (M, M) diagonal
        Feedback gain (positive).
    D : filter
        SISO strictly proper ``D(s)`` (a TransferFunction or ``(num, den)``) with a pole at 0,
        so that ``C(0) = 1``.
    omega_lower, omega_upper : float or array_like, shape (M,)
        The known bounds ``0 < omega_lower <= omega_upper`` of the input gain per joint.
    grid : int
        Uniform-omega points (>= 2).
    max_vertices : int
        Largest number of box vertices evaluated exhaustively.
    unmatched : bool
        Whether the unmatched compensation uses the same filter (False: off, ``G_um = H_xum``).
    """

    K: object
    D: object
    omega_lower: object
    omega_upper: object
    grid: int = 5
    max_vertices: int = 64
    unmatched: bool = True

    @classmethod
    def from_design(cls, design: InputGainDesign, *, unmatched: bool = True) -> InputGainFilter:
        """The filter of an :class:`~uwsnake.control.input_gain.InputGainDesign`: its K, D, set.

        Parameters
        ----------
        design : InputGainDesign
            ``K`` (the same on every channel), ``D(s)`` and ``[omega_l, omega_u]``.
        unmatched : bool
            Keyword-only. As the attribute (False when the design's ``C2`` is off).
        """
        if not isinstance(design, InputGainDesign):
            raise ValueError(f"design={design!r} is not an InputGainDesign")
        low, high = design.gain_set
        return cls(design.gain, (design.D_num, design.D_den), low, high, unmatched=unmatched)

    def _per_channel(self, value, channels: int, name: str) -> np.ndarray:
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 2:
            if arr.shape != (channels, channels) or np.any(arr != np.diag(np.diag(arr))):
                raise ValueError(f"{name} must be a diagonal {channels} x {channels} matrix")
            arr = np.diag(arr)
        arr = np.broadcast_to(arr, (channels,)) if arr.ndim == 0 else arr
        if arr.shape != (channels,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            raise ValueError(
                f"{name}={value!r} is out of range; valid: finite values > 0, a scalar or "
                f"{channels} entries"
            )
        return arr

    def points(self, channels: int) -> list[tuple[str, np.ndarray]]:
        """The input gains the condition is evaluated at (class docstring: grid and vertices).

        Parameters
        ----------
        channels : int
            Input channels M of the design (columns of ``b_m``; ``n - 1`` joints).

        Returns
        -------
        list of (str, numpy.ndarray)
            ``(label, omega)`` for each distinct point, ``omega`` of shape (M,) in the box
            ``[omega_lower, omega_upper]``; the label says which point (``"uniform 0.5"``,
            ``"vertex lu"``, ``"joint 2 high"``).

        Raises
        ------
        ValueError
            If the bounds are not M positive finite values, ``omega_lower > omega_upper``, or
            ``grid < 2``.
        """
        lower = self._per_channel(self.omega_lower, channels, "omega_lower")
        upper = self._per_channel(self.omega_upper, channels, "omega_upper")
        if np.any(lower > upper):
            raise ValueError(f"omega_lower={lower} must be <= omega_upper={upper} entrywise")
        grid = check_integer("grid", self.grid, minimum=2)
        points = [
            (f"uniform {s:.3g}", lower + s * (upper - lower)) for s in np.linspace(0, 1, grid)
        ]
        if 2**channels <= self.max_vertices:
            corners = itertools.product((0, 1), repeat=channels)
            points += [
                ("vertex " + "".join("lu"[c] for c in corner), np.where(corner, upper, lower))
                for corner in map(np.array, corners)
            ]
        else:
            for i in range(channels):
                for low, high, tag in ((lower, upper, "low"), (upper, lower, "high")):
                    point = high.copy()
                    point[i] = low[i]
                    points.append((f"joint {i + 1} {tag}", point))
        unique: dict[tuple, tuple[str, np.ndarray]] = {}
        for label, omega in points:  # each distinct point once, under its first label
            unique.setdefault(tuple(omega), (label, omega))
        return list(unique.values())

    def cases(self, channels: int) -> list[tuple[str, tuple, tuple | None]]:
        """One case per point of :meth:`points`: the filter ``C`` at that input gain.

        Parameters
        ----------
        channels : int
            Input channels M of the design (columns of ``b_m``; ``n - 1`` joints).

        Returns
        -------
        list of (str, tuple of LowPassFilter, tuple of LowPassFilter or None)
            ``(label, C per channel, C per channel or None)`` for each point, each tuple M
            long, channel i ``omega_i k_i D / (1 + omega_i k_i D)``; the second is the same
            filter (``C2 = C1``), or None when ``unmatched`` is False.

        Raises
        ------
        ValueError
            As :meth:`points`, or if ``K`` is not positive, ``D`` not a SISO filter, or a
            resulting ``C`` invalid.
        """
        gains = self._per_channel(self.K, channels, "K")
        num, den = _siso_coefficients(self.D)
        cases = []
        for label, omega in self.points(channels):
            filters = tuple(
                LowPassFilter(
                    (w * k * num, np.polyadd(den, w * k * num)), name=f"C[{i}] at omega {label}"
                )  # C = omega k D / (1 + omega k D)
                for i, (w, k) in enumerate(zip(omega, gains, strict=True))
            )
            cases.append((label, filters, filters if self.unmatched else None))
        return cases


def _siso_coefficients(system) -> tuple[np.ndarray, np.ndarray]:
    """``(num, den)`` of a SISO continuous-time ``D(s)``."""
    if isinstance(system, control.TransferFunction):
        if system.ninputs != 1 or system.noutputs != 1 or system.isdtime(strict=True):
            raise ValueError(f"D={system!r} must be a SISO continuous-time transfer function")
        num, den = system.num[0][0], system.den[0][0]
    elif isinstance(system, tuple | list) and len(system) == 2:
        num, den = system
    else:
        raise ValueError(f"D={system!r} is not a filter; valid: a TransferFunction or (num, den)")
    num, den = np.atleast_1d(np.asarray(num, float)), np.atleast_1d(np.asarray(den, float))
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))) or den.size == 0:
        raise ValueError(f"D=(num, den) must be finite, non-empty; got {num}, {den}")
    return num, den
