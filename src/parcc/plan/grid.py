"""The integer grid that the planner places objects on.

CP-SAT works on integers, so positions are integers in units of a
*resolution* ``r``: an object's lower-left corner is ``(r * gx, r * gy)``.

The derived resolution is the largest step on which every movable extent
(width, height), every edge of a fixed object and every edge of the space
lies: the greatest common divisor of those values, each read as a rational
with a denominator of at most :data:`MAX_DENOMINATOR`.  On that grid a
movable object can touch any fixed edge exactly, so the grid loses no
arrangement that the relations can tell apart.

A value that is not such a rational (a detector's ``3.14159``) is left out
of the divisor; the encoding still treats it exactly, by rounding each bound
it induces up or down to the grid.  Movable extents must lie on the grid: a
resolution given by the caller that does not divide them is an error.

>>> from fractions import Fraction
>>> gcd_of([Fraction(2), Fraction(7, 2), Fraction(3)])
Fraction(1, 2)
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Iterable

from ..errors import PlanError, UsageError
from ..scene import Scene

__all__ = ["MAX_DENOMINATOR", "MAX_CELLS", "as_fraction", "gcd_of", "derive_resolution", "check_resolution", "Grid"]

#: The largest denominator a value may have to count towards the derived grid.
MAX_DENOMINATOR = 1000
#: The most grid cells along one side of the space before the grid is refused.
MAX_CELLS = 20_000


def as_fraction(v: float) -> Fraction | None:
    """``v`` as a rational with a small denominator, or None if it is not one."""
    f = Fraction(v).limit_denominator(MAX_DENOMINATOR)
    return f if abs(float(f) - v) <= 1e-9 * max(1.0, abs(v)) else None


def gcd_of(values: Iterable[Fraction]) -> Fraction | None:
    """The greatest common divisor of positive and zero rationals (None if all zero)."""
    g: Fraction | None = None
    for v in values:
        v = abs(v)
        if v == 0:
            continue
        if g is None:
            g = v
            continue
        num = math.gcd(g.numerator * v.denominator, v.numerator * g.denominator)
        g = Fraction(num, g.denominator * v.denominator)
    return g


def _cells(scene: Scene, r: Fraction) -> float:
    return max(scene.space.width, scene.space.height) / float(r)


def derive_resolution(scene: Scene, movable: Iterable[int]) -> Fraction:
    """The largest grid step on which extents, fixed edges and space edges lie."""
    movable = set(movable)
    extents: list[Fraction] = []
    for i in sorted(movable):
        o = scene.objects[i]
        for fld, v in (("width", o.width), ("height", o.height)):
            f = as_fraction(v)
            if f is None:
                raise PlanError(f"object {o.id!r}, field {fld!r}: {v} is not a multiple of 1/{MAX_DENOMINATOR}",
                                "give a resolution (--resolution) that divides it")
            extents.append(f)
    edges: list[Fraction | None] = []
    sp = scene.space
    for v in (sp.xmin, sp.ymin, sp.xmax, sp.ymax):
        edges.append(as_fraction(v))
    for i, o in enumerate(scene.objects):
        if i not in movable:
            edges.extend(as_fraction(v) for v in (o.xmin, o.xmax, o.ymin, o.ymax))
    full = gcd_of(extents + [e for e in edges if e is not None])
    if full is None:  # no movable objects and every edge at 0: any grid will do
        return Fraction(1)
    if _cells(scene, full) <= MAX_CELLS:
        return full
    # The fixed edges make the grid too fine: keep only the extents (fixed edges
    # are still encoded exactly, but an object may not be able to touch them).
    coarse = gcd_of(extents) or Fraction(1)
    if _cells(scene, coarse) > MAX_CELLS:
        raise PlanError(f"the derived grid step {float(coarse):g} gives more than {MAX_CELLS} cells across the space",
                        "give a coarser resolution (--resolution)")
    return coarse


def check_resolution(scene: Scene, movable: Iterable[int], resolution: float) -> Fraction:
    """A resolution given by the caller, checked against the movable extents."""
    if isinstance(resolution, bool) or not isinstance(resolution, (int, float, Fraction)) \
            or not 0 < resolution < math.inf:
        raise UsageError(f"the resolution must be a positive finite number, got {resolution!r}")
    if isinstance(resolution, Fraction):
        r = resolution
    else:
        r = as_fraction(float(resolution)) or Fraction(resolution)
    for i in movable:
        o = scene.objects[i]
        for fld, v in (("width", o.width), ("height", o.height)):
            q = Fraction(v) / r
            if abs(q - round(q)) > Fraction(1, 10**9) * max(Fraction(1), abs(q)):
                raise PlanError(
                    f"object {o.id!r}, field {fld!r}: the resolution {float(r):g} does not divide {v:g}"
                )
    if _cells(scene, r) > MAX_CELLS:
        raise PlanError(f"the resolution {float(r):g} gives more than {MAX_CELLS} cells across the space")
    return r


class Grid:
    """Conversions between scene units and grid units for one resolution ``r``."""

    __slots__ = ("r",)

    def __init__(self, r: Fraction) -> None:
        self.r = r

    def units(self, v: float | Fraction) -> Fraction:
        """``v`` in grid units, exactly."""
        return Fraction(v) / self.r

    def extent(self, v: float) -> int:
        """A movable extent in whole grid units."""
        return max(1, round(Fraction(v) / self.r))

    def ceil(self, v: float | Fraction) -> int:
        return math.ceil(Fraction(v) / self.r)

    def floor(self, v: float | Fraction) -> int:
        return math.floor(Fraction(v) / self.r)

    def value(self, g: int) -> float:
        """Grid units back to scene units."""
        return float(self.r * g)
