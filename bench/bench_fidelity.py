"""Fidelity benchmark: intent and acceptance of inferred specifications, per case and method.

Intent and acceptance are as defined in ``shared/data/bench/README.md``
(implemented in :mod:`parcc.fidelity`, with the project's planner).  Cases:

* the public cases (``shared/data/bench``: their ``gt.spec``, ``demos.json``
  and ``sizes.json``);
* the project's own cases in ``bench/fidelity/cases.json``, whose 8
  demonstrations are planned from the true specification (diverse by seed) on
  inventories of 2–4 objects per class.  Cases marked ``dev`` were used while
  designing methods; ``heldout`` ones only measured.

``--corrupt`` moves one object of one demonstration to a random free spot where
it breaks a true rule, and prints the same table.

Run: ``python bench/bench_fidelity.py [--methods paper-N2,paper-N3,...] [--cases a,b] [--corrupt]
[--inventories 20] [--split all|dev|heldout|public]``.  Prints measured numbers only.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))

from parcc import load_scenes, parse  # noqa: E402
from parcc.fidelity import corrupt, fidelity, make_demonstrations, make_inventories  # noqa: E402
from parcc.infer import infer  # noqa: E402

METHODS = {
    "paper-N2": dict(method="paper", max_length=2),
    "paper-N3": dict(method="paper", max_length=3),
    "conditional": dict(method="conditional", max_length=3),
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


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--methods", default="paper-N2,paper-N3,conditional",
                    help="comma-separated; 'ablation' adds the conditional method without each ingredient")
    ap.add_argument("--cases", default="")
    ap.add_argument("--split", default="all", choices=("all", "dev", "heldout", "public"))
    ap.add_argument("--inventories", type=int, default=20)
    ap.add_argument("--corrupt", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--set", action="append", default=[], metavar="K=V",
                    help="override a ConditionalSettings field for every conditional method (repeatable), "
                         "e.g. --set planned=4 --set thresholds=2,6,8; each ablation keeps its own change")
    args = ap.parse_args()
    methods = [m for m in args.methods.split(",") if m]
    if "ablation" in methods:
        methods.remove("ablation")
        methods += ["conditional"] * ("conditional" not in methods) + ["cond" + k for k in ABLATION]
    for m in methods:
        if m not in METHODS:
            sys.exit(f"unknown method {m!r}; known: {', '.join(METHODS)}")
    if args.set:
        _override(args.set)
    cases = load_cases(args.split)
    if args.cases:
        keep = set(args.cases.split(","))
        cases = [c for c in cases if c[0] in keep]

    print(f"{'case':12s} {'split':8s} {'method':16s} {'intent':>6s} {'sparse':>6s} {'accept':>6s} {'clauses':>7s}"
          f" {'infer s':>8s}")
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
                from parcc.fidelity import _plan_one

                truth_plans = [_plan_one(truth, inv, 7919 * args.seed + i, 10.0) for i, inv in enumerate(inventories)]
            fd = fidelity(r.spec, truth, inventories, seed=args.seed, truth_plans=truth_plans, sparse=sparse)
            rows.append((name, split, m, fd.intent, fd.acceptance, len(r.spec.clauses), dt, fd.sparse_intent))
            print(f"{name:12s} {split:8s} {m:16s} {fd.intent:6.2f} {fd.sparse_intent:6.2f} {fd.acceptance:6.2f}"
                  f" {len(r.spec.clauses):7d} {dt:8.2f}", flush=True)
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
