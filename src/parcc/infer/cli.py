"""``parcc infer``: infer a specification from demonstrations (SPEC.md §7)."""

from __future__ import annotations

import argparse
import json

from ..cli import COMMANDS, _out
from ..errors import UsageError

__all__ = ["format_table"]


def _add(p: argparse.ArgumentParser) -> None:
    from . import DEFAULT_BUDGET, METHODS, TEMPLATES

    p.add_argument("demos", help="demonstrations: a scenes file (SPEC.md §1), '-' for stdin")
    p.add_argument("--method", choices=METHODS, default="paper", help="inference method (default: paper)")
    p.add_argument("--template", choices=tuple(TEMPLATES), default="paper", help="clause template (default: paper)")
    p.add_argument("--max-length", type=int, default=2, metavar="N", help="longest clause (default: 2)")
    p.add_argument("--negation", action="store_true", help="also consider negated literals")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--nonspec", metavar="FILE", help="non-specification scenes to use as R (nothing random)")
    g.add_argument("--random", type=int, default=100, metavar="K", help="sample K random scenes as R (default: 100)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random scenes (default: 0)")
    p.add_argument("--p-cutoff", type=float, default=0.05, metavar="P", help="keep clauses with p < P (default: 0.05)")
    p.add_argument("--epsilon", type=float, default=0.01, metavar="E", help="floor of the fraction f (default: 0.01)")
    p.add_argument("--budget", type=int, default=DEFAULT_BUDGET, metavar="B",
                   help=f"refuse templates with more candidate clauses than B (default: {DEFAULT_BUDGET:,})")
    p.add_argument("--format", choices=("text", "json"), default="text")


def format_table(result) -> str:
    """The text report: the specification, then one row per clause."""
    from ..logic.nl import describe
    from ..logic.printer import to_text

    lines = [to_text(result.spec) if result.spec.clauses else "# no clause passed the intent filter", ""]
    rows = [("clause", "meaning", "p", "f", "support")]
    for s in result.clauses:
        f = "-" if s.f is None else f"{s.f:.3f}"
        rows.append((to_text(s.clause), describe(s.clause), f"{s.p:.3g}", f, str(s.support)))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    for r in rows:
        lines.append("  ".join(r[i].ljust(widths[i]) for i in range(4)) + "  " + r[4])
    lines.append("")
    lines.append(
        f"{len(result.clauses)} of {result.candidates} candidate clauses kept "
        f"(p < {result.settings['p_cutoff']}, R: {result.settings['nonspec']})"
    )
    return "\n".join(lines)


def _run(args) -> int:
    from ..scene import load_scenes
    from . import infer

    if args.max_length < 1:
        raise UsageError(f"--max-length must be at least 1, got {args.max_length}")
    if args.nonspec is not None and args.nonspec == args.demos == "-":
        raise UsageError("only one input can be read from standard input ('-')")
    demos = load_scenes(args.demos)
    nonspec = load_scenes(args.nonspec) if args.nonspec is not None else None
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
    )
    if args.format == "json":
        _out(json.dumps(result.to_dict(), indent=1))
    else:
        _out(format_table(result))
    return 0


COMMANDS["infer"] = (_add, _run, "infer a specification from demonstrations")
