"""Witnesses that a clause is not implied: a demonstration with one object moved.

The shortened view (:mod:`parcc.infer.minimal`) leaves a clause out only when
the solver proves that the rest implies it within the bound.  Most clauses
stay, and for those one scene of the bound where the rest holds and the
clause does not settles it.  Such a scene is often a demonstration with one
object of the clause's class somewhere else.  The demonstration is in the
bound: its inventory, its sizes and its fixed layout are, and any position
within the widened space is.  So is the scene with the object moved.

:class:`Witnesses` tries that before the solver, first with only the
objects of the clause's classes (and the fixed ones), then with all of them.
In each of the first :data:`DEMOS` demonstrations where every clause of the
rest holds, the first :data:`OBJECTS` objects of each of the clause's
classes (the one it is about first, then its movable targets) are put at
candidate corners. The corners lie against each side of each other object,
where the object's edges meet the space's or another object's (contact is
where rules say most), and at seeded uniform places in the space. All
candidates of one object are read at once, as variants of one scene
(:meth:`parcc.logic.vector.SceneBatch.moved`), on the clause and on the
clauses of the rest that name the object's class. The others cannot change,
since only that object moved. A witness keeps the clause, as the solver's
answer would. Finding none proves nothing, and the solver decides.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..logic.ast import Clause
from ..logic.vector import SceneBatch
from ..scene import Scene

__all__ = ["Witness", "Witnesses", "CANDIDATES"]

#: Most candidate corners tried per object: a seeded sample of the edge corners, and as many uniform places.
CANDIDATES = 1024
#: Most demonstrations tried per clause (the first ones that keep the rest), and objects of each class moved in
#: each: on the public cases, generate_case(0-11) and bench_infer's 12-class case, 259 of the 268 witnesses came
#: at the first object moved; a clause that has none (the rest implies it) costs every try before the solver.
DEMOS = 2
OBJECTS = 2


@dataclass(frozen=True)
class Witness:
    """A scene of the bound that keeps the rest and breaks the clause: demonstration ``demo``, with only the
    objects of ``classes`` and the fixed ones (``None``: every object), object ``object`` (its id) moved so
    that its lower-left corner is at ``corner``."""

    demo: int
    classes: tuple[str, ...] | None
    object: str
    corner: tuple[float, float]

    def scene(self, demos: Sequence[Scene]) -> Scene:
        """The witness as a scene."""
        d = _only(demos[self.demo], self.classes)
        objs = [o.moved(self.corner[0] + o.width / 2, self.corner[1] + o.height / 2) if o.id == self.object else o
                for o in d.objects]
        return d.with_objects(objs)


#: Scenes to search: a batch, the rows of it to try, and the demonstration each row of the batch is.
_Where = tuple[SceneBatch, np.ndarray, list[int]]


def _only(scene: Scene, classes: tuple[str, ...] | None) -> Scene:
    """``scene`` with the fixed objects and those of ``classes`` only (``None``: all)."""
    if classes is None:
        return scene
    return scene.with_objects(o for o in scene.objects if o.fixed or o.cls in classes)


class Witnesses:
    """Witness search over ``demos`` for the clauses of ``clauses`` (the specification being shortened).

    ``movable``: the bound's movable classes (an object of another class is
    not moved, and a demonstration holding a movable object of another class
    is not used: the bound has no such object); ``margin``: how far an
    object's centre may lie outside the space (the bound's).
    """

    def __init__(self, demos: Sequence[Scene], clauses: Sequence[Clause], movable: set[str],
                 margin: tuple[float, float], seed: int = 0):
        self.demos = list(demos)
        self.movable = movable
        self.margin = margin
        self.seed = seed
        fits = [all(o.fixed or o.cls in movable for o in d.objects) for d in self.demos]
        self.usable = [i for i, ok in enumerate(fits) if ok]
        self.batch = SceneBatch([self.demos[i] for i in self.usable])
        self.truth = {c: self.batch.clause(c) for c in clauses}          # (usable,) per clause

    def find(self, c: Clause, rest: Sequence[Clause]) -> Witness | None:
        """A demonstration with one object of ``c``'s classes moved, where ``rest`` holds and ``c`` does not:
        first with the objects of ``c``'s classes only (as the solver's first try), then with all of them."""
        cls = c.literals[0].related
        if cls not in self.movable or any(lit.related != cls for lit in c.literals):
            return None           # a clause of several groups breaks only with one object failing in each
        own = tuple(sorted(set(c.classes)))
        found = self._search(c, rest, self._reduced(own, cls, rest), own)
        if found is None:
            keeps = np.ones(len(self.usable), dtype=bool)
            for r in rest:
                keeps &= self.truth[r] if r in self.truth else self.batch.clause(r)
            found = self._search(c, rest, (self.batch, np.flatnonzero(keeps)[:DEMOS], self.usable), None)
        return found

    def _reduced(self, own: tuple[str, ...], cls: str, rest: Sequence[Clause]) -> _Where:
        """The first usable demonstrations with only ``own``'s objects (and the fixed ones) that hold an
        object of ``cls`` and keep ``rest`` (a clause about another class holds there: it has no objects)."""
        rows = [s for s, i in enumerate(self.usable) if any(o.cls == cls for o in self.demos[i].objects)]
        batch = SceneBatch([_only(self.demos[self.usable[s]], own) for s in rows[:2 * DEMOS]])
        keeps = np.ones(len(batch), dtype=bool)
        for r in rest:
            if r.literals[0].related in own:
                keeps &= batch.clause(r)
        return batch, np.flatnonzero(keeps)[:DEMOS], [self.usable[s] for s in rows[:len(batch)]]

    def _search(self, c: Clause, rest: Sequence[Clause], where: _Where,
                classes: tuple[str, ...] | None) -> Witness | None:
        """Each object of ``c``'s classes (the one it is about first) in each scene ``where`` names, moved."""
        batch, scenes, demos = where
        cls = c.literals[0].related
        movers = [cls] + sorted({lit.target for lit in c.literals} & self.movable - {cls})
        for s in scenes:
            for m in movers:
                near = [r for r in rest if any(m in (lit.related, lit.target) for lit in r.literals)]
                for col in np.flatnonzero(batch.block(m).valid[s])[:OBJECTS]:
                    hit = self._move(batch, int(s), m, int(col), c, near)
                    if hit is not None:
                        return Witness(demos[s], classes, *hit)
        return None

    def _move(self, batch: SceneBatch, s: int, cls: str, col: int, c: Clause,
              near: Sequence[Clause]) -> tuple[str, tuple[float, float]] | None:
        """Object ``col`` of ``cls`` in scene ``s`` of ``batch`` at each candidate corner: the first that works."""
        scene = batch.scenes[s]
        obj = scene.objects[int(batch.block(cls).index[s, col])]
        xs, ys = self._corners(scene, obj.width, obj.height)
        variants = batch.moved(s, cls, col, xs, ys)
        ok = ~variants.clause(c)
        for r in near:
            if not ok.any():
                return None
            ok &= variants.clause(r)
        hit = np.flatnonzero(ok)
        if not hit.size:
            return None
        k = int(hit[0])
        return obj.id, (float(xs[k]), float(ys[k]))

    def _corners(self, scene: Scene, w: float, h: float) -> tuple[np.ndarray, np.ndarray]:
        """Candidate lower-left corners for an object of extent ``w`` × ``h`` in ``scene``, within the bound:
        against each side of each other object at both ends, a seeded sample of the corners where its edges
        meet others' on both axes, and seeded uniform places in the space."""
        sp = scene.space
        e = np.array([(o.xmin, o.ymin, o.xmax, o.ymax) for o in scene.objects]).reshape(-1, 4)
        x0, y0, x1, y1 = e.T
        sides_x = np.concatenate([x0, x1 - w, x0, x1 - w, x1, x1, x0 - w, x0 - w])
        sides_y = np.concatenate([y1, y1, y0 - h, y0 - h, y0, y1 - h, y0, y1 - h])
        ex = np.unique(np.concatenate([x1, x0 - w, x0, x1 - w, [sp.xmin, sp.xmax - w]]))
        ey = np.unique(np.concatenate([y1, y0 - h, y0, y1 - h, [sp.ymin, sp.ymax - h]]))
        rng = np.random.default_rng(self.seed)
        n = ex.size * ey.size
        pick = np.arange(n) if n <= CANDIDATES else rng.choice(n, CANDIDATES, replace=False)
        ux = rng.uniform(sp.xmin, max(sp.xmin, sp.xmax - w), CANDIDATES)
        uy = rng.uniform(sp.ymin, max(sp.ymin, sp.ymax - h), CANDIDATES)
        xs = np.concatenate([sides_x, ex[pick // ey.size], ux])
        ys = np.concatenate([sides_y, ey[pick % ey.size], uy])
        inside = ((np.abs(xs + w / 2 - (sp.xmin + sp.xmax) / 2) <= sp.width / 2 + self.margin[0])
                  & (np.abs(ys + h / 2 - (sp.ymin + sp.ymax) / 2) <= sp.height / 2 + self.margin[1]))
        return xs[inside], ys[inside]
