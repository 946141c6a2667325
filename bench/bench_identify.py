"""Benchmark: how much of each true rule a demonstration style shows, whatever the method.

For every statement S of a generated case's truth (as the search states it:
a class's box rules as one, "never touches" as one, every other clause alone;
``parcc.infer.bayes.statements``), the case's person demonstrates again, on
the same inventories with the same random streams, the truth *without* S
(``parcc.fidelity.generate.demonstrate``).  How many of those demonstrations
keep S anyway says how much keeping it shows: where all of them keep it, the
demonstrations are alike with the rule and without it, and no method can
tell them apart but by its prior.

For each statement this prints

* ``kept without``: how many of the demonstrations made without S keep it;
* ``E``: the evidence that keeping S in all of the case's demonstrations
  gives for S against no S, read from those: ``-n log p``, ``p`` the share
  kept, ``(k + 1/2) / (n + 1)`` (so ``k = n`` gives about half a nat, and
  ``k = 0`` at most ``n log(2 (n + 1))``, the resolution of one replay).  For
  the uniform style, whose demonstrations are uniform over the arrangements
  that keep the truth, this is the exact log likelihood ratio of S given the
  rest (a demonstration that keeps S is as likely under either once
  normalised, so keeping it is all the evidence there is), up to that
  estimate.  In the other styles a rule may show in other ways as well;
  ``E`` is then what keeping it shows;
* ``model``: the default method's evidence for S given the rest of the truth,
  as its search would judge it (``parcc.infer.search.score``, q₀ uniform:
  ρ = 0), beside its prior cost.

and per style and kind of statement: how many, the share kept by every
demonstration made without it, the share with ``E`` below the prior's cost
(what no method with that prior can learn from keeping it), and the means.

Run: ``python bench/bench_identify.py --seeds 0-79 [--jobs 2] [--out rows.json]``
(development seeds: a tool to look with; its tables in docs/fidelity.md say
which seeds they were made on).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "src"))

from bench_fidelity import parse_seeds  # noqa: E402


def evidence(kept: int, n: int) -> float:
    """``-n log p`` for ``kept`` of ``n`` demonstrations made without a statement keeping it (module docstring)."""
    return -n * math.log((kept + 0.5) / (n + 1))


def run_case(seed: int) -> list[dict]:
    """One row per statement of the truth of the generated case of ``seed`` (its default style)."""
    from parcc.fidelity.generate import demonstrate, generate_case
    from parcc.fidelity.styles import StyleFailed
    from parcc.infer import bayes
    from parcc.infer.model import BayesSettings
    from parcc.infer.positions import Layout, grid_step
    from parcc.infer.search import score
    from parcc.logic.ast import Spec
    from parcc.logic.semantics import holds

    case = generate_case(seed)
    s = BayesSettings()
    fixed = frozenset(o.cls for d in case.clean for o in d.objects if o.fixed)
    step = grid_step(list(case.clean), s.cells)
    layouts = [Layout(d, step, s.cells) for d in case.clean]
    cache: dict = {}
    rows = []
    for h in bayes.statements(case.truth, fixed, s):
        rest = [c for c in case.truth.clauses if c not in h.clauses]
        row = {"seed": seed, "style": case.style, "base_style": case.base_style, "kind": h.kind,
               "statement": [str(c) for c in h.clauses], "cost": h.cost, "n": len(case.clean),
               "model": round(score(h, rest, layouts, fixed, s, cache).log_ratio, 3)}
        try:
            without = demonstrate(case, Spec(tuple(rest)))
        except StyleFailed as e:
            rows.append({**row, "failed": str(e)})
            continue
        kept = sum(all(holds(c, d) for c in h.clauses) for d in without)
        rows.append({**row, "kept_without": kept, "E": round(evidence(kept, len(without)), 3)})
    return rows


def print_report(rows: list[dict], out=sys.stdout) -> None:
    groups: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for r in rows:
        if "failed" not in r:
            for style in (r["style"], "all"):
                groups[(style, r["kind"])].append(r)
    head = (f"{'style':11s} {'kind':14s} {'n':>4s} {'kept by all without':>20s} {'E < cost':>9s} "
            f"{'model < cost':>13s} {'mean E':>7s} {'mean model':>11s}")
    print(head, file=out)
    for (style, kind), rs in sorted(groups.items(), key=lambda kv: (kv[0][0] == "all", kv[0])):
        n = len(rs)
        print(f"{style:11s} {kind:14s} {n:4d} {sum(r['kept_without'] == r['n'] for r in rs) / n:20.2f} "
              f"{sum(r['E'] < r['cost'] for r in rs) / n:9.2f} {sum(r['model'] < r['cost'] for r in rs) / n:13.2f} "
              f"{sum(r['E'] for r in rs) / n:7.2f} {sum(r['model'] for r in rs) / n:11.2f}", file=out)
    failed = [r for r in rows if "failed" in r]
    if failed:
        print(f"{len(failed)} statements whose truth without them the style could not demonstrate "
              f"(seeds {sorted({r['seed'] for r in failed})})", file=out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="0-79", help="generated seeds (default: development seeds 0-79)")
    ap.add_argument("--jobs", type=int, default=1, help="cases measured at once, each in its own process")
    ap.add_argument("--out", help="also write every statement's row to this JSON file")
    args = ap.parse_args()
    seeds = parse_seeds(args.seeds)
    rows: list[dict] = []
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as ex:
            for r in ex.map(run_case, seeds):
                rows += r
    else:
        for seed in seeds:
            rows += run_case(seed)
    if args.out:
        Path(args.out).write_text(json.dumps(rows, indent=1))
    print(f"{len(seeds)} cases, {len(rows)} statements of their truths")
    print_report(rows)


if __name__ == "__main__":
    main()
