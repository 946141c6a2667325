"""The reference evaluator: SPEC.md §3–4 written out directly, one scene at a time.

It is the definition the fast paths are tested against (``parcc.logic.vector``
for many scenes, ``parcc.infer`` for truth vectors).

* ``DR_d(a, B)``: ``DR_d(a, b)`` for every other b of class B (true if none);
* ``EC_d(a, B)``: ``EC_d(a, b)`` for some other b of class B (false if none);
* a negated literal is the negation of that per-object reading;
* a clause holds when, for some related class, every object of that class
  satisfies one of the clause's literals of that class (with no object of the
  class, the group holds vacuously);
* general formulas combine those truths at the scene level.

>>> from parcc import Scene, parse
>>> s = Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 9, "ymax": 9}, "objects": [
...     {"id": "o1", "class": "O", "x": 2, "y": 2, "width": 2, "height": 2},
...     {"id": "o2", "class": "O", "x": 2, "y": 4, "width": 2, "height": 2},
...     {"id": "c1", "class": "C", "x": 7, "y": 2, "width": 2, "height": 2}]})
>>> holds(parse("EC_N(O, O) | EC_S(O, O)"), s), holds(parse("EC_N(O, O)"), s)
(True, False)
>>> violations(parse("DR_E(C, O)\\nEC_N(O, O)"), s)
[(Clause(literals=(Literal(kind='EC', direction='N', related='O', target='O', negated=False),)), ('o1',))]
"""

from __future__ import annotations

from functools import singledispatch
from typing import Sequence

from ..geometry import PARCC_SCALAR
from ..scene import Box, Scene, judged
from .ast import And, Clause, Formula, FormulaLike, Literal, Not, Or, Spec, _coerce

__all__ = ["literal_holds", "clause_holds", "holds", "violations", "failing_objects"]


def literal_holds(lit: Literal, a: Box, scene: Scene) -> bool:
    """The per-object reading of a literal for object ``a`` (SPEC.md §3)."""
    rel = PARCC_SCALAR[(lit.kind, lit.direction)]
    t = scene.tolerance
    others = [b for b in scene.objects if b.cls == lit.target and b is not a]
    if lit.kind == "DR":
        value = all(rel(a, b, t) for b in others)
    else:
        value = any(rel(a, b, t) for b in others)
    return value != lit.negated


def failing_objects(c: Clause, scene: Scene) -> dict[str, tuple[str, ...]]:
    """Per related class, the ids of its objects that satisfy none of its literals."""
    out = {}
    for cls, lits in c.groups().items():
        out[cls] = tuple(
            a.id for a in scene.objects if a.cls == cls and not any(literal_holds(l, a, scene) for l in lits)
        )
    return out


def clause_holds(c: Clause, scene: Scene) -> bool:
    """A clause holds when some related-class group holds for all its objects."""
    return any(not bad for bad in failing_objects(c, scene).values())


@singledispatch
def _holds(f: object, scene: Scene) -> bool:
    raise TypeError(f"not a PARCC formula: {f!r}")


@_holds.register
def _(f: Clause, scene: Scene) -> bool:
    return clause_holds(f, scene)


@_holds.register
def _(f: Spec, scene: Scene) -> bool:
    return all(clause_holds(c, scene) for c in f.clauses)


@_holds.register
def _(f: And, scene: Scene) -> bool:
    return all(_holds(a, scene) for a in f.args)


@_holds.register
def _(f: Or, scene: Scene) -> bool:
    return any(_holds(a, scene) for a in f.args)


@_holds.register
def _(f: Not, scene: Scene) -> bool:
    return not _holds(f.arg, scene)


def holds(f: FormulaLike, scene: Scene) -> bool:
    """Does ``scene`` satisfy the formula ``f`` (a literal counts as a clause)?  Every object must be placed."""
    judged(scene, "the scene")
    return _holds(_coerce(f), scene)


def violations(f: FormulaLike, scene: Scene) -> list[tuple[Formula, tuple[str, ...]]]:
    """The explanation of SPEC.md §4: each violated conjunct and its culprits.

    For a clause, the culprits are the objects of its related classes that
    satisfy none of its literals.  A violated conjunct that is a general
    formula has no single culprit and lists none.
    """
    judged(scene, "the scene")
    g = _coerce(f)
    conjuncts: Sequence[Formula] = g.clauses if isinstance(g, Spec) else g.args if isinstance(g, And) else (g,)
    out: list[tuple[Formula, tuple[str, ...]]] = []
    for c in conjuncts:
        if isinstance(c, Clause):
            bad = failing_objects(c, scene)
            if all(bad.values()):
                out.append((c, tuple(i for ids in bad.values() for i in ids)))
        elif not _holds(c, scene):
            out.append((c, ()))
    return out
