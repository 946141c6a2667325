"""Benchmark: the two parts of bayes's confidence against the truth, on generated cases.

A clause's confidence is ``r + (1 - r)·k`` (docs/inference.md, "Confidence"):
``r = σ(z)`` the posterior that it is a rule, ``k`` the chance that the
demonstrations' objects keep it anyway where q₀ and the accepted rules put
them.  For every clause bayes scores, this prints what calibration the
confidence, and variants of it, would have, each bin's mean beside the share
of its clauses that hold on the truth's arrangements (the same arrangements,
plans and seeds as ``bench_fidelity.py --generated``), and where the
confident-but-wrong clauses of the middle bins come from.

With ``--exact`` a clause also counts as holding only where the truth implies
it: for every evaluation inventory, CP-SAT finds no arrangement of it (the
planner's grid, no overlaps) that keeps the truth and breaks the clause.  The
8 arrangements alone give an upper bound: a clause they all keep by chance
counts as holding.

Run: ``python bench/bench_confidence.py --seeds 0-79 [--jobs 2] [--exact] [--out rows.jsonl]``
(development seeds only: this is a tool to look with, not a report).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_fidelity import GEN_INVENTORIES, GEN_PLAN_EFFORT, GEN_PLAN_TIME, parse_seeds  # noqa: E402

VARIANTS = {
    "r + (1-r)k": lambda r: r["conf"],
    "r alone": lambda r: r["r"],
    "r + (1-r)[k=1]": lambda r: r["r"] + (1 - r["r"]) * (r["kept"] > 1 - 1e-6),
    "r + (1-r)k^2": lambda r: r["r"] + (1 - r["r"]) * max(r["kept"], 0.0) ** 2,
}


def breakable(truth, clause, scene) -> bool | None:
    """Is there an arrangement of ``scene``'s inventory (its fixed objects kept) that keeps ``truth`` and breaks
    ``clause``?  None: the solver reached its limit."""
    from ortools.sat.python import cp_model

    from parcc.plan.encode import Encoding
    from parcc.plan.grid import Grid, derive_resolution

    movable = [i for i, o in enumerate(scene.objects) if not o.fixed]
    enc = Encoding(scene, movable, Grid(derive_resolution(scene, movable)))
    for o in truth.clauses:
        enc.enforce(o)
    lit = enc.truth(clause)
    if isinstance(lit, bool):
        return not lit
    enc.model.add_bool_and([enc.negate(lit)])
    solver = cp_model.CpSolver()
    solver.parameters.max_deterministic_time = 2.0
    solver.parameters.num_workers = 1
    code = solver.solve(enc.model)
    if code in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return True
    return False if code == cp_model.INFEASIBLE else None


def implied(truth, clause, plans) -> tuple[bool, int]:
    """(the truth implies ``clause`` on every plan's inventory, how many proofs were undecided: counted as
    implied)."""
    undecided = 0
    for p in plans:
        b = breakable(truth, clause, p)
        if b:
            return False, undecided
        undecided += b is None
    return True, undecided


def case_rows(seed: int, exact: bool = False) -> list[dict]:
    """One row per clause bayes scored on the generated case of ``seed`` (with unprompted arrangements too)."""
    from parcc.fidelity.generate import generate_case
    from parcc.fidelity.measure import _plan_one
    from parcc.infer import infer
    from parcc.logic.printer import to_text
    from parcc.logic.vector import SceneBatch

    case = generate_case(seed)
    invs = case.inventories(GEN_INVENTORIES, seed=seed * 31 + 1)
    plans = [p for i, inv in enumerate(invs)
             if (p := _plan_one(case.truth, inv, 7919 * seed + i, GEN_PLAN_TIME, effort=GEN_PLAN_EFFORT)) is not None]
    if not plans:
        return []
    batch = SceneBatch(plans)
    movable = {o.cls for d in case.demos for o in d.objects if not o.fixed}
    out = []
    for null in ([None, case.null] if case.null else [None]):
        result = infer(case.demos, seed=0, nonspec=null, progress=False, minimal=False)
        for s in result.scored:
            r = 1.0 / (1.0 + math.exp(-max(min(s.score, 50.0), -50.0)))
            per = batch.clause(s.clause)
            lits = s.clause.literals
            out.append({"seed": seed, "style": case.style, "null": null is not None, "clause": to_text(s.clause),
                        "r": r, "kept": (s.holds - r) / (1 - r) if r < 1 else 1.0, "conf": s.holds,
                        "hold": bool(per.all()), "share": float(per.mean()), "accepted": s.kept, "kind": s.null,
                        "negated": lits[0].negated, "movable": any(lit.target in movable for lit in lits),
                        "literals": len(lits)})
            if exact:
                out[-1]["exact"], out[-1]["undecided"] = (
                    implied(case.truth, s.clause, plans) if out[-1]["hold"] else (False, 0))
    return out


def table(rows: list[dict], key: str = "hold") -> str:
    """Per variant: how many of the ten bins are within 0.1, and each bin's mean → share that holds (``key``)."""
    hold = np.array([r[key] for r in rows], dtype=float)
    lines = []
    for name, conf in VARIANTS.items():
        c = np.array([conf(r) for r in rows])
        bins = np.minimum((c * 10).astype(int), 9)
        cells, ok = [], 0
        for b in range(10):
            m = bins == b
            if not m.any():
                cells.append("-")
                continue
            ok += abs(hold[m].mean() - c[m].mean()) <= 0.1
            cells.append(f"{c[m].mean():.2f}>{hold[m].mean():.2f}")
        lines.append(f"{name:15s} {ok:2d}/10  " + " ".join(cells))
    return "\n".join(lines)


def sources(rows: list[dict], lo: float = 0.4, hi: float = 0.9) -> str:
    """The clauses whose shipped confidence is in [lo, hi), by kind, largest groups first."""
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        if lo <= r["conf"] < hi:
            key = ("accepted" if r["accepted"] else "rejected", r["kind"], "negated" if r["negated"] else "positive",
                   "movable" if r["movable"] else "fixed", f"{r['literals']} lit")
            groups[key].append(r)
    lines = [f"{'group':58s} {'n':>5s} {'conf':>5s} {'r':>5s} {'k':>5s} {'hold':>5s} {'each':>5s}"]
    for key, g in sorted(groups.items(), key=lambda kv: -len(kv[1]))[:10]:
        def mean(f: str, g: list[dict] = g) -> float:
            return float(np.mean([x[f] for x in g]))
        lines.append(f"{' '.join(map(str, key)):58s} {len(g):5d} {mean('conf'):5.2f} {mean('r'):5.2f} "
                     f"{mean('kept'):5.2f} {mean('hold'):5.2f} {mean('share'):5.2f}")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-79")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", help="write every clause's row here (JSON lines)")
    ap.add_argument("--exact", action="store_true", help="also judge against what the truth implies (CP-SAT)")
    args = ap.parse_args()
    seeds = parse_seeds(args.seeds)
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        rows = [row for part in pool.map(partial(case_rows, exact=args.exact), seeds) for row in part]
    if args.out:
        Path(args.out).write_text("".join(json.dumps(r) + "\n" for r in rows))
    plain = [r for r in rows if not r["null"]]
    print(f"{len(plain)} clauses scored by bayes on {len({r['seed'] for r in plain})} cases "
          f"(bin: mean confidence > share that holds on the truth's arrangements)")
    print(table(plain))
    if args.exact:
        undecided = sum(r["undecided"] > 0 for r in plain)
        print(f"\nagainst what the truth implies on every evaluation inventory ({undecided} clauses with an "
              "undecided proof, counted as implied):")
        print(table(plain, "exact"))
    print("\nwhere the shipped confidence's 0.4-0.9 bins come from (each: the share of single truth arrangements):")
    print(sources(plain))
    with_null = [r for r in rows if r["null"]]
    if with_null:
        print(f"\nwith the person's unprompted arrangements ({len(with_null)} clauses):")
        print(table(with_null))


if __name__ == "__main__":
    main()
