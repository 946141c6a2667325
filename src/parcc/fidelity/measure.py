"""Fidelity: did inference recover what was meant?  (``shared/data/bench/README.md``)

Counting matching clauses says little (``DR_E(G, R)`` is ``DR_W(R, G)``), so
fidelity is measured by meaning, with the planner, over a fixed list of fresh
inventories (2 to 4 objects of each movable class, with the case's sizes, and
the fixed objects of the demonstrations):

* **intent**: plan one arrangement from the *inferred* specification for each
  inventory; the share of them that satisfy the true specification.  An
  inventory whose inferred specification cannot be satisfied counts as a miss.
* **acceptance**: plan one arrangement from the *true* specification for each
  inventory; the share of them that the inferred specification accepts.
* **sparse intent**: intent on inventories where some movable classes are
  absent (each class absent with chance 1/3, at least one present;
  ``make_inventories(..., sparse=True)``), among those the true
  specification can be arranged on.  A rule left out because, on the
  demonstrations' inventories, other rules implied it shows up here.

Each inventory is planned with its own seed, so the arrangements differ.
"""

from __future__ import annotations

import random as _random
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ..geometry import O
from ..logic.printer import to_text
from ..logic.semantics import holds
from ..plan import plan
from ..scene import Box, Scene

__all__ = ["Fidelity", "corrupt", "fidelity", "make_demonstrations", "make_inventories"]


@dataclass(frozen=True)
class Fidelity:
    intent: float
    acceptance: float
    n: int
    unplannable: int  # inventories for which the inferred specification had no arrangement
    sparse_intent: float | None = None  # intent on the sparse inventories, when they were given
    sparse_n: int = 0


#: The chance that a class is left out of a sparse inventory (shared/data/bench/README.md).
SPARSE_ABSENT = 1 / 3


def make_inventories(
    template: Scene, sizes: Mapping[str, Sequence[float]], n: int, seed: int,
    counts: tuple[int, int] | Mapping[str, tuple[int, int]] = (2, 4),
    *, sparse: bool = False,
) -> list[Scene]:
    """``n`` inventories: the fixed objects of ``template`` and 2–4 objects per class.

    ``counts`` is the range of the number of objects per class, one for all
    classes or one per class (a mapping).

    With ``sparse``, each class is absent from an inventory with chance 1/3
    (drawn again until at least one class is present); the present classes
    get their usual counts.  The same ``seed`` gives the same inventories.

    >>> from parcc import Scene, Space
    >>> inv = make_inventories(Scene(Space(0, 0, 9, 9), ()), {"A": (1, 1), "B": (2, 1)}, 20, seed=3, sparse=True)
    >>> all(inv_.objects for inv_ in inv), any(len(set(i.classes)) == 1 for i in inv)
    (True, True)
    """
    rng = _random.Random(seed)
    fixed = [o for o in template.objects if o.fixed]
    out = []
    for _ in range(n):
        objs = list(fixed)
        present = sorted(sizes)
        if sparse and present:
            while True:
                keep = [c for c in present if rng.random() >= SPARSE_ABSENT]
                if keep:
                    break
            present = keep
        for cls in present:
            w, h = sizes[cls]
            lo, hi = counts[cls] if isinstance(counts, Mapping) else counts
            for i in range(rng.randint(lo, hi)):
                objs.append(Box(f"{cls}{i}", cls, float("nan"), float("nan"), float(w), float(h)))
        out.append(template.with_objects(objs))
    return out


def _plan_one(spec, inventory: Scene, seed: int, time_limit: float, style: str = "extreme",
              effort: float | None = None) -> Scene | None:
    r = plan(spec, inventory, count=1, seed=seed, time_limit=time_limit, style=style, effort=effort)
    return r.scenes[0] if r.ok and r.scenes else None


def make_demonstrations(spec, inventories: Sequence[Scene], seed: int, time_limit: float = 10.0,
                        style: str = "scatter") -> list[Scene]:
    """One planned arrangement per inventory (diverse by seed): demonstrations of ``spec``.

    ``scatter`` (the default) keeps objects near random targets, as a person
    placing things at will within the rules might.
    """
    out = []
    for i, inv in enumerate(inventories):
        s = _plan_one(spec, inv, seed * 1000 + i, time_limit, style)
        if s is None:
            raise RuntimeError(f"the specification has no arrangement for inventory {i}")
        out.append(s)
    return out


def fidelity(inferred, truth, inventories: Sequence[Scene], seed: int = 0, time_limit: float = 10.0,
             truth_plans: Sequence[Scene | None] | None = None, sparse: Sequence[Scene] | None = None,
             cache: dict | None = None, effort: float | None = None) -> Fidelity:
    """Intent and acceptance of ``inferred`` against ``truth`` over the inventories.

    ``truth_plans`` (one arrangement of the true specification per inventory)
    may be given to share them between methods.  ``sparse`` inventories
    (:func:`make_inventories` with ``sparse=True``) add the sparse intent.
    ``cache`` (a dict kept by the caller for one set of inventories) shares
    the arrangements planned from one inferred specification between methods
    that inferred the same one: planning is deterministic, so this changes
    no number, only the time.  ``effort`` is the planner's improvement budget
    for each arrangement (:func:`parcc.plan.plan`; its default when None).
    """
    if truth_plans is None:
        truth_plans = [_plan_one(truth, inv, seed * 7919 + i, time_limit, effort=effort)
                       for i, inv in enumerate(inventories)]
    planned = _planned(inferred, inventories, seed * 7919, time_limit, cache, "full", effort)
    hits = sum(s is not None and holds(truth, s) for s in planned)
    unplannable = sum(s is None for s in planned)
    accepted = sum(t is not None and holds(inferred, t) for t in truth_plans)
    n = len(inventories)
    n_truth = sum(t is not None for t in truth_plans)
    sparse_intent = None
    if sparse is not None:
        # Only inventories that the truth can be arranged on count: without bolts, "every
        # nut rests on a bolt" cannot hold, so no learned rule could do what was meant.
        able = _planned(truth, sparse, seed * 7919 + 104729, time_limit, cache, "sparse-truth", effort)
        sp = _planned(inferred, sparse, seed * 7919 + 104729, time_limit, cache, "sparse", effort)
        judged = [s for s, t in zip(sp, able, strict=True) if t is not None]
        sparse_intent = sum(s is not None and holds(truth, s) for s in judged) / len(judged) if judged else 1.0
    return Fidelity(hits / n if n else 1.0, accepted / n_truth if n_truth else 1.0, n, unplannable,
                    sparse_intent, len(sparse or ()))


def _planned(spec, inventories: Sequence[Scene], seed: int, time_limit: float, cache: dict | None,
             kind: str, effort: float | None = None) -> list[Scene | None]:
    """One arrangement of ``spec`` per inventory (None where none was found), through ``cache``."""
    def plan_all():
        return [_plan_one(spec, inv, seed + i, time_limit, effort=effort) for i, inv in enumerate(inventories)]

    if cache is None:
        return plan_all()
    key = (to_text(spec), kind, seed, time_limit, effort)
    if key in cache:
        return cache[key]
    out = plan_all()
    cache[key] = out
    return out


def corrupt(demos: Sequence[Scene], truth, seed: int) -> list[Scene]:
    """Move one object of one demonstration to a random free spot where it breaks a true rule.

    Tries random objects and spots (inside the space, overlapping nothing)
    until the demonstration no longer satisfies ``truth``.
    """
    rng = _random.Random(seed)
    demos = list(demos)
    for _ in range(10000):
        k = rng.randrange(len(demos))
        d = demos[k]
        movable = [i for i, o in enumerate(d.objects) if not o.fixed]
        if not movable:
            continue
        j = rng.choice(movable)
        o = d.objects[j]
        sp = d.space
        x = rng.uniform(sp.xmin + o.width / 2, sp.xmax - o.width / 2)
        y = rng.uniform(sp.ymin + o.height / 2, sp.ymax - o.height / 2)
        moved = o.moved(round(x * 2) / 2, round(y * 2) / 2)
        if moved.xmin < sp.xmin or moved.xmax > sp.xmax or moved.ymin < sp.ymin or moved.ymax > sp.ymax:
            continue
        if any(O(moved, b, d.tolerance) for i, b in enumerate(d.objects) if i != j):
            continue
        objs = list(d.objects)
        objs[j] = moved
        new = d.with_objects(objs)
        if not holds(truth, new):
            demos[k] = new
            return demos
    raise RuntimeError("could not find a corrupting move")
