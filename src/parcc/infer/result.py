"""What inference returns: one scored-clause record and one result type for every method.

Every method (the paper's, the conditional one) produces :class:`ScoredClause`
rows and an :class:`InferenceResult` with typed :class:`InferenceSettings`, so
the command line, the studio and the benchmarks read one shape.

``InferenceResult.spec`` is every accepted clause: the specification a robot
is given, true on any inventory.  ``InferenceResult.minimal`` is a shortened
view that leaves out clauses the rest implies for every inventory within the
stated bound (:mod:`parcc.infer.minimal`); it is only a view.
"""

from __future__ import annotations

import html
import math
from dataclasses import asdict, dataclass
from typing import Any

from ..logic.ast import Clause, Spec
from ..logic.nl import describe
from ..logic.printer import to_text

__all__ = ["ScoredClause", "Preference", "InferenceSettings", "InferenceResult"]


@dataclass(frozen=True, slots=True)
class ScoredClause:
    """One candidate clause with the numbers its method judged it by.

    ``f`` is the share of non-specification objects of the clause's class
    that satisfy it (None for a clause with several related classes: see
    ``group_f``), ``p`` the chance that the demonstrations satisfied it
    without intent, ``support`` the demonstration objects that satisfy it,
    ``tested`` the null objects ``f`` was measured on.  ``score`` and
    ``threshold`` are a log likelihood ratio and the evidence it needed
    (methods other than the paper's); ``implied_by`` names the clauses of the
    specification that imply it, when the shortened view leaves it out.
    """

    clause: Clause
    p: float
    f: float | None
    support: int
    tested: int
    kept: bool = False
    group_f: tuple[float | None, ...] = ()
    score: float | None = None
    threshold: float | None = None
    violating: int = 0                   # demonstration objects that break the clause
    broken_demos: int = 0                # demonstrations that break it
    null: str | None = None              # what f was measured on ("uniform", "planned", ...)
    implied_by: tuple[Clause, ...] = ()
    scene_share: float | None = None     # --support: share of the demonstrations with the class that hold it
    broken_in: tuple[tuple[int, str | None], ...] = ()   # --support: (index, file name) of those that break it
    holds: float | None = None           # bayes: P(it holds), as a rule or where the rules leave it (confidence)

    @property
    def confidence(self) -> float | None:
        """The logistic of score − threshold, in (0, 1) (bayes: :attr:`holds`); None for the paper's method."""
        if self.holds is not None:
            return self.holds
        if self.score is None or self.threshold is None:
            return None
        z = self.score - self.threshold
        return 1.0 / (1.0 + math.exp(-max(min(z, 50.0), -50.0)))

    def to_dict(self) -> dict[str, Any]:
        """One row of ``clauses`` in ``parcc infer --format json``."""
        d: dict[str, Any] = {
            "clause": to_text(self.clause),
            "english": describe(self.clause),
            "p": self.p,
            "f": self.f,
            "support": self.support,
            "tested": self.tested,
        }
        if self.score is not None:
            d.update(score=self.score, confidence=self.confidence, violating=self.violating, kept=self.kept)
        if self.implied_by:
            d["implied_by"] = [to_text(c) for c in self.implied_by]
        if self.scene_share is not None:
            d["scene_support"] = self.scene_share
            d["broken_in"] = [{"index": i, "name": name} for i, name in self.broken_in]
        return d


@dataclass(frozen=True, slots=True)
class Preference:
    """A soft preference: a clause most demonstrations follow but some do not (conditional), or one the person
    keeps unprompted as well, a habit rather than a rule (bayes with unprompted arrangements)."""

    clause: Clause
    demos: int        # demonstrations that satisfy it
    of: int           # demonstrations in all
    score: float
    # bayes with the person's unprompted arrangements: the share of their objects that keep it (a habit),
    # and every clause of the statement it was judged in ("no A touches a B": four clauses; else itself)
    unprompted: float | None = None
    statement: tuple[Clause, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        d = {"clause": to_text(self.clause), "english": describe(self.clause), "demos": self.demos,
             "of": self.of, "support": self.demos / self.of, "score": self.score}
        if self.unprompted is not None:
            d["unprompted"] = self.unprompted
            d["statement"] = [to_text(c) for c in self.statement]
        return d


@dataclass(frozen=True, slots=True)
class InferenceSettings:
    """The settings a result was made with (``settings`` in the JSON).

    The common ones first; the rest are the conditional method's (None or
    empty for the paper's).  ``minimal_bound`` says for which inventories the
    shortened view is proven (None when it was not computed).
    """

    method: str
    template: str
    max_length: int
    negation: bool
    nonspec: str
    seed: int
    epsilon: float
    p_cutoff: float | None = None
    violation_budget: int | None = None
    noise: float | None = None
    rounds: int | None = None
    rechecks: int | None = None
    thresholds: tuple[float, ...] = ()
    notes: tuple[str, ...] = ()
    minimal_bound: str | None = None
    support: float = 1.0                 # share of demonstrations a clause must hold on (--support)
    tolerance: str | None = None         # how the tolerance was set, when it was estimated (--tolerance auto)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["thresholds"] = list(self.thresholds)
        d["notes"] = list(self.notes)
        return d


@dataclass(frozen=True)
class InferenceResult:
    """An inferred specification, with every candidate's numbers."""

    spec: Spec                               # every accepted clause: what a robot is given
    clauses: tuple[ScoredClause, ...]        # the accepted clauses, in the order of ``spec``
    candidates: int                          # Algorithm 1's count, before the intent filter (conditional:
                                             # its robust candidates and "never touches" hypotheses)
    settings: InferenceSettings
    scored: tuple[ScoredClause, ...] = ()    # every candidate, kept or not
    seconds: float = 0.0
    preferences: tuple[Preference, ...] = ()  # soft rules: most demonstrations, not all
    minimal: Spec | None = None              # the shortened view (None: not computed)
    start: Spec | None = None                # bayes: the specification the search began with (``start=``)
    started: Spec | None = None              # the part of ``start`` whose statements paid their prior

    def __repr__(self) -> str:
        # a summary, not the nested reprs of every candidate (tens of thousands of characters in a notebook)
        return (f"<InferenceResult {self.settings.method}: {len(self.spec.clauses)} clauses from {self.candidates} "
                f"candidates in {self.seconds:.2f} s; .spec, .clauses, .settings.notes, .to_dict()>")

    def _repr_html_(self) -> str | None:
        """In a notebook: the specification's table (``Spec``'s own display), under a line that says how it
        was found."""
        table = self.spec._repr_html_()
        if table is None:
            return None
        head = html.escape(f"{self.settings.method}: {len(self.spec.clauses)} clauses from {self.candidates} "
                           f"candidates in {self.seconds:.2f} s")
        notes = "".join(f"<li>{html.escape(n)}</li>" for n in self.settings.notes)
        return f"<p>{head}</p>" + (f"<ul>{notes}</ul>" if notes else "") + table

    @property
    def start_dropped(self) -> tuple[Clause, ...]:
        """The clauses of ``start`` whose statements did not pay their prior (none without a start)."""
        kept = set(self.started.clauses if self.started is not None else ())
        return tuple(c for c in (self.start.clauses if self.start is not None else ()) if c not in kept)

    @property
    def start_not_kept(self) -> tuple[Clause, ...]:
        """The clauses of ``start`` that paid their prior there and are not in the result: the search went on
        from them and later narrowed, widened or dropped them."""
        if self.started is None:
            return ()
        final = set(self.spec.clauses)
        return tuple(c for c in self.started.clauses if c not in final)

    @property
    def implied(self) -> tuple[ScoredClause, ...]:
        """Accepted clauses that the shortened view leaves out, because the others imply them."""
        return tuple(s for s in self.clauses if s.implied_by)

    def ranked(self, k: int | None = None) -> list[ScoredClause]:
        """Candidates by confidence, most confident first (``--top K``); the paper's method's by p, smallest first
        (its confidence 1 - p is 1.0 in floats for every p under about 1e-16, which would rank them by name)."""
        if all(s.confidence is not None for s in self.scored):
            rows = sorted(self.scored, key=lambda s: (-(s.confidence or 0.0), to_text(s.clause)))
        else:
            rows = sorted(self.scored, key=lambda s: (s.p, to_text(s.clause)))
        return rows if k is None else rows[:k]

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``parcc infer --format json`` (SPEC.md §7)."""
        d: dict[str, Any] = {
            "spec": to_text(self.spec),
            "clauses": [s.to_dict() for s in self.clauses],
            "candidates": self.candidates,
            "settings": self.settings.to_dict(),
            "preferences": [p.to_dict() for p in self.preferences],
            "seconds": round(self.seconds, 3),
        }
        # The shortened view: what it leaves out, why, and for which inventories that is proven.
        d["implied"] = [{"clause": to_text(s.clause), "implied_by": [to_text(c) for c in s.implied_by]}
                        for s in self.implied]
        if self.minimal is not None:
            d["minimal"] = {"spec": to_text(self.minimal), "bound": self.settings.minimal_bound}
        if self.start is not None:
            gone = set(self.start_dropped)
            d["start"] = {"supported": [to_text(c) for c in self.start.clauses if c not in gone],
                          "dropped": [to_text(c) for c in self.start_dropped],
                          "not_in_result": [to_text(c) for c in self.start_not_kept]}
        return d
