"""Demonstration styles: how a person might arrange an inventory so that the truth holds.

Each style is a function ``style(truth, inventories, seed, ...) -> list[Scene]``
giving one demonstration per inventory, every one satisfying ``truth``
(checked with the reference evaluator), or raising :class:`StyleFailed`.
They are the benchmark's model of people, and nothing in inference may call
them (``parcc.infer`` does not import this package).

* :func:`uniform`: near-uniform samples of the arrangements that satisfy the
  truth (:func:`parcc.plan.sample.sample`, a Markov chain with a mixing check);
* :func:`projection`: the feasible arrangement closest to random targets (the
  planner's ``scatter`` style);
* :func:`tidy`: pulled towards one corner or wall per demonstration, grouped
  by class and packed; :func:`tidy_null` is the same person's unprompted
  arrangements (same habits, no rules);
* :func:`sequential`: objects put down one at a time where they fit, no solver;
* :func:`jittered`: any of those, every movable object moved by up to 0.1 on
  each axis, with a scene tolerance of 0.15.
"""

from __future__ import annotations

import math
import random as _random
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction

import numpy as np
from ortools.sat.python import cp_model

from ..logic.ast import Clause
from ..logic.semantics import holds
from ..plan import plan
from ..plan.encode import Encoding, conjuncts
from ..plan.grid import Grid, derive_resolution
from ..plan.sample import sample
from ..scene import Box, Scene

__all__ = [
    "JITTER",
    "JITTER_TOLERANCE",
    "STYLES",
    "Habit",
    "StyleFailed",
    "jittered",
    "projection",
    "sequential",
    "tidy",
    "tidy_null",
    "uniform",
]

#: The largest move of a jittered object on each axis, and the tolerance of jittered scenes.
JITTER = 0.1
JITTER_TOLERANCE = 0.15


class StyleFailed(RuntimeError):
    """A style could not demonstrate the truth on an inventory (the case is redrawn)."""


def _movable(s: Scene) -> list[int]:
    return [i for i, o in enumerate(s.objects) if not o.fixed]


# ------------------------------------------------------------------------------
# Near-uniform samples


def uniform(truth, inventories: Sequence[Scene], seed: int, *, mixing: list | None = None,
            time_limit: float = 5.0, sweeps: int = 100) -> list[Scene]:
    """Near-uniform samples of the arrangements that satisfy ``truth``, one chain per inventory.

    Each chain starts from a planned ("scatter") arrangement and runs
    ``sweeps`` steps per movable object before its state is taken; the
    second half of the run is what its :class:`~parcc.plan.sample.Mixing`
    (split R-hat over its two quarters, effective sample size) describes, and
    it is appended to ``mixing`` when given.
    """
    out = []
    for i, inv in enumerate(inventories):
        m = max(1, len(_movable(inv)))
        half = max(1, sweeps * m // 2)
        s = sample(truth, inv, 1, chains=1, burn_in=half, thin=half, seed=seed * 1000 + i, time_limit=time_limit)
        if not s.ok:
            raise StyleFailed(f"uniform: no start arrangement for inventory {i} ({s.status})")
        if mixing is not None:
            mixing.append(s.mixing)
        out.append(s.scenes[0])
    return out


# ------------------------------------------------------------------------------
# Projection


def projection(truth, inventories: Sequence[Scene], seed: int, *, time_limit: float = 5.0) -> list[Scene]:
    """The feasible arrangement closest to random target positions (the planner's ``scatter`` style)."""
    out = []
    for i, inv in enumerate(inventories):
        p = plan(truth, inv, count=1, seed=seed * 1000 + i, time_limit=time_limit, style="scatter")
        if not p.ok:
            raise StyleFailed(f"projection: the planner found no arrangement for inventory {i} ({p.status})")
        out.append(p.scenes[0])
    return out


# ------------------------------------------------------------------------------
# Tidy


@dataclass(frozen=True)
class Habit:
    """A tidy person's habit: a favourite anchor (corner or wall), used with chance ``loyalty``."""

    favourite: int
    loyalty: float = 0.6


def anchors(template: Scene) -> list[tuple[float, float]]:
    """Corners and wall middles of the region that the fixed objects enclose (the whole space if none)."""
    fixed = [o for o in template.objects if o.fixed]
    sp = template.space
    if len(fixed) >= 4:
        # a box: the inside of its walls
        xs = sorted({o.xmax for o in fixed if o.height > o.width} | {o.xmin for o in fixed if o.height > o.width})
        ys = sorted({o.ymax for o in fixed if o.width > o.height} | {o.ymin for o in fixed if o.width > o.height})
        x0, x1, y0, y1 = xs[1], xs[-2], ys[1], ys[-2]
    elif fixed:
        # boards: the ends of the lowest one's top face
        low = min(fixed, key=lambda o: o.ymax)
        x0, x1, y0, y1 = low.xmin, low.xmax, low.ymax, sp.ymax
    else:
        x0, x1, y0, y1 = sp.xmin, sp.xmax, sp.ymin, sp.ymax
    mx, my = (x0 + x1) / 2, (y0 + y1) / 2
    return [(x0, y0), (x1, y0), (x0, y1), (x1, y1), (mx, y0), (mx, y1), (x0, my), (x1, my)]


def _tidy_one(truth, inv: Scene, anchor: tuple[float, float], order: list[str], seed: int,
              effort: float) -> Scene | None:
    movable = _movable(inv)
    r = derive_resolution(inv, movable)
    grid = Grid(r)
    # -- variables, geometry (inside, no overlap) and the rules ----------------------
    enc = Encoding(inv, movable, grid)
    if enc.unfit:
        return None
    if truth is not None:
        enc.enforce(truth)
    m = enc.model
    # -- objective: packed towards the anchor, grouped by class -----------------------
    ax, ay = round(2 * Fraction(anchor[0]) / r), round(2 * Fraction(anchor[1]) / r)   # exact, then to whole cells
    terms: list[cp_model.LinearExpr] = []
    for it in enc.movable:
        w, h = it.size
        for axis, (a, ext) in enumerate(((ax, w), (ay, h))):
            lo, hi = it.dom[axis]
            big = 2 * (hi - lo) + ext + abs(a) + 2 * abs(lo) + 2 * abs(hi)
            d = m.new_int_var(0, big, f"anchor{axis}[{it.box.id}]")
            m.add_abs_equality(d, 2 * it.corner()[axis] + ext - a)   # twice the centre's distance, in cells
            terms.append(d)
    for cls in order:
        items = [it for it in enc.movable if it.box.cls == cls]
        if len(items) < 2:
            continue
        for axis in (0, 1):
            lo = min(it.dom[axis][0] for it in items)
            hi = max(it.dom[axis][1] for it in items)
            top = m.new_int_var(lo, hi, f"top{axis}[{cls}]")
            bot = m.new_int_var(lo, hi, f"bot{axis}[{cls}]")
            m.add_max_equality(top, [it.corner()[axis] for it in items])
            m.add_min_equality(bot, [it.corner()[axis] for it in items])
            terms.append(2 * (top - bot))                    # a class kept together
    m.minimize(sum(terms))
    # -- solve -----------------------------------------------------------------------
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.random_seed = seed % (2**31 - 1)
    solver.parameters.max_deterministic_time = effort
    solver.parameters.linearization_level = 0   # the LP of the distance terms costs more than it prunes here
    solver.parameters.max_time_in_seconds = 10.0
    code = solver.solve(m)
    if code not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return None
    # -- decode and check --------------------------------------------------------------
    objs = list(inv.objects)
    for it in enc.movable:
        o = it.box
        cx, cy = it.corner()
        objs[it.index] = o.moved(float(r * solver.value(cx) + Fraction(o.width) / 2),
                                 float(r * solver.value(cy) + Fraction(o.height) / 2))
    s = inv.with_objects(objs)
    if truth is not None and not holds(truth, s):
        raise AssertionError("a tidy arrangement violates the truth: the encoding and the evaluator disagree")
    return s


def _pack(inv: Scene, anchor: tuple[float, float], order: list[str]) -> Scene | None:
    """With no rules, a greedy packer: class by class, each object at the free spot nearest the anchor
    (and its class's objects so far).  CP-SAT finds this slowly when nothing constrains it."""
    movable = _movable(inv)
    r = derive_resolution(inv, movable)
    sp = inv.space
    gx0, gy0 = math.ceil(Fraction(sp.xmin) / r), math.ceil(Fraction(sp.ymin) / r)
    nx, ny = math.floor(Fraction(sp.xmax) / r) - gx0, math.floor(Fraction(sp.ymax) / r) - gy0
    occ = np.zeros((nx, ny), dtype=np.int32)
    for o in inv.objects:
        if o.fixed:
            xs0, xs1 = max(0, math.floor(Fraction(o.xmin) / r) - gx0), min(nx, math.ceil(Fraction(o.xmax) / r) - gx0)
            ys0, ys1 = max(0, math.floor(Fraction(o.ymin) / r) - gy0), min(ny, math.ceil(Fraction(o.ymax) / r) - gy0)
            occ[xs0:xs1, ys0:ys1] = 1
    objs = list(inv.objects)
    ax, ay = anchor
    for cls in order:
        placed: list[tuple[float, float]] = []
        for i in (i for i in movable if inv.objects[i].cls == cls):
            o = inv.objects[i]
            w, h = round(Fraction(o.width) / r), round(Fraction(o.height) / r)
            if w > nx or h > ny:
                return None
            csum = np.zeros((nx + 1, ny + 1), dtype=np.int32)
            csum[1:, 1:] = occ.cumsum(0).cumsum(1)
            used = csum[w:, h:] - csum[:-w, h:] - csum[w:, :-h] + csum[:-w, :-h]   # (nx-w+1, ny-h+1)
            xs = (gx0 + np.arange(nx - w + 1)) * float(r) + o.width / 2
            ys = (gy0 + np.arange(ny - h + 1)) * float(r) + o.height / 2
            cost = np.abs(xs[:, None] - ax) + np.abs(ys[None, :] - ay)
            if placed:
                mx, my = np.mean(placed, axis=0)
                cost = cost + np.abs(xs[:, None] - mx) + np.abs(ys[None, :] - my)
            cost = np.where(used == 0, cost, np.inf)
            k = int(np.argmin(cost))
            if not np.isfinite(cost.flat[k]):
                return None
            a, b = divmod(k, ny - h + 1)
            occ[a:a + w, b:b + h] = 1
            objs[i] = o.moved(float(xs[a]), float(ys[b]))
            placed.append((float(xs[a]), float(ys[b])))
    return inv.with_objects(objs)


def _tidy(truth, inventories, seed, habit: Habit, effort: float, what: str) -> list[Scene]:
    rng = _random.Random(seed)
    out = []
    for i, inv in enumerate(inventories):
        spots = anchors(inv)
        k = habit.favourite % len(spots) if rng.random() < habit.loyalty else rng.randrange(len(spots))
        order = sorted({o.cls for o in inv.objects if not o.fixed})
        rng.shuffle(order)
        if truth is None:
            s = _pack(inv, spots[k], order)
        else:
            s = _tidy_one(truth, inv, spots[k], order, seed * 1000 + i, effort)
        if s is None:
            raise StyleFailed(f"{what}: no tidy arrangement for inventory {i}")
        out.append(s)
    return out


def tidy(truth, inventories: Sequence[Scene], seed: int, *, habit: Habit | None = None,
         effort: float = 0.2) -> list[Scene]:
    """Objects pulled towards one anchor (a corner or the middle of a wall) per demonstration,
    grouped by class and packed, as people tidy a box.

    The anchor is the person's favourite (``habit``) with chance 0.6, another
    otherwise; CP-SAT minimises the distance of every object's centre from it
    plus each class's spread, within ``effort`` deterministic seconds.
    """
    habit = habit or Habit(_random.Random(seed).randrange(8))
    return _tidy(truth, inventories, seed, habit, effort, "tidy")


def tidy_null(inventories: Sequence[Scene], seed: int, *, habit: Habit, effort: float = 0.2) -> list[Scene]:
    """The same person's unprompted arrangements: the tidy habit with no rules at all (a null for inference).

    With nothing to satisfy, a greedy packer places them (``effort`` is unused).
    """
    return _tidy(None, inventories, seed + 7, habit, effort, "tidy null")


# ------------------------------------------------------------------------------
# Sequential


def _contact_spots(o: Box, placed: Sequence[Box], sp, r: float) -> list[tuple[float, float]]:
    """Centres where ``o`` would touch a face of a placed object along an edge of positive length."""
    out = []
    w, h = o.width, o.height
    for b in placed:
        for cx in (b.xmax + w / 2, b.xmin - w / 2):               # east of b, west of b
            lo, hi = b.ymin - h / 2 + r, b.ymax + h / 2 - r
            out += [(cx, lo + k * r) for k in range(int(round((hi - lo) / r)) + 1)] if hi >= lo else []
        for cy in (b.ymax + h / 2, b.ymin - h / 2):               # north of b, south of b
            lo, hi = b.xmin - w / 2 + r, b.xmax + w / 2 - r
            out += [(lo + k * r, cy) for k in range(int(round((hi - lo) / r)) + 1)] if hi >= lo else []
    return [(x, y) for x, y in out
            if sp.xmin <= x - w / 2 and x + w / 2 <= sp.xmax and sp.ymin <= y - h / 2 and y + h / 2 <= sp.ymax]


def _order(truth, classes: list[str], rng: _random.Random) -> list[str]:
    """Classes in an order a person would use: what others rest on or touch first (ties at random)."""
    needs: dict[str, set[str]] = {c: set() for c in classes}
    for c in conjuncts(truth):
        if isinstance(c, Clause):
            for l in c.literals:
                if l.kind == "EC" and not l.negated and l.target in needs and l.target != l.related:
                    needs[l.related].add(l.target)
    out: list[str] = []
    left = list(classes)
    rng.shuffle(left)
    while left:
        ready = [c for c in left if needs[c] <= set(out)] or left   # a cycle: break it anywhere
        c = ready[0]
        out.append(c)
        left.remove(c)
    return out


def _sequential_one(truth, inv: Scene, rng: _random.Random, tries: int, restarts: int) -> Scene | None:
    clauses = list(conjuncts(truth))
    fixed = [o for o in inv.objects if o.fixed]
    sp = inv.space
    r = float(derive_resolution(inv, _movable(inv)))
    classes = sorted({o.cls for o in inv.objects if not o.fixed})
    for _ in range(restarts):
        placed: list[Box] = []
        ok = True
        for cls in _order(truth, classes, rng):
            relevant = [c for c in clauses if not isinstance(c, Clause) or cls in c.classes]
            for o in (b for b in inv.objects if b.cls == cls and not b.fixed):
                spot = None
                for t in range(tries):
                    if t % 2:
                        spots = _contact_spots(o, fixed + placed, sp, r)
                        if not spots:
                            continue
                        x, y = rng.choice(spots)
                    else:
                        nx = int(round((sp.width - o.width) / r))
                        ny = int(round((sp.height - o.height) / r))
                        x = sp.xmin + o.width / 2 + r * rng.randint(0, nx)
                        y = sp.ymin + o.height / 2 + r * rng.randint(0, ny)
                    cand = o.moved(x, y)
                    if any(_overlap(cand, b) for b in fixed + placed):
                        continue
                    partial = inv.with_objects(fixed + placed + [cand])
                    if all(holds(c, partial) for c in relevant):
                        spot = cand
                        break
                if spot is None:
                    ok = False
                    break
                placed.append(spot)
            if not ok:
                break
        if ok:
            by_id = {b.id: b for b in placed}
            s = inv.with_objects([by_id.get(o.id, o) for o in inv.objects])
            if holds(truth, s):
                return s
    return None


def _overlap(a: Box, b: Box) -> bool:
    return min(a.xmax, b.xmax) - max(a.xmin, b.xmin) > 1e-9 and min(a.ymax, b.ymax) - max(a.ymin, b.ymin) > 1e-9


def sequential(truth, inventories: Sequence[Scene], seed: int, *, tries: int = 300, restarts: int = 20) -> list[Scene]:
    """A person-like placer with no solver: objects put down one at a time where they fit.

    Classes go in an order a person would use (what others rest on first);
    each object tries random spots, half of them anywhere and half against a
    face of something already there, and takes the first that overlaps
    nothing and keeps the rules true among what is placed so far.  A dead end
    (no spot in ``tries``) starts the demonstration again, up to ``restarts``
    times.
    """
    rng = _random.Random(seed)
    out = []
    for i, inv in enumerate(inventories):
        s = _sequential_one(truth, inv, rng, tries, restarts)
        if s is None:
            raise StyleFailed(f"sequential: dead ends on inventory {i} after {restarts} restarts")
        out.append(s)
    return out


# ------------------------------------------------------------------------------
# Jittered


def jittered(truth, scenes: Sequence[Scene], seed: int, *, jitter: float = JITTER,
             tolerance: float = JITTER_TOLERANCE, tries: int = 200) -> list[Scene]:
    """Every movable object moved by up to ``jitter`` on each axis, with the scene tolerance ``tolerance``,
    as from a drag-and-drop interface or a detector.

    Two touching objects jittered apart could open a gap wider than the
    tolerance; such a draw is drawn again (``tries`` times), so that every
    scene still satisfies the truth at its tolerance.
    """
    rng = _random.Random(seed)
    out = []
    for i, s in enumerate(scenes):
        base = replace(s, tolerance=tolerance)
        for _ in range(tries):
            objs = [o if o.fixed else o.moved(o.x + rng.uniform(-jitter, jitter), o.y + rng.uniform(-jitter, jitter))
                    for o in s.objects]
            cand = base.with_objects(objs)
            if holds(truth, cand):
                out.append(cand)
                break
        else:
            raise StyleFailed(f"jittered: no jitter of demonstration {i} keeps the truth")
    return out


#: The styles that make demonstrations from a truth and inventories.
STYLES: dict[str, Callable] = {"uniform": uniform, "projection": projection, "tidy": tidy,
                               "sequential": sequential}
