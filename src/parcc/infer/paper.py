"""The paper's method (``--method paper``): Algorithm 1, SampleRandDemo, Algorithm 2.

SPEC.md §6, exactly.  For a clause φ with related class C, f is the fraction
of class-C objects in the non-specification scenes ℛ whose per-object reading
of φ holds; ``P(D → φ | ℛ) = max(ε, f) ** |O_D^C|`` and ``p_φ`` is the
product over the demonstrations.  φ is kept when ``p_φ < p_c``.  A clause
with several related classes gets one fraction per group and
``P(D → φ | ℛ) = 1 - ∏_g (1 - max(ε, f_g) ** |O_D^{C_g}|)``.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import InferenceError
from ..logic.ast import Clause
from ..scene import Box, Scene
from .result import ScoredClause
from .truth import ObjectTruth

__all__ = ["sample_rand_demos", "score_clauses"]


def sample_rand_demos(demos: Sequence[Scene], k: int, seed: int = 0) -> list[Scene]:
    """SampleRandDemo, k times: copy a random demonstration, move every non-fixed object.

    Each non-fixed object gets a centre uniform over the positions that keep
    its box inside the space; fixed objects stay.  Overlaps are allowed.
    """
    if k < 0:
        raise InferenceError(f"the number of random scenes must not be negative, got {k}")
    rng = np.random.default_rng(seed)
    layouts = [_layout(d, i) for i, d in enumerate(demos)]
    out = []
    for _ in range(k):
        i = int(rng.integers(len(demos)))
        d, (movable, lo_x, hi_x, lo_y, hi_y) = demos[i], layouts[i]
        xs = rng.uniform(lo_x, hi_x)
        ys = rng.uniform(lo_y, hi_y)
        objs = list(d.objects)
        for j, x, y in zip(movable, xs.tolist(), ys.tolist(), strict=True):
            o = objs[j]
            objs[j] = Box(o.id, o.cls, x, y, o.width, o.height, False, o.meta)
        out.append(d.with_objects(objs))
    return out


def _layout(d: Scene, index: int):
    """Indices of the movable objects and the ranges their centres may take (``index``: d's, to name it)."""
    sp = d.space
    movable = [j for j, o in enumerate(d.objects) if not o.fixed]
    for j in movable:
        o = d.objects[j]
        if o.width > sp.width or o.height > sp.height:
            raise InferenceError(
                f"demonstration {index}, object {o.id!r} ({o.width} x {o.height}) does not fit in the space "
                f"({sp.width} x {sp.height}), so no random scene can hold it", source="demos")
    w = np.array([d.objects[j].width for j in movable], dtype=float)
    h = np.array([d.objects[j].height for j in movable], dtype=float)
    return movable, sp.xmin + w / 2, sp.xmax - w / 2, sp.ymin + h / 2, sp.ymax - h / 2


def _fractions(null: ObjectTruth, clause_groups: dict[str, list]) -> dict[str, tuple[float | None, int]]:
    out: dict[str, tuple[float | None, int]] = {}
    for cls, lits in clause_groups.items():
        n = null.count(cls)
        if n == 0:
            out[cls] = (None, 0)
            continue
        v = null.vector(lits[0])
        for l in lits[1:]:
            v = v | null.vector(l)
        out[cls] = (float(np.count_nonzero(v)) / n, n)
    return out


def score_clauses(
    candidates: Sequence[Clause],
    demos: ObjectTruth,
    null: ObjectTruth,
    *,
    p_cutoff: float,
    epsilon: float,
) -> list[ScoredClause]:
    """Algorithm 2: p and f for every candidate; ``kept`` when ``p < p_cutoff``."""
    out = []
    for c in candidates:
        groups = {cls: list(lits) for cls, lits in c.groups().items()}
        fr = _fractions(null, groups)
        counts = {cls: demos.per_scene_count(cls) for cls in groups}
        if len(groups) == 1:
            (cls,) = groups
            f, tested = fr[cls]
            if f is None:
                p = 1.0
            else:
                base = max(epsilon, f)
                p = 1.0
                for n_d in counts[cls]:
                    if n_d:
                        p *= base ** int(n_d)
            out.append(ScoredClause(c, p, f, int(counts[cls].sum()), tested, p < p_cutoff, (f,)))
            continue
        p = 1.0
        for d in range(demos.n_scenes):
            miss = 1.0
            for cls in groups:
                f, _ = fr[cls]
                n_d = int(counts[cls][d])
                if f is None or n_d == 0:
                    # "that factor is 1": a group that cannot be tested explains the scene.
                    prob_g = 1.0
                else:
                    prob_g = max(epsilon, f) ** n_d
                miss *= 1.0 - prob_g
            p *= 1.0 - miss
        out.append(
            ScoredClause(
                c,
                p,
                None,
                int(sum(int(v.sum()) for v in counts.values())),
                int(sum(t for _, t in fr.values())),
                p < p_cutoff,
                tuple(f for f, _ in fr.values()),
            )
        )
    return out
