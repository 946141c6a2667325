"""Hypothesis strategies for boxes, scenes and formulas (for property tests).

Coordinates are drawn from a coarse half-unit grid, so that edges meet
exactly and the equality cases of the relations (touching, edge-aligned,
equal boxes) come up often; class alphabets are small, so that relations
between classes actually hold in a good share of the examples.

>>> from hypothesis import given
>>> @given(scenes(classes=("A", "B"), walls=False))
... def test_classes(scene):
...     assert set(scene.classes) <= {"A", "B"}
>>> test_classes()
"""

from __future__ import annotations

from typing import Any, Sequence

from hypothesis import strategies as st

from .geometry import DIRECTIONS, KINDS
from .logic.ast import Clause, Formula, Literal, Spec, clause, conj, disj, neg, spec
from .scene import Box, Scene, Space

__all__ = [
    "CLASSES",
    "TOLERANCES",
    "coordinates",
    "sizes",
    "boxes",
    "box_pairs",
    "spaces",
    "scenes",
    "scene_lists",
    "literals",
    "clauses",
    "specs",
    "formulas",
]

#: The default class alphabet: small, so that related and target classes often coincide.
CLASSES: tuple[str, ...] = ("A", "B", "C")
#: Tolerances that are exact on the half grid (0.25 and 0.5 turn near misses into hits).
TOLERANCES: tuple[float, ...] = (1e-9, 0.0, 0.25, 0.5)
_WALLS = ("WallS", "WallN", "WallW", "WallE")


def coordinates(lo: float = 0.0, hi: float = 12.0) -> st.SearchStrategy[float]:
    """A centre coordinate on the half grid in ``[lo, hi]``."""
    return st.integers(int(2 * lo), int(2 * hi)).map(lambda k: k / 2)


def sizes(max_size: int = 6) -> st.SearchStrategy[float]:
    """A positive extent on the half grid (at least 0.5)."""
    return st.integers(1, 2 * max_size).map(lambda k: k / 2)


@st.composite
def boxes(draw: st.DrawFn, classes: Sequence[str] = CLASSES, *, id: str | None = None, fixed: bool = False) -> Box:
    """One :class:`~parcc.scene.Box` with grid-aligned edges."""
    return Box(
        id if id is not None else draw(st.sampled_from(("a", "b", "c", "d"))),
        draw(st.sampled_from(tuple(classes))),
        draw(coordinates()),
        draw(coordinates()),
        draw(sizes()),
        draw(sizes()),
        fixed,
    )


@st.composite
def box_pairs(draw: st.DrawFn) -> tuple[Box, Box]:
    """Two boxes, often touching, edge-aligned, nested or equal."""
    a = draw(boxes(id="a"))
    how = draw(st.sampled_from(("free", "copy", "nest", "touch", "align")))
    if how == "free":
        return a, draw(boxes(id="b"))
    if how == "copy":
        return a, Box("b", a.cls, a.x, a.y, a.width, a.height)
    if how == "nest":
        # b inside a (or a inside b), each side inset by 0 to 1 grid steps.
        left, right, low, high = (draw(st.integers(0, 2)) / 2 for _ in range(4))
        w, h = a.width - left - right, a.height - low - high
        if w <= 0 or h <= 0:
            return a, Box("b", a.cls, a.x, a.y, a.width, a.height)
        inner = Box("b", a.cls, a.xmin + left + w / 2, a.ymin + low + h / 2, w, h)
        return (a, inner) if draw(st.booleans()) else (inner, a)
    w, h = draw(sizes()), draw(sizes())
    if how == "touch":
        # b flush against one of a's faces, slid along it by a grid step.
        side = draw(st.sampled_from(DIRECTIONS))
        slide = draw(st.integers(-8, 8)) / 2
        if side in ("N", "S"):
            y = a.ymax + h / 2 if side == "N" else a.ymin - h / 2
            return a, Box("b", a.cls, a.x + slide, y, w, h)
        x = a.xmax + w / 2 if side == "E" else a.xmin - w / 2
        return a, Box("b", a.cls, x, a.y + slide, w, h)
    # "align": b shares one of a's edges from the inside or the outside.
    edge = draw(st.sampled_from(("xmin", "xmax", "ymin", "ymax")))
    x, y = draw(coordinates()), draw(coordinates())
    if edge == "xmin":
        x = a.xmin + w / 2
    elif edge == "xmax":
        x = a.xmax - w / 2
    elif edge == "ymin":
        y = a.ymin + h / 2
    else:
        y = a.ymax - h / 2
    return a, Box("b", a.cls, x, y, w, h)


def spaces() -> st.SearchStrategy[Space]:
    """A space that holds the grid of :func:`coordinates`."""
    return st.just(Space(0.0, 0.0, 12.0, 12.0))


@st.composite
def scenes(
    draw: st.DrawFn,
    classes: Sequence[str] = CLASSES,
    *,
    min_objects: int = 0,
    max_objects: int = 7,
    walls: bool | None = None,
    tolerance: st.SearchStrategy[float] | None = None,
) -> Scene:
    """A scene of grid-aligned boxes of ``classes``.

    ``walls``: add fixed wall objects (``WallS`` … ``WallE``, the box of the
    benchmark domain); ``None`` draws whether to.  Some classes may be absent,
    which is what the vacuous-truth cases need.
    """
    n = draw(st.integers(min_objects, max_objects))
    # Centres near earlier boxes' edges make contacts common.
    objs: list[Box] = []
    for i in range(n):
        b = draw(boxes(classes, id=f"o{i}"))
        if len(objs) > 0 and draw(st.booleans()):
            other = draw(st.sampled_from(objs))
            side = draw(st.sampled_from(DIRECTIONS))
            slide = draw(st.integers(-4, 4)) / 2
            if side == "N":
                b = b.moved(other.x + slide, other.ymax + b.height / 2)
            elif side == "S":
                b = b.moved(other.x + slide, other.ymin - b.height / 2)
            elif side == "E":
                b = b.moved(other.xmax + b.width / 2, other.y + slide)
            else:
                b = b.moved(other.xmin - b.width / 2, other.y + slide)
        objs.append(b)
    if walls is None:
        walls = draw(st.booleans())
    if walls:
        lo, hi = 2.0, 10.0
        objs += [
            Box("wallS", "WallS", 6.0, lo - 0.5, hi - lo + 2, 1.0, True),
            Box("wallN", "WallN", 6.0, hi + 0.5, hi - lo + 2, 1.0, True),
            Box("wallW", "WallW", lo - 0.5, 6.0, 1.0, hi - lo, True),
            Box("wallE", "WallE", hi + 0.5, 6.0, 1.0, hi - lo, True),
        ]
    tol = draw(tolerance if tolerance is not None else st.sampled_from(TOLERANCES))
    return Scene(draw(spaces()), tuple(objs), tol)


def scene_lists(
    classes: Sequence[str] = CLASSES, *, min_size: int = 1, max_size: int = 5, **kw: Any
) -> st.SearchStrategy[list[Scene]]:
    """Lists of scenes (a batch), of differing sizes so that padding is exercised."""
    return st.lists(scenes(classes, **kw), min_size=min_size, max_size=max_size)


def _all_classes(classes: Sequence[str], walls: bool) -> tuple[str, ...]:
    return tuple(classes) + (_WALLS if walls else ())


@st.composite
def literals(
    draw: st.DrawFn, classes: Sequence[str] = CLASSES, *, negation: bool = True, targets: Sequence[str] | None = None
) -> Literal:
    """A literal over ``classes`` (targets from ``targets``, default the same)."""
    return Literal(
        draw(st.sampled_from(KINDS)),
        draw(st.sampled_from(DIRECTIONS)),
        draw(st.sampled_from(tuple(classes))),
        draw(st.sampled_from(tuple(targets if targets is not None else classes))),
        draw(st.booleans()) if negation else False,
    )


def clauses(
    classes: Sequence[str] = CLASSES,
    *,
    max_literals: int = 3,
    negation: bool = True,
    targets: Sequence[str] | None = None,
) -> st.SearchStrategy[Clause]:
    """A clause through :func:`~parcc.logic.ast.clause`, so in canonical form."""
    return st.lists(
        literals(classes, negation=negation, targets=targets), min_size=1, max_size=max_literals
    ).map(clause)


def specs(
    classes: Sequence[str] = CLASSES,
    *,
    min_clauses: int = 1,
    max_clauses: int = 4,
    max_literals: int = 3,
    negation: bool = True,
    targets: Sequence[str] | None = None,
) -> st.SearchStrategy[Spec]:
    """A CNF specification through :func:`~parcc.logic.ast.spec`."""
    return st.lists(
        clauses(classes, max_literals=max_literals, negation=negation, targets=targets),
        min_size=min_clauses,
        max_size=max_clauses,
    ).map(lambda cs: spec(*cs))


def formulas(
    classes: Sequence[str] = CLASSES,
    *,
    max_leaves: int = 6,
    negation: bool = True,
    targets: Sequence[str] | None = None,
) -> st.SearchStrategy[Formula]:
    """General formulas: And/Or/Not over clauses, built with the smart constructors."""
    leaves = clauses(classes, max_literals=2, negation=negation, targets=targets)

    def extend(children):
        pairs = st.lists(children, min_size=2, max_size=3)
        return st.one_of(
            pairs.map(lambda fs: conj(*fs)),
            pairs.map(lambda fs: disj(*fs)),
            children.map(neg),
        )

    return st.recursive(leaves, extend, max_leaves=max_leaves)
