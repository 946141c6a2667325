"""Rule families: the pieces that generated ground truths are drawn from.

A truth is built on a :class:`Draft` (a domain, movable classes with sizes and
counts): 1 to 4 families are drawn and each adds its clauses for classes it
picks; then every class that no family placed gets its domain's default
location (inside the box; on a shelf board).  Each family is a function
``family(draft, rng) -> bool`` that adds clauses and returns False when it
does not apply to the draft (no free class left, say); its docstring says what
it means.  A class has at most one *placement* (the rule that says where it
goes: against a wall, in a corner, in a stack, on another class, ...).

Clause texts follow SPEC.md §5; every family stays within the paper's
template (literals of a clause share the related class and the relation kind)
and within three literals, so a method with N = 3 could express it, except
``never``, which needs negated literals.
"""

from __future__ import annotations

import random as _random
import re
from collections.abc import Callable
from dataclasses import dataclass, field

from .domains import Domain

__all__ = ["FAMILIES", "OPPOSITE", "PERPENDICULAR", "Draft", "locate_default"]

OPPOSITE = {"N": "S", "S": "N", "E": "W", "W": "E"}
PERPENDICULAR = {"N": ("E", "W"), "S": ("E", "W"), "E": ("N", "S"), "W": ("N", "S")}


@dataclass
class Draft:
    """A truth being drawn: classes, their sizes and count ranges, and the clauses so far."""

    domain: Domain
    classes: list[str]
    sizes: dict[str, tuple[int, int]]
    counts: dict[str, tuple[int, int]]
    lines: list[str] = field(default_factory=list)
    placement: dict[str, str] = field(default_factory=dict)    # class -> the family that placed it
    inside: set[str] = field(default_factory=set)              # classes with the box's inside rules
    families: list[str] = field(default_factory=list)

    def add(self, *lines: str) -> None:
        for ln in lines:
            if ln not in self.lines:
                self.lines.append(ln)

    def free(self) -> list[str]:
        """Classes with no placement yet."""
        return [c for c in self.classes if c not in self.placement]

    def text(self) -> str:
        return "\n".join(self.lines)


def _inside(d: Draft, cls: str) -> None:
    if d.domain.name == "box" and cls not in d.inside:
        d.inside.add(cls)
        d.add(*(f"DR_{dirn}({cls}, {w})" for w, dirn in d.domain.supports))


def _support(d: Draft, rng: _random.Random) -> tuple[str, str]:
    return rng.choice(d.domain.supports)


def _place(d: Draft, cls: str, name: str) -> None:
    d.placement[cls] = name


_EC = re.compile(r"(?<!!)EC_[NSEW]\((\w+), (\w+)\)")


def _touched(d: Draft, cls: str) -> set[str]:
    """The classes that some positive contact literal of ``cls`` names as target."""
    return {t for ln in d.lines for r, t in _EC.findall(ln) if r == cls}


# ------------------------------------------------------------------------------
# The families


def inside(d: Draft, rng: _random.Random) -> bool:
    """Inside the box, per class: ``DR_N(A, WallS)``, ``DR_S(A, WallN)``, ``DR_E(A, WallW)``, ``DR_W(A, WallE)``."""
    free = [c for c in d.free() if c not in d.inside]
    if d.domain.name != "box" or not free:
        return False
    cls = rng.choice(free)
    _inside(d, cls)
    _place(d, cls, "inside")
    return True


def outside(d: Draft, rng: _random.Random) -> bool:
    """Outside the box, spares on the table beside one wall: ``DR_E(A, WallE)`` (the wall's outer side)."""
    free = [c for c in d.free() if c not in d.inside]
    if d.domain.name != "box" or not free:
        return False
    cls = rng.choice(free)
    w, dirn = _support(d, rng)
    d.add(f"DR_{OPPOSITE[dirn]}({cls}, {w})")
    _place(d, cls, "outside")
    return True


def level(d: Draft, rng: _random.Random) -> bool:
    """On a named shelf board: ``EC_N(A, ShelfMid)`` (every A stands on that board)."""
    free = d.free()
    if d.domain.name != "shelf" or not free:
        return False
    cls = rng.choice(free)
    w, dirn = _support(d, rng)
    d.add(f"EC_{dirn}({cls}, {w})")
    _place(d, cls, "level")
    return True


def wall(d: Draft, rng: _random.Random) -> bool:
    """Against a named wall, inside the box: ``EC_N(A, WallS)`` with A's inside rules."""
    free = d.free()
    if d.domain.name != "box" or not free:
        return False
    cls = rng.choice(free)
    w, dirn = _support(d, rng)
    _inside(d, cls)
    d.add(f"EC_{dirn}({cls}, {w})")
    _place(d, cls, "wall")
    return True


def corner(d: Draft, rng: _random.Random) -> bool:
    """In a corner (two walls), packed: ``EC_E(A, WallW) | EC_E(A, A)`` and ``EC_N(A, WallS) | EC_N(A, A)``.

    Every A has the west wall or another A just west of it, and the south wall
    or another A just south of it: a block grown from the south-west corner.
    """
    free = d.free()
    if d.domain.name != "box" or not free:
        return False
    cls = rng.choice(free)
    w1, d1 = _support(d, rng)
    w2, d2 = rng.choice([s for s in d.domain.supports if s[1] in PERPENDICULAR[d1]])
    _inside(d, cls)
    d.add(f"EC_{d1}({cls}, {w1}) | EC_{d1}({cls}, {cls})", f"EC_{d2}({cls}, {w2}) | EC_{d2}({cls}, {cls})")
    _place(d, cls, "corner")
    return True


def stack(d: Draft, rng: _random.Random) -> bool:
    """Contact chains and stacks: ``EC_N(A, A) | EC_N(A, WallS)``: each A on the support or on another A."""
    free = d.free()
    if not free:
        return False
    cls = rng.choice(free)
    w, dirn = _support(d, rng)
    _inside(d, cls)
    d.add(f"EC_{dirn}({cls}, {cls}) | EC_{dirn}({cls}, {w})")
    _place(d, cls, "stack")
    return True


def on(d: Draft, rng: _random.Random) -> bool:
    """Cross-class contact: ``EC_N(Lid, Cup)``: every A rests on some B (B placed by its own rules)."""
    free = d.free()
    if not free or len(d.classes) < 2:
        return False
    a = rng.choice(free)
    # B must not itself rest on A (a cycle), and should be wider than A is tall-stacked on it
    bs = [c for c in d.classes if c != a and d.placement.get(c) not in ("on", "outside")]
    if not bs:
        return False
    b = rng.choice(bs)
    if b not in d.placement:
        locate_default(d, [b])
    dirn = dict(d.domain.supports)[d.domain.floor]
    _inside(d, a)
    d.add(f"EC_{dirn}({a}, {b})")
    _place(d, a, "on")
    return True


def order(d: Draft, rng: _random.Random) -> bool:
    """Order between classes: ``DR_W(A, B)``: every A wholly west of every B (on a shelf: east or west)."""
    if len(d.classes) < 2:
        return False
    a, b = rng.sample(d.classes, 2)
    # on a shelf, above/below would fight the boards the classes stand on: left or right of
    d.add(f"DR_{rng.choice('NSEW' if d.domain.name == 'box' else 'EW')}({a}, {b})")
    return True


def order_or(d: Draft, rng: _random.Random) -> bool:
    """Order as a disjunction: ``DR_W(A, B) | DR_S(A, B)``: each A west of all B or south of all B."""
    if len(d.classes) < 2:
        return False
    a, b = rng.sample(d.classes, 2)
    d1 = rng.choice("NSEW")
    d2 = rng.choice(PERPENDICULAR[d1])
    d.add(f"DR_{d1}({a}, {b}) | DR_{d2}({a}, {b})")
    return True


def never(d: Draft, rng: _random.Random) -> bool:
    """Never touches a wall or a class: ``!EC_N(A, X)``, ``!EC_S(A, X)``, ``!EC_E(A, X)``, ``!EC_W(A, X)``."""
    a = rng.choice(d.classes)
    # what A has to touch by its placement cannot also be forbidden
    held = _touched(d, a)
    options = [c for c in d.classes if c not in held]
    options += [w for w, _ in d.domain.supports if w not in held]
    if d.placement.get(a) in ("corner", "stack"):
        options = [o for o in options if o != a]
    if not options:
        return False
    x = rng.choice(options)
    if a in _touched(d, x):
        return False  # X is held against A by its own rules
    d.add(*(f"!EC_{dirn}({a}, {x})" for dirn in "NSEW"))
    return True


def three(d: Draft, rng: _random.Random) -> bool:
    """3-literal disjunctions: against one of three walls (``EC_E(A, WallW) | EC_W(A, WallE) | EC_N(A, WallS)``),
    on any of three shelves, or on the floor, another A or a B (``EC_N(A, WallS) | EC_N(A, A) | EC_N(A, B)``)."""
    free = d.free()
    if not free:
        return False
    a = rng.choice(free)
    others = [c for c in d.classes if c != a and d.placement.get(c) != "on"]
    if others and rng.random() < 0.5:
        w, dirn = d.domain.floor, dict(d.domain.supports)[d.domain.floor]
        b = rng.choice(others)
        d.add(f"EC_{dirn}({a}, {w}) | EC_{dirn}({a}, {a}) | EC_{dirn}({a}, {b})")
    else:
        sups = rng.sample(d.domain.supports, 3)
        d.add(" | ".join(f"EC_{dirn}({a}, {w})" for w, dirn in sups))
    _inside(d, a)
    _place(d, a, "three")
    return True


FAMILIES: dict[str, Callable[[Draft, _random.Random], bool]] = {
    f.__name__: f for f in (inside, outside, level, wall, corner, stack, on, order, order_or, never, three)
}


def locate_default(d: Draft, classes: list[str] | None = None) -> None:
    """Give every class without a placement its domain's default location (inside the box, on a board)."""
    for cls in d.free() if classes is None else classes:
        if d.domain.name == "box":
            _inside(d, cls)
            _place(d, cls, "inside")
        else:
            allowed = [s for s in d.domain.supports if f"!EC_{s[1]}({cls}, {s[0]})" not in d.lines]
            allowed = allowed or list(d.domain.supports)
            w, dirn = allowed[sum(map(ord, cls)) % len(allowed)]
            d.add(f"EC_{dirn}({cls}, {w})")
            _place(d, cls, "level")
