"""Noise kinds: what goes wrong in real demonstrations.

Each kind is a function ``kind(demos, truth, seed) -> list[Scene]`` returning
new demonstrations (the input is not changed):

* :func:`move`: one object of one demonstration moved to a random free spot
  where it breaks a true rule (:func:`parcc.fidelity.measure.corrupt`);
* :func:`missing`: one movable object left out of one demonstration;
* :func:`extra`: one more object of a class already there, put down at a random
  free spot (on the table, wherever it happens to land);
* :func:`two`: two demonstrations each corrupted as by :func:`move`.
"""

from __future__ import annotations

import random as _random
from collections.abc import Callable, Sequence

from ..geometry import O
from ..scene import Scene
from .measure import corrupt

__all__ = ["NOISE", "extra", "missing", "move", "two"]


def move(demos: Sequence[Scene], truth, seed: int) -> list[Scene]:
    """One object of one demonstration moved to a random free spot where it breaks a true rule."""
    return corrupt(demos, truth, seed)


def missing(demos: Sequence[Scene], truth, seed: int) -> list[Scene]:
    """One movable object left out of one demonstration (one that has two or more)."""
    rng = _random.Random(seed)
    demos = list(demos)
    ks = [k for k, d in enumerate(demos) if sum(not o.fixed for o in d.objects) >= 2]
    if not ks:
        return demos
    k = rng.choice(ks)
    d = demos[k]
    j = rng.choice([i for i, o in enumerate(d.objects) if not o.fixed])
    demos[k] = d.with_objects(o for i, o in enumerate(d.objects) if i != j)
    return demos


def extra(demos: Sequence[Scene], truth, seed: int) -> list[Scene]:
    """One more object of a class already in the demonstration, at a random free spot in the space."""
    rng = _random.Random(seed)
    demos = list(demos)
    k = rng.randrange(len(demos))
    d = demos[k]
    like = rng.choice([o for o in d.objects if not o.fixed])
    sp = d.space
    ids = {o.id for o in d.objects}
    new_id = next(f"{like.cls}_extra{i}" for i in range(len(ids) + 1) if f"{like.cls}_extra{i}" not in ids)
    for _ in range(10000):
        x = round(rng.uniform(sp.xmin + like.width / 2, sp.xmax - like.width / 2) * 2) / 2
        y = round(rng.uniform(sp.ymin + like.height / 2, sp.ymax - like.height / 2) * 2) / 2
        o = like.moved(x, y)
        o = type(o)(new_id, o.cls, o.x, o.y, o.width, o.height)
        if o.xmin < sp.xmin or o.xmax > sp.xmax or o.ymin < sp.ymin or o.ymax > sp.ymax:
            continue
        if any(O(o, b, d.tolerance) for b in d.objects):
            continue
        demos[k] = d.with_objects([*d.objects, o])
        return demos
    raise RuntimeError("no free spot for an extra object")


def two(demos: Sequence[Scene], truth, seed: int) -> list[Scene]:
    """Two demonstrations each with one object moved where it breaks a true rule."""
    first = corrupt(demos, truth, seed)
    k = next(i for i, (a, b) in enumerate(zip(demos, first, strict=True)) if a is not b)
    rest = [d for i, d in enumerate(first) if i != k]
    others = corrupt(rest, truth, seed + 1)
    others.insert(k, first[k])
    return others


NOISE: dict[str, Callable[[Sequence[Scene], object, int], list[Scene]]] = {
    "move": move, "missing": missing, "extra": extra, "two": two,
}
