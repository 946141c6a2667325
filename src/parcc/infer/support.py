"""Rules with exceptions (``--support S``): clauses that hold on at least a share S of the demonstrations.

A rule that holds on 450 of 458 pages is a rule to its users.  The paper's
Algorithm 1 keeps only clauses that every demonstration satisfies; this pass,
run after it, enumerates the template's clauses (up to the maximum length)
and keeps those that

* hold on at least ``S`` of the demonstrations that have the clause's class
  (a demonstration without it satisfies the clause vacuously and is not
  counted), but not on all of them;
* are minimal: no clause made of some of its literals reaches ``S`` (or holds
  everywhere) too;
* pass the paper's test (Algorithm 2) on the demonstrations that hold them:
  ``p = max(ε, f) ** n`` for the ``n`` objects of the class in those
  demonstrations and the share ``f`` of null objects that satisfy the clause,
  with ``p`` below the cut-off divided by the number ``K`` of clauses that
  reached the share (Bonferroni): this pass tests many more clauses than
  Algorithm 1 lets through, and each has more ways to be a coincidence.

Each is reported with its share and the demonstrations that break it (index
and file name), so that a user can audit them.  The truth of every literal
for every object comes from :class:`parcc.infer.truth.ObjectTruth`, the
vectorised evaluator the methods share; a clause's per-demonstration truth is
one ``logical_or.reduceat`` over its objects.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence
from dataclasses import replace
from itertools import combinations

import numpy as np

from ..logic.ast import Clause, Literal
from ..scene import Scene
from .paper import score_clauses
from .result import ScoredClause
from .truth import ObjectTruth

__all__ = ["support_rules", "scene_name"]

#: Clauses judged at once (columns of one boolean matrix).
CHUNK = 4096


def scene_name(demos: Sequence[Scene], i: int) -> str | None:
    """A demonstration's file name from its ``meta`` (importers keep it), else None."""
    meta = demos[i].meta or {}
    name = meta.get("file_name")
    return name if isinstance(name, str) else None


def support_rules(
    demos: Sequence[Scene],
    truth: ObjectTruth,
    null: ObjectTruth,
    groups: dict[Hashable, list[Literal]],
    max_length: int,
    support: float,
    *,
    found: set[Clause],
    p_cutoff: float,
    epsilon: float,
) -> list[ScoredClause]:
    """The clauses with exceptions that reach ``support`` (see the module docstring), scored."""
    rows: list[tuple[Clause, int, int, int, int, tuple[int, ...]]] = []
    for lits in groups.values():
        per: dict[str, list[Literal]] = {}
        for l in lits:
            per.setdefault(l.related, []).append(l)
        for cls, ls in per.items():
            rows += _class_rules(truth, cls, ls, max_length, support)
    rows = [r for r in rows if r[0] not in found]
    if not rows:
        return []
    base = score_clauses([r[0] for r in rows], truth, null, p_cutoff=p_cutoff, epsilon=epsilon)
    cutoff = p_cutoff / len(rows)
    out = []
    for sc, (_, sat, bad, n_hold, holding, broken) in zip(base, rows, strict=True):
        p = 1.0 if sc.f is None else max(epsilon, sc.f) ** n_hold
        with_class = holding + len(broken)
        out.append(replace(
            sc, p=p, kept=p < cutoff, support=sat, violating=bad, broken_demos=len(broken),
            scene_share=holding / with_class,
            broken_in=tuple((i, scene_name(demos, i)) for i in broken),
        ))
    return out


def _class_rules(truth: ObjectTruth, cls: str, lits: list[Literal], max_length: int,
                 support: float) -> list[tuple[Clause, int, int, int, int, tuple[int, ...]]]:
    """(clause, objects satisfying, objects breaking, objects in holding scenes, holding scenes, broken scenes)."""
    valid, scene_of = truth.objects(cls)
    if scene_of.size == 0:
        return []
    scenes, starts = np.unique(scene_of, return_index=True)
    with_class = len(scenes)
    allowed = math.floor((1 - support) * with_class + 1e-9)
    if allowed < 1:
        return []
    per_scene = np.diff(np.append(starts, scene_of.size))      # objects of the class in each such scene
    m = truth.matrix(lits).T                                    # (n objects, literals)
    covering: set[tuple[int, ...]] = set()                      # literal sets that hold everywhere or reach S
    out = []
    for length in range(1, min(max_length, len(lits)) + 1):
        combos = [c for c in combinations(range(len(lits)), length)
                  if not any(sub in covering for r in range(1, length) for sub in combinations(c, r))]
        for lo in range(0, len(combos), CHUNK):
            chunk = combos[lo:lo + CHUNK]
            sat = np.zeros((m.shape[0], len(chunk)), dtype=bool)
            for k in range(length):
                sat |= m[:, [c[k] for c in chunk]]
            broken = np.logical_or.reduceat(~sat, starts, axis=0)   # (scenes with the class, clauses)
            n_broken = broken.sum(axis=0)
            for j in np.flatnonzero(n_broken <= allowed):
                covering.add(chunk[j])
                if n_broken[j] == 0:
                    continue                    # holds everywhere: Algorithm 1's, not an exception
                bad_scenes = broken[:, j]
                n_sat = int(sat[:, j].sum())
                out.append((
                    Clause(tuple(lits[k] for k in chunk[j])), n_sat, int(m.shape[0] - n_sat),
                    int(per_scene[~bad_scenes].sum()), int(with_class - n_broken[j]),
                    tuple(int(s) for s in scenes[bad_scenes]),
                ))
    return out
