"""Boxes and the relations between them: RCC and PARCC (SPEC.md §2).

Every relation comes twice:

* a **scalar** function over two objects that have ``xmin``, ``xmax``,
  ``ymin`` and ``ymax`` attributes (such as :class:`parcc.Box`), written in
  plain Python, the reference;
* a **vectorised** function over :class:`Boxes`, NumPy arrays of edges that
  broadcast against each other, so that one call computes every pair of a
  scene (``a[:, None]`` against ``b[None, :]``) or of many scenes at once.

Coordinates are y-up: north is +y, east is +x.  ``t`` is the tolerance: the
slack of every comparison.

>>> from parcc.geometry import Boxes, dr, ec
>>> a = Boxes.from_centres([5.0], [7.0], [2.0], [2.0])   # spans y 6..8
>>> b = Boxes.from_centres([5.0], [5.0], [2.0], [2.0])   # spans y 4..6
>>> bool(dr("N", a, b)[0]), bool(ec("N", a, b)[0]), bool(ec("S", a, b)[0])
(True, True, False)

Identities (checked by the property tests): ``DR_N(a,b) == DR_S(b,a)`` and
likewise for E/W and for EC; ``EC_d(a,b) ⇒ DR_d(a,b)``; exactly one RCC8
relation holds for any two boxes.
"""

from __future__ import annotations

from typing import Any, Callable, NamedTuple, Protocol, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "DIRECTIONS",
    "KINDS",
    "OPPOSITE",
    "RCC8",
    "Boxes",
    "HasEdges",
    "overlap_x",
    "overlap_y",
    "dr_n", "dr_s", "dr_e", "dr_w",
    "ec_n", "ec_s", "ec_e", "ec_w",
    "parcc_relation",
    "dr", "ec", "relation",
    "C", "DC", "O", "DR", "EC", "PO", "EQ", "P", "PP", "TPP", "NTPP",
    "Pi", "PPi", "TPPi", "NTPPi",
    "rcc8",
    "rcc8_v",
    "RCC_SCALAR",
    "PARCC_SCALAR",
    "PARCC_VECTOR",
]

DEFAULT_TOLERANCE = 1e-9

#: The four cardinal directions, north is +y, east is +x.
DIRECTIONS: tuple[str, ...] = ("N", "S", "E", "W")
#: The two PARCC relation kinds.
KINDS: tuple[str, ...] = ("DR", "EC")
#: The converse direction: ``DR_N(a,b) == DR_S(b,a)``.
OPPOSITE: dict[str, str] = {"N": "S", "S": "N", "E": "W", "W": "E"}
#: The eight jointly exhaustive, pairwise disjoint RCC8 relations.
RCC8: tuple[str, ...] = ("DC", "EC", "PO", "EQ", "TPP", "NTPP", "TPPi", "NTPPi")


class HasEdges(Protocol):
    """Anything with the four edges of an axis-aligned box."""

    @property
    def xmin(self) -> float: ...
    @property
    def xmax(self) -> float: ...
    @property
    def ymin(self) -> float: ...
    @property
    def ymax(self) -> float: ...


#: Edges or extents of boxes, as floats.
FloatArray = NDArray[np.float64]
#: The truth of a relation for every pair that the boxes broadcast to.
BoolArray = NDArray[np.bool_]
#: A tolerance: one number, or one per box or per scene (it broadcasts too).
Tolerance = Union[float, FloatArray]


class Boxes(NamedTuple):
    """Arrays of box edges that broadcast together (any matching shapes)."""

    xmin: FloatArray
    ymin: FloatArray
    xmax: FloatArray
    ymax: FloatArray

    @classmethod
    def from_centres(cls, x: ArrayLike, y: ArrayLike, width: ArrayLike, height: ArrayLike) -> "Boxes":
        """Boxes from centres and extents (the scene format of SPEC.md §1)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        hw, hh = np.asarray(width, dtype=float) / 2, np.asarray(height, dtype=float) / 2
        return cls(x - hw, y - hh, x + hw, y + hh)

    @classmethod
    def of(cls, objects: Sequence[HasEdges]) -> "Boxes":
        """Boxes of a sequence of objects with edge attributes."""
        return cls(
            np.array([o.xmin for o in objects], dtype=float),
            np.array([o.ymin for o in objects], dtype=float),
            np.array([o.xmax for o in objects], dtype=float),
            np.array([o.ymax for o in objects], dtype=float),
        )

    def take(self, index: Any) -> "Boxes":
        """The boxes at ``index`` (anything NumPy indexing accepts)."""
        return Boxes(self.xmin[index], self.ymin[index], self.xmax[index], self.ymax[index])


# --------------------------------------------------------------------------
# Scalar PARCC relations: the reference, plain Python.


def overlap_x(a: HasEdges, b: HasEdges) -> float:
    """Length of the overlap of the two boxes' x extents (negative: a gap)."""
    return min(a.xmax, b.xmax) - max(a.xmin, b.xmin)


def overlap_y(a: HasEdges, b: HasEdges) -> float:
    """Length of the overlap of the two boxes' y extents (negative: a gap)."""
    return min(a.ymax, b.ymax) - max(a.ymin, b.ymin)


def dr_n(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """a is discrete from and north of b: ``ymin(a) >= ymax(b) - t``."""
    return a.ymin >= b.ymax - t


def dr_s(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """a is discrete from and south of b: ``ymax(a) <= ymin(b) + t``."""
    return a.ymax <= b.ymin + t


def dr_e(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """a is discrete from and east of b: ``xmin(a) >= xmax(b) - t``."""
    return a.xmin >= b.xmax - t


def dr_w(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """a is discrete from and west of b: ``xmax(a) <= xmin(b) + t``."""
    return a.xmax <= b.xmin + t


def ec_n(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """a rests on b's north face, sharing an edge of positive length."""
    return abs(a.ymin - b.ymax) <= t and overlap_x(a, b) > t


def ec_s(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """a touches b's south face, sharing an edge of positive length."""
    return abs(a.ymax - b.ymin) <= t and overlap_x(a, b) > t


def ec_e(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """a touches b's east face, sharing an edge of positive length."""
    return abs(a.xmin - b.xmax) <= t and overlap_y(a, b) > t


def ec_w(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """a touches b's west face, sharing an edge of positive length."""
    return abs(a.xmax - b.xmin) <= t and overlap_y(a, b) > t


#: A scalar relation ``rel(a, b, t)``.
ScalarRelation = Callable[[HasEdges, HasEdges, float], bool]
#: A vectorised relation ``rel(a, b, t)`` over broadcasting boxes.
VectorRelation = Callable[[Boxes, Boxes, Tolerance], BoolArray]

#: ``(kind, direction) -> scalar predicate``.
PARCC_SCALAR: dict[tuple[str, str], ScalarRelation] = {
    ("DR", "N"): dr_n, ("DR", "S"): dr_s, ("DR", "E"): dr_e, ("DR", "W"): dr_w,
    ("EC", "N"): ec_n, ("EC", "S"): ec_s, ("EC", "E"): ec_e, ("EC", "W"): ec_w,
}


def parcc_relation(kind: str, direction: str, a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """The scalar PARCC relation ``kind_direction(a, b)``."""
    return PARCC_SCALAR[(kind, direction)](a, b, t)


# --------------------------------------------------------------------------
# Vectorised PARCC relations: the same tests over broadcasting arrays.


def _v_dr_n(a: Boxes, b: Boxes, t: Tolerance) -> BoolArray:
    return a.ymin >= b.ymax - t


def _v_dr_s(a: Boxes, b: Boxes, t: Tolerance) -> BoolArray:
    return a.ymax <= b.ymin + t


def _v_dr_e(a: Boxes, b: Boxes, t: Tolerance) -> BoolArray:
    return a.xmin >= b.xmax - t


def _v_dr_w(a: Boxes, b: Boxes, t: Tolerance) -> BoolArray:
    return a.xmax <= b.xmin + t


def _v_overlap_x(a: Boxes, b: Boxes) -> FloatArray:
    return np.minimum(a.xmax, b.xmax) - np.maximum(a.xmin, b.xmin)


def _v_overlap_y(a: Boxes, b: Boxes) -> FloatArray:
    return np.minimum(a.ymax, b.ymax) - np.maximum(a.ymin, b.ymin)


def _v_ec_n(a: Boxes, b: Boxes, t: Tolerance) -> BoolArray:
    return (np.abs(a.ymin - b.ymax) <= t) & (_v_overlap_x(a, b) > t)


def _v_ec_s(a: Boxes, b: Boxes, t: Tolerance) -> BoolArray:
    return (np.abs(a.ymax - b.ymin) <= t) & (_v_overlap_x(a, b) > t)


def _v_ec_e(a: Boxes, b: Boxes, t: Tolerance) -> BoolArray:
    return (np.abs(a.xmin - b.xmax) <= t) & (_v_overlap_y(a, b) > t)


def _v_ec_w(a: Boxes, b: Boxes, t: Tolerance) -> BoolArray:
    return (np.abs(a.xmax - b.xmin) <= t) & (_v_overlap_y(a, b) > t)


#: ``(kind, direction) -> vectorised predicate over Boxes``.
PARCC_VECTOR: dict[tuple[str, str], VectorRelation] = {
    ("DR", "N"): _v_dr_n, ("DR", "S"): _v_dr_s, ("DR", "E"): _v_dr_e, ("DR", "W"): _v_dr_w,
    ("EC", "N"): _v_ec_n, ("EC", "S"): _v_ec_s, ("EC", "E"): _v_ec_e, ("EC", "W"): _v_ec_w,
}


def relation(kind: str, direction: str, a: Boxes, b: Boxes, t: Tolerance = DEFAULT_TOLERANCE) -> BoolArray:
    """The vectorised PARCC relation ``kind_direction(a, b)``; arrays broadcast.

    ``t`` may be an array too (one tolerance per scene, say).
    """
    return PARCC_VECTOR[(kind, direction)](a, b, t)


def dr(direction: str, a: Boxes, b: Boxes, t: Tolerance = DEFAULT_TOLERANCE) -> BoolArray:
    """Vectorised ``DR_direction(a, b)``."""
    return PARCC_VECTOR[("DR", direction)](a, b, t)


def ec(direction: str, a: Boxes, b: Boxes, t: Tolerance = DEFAULT_TOLERANCE) -> BoolArray:
    """Vectorised ``EC_direction(a, b)``."""
    return PARCC_VECTOR[("EC", direction)](a, b, t)


# --------------------------------------------------------------------------
# RCC relations (Randell, Cui and Cohn 1992) between closed boxes.
#
# With a tolerance the textbook definitions can disagree at the margins (a box
# thinner than t inside another is "contained" but does not "overlap"), so the
# RCC8 relation is decided by one cascade and every other relation is derived
# from it.  That keeps RCC8 jointly exhaustive and pairwise disjoint:
#   not C -> DC;  C, not O -> EC;  O and both contained -> EQ;
#   O, a in b -> TPP (an edge shared) or NTPP;  O, b in a -> TPPi or NTPPi;
#   else PO.


def C(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Connected: the closed boxes meet (a shared point, within t)."""
    return overlap_x(a, b) >= -t and overlap_y(a, b) >= -t


def DC(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Disconnected: not C."""
    return not C(a, b, t)


def O(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:  # noqa: E743
    """Overlap: the interiors share an area (overlap longer than t on both axes)."""
    return overlap_x(a, b) > t and overlap_y(a, b) > t


def DR(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Discrete: the interiors do not overlap (not O)."""
    return not O(a, b, t)


def EC(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Externally connected: C and not O."""
    return C(a, b, t) and not O(a, b, t)


def _inside(a: HasEdges, b: HasEdges, t: float) -> bool:
    return a.xmin >= b.xmin - t and a.xmax <= b.xmax + t and a.ymin >= b.ymin - t and a.ymax <= b.ymax + t


def _touches_boundary(a: HasEdges, b: HasEdges, t: float) -> bool:
    return (
        abs(a.xmin - b.xmin) <= t
        or abs(a.xmax - b.xmax) <= t
        or abs(a.ymin - b.ymin) <= t
        or abs(a.ymax - b.ymax) <= t
    )


def rcc8(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> str:
    """The one RCC8 relation that holds between a and b (a name in :data:`RCC8`)."""
    if not C(a, b, t):
        return "DC"
    if not O(a, b, t):
        return "EC"
    a_in_b, b_in_a = _inside(a, b, t), _inside(b, a, t)
    if a_in_b and b_in_a:
        return "EQ"
    if a_in_b:
        return "TPP" if _touches_boundary(a, b, t) else "NTPP"
    if b_in_a:
        return "TPPi" if _touches_boundary(a, b, t) else "NTPPi"
    return "PO"


def PO(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Partial overlap: O, and neither is part of the other."""
    return rcc8(a, b, t) == "PO"


def EQ(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Equal (every edge within t)."""
    return rcc8(a, b, t) == "EQ"


def TPP(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Tangential proper part: a inside b, not equal, touching b's boundary."""
    return rcc8(a, b, t) == "TPP"


def NTPP(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Non-tangential proper part: a strictly inside b."""
    return rcc8(a, b, t) == "NTPP"


def PP(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Proper part: TPP or NTPP."""
    return rcc8(a, b, t) in ("TPP", "NTPP")


def P(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Part: EQ or PP."""
    return rcc8(a, b, t) in ("EQ", "TPP", "NTPP")


def TPPi(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Inverse of TPP: ``TPPi(a,b) == TPP(b,a)``."""
    return rcc8(a, b, t) == "TPPi"


def NTPPi(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Inverse of NTPP."""
    return rcc8(a, b, t) == "NTPPi"


def PPi(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Inverse of PP."""
    return rcc8(a, b, t) in ("TPPi", "NTPPi")


def Pi(a: HasEdges, b: HasEdges, t: float = DEFAULT_TOLERANCE) -> bool:
    """Inverse of P."""
    return rcc8(a, b, t) in ("EQ", "TPPi", "NTPPi")


#: Every RCC relation by name, scalar.
RCC_SCALAR: dict[str, ScalarRelation] = {
    "C": C, "DC": DC, "O": O, "DR": DR, "EC": EC, "PO": PO, "EQ": EQ,
    "P": P, "PP": PP, "TPP": TPP, "NTPP": NTPP,
    "Pi": Pi, "PPi": PPi, "TPPi": TPPi, "NTPPi": NTPPi,
}


def rcc8_v(a: Boxes, b: Boxes, t: Tolerance = DEFAULT_TOLERANCE) -> NDArray[np.int_]:
    """Vectorised RCC8: an integer array of indices into :data:`RCC8`."""
    ox, oy = _v_overlap_x(a, b), _v_overlap_y(a, b)
    conn = (ox >= -t) & (oy >= -t)
    over = (ox > t) & (oy > t)
    a_in_b = (a.xmin >= b.xmin - t) & (a.xmax <= b.xmax + t) & (a.ymin >= b.ymin - t) & (a.ymax <= b.ymax + t)
    b_in_a = (b.xmin >= a.xmin - t) & (b.xmax <= a.xmax + t) & (b.ymin >= a.ymin - t) & (b.ymax <= a.ymax + t)
    touch = (
        (np.abs(a.xmin - b.xmin) <= t) | (np.abs(a.xmax - b.xmax) <= t)
        | (np.abs(a.ymin - b.ymin) <= t) | (np.abs(a.ymax - b.ymax) <= t)
    )
    out: NDArray[np.int_] = np.select(
        [
            ~conn,
            ~over,
            a_in_b & b_in_a,
            a_in_b & touch,
            a_in_b,
            b_in_a & touch,
            b_in_a,
        ],
        [0, 1, 3, 4, 5, 6, 7],
        default=2,
    )
    return out
