"""``--method bayes``: the specification that best explains the demonstrations under one generative model.

The model is :mod:`parcc.infer.model` (demonstrations drawn from q₀
restricted to φ, objects misplaced with probability η, a prior of ``cost``
nats per literal); q₀'s places are :mod:`parcc.infer.positions`; the search
is :mod:`parcc.infer.search`.  Candidates are Algorithm 1's
(:func:`parcc.infer.conditional.robust_candidates`: from all demonstrations,
and from all but one from 6 demonstrations on, so that a rule one slip breaks
is still proposed; whether it is kept is the likelihood's business), less
those with an idle literal (:func:`parcc.infer.candidates.idle_literals`: one
that keeps objects only where its target is absent says nothing about where
they went).

q₀'s contact habit ρ (and ρ_f, for rules about fixed objects alone) is the
model's too: the demonstrations are draws from q₀ restricted to φ, so ρ is
estimated with φ, not before it.  q₀ starts uniform (ρ = 0); after a search,
ρ is re-estimated by maximum likelihood under the clauses found
(:func:`parcc.infer.search.habit_profile`: the contacts the rules explain are
no habit), and φ is searched again, until the data no longer reject the
current ρ (:data:`HABIT_INTERVAL`) or :data:`REFITS` times.  With the
person's unprompted arrangements ρ is read from them (they keep no rules).

The search reads evidence one object at a time, with the others where the
person put them.  For a clause between movable classes that counts one
configuration of the targets once per related object, so every accepted one
is judged again on whole arrangements drawn from q₀ restricted to the rest of
φ (:mod:`parcc.infer.joint`, the size principle per scene) and dropped when it
does not pay its prior there.  Those draws carry q₀'s *kin habit* ρ_k too (an
object put against another of its class already down): estimated once φ is
found (:func:`parcc.infer.search.kin_profile`, moving from 0 only when the
data reject 0 by :data:`HABIT_INTERVAL`), or from the unprompted arrangements.
The search leaves it out: with the rest of the class held where the person
piled it, the pile would explain itself, a stack on the floor as well as one
anywhere (docs/inference.md, "Session 14").

Every number the search decides by comes from the model: no thresholds
beyond the prior's cost (and ρ's likelihood interval), no evidence cap, no
set-aside.  The confidence of a clause is
the posterior probability that it holds (:func:`holds_probability`): the
logistic of its posterior log-odds when last judged, or, if it is no rule,
the chance that its objects keep it anyway.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ..logic.ast import Clause, Spec
from ..scene import Scene
from .candidates import without_idle
from .conditional import robust_candidates
from .joint import SceneDraws, judge
from .model import BayesSettings, posterior, prior_cost
from .positions import HABIT_GRID, Layout, estimate_habit, grid_step
from .progress import checkpoint
from .result import Preference, ScoredClause
from .search import (
    Hypothesis,
    Scored,
    SearchTrace,
    Unprompted,
    given_for,
    habit_profile,
    kin_profile,
    never_touches,
    part_chance,
    scene_share,
    search,
)
from .support import scene_name
from .templates import Template
from .truth import ObjectTruth

__all__ = ["BayesRun", "infer_bayes", "statements"]

#: The most times ρ is estimated again under the clauses found and φ searched again (a bound on time: on
#: development seeds 0-79 ρ was stable after at most two).
REFITS = 3
#: ρ moves only when the data reject its current value: its log-likelihood this far below the best (nats;
#: the half-nat likelihood interval, about one standard error of a regular estimate).
HABIT_INTERVAL = 0.5


@dataclass(frozen=True)
class BayesRun:
    """What one run of the Bayesian method found."""

    spec: Spec
    scored: list[ScoredClause]
    candidates: int
    rounds: int
    dropped: int
    step: float
    seconds: float
    habit: float = 0.0       # ρ: q₀'s share of mass on contact places, estimated
    noise: float = 0.02      # η as used (at least 1 - S with --support S)
    preferences: list[Preference] = field(default_factory=list)   # habits, with unprompted arrangements
    unprompted: int = 0      # how many unprompted arrangements were given
    habit_fixed: float = 0.0  # ρ_f: the same on places touching a fixed object (rules about fixed objects alone)
    refits: int = 0          # how many times ρ was estimated again under the clauses found, and φ searched again
    scene_dropped: int = 0   # accepted clauses between movable classes that their scene-level evidence refused
    habit_kin: float = 0.0   # ρ_k: the scene draws' share of mass on places touching their kin, estimated
    # with ``start``: its statements that each paid their prior given the others, before the rounds
    start_kept: Spec | None = None
    # accepted clauses between movable classes that the scene reading could not judge (too few draws keep the
    # rules they are judged given): they stand on the per-object reading
    scene_unjudged: tuple[Clause, ...] = ()


def _hypotheses(cands: Sequence[Clause], related: Sequence[str], targets: Sequence[str], fixed: frozenset[str],
                negation: bool, s: BayesSettings) -> list[Hypothesis]:
    def cost(c: Clause) -> float:
        return prior_cost(len(c), s)

    out: list[Hypothesis] = []
    box: dict[str, list[Clause]] = {}
    for c in cands:
        out.append(Hypothesis((c,), "clause", cost(c)))
        if len(c) == 1 and c.literals[0].target in fixed:
            box.setdefault(c.literals[0].related, []).append(c)
    for _, units in sorted(box.items()):
        if len(units) > 1:
            # "the class keeps to the region these fixed objects bound": one statement, charged as one literal
            out.append(Hypothesis(tuple(sorted(units, key=str)), "box", prior_cost(1, s)))
    if negation:
        # "no A touches a B": one statement, charged as one literal
        touch = prior_cost(1, s)
        for a in related:
            for b in targets:
                out.append(never_touches(a, b, touch))
    return out


def statements(spec: Spec, fixed: frozenset[str], s: BayesSettings) -> list[Hypothesis]:
    """The clauses of ``spec`` as the search states them (:func:`_hypotheses`): a class's unit clauses about
    fixed objects as one "box" statement, the four ``!EC_d(A, B)`` of one pair as "never touches", every other
    clause on its own."""
    box: dict[str, list[Clause]] = {}
    never: dict[tuple[str, str], list[Clause]] = {}
    for c in spec.clauses:
        lit = c.literals[0]
        if len(c) == 1 and lit.target in fixed and not lit.negated:
            box.setdefault(lit.related, []).append(c)
        elif len(c) == 1 and lit.negated and lit.kind == "EC":
            never.setdefault((lit.related, lit.target), []).append(c)
    out: list[Hypothesis] = []
    grouped: set[Clause] = set()
    for units in box.values():
        if len(units) > 1:
            out.append(Hypothesis(tuple(sorted(units, key=str)), "box", prior_cost(1, s)))
            grouped.update(units)
    for (a, b), parts in never.items():
        if len({lit.direction for c in parts for lit in c.literals}) == 4:
            out.append(never_touches(a, b, prior_cost(1, s)))
            grouped.update(parts)
    out += [Hypothesis((c,), "clause", prior_cost(len(c), s)) for c in spec.clauses if c not in grouped]
    return out


def infer_bayes(
    demos: Sequence[Scene],
    related: Sequence[str],
    targets: Sequence[str],
    *,
    settings: BayesSettings | None = None,
    template: Template | None = None,
    negation: bool = True,
    unprompted: Sequence[Scene] | None = None,
    start: Spec | None = None,
) -> BayesRun:
    """Run the Bayesian method on the demonstrations.

    ``unprompted``: the person's arrangements of the same classes made with no
    rules to keep (the study's training demonstrations; ``--nonspec``).  q₀'s
    contact habit ρ is then estimated from them, and each hypothesis may also
    be a habit of the person's (:func:`parcc.infer.model.rule_log_odds`): a
    clause they keep unprompted as often as in the demonstrations is reported
    as a preference, not a rule.

    ``start``: a specification φ begins with instead of nothing (:func:`statements`: its clauses as the
    search states them), judged as the search judges what it took; what the demonstrations add or drop is
    the result (``bench/bench_fidelity.py``'s ``bayes+truth`` starts at a generated case's truth).
    """
    t0 = time.perf_counter()
    s = settings or BayesSettings()
    if s.support < 1:
        # rules broken in up to 1 - S of the demonstrations: objects are misplaced at least that often
        s = replace(s, noise=max(s.noise, 1.0 - s.support))
    tpl = (template or Template.named("paper")).with_negation(False)
    k = 1 if len(demos) >= 6 else 0
    checkpoint("candidate clauses")
    truth = ObjectTruth(demos)       # read by both
    cands = without_idle(robust_candidates(demos, tpl, related, targets, s.max_length, k, truth), truth)
    fixed = frozenset(o.cls for d in demos for o in d.objects if o.fixed)
    checkpoint("the places each object could have taken")
    step = grid_step(list(demos), s.cells)
    layouts = [Layout(d, step, s.cells) for d in demos]
    null = Unprompted([Layout(d, step, s.cells) for d in unprompted]) if unprompted else None
    # unprompted, the person kept no rules: ρ is theirs; else q₀ starts uniform and ρ is estimated with φ
    habit = (estimate_habit(null.layouts), estimate_habit(null.layouts, fixed_only=True)) if null else (0.0, 0.0)
    _set_habit(layouts + list(null.layouts if null else []), habit)
    hyps = _hypotheses(cands, related, targets, fixed, negation, s)
    begin = statements(start, fixed, s) if start is not None else []
    accepted, last, trace, habit, cache, refits = _search_with_habit(hyps, layouts, fixed, related, s, null, habit,
                                                                     begin)
    start_kept = Spec(tuple(trace.started)) if start is not None else None
    kin = _kin_habit(accepted, layouts, related, s, null, cache)
    for lay in layouts:
        lay.habit_kin = kin
    accepted, last, trace, refused, unjudged = _judged_as_scenes(hyps, accepted, last, trace, layouts, fixed, s,
                                                                 null, cache, begin)
    kept = set(accepted)
    # the search's cache: its packed readings give each demonstration's objects that keep a clause at once
    rows = [_audited(_row(c, last[c], c in kept, trace.stated.get(c),
                          part_chance(c, last[c], accepted, layouts, fixed, s, cache)), demos, layouts, cache)
            for c in sorted(last, key=str)]
    spec = Spec(tuple(sorted(kept, key=str)))
    prefs = _habits(last, kept, layouts, cache) if null else []
    return BayesRun(spec, rows, len(hyps), trace.rounds, trace.dropped, step, time.perf_counter() - t0, habit[0],
                    s.noise, prefs, len(unprompted or ()), habit[1], refits, refused, kin, start_kept,
                    tuple(sorted(unjudged, key=str)))


def _between_movable(c: Clause, fixed: frozenset[str]) -> bool:
    return all(lit.target not in fixed and not lit.negated for lit in c.literals)


def _scene_check(accepted: list[Clause], last: dict[Clause, Scored], trace: SearchTrace,
                 layouts: Sequence[Layout], fixed: frozenset[str], s: BayesSettings
                 ) -> tuple[list[Clause], list[Clause]]:
    """Every accepted clause between movable classes judged again by its scene-level evidence given the rest
    (:mod:`parcc.infer.joint`): (the clauses kept, those it kept without a verdict).  Those that do not pay
    their prior there are dropped; those the draws cannot judge (too few keep the rules they are judged
    given) stand on the per-object reading."""
    checked = [c for c in accepted if c not in trace.stated and _between_movable(c, fixed)]
    if not checked:
        return accepted, []
    draws = SceneDraws(layouts, [c for c in accepted if all(lit.target in fixed for lit in c.literals)])
    checks = []
    for c in checked:
        h = Hypothesis((c,), "clause", prior_cost(len(c), s))
        rest = [x for x in given_for([x for x in accepted if x != c], h, fixed)
                if any(lit.target not in fixed for lit in x.literals)]
        checks.append((c, rest, h.cost))
    out, unjudged = list(accepted), []
    for v, (c, _, cost) in zip(judge(checks, draws, s.noise), checks, strict=True):
        if v.kept is False:
            # the evidence read (all of it could not pay the prior): the confidence is at most this
            last[c] = replace(last[c], log_ratio=v.log_ratio, log_odds=v.log_ratio - cost)
            out.remove(c)
        elif v.kept is None:
            unjudged.append(c)
    return out, unjudged


#: The most times φ is searched again after its scene reading refuses clauses (each time bars at least one).
AGAIN = 3


def _judged_as_scenes(hyps: Sequence[Hypothesis], accepted: list[Clause], last: dict[Clause, Scored],
                      trace: SearchTrace, layouts: Sequence[Layout], fixed: frozenset[str], s: BayesSettings,
                      null: Unprompted | None, cache: dict, start: Sequence[Hypothesis] = ()
                      ) -> tuple[list[Clause], dict[Clause, Scored], SearchTrace, int, list[Clause]]:
    """φ once its clauses between movable classes have been judged on whole scenes (:func:`_scene_check`):
    (accepted, last scores, trace, how many clauses were refused, the accepted ones the draws could not judge).

    A refused clause may have explained away a rule while it stood (a row of
    tools held where it is pins each tool, and "every tool is west of every
    cup" was pruned given it). So φ is searched again without the hypotheses
    that name a refused clause, as the search would have gone had the scene
    reading been its judgement from the start, and the new φ judged again, at
    most :data:`AGAIN` times.
    """
    refused: set[Clause] = set()
    for passes in range(AGAIN + 1):
        kept, unjudged = _scene_check(accepted, last, trace, layouts, fixed, s)
        now = set(accepted) - set(kept)
        refused |= now
        if not now or passes == AGAIN:
            break
        barred = [h for h in hyps if not refused & set(h.clauses)]
        begin = [h for h in start if not refused & set(h.clauses)]
        accepted, again, trace2 = search(barred, layouts, fixed, s, lambda c: prior_cost(len(c), s), null=null,
                                         cache=cache, start=begin)
        trace2.rounds += trace.rounds
        trace2.dropped += trace.dropped
        last, trace = {**last, **again}, trace2
    return kept, last, trace, len(refused), unjudged


def _kin_habit(accepted: Sequence[Clause], layouts: Sequence[Layout], related: Sequence[str], s: BayesSettings,
               null: Unprompted | None, cache: dict) -> float:
    """ρ_k, q₀'s kin habit (:func:`parcc.infer.search.kin_profile`): from the unprompted arrangements where
    there are any (they keep no rules), else from the demonstrations under the clauses found."""
    if null is not None:
        return _refit(0.0, kin_profile([], null.layouts, related, s.noise, null.cache))
    return _refit(0.0, kin_profile(accepted, layouts, related, s.noise, cache))


def _set_habit(layouts: Sequence[Layout], habit: tuple[float, float]) -> None:
    for lay in layouts:
        lay.habit, lay.habit_fixed = habit


def _search_with_habit(hyps: Sequence[Hypothesis], layouts: Sequence[Layout], fixed: frozenset[str],
                       related: Sequence[str], s: BayesSettings, null: Unprompted | None,
                       habit: tuple[float, float], start: Sequence[Hypothesis] = ()
                       ) -> tuple[list[Clause], dict[Clause, Scored], SearchTrace, tuple[float, float], dict, int]:
    """φ and ρ by turns (module docstring): (accepted, last scores, trace, (ρ, ρ_f), the last search's cache,
    how many times ρ moved)."""
    cache: dict = {}
    refits = 0
    while True:
        accepted, last, trace = search(hyps, layouts, fixed, s, lambda c: prior_cost(len(c), s), null=null,
                                       cache=cache, start=start)
        if null is not None or refits == REFITS:
            return accepted, last, trace, habit, cache, refits
        again = tuple(_refit(h, habit_profile(accepted, layouts, related, only, s.noise, cache))
                      for h, only in zip(habit, (False, True), strict=True))
        if again == habit:
            return accepted, last, trace, habit, cache, refits
        habit, refits = (again[0], again[1]), refits + 1
        _set_habit(layouts, habit)
        # what does not depend on ρ is kept: the places, the readings, where φ holds
        cache = {k: v for k, v in cache.items() if k[0] not in ("score", "part chances")}


def _refit(current: float, profile: np.ndarray) -> float:
    """The ρ of :data:`HABIT_GRID` that ``profile`` (log-likelihoods) favours, or ``current`` while the data
    do not reject it (:data:`HABIT_INTERVAL`)."""
    at = int(np.argmin(np.abs(HABIT_GRID - current)))
    best = int(np.argmax(profile))
    return current if profile[best] - profile[at] <= HABIT_INTERVAL else float(HABIT_GRID[best])


def _habits(last: dict[Clause, Scored], kept: set[Clause], layouts: Sequence[Layout],
            shares: dict) -> list[Preference]:
    """The clauses left out as the person's habits: they would pay their prior as rules against chance, and
    were they no rule, a habit explains them better than chance (P(habit | not a rule) > 1/2); with the share
    of the unprompted arrangements' objects keeping them; ``shares``: where the scene shares are kept (the
    search's cache)."""
    out: list[Preference] = []
    seen: set[Hypothesis] = set()
    for c, x in sorted(last.items(), key=lambda kv: str(kv[0])):
        h = x.hypothesis
        if c in kept or h in seen or x.habit is None or x.habit <= 0.5 or x.log_ratio - h.cost <= 0:
            continue
        seen.add(h)
        k, n = x.unprompted or (0, 0)
        for part in h.clauses:
            _, broken = scene_share(part, layouts, shares)
            out.append(Preference(part, len(layouts) - len(broken), len(layouts), round(x.log_ratio - h.cost, 3),
                                  unprompted=k / n if n else 0.0, statement=h.clauses))
    return out


def _audited(row: ScoredClause, demos: Sequence[Scene], layouts: Sequence[Layout], cache: dict) -> ScoredClause:
    """A kept clause that some demonstrations break, with its share and those demonstrations (to audit)."""
    if not row.kept:
        return row
    share, broken = scene_share(row.clause, layouts, cache)
    if not broken:
        return row
    return replace(row, scene_share=share, broken_demos=len(broken),
                   broken_in=tuple((i, scene_name(demos, i)) for i in broken))


def _row(c: Clause, x: Scored, kept: bool, stated: str | None, chance: float) -> ScoredClause:
    """The row of one clause; ``null`` is the kind of hypothesis it was accepted with when that stated several
    clauses ("box", "never touches"), else the kind it was last judged as; ``chance``: its own
    (:func:`parcc.infer.search.part_chance`)."""
    lo = x.log_odds
    p = math.exp(-min(x.log_ratio, 745.0)) if x.log_ratio > 0 else 1.0
    kind = stated if kept and stated else x.hypothesis.kind
    return ScoredClause(c, p, None, x.satisfied, 0, kept, (), lo, 0.0, x.violating, 0, kind,
                        holds=holds_probability(lo, chance))


def holds_probability(log_odds: float, chance: float) -> float:
    """P(a clause holds on arrangements like the demonstrations'): it is a rule (posterior σ(log-odds)), or it
    is not and every object keeps it anyway where q₀ puts it and φ holds (``exp(chance)``; 1 where φ implies it).

    The confidence the result reports: "holds" is what a user (and the benchmark's calibration) asks about;
    a clause that the accepted rules imply has no evidence of its own as a rule, yet holds.

    >>> holds_probability(0.0, -math.inf), holds_probability(-50.0, 0.0)
    (0.5, 1.0)
    """
    r = posterior(log_odds)
    return r + (1.0 - r) * math.exp(chance)
