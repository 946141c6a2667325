"""``infer()``: check the inputs, run a method, and shorten the view of its result.

Input handling, where SPEC.md leaves a choice:

* demonstrations may have different spaces (pages or images of different
  sizes, SPEC.md §8): every method samples or plans each null scene in its own
  demonstration's space, and the shortened view proves each fixed layout with
  its own space;
* demonstrations may hold different sets of classes: the classes are the union,
  a class missing from a demonstration is simply absent there (its literals
  read vacuously, SPEC.md §3), and a class is *movable* when some demonstration
  has a non-fixed object of it and none has a fixed one;
* ``nonspec`` scenes must hold the same set of classes as the demonstrations.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import replace

from ..arguments import flag, names, number, whole
from ..errors import BudgetExceeded, InferenceError, PlanError, UsageError
from ..logic.ast import Clause, Spec, formula_name
from ..logic.parser import parse_spec
from ..logic.printer import to_text
from ..plan.grid import derive_resolution
from ..scene import Scene, judged
from .bayes import BayesRun, infer_bayes
from .candidates import search_candidates
from .conditional import ConditionalSettings, infer_conditional
from .joint import MOST, SAMPLES
from .minimal import shorten
from .model import BayesSettings
from .paper import sample_rand_demos, score_clauses
from .progress import Progress, StageLine, checkpoint, current, watching
from .result import InferenceResult, InferenceSettings
from .support import support_rules
from .templates import Template
from .truth import ObjectTruth

__all__ = ["infer", "count_candidates", "classes_of", "paper_settings", "check_settings", "DEFAULT_BUDGET", "METHODS"]

#: Candidate clauses a search may consider before it refuses (``--budget``).
DEFAULT_BUDGET = 20_000_000
METHODS = ("bayes", "conditional", "paper")  # the first is the default


def classes_of(demos: Sequence[Scene]) -> tuple[list[str], list[str]]:
    """(movable classes, all classes), each sorted."""
    fixed: set[str] = set()
    loose: set[str] = set()
    for d in demos:
        for o in d.objects:
            (fixed if o.fixed else loose).add(o.cls)
    return sorted(loose - fixed), sorted(fixed | loose)


def _check_inputs(demos: Sequence[Scene], nonspec: Sequence[Scene] | None) -> None:
    if not demos:
        raise InferenceError("no demonstrations: inference needs at least one scene")
    for i, d in enumerate(demos):
        for o in d.objects:
            if (name := formula_name(o.cls)) != o.cls:
                raise InferenceError(
                    f"demonstration {i}, object {o.id!r}: the class {o.cls!r} cannot be written in a specification "
                    "(SPEC.md §5: a letter or '_', then letters, digits, '_' or '-'; not a reserved word); "
                    f"rename it, say to {name!r}, to infer rules about it (parcc import names classes so)",
                    source="demos")
    if nonspec is not None:
        if not nonspec:
            raise InferenceError("the non-specification scenes are empty", source="nonspec")
        want = set(classes_of(demos)[1])
        for i, r in enumerate(nonspec):
            have = set(r.classes)
            if not have <= want:
                raise InferenceError(
                    f"non-specification scene {i} has classes {sorted(have - want)} that no demonstration has",
                    source="nonspec")
        got = {c for r in nonspec for c in r.classes}
        if got != want:
            raise InferenceError(
                f"the non-specification scenes lack classes {sorted(want - got)} that the demonstrations have",
                source="nonspec")


def paper_settings(max_length: int | None, random: int | None, epsilon: float | None,
                   p_cutoff: float | None) -> tuple[int, int, float, float]:
    """The paper's method's settings with their defaults (SPEC.md §6), the cut-off checked."""
    p_cutoff = 0.05 if p_cutoff is None else number("p_cutoff", p_cutoff, above=0, most=1)
    return (2 if max_length is None else max_length, 100 if random is None else random,
            0.01 if epsilon is None else epsilon, p_cutoff)


def check_settings(*, max_length: int, seed: int, random: int, epsilon: float, nonspec: Sequence[Scene] | None,
                   template: str | Template, negation: bool) -> Template:
    """The settings every method shares, refused where out of range; the template they name."""
    try:
        whole("max_length (the longest clause)", max_length, least=1)
    except UsageError as e:
        raise InferenceError(str(e)) from None     # as before: the length is inference's own question
    whole("seed", seed)
    if nonspec is None:
        whole("random (the number of random scenes)", random, least=1)
    number("epsilon", epsilon, above=0, most=1)
    tpl = template if isinstance(template, Template) else Template.named(template, negation=negation)
    return tpl.with_negation() if negation and not tpl.negation else tpl


def count_candidates(demos: Sequence[Scene], template: Template, max_length: int) -> int:
    """The exact number of clauses the template allows for these demonstrations."""
    movable, classes = classes_of(demos)
    return template.count(movable, classes, max_length)


def infer(
    demos: Sequence[Scene],
    *,
    method: str = "bayes",
    template: str | Template = "paper",
    max_length: int | None = None,
    negation: bool = False,
    nonspec: Sequence[Scene] | None = None,
    random: int | None = None,
    seed: int = 0,
    p_cutoff: float | None = None,
    epsilon: float | None = None,
    budget: int = DEFAULT_BUDGET,
    progress: bool = True,
    conditional: ConditionalSettings | None = None,
    bayes: BayesSettings | None = None,
    minimal: bool | None = None,
    classes: Sequence[str] | None = None,
    support: float | None = None,
    start: Spec | Clause | str | None = None,
) -> InferenceResult:
    """Infer a specification from demonstrations.

    ``method="bayes"`` (the default, :mod:`parcc.infer.bayes`, settings
    ``bayes=BayesSettings(...)``) inverts one generative model of
    demonstrations and draws no random scenes: it refuses ``random``,
    ``epsilon`` and ``p_cutoff``, and reads ``nonspec`` as the person's
    arrangements made with no rules to keep (q₀'s contact habit, and habits
    told from rules: ``result.preferences``); ``max_length`` defaults to 3.
    ``method="conditional"`` (:mod:`parcc.infer.conditional`, the default
    before it) judges clauses against planned and random scenes.
    ``method="paper"`` is SPEC.md §6 exactly: Algorithm 1 over the template's
    clauses up to ``max_length`` literals (default 2), then Algorithm 2
    against ``nonspec`` (or ``random`` scenes from SampleRandDemo, default
    100, seeded by ``seed``) with the cut-off ``p_cutoff`` (default 0.05; the
    paper's alone: other methods refuse it).  ``random``, ``epsilon`` and
    ``max_length`` override the conditional method's settings
    (``conditional=ConditionalSettings(...)``) when given.

    ``result.spec`` is every accepted clause.  ``minimal`` (default: on for
    the bayes and conditional methods, off for the paper's) also computes the shortened
    view ``result.minimal`` (:func:`parcc.infer.minimal.shorten`).

    ``classes`` restricts the search to clauses whose related and target
    classes are among them (the other objects stay in the scenes).
    ``support`` below 1 accepts, with the paper's method, also a clause that
    holds on at least that share of the demonstrations that have its class
    (:mod:`parcc.infer.support`); with the bayes method, a disjunction gives
    way to a part that holds on that share (its other literals only covered
    exceptions).  Either way a kept clause lists the demonstrations that
    break it.  None (the default) is 1, but 0.95 for the bayes method on a
    corpus where :data:`LARGE` or more demonstrations have one class (there
    0.95 first allows a class an exception; a note says so).

    ``start`` (bayes only): a specification the search begins with instead
    of nothing, such as rules a person wrote down.  Each of its statements
    stays while it pays its prior given the others, as a rule the search
    took would; then the demonstrations add, drop and replace rules as usual.
    ``result.started`` is the part of it that paid its prior.
    """
    t0 = time.perf_counter()
    if method not in METHODS:
        raise UsageError(f"unknown method {method!r}: choose one of {', '.join(METHODS)}")
    demos = judged(demos, "demos")
    nonspec = judged(nonspec, "nonspec") if nonspec is not None else None
    negation, progress = bool(flag("negation", negation)), bool(flag("progress", progress))
    minimal = flag("minimal", minimal, optional=True)
    classes = names("classes", classes)
    budget = whole("budget", budget, least=1)
    cond, bset, (max_length, random, epsilon, p_cutoff) = _method_settings(
        method, conditional, bayes, max_length, random, epsilon, p_cutoff)
    _check_inputs(demos, nonspec)
    tpl = check_settings(max_length=max_length, seed=seed, random=random, epsilon=epsilon, nonspec=nonspec,
                         template=template, negation=negation)
    if method != "paper" and tpl.mixes_related and max_length > 1:
        raise UsageError(
            f"the {method} method needs a template whose clauses keep to one related class; "
            f"'{tpl.name}' mixes them: use --method paper, or --template paper, strict or loose"
        )

    if start is not None and method != "bayes":
        raise UsageError(f"a specification to start from (--start) is for the bayes method, not '{method}'")
    checkpoint("starting")
    chosen_support = support
    support = _support(method, support, demos)
    if method == "bayes":
        bset = replace(bset, support=support)
    movable, classes = _chosen_classes(demos, classes)
    # The conditional method searches without negated literals ("never touches" is one hypothesis).
    counted = tpl.with_negation(False) if method != "paper" else tpl
    total = counted.count(movable, classes, max_length)
    if total > budget:
        raise BudgetExceeded(total=total, budget=budget, template=tpl.name, max_length=max_length)

    if method == "conditional":
        result = _conditional_noted(demos, tpl, movable, classes, nonspec, seed, cond)
    elif method == "bayes":
        result = _bayes_shown(demos, tpl, movable, classes, seed, bset, chosen_support is None, nonspec, progress,
                              _checked_start(start, demos))
    else:
        result = _paper(demos, tpl, movable, classes, max_length, nonspec, random, seed, p_cutoff, epsilon, progress,
                        support)
    mixed = _mixed_fixed_notes(demos)
    if mixed:
        result = replace(result, settings=replace(result.settings, notes=result.settings.notes + mixed))
    if minimal if minimal is not None else method != "paper":
        checkpoint("the shortened view")
        result = with_minimal(result, demos, threads=bset.threads if method == "bayes" else cond.threads)
    return replace(result, seconds=time.perf_counter() - t0)


def _mixed_fixed_notes(demos: Sequence[Scene]) -> tuple[str, ...]:
    """A note for each class with fixed objects and movable ones: it is fixed (SPEC.md §6, a movable class has
    no fixed object), so no rule says where its objects go, which is seldom what was meant."""
    first_fixed: dict[str, tuple[int, str]] = {}
    loose: set[str] = set()
    for i, d in enumerate(demos):
        for o in d.objects:
            if o.fixed:
                first_fixed.setdefault(o.cls, (i, o.id))
            else:
                loose.add(o.cls)
    return tuple(f"class {c!r} has a fixed object ({first_fixed[c][1]!r} in scene {first_fixed[c][0]}) and movable "
                 f"ones: a class with a fixed object is fixed, so no rule says where its objects go (mark them "
                 f"alike to learn its rules)" for c in sorted(set(first_fixed) & loose))


def _method_settings(method: str, conditional: ConditionalSettings | None, bayes: BayesSettings | None,
                     max_length: int | None, random: int | None, epsilon: float | None, p_cutoff: float | None
                     ) -> tuple[ConditionalSettings, BayesSettings, tuple]:
    """(conditional settings, bayes settings, (max_length, random, epsilon, p_cutoff))
    as ``method`` reads the arguments, or a :class:`UsageError` for one it does not use."""
    cond = conditional or ConditionalSettings()
    bset = bayes or BayesSettings()
    if method == "bayes":
        for name, v in (("--p-cutoff", p_cutoff), ("--random", random), ("--epsilon", epsilon)):
            if v is not None:
                used = "the paper's cut-off: --method paper" if name == "--p-cutoff" else \
                    "for --method paper or --method conditional, which judge clauses against such scenes"
                raise UsageError(f"{name} is not used by the bayes method (the default), which judges each object "
                                 f"against the places it could have taken; it is {used} (docs/inference.md)")
        if conditional is not None:
            raise UsageError("conditional= settings are for method='conditional'; the bayes method takes bayes=")
        bset = replace(bset, max_length=bset.max_length if max_length is None else max_length)
        return cond, bset, (bset.max_length, 1, 0.01, p_cutoff)
    if method == "conditional":
        if p_cutoff is not None:
            raise UsageError("--p-cutoff is the paper's cut-off (--method paper); the conditional method keeps a "
                             "clause by its evidence, not by a p-value")
        cond = replace(cond,
                       max_length=cond.max_length if max_length is None else max_length,
                       random=cond.random if random is None else random,
                       epsilon=cond.epsilon if epsilon is None else epsilon)
        return cond, bset, (cond.max_length, cond.random, cond.epsilon, p_cutoff)
    return cond, bset, paper_settings(max_length, random, epsilon, p_cutoff)


def _support(method: str, support: float | None, demos: Sequence[Scene]) -> float:
    """The support ``method`` runs with: ``support``, or its default (:func:`infer`)."""
    if support is None:
        support = LARGE_SUPPORT if method == "bayes" and _largest_class(demos)[1] >= LARGE else 1.0
    if not (isinstance(support, (int, float)) and 0 < support <= 1):
        raise UsageError(f"the support must be a share in (0, 1], got {support!r}")
    if support < 1 and method == "conditional":
        raise UsageError("--support is honoured by the bayes and paper methods; the conditional method already "
                         "allows for a few broken demonstrations by its own evidence (docs/inference.md)")
    return support


def _chosen_classes(demos: Sequence[Scene], classes: Sequence[str] | None) -> tuple[list[str], list[str]]:
    """(movable classes, all classes) of the demonstrations, kept to ``classes`` when given."""
    movable, all_classes = classes_of(demos)
    if classes is None:
        return movable, all_classes
    chosen = set(classes)
    if not chosen:
        raise UsageError(f"--classes names no class; the classes are {', '.join(all_classes)}")
    unknown = sorted(chosen - set(all_classes))
    if unknown:
        raise UsageError(f"no demonstration has the class(es) {', '.join(unknown)} given to --classes; "
                         f"the classes are {', '.join(all_classes)}")
    return [c for c in movable if c in chosen], [c for c in all_classes if c in chosen]


def _conditional_noted(demos, tpl, movable, classes, nonspec, seed, cond: ConditionalSettings) -> InferenceResult:
    """The conditional method, without its planned null scenes (and a note saying so) where none can be planned."""
    why = _unplannable(demos) if cond.conditional else None
    if why is not None:
        cond = replace(cond, conditional=False)
    result = _conditional(demos, tpl, movable, classes, nonspec, seed, cond)
    if why is None:
        return result
    return replace(result, settings=replace(result.settings, notes=result.settings.notes + (
        f"no null scenes could be planned ({why}), so the longer clauses and \"never touches\" were "
        "judged against uniform scattering only; --method paper does not plan",)))


def _bayes_shown(demos, tpl, movable, classes, seed, bset: BayesSettings, default_support: bool, nonspec,
                 progress: bool, start: Spec | None = None) -> InferenceResult:
    """The bayes method, its stages shown on one terminal line when ``progress`` asks and no one else watches."""
    if not (progress and current() is None):
        return _bayes(demos, tpl, movable, classes, seed, bset, default_support, nonspec, start)
    line = StageLine()
    try:
        with watching(line):
            return _bayes(demos, tpl, movable, classes, seed, bset, default_support, nonspec, start)
    finally:
        line.close()


def _unplannable(demos: Sequence[Scene]) -> str | None:
    """Why the planner cannot lay out some demonstration's inventory on a grid (None: it can)."""
    for i, d in enumerate(demos):
        try:
            derive_resolution(d, [j for j, o in enumerate(d.objects) if not o.fixed])
        except PlanError as e:
            # The planner's advice names its --resolution, which inference has not: say what is wrong instead.
            return f"demonstration {i}: {e.reason}"
    return None


def with_minimal(result: InferenceResult, demos: Sequence[Scene], *, threads: int = 2) -> InferenceResult:
    """The result with its shortened view (``minimal``) and each left-out clause's reasons."""
    short = shorten(result.spec, demos, threads=threads)
    clauses = tuple(replace(s, implied_by=short.implied.get(s.clause, ())) for s in result.clauses)
    scored = tuple(replace(s, implied_by=short.implied.get(s.clause, ())) for s in result.scored)
    notes = result.settings.notes
    if short.undecided:
        notes += (f"shortened view: {len(short.undecided)} clause(s) kept because the solver could not decide "
                  f"in its limit: " + "; ".join(to_text(c) for c in short.undecided),)
    if short.untried:
        notes += (f"shortened view: {len(short.untried)} clause(s) kept untried, the proofs' budget "
                  f"({short.solves} solves, {short.seconds:.1f} deterministic solver seconds) spent",)
    settings = replace(result.settings, minimal_bound=short.bound.describe(), notes=notes)
    return replace(result, clauses=clauses, scored=scored, minimal=short.spec, settings=settings)


def _paper(demos, tpl, movable, classes, max_length, nonspec, random, seed, p_cutoff, epsilon,
           progress, support=1.0) -> InferenceResult:
    bar = Progress(tpl.count(movable, classes, max_length), progress)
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
    null_truth = ObjectTruth(null)
    scores = score_clauses(cands, truth, null_truth, p_cutoff=p_cutoff, epsilon=epsilon)
    if support < 1:
        if tpl.mixes_related:
            raise UsageError(f"--support needs a template whose clauses keep to one related class; '{tpl.name}' "
                             "mixes them: use --template paper, strict or loose")
        scores += support_rules(demos, truth, null_truth, tpl.groups(movable, classes), max_length, support,
                                found={s.clause for s in scores}, p_cutoff=p_cutoff, epsilon=epsilon)
    kept = sorted((s for s in scores if s.kept), key=lambda s: to_text(s.clause))
    settings = InferenceSettings(
        method="paper", template=tpl.name, max_length=max_length, negation=tpl.negation,
        nonspec="given" if nonspec is not None else f"random {random}", seed=seed, epsilon=epsilon,
        p_cutoff=p_cutoff, support=support,
    )
    return InferenceResult(Spec(tuple(s.clause for s in kept)), tuple(kept), len(cands), settings, tuple(scores))


def _conditional(demos, tpl, movable, classes, nonspec, seed, s: ConditionalSettings) -> InferenceResult:
    s = replace(s, negation=tpl.negation or s.negation)
    if tpl.negation != s.negation:
        tpl = tpl.with_negation(s.negation)
    run = infer_conditional(demos, movable, classes, settings=s, template=tpl, seed=seed, nonspec=nonspec)
    by_clause = {r.clause: r for r in run.scored}
    settings = InferenceSettings(
        method="conditional", template=tpl.name, max_length=s.max_length, negation=s.negation,
        nonspec="given" if nonspec is not None else f"random {s.random}", seed=seed, epsilon=s.epsilon,
        violation_budget=run.violation_budget, noise=s.noise, rounds=run.rounds, rechecks=run.rechecks,
        thresholds=tuple(s.thresholds), notes=tuple(run.notes),
    )
    return InferenceResult(run.spec, tuple(by_clause[c] for c in run.spec.clauses), run.candidates, settings,
                           tuple(run.scored), preferences=tuple(run.preferences))


def _bayes(demos, tpl, movable, classes, seed, s: BayesSettings, support_by_default: bool,
           unprompted=None, start: Spec | None = None) -> InferenceResult:
    run = infer_bayes(demos, movable, classes, settings=s, template=tpl, negation=s.never_touches,
                      unprompted=unprompted, start=start)
    by_clause = {r.clause: r for r in run.scored}
    source = (f"estimated from the {run.unprompted} unprompted arrangements given, against which each rule "
              "may instead be a habit of the person's" if run.unprompted else
              f"estimated with the rules found, starting from uniform; changed {run.refits} "
              f"time{'' if run.refits == 1 else 's'}")
    settings = InferenceSettings(
        method="bayes", template=tpl.name, max_length=s.max_length, negation=s.never_touches,
        nonspec=f"no random scenes: q0 on a grid of step {run.step:g} off the fixed objects, "
                f"{run.habit:.2f} of it on places touching something ({source}; "
                f"{run.habit_fixed:.2f} on places touching a fixed object, for rules about fixed objects); "
                f"rules between movable classes judged again on {SAMPLES} whole arrangements per demonstration, "
                f"up to {MOST} where the rules leave few, {run.habit_kin:.2f} of each object's mass there on places "
                f"touching its own class ({run.scene_dropped} refused"
                f"{f', {len(run.scene_unjudged)} not judged there' if run.scene_unjudged else ''})", seed=seed,
        epsilon=0.0, noise=run.noise, rounds=run.rounds, rechecks=run.dropped, support=s.support,
        notes=(_large_corpus_note(demos, s.support) if support_by_default else ()) + _unjudged_note(run),
    )
    return InferenceResult(run.spec, tuple(by_clause[c] for c in run.spec.clauses), run.candidates, settings,
                           tuple(run.scored), preferences=tuple(run.preferences), start=start,
                           started=run.start_kept)


def _checked_start(start: Spec | Clause | str | None, demos: Sequence[Scene]) -> Spec | None:
    """``start`` (a Spec, a Clause or CNF text), or a :class:`UsageError` naming its first clause about a class
    no demonstration has."""
    if start is None:
        return None
    if isinstance(start, str):
        start = parse_spec(start)
    elif isinstance(start, Clause):
        start = Spec((start,))
    elif not isinstance(start, Spec):
        raise UsageError(f"start must be a specification (a Spec, a Clause or its text), got {type(start).__name__}")
    present = {o.cls for d in demos for o in d.objects}
    for c in start.clauses:
        missing = sorted(c.classes - present)
        if missing:
            raise UsageError(f"the specification to start from says {to_text(c)}, but no demonstration has "
                             f"a {missing[0]}")
    return start


#: The share a rule must hold on by default for the bayes method on a large corpus (docs/inference.md).
LARGE_SUPPORT = 0.95
#: Demonstrations with one class from which LARGE_SUPPORT first allows that class an exception: 1 / (1 - 0.95).
LARGE = 20


def _largest_class(demos: Sequence[Scene]) -> tuple[str, int]:
    """The movable class that the most demonstrations have, and how many have it."""
    counts = Counter(c for d in demos for c in {o.cls for o in d.objects if not o.fixed})
    return max(counts.items(), key=lambda kv: (kv[1], kv[0]), default=("", 0))


def _unjudged_note(run: BayesRun) -> tuple[str, ...]:
    """Which accepted rules between movable classes the scene reading could not judge, and what that means."""
    if not run.scene_unjudged:
        return ()
    n = len(run.scene_unjudged)
    one = n == 1
    return (f"{n} rule{'' if one else 's'} between movable classes could not be judged on whole arrangements "
            f"(too few of the draws keep the rules {'it is' if one else 'they are'} judged given): "
            f"{'; '.join(to_text(c) for c in run.scene_unjudged)}. {'Its' if one else 'Their'} confidence is read "
            "one object at a time, with the other objects where the person put them, which can overstate it "
            "(docs/inference.md, \"How P(c | φ) is read\")",)


def _large_corpus_note(demos: Sequence[Scene], support: float) -> tuple[str, ...]:
    """What the default support was, on a corpus large enough for it to matter."""
    cls, most = _largest_class(demos)
    if most < LARGE:
        return ()
    return (f"{most} demonstrations have a {cls}: on a corpus this large a rule may be broken in up to "
            f"{1 - support:.0%} of the demonstrations with its class (--support {support:g}, the default here), "
            "read as exceptions and listed, instead of patched with other literals; --support 1 demands every one "
            "(docs/inference.md, \"Rules with exceptions\")",)
