"""Benchmark: the paper's inference, in-process and as a whole ``parcc infer`` process.

Prints measured numbers only:

1. the paper's method on the public cases at N=3 (template paper), in-process, best of 5
   (target < 0.2 s each), and the default method as a whole process (target < 5 s);
2. a generated scale case — 12 movable classes of 3–5 objects with random sizes
   1–3, 4 walls, a 40 × 40 table, 40 demonstrations, N=3, template paper,
   k_r=100 — timed as a whole ``parcc infer`` process, start-up and imports
   included (target < 0.5 s), with its peak resident memory (target < 1 GB);
3. a growth table over classes (4, 8, 16, 32) and demonstrations (10, 100, 1000);
4. the default method (bayes) against the paper's on the scale case's classes, in-process, over
   10, 20 and 40 demonstrations (issue 14's target: within 10x the paper's, near-linear growth),
   without and with the shortened view; each the best of three runs, the methods' runs interleaved.

Run: ``python bench/bench_infer.py [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from parcc import Box, Scene, Space, load_scenes
from parcc.infer import infer
from parcc.scene import dump_scenes

HERE = Path(__file__).resolve().parent
REPO = HERE.parent


def bench_dir() -> Path | None:
    for base in (REPO, *REPO.parents):
        p = base / "shared" / "data" / "bench"
        if p.is_dir():
            return p
    return None


def walls(size: float, inner: tuple[float, float]) -> list[Box]:
    lo, hi = inner
    mid, span = (lo + hi) / 2, hi - lo
    return [
        Box("wallS", "WallS", mid, lo - 0.5, span + 2, 1, fixed=True),
        Box("wallN", "WallN", mid, hi + 0.5, span + 2, 1, fixed=True),
        Box("wallW", "WallW", lo - 0.5, mid, 1, span, fixed=True),
        Box("wallE", "WallE", hi + 0.5, mid, 1, span, fixed=True),
    ]


def generated_case(n_classes: int, n_demos: int, seed: int = 0, size: float = 40.0) -> list[Scene]:
    """Demonstrations with a little structure: each class keeps to its own band of the box."""
    rng = np.random.default_rng(seed)
    inner = (4.0, size - 4.0)
    space = Space(0, 0, size, size)
    classes = [f"K{i:02d}" for i in range(n_classes)]
    dims = {c: (float(rng.integers(1, 4)), float(rng.integers(1, 4))) for c in classes}
    counts = {c: int(rng.integers(3, 6)) for c in classes}
    band = (inner[1] - inner[0]) / n_classes
    scenes = []
    for _ in range(n_demos):
        objs = walls(size, inner)
        for k, c in enumerate(classes):
            w, h = dims[c]
            for i in range(counts[c]):
                x = rng.uniform(inner[0] + w / 2, inner[1] - w / 2)
                ylo = inner[0] + k * band + h / 2
                yhi = max(ylo, inner[0] + (k + 1) * band - h / 2)
                y = rng.uniform(ylo, yhi)
                objs.append(Box(f"{c}_{i}", c, float(x), float(y), w, h))
        scenes.append(Scene(space, tuple(objs)))
    return scenes


def interleaved(fns, n: int) -> list[float]:
    """The best of ``n`` runs of each of ``fns``, run in turn (one of each, ``n`` times)."""
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(n):
        for fn, ts in zip(fns, times, strict=True):
            t = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t)
    return [min(ts) for ts in times]


def best_of(fn, n: int) -> float:
    """The best of ``n`` runs of ``fn``."""
    return interleaved([fn], n)[0]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="skip the largest growth cells")
    args = ap.parse_args()

    print("== public cases, N=3, template paper, nonspec.json as R (in-process, best of 5)")
    bd = bench_dir()
    if bd is None:
        print("  (shared/data/bench not found: skipped)")
    else:
        for case in ("fruit", "kitting", "stacking"):
            demos = load_scenes(bd / case / "demos.json")
            null = load_scenes(bd / case / "nonspec.json")
            t = best_of(lambda demos=demos, null=null: infer(demos, method="paper", nonspec=null, max_length=3), 5)
            r = infer(demos, method="paper", nonspec=null, max_length=3)
            print(f"  {case:9s} {t * 1000:7.1f} ms   candidates {r.candidates:3d}, kept {len(r.clauses):3d}"
                  "   target < 200 ms")

    print("== default inference (bayes) on the public cases, whole process (target < 3 s)")
    if bd is not None:
        for case in ("fruit", "kitting", "stacking"):
            t = time.perf_counter()
            cmd = [sys.executable, "-m", "parcc", "infer", str(bd / case / "demos.json"), "--format", "json"]
            out = subprocess.run(cmd, capture_output=True, text=True)
            dt = time.perf_counter() - t
            n = len(json.loads(out.stdout)["clauses"]) if out.returncode == 0 else -1
            print(f"  {case:9s} {dt:6.2f} s   {n} clauses")

    print("== scale case: 12 movable classes, 4 walls, 40x40, 40 demos, N=3, paper, k_r=100 (whole process)")
    demos = generated_case(12, 40, seed=1)
    n_obj = sum(len(d.objects) for d in demos)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "scale.json"
        dump_scenes(demos, path)
        cmd = [sys.executable, "-m", "parcc", "infer", str(path), "--method", "paper", "--max-length", "3",
               "--random", "100", "--format", "json"]
        env = dict(os.environ)
        walls_t = []
        for _ in range(5):
            t = time.perf_counter()
            out = subprocess.run(cmd, capture_output=True, text=True, env=env)
            walls_t.append(time.perf_counter() - t)
            if out.returncode != 0:
                print("  failed:", out.stderr.strip())
                return
        peak_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        res = json.loads(out.stdout)
        walls_t.sort()
        print(f"  {n_obj} objects; candidates {res['candidates']}, kept {len(res['clauses'])}")
        print(f"  wall time best {walls_t[0]:.3f} s, median {walls_t[2]:.3f} s   target < 0.5 s")
        print(f"  peak resident memory {peak_kb / 1024:.0f} MB   target < 1024 MB")
        t_imp = []
        for _ in range(3):
            t = time.perf_counter()
            subprocess.run([sys.executable, "-c", "import parcc.infer.cli"], check=True)
            t_imp.append(time.perf_counter() - t)
        print(f"  of which start-up and imports alone: {min(t_imp):.3f} s")

    print("== growth: in-process inference (N=3, paper, k_r=100) over classes x demonstrations")
    print(f"  {'classes':>7} {'demos':>6} {'objects':>8} {'seconds':>8} {'us/object':>10}")
    for n_classes in (4, 8, 16, 32):
        for n_demos in (10, 100, 1000):
            if args.quick and n_classes * n_demos > 3200:
                continue
            demos = generated_case(n_classes, n_demos, seed=2)
            n_obj = sum(len(d.objects) for d in demos)
            t = best_of(lambda demos=demos: infer(demos, method="paper", max_length=3, random=100, seed=0,
                                                  budget=10**10),
                        1 if n_demos == 1000 else 2)
            print(f"  {n_classes:7d} {n_demos:6d} {n_obj:8d} {t:8.3f} {t / n_obj * 1e6:10.1f}")

    print("== the default method (bayes) against the paper's, 12 classes, in-process (target: within 10x)")
    print(f"  {'demos':>6} {'objects':>8} {'paper s':>8} {'bayes s':>8} {'ratio':>6} {'us/object':>10} "
          f"{'+ shortened view s':>19}")
    for n_demos in (10, 20) if args.quick else (10, 20, 40):
        demos = generated_case(12, n_demos, seed=1)
        n_obj = sum(len(d.objects) for d in demos)
        # each timed as the best of three, the two methods' runs interleaved: the machine's noise (other
        # processes, clock changes) then falls on both alike, and the ratio is of two like measurements
        tp, tb, tm = interleaved([
            lambda demos=demos: infer(demos, method="paper", max_length=3, random=100, seed=0, progress=False),
            lambda demos=demos: infer(demos, minimal=False, progress=False),
            lambda demos=demos: infer(demos, progress=False)], 3)
        print(f"  {n_demos:6d} {n_obj:8d} {tp:8.3f} {tb:8.2f} {tb / tp:6.0f} {tb / n_obj * 1e6:10.0f} {tm:19.2f}")


if __name__ == "__main__":
    main()
