"""Near-uniform samples of the arrangements that satisfy a specification (Markov chain Monte Carlo).

The planner finds *an* arrangement; many uses want a typical one: demonstrations
that look like a person's free choice among those the rules allow, or a null
of "what the rules alone imply".  :func:`sample` runs Metropolis–Hastings
chains over the positions of the movable objects on the planner's grid
(:mod:`parcc.plan.grid`), whose target is the uniform distribution over the
feasible arrangements: every movable object inside the space, no two
objects' interiors overlapping (movable or fixed: people do not stack things
inside each other), and the specification holding by the reference evaluator
:func:`parcc.logic.semantics.holds`.

Each chain starts from an arrangement planned in the "scatter" style (its own
seed).  A step picks one movable object and proposes one of:

* **a uniform position** over its whole domain;
* **a contact position**: uniform over the positions where it touches a face
  of some other object with an edge of positive length (SPEC.md §2), so an
  object that a contact rule holds ("rests on the south wall") can move;
* **a translation** of its contact group (the movable objects connected to
  it by touching) by a random offset (small or large; along x, along y or
  both, so that an object held against a wall can slide along it), so
  stacks and rows move as a whole.

The first two form one proposal that, given the other objects, does not depend
on the object's current position: with ``U`` its domain and ``S`` its contact
positions, ``q(y) = p_u/|U| + p_c·[y ∈ S]/|S|``, and the move is accepted with
probability ``min(1, q(x)/q(y))`` (the Hastings correction) when ``y`` is
feasible.  A translation is symmetric (the offset's distribution is, and the
move is refused unless the group is the same after it), so it is accepted
whenever it is feasible.  Each kind of step leaves the uniform distribution
invariant, so their mixture does too.

The chains cannot prove that they reach every arrangement (two feasible
regions joined by no sequence of single moves would stay apart), so the
result carries a mixing diagnostic (:class:`Mixing`): the acceptance rate, the
effective sample size and the split R-hat (Gelman et al., BDA3 §11.4) of a
label-free scalar, the mean distance of the movable objects from the middle
of the space.

>>> from parcc import Box, Scene, Space, holds, parse
>>> inv = Scene(Space(0, 0, 3, 3), (Box("a", "A", 0, 0, 1, 1), Box("b", "B", 0, 0, 1, 1)))
>>> s = sample("EC_N(A, B)", inv, 4, seed=1)
>>> len(s.scenes), all(holds(parse("EC_N(A, B)"), x) for x in s.scenes), s.mixing.chains
(4, True, 2)
"""

from __future__ import annotations

import math
import random as _random
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from ..arguments import whole
from ..errors import UsageError
from ..logic.ast import Clause
from ..logic.semantics import holds
from ..scene import Box, Scene
from .encode import conjuncts
from .grid import derive_resolution
from .solve import as_formula, plan

__all__ = ["Mixing", "Sample", "effective_sample_size", "sample", "split_rhat"]


@dataclass(frozen=True, slots=True)
class Mixing:
    """How well the chains mixed.

    ``acceptance`` is the share of proposals accepted (all kinds);
    ``by_kind`` gives (kind, proposed, accepted) for ``uniform``, ``contact``
    and ``translate``.  ``ess`` is the effective sample size of the scalar
    over all post-burn-in steps of all chains, ``rhat`` its split R-hat
    (near 1 when the chains agree; above 1.1 is a warning).  ``steps`` is the
    number of steps per chain, burn-in included.
    """

    acceptance: float
    ess: float
    rhat: float
    steps: int
    chains: int
    burn_in: int
    thin: int
    by_kind: tuple[tuple[str, int, int], ...] = ()

    @property
    def ok(self) -> bool:
        """R-hat below 1.1 and at least 10 effective samples per sample kept (a rule of thumb)."""
        return self.rhat < 1.1 and self.ess >= 10


@dataclass(frozen=True, slots=True)
class Sample:
    """What :func:`sample` returns: the arrangements (empty unless ``ok``) and the diagnostic."""

    scenes: list[Scene]
    mixing: Mixing | None
    status: str = "ok"            # "ok", or the planner's status when no start was found
    message: str = ""
    starts: list[Scene] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.status == "ok" and bool(self.scenes)


# ------------------------------------------------------------------------------
# Diagnostics


def split_rhat(chains: Sequence[Sequence[float]]) -> float:
    """The split R-hat of equally long traces (each cut in halves); 1.0 when it cannot be computed.

    >>> round(split_rhat([[0, 1, 0, 1, 0, 1, 0, 1], [1, 0, 1, 0, 1, 0, 1, 0]]), 2)   # agreeing traces
    0.87
    >>> round(split_rhat([[0, 0, 0, 1, 0, 0, 0, 1], [5, 5, 6, 5, 5, 6, 5, 5]]), 1)   # chains apart
    5.8
    """
    halves = []
    for chain in chains:
        c = np.asarray(chain, dtype=float)
        h = len(c) // 2
        if h < 2:
            return 1.0
        halves += [c[:h], c[h:2 * h]]
    x = np.stack(halves)
    n = x.shape[1]
    means = x.mean(axis=1)
    W = x.var(axis=1, ddof=1).mean()
    B = n * means.var(ddof=1)
    if W <= 0:
        return 1.0 if B <= 0 else math.inf
    var = (n - 1) / n * W + B / n
    return float(math.sqrt(var / W))


def effective_sample_size(chains: Sequence[Sequence[float]]) -> float:
    """Effective sample size over all traces (Geyer's initial positive sequence, per trace, summed)."""
    total = 0.0
    for chain in chains:
        c = np.asarray(chain, dtype=float)
        n = len(c)
        if n < 4:
            total += n
            continue
        c = c - c.mean()
        v = float(np.dot(c, c)) / n
        if v <= 0:
            total += n  # a constant trace: nothing to correlate (every state the same scalar)
            continue
        f = np.fft.rfft(c, 2 * n)
        acf = np.fft.irfft(f * np.conj(f))[:n] / (n * v)
        tau = -1.0
        for k in range(0, n - 1, 2):
            pair = acf[k] + acf[k + 1]
            if pair <= 0:
                break
            tau += 2 * pair
        total += n / max(tau, 1.0 / n)
    return float(total)


# ------------------------------------------------------------------------------
# The chain


class _State:
    """Grid positions of the movable objects and the scene they make."""

    def __init__(self, scene: Scene, movable: list[int], r: Fraction):
        self.r = r
        self.rf = float(r)
        self.movable = movable
        self.objects = list(scene.objects)
        self.base = scene
        sp = scene.space
        self.dom = []
        self.pos = []
        for i in movable:
            o = self.objects[i]
            w, h = round(Fraction(o.width) / r), round(Fraction(o.height) / r)
            dx = (math.ceil(Fraction(sp.xmin) / r), math.floor(Fraction(sp.xmax) / r) - w)
            dy = (math.ceil(Fraction(sp.ymin) / r), math.floor(Fraction(sp.ymax) / r) - h)
            self.dom.append((dx, dy, w, h))
            self.pos.append((round(Fraction(o.xmin) / r), round(Fraction(o.ymin) / r)))
        self.index = {i: k for k, i in enumerate(movable)}

        def grid(v: float) -> int | None:
            g = Fraction(v).limit_denominator(10**6) / r
            return int(g) if g.denominator == 1 else None

        self.fixed_edges: dict[int, tuple[int, int, int, int] | None] = {}
        for j, o in enumerate(self.objects):
            if j not in self.index:
                x0, x1, y0, y1 = grid(o.xmin), grid(o.xmax), grid(o.ymin), grid(o.ymax)
                if x0 is None or x1 is None or y0 is None or y1 is None:
                    self.fixed_edges[j] = None      # some edge off the grid
                else:
                    self.fixed_edges[j] = (x0, x1, y0, y1)

    def restrict(self, formula, t: float) -> None:
        """Shrink each domain to the positions that the unit clauses about fixed objects allow.

        ``DR_N(A, WallS)`` puts every A above the wall's top, ``EC_N(A, Board)``
        on the board's top face: positions outside are infeasible anyway, so
        uniform proposals are drawn only from what remains (the target, uniform
        over the feasible set, is unchanged).
        """
        r = self.r
        by_cls: dict[str, list] = {}
        for c in conjuncts(formula):
            if isinstance(c, Clause) and len(c.literals) == 1 and not c.literals[0].negated:
                lit = c.literals[0]
                targets = [o for o in self.objects if o.cls == lit.target]
                if targets and all(o.fixed for o in targets):
                    by_cls.setdefault(lit.related, []).append((lit, targets))
        for k, i in enumerate(self.movable):
            (x0, x1), (y0, y1), w, h = self.dom[k]
            for lit, targets in by_cls.get(self.objects[i].cls, ()):
                if lit.kind == "DR":
                    for b in targets:
                        if lit.direction == "N":
                            y0 = max(y0, math.ceil((Fraction(b.ymax) - Fraction(t)) / r))
                        elif lit.direction == "S":
                            y1 = min(y1, math.floor((Fraction(b.ymin) + Fraction(t)) / r) - h)
                        elif lit.direction == "E":
                            x0 = max(x0, math.ceil((Fraction(b.xmax) - Fraction(t)) / r))
                        else:
                            x1 = min(x1, math.floor((Fraction(b.xmin) + Fraction(t)) / r) - w)
                elif len(targets) == 1 and t < float(r) / 2:
                    b = targets[0]
                    # EC: flush with one face (exactly, on the grid) and overlapping it by more than t
                    bx0, bx1 = Fraction(b.xmin) / r, Fraction(b.xmax) / r
                    by0, by1 = Fraction(b.ymin) / r, Fraction(b.ymax) / r
                    face = {"N": by1, "S": by0 - h, "E": bx1, "W": bx0 - w}[lit.direction]
                    if face.denominator != 1:
                        continue
                    if lit.direction in "NS":
                        y0, y1 = max(y0, int(face)), min(y1, int(face))
                        x0, x1 = max(x0, math.floor(bx0 - w) + 1), min(x1, math.ceil(bx1) - 1)
                    else:
                        x0, x1 = max(x0, int(face)), min(x1, int(face))
                        y0, y1 = max(y0, math.floor(by0 - h) + 1), min(y1, math.ceil(by1) - 1)
            gx, gy = self.pos[k]
            if x0 <= gx <= x1 and y0 <= gy <= y1:   # the start satisfies them, so this always holds
                self.dom[k] = ((x0, x1), (y0, y1), w, h)

    def box_at(self, k: int, gx: int, gy: int) -> Box:
        o = self.objects[self.movable[k]]
        return o.moved(self.rf * gx + o.width / 2, self.rf * gy + o.height / 2)

    def scene(self) -> Scene:
        return self.base.with_objects(self.objects)


def _overlaps(a: Box, b: Box) -> bool:
    return min(a.xmax, b.xmax) - max(a.xmin, b.xmin) > 1e-9 and min(a.ymax, b.ymax) - max(a.ymin, b.ymin) > 1e-9


def _touch(a: Box, b: Box) -> bool:
    """Edge contact of positive length (EC in some direction), with no tolerance beyond rounding."""
    ox = min(a.xmax, b.xmax) - max(a.xmin, b.xmin)
    oy = min(a.ymax, b.ymax) - max(a.ymin, b.ymin)
    return (abs(ox) <= 1e-9 and oy > 1e-9) or (abs(oy) <= 1e-9 and ox > 1e-9)


class _Chain:
    def __init__(self, formula, scene: Scene, movable: list[int], r: Fraction, rng: _random.Random,
                 p_uniform: float, p_contact: float):
        self.st = _State(scene, movable, r)
        self.st.restrict(formula, scene.tolerance)
        self.rng = rng
        self.p_u, self.p_c = p_uniform, p_contact
        self.clauses = list(conjuncts(formula))
        self.cls_clauses: dict[str, list] = {}
        for c in self.clauses:
            names = c.classes if isinstance(c, Clause) else None
            for cls in {o.cls for o in scene.objects}:
                if names is None or cls in names:
                    self.cls_clauses.setdefault(cls, []).append(c)
        self.counts = {"uniform": [0, 0], "contact": [0, 0], "translate": [0, 0]}
        sp = scene.space
        self.mid = ((sp.xmin + sp.xmax) / 2, (sp.ymin + sp.ymax) / 2)

    # -- feasibility of a candidate --------------------------------------------
    def _feasible(self, moved: dict[int, Box]) -> bool:
        objs = self.st.objects
        idx = set(moved)
        for i, a in moved.items():
            for j, b in enumerate(objs):
                if j in idx:
                    if j > i and _overlaps(a, moved[j]):
                        return False
                elif _overlaps(a, b):
                    return False
        old = {i: objs[i] for i in moved}
        for i, a in moved.items():
            objs[i] = a
        scene = self.st.base.with_objects(objs)
        classes = {a.cls for a in moved.values()}
        ok = True
        seen = set()
        for cls in classes:
            for c in self.cls_clauses.get(cls, ()):
                if id(c) in seen:
                    continue
                seen.add(id(c))
                if not holds(c, scene):
                    ok = False
                    break
            if not ok:
                break
        if not ok:
            for i, b in old.items():
                objs[i] = b
        return ok

    # -- contact positions ---------------------------------------------------------
    def _edges(self, j: int) -> tuple[int, int, int, int] | None:
        """Object j's edges (xmin, xmax, ymin, ymax) in grid units; None if some edge is off the grid."""
        st = self.st
        k = st.index.get(j)
        if k is not None:
            (gx, gy), (_, _, w, h) = st.pos[k], st.dom[k]
            return gx, gx + w, gy, gy + h
        return st.fixed_edges[j]

    def _contacts(self, k: int) -> set[tuple[int, int]]:
        st = self.st
        (x0, x1), (y0, y1), w, h = st.dom[k]
        me = st.movable[k]
        out: set[tuple[int, int]] = set()
        for j in range(len(st.objects)):
            if j == me:
                continue
            e = self._edges(j)
            if e is None:
                continue  # an edge off the grid cannot be touched exactly
            bx0, bx1, by0, by1 = e
            xs = range(max(x0, bx0 - w + 1), min(x1, bx1 - 1) + 1)  # positive overlap in x
            ys = range(max(y0, by0 - h + 1), min(y1, by1 - 1) + 1)
            for gy in (by1, by0 - h):                                # on top of b, below b
                if y0 <= gy <= y1:
                    out.update((gx, gy) for gx in xs)
            for gx in (bx1, bx0 - w):                                # east of b, west of b
                if x0 <= gx <= x1:
                    out.update((gx, gy) for gy in ys)
        return out

    def _q(self, k: int, p: tuple[int, int], contacts: set) -> float:
        (x0, x1), (y0, y1), _, _ = self.st.dom[k]
        q = self.p_u / ((x1 - x0 + 1) * (y1 - y0 + 1))
        if contacts and p in contacts:
            q += self.p_c / len(contacts)
        return q

    # -- contact groups ------------------------------------------------------------
    def _group(self, k: int, objs=None) -> frozenset[int]:
        st = self.st
        objs = st.objects if objs is None else objs
        mov = st.movable
        seen = {k}
        todo = [k]
        while todo:
            a = objs[mov[todo.pop()]]
            for m, i in enumerate(mov):
                if m not in seen and _touch(a, objs[i]):
                    seen.add(m)
                    todo.append(m)
        return frozenset(seen)

    # -- one step --------------------------------------------------------------------
    def step(self) -> None:
        st, rng = self.st, self.rng
        k = rng.randrange(len(st.movable))
        u = rng.random()
        if u < self.p_u + self.p_c:
            contacts = self._contacts(k)
            kind = "uniform" if u < self.p_u or not contacts else "contact"
            if u >= self.p_u and not contacts:
                self.counts["contact"][0] += 1  # nothing to touch: the contact proposal is to stay
                return
            (x0, x1), (y0, y1), _, _ = st.dom[k]
            if kind == "uniform":
                new = (rng.randint(x0, x1), rng.randint(y0, y1))
            else:
                new = rng.choice(sorted(contacts))
            self.counts[kind][0] += 1
            old = st.pos[k]
            if new == old:
                self.counts[kind][1] += 1
                return
            ratio = self._q(k, old, contacts) / self._q(k, new, contacts)
            if ratio < 1 and rng.random() >= ratio:
                return
            if self._feasible({st.movable[k]: st.box_at(k, *new)}):
                st.pos[k] = new
                self.counts[kind][1] += 1
            return
        # translation of the contact group
        self.counts["translate"][0] += 1
        group = self._group(k)
        span = 2 if rng.random() < 0.5 else max(d[1] - d[0] for dd in st.dom for d in dd[:2])
        dx, dy = rng.randint(-span, span), rng.randint(-span, span)
        axis = rng.randrange(3)   # along x only, along y only (slides along a wall or a board), or both
        if axis == 0:
            dy = 0
        elif axis == 1:
            dx = 0
        if dx == dy == 0:
            self.counts["translate"][1] += 1
            return
        moved = {}
        for m in group:
            (x0, x1), (y0, y1), _, _ = st.dom[m]
            gx, gy = st.pos[m][0] + dx, st.pos[m][1] + dy
            if not (x0 <= gx <= x1 and y0 <= gy <= y1):
                return
            moved[st.movable[m]] = st.box_at(m, gx, gy)
        trial = list(st.objects)
        for i, b in moved.items():
            trial[i] = b
        if self._group(k, trial) != group:
            return  # the move would join or split groups: its reverse would not be proposed alike
        if self._feasible(moved):
            for m in group:
                st.pos[m] = (st.pos[m][0] + dx, st.pos[m][1] + dy)
            self.counts["translate"][1] += 1

    def scalar(self) -> float:
        mx, my = self.mid
        objs = self.st.objects
        return sum(math.hypot(objs[i].x - mx, objs[i].y - my) for i in self.st.movable) / max(1, len(self.st.movable))


def sample(
    spec,
    inventory: Scene,
    n: int,
    *,
    chains: int = 2,
    burn_in: int | None = None,
    thin: int | None = None,
    seed: int = 0,
    time_limit: float = 10.0,
    resolution: float | None = None,
    p_uniform: float = 0.2,
    p_contact: float = 0.3,
    starts: Sequence[Scene] | None = None,
) -> Sample:
    """``n`` arrangements of ``inventory`` satisfying ``spec``, near-uniform, from ``chains`` chains.

    The samples are spread over the chains (chain ``c`` gives every
    ``chains``-th one), each taken every ``thin`` steps after ``burn_in``
    steps; both default to multiples of the number of movable objects (200
    and 25 steps per object).  ``starts`` (one arrangement per chain) replace
    the planned starting points.  The probability of a translation step is
    ``1 - p_uniform - p_contact``.  Reproducible for a ``seed``.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise UsageError(f"the number of samples must be a whole number of at least 1, got {n!r}")
    if isinstance(chains, bool) or not isinstance(chains, int) or chains < 1:
        raise UsageError(f"the number of chains must be a whole number of at least 1, got {chains!r}")
    if not (0 <= p_uniform and 0 <= p_contact and p_uniform + p_contact <= 1):
        raise UsageError("p_uniform and p_contact must be ≥ 0 with a sum of at most 1")
    formula = as_formula(spec)
    movable = [i for i, o in enumerate(inventory.objects) if not o.fixed]
    if starts is None:
        starts = []
        for c in range(chains):
            # the first arrangement near random targets will do: the burn-in forgets the start
            p = plan(formula, inventory, count=1, seed=seed * 7 + c, time_limit=time_limit, style="scatter",
                     resolution=resolution, effort=0)
            if not p.ok:
                return Sample([], None, p.status, p.message)
            starts.append(p.scenes[0])
    else:
        starts = list(starts)
        if len(starts) != chains:
            raise UsageError(f"give one start per chain: {chains} chains, {len(starts)} starts")
        for s in starts:
            if not holds(formula, s):
                raise UsageError("a start arrangement does not satisfy the specification")
    if not movable:
        return Sample([starts[0]] * n, Mixing(1.0, float(n), 1.0, 0, chains, 0, 0), starts=list(starts))
    r = Fraction(resolution) if resolution is not None else derive_resolution(starts[0], movable)
    m = len(movable)
    burn_in = 200 * m if burn_in is None else whole("burn_in", burn_in)
    thin = 25 * m if thin is None else whole("thin", thin, least=1)
    per_chain = [len(range(c, n, chains)) for c in range(chains)]
    steps = burn_in + thin * max(per_chain)
    rng = _random.Random(seed)
    out: list[tuple[int, Scene]] = []
    traces = []
    counts = {"uniform": [0, 0], "contact": [0, 0], "translate": [0, 0]}
    for c, start in enumerate(starts):
        ch = _Chain(formula, start, movable, r, _random.Random(rng.getrandbits(64)), p_uniform, p_contact)
        trace = []
        want = per_chain[c]
        for t in range(1, steps + 1):
            ch.step()
            if t > burn_in:
                trace.append(ch.scalar())
                if (t - burn_in) % thin == 0 and want:
                    out.append((c + chains * (per_chain[c] - want), ch.st.scene()))
                    want -= 1
        traces.append(trace)
        for kname, (prop, acc) in ch.counts.items():
            counts[kname][0] += prop
            counts[kname][1] += acc
    out.sort(key=lambda x: x[0])
    proposed = sum(p for p, _ in counts.values())
    accepted = sum(a for _, a in counts.values())
    mix = Mixing(accepted / proposed if proposed else 1.0, effective_sample_size(traces), split_rhat(traces),
                 steps, chains, burn_in, thin, tuple((k, p, a) for k, (p, a) in counts.items()))
    return Sample([s for _, s in out], mix, starts=list(starts))
