"""The conditional method (``--method conditional``): infer what people meant.

The paper's filter asks, clause by clause, "would random scattering satisfy
this?".  Three things go wrong with that question (measured by
``bench/bench_fidelity.py``): a single demonstration that breaks a rule removes
it; rules that random scattering satisfies anyway ("never touches") cannot be
learned; and long clauses that follow from the other rules and the box's
geometry slip in as coincidences.  This method changes the question to "given
the rules already accepted, would a person placing things this way satisfy
this anyway?", and weighs evidence per object with a noise model:

1. **Candidates** (Algorithm 1) from all demonstrations and, with a violation
   budget of k, from every subset that leaves out up to k demonstrations
   (k = 1 from 6 demonstrations on), so a rule broken by one bad
   demonstration is still found.  Negated literals enter only as the
   "never touches" hypothesis (all four ``!EC_d(A, B)`` at once).
2. **Unit clauses** against uniform random scenes (SampleRandDemo, as the
   paper), with f conditioned per object on the other accepted unit clauses of
   the same class: an apple's "north of the south wall" is judged among random
   apples that already satisfy its other wall rules.
   An object that breaks a clause its class was accepted with (put down
   outside the box), in at most k demonstrations, is set aside as misplaced
   for everything judged afterwards (checked again after every round of 3).
3. **Longer clauses and negated ones** against a *conditional null*: scenes
   planned (CP-SAT, random objectives) to satisfy the rules accepted so far
   on the demonstrations' inventories, so packed and physically plausible.
   Anything those rules and the geometry already imply holds there too and is
   explained away; "never touches" becomes testable because planned scenes do
   touch.  Round by round: the strongest passing clause is accepted (rules
   about the box first: the environment is more often the cause than the
   consequence), with every passing clause that shares no movable class with
   a stronger one; clauses that fail are out for good (more rules only explain
   more away, and another try would only give chance another chance).
   Backward: a clause accepted before another rule about the same objects and
   one of the same targets is judged again against a null without it, and
   dropped if that rule explains it away.  (Each drop is judged against the
   rules accepted at that point; a chain of drops is not re-verified.)
4. **Score**: with n objects satisfying the clause and v violating it, the log
   likelihood ratio ``n·log((1-η)/f) + v·log(η/(1-f))`` of "rule, obeyed
   except for noise η" against "no rule, satisfied by chance f"; a clause is
   kept when it exceeds a threshold that grows with its length (there are many
   more long clauses, so each needs more evidence: a complexity prior).
The result is every accepted clause; the shortened view that leaves out what
the others imply for every inventory is :mod:`parcc.infer.minimal`'s.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from itertools import combinations
from typing import Sequence

import numpy as np

from ..errors import InferenceError
from ..logic.ast import Clause, Literal, Spec
from ..logic.printer import to_text
from ..plan import plan
from ..scene import Scene
from .candidates import search_candidates, spared_minimal_covers
from .paper import sample_rand_demos
from .progress import checkpoint, current
from .result import Preference, ScoredClause
from .templates import Template
from .truth import ObjectTruth

__all__ = ["ConditionalSettings", "ConditionalRun", "infer_conditional", "leave_out_candidates",
           "robust_candidates"]

#: A hypothesis: a clause, or (A, B) for "no A touches a B" (its four parts: :func:`_parts`).
_Key = Clause | tuple[str, str]


@dataclass(frozen=True)
class ConditionalSettings:
    """The ingredients of the conditional method (each can be switched off for the ablation)."""

    max_length: int = 3
    negation: bool = True                # "never touches" (all four !EC_d(A, B)) as one hypothesis
    violations: int | None = None        # None: 1 from 6 demonstrations on, else 0
    noise: float = 0.01                  # η: the share of objects that break a rule by mistake
    epsilon: float = 0.01
    random: int = 300                    # uniform null scenes for unit clauses
    conditional: bool = True             # test longer clauses against planned scenes
    planned: int = 3                     # planned null scenes per demonstration
    plan_time: float = 2.0               # seconds per planned null scene at most
    null_effort: float = 0.05            # CP-SAT deterministic seconds to improve each null scene
    threads: int = 2                     # planned null scenes solved at once
    condition_units: bool = True         # condition unit clauses on the other units of the class
    thresholds: tuple[float, ...] = (2.0, 6.0, 8.0)   # log-LR needed by clause length 1 (walls), 2, 3+
    touch_threshold: float = 2.0         # log-LR needed by "never touches" another class (at least)
    wall_touch_threshold: float = 4.0    # ... and by "never touches" one wall (see docs/fidelity.md)
    relation_threshold: float = 4.0      # log-LR needed by a one-literal clause about movable targets (at least)
    adaptive: bool = True                # raise thresholds to log(number of clauses of the kind)
    scene_cap: float | None = 4.0        # most evidence one demonstration gives (planned null)
    scene_floor: float | None = None     # log δ: most one spoilt demonstration costs a rule (off: see docs)
    rounds: int = 10                     # rounds of the conditional null
    together: bool = True                # accept passing clauses about unrelated classes in one round
    grounded_first: bool = True          # accept rules about the box before rules among objects
    set_aside: bool = True               # objects that break their class's accepted rules: misplaced
    recheck: bool = True                 # judge again a clause accepted before a rule about its objects and target
    preference: float = 0.75             # share of demonstrations for a soft preference


@dataclass(frozen=True)
class ConditionalRun:
    """What one run of the conditional method found, and how."""

    spec: Spec                           # every accepted clause
    scored: list[ScoredClause]           # every candidate judged
    candidates: int                      # clauses and "never touches" hypotheses judged
    violation_budget: int
    rounds: int
    rechecks: int
    notes: list[str]
    preferences: list[Preference]
    uniform_null: int                    # uniform null scenes
    seconds: dict[str, float]            # candidates, scoring


def _scored(clause: Clause, score: float, threshold: float, f: float | None, stats: tuple[int, int, int],
            null: str, kept: bool, tested: int) -> ScoredClause:
    """A candidate with its evidence; ``p`` is the paper-style chance agreement exp(-score)."""
    satisfied, violating, broken = stats
    p = math.exp(-min(score, 745.0)) if score > 0 else 1.0
    return ScoredClause(clause, p, f, satisfied, tested, kept, (f,), score, threshold, violating, broken, null)


def _violation_budget(s: ConditionalSettings, n_demos: int) -> int:
    if s.violations is not None:
        return max(0, s.violations)
    return 1 if n_demos >= 6 else 0


def robust_candidates(
    demos: Sequence[Scene], template: Template, related: Sequence[str], targets: Sequence[str], max_length: int, k: int,
    truth: ObjectTruth | None = None,
) -> list[Clause]:
    """Minimal covering clauses of all demonstrations, or of all but ≤ k of them.

    For k = 1 (and a template whose clauses keep to one related class) one
    search over all demonstrations finds them (:func:`spared_minimal_covers`),
    in the order of :func:`leave_out_candidates`, which it equals; the time
    grows with the demonstrations, not with their square.  ``truth``:
    ``ObjectTruth(demos)``, when the caller has one.
    """
    if k == 1 and not template.mixes_related and len(demos) > 1:
        return _spared_candidates(demos, template, related, targets, max_length, truth)
    return leave_out_candidates(demos, template, related, targets, max_length, k)


def leave_out_candidates(
    demos: Sequence[Scene], template: Template, related: Sequence[str], targets: Sequence[str], max_length: int, k: int
) -> list[Clause]:
    """:func:`robust_candidates` by definition: Algorithm 1 on all demonstrations, then on each set left out."""
    groups = template.groups(related, targets)
    seen: dict[Clause, None] = {}
    subsets: list[tuple[int, ...]] = [()]
    for r in range(1, k + 1):
        subsets.extend(combinations(range(len(demos)), r))
    for left_out in subsets:
        checkpoint()  # a cancelled run stops between subsets
        kept = [d for i, d in enumerate(demos) if i not in left_out]
        if not kept:
            continue
        truth = ObjectTruth(kept)
        # Leaving demonstrations out must not leave a class too few to judge:
        # with none left, every literal about it would hold vacuously.
        present = {c for c in related if sum(1 for d in kept if any(o.cls == c for o in d.objects)) >= 2}
        sub_groups = groups if not left_out else {
            key: [l for l in lits if l.related in present] for key, lits in groups.items()}
        for c in search_candidates(truth, sub_groups, max_length, mixes_related=template.mixes_related):
            seen.setdefault(c, None)
    return list(seen)


def _spared_candidates(demos: Sequence[Scene], template: Template, related: Sequence[str], targets: Sequence[str],
                       max_length: int, truth: ObjectTruth | None = None) -> list[Clause]:
    """:func:`leave_out_candidates` with k = 1, from one search per literal group and related class.

    A demonstration may be left out of a class's clauses when at least two
    others have objects of the class (as there); a clause found with
    demonstration s left out comes in s's turn, after those of all of them.
    """
    truth = ObjectTruth(demos) if truth is None else truth
    found: list[tuple[int, int, int, int, tuple[int, ...], Clause]] = []
    for g, lits in enumerate(template.groups(related, targets).values()):
        checkpoint()
        by_related: dict[str, list[Literal]] = {}
        for l in lits:
            by_related.setdefault(l.related, []).append(l)
        for r, rl in enumerate(by_related.values()):
            scene_of = truth.objects(rl[0].related)[1]
            spare = scene_of if np.unique(scene_of).size >= 3 else np.full(scene_of.size, -1, dtype=scene_of.dtype)
            for idx, scene in spared_minimal_covers(truth.matrix(rl), spare, max_length):
                found.append((scene, g, r, len(idx), idx, Clause(tuple(rl[i] for i in idx))))
    found.sort(key=lambda x: x[:5])
    return list(dict.fromkeys(x[5] for x in found))


def _object_truth(truth: ObjectTruth, c: Clause) -> np.ndarray:
    (cls, lits), = c.groups().items()
    v = truth.vector(lits[0])
    for l in lits[1:]:
        v = v | truth.vector(l)
    return v


def _scene_capped_llr(v: np.ndarray, scene_of: np.ndarray, n_scenes: int, f: float, eta: float, eps: float,
                      cap: float | None, floor: float | None = None) -> float:
    """The log-LR summed per demonstration, each demonstration's share within [floor, cap].

    Objects of one demonstration are placed together, not independently; the
    cap keeps a demonstration with many objects from counting as many
    independent witnesses.  The floor is log δ for a chance δ that a whole
    demonstration is spoilt (a misplaced object can break a rule for several
    objects at once, e.g. whatever rested on it): one bad demonstration costs a
    rule at most that much.
    """
    f = min(max(f, eps), 1.0 - eps)
    sat = np.bincount(scene_of[v], minlength=n_scenes)
    bad = np.bincount(scene_of[~v], minlength=n_scenes)
    per = sat * math.log((1.0 - eta) / f) + bad * math.log(eta / (1.0 - f))
    if cap is not None:
        per = np.minimum(per, cap)
    if floor is not None:
        per = np.maximum(per, floor)
    return float(per.sum())


def _planned_null(demos: Sequence[Scene], spec: Spec, per_demo: int, seed: int, time_limit: float,
                  effort: float = 0.05, threads: int = 2) -> list[Scene]:
    """Scattered arrangements of each demonstration's inventory that obey ``spec``.

    The solves are independent, so they run on ``threads`` threads (CP-SAT
    releases the interpreter while it searches); the order of the result is
    fixed, so it does not depend on the threads.
    """
    jobs = [(i, j) for i in range(len(demos)) for j in range(per_demo)]
    watch = current()  # the pool's threads do not see the caller's context

    def one(job):
        i, j = job
        if watch is not None:
            watch.check()
        r = plan(spec, demos[i], count=1, seed=seed * 100_003 + i * 101 + j, time_limit=time_limit,
                 style="scatter", effort=effort)
        return r.scenes if r.ok else []

    if threads > 1:
        with ThreadPoolExecutor(max_workers=threads) as pool:
            results = list(pool.map(one, jobs))
    else:
        results = [one(j) for j in jobs]
    return [s for r in results for s in r]


def infer_conditional(
    demos: Sequence[Scene],
    related: Sequence[str],
    targets: Sequence[str],
    *,
    settings: ConditionalSettings = ConditionalSettings(),
    template: Template | None = None,
    seed: int = 0,
    nonspec: Sequence[Scene] | None = None,
) -> ConditionalRun:
    """Run the conditional method."""
    s = settings
    t0 = time.perf_counter()
    # Negated literals enter only as the "never touches" hypothesis below: as free
    # literals they add thousands of candidates and mostly coincidences.
    tpl = (template or Template.named("paper")).with_negation(False)
    k = _violation_budget(s, len(demos))
    checkpoint("candidate clauses")
    cands = robust_candidates(demos, tpl, related, targets, s.max_length, k)
    checkpoint("rules about the walls")
    t_cand = time.perf_counter()
    if any(len(c.related_classes) > 1 for c in cands):
        raise InferenceError("the conditional method needs a template whose clauses keep to one related class")

    truth = ObjectTruth(demos)
    fixed_classes = {o.cls for d in demos for o in d.objects if o.fixed}

    # The evidence a clause needs grows with the number of clauses of its kind
    # (a prior that expects about one rule of each kind): log K for K hypotheses.
    n_mov = len(related)
    n_fixed = len([t for t in targets if t in fixed_classes])
    groups = tpl.groups(related, targets)
    family: dict[str | int, float] = {
        "relation": math.log(max(2, n_mov * (len(targets) - n_fixed) * 8)),
        "touch": math.log(max(2, n_mov * len(targets))),
    }
    for n in range(2, s.max_length + 1):
        family[n] = math.log(max(2, sum(math.comb(len(g), n) for g in groups.values())))

    def threshold(c: Clause) -> float:
        if len(c) == 1:
            if c.literals[0].target in fixed_classes:
                return s.thresholds[0]
            return max(s.relation_threshold, family["relation"]) if s.adaptive else s.relation_threshold
        base = s.thresholds[min(len(c), len(s.thresholds)) - 1]
        return max(base, family[len(c)]) if s.adaptive else base

    # -- 2. unit clauses against uniform random scenes ---------------------------------
    uniform = list(nonspec) if nonspec is not None else sample_rand_demos(demos, s.random, seed)
    null0 = ObjectTruth(uniform)
    # Unit clauses about the environment (fixed targets: walls) are judged against
    # uniform scattering; everything about other movable objects, against planned
    # scenes that obey what is accepted (step 3), where it may be explained away.
    units = [c for c in cands if len(c) == 1 and not c.literals[0].negated and c.literals[0].target in fixed_classes]
    unit_f = {c: _fraction(null0, c) for c in units}
    stats = {c: _stats(_object_truth(truth, c), truth.objects(c.literals[0].related)[1]) for c in units}
    # Forward selection, most informative first: each unit clause is judged among
    # null objects that satisfy the class's units accepted before it.  Only units
    # about fixed targets condition (movable targets are random in the null), and
    # a unit that adds nothing to those before it (a near-copy) is left out.
    def unit_score(c: Clause, f: float) -> float:
        cls = c.literals[0].related
        return _scene_capped_llr(_object_truth(truth, c), truth.objects(cls)[1], truth.n_scenes, f,
                                 s.noise, s.epsilon, None, s.scene_floor)

    def unit_order(c: Clause) -> tuple[float, str]:
        f = unit_f[c]
        return (-unit_score(c, f if f is not None else 1.0), str(c))

    order = sorted(units, key=unit_order)
    accepted_units: set[Clause] = set()
    unit_n = {c: null0.count(c.literals[0].related) for c in units}   # null objects each f is measured on
    for c in order:
        cls = c.literals[0].related
        given = [u for u in accepted_units if u.literals[0].related == cls and u.literals[0].target in fixed_classes]
        f, unit_n[c] = _fraction_of(null0, c, given=given if s.condition_units else ())
        unit_f[c] = f
        if f is not None and unit_score(c, f) > threshold(c):
            accepted_units.add(c)

    scored: list[ScoredClause] = []
    for c in units:
        f = unit_f[c]
        sc = -1e9 if f is None else unit_score(c, f)
        scored.append(_scored(c, sc, threshold(c), f, stats[c], "uniform", c in accepted_units, unit_n[c]))

    # -- 2b. misplaced objects ----------------------------------------------------------
    # An object that breaks a rule its class was accepted with (a crate put down outside
    # the box), in no more demonstrations than the violation budget, is most likely one
    # mistake, not evidence against every other rule it breaks: it is set aside (taken
    # out of its demonstration) for everything judged from then on.  Checked after the
    # rules about the box and again after every round.
    truth0 = truth
    work = list(demos)
    notes: list[str] = []
    aside: set[tuple[int, int]] = set()

    def set_aside(rules: Sequence[Clause]) -> bool:
        """Set aside the objects that break ``rules``; were there new ones?"""
        nonlocal truth, work
        found = _misplaced(truth0, demos, rules, k)
        if not found or found <= aside:
            return False
        new = sorted(found - aside)
        aside.update(found)
        work = [d.with_objects([o for j, o in enumerate(d.objects) if (i, j) not in aside])
                for i, d in enumerate(demos)]
        truth = ObjectTruth(work)
        notes.append("set aside as misplaced (they break an accepted rule): " + ", ".join(
            f"{demos[i].objects[j].id} in scene {i}" for i, j in new))  # numbered as check numbers scenes
        return True

    if s.set_aside and k > 0:
        set_aside(sorted(accepted_units, key=str))

    # -- 3. longer clauses and "never touches", against planned scenes, round by round ---
    accepted: list[Clause] = sorted(accepted_units, key=str)
    rest = [c for c in cands if c not in set(units)]
    if k > 0:
        rest = [c for c in rest if not _overfit(c, truth, set(cands), k)]
    touch_free = _touch_free_candidates(truth, related, targets, k) if s.negation else []
    # A key is a clause, or (A, B) for "no A touches a B" (its four parts, _parts).
    keys: list[_Key] = [*rest, *touch_free]
    pending: dict[_Key, tuple[Clause, ...]] = {key: _parts(key) for key in keys}
    final: dict[_Key, ScoredClause] = {}
    rounds = rechecks = 0
    history: list[tuple[int, _Key]] = []   # (round, key) in the order accepted
    null_kind = "planned" if s.conditional else "uniform"
    while pending and rounds < s.rounds:
        rounds += 1
        checkpoint(f"round {rounds} of at most {s.rounds}: rules among objects", rounds, s.rounds)
        if s.conditional:
            planned = _planned_null(work, Spec(tuple(accepted)), s.planned, seed + rounds, s.plan_time,
                                    s.null_effort, s.threads)
            expected = len(demos) * s.planned
            if len(planned) < expected:
                notes.append(f"round {rounds}: {expected - len(planned)} of {expected} "
                             "null scenes could not be planned")
            if not planned:
                notes.append(f"round {rounds}: judged against uniform scattering instead")
            null1 = ObjectTruth(planned) if planned else null0
        else:
            null1 = null0
        round_scores: dict[_Key, ScoredClause] = {}
        for key, parts in pending.items():
            shown = parts[0]
            cls_ = shown.literals[0].related
            v = _conj_truth(truth, parts)
            nv = _conj_truth(null1, parts) if null1.count(cls_) else None
            f = None if nv is None else float(nv.mean())
            st = _stats(v, truth.objects(cls_)[1])
            if isinstance(key, Clause):            # one part
                th = threshold(shown)
            else:
                base = s.wall_touch_threshold if key[1] in fixed_classes else s.touch_threshold
                th = max(base, family["touch"]) if s.adaptive else base
            sc = -1e9 if f is None else _scene_capped_llr(
                v, truth.objects(cls_)[1], truth.n_scenes, f, s.noise, s.epsilon, s.scene_cap, s.scene_floor)
            round_scores[key] = _scored(shown, sc, th, f, st, null_kind, sc > th, null1.count(cls_))
        passing = [k for k, v in round_scores.items() if v.kept]
        final.update(round_scores)
        if not passing:
            break
        # Accept the strongest clause (rules about the box first), then look again with
        # a null that obeys it: what it implies (with the geometry) is explained away
        # in the next round.
        # Passing clauses that share no movable class with any stronger passing
        # one are accepted in the same round: nothing stronger could explain them away.
        strongest = sorted(passing, key=lambda key: (
            -(s.grounded_first and _grounded(key, fixed_classes)), -_known(round_scores[key].score),
            str(round_scores[key].clause)))
        taken = [strongest[0]]
        if s.together and s.conditional:
            for i, key in enumerate(strongest[1:], 1):
                mine = _movable_classes(round_scores[key].clause, fixed_classes)
                if all(not (mine & _movable_classes(round_scores[o].clause, fixed_classes)) for o in strongest[:i]):
                    taken.append(key)
        for key in taken:
            accepted.extend(pending.pop(key))
            history.append((rounds, key))
        # A clause that failed stays out: more accepted rules only explain more away,
        # and judging it again each round would give chance more tries.  (Unless
        # objects were just set aside: what they broke is judged again without them.)
        if not (s.set_aside and k > 0 and s.conditional and set_aside(accepted)):
            pending = {key: parts for key, parts in pending.items() if round_scores[key].kept}
        if not s.conditional:
            for key in passing:
                if key in pending:
                    accepted.extend(pending.pop(key))
            break
        if len(taken) == len(passing):
            # Nothing else passed even before these clauses explained more away:
            # another round would only confirm that (and costs a planned null).
            break
    # -- 3b. backward: a clause accepted before another rule about its class may be
    # explained away by it (crates that rest on the floor or on a crate, planned from
    # random targets, end up in stacks): judge it again against a null without it.
    if s.conditional and s.recheck:
        for i, (r_, key) in enumerate(history):
            checkpoint("checking accepted rules again", i, len(history))
            parts = _parts(key)
            cls_ = parts[0].literals[0].related
            # Only a positive rule accepted later, about the same objects and one of the
            # same targets, is taken to explain it away ("never touches" rules constrain
            # too little to; rules about other targets are judged against a null that
            # holds this clause, and implication is the minimal output's job).
            aims = {l.target for l in parts[0].literals}
            if not any(isinstance(k2, Clause) and k2.literals[0].related == cls_
                       and aims & {l.target for l in k2.literals}
                       for r2, k2 in history[i + 1:] if r2 > r_):
                continue
            if not all(p in accepted for p in parts):
                continue
            rest = [c for c in accepted if c not in parts]
            planned = _planned_null(work, Spec(tuple(rest)), s.planned, seed + 1000 + i, s.plan_time,
                                    s.null_effort, s.threads)
            if not planned:
                continue
            null2 = ObjectTruth(planned)
            if not null2.count(cls_):
                continue
            v = _conj_truth(truth, parts)
            f = float(_conj_truth(null2, parts).mean())
            sc = _scene_capped_llr(v, truth.objects(cls_)[1], truth.n_scenes, f, s.noise, s.epsilon,
                                   s.scene_cap, s.scene_floor)
            old = final[key]
            old_threshold = _known(old.threshold)
            final[key] = replace(old, score=sc, f=f, kept=sc > old_threshold, null="planned, re-checked",
                                 tested=null2.count(cls_))
            rechecks += 1
            if sc <= old_threshold:
                accepted = rest
                what = _text(old.clause) if isinstance(key, Clause) else f"no {key[0]} touches a {key[1]}"
                notes.append(f"re-check: {what} is explained away by the rules accepted after it")
    accepted_set = set(accepted)
    for key, x in final.items():
        parts = _parts(key)
        kept = all(p in accepted_set for p in parts)
        if isinstance(key, Clause):
            scored.append(replace(x, kept=kept))
        else:
            for p in parts:
                scored.append(replace(x, clause=p, kept=kept))
    t_score = time.perf_counter()

    spec = Spec(tuple(sorted(set(accepted), key=str)))
    prefs = _preferences(truth, null0, tpl.literals(related, targets), set(spec.clauses), s,
                         threshold) if s.preference < 1 else []
    if pending and rounds >= s.rounds:
        notes.append(f"stopped after {rounds} rounds with clauses left to judge (ConditionalSettings.rounds)")
    return ConditionalRun(
        spec, scored, len(cands) + len(touch_free), k, rounds, rechecks, notes,
        [Preference(c, n, of, sc) for c, n, of, sc in prefs], len(uniform),
        {"candidates": round(t_cand - t0, 3), "scoring": round(t_score - t_cand, 3)},
    )


def _fraction(null: ObjectTruth, c: Clause, given: Sequence[Clause] = ()) -> float | None:
    """Share of null objects of the clause's class satisfying it, among those satisfying ``given``."""
    return _fraction_of(null, c, given)[0]


def _fraction_of(null: ObjectTruth, c: Clause, given: Sequence[Clause] = ()) -> tuple[float | None, int]:
    """(the share of :func:`_fraction`, the number of null objects it was measured on)."""
    cls = c.literals[0].related
    n = null.count(cls)
    if n == 0:
        return None, 0
    v = _object_truth(null, c)
    if given:
        mask = np.ones(n, dtype=bool)
        for g in given:
            mask &= _object_truth(null, g)
        m = int(mask.sum())
        if m >= 20:  # with fewer, too few to condition on: the plain fraction
            return float((v & mask).sum()) / m, m
    return float(v.sum()) / n, n


def _known(x: float | None) -> float:
    """A score or threshold of a :class:`ScoredClause` this method judged (it always sets both)."""
    if x is None:
        raise InferenceError("internal error: a clause judged by the conditional method has no score")
    return x


def _parts(key: _Key) -> tuple[Clause, ...]:
    """The clauses of a hypothesis key: the clause itself, or the four of "no A touches a B"."""
    return (key,) if isinstance(key, Clause) else tuple(
        Clause((Literal("EC", d, key[0], key[1], True),)) for d in "NSEW")


def _misplaced(truth: ObjectTruth, demos: Sequence[Scene], rules: Sequence[Clause], k: int) -> set[tuple[int, int]]:
    """(demonstration, object index) of objects that break one of ``rules`` (accepted clauses of their class).

    Empty unless they all lie in at most ``k`` demonstrations (more would not be
    a slip of the hand).
    """
    out: set[tuple[int, int]] = set()
    for c in rules:
        cls = c.literals[0].related
        bad = np.flatnonzero(~_object_truth(truth, c))
        if not bad.size:
            continue
        scene_of = truth.objects(cls)[1]
        for b in bad.tolist():
            i = int(scene_of[b])
            nth = b - int(np.searchsorted(scene_of, i))          # the nth object of the class in scene i
            j = [x for x, o in enumerate(demos[i].objects) if o.cls == cls][nth]
            out.add((i, j))
    return out if len({i for i, _ in out}) <= k else set()


def _touch_free_candidates(truth: ObjectTruth, related, targets, k: int) -> list[tuple[str, str]]:
    """(A, B) for which "no A touches a B" holds on the demonstrations, but for ≤ k of them."""
    out = []
    for a in related:
        n = truth.count(a)
        if n == 0:
            continue
        scene_of = truth.objects(a)[1]
        for b in targets:
            touching = np.zeros(n, dtype=bool)
            for d in "NSEW":
                touching |= truth.vector(Literal("EC", d, a, b))
            if np.unique(scene_of[touching]).size <= k:
                out.append((a, b))
    return out


def _grounded(key: _Key, fixed: set[str]) -> bool:
    """A positive clause with a literal about the environment (a fixed target)."""
    return isinstance(key, Clause) and any(l.target in fixed for l in key.literals)


def _movable_classes(c: Clause, fixed: set[str]) -> set[str]:
    return {x for x in c.classes if x not in fixed}


def _text(c: Clause) -> str:
    return to_text(c)


def _conj_truth(truth: ObjectTruth, parts: Sequence[Clause]) -> np.ndarray:
    """Per object of the clauses' class: does it satisfy every one of ``parts``?"""
    v = _object_truth(truth, parts[0])
    for p in parts[1:]:
        v = v & _object_truth(truth, p)
    return v


def _stats(v: np.ndarray, scene_of: np.ndarray) -> tuple[int, int, int]:
    """(objects satisfying, objects violating, demonstrations violating) of a truth vector."""
    bad = ~v
    return int(v.sum()), int(bad.sum()), int(np.unique(scene_of[bad]).size)


def _overfit(c: Clause, truth: ObjectTruth, candidates: set[Clause], k: int) -> bool:
    """Literals of ``c`` that only objects of ≤ k demonstrations need, over a shorter candidate.

    When a shorter candidate φ ⊂ c holds on every object that c holds on except
    for objects of at most k demonstrations, the extra literals most likely
    excuse misplaced objects: φ, broken by those demonstrations, is the rule.
    """
    if len(c) < 2:
        return False
    cls = c.literals[0].related
    scene_of = truth.objects(cls)[1]
    full = _object_truth(truth, c)
    for size in range(1, len(c)):
        for sub in combinations(c.literals, size):
            phi = Clause(sub)
            if phi not in candidates:
                continue
            needs = full & ~_object_truth(truth, phi)
            # (none at all: c is not minimal, which happens once misplaced objects are set aside)
            if np.unique(scene_of[needs]).size <= k:
                return True
    return False


def _preferences(truth: ObjectTruth, null: ObjectTruth, literals, taken: set[Clause], s: ConditionalSettings,
                 threshold) -> list[tuple[Clause, int, int, float]]:
    """One-literal clauses that at least ``s.preference`` of the demonstrations obey, but not all.

    Scored on the demonstrations that obey them, against uniform scattering.
    """
    S = truth.n_scenes
    out = []
    for lit in literals:
        if lit.negated:
            continue
        c = Clause((lit,))
        if c in taken:
            continue
        v = truth.vector(lit)
        scene_of = truth.objects(lit.related)[1]
        has = np.bincount(scene_of, minlength=S) > 0
        bad = np.bincount(scene_of[~v], minlength=S) > 0
        ok = int((has & ~bad).sum())
        n = int(has.sum())
        if n == 0 or ok == n or ok < s.preference * n:
            continue
        f = _fraction(null, c)
        if f is None:
            continue
        keep = np.isin(scene_of, np.flatnonzero(has & ~bad))
        score = _scene_capped_llr(v[keep], scene_of[keep], S, f, s.noise, s.epsilon, s.scene_cap)
        if score > threshold(c):
            out.append((c, ok, n, score))
    out.sort(key=lambda x: (-x[3], str(x[0])))
    return out
