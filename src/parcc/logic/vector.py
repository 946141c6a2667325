"""Vectorised evaluation: one formula over many scenes at once, with NumPy.

A :class:`SceneBatch` lays the objects of many scenes out class by class:
for class ``c``, arrays of shape ``(S, m_c)`` (``S`` scenes, ``m_c`` the most
objects of class ``c`` in any scene, padded).  A literal ``L(A, B)`` is then a
``(S, m_A, m_B)`` comparison reduced over the targets, giving one truth value
per object of class A per scene: the per-object truth vectors that both
checking and inference are built on.  Memory stays at the class-pair blocks,
never scene × scene.

>>> from parcc import Scene, parse
>>> s = Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 9, "ymax": 9}, "objects": [
...     {"class": "O", "x": 2, "y": 2, "width": 2, "height": 2},
...     {"class": "O", "x": 2, "y": 4, "width": 2, "height": 2}]})
>>> batch = SceneBatch([s, s])
>>> evaluate(parse("EC_N(O, O) | EC_S(O, O)"), batch).tolist()
[True, True]
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import singledispatch
from typing import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from ..geometry import PARCC_VECTOR, BoolArray, Boxes
from ..scene import Scene
from .ast import And, Clause, Formula, FormulaLike, Literal, Not, Or, Spec, _coerce

__all__ = ["SceneBatch", "ClassBlock", "compile_formula", "evaluate", "explain_batch"]

IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class ClassBlock:
    """The objects of one class across a batch of scenes, padded to ``(S, m)``."""

    boxes: Boxes          # each array (S, m)
    valid: BoolArray      # (S, m) bool: a real object, not padding
    index: IntArray       # (S, m) int: the object's index in its scene, -1 for padding

    @property
    def width(self) -> int:
        return int(self.valid.shape[1])


class SceneBatch:
    """Many scenes, laid out per class for vectorised evaluation."""

    def __init__(self, scenes: Sequence[Scene]) -> None:
        self.scenes = list(scenes)
        S = len(self.scenes)
        self.tolerance = np.array([s.tolerance for s in self.scenes], dtype=float)
        per_class: dict[str, list[list[int]]] = {}
        for si, s in enumerate(self.scenes):
            for oi, o in enumerate(s.objects):
                rows = per_class.get(o.cls)
                if rows is None:  # one list per scene, made once per class
                    rows = per_class[o.cls] = [[] for _ in range(S)]
                rows[si].append(oi)
        self.blocks: dict[str, ClassBlock] = {}
        for cls, rows in per_class.items():
            m = max(len(r) for r in rows)
            index = np.full((S, m), -1, dtype=np.int64)
            edges = np.zeros((4, S, m), dtype=float)
            for si, r in enumerate(rows):
                if not r:
                    continue
                index[si, : len(r)] = r
                objs = self.scenes[si].objects
                edges[:, si, : len(r)] = [
                    [objs[i].xmin for i in r],
                    [objs[i].ymin for i in r],
                    [objs[i].xmax for i in r],
                    [objs[i].ymax for i in r],
                ]
            self.blocks[cls] = ClassBlock(Boxes(*edges), index >= 0, index)
        self._cache: dict[Literal, BoolArray] = {}

    def __len__(self) -> int:
        return len(self.scenes)

    def moved(self, s: int, cls: str, col: int, xmin: NDArray[np.float64], ymin: NDArray[np.float64]) -> "SceneBatch":
        """K variants of scene ``s``: in variant k the ``col``-th object of class ``cls`` has its lower-left
        corner at ``(xmin[k], ymin[k])``, every other object is where it is in scene ``s``.

        The variants' ``scenes`` are scene ``s`` itself: the same objects and
        ids (for explanations), not their moved positions.
        """
        k = len(xmin)
        out = SceneBatch.__new__(SceneBatch)
        out.scenes = [self.scenes[s]] * k
        out.tolerance = np.full(k, self.tolerance[s])
        out.blocks = {}
        for name, b in self.blocks.items():
            edges = np.repeat(np.stack(b.boxes)[:, s:s + 1, :], k, axis=1)        # (4, K, m)
            if name == cls:
                w, h = edges[2, 0, col] - edges[0, 0, col], edges[3, 0, col] - edges[1, 0, col]
                edges[0, :, col], edges[1, :, col] = xmin, ymin
                edges[2, :, col], edges[3, :, col] = xmin + w, ymin + h
            out.blocks[name] = ClassBlock(Boxes(*edges), np.repeat(b.valid[s:s + 1], k, axis=0),
                                          np.repeat(b.index[s:s + 1], k, axis=0))
        out._cache = {}
        return out

    @classmethod
    def arranged(cls, scene: Scene, edges: NDArray[np.float64]) -> "SceneBatch":
        """K arrangements of ``scene``'s objects: in arrangement k object i has the edges ``edges[:, k, i]``
        (xmin, ymin, xmax, ymax; ``edges`` is (4, K, n), the objects in scene order).

        As with :meth:`moved`, the arrangements' ``scenes`` are ``scene`` itself.
        """
        k = edges.shape[1]
        out = SceneBatch.__new__(SceneBatch)
        out.scenes = [scene] * k
        out.tolerance = np.full(k, scene.tolerance)
        out.blocks = {}
        columns: dict[str, list[int]] = {}
        for i, o in enumerate(scene.objects):
            columns.setdefault(o.cls, []).append(i)
        for name, idx in columns.items():
            index = np.broadcast_to(np.array(idx, dtype=np.int64), (k, len(idx))).copy()
            out.blocks[name] = ClassBlock(Boxes(*edges[:, :, idx]), np.ones((k, len(idx)), dtype=bool), index)
        out._cache = {}
        return out

    def block(self, cls: str) -> ClassBlock:
        """The block of a class; an empty block (width 0) if no scene has one."""
        b = self.blocks.get(cls)
        if b is None:
            S = len(self.scenes)
            z = np.zeros((S, 0))
            b = ClassBlock(Boxes(z, z, z, z), np.zeros((S, 0), bool), np.zeros((S, 0), np.int64))
        return b

    def literal(self, lit: Literal) -> BoolArray:
        """Per-object truth of a literal: ``(S, m_A)`` bool (padding is False)."""
        hit = self._cache.get(lit)
        if hit is not None:
            return hit
        pos = lit.positive
        base = self._cache.get(pos)
        if base is None:
            A, B = self.block(lit.related), self.block(lit.target)
            a = Boxes(*(e[:, :, None] for e in A.boxes))
            b = Boxes(*(e[:, None, :] for e in B.boxes))
            rel = PARCC_VECTOR[(pos.kind, pos.direction)](a, b, self.tolerance[:, None, None])
            mask = B.valid[:, None, :]
            if lit.related == lit.target:
                # b ≠ a: an object is never its own target.
                mask = mask & ~np.eye(A.width, dtype=bool)[None, :, :]
            if pos.kind == "DR":
                base = np.all(rel | ~mask, axis=2)
            else:
                base = np.any(rel & mask, axis=2)
            base &= A.valid
            self._cache[pos] = base
        if lit.negated:
            hit = ~base & self.block(lit.related).valid
            self._cache[lit] = hit
            return hit
        return base

    def clause_objects(self, c: Clause) -> dict[str, BoolArray]:
        """Per related class: ``(S, m)`` truth of the clause's group per object."""
        out: dict[str, BoolArray] = {}
        for cls, lits in c.groups().items():
            v = self.literal(lits[0])
            for l in lits[1:]:
                v = v | self.literal(l)
            out[cls] = v
        return out

    def clause(self, c: Clause) -> BoolArray:
        """``(S,)`` truth of a clause per scene."""
        result = np.zeros(len(self.scenes), dtype=bool)
        for cls, v in self.clause_objects(c).items():
            result |= np.all(v | ~self.block(cls).valid, axis=1)
        return result


#: A compiled formula: a batch of S scenes -> ``(S,)`` truth.
Compiled = Callable[["SceneBatch"], BoolArray]


@singledispatch
def _compile(f: object) -> Compiled:
    raise TypeError(f"not a PARCC formula: {f!r}")


@_compile.register
def _(f: Clause) -> Compiled:
    return lambda batch: batch.clause(f)


@_compile.register
def _(f: Spec) -> Compiled:
    def run(batch: SceneBatch) -> BoolArray:
        out = np.ones(len(batch), dtype=bool)
        for c in f.clauses:
            out &= batch.clause(c)
        return out

    return run


@_compile.register
def _(f: And) -> Compiled:
    parts = [_compile(a) for a in f.args]

    def run(batch: SceneBatch) -> BoolArray:
        out = np.ones(len(batch), dtype=bool)
        for p in parts:
            out &= p(batch)
        return out

    return run


@_compile.register
def _(f: Or) -> Compiled:
    parts = [_compile(a) for a in f.args]

    def run(batch: SceneBatch) -> BoolArray:
        out = np.zeros(len(batch), dtype=bool)
        for p in parts:
            out |= p(batch)
        return out

    return run


@_compile.register
def _(f: Not) -> Compiled:
    part = _compile(f.arg)
    return lambda batch: ~part(batch)


def compile_formula(f: FormulaLike) -> Compiled:
    """Compile once, apply to many batches: ``compile_formula(f)(batch) -> (S,) bool``."""
    return _compile(_coerce(f))


def evaluate(f: FormulaLike, scenes: SceneBatch | Sequence[Scene]) -> BoolArray:
    """``(S,)`` bool: which scenes satisfy ``f``."""
    batch = scenes if isinstance(scenes, SceneBatch) else SceneBatch(scenes)
    return compile_formula(f)(batch)


def explain_batch(f: FormulaLike, scenes: SceneBatch | Sequence[Scene]) -> list[list[tuple[Formula, tuple[str, ...]]]]:
    """Per scene, the same explanation as :func:`parcc.logic.semantics.violations`."""
    batch = scenes if isinstance(scenes, SceneBatch) else SceneBatch(scenes)
    g = _coerce(f)
    conjuncts: Sequence[Formula] = g.clauses if isinstance(g, Spec) else g.args if isinstance(g, And) else (g,)
    out: list[list[tuple[Formula, tuple[str, ...]]]] = [[] for _ in range(len(batch))]
    for c in conjuncts:
        if isinstance(c, Clause):
            per = batch.clause_objects(c)
            bad = {cls: batch.block(cls).valid & ~v for cls, v in per.items()}
            violated = np.ones(len(batch), dtype=bool)
            for b in bad.values():
                violated &= b.any(axis=1)
            for si in np.flatnonzero(violated):
                objs = batch.scenes[si].objects
                ids: list[str] = []
                for cls, b in bad.items():
                    idx = batch.block(cls).index[si][b[si]]
                    ids.extend(objs[i].id for i in sorted(idx))
                out[si].append((c, tuple(ids)))
        else:
            ok = _compile(c)(batch)
            for si in np.flatnonzero(~ok):
                out[si].append((c, ()))
    return out
