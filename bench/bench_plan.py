"""Planner benchmark: time to the first arrangement, rejection sampling, diversity.

For each public case (``shared/data/bench``), fresh inventories of 6 to 12
movable objects (2 to 4 per class, sizes from ``sizes.json``, the case's box
walls fixed) are planned against ``gt.spec``; the same problems are then
solved by rejection sampling: every movable object gets a uniform random
position on the planner's grid inside the space, until the specification
holds (overlaps allowed, which only helps the sampler), at most ``--cap``
tries.  A 40-object problem (the fruit rules in a larger box) follows, and
the diversity of ``--count`` arrangements is measured as the mean distance
an object moves between two of them (objects of a class matched optimally).

Everything printed is measured here.  Run: ``python bench/bench_plan.py``.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import time
from fractions import Fraction
from pathlib import Path

import numpy as np

from parcc import Scene, holds, load_spec
from parcc.logic.vector import SceneBatch, evaluate
from parcc.plan import inventory_from_dict, plan
from parcc.plan.diversity import pairwise_displacement
from parcc.plan.grid import derive_resolution

ROOT = Path(__file__).resolve().parents[1]


def bench_dir() -> Path:
    for base in (ROOT, *ROOT.parents):
        p = base / "shared" / "data" / "bench"
        if p.is_dir():
            return p
    sys.exit("bench data not found (shared/data/bench beside the repository)")


def case_inventories(d: Path, rng: random.Random, n: int) -> list[Scene]:
    demos = json.loads((d / "demos.json").read_text())
    first = demos["scenes"][0] if isinstance(demos, dict) else demos[0]
    sizes = json.loads((d / "sizes.json").read_text())
    walls = [o for o in first["objects"] if o.get("fixed")]
    out = []
    while len(out) < n:
        counts = {c: rng.randint(2, 4) for c in sizes}
        if not 6 <= sum(counts.values()) <= 12:
            continue  # the brief's range: 6 to 12 movable objects
        items = [{"class": c, "width": w, "height": h, "count": counts[c]} for c, (w, h) in sizes.items()]
        out.append(inventory_from_dict({"space": first["space"], "objects": walls + items}))
    return out


def big_inventory() -> Scene:
    """40 movable objects with the fruit case's classes, in a 24 x 24 box."""
    walls = [
        {"id": "wallS", "class": "WallS", "x": 16, "y": 3.5, "width": 26, "height": 1, "fixed": True},
        {"id": "wallN", "class": "WallN", "x": 16, "y": 28.5, "width": 26, "height": 1, "fixed": True},
        {"id": "wallW", "class": "WallW", "x": 3.5, "y": 16, "width": 1, "height": 24, "fixed": True},
        {"id": "wallE", "class": "WallE", "x": 28.5, "y": 16, "width": 1, "height": 24, "fixed": True},
    ]
    items = [{"class": "Apple", "width": 2, "height": 2, "count": 14},
             {"class": "Orange", "width": 2, "height": 2, "count": 13},
             {"class": "Can", "width": 2, "height": 3, "count": 13}]
    return inventory_from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 32, "ymax": 32}, "objects": walls + items})


def time_plan(formula, inv: Scene, seed: int, time_limit: float) -> tuple[float, str]:
    t = time.perf_counter()
    res = plan(formula, inv, seed=seed, time_limit=time_limit)
    return time.perf_counter() - t, res.status


def rejection(formula, inv: Scene, rng: np.random.Generator, cap: int, batch: int = 2000) -> tuple[int | None, float]:
    """Tries until a uniform random placement on the grid satisfies the formula."""
    t = time.perf_counter()
    movable = [i for i, o in enumerate(inv.objects) if not o.fixed]
    r = derive_resolution(inv, movable)
    sp = inv.space
    lows, highs = {}, {}
    for i in movable:
        o = inv.objects[i]
        lows[i] = (int(np.ceil(Fraction(sp.xmin) / r)), int(np.ceil(Fraction(sp.ymin) / r)))
        highs[i] = (int((Fraction(sp.xmax) - Fraction(o.width)) // r),
                    int((Fraction(sp.ymax) - Fraction(o.height)) // r))
    # One batch layout, reused: only the edges of the movable objects change.
    sb = SceneBatch([inv] * batch)
    slots = {}
    for cls, blk in sb.blocks.items():
        for col in range(blk.width):
            slots[int(blk.index[0, col])] = (cls, col)
    rf = float(r)
    tries = 0
    while tries < cap:
        n = min(batch, cap - tries)
        placed = {}
        for i in movable:
            o = inv.objects[i]
            gx = rng.integers(lows[i][0], highs[i][0] + 1, size=batch)
            gy = rng.integers(lows[i][1], highs[i][1] + 1, size=batch)
            x0, y0 = gx * rf, gy * rf
            placed[i] = (x0, y0)
            cls, col = slots[i]
            b = sb.blocks[cls].boxes
            b.xmin[:, col], b.ymin[:, col] = x0, y0
            b.xmax[:, col], b.ymax[:, col] = x0 + o.width, y0 + o.height
        sb._cache.clear()
        ok = np.flatnonzero(evaluate(formula, sb)[:n])
        if ok.size:
            s = int(ok[0])
            objs = [o.moved(placed[k][0][s] + o.width / 2, placed[k][1][s] + o.height / 2) if k in placed else o
                    for k, o in enumerate(inv.objects)]
            assert holds(formula, inv.with_objects(objs)), "vectorised and reference evaluators disagree"
            return tries + s + 1, time.perf_counter() - t
        tries += n
    return None, time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--inventories", type=int, default=8, help="inventories per case (default 8)")
    ap.add_argument("--rejection", type=int, default=3, help="inventories per case for rejection sampling (default 3)")
    ap.add_argument("--cap", type=int, default=100_000, help="rejection sampling tries (default 100000)")
    ap.add_argument("--count", type=int, default=5, help="arrangements for the diversity figure (default 5)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    nrng = np.random.default_rng(args.seed)
    d = bench_dir()
    cases = sorted(p.name for p in d.iterdir() if (p / "gt.spec").is_file())

    print("time to the first arrangement (gt.spec, fresh inventories, 1 worker)")
    print(f"{'case':10} {'objects':>8} {'n':>3} {'median s':>9} {'max s':>7}  statuses")
    problems = []
    all_times = []
    for case in cases:
        formula = load_spec(d / case / "gt.spec")
        invs = case_inventories(d / case, rng, args.inventories)
        times, statuses = [], []
        for k, inv in enumerate(invs):
            t, st = time_plan(formula, inv, k, 10.0)
            times.append(t)
            statuses.append(st)
        all_times += times
        sizes = [sum(not o.fixed for o in inv.objects) for inv in invs]
        print(f"{case:10} {min(sizes):>3}-{max(sizes):<4} {len(invs):>3} {statistics.median(times):>9.3f} "
              f"{max(times):>7.3f}  {dict((s, statuses.count(s)) for s in sorted(set(statuses)))}")
        problems += [(case, formula, inv, t) for inv, t in zip(invs[: args.rejection], times, strict=False)]
    print(f"{'all':10} {'':8} {len(all_times):>3} {statistics.median(all_times):>9.3f} {max(all_times):>7.3f}")

    big = big_inventory()
    formula = load_spec(d / "fruit" / "gt.spec") if "fruit" in cases else None
    if formula is not None:
        times = []
        for k in range(3):
            t, st = time_plan(formula, big, k, 30.0)
            times.append(t)
        print(f"{'fruit-40':10} {40:>8} {3:>3} {statistics.median(times):>9.3f} {max(times):>7.3f}  "
              f"(last status: {st})")
        problems.append(("fruit-40", formula, big, statistics.median(times)))

    print()
    print(f"rejection sampling: uniform positions on the grid, until gt.spec holds, cap {args.cap} tries")
    print(f"{'case':10} {'objects':>8} {'tries':>8} {'sampler s':>10} {'planner s':>10} {'ratio':>8}")
    for case, formula, inv, t_plan in problems:
        tries, t_rej = rejection(formula, inv, nrng, args.cap)
        n = sum(not o.fixed for o in inv.objects)
        if tries is None:
            print(f"{case:10} {n:>8} {'>' + str(args.cap):>8} {t_rej:>10.3f} {t_plan:>10.3f} "
                  f"{'>' + format(t_rej / t_plan, '.1f'):>8}")
        else:
            print(f"{case:10} {n:>8} {tries:>8} {t_rej:>10.3f} {t_plan:>10.3f} {t_rej / t_plan:>8.1f}")

    print()
    print(f"diversity of {args.count} arrangements (mean displacement per movable object between two of them,")
    print("objects of a class matched optimally; scene units)")
    print(f"{'case':10} {'objects':>8} {'found':>6} {'mean':>7} {'min pair':>9} {'time s':>7}")
    for case in cases:
        formula = load_spec(d / case / "gt.spec")
        inv = case_inventories(d / case, random.Random(args.seed + 1), 1)[0]
        t = time.perf_counter()
        res = plan(formula, inv, count=args.count, seed=args.seed, time_limit=10.0)
        t = time.perf_counter() - t
        disp = pairwise_displacement(res.scenes)
        n = sum(not o.fixed for o in inv.objects)
        print(f"{case:10} {n:>8} {len(res.scenes):>6} {statistics.mean(disp) if disp else 0:>7.2f} "
              f"{min(disp) if disp else 0:>9.2f} {t:>7.3f}")


if __name__ == "__main__":
    main()
