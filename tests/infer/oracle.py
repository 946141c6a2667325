"""A plain, direct transcription of SPEC.md §6: the differential oracle for parcc.infer.

Nothing here is shared with the fast path: clauses are enumerated with
itertools, Algorithm 1 skips supersets of found clauses exactly as written,
satisfaction uses the reference evaluator scene by scene, and Algorithm 2
counts objects one by one.
"""

from __future__ import annotations

from itertools import combinations

from parcc.geometry import DIRECTIONS
from parcc.logic.ast import Clause, Literal
from parcc.logic.semantics import holds, literal_holds

GROUP = {
    "paper": lambda l: (l.related, l.kind),
    "strict": lambda l: (l.related, l.kind, l.target),
    "loose": lambda l: (l.related,),
    "free": lambda l: (),
}


def classes(demos):
    fixed = {o.cls for d in demos for o in d.objects if o.fixed}
    loose = {o.cls for d in demos for o in d.objects if not o.fixed}
    return sorted(loose - fixed), sorted(fixed | loose)


def template_clauses(movable, all_classes, template, n, negation):
    lits = [
        Literal(k, d, a, b, neg)
        for a in movable
        for k in ("DR", "EC")
        for b in all_classes
        for d in DIRECTIONS
        for neg in ((False, True) if negation else (False,))
    ]
    key = GROUP[template]
    for combo in combinations(lits, n):
        if len({key(l) for l in combo}) == 1:
            yield frozenset(combo)


def algorithm1(demos, template, N, negation):
    movable, all_classes = classes(demos)
    found: list[frozenset] = []
    for n in range(1, N + 1):
        for phi in template_clauses(movable, all_classes, template, n, negation):
            if any(f <= phi for f in found):
                continue
            c = Clause(tuple(phi))
            if all(holds(c, d) for d in demos):
                found.append(phi)
    return [Clause(tuple(f)) for f in found]


def object_reading(c: Clause, cls: str, a, scene) -> bool:
    return any(literal_holds(l, a, scene) for l in c.literals if l.related == cls)


def algorithm2(demos, null, candidates, p_cutoff=0.05, eps=0.01):
    kept = {}
    for c in candidates:
        groups = sorted({l.related for l in c.literals})
        f = {}
        for g in groups:
            objs = [(a, r) for r in null for a in r.objects if a.cls == g]
            f[g] = None if not objs else sum(object_reading(c, g, a, r) for a, r in objs) / len(objs)
        p = 1.0
        for d in demos:
            if len(groups) == 1:
                g = groups[0]
                n = sum(1 for a in d.objects if a.cls == g)
                prob = 1.0 if f[g] is None or n == 0 else max(eps, f[g]) ** n
            else:
                miss = 1.0
                for g in groups:
                    n = sum(1 for a in d.objects if a.cls == g)
                    pg = 1.0 if f[g] is None or n == 0 else max(eps, f[g]) ** n
                    miss *= 1 - pg
                prob = 1 - miss
            p *= prob
        if p < p_cutoff:
            kept[c] = p
    return kept
