"""Fidelity benchmark: intent, acceptance and sparse intent of inferred specifications, per case and method.

Intent, acceptance and sparse intent are as defined in
``shared/data/bench/README.md`` (implemented in :mod:`parcc.fidelity`, with
the project's planner).  Two suites:

* ``--suite handwritten`` (the default without ``--generated``): the public
  cases (``shared/data/bench``) and the project's own 15 cases in
  ``bench/fidelity/cases.json``, whose 8 demonstrations are planned from the
  true specification (diverse by seed) on inventories of 2–4 objects per
  class.  Cases marked ``dev`` were used while designing methods;
  ``heldout`` ones only measured.  ``--corrupt`` moves one object of one
  demonstration to a random free spot where it breaks a true rule.
* ``--generated`` (issue #13): cases drawn by :func:`parcc.fidelity.generate_case`,
  one per seed: a random truth from rule families, demonstrations in a style
  (``--styles all`` gives seed s the style ``STYLE_NAMES[s % 5]``; a list
  cycles through its styles the same way), every number of demonstrations in
  ``--demos`` and every noise kind in ``--noise``.  Development seeds 0–99 are
  for designing methods; report seeds 1000 and up are for docs/fidelity.md.
  Tidy cases also run ``paper-N2+null`` and ``bayes+null``: the paper's method
  and the default given the same person's unprompted arrangements as their
  null (``nonspec``).  ``bayes+truth`` begins the default at each case's
  truth (the model's own optimum near it, and the part of the truth that
  pays its prior: the ``truth-kept`` rows).

Run: ``python bench/bench_fidelity.py [--methods paper-N2,paper-N3,...] [--cases a,b] [--corrupt]
[--inventories 20] [--split all|dev|heldout|public]``, or
``python bench/bench_fidelity.py --generated --seeds 1000-1199 [--styles all] [--demos 8] [--noise none]
[--methods ...] [--format json] [--quick]``; ``--from FILE`` prints the tables of an earlier JSON run.
Prints measured numbers only.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))

# After the sys.path line above, so that a checkout's own src is imported, not an installed parcc.
from parcc import load_scenes, parse  # noqa: E402
from parcc.fidelity import corrupt, fidelity, make_demonstrations, make_inventories  # noqa: E402
from parcc.infer import infer  # noqa: E402

METHODS = {
    "paper-N2": dict(method="paper", max_length=2),
    "paper-N3": dict(method="paper", max_length=3),
    "conditional": dict(method="conditional", max_length=3),
    "bayes": dict(method="bayes"),
    # the model's own optimum near the truth, not a method: bayes begun at the case's truth (generated cases)
    "bayes+truth": dict(method="bayes", start="truth"),
}
# The ablation: the conditional method with one ingredient switched off.
ABLATION = {
    "-planned-null": dict(conditional=False),       # everything against uniform scattering
    "-never-touches": dict(negation=False),        # no "A never touches B" hypothesis
    "-violations": dict(violations=0),             # no violation budget
    "-adaptive": dict(adaptive=False),             # fixed thresholds, not log(#hypotheses)
    "-scene-cap": dict(scene_cap=None),            # objects counted as independent witnesses
    "-unit-conditioning": dict(condition_units=False),
    "-together": dict(together=False),             # one clause per round only
    "-grounded-first": dict(grounded_first=False), # strongest clause first, whatever it is about
    "-recheck": dict(recheck=False),               # no backward re-check
    "-set-aside": dict(set_aside=False),           # objects outside the box count as evidence
}


def _ablation_methods():
    from dataclasses import replace

    from parcc.infer.conditional import ConditionalSettings

    out = {}
    for name, change in ABLATION.items():
        out["cond" + name] = dict(method="conditional", max_length=3,
                                  conditional=replace(ConditionalSettings(), **change))
    return out


METHODS.update(_ablation_methods())


def _override(items: list[str]) -> None:
    """Apply ``--set K=V`` (repeatable) to every conditional method, under each ablation's own change."""
    from dataclasses import fields, replace

    from parcc.infer.conditional import ConditionalSettings

    base = ConditionalSettings()
    kinds = {f.name: str(f.type) for f in fields(ConditionalSettings)}
    change = {}
    for item in items:
        k, eq, v = item.partition("=")
        if k not in kinds or not eq:
            sys.exit(f"--set {item!r}: expected K=V with K one of {', '.join(kinds)}")
        default, kind = getattr(base, k), kinds[k]
        try:
            if v.lower() == "none":
                if "None" not in kind:
                    raise ValueError("this setting cannot be none")
                change[k] = None
            elif isinstance(default, bool):
                words = {"true": True, "yes": True, "1": True, "false": False, "no": False, "0": False}
                if v.lower() not in words:
                    raise ValueError("expected true or false")
                change[k] = words[v.lower()]
            elif isinstance(default, tuple):
                change[k] = tuple(float(x) for x in v.split(","))
            elif isinstance(default, int) or kind.startswith("int"):   # also `int | None` fields
                change[k] = int(v)
            else:
                change[k] = float(v)
        except ValueError as e:
            sys.exit(f"--set {item!r}: {e}")
    for m, kw in METHODS.items():
        if kw["method"] != "conditional":
            continue
        own = ABLATION.get(m[len("cond"):], {}) if m.startswith("cond-") else {}
        kw["conditional"] = replace(replace(base, **change), **own)
        if "max_length" in change:
            kw["max_length"] = change["max_length"]


def bench_dir() -> Path | None:
    for base in (HERE.parent, *HERE.parent.parents):
        p = base / "shared" / "data" / "bench"
        if p.is_dir():
            return p
    return None


def load_cases(split: str):
    """(name, split, truth, demos, template scene, sizes) for every case."""
    out = []
    bd = bench_dir()
    if bd is not None and split in ("all", "public"):
        for case in ("fruit", "kitting", "stacking"):
            d = bd / case
            demos = load_scenes(d / "demos.json")
            sizes = json.loads((d / "sizes.json").read_text())
            out.append((case, "public", parse((d / "gt.spec").read_text()), demos, sizes))
    if split == "public":
        return out
    template = _box_template()
    for name, c in json.loads((HERE / "fidelity" / "cases.json").read_text()).items():
        if split not in ("all", c["split"]):
            continue
        truth = parse("\n".join(c["spec"]))
        inv = make_inventories(template, c["sizes"], 8, seed=hash_seed(name))
        demos = make_demonstrations(truth, inv, seed=hash_seed(name))
        out.append((name, c["split"], truth, demos, c["sizes"]))
    return out


def hash_seed(name: str) -> int:
    return sum((i + 1) * ord(ch) for i, ch in enumerate(name)) % 100_000


def _box_template():
    from parcc import Box, Scene, Space

    walls = (
        Box("wallS", "WallS", 10.0, 3.5, 14, 1, fixed=True),
        Box("wallN", "WallN", 10.0, 16.5, 14, 1, fixed=True),
        Box("wallW", "WallW", 3.5, 10.0, 1, 12, fixed=True),
        Box("wallE", "WallE", 16.5, 10.0, 1, 12, fixed=True),
    )
    return Scene(Space(0, 0, 24, 24), walls)


# ------------------------------------------------------------------------------
# The generated suite (issue #13)

#: Evaluation inventories per generated case, and as many sparse ones.
GEN_INVENTORIES = 8
#: Seconds each evaluation arrangement may take to plan.
GEN_PLAN_TIME = 5.0
#: The planner's improvement budget per evaluation arrangement (CP-SAT deterministic seconds; None: the
#: planner's own, 0.25).  0.05 on development seeds 0-39: 3 of 440 measurements moved, by one
#: arrangement each (no mean by more than 0.003), and evaluation took a third less time
#: (docs/fidelity.md, "Evaluation").
GEN_PLAN_EFFORT: float | None = 0.05


def parse_seeds(text: str) -> list[int]:
    """``1000-1199``, ``0,3,7`` or a mix: ``0-9,20``."""
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        lo, dash, hi = part.partition("-")
        try:
            out += list(range(int(lo), int(hi) + 1)) if dash else [int(lo)]
        except ValueError:
            sys.exit(f"--seeds {text!r}: expected numbers and ranges such as 1000-1199 or 0,3,7")
    return out


def _confidence(s) -> float:
    return float(s.confidence) if getattr(s, "confidence", None) is not None else float(1.0 - s.p)


def _truth_batch(truth_plans):
    """The truth's planned arrangements as one batch (None when none was planned)."""
    from parcc.logic.vector import SceneBatch

    plans = [t for t in truth_plans if t is not None]
    return SceneBatch(plans) if plans else None


def _calibration_pairs(result, batch) -> list[list]:
    """(confidence, holds in the truth) for every clause the method scored; ``batch``: :func:`_truth_batch`."""
    if batch is None:
        return []
    return [[round(_confidence(s), 4), bool(np.all(batch.clause(s.clause)))] for s in result.scored]


def _kept_clauses(result, batch) -> list[list]:
    """(clause, kind, confidence, score, holds in the truth) for every clause the method kept: which output rules are
    false, and how sure the method was of them."""
    from parcc.logic.printer import to_text

    return [[to_text(s.clause), s.null, round(_confidence(s), 4), None if s.score is None else round(float(s.score), 3),
             None if batch is None else bool(np.all(batch.clause(s.clause)))] for s in result.clauses]


def run_case(seed: int, style: str, demos: int, noise: str, methods: list[str], inventories: int,
             plan_time: float = GEN_PLAN_TIME, effort: float | None = GEN_PLAN_EFFORT) -> list[dict]:
    """Rows (one per method) for the generated case of ``seed``."""
    from parcc.fidelity.generate import generate_case
    from parcc.logic.printer import to_text

    t0 = time.perf_counter()
    case = generate_case(seed, style=style, demos=demos, noise=noise)
    made = time.perf_counter() - t0
    invs = case.inventories(inventories, seed=seed * 31 + 1)
    sparse = case.inventories(inventories, seed=seed * 31 + 2, sparse=True)
    from parcc.fidelity.measure import _plan_one

    truth_plans = [_plan_one(case.truth, inv, 7919 * seed + i, plan_time, effort=effort) for i, inv in enumerate(invs)]
    batch = _truth_batch(truth_plans)
    cache: dict = {}
    runs = [(m, METHODS[m], None) for m in methods]
    for m in ("paper-N2", "bayes"):
        if case.null and m in methods:
            runs.append((f"{m}+null", METHODS[m], case.null))
    rows = []
    mix = [m for m in case.mixing]
    for name, kw, null in runs:
        t = time.perf_counter()
        kw = {**kw, "start": case.truth} if kw.get("start") == "truth" else kw
        r = infer(case.demos, seed=0, nonspec=null, progress=False, **kw)
        dt = time.perf_counter() - t
        fd = fidelity(r.spec, case.truth, invs, seed=seed, time_limit=plan_time, truth_plans=truth_plans,
                      sparse=sparse, cache=cache, effort=effort)
        rows.append({
            "seed": seed, "style": case.style, "base_style": case.base_style, "domain": case.domain,
            "families": list(case.families), "demos": demos, "noise": noise, "method": name,
            "intent": fd.intent, "acceptance": fd.acceptance, "sparse_intent": fd.sparse_intent,
            "seconds": round(dt, 4), "clauses": len(r.spec.clauses), "unplannable": fd.unplannable,
            "truth": to_text(case.truth), "inferred": to_text(r.spec), "redraws": case.redraws,
            "redraw_reasons": list(case.reasons), "classes": len(case.sizes),
            "mixing": [[round(m.rhat, 3), round(m.ess, 1), round(m.acceptance, 3)] for m in mix],
            "generate_seconds": round(made, 3), "plan_effort": effort,
            "calibration": _calibration_pairs(r, batch),
            "kept": _kept_clauses(r, batch),
        })
        if r.started is not None:
            # the truth's statements that pay their prior given the others: what the model keeps of it
            fs = fidelity(r.started, case.truth, invs, seed=seed, time_limit=plan_time, truth_plans=truth_plans,
                          sparse=sparse, cache=cache, effort=effort)
            rows[-1].update(truth_kept=to_text(r.started), truth_kept_intent=fs.intent,
                            truth_kept_sparse_intent=fs.sparse_intent)
    rows[0]["case_seconds"] = round(time.perf_counter() - t0, 3)
    return rows


def _or_exit(results, jobs):
    """``results``, one per job, or a clear exit naming the case whose worker died."""
    from concurrent.futures.process import BrokenProcessPool

    it = iter(results)
    for seed, style, n, nz, *_ in jobs:
        try:
            yield next(it)
        except BrokenProcessPool:
            sys.exit(f"seed {seed} ({style}, {n} demonstrations, noise {nz}): a worker process died while measuring "
                     "it or a case after it (a native library aborted: run that seed with --jobs 1 to see "
                     "its message); the cases before it are in --out")


def _run_job(job) -> list[dict]:
    return run_case(*job)


def print_report(rows: list[dict], out=sys.stdout) -> None:
    """The tables of the generated suite: per method × style, per family, per demonstrations, calibration."""
    from parcc.fidelity.report import calibration, calibration_table, summarise, table

    per_case = {(r["seed"], r["style"], r["demos"], r["noise"]): r for r in rows}
    redraws = sum(r["redraws"] for r in per_case.values())
    why: dict[str, int] = {}
    for r in per_case.values():
        for reason in r["redraw_reasons"]:
            kind = reason.split(":")[0]
            why[kind] = why.get(kind, 0) + 1
    # the truth's statements that pay their prior given the others (bayes+truth rows): a row of their own, a subset
    # of the truth (acceptance 1 by construction); its seconds are those of the bayes+truth run that judged them
    rows = rows + [{**r, "method": "truth-kept", "intent": r["truth_kept_intent"], "acceptance": 1.0,
                    "sparse_intent": r["truth_kept_sparse_intent"], "calibration": []}
                   for r in rows if "truth_kept_intent" in r]
    print(f"cases: {len(per_case)}; truths redrawn before they could be demonstrated: {redraws}"
          + (" (" + ", ".join(f"{k}: {v}" for k, v in sorted(why.items())) + ")" if why else ""), file=out)
    chains = [m for r in per_case.values() for m in r.get("mixing", ())]
    if chains:
        rh = np.array([m[0] for m in chains])
        print(f"uniform style: {len(chains)} chains; split R-hat mean {rh.mean():.2f}, below 1.1 in "
              f"{(rh < 1.1).mean():.0%}; effective sample size (second half) mean "
              f"{np.mean([m[1] for m in chains]):.1f}; acceptance mean {np.mean([m[2] for m in chains]):.2f}",
              file=out)
    first = [r for r in rows if "case_seconds" in r]
    if first:
        print(f"wall seconds per case (generation, inference of every method, evaluation): "
              f"mean {np.mean([r['case_seconds'] for r in first]):.1f}, "
              f"max {max(r['case_seconds'] for r in first):.1f}, total {sum(r['case_seconds'] for r in first):.0f}",
              file=out)
    for by in (("method",), ("method", "style"), ("method", "noise"), ("method", "demos"), ("method", "domain"),
               ("method", "families")):
        if by[-1] in ("noise", "demos") and len({r[by[-1]] for r in rows}) < 2:
            continue
        print(file=out)
        print(table(summarise(rows, by), by), file=out)
    print(file=out)
    cal = calibration((r["method"], c, h) for r in rows for c, h in r["calibration"])
    print(calibration_table(cal), file=out)


def main_generated(args, methods: list[str]) -> None:
    from parcc.fidelity.generate import NOISE_NAMES, STYLE_NAMES

    seeds = parse_seeds(args.seeds)
    if args.quick:
        seeds = seeds[:20]
    styles = list(STYLE_NAMES) if args.styles == "all" else [x for x in args.styles.split(",") if x]
    for st in styles:
        if st not in STYLE_NAMES:
            sys.exit(f"unknown style {st!r}; known: {', '.join(STYLE_NAMES)}")
    noises = list(NOISE_NAMES[1:]) if args.noise == "all" else [x for x in args.noise.split(",") if x]
    for nz in noises:
        if nz not in NOISE_NAMES:
            sys.exit(f"unknown noise {nz!r}; known: {', '.join(NOISE_NAMES)}")
    try:
        counts = [int(x) for x in str(args.demos).split(",") if x]
    except ValueError:
        sys.exit(f"--demos {args.demos!r}: expected numbers such as 8 or 3,5,8,15")
    rows: list[dict] = []
    start = time.perf_counter()
    text = args.format == "text"
    jobs = [(seed, styles[seed % len(styles)], n, nz, methods, args.inventories or GEN_INVENTORIES, GEN_PLAN_TIME,
             args.plan_effort) for seed in seeds for n in counts for nz in noises]
    if args.jobs > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        # not multiprocessing.Pool: a worker that dies (a native library aborting the process) leaves its
        # imap waiting for ever; an executor reports it (BrokenProcessPool)
        pool = ProcessPoolExecutor(args.jobs, mp_context=multiprocessing.get_context("fork"))
        results = pool.map(_run_job, jobs)
    else:
        pool = None
        results = map(_run_job, jobs)
    try:
        for (seed, style, n, nz, *_), got in zip(jobs, _or_exit(results, jobs), strict=True):   # one per job
            rows += got
            if args.out:   # after every case, so that a run cut short keeps what it measured
                Path(args.out).write_text(json.dumps(rows))
            for r in got:
                line = (f"{seed:5d} {style:10s} {n:3d} {nz:7s} {r['method']:14s} {r['intent']:6.2f} "
                        f"{r['sparse_intent']:6.2f} {r['acceptance']:6.2f} {r['clauses']:4d} {r['seconds']:7.2f}")
                print(line, file=sys.stdout if text else sys.stderr, flush=True)
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
    if args.out:
        Path(args.out).write_text(json.dumps(rows))
    if text:
        print(f"\nmeasured in {time.perf_counter() - start:.0f} s")
        print_report(rows)
    else:
        print(json.dumps(rows))



def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--methods", default="paper-N2,paper-N3,conditional,bayes",
                    help="comma-separated; 'ablation' adds the conditional method without each ingredient")
    ap.add_argument("--cases", default="")
    ap.add_argument("--split", default="all", choices=("all", "dev", "heldout", "public"))
    ap.add_argument("--inventories", type=int, default=20)
    ap.add_argument("--corrupt", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--set", action="append", default=[], metavar="K=V",
                    help="override a ConditionalSettings field for every conditional method (repeatable), "
                         "e.g. --set planned=4 --set thresholds=2,6,8; each ablation keeps its own change")
    ap.add_argument("--suite", default=None, choices=("handwritten", "generated"))
    ap.add_argument("--generated", action="store_true", help="the generated suite (same as --suite generated)")
    ap.add_argument("--seeds", default="0-99", help="generated: seeds, e.g. 1000-1199 (report) or 0-99 (development)")
    ap.add_argument("--styles", default="all", help="generated: 'all' or a comma-separated list, cycled by seed")
    ap.add_argument("--demos", default="8", help="generated: demonstrations per case, e.g. 8 or 3,5,8,15")
    ap.add_argument("--noise", default="none", help="generated: none|move|missing|extra|two (comma-separated, or all)")
    ap.add_argument("--format", default="text", choices=("text", "json"))
    ap.add_argument("--jobs", type=int, default=1, help="generated: cases run in this many processes")
    ap.add_argument("--quick", action="store_true", help="generated: the first 20 seeds only")
    ap.add_argument("--plan-effort", type=float, default=GEN_PLAN_EFFORT,
                    help="generated: the planner's improvement budget per evaluation arrangement "
                         "(CP-SAT deterministic seconds; default: the planner's own)")
    ap.add_argument("--out", default=None, help="generated: also write the JSON rows to this file")
    ap.add_argument("--from", dest="from_", default=None, metavar="FILE", help="print the tables of a JSON run")
    args = ap.parse_args()
    if args.from_:
        print_report(json.loads(Path(args.from_).read_text()))
        return
    generated = args.generated or args.suite == "generated"
    if generated and args.inventories == 20 and "--inventories" not in sys.argv:
        args.inventories = GEN_INVENTORIES
    methods = [m for m in args.methods.split(",") if m]
    if "ablation" in methods:
        methods.remove("ablation")
        methods += ["conditional"] * ("conditional" not in methods) + ["cond" + k for k in ABLATION]
    for m in methods:
        if m not in METHODS:
            sys.exit(f"unknown method {m!r}; known: {', '.join(METHODS)}")
    if args.set:
        _override(args.set)
    if generated:
        main_generated(args, methods)
        return
    if "bayes+truth" in methods:
        sys.exit("bayes+truth begins at a generated case's truth: use it with --generated")
    cases = load_cases(args.split)
    if args.cases:
        keep = set(args.cases.split(","))
        cases = [c for c in cases if c[0] in keep]

    text = args.format == "text"
    log = sys.stdout if text else sys.stderr
    print(f"{'case':12s} {'split':8s} {'method':16s} {'intent':>6s} {'sparse':>6s} {'accept':>6s} {'clauses':>7s}"
          f" {'infer s':>8s}", file=log)
    rows = []
    for name, split, truth, demos, sizes in cases:
        if args.corrupt:
            demos = corrupt(demos, truth, seed=hash_seed(name) + 1)
        inventories = make_inventories(demos[0], sizes, args.inventories, seed=hash_seed(name) + 99)
        sparse = make_inventories(demos[0], sizes, args.inventories, seed=hash_seed(name) + 199, sparse=True)
        truth_plans = None
        for m in methods:
            t = time.perf_counter()
            r = infer(demos, seed=args.seed, **METHODS[m])
            dt = time.perf_counter() - t
            if truth_plans is None:
                from parcc.fidelity.measure import _plan_one

                truth_plans = [_plan_one(truth, inv, 7919 * args.seed + i, 10.0) for i, inv in enumerate(inventories)]
            fd = fidelity(r.spec, truth, inventories, seed=args.seed, truth_plans=truth_plans, sparse=sparse)
            rows.append((name, split, m, fd.intent, fd.acceptance, len(r.spec.clauses), dt, fd.sparse_intent))
            print(f"{name:12s} {split:8s} {m:16s} {fd.intent:6.2f} {fd.sparse_intent:6.2f} {fd.acceptance:6.2f}"
                  f" {len(r.spec.clauses):7d} {dt:8.2f}", flush=True, file=log)
    if not text:
        keys = ("case", "split", "method", "intent", "acceptance", "clauses", "seconds", "sparse_intent")
        print(json.dumps([dict(zip(keys, r, strict=True)) for r in rows]))
        return
    print()
    print(f"{'means':12s} {'split':8s} {'method':16s} {'intent':>6s} {'sparse':>6s} {'accept':>6s} {'min int':>7s}"
          f" {'min spa':>7s} {'min acc':>7s} {'mean s':>6s} {'max s':>6s}")
    for split in ("public", "dev", "heldout", "all"):
        for m in methods:
            sel = [r for r in rows if r[2] == m and (split == "all" or r[1] == split)]
            if not sel:
                continue
            it = [r[3] for r in sel]
            ac = [r[4] for r in sel]
            ts = [r[6] for r in sel]
            sp = [r[7] for r in sel]
            print(f"{'':12s} {split:8s} {m:16s} {statistics.mean(it):6.2f} {statistics.mean(sp):6.2f}"
                  f" {statistics.mean(ac):6.2f} {min(it):7.2f} {min(sp):7.2f} {min(ac):7.2f}"
                  f" {statistics.mean(ts):6.2f} {max(ts):6.2f}")


if __name__ == "__main__":
    main()
