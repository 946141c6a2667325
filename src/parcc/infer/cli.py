"""``parcc infer``: infer a specification from demonstrations (SPEC.md §7)."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

from ..cliutil import add_command, add_engine_arguments, add_tolerance_arguments, not_an_input, out, write_text
from ..errors import InferenceError, UsageError
from ..io.common import parse_class_list
from ..io.contact import prepare_scenes
from ..io.corpus import load_corpus
from ..logic.nl import describe
from ..logic.parser import load_spec
from ..logic.printer import to_text
from ..scale.check import corpus_shards
from ..scale.counts import check_settings, infer_corpus
from ..scale.engine import dask_client
from .alternatives import Alternative, most_probable
from .api import DEFAULT_BUDGET, METHODS, infer
from .result import InferenceResult
from .templates import TEMPLATES

__all__ = ["format_table", "register"]


def _add(p: argparse.ArgumentParser) -> None:
    p.add_argument("demos", help="demonstrations: a scenes file (SPEC.md §1), '-' for stdin")
    p.add_argument("--method", choices=METHODS, default=METHODS[0],
                   help=f"inference method (default: {METHODS[0]}; 'paper' is the published method exactly)")
    p.add_argument("--template", choices=tuple(TEMPLATES), default="paper", help="clause template (default: paper)")
    p.add_argument("--max-length", type=int, default=None, metavar="N",
                   help="longest clause (default: 3 for bayes and conditional, 2 for paper)")
    p.add_argument("--negation", action="store_true",
                   help="paper: also consider negated literals (bayes and conditional always weigh \"no A touches "
                        "a B\" as one hypothesis, with or without this)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--nonspec", metavar="FILE",
                   help="non-specification scenes to use as R (nothing random); for bayes, the person's own "
                        "arrangements made with no rules: their habits are told apart from rules")
    g.add_argument("--random", type=int, default=None, metavar="K",
                   help="sample K random scenes as R (default: 100 for paper, 300 for conditional)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random scenes (default: 0)")
    p.add_argument("--p-cutoff", type=float, default=None, metavar="P",
                   help="the paper's method: keep clauses with p < P (default: 0.05)")
    p.add_argument("--epsilon", type=float, default=None, metavar="E", help="floor of the fraction f (default: 0.01)")
    p.add_argument("--budget", type=int, default=DEFAULT_BUDGET, metavar="B",
                   help=f"refuse templates with more candidate clauses than B (default: {DEFAULT_BUDGET:,})")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument("--top", type=int, default=0, metavar="K",
                   help="bayes: also list the K most probable specifications, each as what it adds to or "
                        "removes from the answer; other methods: the K most confident candidate clauses, kept or "
                        "not, so a person can choose")
    p.add_argument("--minimal", action="store_true",
                   help="print the shortened view: leave out clauses that the others imply for every inventory "
                        "within a bound (-o still writes every accepted clause)")
    p.add_argument("--show-implied", action="store_true",
                   help="list the clauses the shortened view leaves out, why, and the bound it is proven for")
    p.add_argument("-o", "--output", metavar="FILE",
                   help="also write the specification (every accepted clause) alone to FILE")
    p.add_argument("--classes", metavar="A,B,...",
                   help="search only clauses about these classes (the other objects stay in the scenes)")
    p.add_argument("--support", type=float, default=None, metavar="S",
                   help="rules with exceptions: a clause may be broken in up to 1 - S of the demonstrations "
                        "with its class, and each kept clause lists those that break it (bayes: a disjunction "
                        "gives way to a part that holds on S of them; paper: also accept such clauses; default "
                        "1, but 0.95 for bayes when 20 or more demonstrations have one class; docs/inference.md)")
    p.add_argument("--start", metavar="FILE",
                   help="bayes: begin the search with the rules of this specification file (rules written down, "
                        "say); each stays while the demonstrations pay its prior given the others, and the "
                        "output lists those dropped")
    add_tolerance_arguments(p, "scene units (default: the tolerance in the scenes file)")
    add_engine_arguments(p, "one process", "the paper's method (--method paper) as counts per Parquet shard, added up")


def _preferences_text(prefs) -> str:
    """The soft preferences: habits the unprompted arrangements show (bayes), or near-rules (conditional)."""
    habits = [p for p in prefs if p.unprompted is not None]
    near = [p for p in prefs if p.unprompted is None]
    text = ""
    if habits:
        text += ("\n\nhabits, not rules (kept unprompted too, so the demonstrations cannot tell them from a rule; "
                 "not part of the specification):")
        said: set = set()
        for p in habits:
            if p.statement in said:
                continue
            said.add(p.statement)
            # a statement of several clauses ("no A touches a B") once, as judged
            text += (f"\n  {' & '.join(to_text(c) for c in p.statement or (p.clause,))}  ({p.demos} of {p.of} "
                     f"demonstrations; {p.unprompted:.0%} of the objects of the unprompted arrangements)")
    if near:
        text += "\n\nsoft preferences (most demonstrations, not all; not part of the specification):"
        for p in near:
            text += f"\n  {to_text(p.clause)}  ({p.demos} of {p.of} demonstrations)"
    return text


def format_table(result, *, minimal: bool = False) -> str:
    """The text report: the specification (or its shortened view), then one row per accepted clause."""
    spec = result.minimal if minimal and result.minimal is not None else result.spec
    lines = [to_text(spec) if spec.clauses else "# no clause passed the intent filter", ""]
    lines += _table(result.clauses, conditional=result.settings.method != "paper")
    lines.append("")
    if result.settings.method == "paper":
        lines.append(
            f"{len(result.clauses)} of {result.candidates} candidate clauses kept "
            f"(p < {result.settings.p_cutoff}, R: {result.settings.nonspec})"
        )
    elif result.settings.method == "bayes":
        lines.append(
            f"{len(result.clauses)} clauses from {result.candidates} hypotheses (posterior log-odds > 0; "
            f"misplaced objects η = {result.settings.noise:g}; {result.settings.nonspec})"
        )
    else:
        lines.append(
            f"{len(result.clauses)} clauses from {result.candidates} candidates "
            f"(violation budget {result.settings.violation_budget} demonstration(s))"
        )
    n = sum(1 for s in result.clauses if s.scene_share is not None)
    if result.settings.method == "bayes" and n:
        lines.append(f"{n} of them {'is' if n == 1 else 'are'} broken in some demonstrations (their objects read as "
                     "misplaced): audit the "
                     "demonstrations named" + (
                         f"; no disjunction keeps a literal that only the exceptions in up to "
                         f"{1 - result.settings.support:.2g} of them need (--support)"
                         if result.settings.support < 1 else ""))
    elif result.settings.support < 1:
        lines.append(f"{n} of them hold on at least {result.settings.support:g} of the demonstrations with their "
                     "class, not all (--support): audit the demonstrations named")
    if result.settings.tolerance:
        lines.append(result.settings.tolerance)
    if result.minimal is not None:
        n = len(result.implied)
        lines.append(f"{n} of them (marked 'implied') follow from the others for every inventory within the bound "
                     f"(--show-implied)" + ("; printed above without them" if minimal and n else ""))
    return "\n".join(lines)


#: Demonstrations named per clause that breaks in them, in the text table.
SHOWN = 8


def _table(rows_in, *, conditional: bool) -> list[str]:
    head = ("clause", "meaning", "confidence" if conditional else "p", "f", "support")
    rows = [head]
    for s in rows_in:
        f = "-" if s.f is None else f"{s.f:.3f}"
        q = f"{s.confidence:.3f}" if conditional and s.confidence is not None else f"{s.p:.3g}"
        sup = f"{s.support}" + (f" ({s.violating} break it)" if s.violating else "")
        if s.scene_share is not None:
            sup += f", holds on {s.scene_share:.0%} of demonstrations; broken in " + ", ".join(
                f"#{i}" + (f" {name}" if name else "") for i, name in s.broken_in[:SHOWN]) + (
                f" and {len(s.broken_in) - SHOWN} more (--format json lists all)" if len(s.broken_in) > SHOWN else "")
        if s.implied_by:
            sup += "  implied"
        rows.append((to_text(s.clause), describe(s.clause), q, f, sup))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    return ["  ".join(r[i].ljust(widths[i]) for i in range(4)) + "  " + r[4] for r in rows]


def _run(args: argparse.Namespace) -> int:

    if args.top < 0:
        raise UsageError(f"--top must be at least 0, got {args.top}")
    if args.output:
        target = Path(args.output)
        if target.is_dir() or not target.parent.is_dir():
            raise UsageError(f"cannot write the specification to {args.output}: "
                             + ("it is a directory" if target.is_dir() else "no such directory"))
        not_an_input(args.output, demonstrations=args.demos, non_specification_scenes=args.nonspec,
                     start_specification=args.start)
    if args.max_length is not None and args.max_length < 1:
        raise UsageError(f"--max-length must be at least 1, got {args.max_length}")
    if [args.demos, args.nonspec, args.start].count("-") > 1:
        raise UsageError("only one input can be read from standard input ('-')")
    if args.engine != "dask" and (args.workers is not None or args.scheduler is not None):
        raise UsageError("--workers and --scheduler are for --engine dask")
    if args.support is not None and not 0 < args.support <= 1:
        raise UsageError(f"--support must be a share in (0, 1], like 0.95, got {args.support:g}")
    if args.engine == "dask":
        if args.classes or args.support is not None or args.tolerance is not None or args.normalize or args.start:
            raise UsageError("--classes, --support, --start, --tolerance and --normalize are for --engine local")
        result = _run_dask(args)
    else:
        try:
            result = _run_local(args)
        except InferenceError as e:
            raise _located(e, args) from None
    _print(args, result)
    return 0


def _located(e: InferenceError, args: argparse.Namespace) -> InferenceError:
    """The library's error about the demonstrations or the non-specification scenes (``e.source``), with the
    file they came from (the library reads scenes, not files)."""
    file = {"demos": args.demos, "nonspec": args.nonspec}.get(e.source or "")
    return InferenceError(f"{file}, {e}", source=e.source) if file else e


def _run_dask(args: argparse.Namespace) -> InferenceResult:
    if args.method != "paper":
        raise UsageError(f"--engine dask runs the paper's method (--method paper), whose inference is counts that "
                         f"add up across shards; the '{args.method}' method re-plans and re-checks whole "
                         f"demonstrations: use --engine local for it")
    if args.minimal or args.show_implied:
        raise UsageError("--minimal and --show-implied prove clauses on the demonstrations as a whole: "
                         "use --engine local for them")
    corpus_shards(args.demos)
    nonspec = load_corpus(args.nonspec) if args.nonspec is not None else None
    check_settings(template=args.template, max_length=args.max_length, negation=args.negation, nonspec=nonspec,
                   random=args.random, seed=args.seed, p_cutoff=args.p_cutoff, epsilon=args.epsilon)
    with dask_client(args.workers, args.scheduler) as client:
        return infer_corpus(
            args.demos, client=client, template=args.template, max_length=args.max_length, negation=args.negation,
            nonspec=nonspec, random=args.random, seed=args.seed, p_cutoff=args.p_cutoff, epsilon=args.epsilon,
            budget=args.budget,
        )


def _run_local(args: argparse.Namespace) -> InferenceResult:
    start = load_spec(args.start, cnf=True) if args.start is not None else None
    demos = load_corpus(args.demos)
    nonspec = load_corpus(args.nonspec) if args.nonspec is not None else None
    demos, est = prepare_scenes(demos, tolerance=args.tolerance, normalize=args.normalize)
    if nonspec is not None and (args.tolerance is not None or args.normalize):
        nonspec, _ = prepare_scenes(nonspec, tolerance=est.tolerance if est else args.tolerance,
                                    normalize=args.normalize)
    if est is not None:
        print(f"parcc: {est.describe()}", file=sys.stderr)
    result = infer(
        demos,
        method=args.method,
        template=args.template,
        max_length=args.max_length,
        negation=args.negation,
        nonspec=nonspec,
        random=args.random,
        seed=args.seed,
        p_cutoff=args.p_cutoff,
        epsilon=args.epsilon,
        budget=args.budget,
        minimal=True if (args.minimal or args.show_implied) else None,
        classes=sorted(parse_class_list(args.classes)) if args.classes else None,
        support=args.support,
        start=start,
    )
    if est is not None:
        result = replace(result, settings=replace(result.settings, tolerance=est.describe()))
    return result


def _print(args: argparse.Namespace, result: InferenceResult) -> None:
    for note in result.settings.notes:
        print(f"parcc: note: {note}", file=sys.stderr)
    if result.start is not None:
        gone = [to_text(c) for c in result.start_dropped]
        n = len(result.start.clauses)
        later = [to_text(c) for c in result.start_not_kept]
        print(f"parcc: of the {n} clauses to start from, {n - len(gone)} paid their prior given the others"
              + (f"; dropped: {'; '.join(gone)}" if gone else "")
              + (f"; not in the result (the search went on and narrowed, widened or dropped them): "
                 f"{'; '.join(later)}" if later else ""), file=sys.stderr)
    if args.output:
        write_text(args.output, to_text(result.spec) + "\n", "the specification")
    if args.format == "json":
        d = result.to_dict()
        if args.top and _probable(result):
            d["top_specs"] = [_alternative_dict(a) for a in most_probable(result.scored, args.top)]
        elif args.top:
            d["top"] = [s.to_dict() for s in result.ranked(args.top)]
        out(json.dumps(d, indent=1))
        return
    text = format_table(result, minimal=args.minimal)
    text += _preferences_text(result.preferences)
    if args.show_implied:
        imp = result.implied
        text += f"\n\nimplied by the others ({len(imp)}), left out of the shortened view:"
        for s in imp:
            # a clause of several literals in parentheses: "A & B | C" would read as "(A & B) | C"
            text += f"\n  {to_text(s.clause)}  <= " + " & ".join(
                f"({to_text(c)})" if len(c) > 1 else to_text(c) for c in s.implied_by[:4]) + (
                " & ..." if len(s.implied_by) > 4 else "")
        text += f"\nproven for: {result.settings.minimal_bound}"
    if args.top and _probable(result):
        text += "\n\n" + _alternatives_text(most_probable(result.scored, args.top))
    elif args.top:
        top = result.ranked(args.top)
        table = _table(top, conditional=result.settings.method != "paper")[1:]
        text += f"\n\nthe {args.top} most confident candidates:\n" + "\n".join(
            ("* " if s.kept else "  ") + line for s, line in zip(top, table, strict=True))
    out(text)


def _probable(result: InferenceResult) -> bool:
    """Whether the result has a posterior over specifications (the Bayesian method's)."""
    return result.settings.method == "bayes"


def _alternative_dict(a: Alternative) -> dict:
    return {"probability": a.probability, "answer": a.is_answer, "added": [to_text(c) for c in a.added],
            "removed": [to_text(c) for c in a.removed], "spec": to_text(a.spec)}


def _alternatives_text(alts: list[Alternative]) -> str:
    lines = [f"the {len(alts)} most probable specifications (posterior, each clause judged given the others):"]
    for n, a in enumerate(alts, 1):
        if a.is_answer:
            what = "the specification above"
        else:
            what = "; ".join(x for x in (
                "with " + ", ".join(to_text(c) for c in a.added) if a.added else "",
                "without " + ", ".join(to_text(c) for c in a.removed) if a.removed else "") if x)
        lines.append(f"  {n:2d}. {a.probability:6.3f}  {what}")
    return "\n".join(lines)


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """``parcc infer``."""
    add_command(sub, "infer", "infer a specification from demonstrations", _add, _run)
