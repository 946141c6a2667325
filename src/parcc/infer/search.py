"""The search of ``--method bayes``: grow φ by the hypothesis with the best posterior, prune what the rest explains.

A *hypothesis* is a set of clauses judged together, so that rules whose
evidence lies in their conjunction can be found:

* one candidate clause (Algorithm 1's, from all demonstrations or all but a
  few: noise is the likelihood's business, not the candidates');
* a class's *rules about the box*: every unit clause with a fixed target that
  the class's objects keep (each wall rule alone leaves most places; together
  "inside the box" leaves few);
* "no A touches a B": the four ``!EC_d(A, B)`` at once.

Each round scores every hypothesis against φ (:func:`score`), accepts the
best while its posterior log-odds is positive (with every other passing one
that shares no movable class with a better one taken: it is judged given
clauses among its own classes, so what was just taken cannot change it), then scores each accepted
clause about the same classes against the rest of φ and drops it when its
posterior log-odds given the rest is no longer positive (the rest explains
its objects, or what evidence is left does not pay its prior; a part of a box
or "never touches" statement only when the rest leaves its objects no place
that breaks it).  When no hypothesis passes, a disjunction gives way to a
part of it that the posterior prefers (:func:`_shrink`), and a clause to a
candidate of one literal more that contains it (:func:`_widen`): a round
never weighs an accepted clause against one that it implies or that implies
it.  A hypothesis is judged given only the accepted
clauses among its own classes and the fixed ones: a rule about oranges and
the walls must not be explained away by cans that a new inventory may not
have (SPEC.md §8).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..logic.ast import Clause, Literal
from .model import BayesSettings, habit_log_ratio, log_ratios, rule_log_odds
from .places import ClassPlaces
from .positions import HABIT_GRID, Layout
from .progress import checkpoint

__all__ = ["Hypothesis", "Scored", "Unprompted", "part_chance", "scene_share", "score", "search"]


@dataclass(frozen=True)
class Hypothesis:
    """Clauses judged together (all about one related class)."""

    clauses: tuple[Clause, ...]
    kind: str               # "clause", "box" or "never touches"
    cost: float = 0.0       # the prior's charge, in nats (parcc.infer.model.prior_cost)

    @property
    def related(self) -> str:
        return self.clauses[0].literals[0].related

    @cached_property
    def classes(self) -> frozenset[str]:
        return frozenset(c for cl in self.clauses for c in cl.classes)

    @property
    def length(self) -> int:
        return sum(len(c) for c in self.clauses)

    @cached_property
    def _hash(self) -> int:
        return hash((self.clauses, self.kind, self.cost))

    def __hash__(self) -> int:     # a cache key many times over: hashed once
        return self._hash


@dataclass(frozen=True)
class Scored:
    """A hypothesis with its evidence."""

    hypothesis: Hypothesis
    log_ratio: float        # the data's log likelihood ratio, summed over objects
    log_odds: float         # minus the prior's cost
    satisfied: int          # objects that keep it
    violating: int          # objects that break it (and keep φ)
    # log P(every object judged would keep it by chance, placed by q₀ where φ holds): ≤ 0, 0 when φ implies it
    chance: float = 0.0
    # with unprompted arrangements: P(a habit of the person's | everything, not a rule), against chance
    habit: float | None = None
    unprompted: tuple[int, int] | None = None   # (keep it, keep φ): objects of the unprompted arrangements


def _targets(c: Clause) -> set[str]:
    return {lit.target for lit in c.literals}


def given_for(accepted: Sequence[Clause], h: Hypothesis, fixed: frozenset[str]) -> tuple[Clause, ...]:
    """The accepted clauses a hypothesis is judged given.

    A rule about the box (fixed targets only) is judged given the class's other
    rules about the box alone: with the other objects of its class held where
    they are, a stack inside the box would explain "inside the box" away, though
    the stack as a whole could sit anywhere.  Any other rule is judged given the
    accepted clauses among its own classes and the fixed ones.
    """
    return _bearing_on(_bearing_key(h, fixed), fixed, accepted)


def _bearing_key(h: Hypothesis, fixed: frozenset[str]) -> tuple[str, str | frozenset[str]]:
    """What decides which accepted clauses ``h`` is judged given: a rule about the box, its related class;
    any other, the classes it may mention (its own and the fixed ones)."""
    if all(_targets(x) <= fixed for x in h.clauses):
        return ("box", h.related)
    return ("classes", h.classes | fixed)


def _bearing_on(key: tuple[str, str | frozenset[str]], fixed: frozenset[str],
                clauses: Iterable[Clause]) -> tuple[Clause, ...]:
    """Those of ``clauses`` that a hypothesis of :func:`_bearing_key` ``key`` is judged given (:func:`given_for`),
    in order."""
    kind, what = key
    if kind == "box":
        return tuple([c for c in clauses if c.literals[0].related == what and _targets(c) <= fixed])
    assert isinstance(what, frozenset)
    return tuple([c for c in clauses if c.classes <= what])


class _Givens:
    """:func:`given_for` for many hypotheses and one state of φ: those alike in :func:`_bearing_key` (a round
    scores hundreds of hypotheses about a few sets of classes) are judged given the same clauses, found once.

    ``changed``: the clauses accepted or dropped last round, and :meth:`touched` whether one bears on ``h``;
    ``keys``: each hypothesis's :func:`_bearing_key`, kept from round to round.
    """

    def __init__(self, accepted: Sequence[Clause], fixed: frozenset[str], changed: set[Clause] | None,
                 keys: dict[Hypothesis, tuple[str, str | frozenset[str]]]):
        self.accepted, self.fixed, self.changed, self.keys = accepted, fixed, changed, keys
        self._given: dict[tuple[str, str | frozenset[str]], tuple[Clause, ...]] = {}
        self._touched: dict[tuple[str, str | frozenset[str]], bool] = {}
        self._by_related: dict[str, list[int]] | None = None     # the places in ``accepted`` of each class's clauses

    def _key(self, h: Hypothesis) -> tuple[str, str | frozenset[str]]:
        key = self.keys.get(h)
        if key is None:
            key = self.keys[h] = _bearing_key(h, self.fixed)
        return key

    def of(self, h: Hypothesis) -> tuple[Clause, ...]:
        """The accepted clauses ``h`` is judged given."""
        key = self._key(h)
        hit = self._given.get(key)
        if hit is None:
            hit = self._given[key] = _bearing_on(key, self.fixed, self._about(key))
        return hit

    def _about(self, key: tuple[str, str | frozenset[str]]) -> list[Clause]:
        """The accepted clauses about a class that a hypothesis of ``key`` may mention, in order: only those can
        bear on it (:func:`_bearing_on`), and they are a few of φ's."""
        if self._by_related is None:
            self._by_related = {}
            for n, c in enumerate(self.accepted):
                self._by_related.setdefault(c.literals[0].related, []).append(n)
        _, what = key
        names = (what,) if isinstance(what, str) else what       # a box rule's class, or the classes it may mention
        places = sorted(n for r in names for n in self._by_related.get(r, ()))
        return [self.accepted[n] for n in places]

    def touched(self, h: Hypothesis) -> bool:
        """Whether a clause of ``changed`` is among those ``h`` is judged given."""
        key = self._key(h)
        hit = self._touched.get(key)
        if hit is None:
            hit = self._touched[key] = bool(_bearing_on(key, self.fixed, self.changed or ()))
        return hit


def score(h: Hypothesis, accepted: Sequence[Clause], layouts: Sequence[Layout], fixed: frozenset[str],
          s: BayesSettings, cache: dict, null: Unprompted | None = None,
          given: tuple[Clause, ...] | None = None) -> Scored:
    """The posterior log-odds that ``h`` belongs to φ, given the accepted clauses among its classes.

    Every object of the related class at once (:class:`ClassPlaces`): its places
    keeping φ (``phi``) and keeping h as well, q₀'s masses of both, and the
    log ratio of :func:`object_log_ratio` per object, summed.  With the
    person's unprompted arrangements (``null``), h may instead be a habit of
    theirs (:func:`parcc.infer.model.rule_log_odds`).  ``given``: :func:`given_for` of ``accepted``, when known.
    """
    given = _restricting(h.related, given_for(accepted, h, fixed) if given is None else given)
    key = ("score", h, given)
    hit = cache.get(key)
    if hit is not None:
        return hit
    m_c, m_phi, ok, judged = _masses(h, given, layouts, fixed, cache)
    shared = _traits(h, fixed, cache)[1]
    pick = judged if given else slice(None)       # given nothing, every object is judged: the same values
    mc, mp, keeps = m_c[pick], m_phi[pick], ok[pick]
    total = float(log_ratios(mc, mp, keeps, s.noise).sum()) * shared
    sat = int(np.count_nonzero(keeps))
    viol = (int(np.count_nonzero(judged)) if given else len(judged)) - sat
    chance = _chance(mc, mp, slice(None)) * shared
    if null is None:
        out = cache[key] = Scored(h, total, total - h.cost, sat, viol, chance=chance)
        return out
    # unprompted, the person kept no rules: how often they keep h is read from every object, φ or not
    n_c, n_phi, n_ok, n_judged = _masses(h, (), null.layouts, fixed, null.cache)
    k, n = int((n_ok & n_judged).sum()), int(n_judged.sum())
    before = habit_log_ratio(n_ok[n_judged], n_c[n_judged], n_phi[n_judged], 0.5, 0.5) * shared
    after = habit_log_ratio(ok[judged], m_c[judged], m_phi[judged], 0.5 + k, 0.5 + n - k) * shared
    odds, habit = rule_log_odds(total, before, after, h.cost)
    out = cache[key] = Scored(h, total, odds, sat, viol, habit=habit, unprompted=(k, n), chance=chance)
    return out


def _restricting(cls: str, given: tuple[Clause, ...]) -> tuple[Clause, ...]:
    """The clauses of ``given`` that may restrict where an object of class ``cls`` goes (those that mention the
    class: about it, or with it as a target), or the first of them when none does.

    φ holds at every place of such an object for any other clause (:meth:`ClassPlaces.holds`), so φ given
    these is φ given all, and so is a score: the rounds judge one hypothesis given many sets of clauses that
    differ in those alone.  One is kept when none restricts: given no clause at all, φ is no condition
    (q₀'s mass one, every object judged), a float apart from q₀'s mass of every place.
    """
    mine = tuple([c for c in given if cls in c.classes])
    return mine or given[:1]


def _masses(h: Hypothesis, given: Sequence[Clause], layouts: Sequence[Layout], fixed: frozenset[str],
            cache: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(m_c, m_φ, keeps h as placed, judged: keeps φ as placed) for every object of h's related class."""
    cp = _places(layouts, h.related, cache)
    own = cp.clause(h.clauses[0])
    for c in h.clauses[1:]:
        own = own & cp.clause(c)
    m_c, m_phi, judged = _on_phi(cp, own, given, layouts, _traits(h, fixed, cache)[0], cache)
    return m_c, m_phi, cp.first(own), judged


def _on_phi(cp: ClassPlaces, bits: np.ndarray, given: Sequence[Clause], layouts: Sequence[Layout], about_fixed: bool,
            cache: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q₀'s mass of the places of ``bits`` where φ holds, that of φ, judged: keeps φ as placed) for the objects
    of ``cp``, φ the clauses ``given``; ``bits`` (words,), or (k, words) and the first a row for each.
    ``about_fixed``: :func:`_traits`' first."""
    rho = layouts[0].habit_fixed if about_fixed else layouts[0].habit
    if given:
        phi, m_phi, judged = _phi(cp, given, layouts, rho, about_fixed, cache)
        return cp.mass(phi & bits, rho, about_fixed), m_phi, judged
    # q₀'s weights sum to one
    return cp.mass(bits, rho, about_fixed), np.ones(len(cp)), np.ones(len(cp), dtype=bool)


def _traits(h: Hypothesis, fixed: frozenset[str], cache: dict) -> tuple[bool, float]:
    """(about fixed objects alone, :func:`_shared`) of ``h`` (kept: a hypothesis is scored many times).

    A rule about fixed objects alone is judged with the habit of touching fixed objects: held where
    they are, the other movable objects would pull the mass to wherever the person piled them.
    """
    key = ("traits", h)
    hit = cache.get(key)
    if hit is None:
        about = all(_targets(c) <= fixed and not any(l.negated for l in c.literals) for c in h.clauses)
        hit = cache[key] = (about, _shared(h))
    return hit


def _chance(m_c: np.ndarray, m_phi: np.ndarray, judged: np.ndarray | slice) -> float:
    """log P(every object judged keeps the hypothesis by chance, placed by q₀ where φ holds)."""
    return float(_chance_terms(m_c, m_phi, judged).sum())


def _chance_terms(m_c: np.ndarray, m_phi: np.ndarray, judged: np.ndarray | slice) -> np.ndarray:
    """log(m_c / m_φ) of each object judged, whose sum is :func:`_chance`; a row for each row of ``m_c``."""
    with np.errstate(divide="ignore"):
        return np.log(m_c[..., judged] / m_phi[judged])


def _phi(cp: ClassPlaces, given: Sequence[Clause], layouts: Sequence[Layout], rho: float, about_fixed: bool,
         cache: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(where φ holds, q₀'s mass of it, judged: keeps φ as placed) for the objects of ``cp``, φ the clauses
    ``given`` (kept: the hypotheses about one class are judged given the same few sets of clauses)."""
    key = ("phi", cp.cls, tuple(given), rho, about_fixed)
    hit = cache.get(key)
    if hit is None:
        phi = cp.holds(given[0], _satisfying(layouts, given[0], cache))
        for c in given[1:]:
            phi = phi & cp.holds(c, _satisfying(layouts, c, cache))
        # an object that breaks φ as placed is misplaced under φ already: no evidence either way
        hit = cache[key] = (phi, cp.mass(phi, rho, about_fixed), cp.first(phi))
    return hit


def habit_profile(accepted: Sequence[Clause], layouts: Sequence[Layout], classes: Sequence[str], fixed_only: bool,
                  noise: float, cache: dict) -> np.ndarray:
    """The log-likelihood of every movable object of ``classes`` as placed, at each ρ of :data:`HABIT_GRID`.

    The model's, one object at a time with the others where they are (the pseudo-likelihood of
    :func:`score`): with chance 1 - η the object is drawn from q₀ restricted to φ, the accepted clauses
    that mention its class, else from q₀ alone.  An object that a rule makes touch (every place φ leaves it
    is a contact) says nothing about ρ: the contacts the rules explain are no habit.  Given no clauses it
    is :func:`parcc.infer.positions.estimate_habit`'s, up to a constant.  ``fixed_only``: ρ_f's, the habit of
    touching fixed objects.  The constant log η of an object that breaks φ as placed is left out.
    """
    rho = HABIT_GRID[:, None]
    total = np.zeros(HABIT_GRID.size)
    for cp, phi, keeps in _under_phi(accepted, layouts, classes, fixed_only, cache):
        own = cp.own_shares(fixed_only)
        held = cp.shares(phi, fixed_only)
        with np.errstate(divide="ignore"):
            placed = np.log((1 - rho) * own[0] + rho * own[1])
            kept = np.log((1 - noise) / ((1 - rho) * held[0] + rho * held[1]) + noise)
        total += placed.sum(axis=1) + np.where(keeps, kept, 0.0).sum(axis=1)
    return total


def _under_phi(accepted: Sequence[Clause], layouts: Sequence[Layout], classes: Sequence[str], fixed_only: bool,
               cache: dict) -> Iterator[tuple[ClassPlaces, np.ndarray, np.ndarray]]:
    """For each of ``classes`` with objects: (its places, where the accepted clauses about it hold, which of
    its objects keep them as placed), φ read at the ρ the search just used (its readings are kept)."""
    for cls in classes:
        cp = _places(layouts, cls, cache)
        if not len(cp):
            continue
        given = _restricting(cls, tuple(accepted))
        if given:
            rho_now = layouts[0].habit_fixed if fixed_only else layouts[0].habit
            phi, _, keeps = _phi(cp, given, layouts, rho_now, fixed_only, cache)
        else:
            phi, keeps = cp.valid, np.ones(len(cp), dtype=bool)
        yield cp, phi, keeps


def kin_profile(accepted: Sequence[Clause], layouts: Sequence[Layout], classes: Sequence[str], noise: float,
                cache: dict) -> np.ndarray:
    """The log-likelihood of every movable object of ``classes`` as placed, at each ρ_k of :data:`HABIT_GRID`.

    q₀'s kin habit: an object goes, with chance ρ_k, to a place touching
    another object of its class, else where q₀ at the layouts' ρ puts it:
    ``(1-ρ_k)·((1-ρ)·uniform + ρ·contact) + ρ_k·kin``, read as
    :func:`habit_profile` reads ρ (one object at a time, restricted to the
    accepted clauses about its class; an object that breaks them as placed
    says nothing).  An object with no kin places takes its uniform share.
    """
    rho, kin = layouts[0].habit, HABIT_GRID[:, None]
    total = np.zeros(HABIT_GRID.size)
    for cp, phi, keeps in _under_phi(accepted, layouts, classes, False, cache):
        own, held = cp.own_shares(), cp.shares(phi)
        with np.errstate(divide="ignore"):
            placed = np.log((1 - kin) * ((1 - rho) * own[0] + rho * own[1]) + kin * cp.kin_shares())
            mass = (1 - kin) * ((1 - rho) * held[0] + rho * held[1]) + kin * cp.kin_shares(phi)
            kept = np.log((1 - noise) / mass + noise)
        total += placed.sum(axis=1) + np.where(keeps, kept, 0.0).sum(axis=1)
    return total


@dataclass
class Unprompted:
    """The person's arrangements made with no rules to keep (``--nonspec`` for bayes), laid out as the demos."""

    layouts: Sequence[Layout]
    cache: dict = field(default_factory=dict)


_OPPOSITE = {"N": "S", "S": "N", "E": "W", "W": "E"}


def _shared(h: Hypothesis) -> float:
    """1/2 for a hypothesis that one relation between two objects of its class keeps for both, else 1.

    ``EC_E(A, A) | EC_W(A, A)``: a contact between two As keeps the clause
    for the one on the east (EC_E) and for the one on the west (EC_W).  Read
    one object at a time, the evidence of that one contact is counted for
    each of them; drawn as a scene, the pair touches once.  So too for the
    clauses of one hypothesis together: "no A touches another A"
    (``!EC_E(A, A)`` and ``!EC_W(A, A)`` among them) reads each pair that does
    not touch from both ends.
    """
    lits = {(l.kind, l.direction, l.negated) for c in h.clauses for l in c.literals if l.target == l.related}
    return 0.5 if any((k, _OPPOSITE[d], n) in lits for k, d, n in lits) else 1.0


def _places(layouts: Sequence[Layout], cls: str, cache: dict) -> ClassPlaces:
    key = ("places", cls)
    hit = cache.get(key)
    if hit is None:
        hit = cache[key] = ClassPlaces(layouts, cls)
    return hit


def _satisfying(layouts: Sequence[Layout], c: Clause, cache: dict) -> Callable[[int], np.ndarray]:
    """``d`` -> the objects of demonstration ``d`` that keep ``c`` as placed (kept in ``cache``).

    Where ``cache`` holds the packed readings of ``c``'s class (the search's), every demonstration's at once:
    the bits of the objects' own places (:meth:`ClassPlaces.first`), the same comparisons of the same floats
    as :meth:`Layout.satisfies`, which reads one demonstration at a time.
    """
    cp = cache.get(("places", c.literals[0].related))
    if cp is not None:
        return _satisfying_packed(cp, c, cache)

    def get(d: int) -> np.ndarray:
        key = ("held", d, c)
        hit = cache.get(key)
        if hit is None:
            hit = cache[key] = layouts[d].satisfies(c)
        return hit
    return get


def _satisfying_packed(cp: ClassPlaces, c: Clause, cache: dict) -> Callable[[int], np.ndarray]:
    """:func:`_satisfying` from the packed readings ``cp`` of ``c``'s class."""
    key = ("held packed", c)
    held = cache.get(key)
    if held is None:
        keeps = cp.first(cp.clause(c))
        held = cache[key] = {d: cp.layouts[d].by_class[cp.cls][keeps[part]] for d, part in cp.demos}
    none = np.zeros(0, np.intp)
    return lambda d: held.get(d, none)


def never_touches(related: str, target: str, cost: float) -> Hypothesis:
    """The four ``!EC_d(related, target)`` as one hypothesis."""
    return Hypothesis(tuple(Clause((Literal("EC", d, related, target, True),)) for d in "NSEW"), "never touches",
                      cost)


@dataclass
class SearchTrace:
    """What the search did (for the result's notes and settings)."""

    rounds: int = 0
    dropped: int = 0
    shrunk: int = 0          # disjunctions that gave way to a part of them
    widened: int = 0         # clauses that gave way to a wider candidate that contains them
    # the clauses accepted as parts of a statement of several ("box", "never touches"), and its kind
    stated: dict[Clause, str] = field(default_factory=dict)
    # the clauses of the statements begun with (search's ``start``) that paid their prior given the rest
    started: list[Clause] = field(default_factory=list)


#: Hypotheses scored between two checkpoints (a cancelled run stops within a fraction of a second).
CHECK_EVERY = 16


def search(hypotheses: Sequence[Hypothesis], layouts: Sequence[Layout], fixed: frozenset[str],
           s: BayesSettings, cost_of: Callable[[Clause], float],
           max_rounds: int = 200,
           null: Unprompted | None = None,
           cache: dict | None = None,
           start: Sequence[Hypothesis] = ()) -> tuple[list[Clause], dict[Clause, Scored], SearchTrace]:
    """Grow and prune φ, then narrow and widen its clauses; returns (accepted clauses, the last score of every clause,
    trace).

    ``null``: the person's unprompted arrangements, against which every hypothesis may be a habit.
    ``cache``: the scores and readings kept (the caller may go on with it: :func:`part_chance`).
    ``start``: statements φ begins with instead of nothing (a known specification, say), kept while each
    pays its prior given the rest (:func:`_started`), as a round takes a hypothesis.
    """
    cache = {} if cache is None else cache
    accepted: list[Clause] = []
    last: dict[Clause, Scored] = {}
    trace = SearchTrace()
    current: dict[Hypothesis, Scored] = {}
    block: set[Clause] = set()          # parts of an accepted statement of several clauses
    for h, x in _started(start, layouts, fixed, s, cache, null, trace):
        last.update((c, x) for c in h.clauses)
        trace.started.extend(h.clauses)
        accepted.extend(c for c in h.clauses if c not in accepted)
        if len(h.clauses) > 1:
            block.update(h.clauses)
            trace.stated.update((c, h.kind) for c in h.clauses)
    begun = set(accepted)
    pending = [h for h in hypotheses if not set(h.clauses) <= begun] if begun else list(hypotheses)
    changed: set[Clause] | None = None  # the clauses accepted or dropped last round
    while pending and trace.rounds < max_rounds:
        trace.rounds += 1
        scored = _score_all(pending, accepted, layouts, fixed, s, cache, trace.rounds, current, changed, null)
        held = set(accepted)
        for x in scored:
            for c in x.hypothesis.clauses:
                if c not in held:       # an accepted clause judged given itself says nothing: keep its own
                    last[c] = x
        taken = _take(scored, fixed)
        if not taken:
            break
        before = set(accepted)
        single: set[Clause] = set()
        for x in taken:
            new = [c for c in x.hypothesis.clauses if c not in accepted]
            accepted.extend(new)
            if len(new) == 1:
                single.update(new)
            if len(x.hypothesis.clauses) > 1:
                block.update(new)
                trace.stated.update((c, x.hypothesis.kind) for c in new)
        done = {x.hypothesis for x in taken}
        acc = set(accepted)
        pending = [h for h in pending if h not in done and not set(h.clauses) <= acc]
        touched = {c for x in taken for c in x.hypothesis.classes - fixed}
        trace.dropped += _prune(accepted, touched, single, layouts, fixed, s, cost_of, cache, last, block, null)
        changed = before ^ set(accepted)
    before = set(accepted)
    trace.shrunk = _shrink(accepted, layouts, fixed, s, cost_of, cache, last, null)
    trace.widened = _widen(accepted, hypotheses, layouts, fixed, s, cost_of, cache, last, block, null)
    if trace.shrunk or trace.widened:
        # what a stronger rule now explains (a longer clause that contains it, say) goes as in a round
        touched = {k for c in before ^ set(accepted) for k in c.classes - fixed}
        trace.dropped += _prune(accepted, touched, set(), layouts, fixed, s, cost_of, cache, last, block, null)
    return accepted, last, trace


def _started(start: Sequence[Hypothesis], layouts: Sequence[Layout], fixed: frozenset[str], s: BayesSettings,
             cache: dict, null: Unprompted | None, trace: SearchTrace) -> list[tuple[Hypothesis, Scored]]:
    """The statements of ``start`` that each pay their prior given the others kept, with that judgement: the
    one with the lowest posterior log-odds given the rest goes while that is not positive (one at a time,
    since what one explains may be another's evidence); ``trace.dropped`` counts them."""
    kept = list(dict.fromkeys(start))
    judged: list[Scored] = []
    while kept:
        judged = []
        for h in kept:
            rest = [c for o in kept if o is not h for c in o.clauses if c not in h.clauses]
            judged.append(score(h, rest, layouts, fixed, s, cache, null))
        worst = min(judged, key=lambda x: (x.log_odds, [str(c) for c in x.hypothesis.clauses]))
        if worst.log_odds > 0:
            break
        kept.remove(worst.hypothesis)
        trace.dropped += 1
    return [(x.hypothesis, x) for x in judged] if kept else []


def part_chance(c: Clause, x: Scored, accepted: Sequence[Clause], layouts: Sequence[Layout], fixed: frozenset[str],
                s: BayesSettings, cache: dict) -> float:
    """log P(every object keeps ``c`` by chance, placed by q₀ where φ holds), for ``c`` judged last as ``x``.

    ``x.chance`` is that of ``x``'s whole hypothesis; a part of a statement of
    several clauses ("no A touches a B": four) has its own, given the accepted
    clauses but itself: three parts of "never touches the south wall" that the
    box rules imply hold whatever becomes of the fourth.
    """
    h = x.hypothesis
    if len(h.clauses) == 1:
        return x.chance
    key = ("part chances", h, len(accepted))      # called once the search is over: accepted no longer changes
    chances = cache.get(key)
    if chances is None:
        # the parts have the statement's classes: they are judged given what it is judged given
        givens = cache.get(("givens", len(accepted)))
        if givens is None:
            givens = cache[("givens", len(accepted))] = _Givens(accepted, fixed, None, {})
        chances = cache[key] = _part_chances(h, givens.of(h), layouts, fixed, cache)
    return chances[c]


def _part_chances(h: Hypothesis, given: tuple[Clause, ...], layouts: Sequence[Layout], fixed: frozenset[str],
                  cache: dict) -> dict[Clause, float]:
    """:func:`part_chance` of each part of ``h``, judged given ``given`` but itself: the parts left the same
    clauses (those not among them, most often all) are read together, as the rows of one array."""
    cp = _places(layouts, h.related, cache)
    alike: dict[tuple[tuple[Clause, ...], bool], list[Hypothesis]] = {}
    held = set(given)
    for c in h.clauses:
        part = Hypothesis((c,), "clause", 0.0)
        rest = _restricting(h.related, tuple(o for o in given if o != c) if c in held else given)
        alike.setdefault((rest, _traits(part, fixed, cache)[0]), []).append(part)
    out: dict[Clause, float] = {}
    for (rest, about_fixed), parts in alike.items():
        bits = np.stack([cp.clause(part.clauses[0]) for part in parts])
        m_c, m_phi, judged = _on_phi(cp, bits, rest, layouts, about_fixed, cache)
        # a row per part, each summed as :func:`_chance` sums it
        for part, row in zip(parts, _chance_terms(m_c, m_phi, judged), strict=True):
            out[part.clauses[0]] = float(row.sum()) * _shared(part)
    return out


def _shrink(accepted: list[Clause], layouts: Sequence[Layout], fixed: frozenset[str], s: BayesSettings,
            cost_of: Callable[[Clause], float], cache: dict, last: dict[Clause, Scored],
            null: Unprompted | None = None) -> int:
    """A disjunction gives way to a part of it when the posterior prefers the stronger rule; how many did.

    Candidates are the minimal clauses that the demonstrations keep, so a
    rule that one or two misplaced objects break is proposed only with a
    literal that covers them by chance (``DR_E(ad, ad)``, vacuous on every
    screen with one ad, beside "north or south of the images").  For each
    accepted clause of two or more literals, each clause with one literal
    fewer is judged against the same rest of φ (the clauses its own classes
    are judged given), on the demonstrations where the literal left out can
    say something (:func:`_where_said`); the part whose posterior log-odds
    gains most over the whole's there replaces it, the objects it breaks then
    read as misplaced (η).  Longest and first in order first, until none
    gives way.
    """
    shrunk = 0
    caches: dict[tuple[int, ...], dict] = {}
    again = True
    while again:
        again = False
        for c in sorted((c for c in accepted if len(c) > 1), key=lambda c: (-len(c), str(c))):
            rest = [o for o in accepted if o != c]
            if s.support < 1 and _give_way(c, rest, accepted, layouts, fixed, s, cost_of, cache, last, null):
                shrunk += 1
                again = True
                break
            best: tuple[Clause, float] | None = None
            for lit in c.literals:
                sub = Clause(tuple(x for x in c.literals if x != lit))
                gain = _gain(sub, c, lit, rest, layouts, fixed, s, cost_of, cache, caches, null)
                if gain is None:
                    gain = math.inf           # the literal left out says nothing anywhere: the part is the rule
                if gain > 0 and (best is None or gain > best[1]):
                    best = (sub, gain)
            if best is not None:
                if best[0] in accepted:
                    accepted.remove(c)
                else:
                    accepted[accepted.index(c)] = best[0]
                h = Hypothesis((best[0],), "clause", cost_of(best[0]))
                last[best[0]] = score(h, rest, layouts, fixed, s, cache, null)
                shrunk += 1
                again = True
                break
    return shrunk


def _gain(new: Clause, old: Clause, lit: Literal, rest: Sequence[Clause], layouts: Sequence[Layout],
          fixed: frozenset[str], s: BayesSettings, cost_of: Callable[[Clause], float], cache: dict,
          caches: dict[tuple[int, ...], dict], null: Unprompted | None) -> float | None:
    """The posterior log-odds of ``new`` less those of ``old``, which differ by the literal ``lit``, both judged
    against the same ``rest`` of φ on the demonstrations where ``lit`` can say something (:func:`_where_said`;
    ``caches`` keeps the readings of each such subset); None where it says nothing anywhere."""
    where = _where_said(lit, layouts)
    if not where:
        return None
    lays = [layouts[d] for d in where]
    sub_cache = cache if len(where) == len(layouts) else caches.setdefault(where, {})
    h = Hypothesis((new,), "clause", cost_of(new))
    x = score(h, rest, lays, fixed, s, sub_cache, null)
    was = score(Hypothesis((old,), "clause", cost_of(old)), given_for(rest, h, fixed), lays, fixed, s, sub_cache, null)
    return x.log_odds - was.log_odds


def _widen(accepted: list[Clause], hypotheses: Sequence[Hypothesis], layouts: Sequence[Layout],
           fixed: frozenset[str], s: BayesSettings, cost_of: Callable[[Clause], float], cache: dict,
           last: dict[Clause, Scored], block: set[Clause], null: Unprompted | None = None) -> int:
    """An accepted clause gives way to a candidate of one literal more that contains it, when the posterior
    prefers the wider rule; how many did.

    The search adds the best hypothesis of a round, and after it a clause
    that it implies earns nothing (the size principle).  So once
    ``EC_N(Fork, ShelfLow)`` is in, ``EC_N(Fork, Fork) | EC_N(Fork, ShelfLow)``
    never competes with it, though judged against the same rest of φ it may
    be ahead: the narrow rule reads as misplaced the one fork the person
    stacked, and pays for it.  This is :func:`_shrink`'s judgement the other
    way, made the same way: each clause the search accepted on its own (not a
    part of a statement of several) against each wider candidate, on the
    demonstrations where the literal added can say something
    (:func:`_where_said`); the one that gains most replaces it.  With ``--support S`` below 1, a
    narrow rule that holds on S of them stays, as :func:`_give_way` leaves it.
    """
    wider: dict[str, list[Clause]] = {}
    for h in hypotheses:
        if h.kind == "clause" and len(h.clauses) == 1 and len(h.clauses[0]) > 1:
            wider.setdefault(h.related, []).append(h.clauses[0])
    widened = 0
    caches: dict[tuple[int, ...], dict] = {}
    for c in sorted(accepted, key=str):
        lits = set(c.literals)
        options = [w for w in wider.get(c.literals[0].related, ())
                   if len(w) == len(c) + 1 and lits < set(w.literals) and w not in accepted]
        if c in block or not options:
            continue
        rest = [o for o in accepted if o != c]
        best: tuple[Clause, float] | None = None
        for w in options:
            added = next(x for x in w.literals if x not in lits)
            if s.support < 1 and _part_share(w, added, layouts) >= s.support:
                continue         # the literal added covers only the exceptions --support allows (_give_way)
            gain = _gain(w, c, added, rest, layouts, fixed, s, cost_of, cache, caches, null)
            # None: the literal added says nothing anywhere, and the narrow rule is the rule
            if gain is not None and gain > 0 and (best is None or gain > best[1]):
                best = (w, gain)
        if best is not None:
            accepted[accepted.index(c)] = best[0]
            last[best[0]] = score(Hypothesis((best[0],), "clause", cost_of(best[0])), rest, layouts, fixed, s,
                                  cache, null)
            widened += 1
    return widened


def _give_way(c: Clause, rest: list[Clause], accepted: list[Clause], layouts: Sequence[Layout],
              fixed: frozenset[str], s: BayesSettings, cost_of: Callable[[Clause], float], cache: dict,
              last: dict[Clause, Scored], null: Unprompted | None = None) -> bool:
    """``--support S``: ``c`` gives way to its best part that holds on S of the demonstrations with its class.

    The user has said that a rule may be broken in a share 1 - S of them, so a
    literal that only covers such exceptions is not part of the rule; the
    share is counted where the literal has a target (:func:`_where_said`),
    since where it has none it covers exceptions without saying anything.  The
    part with the best posterior log-odds against the rest replaces ``c`` when
    that is positive; when it is not, ``c`` goes too: the rule it patches is
    not one, and the patch alone says nothing.  False when no part reaches S.
    """
    parts = [Clause(tuple(x for x in c.literals if x != lit)) for lit in c.literals
             if _part_share(c, lit, layouts) >= s.support]
    if not parts:
        return False
    scored = [score(Hypothesis((p,), "clause", cost_of(p)), rest, layouts, fixed, s, cache, null) for p in parts]
    x = max(scored, key=lambda x: (x.log_odds, [str(k) for k in x.hypothesis.clauses]))
    part = x.hypothesis.clauses[0]
    if x.log_odds <= 0 or part in accepted:
        accepted.remove(c)
    else:
        accepted[accepted.index(c)] = part
        last[part] = x
    return True


def _part_share(c: Clause, lit: Literal, layouts: Sequence[Layout]) -> float:
    """The share of the demonstrations with ``c``'s class where ``lit`` is said that keep ``c`` less ``lit``."""
    part = Clause(tuple(x for x in c.literals if x != lit))
    # a list of its own: the cache keys readings by the index of a demonstration in the list
    return scene_share(part, [layouts[d] for d in _where_said(lit, layouts)], {})[0]


def scene_share(c: Clause, layouts: Sequence[Layout], cache: dict) -> tuple[float, tuple[int, ...]]:
    """(share of the demonstrations with ``c``'s related class that keep it, the indices of those that break it)."""
    key = ("share", c)
    hit = cache.get(key)
    if hit is None:
        cls = c.literals[0].related
        held = _satisfying(layouts, c, cache)
        with_class = [d for d, lay in enumerate(layouts) if len(lay.by_class.get(cls, ()))]
        broken = tuple(d for d in with_class if len(held(d)) < len(layouts[d].by_class[cls]))
        hit = cache[key] = ((1.0 - len(broken) / len(with_class)) if with_class else 1.0, broken)
    return hit


def _where_said(lit: Literal, layouts: Sequence[Layout]) -> tuple[int, ...]:
    """The demonstrations where ``lit`` is not true of every place for want of a target.

    ``DR_d(a, B)`` and ``!EC_d(a, B)`` hold wherever ``a`` goes when its scene
    has no B other than ``a`` (:attr:`Literal.without_target`): there the literal covers the other
    literals' exceptions without saying where anything went, so whether it
    belongs to the rule is judged where it has a target.  Other literals are
    judged on every demonstration.
    """
    if not lit.without_target:
        return tuple(range(len(layouts)))
    need = 2 if lit.target == lit.related else 1
    return tuple(d for d, lay in enumerate(layouts) if len(lay.by_class.get(lit.target, ())) >= need)


def _score_all(pending: Sequence[Hypothesis], accepted: Sequence[Clause], layouts: Sequence[Layout],
               fixed: frozenset[str], s: BayesSettings, cache: dict, round_no: int,
               current: dict[Hypothesis, Scored], changed: set[Clause] | None,
               null: Unprompted | None = None) -> list[Scored]:
    """Every pending hypothesis scored against φ, with a checkpoint every :data:`CHECK_EVERY` of them.

    A hypothesis's score depends on φ only through the clauses it is judged
    given (:func:`given_for`): one that none of last round's changes
    (``changed``: the clauses accepted or dropped) bears on keeps its score in
    ``current`` exactly.
    """
    stage = f"round {round_no}: scoring rules"
    out: list[Scored] = []
    givens = _Givens(accepted, fixed, changed, cache.setdefault("bearing keys", {}))
    for n, h in enumerate(pending):
        if n % CHECK_EVERY == 0:
            checkpoint(stage, n, len(pending))
        if changed is None or h not in current or givens.touched(h):
            current[h] = score(h, accepted, layouts, fixed, s, cache, null, givens.of(h))
        out.append(current[h])
    return out


def _take(scored: Sequence[Scored], fixed: frozenset[str]) -> list[Scored]:
    """The best passing hypothesis, and every passing one that shares no movable class with a better one taken.

    Its score is judged given clauses among its own classes only, so it stays the same.
    """
    passing = sorted((x for x in scored if x.log_odds > 0),
                     key=lambda x: (-x.log_odds, x.hypothesis.length, [str(c) for c in x.hypothesis.clauses]))
    taken: list[Scored] = []
    touched: set[str] = set()
    for x in passing:
        mine = x.hypothesis.classes - fixed
        if mine & touched:
            continue
        taken.append(x)
        touched |= mine
    return taken


def _prune(accepted: list[Clause], touched: set[str], single: set[Clause], layouts: Sequence[Layout],
           fixed: frozenset[str], s: BayesSettings, cost_of: Callable[[Clause], float], cache: dict,
           last: dict[Clause, Scored], block: set[Clause], null: Unprompted | None = None) -> int:
    """Backward: drop from ``accepted`` what the posterior, given the rest, no longer prefers (each judged
    as one clause); how many went.

    A part of a statement of several clauses (``block``: a class's box rules, "never touches") was
    paid for with the statement; it goes only when the rest explains it (no object could break it
    where the rest holds), not because one misplaced object makes it fit worse alone.
    """
    dropped = 0
    keys = cache.setdefault("bearing keys", {})
    givens = _Givens(accepted, fixed, None, keys)
    for n, c in enumerate(sorted(accepted, key=str)):
        if n % CHECK_EVERY == 0:
            checkpoint()
        if not ((c.classes - fixed) & touched) or c in single:
            continue
        rest = [o for o in accepted if o is not c]      # c is one of them (no duplicates)
        h = Hypothesis((c,), "clause", cost_of(c))
        # c bears on itself: what the rest bears is what φ bears, less c
        x = score(h, rest, layouts, fixed, s, cache, null, tuple(o for o in givens.of(h) if o is not c))
        # Given the rest, the posterior no longer prefers it (the rest explains its objects, or its
        # evidence no longer pays its prior).  A weak but genuine part of an accepted statement of
        # several clauses stays unless the rest explains it away: its prior was paid with the statement,
        # and it keeps the statement's judgement (a rule with it or not at all), not its own alone.
        if (x.log_odds <= 0) if c not in block else (x.log_ratio <= 0 and x.violating == 0):
            accepted.remove(c)
            dropped += 1
            last[c] = x
            givens = _Givens(accepted, fixed, None, keys)     # φ is another
        elif c not in block:
            last[c] = x
    return dropped
