"""Inference of PARCC specifications from demonstrations (SPEC.md §6).

>>> from parcc import load_scenes
>>> from parcc.infer import infer
>>> demos = load_scenes("examples/fruit/demos.json")                 # doctest: +SKIP
>>> result = infer(demos, nonspec=load_scenes("examples/fruit/nonspec.json"))  # doctest: +SKIP
>>> print(result.spec)                                                # doctest: +SKIP

Input handling, where SPEC.md leaves a choice:

* demonstrations must share one space (an error otherwise);
* demonstrations may hold different sets of classes: the classes are the union,
  a class missing from a demonstration is simply absent there (its literals
  read vacuously, SPEC.md §3), and a class is *movable* when some demonstration
  has a non-fixed object of it and none has a fixed one;
* ``nonspec`` scenes must hold the same set of classes as the demonstrations.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import Any, Sequence

from ..errors import BudgetExceeded, InferenceError, UsageError
from ..logic.ast import Clause, Spec
from ..logic.printer import to_text
from ..scene import Scene
from .candidates import search_candidates
from .paper import ClauseScore, sample_rand_demos, score_clauses
from .templates import TEMPLATES, Template
from .truth import ObjectTruth

__all__ = [
    "infer",
    "InferenceResult",
    "Preference",
    "ClauseScore",
    "Template",
    "TEMPLATES",
    "METHODS",
    "count_candidates",
    "sample_rand_demos",
    "DEFAULT_BUDGET",
]

#: Candidate clauses a search may consider before it refuses (``--budget``).
DEFAULT_BUDGET = 20_000_000
METHODS = ("conditional", "paper")  # the first is the default


@dataclass(frozen=True)
class InferenceResult:
    """An inferred specification, with every candidate's numbers."""

    spec: Spec
    clauses: tuple[ClauseScore, ...]        # the kept clauses, in the order of ``spec``
    candidates: int                          # Algorithm 1's count, before the intent filter (conditional:
                                             # its robust candidates and "never touches" hypotheses)
    scored: tuple[ClauseScore, ...] = ()     # every candidate, kept or not
    settings: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0
    preferences: tuple["Preference", ...] = ()  # soft rules: most demonstrations, not all

    @property
    def implied(self) -> tuple[ClauseScore, ...]:
        """Accepted clauses left out of ``spec`` because the others imply them."""
        return tuple(s for s in self.scored if s.implied_by)

    def ranked(self, k: int | None = None) -> list[ClauseScore]:
        """Candidates by confidence, most confident first (``--top K``)."""
        rows = sorted(self.scored, key=lambda s: (-(s.confidence if s.confidence is not None else (1.0 - s.p)),
                                                  to_text(s.clause)))
        return rows if k is None else rows[:k]

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``parcc infer --format json`` (SPEC.md §7)."""
        return {
            "spec": to_text(self.spec),
            "clauses": [_row(s) for s in self.clauses],
            "candidates": self.candidates,
            "settings": self.settings,
            "implied": [
                {"clause": to_text(s.clause), "implied_by": [to_text(c) for c in s.implied_by]} for s in self.implied
            ],
            "preferences": [p.to_dict() for p in self.preferences],
            "seconds": round(self.seconds, 3),
        }


@dataclass(frozen=True)
class Preference:
    """A clause most demonstrations follow but some do not: a soft preference."""

    clause: Clause
    demos: int        # demonstrations that satisfy it
    of: int           # demonstrations in all
    score: float

    def to_dict(self) -> dict[str, Any]:
        from ..logic.nl import describe

        return {"clause": to_text(self.clause), "english": describe(self.clause), "demos": self.demos,
                "of": self.of, "support": self.demos / self.of, "score": self.score}


def _row(s: ClauseScore) -> dict[str, Any]:
    from ..logic.nl import describe

    d = {
        "clause": to_text(s.clause),
        "english": describe(s.clause),
        "p": s.p,
        "f": s.f,
        "support": s.support,
        "tested": s.tested,
    }
    if s.score is not None:
        d.update(score=s.score, confidence=s.confidence, violating=s.violating, kept=s.kept)
    return d


def _classes(demos: Sequence[Scene]) -> tuple[list[str], list[str]]:
    """(movable classes, all classes), each sorted."""
    fixed, loose = set(), set()
    for d in demos:
        for o in d.objects:
            (fixed if o.fixed else loose).add(o.cls)
    return sorted(loose - fixed), sorted(fixed | loose)


def _check_inputs(demos: Sequence[Scene], nonspec: Sequence[Scene] | None, max_length: int) -> None:
    if not demos:
        raise InferenceError("no demonstrations: inference needs at least one scene")
    if not isinstance(max_length, int) or max_length < 1:
        raise InferenceError(f"the maximum clause length must be at least 1, got {max_length}")
    sp = demos[0].space
    for i, d in enumerate(demos):
        if d.space != sp:
            raise InferenceError(
                f"demonstration {i} has space {d.space.to_dict()}, but demonstration 0 has {sp.to_dict()}: "
                "all demonstrations must share one space"
            )
    if nonspec is not None:
        if not nonspec:
            raise InferenceError("the non-specification scenes are empty")
        want = set(_classes(demos)[1])
        for i, r in enumerate(nonspec):
            have = set(r.classes)
            if not have <= want:
                raise InferenceError(
                    f"non-specification scene {i} has classes {sorted(have - want)} that no demonstration has"
                )
        got = {c for r in nonspec for c in r.classes}
        if got != want:
            raise InferenceError(
                f"the non-specification scenes lack classes {sorted(want - got)} that the demonstrations have"
            )


def count_candidates(demos: Sequence[Scene], template: Template, max_length: int) -> int:
    """The exact number of clauses the template allows for these demonstrations."""
    movable, classes = _classes(demos)
    return template.count(movable, classes, max_length)


class _Progress:
    """A progress line on stderr for runs longer than ~2 s; silent when not a terminal."""

    def __init__(self, total: int, enabled: bool):
        self.total = max(total, 1)
        self.done = 0
        self.start = time.monotonic()
        self.enabled = enabled and sys.stderr.isatty()
        self.shown = False

    def __call__(self, n: int) -> None:
        self.done += n
        if not self.enabled:
            return
        el = time.monotonic() - self.start
        if el < 2.0:
            return
        frac = min(1.0, self.done / self.total)
        bar = "#" * int(frac * 30)
        sys.stderr.write(f"\rinfer: [{bar:<30}] {frac:5.1%} {el:5.1f}s")
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")


def infer(
    demos: Sequence[Scene],
    *,
    method: str = "conditional",
    template: str | Template = "paper",
    max_length: int | None = None,
    negation: bool = False,
    nonspec: Sequence[Scene] | None = None,
    random: int | None = None,
    seed: int = 0,
    p_cutoff: float = 0.05,
    epsilon: float | None = None,
    budget: int = DEFAULT_BUDGET,
    progress: bool = True,
    conditional=None,
) -> InferenceResult:
    """Infer a specification from demonstrations.

    ``method="conditional"`` (the default, see :mod:`parcc.infer.conditional`)
    recovers what people meant more faithfully; ``max_length`` defaults to 3.
    ``method="paper"`` is SPEC.md §6 exactly: Algorithm 1 over the template's
    clauses up to ``max_length`` literals (default 2), then Algorithm 2
    against ``nonspec`` (or ``random`` scenes from SampleRandDemo, default
    100, seeded by ``seed``).  ``p_cutoff`` is the paper's alone; ``random``,
    ``epsilon`` and ``max_length`` override the conditional method's settings
    (``conditional=ConditionalSettings(...)``) when given.
    """
    t0 = time.perf_counter()
    if method not in METHODS:
        raise UsageError(f"unknown method {method!r}: choose one of {', '.join(METHODS)}")
    demos = list(demos)
    if method == "conditional":
        from dataclasses import replace as _replace

        from .conditional import ConditionalSettings

        conditional = conditional or ConditionalSettings()
        changes = {k: v for k, v in (("max_length", max_length), ("random", random), ("epsilon", epsilon))
                   if v is not None}
        conditional = _replace(conditional, **changes)
        max_length, random, epsilon = conditional.max_length, conditional.random, conditional.epsilon
    else:
        max_length = 2 if max_length is None else max_length
        random = 100 if random is None else random
        epsilon = 0.01 if epsilon is None else epsilon
    _check_inputs(demos, nonspec, max_length)
    if not isinstance(seed, int) or seed < 0:
        raise UsageError(f"the seed must be a whole number ≥ 0, got {seed}")
    if nonspec is None and random < 1:
        raise UsageError(f"the number of random scenes must be at least 1, got {random}")
    if not (0 < p_cutoff <= 1):
        raise UsageError(f"the p cut-off must be in (0, 1], got {p_cutoff}")
    if not (0 < epsilon <= 1):
        raise UsageError(f"epsilon must be in (0, 1], got {epsilon}")
    tpl = template if isinstance(template, Template) else Template.named(template, negation=negation)
    if negation and not tpl.negation:
        tpl = tpl.with_negation()
    if method == "conditional" and tpl.mixes_related and max_length > 1:
        raise UsageError(
            f"the conditional method needs a template whose clauses keep to one related class; "
            f"'{tpl.name}' mixes them: use --method paper, or --template paper, strict or loose"
        )

    movable, classes = _classes(demos)
    # The conditional method searches without negated literals ("never touches" is one hypothesis).
    counted = tpl.with_negation(False) if method == "conditional" else tpl
    total = counted.count(movable, classes, max_length)
    if total > budget:
        raise BudgetExceeded(total=total, budget=budget, template=tpl.name, max_length=max_length)

    if method == "conditional":
        return _infer_conditional(demos, tpl, movable, classes, max_length, nonspec, seed, t0, conditional)

    bar = _Progress(total, progress)
    try:
        truth = ObjectTruth(demos)
        cands = search_candidates(
            truth, tpl.groups(movable, classes), max_length, mixes_related=tpl.mixes_related, progress=bar
        )
    finally:
        bar.close()

    null = list(nonspec) if nonspec is not None else sample_rand_demos(demos, random, seed)
    if not null:
        raise InferenceError("no non-specification scenes: use --random K with K ≥ 1, or --nonspec FILE")
    scores = score_clauses(cands, truth, ObjectTruth(null), p_cutoff=p_cutoff, epsilon=epsilon)
    kept = sorted((s for s in scores if s.kept), key=lambda s: to_text(s.clause))
    spec = Spec(tuple(s.clause for s in kept))
    settings = {
        "method": method,
        "template": tpl.name,
        "max_length": max_length,
        "negation": tpl.negation,
        "nonspec": "given" if nonspec is not None else f"random {random}",
        "seed": seed,
        "p_cutoff": p_cutoff,
        "epsilon": epsilon,
    }
    return InferenceResult(spec, tuple(kept), len(cands), tuple(scores), settings, time.perf_counter() - t0)


def _infer_conditional(demos, tpl, movable, classes, max_length, nonspec, seed, t0, settings):
    from dataclasses import replace as _replace

    from .conditional import ConditionalSettings, infer_conditional

    s = settings or ConditionalSettings()
    s = _replace(s, negation=tpl.negation or s.negation)
    if tpl.negation != s.negation:
        tpl = tpl.with_negation(s.negation)
    spec, scored, diag = infer_conditional(demos, movable, classes, settings=s, template=tpl, seed=seed, nonspec=nonspec)
    prefs = tuple(Preference(c, n, of, sc) for c, n, of, sc in diag.get("preferences", ()))
    rows = [
        ClauseScore(x.clause, x.p, x.f, x.satisfied, x.tested, (x.f,), x.kept, x.score, x.confidence, x.violating,
                    x.implied_by)
        for x in scored
    ]
    by_clause = {r.clause: r for r in rows}
    kept = tuple(by_clause[c] for c in spec.clauses)
    settings_d = {
        "method": "conditional",
        "template": tpl.name,
        "max_length": s.max_length,
        "negation": s.negation,
        "violation_budget": diag["violation_budget"],
        "noise": s.noise,
        "nonspec": "given" if nonspec is not None else f"random {s.random}",
        "rounds": diag["rounds"],
        "rechecks": diag["rechecks"],
        "notes": diag.get("notes", []),
        "seed": seed,
        "thresholds": list(s.thresholds),
        "p_cutoff": None,
    }
    return InferenceResult(spec, kept, diag["candidates"], tuple(rows), settings_d, time.perf_counter() - t0, prefs)
