"""The shortened view: leave out a clause only when the rest implies it for every inventory within a bound.

A learned specification is used on inventories other than the demonstrations'
(SPEC.md §8), so a clause may be left out of the *view* only when the other
clauses imply it on all of them.  The bound (:class:`Bound`) is:

* every movable class with 0 up to (the most objects of it in one
  demonstration + 1) objects, each of a size the class was seen with;
* the fixed objects as in one of the demonstrations (each distinct layout);
* any positions, overlaps included (SPEC.md §1 allows them): centres anywhere
  in the space widened on each side by the total extent of the movable
  objects, on a grid fine enough to realise every arrangement of exact
  coincidences (see below).

Two cheap tests come first, true for every scene:

* φ contains another clause of Φ (a superset of literals): implied;
* φ is the converse of a unit DR clause in Φ (``DR_E(A, B)`` and
  ``DR_W(B, A)`` say the same): implied.

Then a breaking scene is looked for without the solver: a demonstration
with one object moved (:mod:`parcc.infer.witness`).  Such a scene is in the
bound, so finding one keeps φ as the solver would.

The rest is a proof with CP-SAT (:class:`Prover`, one model per fixed layout
and set of classes, every clause behind a switch): every object of the bound
is *optional* (a presence boolean), the rest Φ' is enforced and φ is required
false (at the scene level: some present object of its class satisfies none
of its literals).  Infeasible is a proof that Φ' implies φ within the bound;
a solution, or a solver limit reached, keeps φ.  The limits are in
deterministic solver time and in a number of solves, so the result does not
depend on the machine.

Why the grid is enough: every relation compares differences of lower edges
with sums of extents and fixed edges (``parcc.plan.encode.RELATION_BOUNDS``).
With all of those on a grid of step r, such a system of difference
constraints, strict ones included, that has a real solution has one on the
grid of step r / (n + 1) for n movable objects (shortest paths in its
constraint graph, with each strict bound tightened by a 1 / (n + 1) step).
The tolerance only absorbs rounding: arrangements that are coincidences up to
the tolerance but not exactly are not searched.  Where an edge is not on a
small-denominator grid (MAX_DENOMINATOR), or where the bound holds more
than :data:`MAX_OPTIONAL` optional objects (detector data: every box a size
of its own), no semantic proof is attempted and the bound says why.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from fractions import Fraction

from ortools.sat.python import cp_model

from ..geometry import OPPOSITE
from ..logic.ast import Clause, Literal, Spec
from ..plan.encode import Encoding, Lit
from ..plan.grid import Grid, as_fraction, gcd_of
from ..scene import Box, Scene
from .progress import checkpoint
from .witness import Witnesses

__all__ = ["Bound", "Prover", "Provers", "Shortened", "bound_of", "can_break", "shorten", "MAX_OPTIONAL", "TOTAL_TIME"]

#: Most optional objects one proof may hold; beyond it a model would take minutes and gigabytes per clause.
MAX_OPTIONAL = 200
#: Deterministic solver seconds for all the proofs of one view together, a guard beside the count of
#: solves: the public cases use under 0.1 s of it, bench_infer's 12-class cases under 0.1 s too.
TOTAL_TIME = 20.0


@dataclass(frozen=True)
class Bound:
    """The inventories a shortened view is proven for."""

    counts: dict[str, int]                              # most objects of each movable class
    sizes: dict[str, tuple[tuple[float, float], ...]]   # the sizes each movable class was seen with
    layouts: tuple[Scene, ...]                          # the distinct fixed layouts (fixed objects, space)
    step: Fraction | None                               # the proof grid's step (None: no grid, no proofs)
    margin: tuple[Fraction, Fraction]                   # how far (x, y) objects may stick out of the space
    no_proof: str | None = None                         # why there is no proof grid (step None)

    def describe(self) -> str:
        """The bound in one line, as ``--show-implied`` prints it."""
        counts = ", ".join(f"{c} 0-{n}" for c, n in sorted(self.counts.items()))
        layouts = f"{len(self.layouts)} fixed layout" + ("s" if len(self.layouts) != 1 else "")
        grid = f"no proof grid ({self.no_proof})" if self.step is None else f"grid step {float(self.step):g}"
        # the proofs place objects exactly: a scene whose relations hold only within its tolerance is not one
        tol = max((lay.tolerance for lay in self.layouts), default=0.0)
        return (f"every inventory with {counts} objects, sizes as seen, the demonstrations' {layouts}, "
                f"overlaps allowed, objects up to {float(self.margin[0]):g} x {float(self.margin[1]):g} "
                f"outside the space, at exact positions (not those whose contacts and gaps hold only within a "
                f"tolerance, here {tol:g}); {grid}")


@dataclass(frozen=True)
class Shortened:
    """The shortened view of a specification and why each left-out clause may go."""

    spec: Spec
    implied: dict[Clause, tuple[Clause, ...]]
    bound: Bound
    solves: int = 0
    undecided: tuple[Clause, ...] = field(default=())   # kept because the solver reached its limit
    untried: tuple[Clause, ...] = field(default=())     # kept because the solves or their time ran out first
    seconds: float = 0.0                                # deterministic solver time, all proofs together
    witnessed: int = 0                                  # kept with a witness found without the solver


def _converse(c: Clause) -> Clause | None:
    if len(c) != 1:
        return None
    lit = c.literals[0]
    if lit.kind != "DR" or lit.negated:
        return None
    return Clause((Literal("DR", OPPOSITE[lit.direction], lit.target, lit.related),))


def bound_of(demos: Sequence[Scene]) -> Bound:
    """The bound of inventories that the demonstrations stand for."""
    counts: dict[str, int] = {}
    sizes: dict[str, dict[tuple[float, float], None]] = {}
    layouts: dict[tuple, Scene] = {}
    fixed_cls = {o.cls for d in demos for o in d.objects if o.fixed}
    for d in demos:
        per: dict[str, int] = {}
        for o in d.objects:
            if not o.fixed and o.cls not in fixed_cls:
                per[o.cls] = per.get(o.cls, 0) + 1
                sizes.setdefault(o.cls, {})[(o.width, o.height)] = None
        for c, n in per.items():
            counts[c] = max(counts.get(c, 0), n)
        fixed = tuple(o for o in d.objects if o.fixed)
        key = (d.space, d.tolerance, tuple((o.cls, o.x, o.y, o.width, o.height) for o in fixed))
        layouts.setdefault(key, d.with_objects(fixed))
    counts = {c: n + 1 for c, n in counts.items()}
    sizes_t = {c: tuple(s) for c, s in sizes.items()}
    n = sum(counts[c] * len(sizes_t[c]) for c in counts)
    values: list[Fraction | None] = []
    for ss in sizes_t.values():
        for w, h in ss:
            values += [as_fraction(w), as_fraction(h)]
    for lay in layouts.values():
        sp = lay.space
        values += [as_fraction(v) for v in (sp.xmin, sp.ymin, sp.xmax, sp.ymax)]
        for o in lay.objects:
            values += [as_fraction(v) for v in (o.xmin, o.xmax, o.ymin, o.ymax)]
    step = None
    no_proof: str | None = "edges off any fine grid"
    if n > MAX_OPTIONAL:
        no_proof = (f"the bound has {n} optional objects, more than {MAX_OPTIONAL}: "
                    f"{sum(len(s) for s in sizes_t.values())} distinct object sizes")
    elif all(v is not None for v in values):
        r = gcd_of([v for v in values if v is not None]) or Fraction(1)
        step = r / (n + 1)
        no_proof = None
    mx = sum((Fraction(w) * counts[c] for c, ss in sizes_t.items() for w, _ in ss), Fraction(0))
    my = sum((Fraction(h) * counts[c] for c, ss in sizes_t.items() for _, h in ss), Fraction(0))
    return Bound(counts, sizes_t, tuple(layouts.values()), step, (mx, my), no_proof)


def _universe(bound: Bound, layout: Scene, classes: set[str]) -> tuple[Scene, list[int]]:
    """The layout's fixed objects and every optional object of the bound's classes in ``classes``."""
    objs = list(layout.objects)
    optional = []
    for c in sorted(classes & set(bound.counts)):
        for k, (w, h) in enumerate(bound.sizes[c]):
            for i in range(bound.counts[c]):
                optional.append(len(objs))
                objs.append(Box(f"{c}~{k}~{i}", c, 0.0, 0.0, w, h))
    return layout.with_objects(objs), optional


def can_break(rest: Spec, c: Clause, bound: Bound, layout: Scene, time_limit: float) -> bool | None:
    """Is there a scene within ``bound`` on ``layout`` where ``rest`` holds and ``c`` does not?

    True: yes; False: proved not; None: the solver reached its limit.
    """
    return _can_break(rest, c, bound, layout, time_limit)[0]


def _can_break(rest: Spec, c: Clause, bound: Bound, layout: Scene, time_limit: float) -> tuple[bool | None, float]:
    """:func:`can_break` and the deterministic time the solver took (:meth:`Provers.can_break`)."""
    return Provers((*rest.clauses, c), bound, layout).can_break(rest.clauses, c, time_limit)


class Provers:
    """The :class:`Prover` of each set of classes a question needs, on one fixed layout, made when first asked."""

    def __init__(self, clauses: Sequence[Clause], bound: Bound, layout: Scene):
        self.clauses, self.bound, self.layout = tuple(clauses), bound, layout
        self.movable = set(bound.counts)
        self._made: dict[frozenset[str], Prover] = {}

    def can_break(self, rest: Sequence[Clause], c: Clause, time_limit: float) -> tuple[bool | None, float]:
        """Whether a scene of the bound keeps ``rest`` and breaks ``c``, and the deterministic time it took.

        A scene with objects of ``c``'s own classes only is tried first: it
        is one of the bound's (the others' objects left out), so a witness
        there is a witness, found on a model a fraction of the size; without
        one, the whole bound decides.
        """
        classes = set(c.classes) | {k for o in rest for k in o.classes}
        spent = 0.0
        if (classes - set(c.classes)) & self.movable:
            found, spent = self._prover(set(c.classes)).solve(rest, c, time_limit)
            if found is True:
                return True, spent
        found, more = self._prover(classes).solve(rest, c, time_limit)
        return found, spent + more

    def _prover(self, classes: set[str]) -> Prover:
        key = frozenset(classes & self.movable)
        made = self._made.get(key)
        if made is None:
            made = self._made[key] = Prover(self.clauses, self.bound, self.layout, set(key))
        return made


class Prover:
    """One CP-SAT model of a bound's scenes with objects of ``classes`` only, on one fixed layout, for every
    clause of ``clauses`` at once.

    Every object of the bound of those classes is optional.  Each clause o
    is enforced only under a switch s_o, and has a boolean t_o equivalent to
    it.  A question "does some scene keep R and break c?" is a copy of the
    model with s_o true for every o of R and t_c false: the model of R and ¬c
    over the same objects, built once in Python for all the questions that
    need these classes instead of once per question.
    """

    def __init__(self, clauses: Sequence[Clause], bound: Bound, layout: Scene, classes: set[str]):
        assert bound.step is not None
        scene, optional = _universe(bound, layout, classes)
        enc = self.enc = Encoding(scene, optional, Grid(bound.step), optional=optional, overlap=True,
                                  margin=max(bound.margin))
        # At most the bound's count of each class is there, whatever the sizes.
        for cls in sorted(classes & set(bound.counts)):
            pres = [it.present for it in enc.by_class[cls] if it.movable]
            if len(pres) > bound.counts[cls]:
                enc.model.add(sum(pres) <= bound.counts[cls])
        self.switch: dict[Clause, cp_model.IntVar] = {}
        self.truth: dict[Clause, Lit] = {}
        for o in dict.fromkeys(clauses):
            self.switch[o] = enc.model.new_bool_var(f"keep[{o}]")
            enc.enforce(o, when=self.switch[o])
            self.truth[o] = enc.truth(o)

    def solve(self, rest: Sequence[Clause], c: Clause, time_limit: float) -> tuple[bool | None, float]:
        """Whether a scene of the model's keeps ``rest`` and breaks ``c``, and the deterministic time it took."""
        lit = self.truth[c]
        if isinstance(lit, bool):
            return not lit, 0.0
        model = self.enc.model.clone()
        model.add_bool_and([self.switch[o] for o in rest] + [self.enc.negate(lit)])
        solver = cp_model.CpSolver()
        # Deterministic time, not wall-clock: the same input gives the same answer on any machine.
        solver.parameters.max_deterministic_time = max(time_limit, 1e-3)
        solver.parameters.max_time_in_seconds = 60.0
        solver.parameters.num_workers = 1
        # These models are small and mostly decided by propagation: presolve took two thirds of each call
        # (the public cases' views: the same answers, a third of the time).
        solver.parameters.cp_model_presolve = False
        code = solver.solve(model)
        spent = solver.deterministic_time
        if code in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            return True, spent
        if code == cp_model.INFEASIBLE:
            return False, spent
        return None, spent


def _component(c: Clause, rest: list[Clause], movable: set[str]) -> list[Clause]:
    """The clauses of ``rest`` linked to ``c`` through movable classes (in order).

    Sound, since these are part of the rest; and exact: objects are optional
    and may overlap, so a scene that keeps these and breaks ``c`` extends to
    one that keeps every other clause by leaving out the objects of the other
    classes (a clause about a movable class's objects is vacuous without
    them; one about a fixed class is always linked).
    """
    mine = set(c.classes) & movable
    linked = [False] * len(rest)
    own = [set(o.classes) for o in rest]
    grew = True
    while grew:
        grew = False
        for k, o in enumerate(rest):
            if not linked[k] and (own[k] & mine or o.literals[0].related not in movable):
                mine |= own[k] & movable
                linked[k] = grew = True
    return [o for o, keep in zip(rest, linked, strict=True) if keep]


def shorten(
    spec: Spec,
    demos: Sequence[Scene],
    *,
    time_limit: float = 2.0,
    max_solves: int = 200,
    threads: int = 2,
    total_time: float = TOTAL_TIME,
    witnesses: bool = True,
) -> Shortened:
    """The shortened view of ``spec`` for the inventories that ``demos`` stand for (:func:`bound_of`).

    Each proof may take ``time_limit`` deterministic solver seconds, all of
    them together ``total_time`` and ``max_solves`` solves; a clause not tried
    within those stays in the view (``untried``).  ``witnesses``: look for a
    scene that breaks a clause by moving one object of a demonstration
    (:mod:`parcc.infer.witness`) before asking the solver; the view is the
    same either way, found faster.
    """
    bound = bound_of(demos)
    clauses = list(spec.clauses)
    why: dict[Clause, tuple[Clause, ...]] = {}
    # -- syntactic: supersets and converses, true for every scene -----------------------
    for c in sorted(clauses, key=lambda c: (-len(c), str(c))):
        others = [o for o in clauses if o != c]
        sub = [o for o in others if o.issubset(c)]
        if sub:
            why[c] = (sub[0],)
            clauses.remove(c)
            continue
        conv = _converse(c)
        if conv is not None and conv in others and str(conv) < str(c):
            why[c] = (conv,)
            clauses.remove(c)
    # -- semantic, with the solver: longest clauses first -----------------------------------
    # The layouts of one clause are solved at once (``threads``); every answer is
    # deterministic, so the result does not depend on which finishes first.
    solves = 0
    spent = 0.0
    undecided: list[Clause] = []
    untried: list[Clause] = []
    witnessed = 0
    if bound.step is not None:
        found = (Witnesses(demos, clauses, set(bound.counts), (float(bound.margin[0]), float(bound.margin[1]))).find
                 if witnesses else (lambda c, rest: None))
        provers: list[Provers] | None = None
        with ThreadPoolExecutor(max_workers=max(1, threads)) as pool:
            for c in sorted(list(clauses), key=lambda c: (-len(c), str(c))):
                rest = _component(c, [o for o in clauses if o != c], set(bound.counts))
                if not rest:
                    continue
                if found(c, rest) is not None:     # a scene of the bound breaks it: kept, no solve
                    witnessed += 1
                    continue
                if solves + len(bound.layouts) > max_solves or spent >= total_time:
                    untried.append(c)
                    continue
                checkpoint("the shortened view", solves, max_solves)
                if provers is None:      # at the first clause that needs the solver
                    provers = [Provers(clauses, bound, lay) for lay in bound.layouts]
                jobs = [pool.submit(pr.can_break, rest, c, time_limit) for pr in provers]
                got = [j.result() for j in jobs]
                answers = [a for a, _ in got]
                spent += sum(t for _, t in got)
                solves += len(jobs)
                if all(a is False for a in answers):
                    why[c] = tuple(rest)
                    clauses.remove(c)
                elif any(a is None for a in answers) and not any(a is True for a in answers):
                    undecided.append(c)
    final = tuple(clauses)
    kept = set(final)
    # Name reasons that are in the shortened view.
    why = {c: (r if all(x in kept for x in r) else final) for c, r in why.items()}
    return Shortened(Spec(final), why, bound, solves, tuple(undecided), tuple(untried), spent, witnessed)
