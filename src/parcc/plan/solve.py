"""Planning: arrangements that satisfy a specification, with CP-SAT (SPEC.md §7).

:func:`plan` places the movable objects of an inventory anew, keeping its
space and its fixed objects, so that a formula holds.  The model follows the
usual CP-SAT shape: data (grid, items) → variables → constraints → objective
→ solve → status → decode, and every decoded arrangement is checked again
with the reference evaluator :func:`parcc.holds`.

Statuses:

* ``feasible``: arrangements found; in hard mode they satisfy the formula;
* ``optimal``: soft mode, and the number of satisfied (clause, object)
  instances is proven the largest possible (or all are satisfied);
* ``infeasible``: no arrangement exists (on the grid); ``core`` names a small
  set of conjuncts that cannot hold together for this inventory;
* ``unknown``: nothing found within the time limit, and infeasibility was
  not proven either.

An infeasible or unknown plan is a result, not an exception.
"""

from __future__ import annotations

import math
import random as _random
import time
from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import Any, Iterable, Mapping, Sequence

from ortools.sat.python import cp_model

from ..arguments import flag, number, whole
from ..errors import PlanError, UsageError
from ..logic.ast import Formula, FormulaLike, _coerce
from ..logic.parser import parse
from ..logic.printer import to_line
from ..logic.semantics import holds, literal_holds, violations
from ..scene import Scene, validate_scene
from .core import find_core
from .diversity import add_distance, position, random_objective, scatter_objective
from .encode import Encoding, Lit
from .grid import Grid, check_resolution, derive_resolution
from .inventory import inventory_from_dict

__all__ = ["PlanResult", "PlanBug", "plan", "solve_placement", "STATUSES"]

STATUSES = ("feasible", "optimal", "infeasible", "unknown")

#: Deterministic time (CP-SAT's machine-independent clock) spent improving the
#: random objective of each arrangement once one is found.  A deterministic
#: limit, rather than a wall-clock one, keeps results reproducible.
IMPROVE_DETERMINISTIC_TIME = 0.25


class PlanBug(AssertionError):
    """A decoded arrangement that the evaluator disagrees with: a bug in the encoding."""


@dataclass(frozen=True)
class PlanResult:
    """What :func:`plan` (and :func:`parcc.plan.place`) found.

    ``scenes`` are the arrangements (empty unless ``ok``); ``core`` the
    conjuncts that cannot hold together (infeasible); ``violated`` the
    conjuncts the first arrangement violates, with their culprits (soft
    mode); ``completions`` the full scenes, remaining inventory included,
    that witness completability (place).
    """

    status: str
    scenes: list[Scene] = field(default_factory=list)
    core: tuple = ()
    violated: tuple[tuple[Any, tuple[str, ...]], ...] = ()
    message: str = ""
    resolution: float | None = None
    elapsed: float = 0.0
    satisfied: int | None = None
    instances: int | None = None
    core_minimal: bool = True
    completions: list[Scene] = field(default_factory=list)
    #: classes the specification names that no object of the inventory has (a misspelt class, or another
    #: inventory's): a rule about every object of such a class holds whatever is placed, and one that needs
    #: an object of it to touch cannot hold
    absent: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """True when arrangements were found."""
        return self.status in ("feasible", "optimal") and bool(self.scenes)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"status": self.status, "ok": self.ok, "message": self.message}
        d["scenes"] = [s.to_dict() for s in self.scenes]
        if self.status == "infeasible":
            d["core"] = [to_line(c) for c in self.core]
            d["core_minimal"] = self.core_minimal
        if self.satisfied is not None:
            d["satisfied"] = self.satisfied
            d["instances"] = self.instances
            d["violated"] = [{"clause": to_line(c), "objects": list(ids)} for c, ids in self.violated]
        if self.completions:
            d["completions"] = [s.to_dict() for s in self.completions]
        if self.absent:
            d["absent_classes"] = list(self.absent)
        d["resolution"] = self.resolution
        d["time"] = round(self.elapsed, 4)
        return d


# ------------------------------------------------------------------------------
# The public entry point


def plan(
    spec: FormulaLike | str,
    inventory: Scene | Mapping,
    *,
    count: int = 1,
    seed: int = 0,
    time_limit: float = 10.0,
    soft: bool = False,
    resolution: float | None = None,
    workers: int = 1,
    style: str = "extreme",
    effort: float | None = None,
) -> PlanResult:
    """Arrange the movable objects of ``inventory`` so that ``spec`` holds.

    ``spec`` is a formula (or its text); ``inventory`` a :class:`Scene` or its
    JSON (positions of movable objects are ignored and may be missing).
    ``count`` diverse arrangements are sought, reproducibly for a ``seed``;
    ``time_limit`` (seconds) bounds the whole call.  ``soft`` maximises the
    number of satisfied (clause, object) instances instead of requiring all.
    ``resolution`` overrides the derived grid step (see :mod:`parcc.plan.grid`).
    ``workers`` is the number of CP-SAT search threads; with one, results are
    reproducible.  ``style`` chooses how arrangements vary: ``"extreme"``
    maximises a random linear function (objects pushed to varied sides),
    ``"scatter"`` stays as close as it can to random target positions.
    ``effort`` bounds the search for a better arrangement once one is found,
    in CP-SAT's deterministic seconds (default ``IMPROVE_DETERMINISTIC_TIME``).
    """
    formula = as_formula(spec)
    if not isinstance(inventory, (Scene, Mapping)):
        raise UsageError(f"the inventory must be a Scene (or its JSON as a dict), got {type(inventory).__name__}"
                         + (" (one scene: the first of a list, or read a file with parcc.plan.load_inventory)"
                            if isinstance(inventory, (list, tuple, str)) else ""))
    if not isinstance(inventory, Scene):
        inventory = inventory_from_dict(inventory)
    movable = [i for i, o in enumerate(inventory.objects) if not o.fixed]
    result = solve_placement(formula, inventory, movable, count=count, seed=seed, time_limit=time_limit,
                             soft=soft, resolution=resolution, workers=workers, style=style,
                             effort=effort)
    return replace(result, absent=absent_classes(formula, inventory.objects))


def absent_classes(formula: Formula, objects: Iterable[Any]) -> tuple[str, ...]:
    """The classes ``formula`` names and no object has (PlanResult.absent)."""
    return tuple(sorted(formula.classes - {o.cls for o in objects}))


def _too_much_area(scene: Scene, movable: Sequence[int]) -> str | None:
    """Why the movable objects cannot fit, told by area alone (before a model is built): what they cover,
    each shrunk by the tolerance on every side (neighbours may overlap by that much), is more than the space,
    grown by the tolerance, leaves free of the objects that stay.  None when area cannot tell."""
    t = scene.tolerance
    moving = set(movable)
    need = sum(max(0.0, o.width - 2 * t) * max(0.0, o.height - 2 * t) for o in (scene.objects[i] for i in moving))
    sp = scene.space
    room = (sp.xmax - sp.xmin + 2 * t) * (sp.ymax - sp.ymin + 2 * t)
    if need <= room:
        return None
    staying = [o for i, o in enumerate(scene.objects) if i not in moving]
    if len(staying) <= 200:           # the union of what stays, by coordinate compression
        room -= _union_area(staying, sp)
    if need <= room:
        return None
    return (f"the objects do not fit in the space without overlapping, whatever the specification: the "
            f"{len(moving)} to place cover {need:g} square units, and the space leaves {room:g} free")


def _union_area(boxes: Sequence[Any], sp: Any) -> float:
    """The area of the union of ``boxes`` inside the space ``sp``."""
    if not boxes:
        return 0.0
    clip = [(max(o.xmin, sp.xmin), max(o.ymin, sp.ymin), min(o.xmax, sp.xmax), min(o.ymax, sp.ymax)) for o in boxes]
    clip = [b for b in clip if b[0] < b[2] and b[1] < b[3]]
    xs = sorted({v for b in clip for v in (b[0], b[2])})
    ys = sorted({v for b in clip for v in (b[1], b[3])})
    area = 0.0
    for x0, x1 in zip(xs, xs[1:], strict=False):
        for y0, y1 in zip(ys, ys[1:], strict=False):
            if any(b[0] <= x0 and x1 <= b[2] and b[1] <= y0 and y1 <= b[3] for b in clip):
                area += (x1 - x0) * (y1 - y0)
    return area


def as_formula(spec):
    """The formula AST of a specification given as text, a Spec or any formula (SPEC.md §4)."""
    if isinstance(spec, str):
        return parse(spec)
    return _coerce(spec)


def _check_args(count, time_limit, workers, seed=0, soft=False, effort=None) -> None:
    whole("count", count, least=1)
    number("the time limit (seconds)", time_limit, above=0)
    whole("workers", workers, least=1)
    whole("seed", seed)
    flag("soft", soft)
    if effort is not None and number("effort (deterministic seconds)", effort) < 0:
        raise UsageError(f"effort (deterministic seconds) must be at least 0, got {effort!r}")


# ------------------------------------------------------------------------------
# The solve loop, shared by plan() and place()


def solve_placement(
    formula: Formula,
    scene: Scene,
    movable: Sequence[int],
    *,
    count: int = 1,
    seed: int = 0,
    time_limit: float = 10.0,
    soft: bool = False,
    resolution: float | None = None,
    workers: int = 1,
    roles: Mapping[str, object] | None = None,
    style: str = "extreme",
    effort: float | None = None,
) -> PlanResult:
    """Place ``scene.objects[i]`` for ``i`` in ``movable``; all others stay."""
    _check_args(count, time_limit, workers, seed, soft, effort)
    if style not in ("extreme", "scatter"):
        raise PlanError(f"unknown arrangement style {style!r}: use 'extreme' or 'scatter'")
    start = time.monotonic()
    deadline = start + float(time_limit)

    # -- data: the grid and the items -------------------------------------------
    movable = sorted(set(movable))
    crowded = _too_much_area(scene, movable)
    if crowded:
        return PlanResult("infeasible", message=crowded, elapsed=time.monotonic() - start)
    r = derive_resolution(scene, movable) if resolution is None else check_resolution(scene, movable, resolution)
    grid = Grid(r)
    # -- variables and the geometric constraints (inside, no overlap): the Encoding
    enc = Encoding(scene, movable, grid, symmetry_groups=roles)
    base: dict[str, Any] = {"resolution": float(r)}
    if enc.unfit:
        o = enc.unfit[0]
        return PlanResult("infeasible", message=(
            f"object {o.id!r} ({o.width:g} x {o.height:g}) does not fit inside the space"
            + (f" on a grid of step {float(r):g}" if resolution is not None else "")),
            elapsed=time.monotonic() - start, **base)

    # -- constraints: the formula ---------------------------------------------
    instances: list[tuple[Any, str | None, Lit]] = []
    if soft:
        instances = enc.instances(formula)
        score = sum(l if not isinstance(l, bool) else int(l) for _, _, l in instances)
    else:
        enc.enforce(formula)

    rng = _random.Random(seed)
    n_cells = max(1, math.ceil(min(scene.space.width, scene.space.height) / float(r) / 20))
    want = max(1, len(enc.movable)) * n_cells  # the distance asked of each new arrangement
    totals: list[cp_model.IntVar] = []
    found: list[tuple[Scene, dict[str, tuple[int, int]]]] = []
    status = "unknown"
    note = ""
    best = None
    for k in range(count):
        if k > 0 and not enc.movable:
            note = "; nothing to move, so no further distinct arrangement exists"
            break
        # -- objective ---------------------------------------------------------
        if soft and k == 0:
            enc.model.maximize(score)
        else:
            if soft and k == 1 and not isinstance(score, int):
                enc.model.add(score >= best)  # later arrangements keep the best score
            if style == "scatter":
                enc.model.minimize(scatter_objective(enc, rng))
            else:
                enc.model.maximize(random_objective(enc, rng))
        if k > 0:
            totals.append(add_distance(enc, found[-1][1], 0))
        # -- solve -------------------------------------------------------------
        distance = want
        while True:
            for tot in totals:
                _set_lower_bound(enc.model, tot, distance)
            code, solver = _solve(enc.model, seed + 1009 * k, deadline, workers, improve=not (soft and k == 0),
                                  effort=effort)
            if code in (cp_model.OPTIMAL, cp_model.FEASIBLE) or k == 0 or distance == 1:
                break
            if code == cp_model.INFEASIBLE:
                distance = 1  # as far as possible was too far: just different
            else:
                break
        # -- status ------------------------------------------------------------
        if code == cp_model.MODEL_INVALID:
            raise PlanBug(f"CP-SAT rejected the model: {enc.model.validate()}")
        if code not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            if k == 0:
                status = "infeasible" if code == cp_model.INFEASIBLE else "unknown"
            elif code == cp_model.INFEASIBLE:
                note = f"; no further distinct arrangement exists after {k}"
            else:
                note = f"; only {k} of {count} arrangements found within the time limit"
            break
        # -- decode and check ----------------------------------------------------
        placed, corners = _decode(enc, solver)
        _recheck(formula, placed, enc, solver, instances, soft)
        found.append((placed, corners))
        if k == 0:
            if soft:
                best = int(round(solver.objective_value))
                status = "optimal" if code == cp_model.OPTIMAL else "feasible"
                if best == len(instances):
                    status = "optimal"
            else:
                status = "feasible"
        if time.monotonic() >= deadline and k + 1 < count:
            note = f"; only {k + 1} of {count} arrangements found within the time limit"
            break

    elapsed = time.monotonic() - start
    scenes = [s for s, _ in found]
    if status == "unknown":
        return PlanResult("unknown", message=(
            f"no arrangement found within the time limit of {time_limit:g} s; the problem is not known "
            "to be infeasible (try a longer time limit)"), elapsed=elapsed, **base)
    if status == "infeasible":
        if soft:
            return PlanResult("infeasible", message="the objects do not fit in the space without overlapping",
                              elapsed=elapsed, **base)
        core, minimal = find_core(formula, scene, movable, grid, deadline, seed, roles)
        elapsed = time.monotonic() - start
        if not core:
            msg = "the objects do not fit in the space without overlapping, whatever the specification"
        else:
            # proven on the grid: contacts between movable objects may need places between its steps
            msg = (f"no arrangement on the planner's grid (step {float(r):g}) satisfies the specification; " + (
                   f"these {len(core)} conjuncts cannot hold together" if len(core) > 1 else
                   "this conjunct cannot hold") + " there for this inventory"
                   + ("" if minimal else " (not minimised within the time limit)")
                   + f"; a finer --resolution (such as {float(r) / 2:g}) may find one")
        return PlanResult("infeasible", core=tuple(core), core_minimal=minimal, message=msg, elapsed=elapsed, **base)
    if soft:
        first = scenes[0]
        satisfied = sum(_instance_truth(c, oid, first) for c, oid, _ in instances)
        viol = tuple(violations(formula, first))
        msg = f"{len(scenes)} arrangement{'s' if len(scenes) != 1 else ''}; {satisfied} of {len(instances)} " \
              f"(clause, object) instances satisfied" + note
        return PlanResult(status, scenes, violated=viol, message=msg, elapsed=elapsed,
                          satisfied=satisfied, instances=len(instances), **base)
    msg = f"{len(scenes)} arrangement{'s' if len(scenes) != 1 else ''} satisfying the specification" + note
    return PlanResult(status, scenes, message=msg, elapsed=elapsed, **base)


def _set_lower_bound(model: cp_model.CpModel, var: cp_model.IntVar, lo: int) -> None:
    # Editing the domain in place lets one model serve every distance tried.
    dom = model.proto.variables[var.index].domain
    dom[0] = min(lo, dom[len(dom) - 1])


def _solve(model, seed: int, deadline: float, workers: int, *, improve: bool, effort: float | None = None):
    """One CP-SAT run; returns (status code, solver)."""
    remaining = deadline - time.monotonic()
    if remaining <= 0:
        return cp_model.UNKNOWN, None
    solver = cp_model.CpSolver()
    p = solver.parameters
    p.max_time_in_seconds = remaining
    p.random_seed = seed % (2**31 - 1)
    p.num_workers = workers
    _guard(p)
    if improve and effort == 0:
        # No improvement wanted: the first arrangement found (hints steer it).
        p.stop_after_first_solution = True
        improve = False
    elif improve:
        p.max_deterministic_time = IMPROVE_DETERMINISTIC_TIME if effort is None else effort
    code = solver.solve(model)
    if code == cp_model.UNKNOWN and improve and time.monotonic() < deadline:
        # Nothing found within the improvement budget: settle for the first arrangement.
        solver = cp_model.CpSolver()
        p = solver.parameters
        p.max_time_in_seconds = max(1e-3, deadline - time.monotonic())
        p.random_seed = seed % (2**31 - 1)
        p.num_workers = workers
        p.stop_after_first_solution = True
        _guard(p)
        code = solver.solve(model)
    return code, solver


def _guard(p) -> None:
    """CP-SAT parameters that keep clear of a solver defect: with probing in presolve (levels 1 and 2),
    OR-Tools 9.15 aborts the whole process on some placement models ("Infeasible solution! source:
    'main'", a failed internal check, not an exception; found on a generated benchmark case, with 1 and
    2 workers).  Without probing the same model solves to optimality."""
    p.cp_model_probing_level = 0


def _decode(enc: Encoding, solver) -> tuple[Scene, dict[str, tuple[int, int]]]:
    r = enc.grid.r
    corners = {}
    objects = list(enc.scene.objects)
    for it in enc.movable:
        gx, gy = (solver.value(v) for v in position(it))
        corners[it.box.id] = (gx, gy)
        o = it.box
        objects[it.index] = o.moved(float(r * gx + Fraction(o.width) / 2), float(r * gy + Fraction(o.height) / 2))
    return enc.scene.with_objects(objects), corners


def _instance_truth(c, oid: str | None, scene: Scene) -> bool:
    if oid is None:
        return holds(c, scene)
    a = scene.by_id(oid)
    return any(literal_holds(l, a, scene) for l in c.literals)


def _value(solver, l: Lit) -> bool:
    return l if isinstance(l, bool) else bool(solver.boolean_value(l))


def _recheck(formula, scene: Scene, enc: Encoding, solver, instances, soft: bool) -> None:
    """The evaluator must agree with the solver; if not, the encoding has a bug."""
    moving = {it.box.id for it in enc.movable}
    rep = validate_scene(scene)
    bad = [p for p in rep.overlaps if p[0] in moving or p[1] in moving]
    if bad:
        raise PlanBug(f"planned objects overlap: {bad[0][0]} and {bad[0][1]}")
    out = [o for o in rep.outside if o in moving]
    if out:
        raise PlanBug(f"planned object outside the space: {out[0]}")
    if soft:
        for c, oid, lit in instances:
            want = _value(solver, lit)
            if _instance_truth(c, oid, scene) != want:
                who = f" for object {oid!r}" if oid else ""
                raise PlanBug(f"solver says {to_line(c)!r}{who} is {want}, the evaluator disagrees")
        return
    for c, ids in violations(formula, scene):
        raise PlanBug(f"planned arrangement violates {to_line(c)!r} (objects: {', '.join(ids) or '-'})")
