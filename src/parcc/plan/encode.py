"""The CP-SAT encoding of PARCC: one more interpreter over the formula AST.

Every object becomes an *item*: a movable item has two integer variables, the
grid coordinates of its lower-left corner; a fixed item has constant edges.
Every PARCC relation between two boxes is a conjunction of bounds on the
differences of their lower-left corners (SPEC.md §2), for example

* ``DR_N(a, b)``: ``ymin(a) - ymin(b) >= height(b) - t``;
* ``EC_N(a, b)``: ``height(b) - t <= ymin(a) - ymin(b) <= height(b) + t`` and
  ``t - width(a) < xmin(a) - xmin(b) < width(b) - t`` (positive overlap in x).

On the grid each bound becomes ``gx_a - gx_b >= k`` (or ``<= k``) with ``k``
rounded exactly (with :class:`fractions.Fraction`), so the encoding is exact
for positions on the grid: a scene decoded from a solution satisfies a
formula if and only if the formula's boolean is true.  Each bound, each pair
relation, each literal per object and each subformula is *reified*: it gets
a boolean that is equivalent to it, so negation (the paper's, per object, and
the scene-level ``Not``) is just the negated boolean.  Booleans are cached,
so a bound shared by ``DR_N(a, b)`` and ``DR_S(b, a)`` is one variable.

Constants stay Python booleans (a relation between two fixed objects, a
literal with no target object), so the model holds only what can vary.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import singledispatch
from typing import Iterable, Sequence, Union

from ortools.sat.python import cp_model

from ..logic.ast import And, Clause, Literal, Not, Or, Spec
from ..logic.ast import clause as make_clause
from ..scene import Box, Scene
from .grid import Grid

__all__ = ["Item", "Encoding", "encode", "conjuncts", "Lit", "RELATION_BOUNDS"]

#: A truth value in the model: a constant or a CP-SAT boolean literal.
Lit = Union[bool, cp_model.IntVar, "cp_model.NotBooleanVariable"]

_X, _Y = 0, 1


@dataclass(slots=True)
class Item:
    """One object in the model."""

    index: int
    box: Box
    movable: bool
    var: tuple[cp_model.IntVar, cp_model.IntVar] | None   # grid lower-left corner
    lo: tuple[Fraction, Fraction]      # fixed: exact xmin, ymin; movable: 0
    ext: tuple[Fraction, Fraction]     # width, height in scene units
    size: tuple[int, int]              # movable: width, height in grid units
    dom: tuple[tuple[int, int], tuple[int, int]]  # movable: variable domains
    present: Lit = True                # optional objects: a boolean, true when the object is there

    def corner(self) -> tuple[cp_model.IntVar, cp_model.IntVar]:
        """The grid corner variables of a movable item (fixed items have none)."""
        if self.var is None:
            raise TypeError(f"{self.box.id!r} is fixed and has no position variables")
        return self.var


def conjuncts(f) -> tuple:
    """The top-level conjuncts of a formula (the clauses of a CNF)."""
    if isinstance(f, Literal):
        return (make_clause(f),)
    if isinstance(f, Spec):
        return f.clauses
    if isinstance(f, And):
        return tuple(c for a in f.args for c in conjuncts(a))
    return (f,)


class Encoding:
    """A CP-SAT model of one placement problem.

    ``movable`` are the indices (in ``scene.objects``) of the objects to
    place; every other object is fixed where it is.  Building the encoding
    adds the variables and the geometric constraints (inside the space, no
    overlap); :meth:`enforce`, :meth:`truth` and :meth:`instances` add the
    formula.

    For proofs about every scene rather than plans (:mod:`parcc.infer.minimal`):
    ``optional`` movable objects get a presence boolean (an absent object is
    in no relation, SPEC.md §3 reads its class as having one object fewer),
    ``overlap=True`` drops the no-overlap constraint (SPEC.md §1 allows
    overlaps), and ``margin`` lets objects stick out of the space by that much.
    """

    def __init__(self, scene: Scene, movable: Iterable[int], grid: Grid, *, symmetry_groups=None,
                 optional: Iterable[int] = (), overlap: bool = False, margin: float | Fraction = 0):
        self.scene = scene
        self.grid = grid
        self.model = cp_model.CpModel()
        self.t = Fraction(scene.tolerance)
        movable = set(movable)
        optional = set(optional)
        if not optional <= movable:
            raise ValueError("optional objects must be movable")
        self._atoms: dict[tuple, Lit] = {}
        self._pairs: dict[tuple, Lit] = {}
        self._ands: dict[tuple, Lit] = {}
        self._ors: dict[tuple, Lit] = {}
        self._lits: dict[tuple, Lit] = {}
        self.unfit: list[Box] = []

        # -- variables -----------------------------------------------------
        sp = scene.space
        mg = Fraction(margin)
        self.items: list[Item] = []
        for i, o in enumerate(scene.objects):
            if i in movable:
                W, H = grid.extent(o.width), grid.extent(o.height)
                dx = (grid.ceil(sp.xmin - mg), grid.floor(Fraction(sp.xmax) + mg - W * grid.r))
                dy = (grid.ceil(sp.ymin - mg), grid.floor(Fraction(sp.ymax) + mg - H * grid.r))
                if dx[0] > dx[1] or dy[0] > dy[1]:
                    self.unfit.append(o)
                    dx, dy = (dx[0], max(dx)), (dy[0], max(dy))
                    self.model.add_bool_or([])  # cannot lie inside the space
                gx = self.model.new_int_var(dx[0], dx[1], f"x[{o.id}]")
                gy = self.model.new_int_var(dy[0], dy[1], f"y[{o.id}]")
                present: Lit = self.model.new_bool_var(f"present[{o.id}]") if i in optional else True
                self.items.append(Item(i, o, True, (gx, gy), (Fraction(0), Fraction(0)),
                                       (W * grid.r, H * grid.r), (W, H), (dx, dy), present))
            else:
                lo = (Fraction(o.xmin), Fraction(o.ymin))
                ext = (Fraction(o.xmax) - lo[0], Fraction(o.ymax) - lo[1])
                self.items.append(Item(i, o, False, None, lo, ext, (0, 0), ((0, 0), (0, 0))))
        self.movable = [it for it in self.items if it.movable]
        self.by_class: dict[str, list[Item]] = {}
        for it in self.items:
            self.by_class.setdefault(it.box.cls, []).append(it)

        # -- constraints: objects inside the space (the domains), no overlap --
        if not overlap:
            self._no_overlap()
        # -- symmetry breaking: interchangeable movable objects in lexicographic order
        self._break_symmetry(symmetry_groups)

    # ------------------------------------------------------------------
    # Geometry

    def _no_overlap(self) -> None:
        m, g, t = self.model, self.grid, self.t
        if not self.movable:
            return
        xs = [m.new_fixed_size_interval_var(it.corner()[_X], it.size[_X], f"ix[{it.box.id}]") for it in self.movable]
        ys = [m.new_fixed_size_interval_var(it.corner()[_Y], it.size[_Y], f"iy[{it.box.id}]") for it in self.movable]
        lo_x = min(it.dom[_X][0] for it in self.movable)
        hi_x = max(it.dom[_X][1] + it.size[_X] for it in self.movable)
        lo_y = min(it.dom[_Y][0] for it in self.movable)
        hi_y = max(it.dom[_Y][1] + it.size[_Y] for it in self.movable)
        # A fixed box blocks the grid cells it overlaps by more than the
        # tolerance: a movable box may end at floor((xmin+t)/r) and start at
        # ceil((xmax-t)/r), exactly the SPEC's "interiors overlap" test.
        blocks = []
        for it in self.items:
            if it.movable:
                continue
            x0, y0 = g.floor(it.lo[_X] + t), g.floor(it.lo[_Y] + t)
            x1, y1 = g.ceil(it.lo[_X] + it.ext[_X] - t), g.ceil(it.lo[_Y] + it.ext[_Y] - t)
            if x1 <= x0 or y1 <= y0 or x1 <= lo_x or x0 >= hi_x or y1 <= lo_y or y0 >= hi_y:
                continue  # too thin to block anything, or away from every movable object
            blocks.append((it, x0, y0, x1, y1))
        # Fixed objects may overlap each other (SPEC §1); split them into groups
        # that do not, one no-overlap constraint per group.
        groups: list[list[tuple]] = []
        for b in blocks:
            for grp in groups:
                if all(b[3] <= c[1] or c[3] <= b[1] or b[4] <= c[2] or c[4] <= b[2] for c in grp):
                    grp.append(b)
                    break
            else:
                groups.append([b])
        for grp in groups or [[]]:
            fx = [m.new_fixed_size_interval_var(x0, x1 - x0, f"fx[{it.box.id}]") for it, x0, y0, x1, y1 in grp]
            fy = [m.new_fixed_size_interval_var(y0, y1 - y0, f"fy[{it.box.id}]") for it, x0, y0, x1, y1 in grp]
            m.add_no_overlap_2d(xs + fx, ys + fy)

    def _break_symmetry(self, groups) -> None:
        # Symmetry breaking: movable objects of one class and one size are
        # interchangeable in the semantics, so order them by position.
        by_key: dict[tuple, list[Item]] = {}
        for it in self.movable:
            role = groups.get(it.box.id) if groups else None
            by_key.setdefault((it.box.cls, it.size, role), []).append(it)
        for its in by_key.values():
            if len(its) < 2:
                continue
            # Optional copies are there in order (the first k of them), and the ones
            # that are there are ordered by position.
            for a, b in zip(its, its[1:], strict=False):
                if not isinstance(b.present, bool):
                    self.model.add_implication(b.present, a.present)
            span = max(it.dom[_Y][1] - it.dom[_Y][0] for it in its) + 1
            keys = [it.corner()[_X] * span + it.corner()[_Y] for it in its]
            pairs = zip(its, its[1:], strict=False)
            key_pairs = zip(keys, keys[1:], strict=False)
            for (_, b), (ka, kb) in zip(pairs, key_pairs, strict=True):
                c = self.model.add(ka < kb)
                if not isinstance(b.present, bool):
                    c.only_enforce_if(b.present)

    # ------------------------------------------------------------------
    # Boolean helpers (constants fold away)

    def _bool(self, name: str) -> cp_model.IntVar:
        return self.model.new_bool_var(name)

    def all_of(self, lits: Iterable[Lit]) -> Lit:
        """A boolean equivalent to the conjunction."""
        vs = []
        for l in lits:
            if l is False:
                return False
            if l is not True:
                vs.append(l)
        vs = list({v.index: v for v in vs}.values())
        if not vs:
            return True
        if len(vs) == 1:
            return vs[0]
        key = tuple(sorted(v.index for v in vs))
        if key in self._ands:
            return self._ands[key]
        b = self._bool("and")
        self.model.add_bool_and(vs).only_enforce_if(b)
        self.model.add_bool_or([~v for v in vs]).only_enforce_if(~b)
        self._ands[key] = b
        return b

    def any_of(self, lits: Iterable[Lit]) -> Lit:
        """A boolean equivalent to the disjunction."""
        vs = []
        for l in lits:
            if l is True:
                return True
            if l is not False:
                vs.append(l)
        vs = list({v.index: v for v in vs}.values())
        if not vs:
            return False
        if len(vs) == 1:
            return vs[0]
        key = tuple(sorted(v.index for v in vs))
        if key in self._ors:
            return self._ors[key]
        b = self._bool("or")
        self.model.add_bool_or(vs).only_enforce_if(b)
        self.model.add_bool_and([~v for v in vs]).only_enforce_if(~b)
        self._ors[key] = b
        return b

    @staticmethod
    def negate(l: Lit) -> Lit:
        if isinstance(l, bool):
            return not l
        # ortools' stub types ``~`` as its base Literal; it returns a NotBooleanVariable (or IntVar).
        return ~l  # type: ignore[return-value]

    def post_or(self, lits: Sequence[Lit], when: Lit | None = None) -> None:
        """Require that one of ``lits`` holds (only if ``when``, when given)."""
        vs = []
        for l in lits:
            if l is True:
                return
            if l is not False:
                vs.append(l)
        c = self.model.add_bool_or(vs)
        if when is not None:
            c.only_enforce_if(when)

    # ------------------------------------------------------------------
    # Bounds and pair relations

    def _bound(self, a: Item, b: Item, axis: int, op: str, c: Fraction) -> Lit:
        """``lo(a) - lo(b) op c`` along ``axis`` (lower edges, scene units)."""
        q = (c - a.lo[axis] + b.lo[axis]) / self.grid.r
        if op == ">=":
            sense, k = 1, _ceil(q)
        elif op == ">":
            sense, k = 1, _floor(q) + 1
        elif op == "<=":
            sense, k = -1, _floor(q)
        else:  # "<"
            sense, k = -1, _ceil(q) - 1
        # The range of gx_a - gx_b over the domains decides many bounds outright.
        emin = (a.dom[axis][0] if a.movable else 0) - (b.dom[axis][1] if b.movable else 0)
        emax = (a.dom[axis][1] if a.movable else 0) - (b.dom[axis][0] if b.movable else 0)
        if sense > 0:
            if emin >= k:
                return True
            if emax < k:
                return False
        else:
            if emax <= k:
                return True
            if emin > k:
                return False
        # One boolean per bound: "a - b >= k" is "b - a <= -k".
        if a.index < b.index:
            key = (a.index, b.index, axis, sense, k)
        else:
            key = (b.index, a.index, axis, -sense, -k)
        if key in self._atoms:
            return self._atoms[key]
        expr = (a.corner()[axis] if a.movable else 0) - (b.corner()[axis] if b.movable else 0)
        lit = self._bool("bound")
        if sense > 0:
            self.model.add(expr >= k).only_enforce_if(lit)
            self.model.add(expr <= k - 1).only_enforce_if(~lit)
        else:
            self.model.add(expr <= k).only_enforce_if(lit)
            self.model.add(expr >= k + 1).only_enforce_if(~lit)
        self._atoms[key] = lit
        return lit

    def pair(self, kind: str, direction: str, a: Item, b: Item) -> Lit:
        """``kind_direction(a, b)`` for two objects (SPEC.md §2)."""
        key = (kind, direction, a.index, b.index)
        if key not in self._pairs:
            bounds = RELATION_BOUNDS[(kind, direction)](*a.ext, *b.ext, self.t)
            self._pairs[key] = False if bounds is None else self.all_of(
                self._bound(a, b, axis, op, c) for axis, op, c in bounds)
        return self._pairs[key]

    # ------------------------------------------------------------------
    # Literals, clauses

    def literal(self, lit: Literal, a: Item) -> Lit:
        """The per-object reading of ``lit`` for object ``a`` (SPEC.md §3)."""
        key = (lit, a.index)
        if key in self._lits:
            return self._lits[key]
        others = [b for b in self.by_class.get(lit.target, ()) if b.index != a.index]
        # An absent target is in no relation: DR holds over the targets that are there,
        # EC needs one that is there.
        if lit.kind == "DR":
            value = self.all_of(self.any_of((self.pair(lit.kind, lit.direction, a, b), self.negate(b.present)))
                                for b in others)
        else:
            value = self.any_of(self.all_of((self.pair(lit.kind, lit.direction, a, b), b.present))
                                for b in others)
        if lit.negated:
            value = self.negate(value)
        self._lits[key] = value
        return value

    def object_clause(self, lits: Sequence[Literal], a: Item) -> Lit:
        """Object ``a`` satisfies one of the literals (one per-object group); an absent object does."""
        return self.any_of([self.negate(a.present)] + [self.literal(l, a) for l in lits])

    def group(self, cls: str, lits: Sequence[Literal]) -> Lit:
        """Every object of ``cls`` satisfies one of ``lits`` (true if none)."""
        return self.all_of(self.object_clause(lits, a) for a in self.by_class.get(cls, ()))

    def truth(self, f) -> Lit:
        """A boolean equivalent to the formula ``f``."""
        return encode(f, self)

    def enforce(self, f, when: Lit | None = None) -> None:
        """Require ``f`` (only if ``when`` holds, when given).

        Single-group clauses post one disjunction per object rather than a
        reified group boolean: the same constraint, one variable fewer.
        """
        for c in conjuncts(f):
            groups = c.groups() if isinstance(c, Clause) else None
            if groups is not None and len(groups) == 1:
                (cls, lits), = groups.items()
                for a in self.by_class.get(cls, ()):
                    self.post_or([self.object_clause(lits, a)], when)
            else:
                self.post_or([self.truth(c)], when)

    def instances(self, f) -> list[tuple[object, str | None, Lit]]:
        """The (conjunct, object id, boolean) instances that soft mode counts.

        A single-group clause counts once per object of its related class; a
        clause with several groups, or a general formula, counts once.
        """
        out: list[tuple[object, str | None, Lit]] = []
        for c in conjuncts(f):
            groups = c.groups() if isinstance(c, Clause) else None
            if groups is not None and len(groups) == 1:
                (cls, lits), = groups.items()
                out.extend((c, a.box.id, self.object_clause(lits, a)) for a in self.by_class.get(cls, ()))
            else:
                out.append((c, None, self.truth(c)))
        return out


def _floor(q: Fraction) -> int:
    return q.numerator // q.denominator


def _ceil(q: Fraction) -> int:
    return -((-q.numerator) // q.denominator)


# ------------------------------------------------------------------------------
# The relations as bounds on lower-left corners (SPEC.md §2)
#
# Each entry maps the extents (wa, ha) of a, (wb, hb) of b and the tolerance t
# to bounds (axis, op, c) meaning ``lo(a) - lo(b) op c`` along the axis, all of
# which must hold; None when the relation can never hold (an extent no larger
# than the tolerance leaves no positive overlap).  The table sits beside
# ``parcc.geometry.PARCC_SCALAR`` (the reference predicates) and has the same keys.


def _ec(touch: int, edge, ea, eb, t):
    if not (ea > t and eb > t):
        return None
    across = _X if touch == _Y else _Y
    return [(touch, ">=", edge - t), (touch, "<=", edge + t),
            # overlap along the other axis greater than the tolerance
            (across, ">", t - ea), (across, "<", eb - t)]


RELATION_BOUNDS = {
    ("DR", "N"): lambda wa, ha, wb, hb, t: [(_Y, ">=", hb - t)],   # ymin(a) >= ymax(b) - t
    ("DR", "S"): lambda wa, ha, wb, hb, t: [(_Y, "<=", t - ha)],   # ymax(a) <= ymin(b) + t
    ("DR", "E"): lambda wa, ha, wb, hb, t: [(_X, ">=", wb - t)],   # xmin(a) >= xmax(b) - t
    ("DR", "W"): lambda wa, ha, wb, hb, t: [(_X, "<=", t - wa)],   # xmax(a) <= xmin(b) + t
    ("EC", "N"): lambda wa, ha, wb, hb, t: _ec(_Y, hb, wa, wb, t),  # |ymin(a) - ymax(b)| <= t
    ("EC", "S"): lambda wa, ha, wb, hb, t: _ec(_Y, -ha, wa, wb, t),  # |ymax(a) - ymin(b)| <= t
    ("EC", "E"): lambda wa, ha, wb, hb, t: _ec(_X, wb, ha, hb, t),  # |xmin(a) - xmax(b)| <= t
    ("EC", "W"): lambda wa, ha, wb, hb, t: _ec(_X, -wa, ha, hb, t),  # |xmax(a) - xmin(b)| <= t
}


# ------------------------------------------------------------------------------
# The interpreter: one handler per node class, as in parcc.logic.semantics


@singledispatch
def encode(f, enc: Encoding) -> Lit:
    """A CP-SAT boolean (or constant) equivalent to the formula ``f``."""
    raise TypeError(f"not a PARCC formula: {f!r}")


@encode.register
def _(f: Literal, enc: Encoding) -> Lit:
    return enc.truth(make_clause(f))


@encode.register
def _(f: Clause, enc: Encoding) -> Lit:
    # Several related classes: the scene-level disjunction of the groups.
    return enc.any_of(enc.group(cls, lits) for cls, lits in f.groups().items())


@encode.register
def _(f: Spec, enc: Encoding) -> Lit:
    return enc.all_of(encode(c, enc) for c in f.clauses)


@encode.register
def _(f: And, enc: Encoding) -> Lit:
    return enc.all_of(encode(a, enc) for a in f.args)


@encode.register
def _(f: Or, enc: Encoding) -> Lit:
    return enc.any_of(encode(a, enc) for a in f.args)


@encode.register
def _(f: Not, enc: Encoding) -> Lit:
    return enc.negate(encode(f.arg, enc))
