"""Incremental placement: put new objects into a scene without moving the others.

This is the robot's step-by-step use.  The objects already in the scene stay
exactly where they are (they are fixed for this problem); the new objects
get positions such that the specification holds, or, when the rest of the
inventory (``remaining``) is given, such that it can still be completed by
placing those too.  The completion found is returned as a witness; it is not
a commitment to where the remaining objects will go.
"""

from __future__ import annotations

import math
from typing import Iterable, Sequence

from ..errors import UsageError
from ..logic.ast import Formula, FormulaLike
from ..logic.printer import to_line
from ..logic.semantics import violations
from ..scene import Box, Scene
from .inventory import parse_object_arg
from .solve import PlanResult, absent_classes, as_formula, solve_placement

__all__ = ["place"]


def _fresh(cls: str, taken: set[str], counters: dict[str, int]) -> str:
    k = counters.get(cls, 0)
    while f"{cls}{k}" in taken:
        k += 1
    taken.add(f"{cls}{k}")
    counters[cls] = k + 1
    return f"{cls}{k}"


def _as_boxes(items, taken: set[str], what: str) -> list[Box]:
    if items is None:
        return []
    if isinstance(items, Scene):
        items = [o for o in items.objects if not o.fixed]
    out = []
    counters: dict[str, int] = {}
    for it in items:
        if isinstance(it, str):
            out.append(parse_object_arg(it, taken, counters))
            continue
        if isinstance(it, Box):
            oid = it.id if it.id not in taken else _fresh(it.cls, taken, counters)
            taken.add(oid)
            out.append(Box(oid, it.cls, math.nan, math.nan, it.width, it.height, False, it.meta))
            continue
        if isinstance(it, (tuple, list)) and len(it) == 3:
            cls, w, h = it
            if not isinstance(cls, str) or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                   and 0 < v < math.inf for v in (w, h)):
                raise UsageError(f"{what}: expected (class, width, height), got {it!r}")
            out.append(Box(_fresh(cls, taken, counters), cls, math.nan, math.nan, float(w), float(h)))
            continue
        raise UsageError(f"{what}: expected a Box, 'CLASS:WxH' or (class, width, height), got {it!r}")
    return out


def place(
    spec: FormulaLike | str,
    scene: Scene,
    new_objects: Iterable,
    remaining: Scene | Sequence | None = None,
    *,
    count: int = 1,
    seed: int = 0,
    time_limit: float = 10.0,
    resolution: float | None = None,
    workers: int = 1,
) -> PlanResult:
    """Positions for ``new_objects`` in ``scene``, the scene's objects staying put.

    ``new_objects``: boxes (positions ignored), ``"CLASS:WxH"`` strings or
    ``(class, width, height)`` tuples.  ``remaining``: objects still to come
    (an inventory scene or the same kinds of items); with them, the
    specification need only remain completable.  ``result.scenes`` hold the
    scene with the new objects; ``result.completions`` the scenes with the
    remaining objects as well.
    """
    formula = as_formula(spec)
    if not isinstance(scene, Scene):
        raise UsageError(f"scene must be a Scene, got {type(scene).__name__}"
                         + (" (read a file with parcc.load_scenes)" if isinstance(scene, str) else ""))
    taken = {o.id for o in scene.objects}
    new = _as_boxes(new_objects, taken, "new object")
    if not new:
        raise UsageError("place needs at least one new object")
    later = _as_boxes(remaining, taken, "remaining object")
    absent = absent_classes(formula, (*scene.objects, *new, *later))
    settled = _already_broken(formula, scene, {o.cls for o in (*new, *later)})
    if settled:
        return PlanResult("infeasible", core=tuple(c for c, _ in settled), core_minimal=False, absent=absent,
                          message=f"cannot place {_ids(new)}: the scene's own objects already break "
                                  + "; ".join(f"{to_line(c)} ({', '.join(ids) or 'the scene'})"
                                              for c, ids in settled)
                                  + ", which no new object can change (no object of "
                                  + ("their classes" if len(settled) > 1 else "its classes") + " is to be placed)")
    n = len(scene.objects)
    full = scene.with_objects(list(scene.objects) + new + later)
    movable = list(range(n, n + len(new) + len(later)))
    # New and remaining objects play different parts, so they are not swapped
    # by symmetry breaking.
    roles = {o.id: "later" for o in later}
    res = solve_placement(formula, full, movable, count=count, seed=seed, time_limit=time_limit,
                          resolution=resolution, workers=workers, roles=roles)
    if not res.ok:
        what = "completed with the remaining objects" if later else "satisfied"
        msg = f"cannot place {_ids(new)}: " + (
            f"the specification cannot be {what}; {res.message}" if res.status == "infeasible" and res.core
            else res.message)
        return PlanResult(res.status, core=res.core, core_minimal=res.core_minimal, message=msg,
                          resolution=res.resolution, elapsed=res.elapsed, absent=absent)
    keep = n + len(new)
    scenes = [s.with_objects(s.objects[:keep]) for s in res.scenes]
    if isinstance(remaining, Scene) and (remaining.space != scene.space or _fixed(remaining) != _fixed(scene)):
        later_note = "; the inventory's own space and fixed objects are not used (the scene's are)"
    else:
        later_note = ""
    msg = f"placed {_ids(new)}" + (
        f"; the specification can still be completed with {len(later)} more object{'s' if len(later) != 1 else ''}"
        if later else "; the specification holds") + later_note
    if len(scenes) < count:
        grid = f" on the planner's grid (step {res.resolution:g}; a finer --resolution has more places)" \
            if res.resolution is not None else ""
        msg += f"; only {len(scenes)} distinct placement{'s' if len(scenes) != 1 else ''} found{grid}"
    return PlanResult(res.status, scenes, message=msg, resolution=res.resolution, elapsed=res.elapsed,
                      completions=list(res.scenes) if later else [], absent=absent)


def _already_broken(formula: Formula, scene: Scene, placing: set[str]) -> list[tuple[Formula, tuple[str, ...]]]:
    """The conjuncts that the scene's own objects break and that mention no class of an object to be placed:
    no placement can change their truth (a conjunct's truth depends on the objects of its classes alone)."""
    return [(c, ids) for c, ids in violations(formula, scene) if not (c.classes & placing)]


def _fixed(scene: Scene) -> list[tuple]:
    return sorted((o.cls, o.xmin, o.ymin, o.xmax, o.ymax) for o in scene.objects if o.fixed)


def _ids(boxes: Sequence[Box]) -> str:
    """The new objects' ids, or for many of them their number and the first and last."""
    if len(boxes) <= 12:
        return ", ".join(o.id for o in boxes)
    return f"{len(boxes)} new objects ({boxes[0].id}, {boxes[1].id}, … {boxes[-1].id})"
