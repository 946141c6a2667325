"""Benchmark: ``parcc check`` of a 20-clause specification on 1,000 scenes of 40 objects.

Generates the inputs (seeded) in a temporary folder, then times

* the whole ``parcc check SPEC SCENES`` process (wall clock, best and median of 3);
* in process: loading the scenes, and ``check()`` itself.

The target (issue 2) is under 2 s for the whole process on a 2-core machine.

Run: ``python bench/bench_check.py [--scenes 1000] [--objects 40] [--repeat 3]``
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

TARGET_S = 2.0
MOVABLE = ("Apple", "Orange", "Can", "Pear")

# 20 clauses in the style of the benchmark cases: containment, stacking, negation, mixed classes.
SPEC = """\
DR_N(Apple, WallS)
DR_S(Apple, WallN)
DR_E(Apple, WallW)
DR_W(Apple, WallE)
DR_N(Orange, WallS)
DR_S(Orange, WallN)
DR_E(Orange, WallW) | DR_W(Orange, WallE)
DR_N(Can, WallS) | EC_N(Can, Can)
DR_S(Can, WallN)
DR_E(Can, Orange) | DR_W(Can, Orange)
EC_N(Orange, Orange) | EC_S(Orange, Orange)
EC_W(Apple, WallE) | EC_W(Apple, Apple)
!EC_N(Pear, Can)
!DR_E(Pear, Apple) | EC_S(Pear, Pear)
DR_N(Pear, WallS) | DR_S(Pear, WallN) | EC_E(Pear, WallW)
EC_N(Can, WallS) | EC_N(Can, Can) | EC_N(Can, Orange)
DR_W(Apple, Can) | EC_N(Orange, Can)
!EC_E(Orange, Pear)
DR_S(Pear, Orange) | DR_N(Pear, Orange)
EC_S(Apple, Orange) | DR_E(Apple, Orange) | !EC_W(Apple, Pear)
"""


def make_scenes(n_scenes: int, n_objects: int, seed: int = 0) -> dict:
    """Box-packing scenes: four walls and movable objects on a half grid (so contacts occur)."""
    rng = np.random.default_rng(seed)
    walls = [
        {"id": "wallS", "class": "WallS", "x": 10, "y": 3.5, "width": 14, "height": 1, "fixed": True},
        {"id": "wallN", "class": "WallN", "x": 10, "y": 16.5, "width": 14, "height": 1, "fixed": True},
        {"id": "wallW", "class": "WallW", "x": 3.5, "y": 10, "width": 1, "height": 12, "fixed": True},
        {"id": "wallE", "class": "WallE", "x": 16.5, "y": 10, "width": 1, "height": 12, "fixed": True},
    ]
    m = n_objects - len(walls)
    scenes = []
    for _ in range(n_scenes):
        cls = rng.integers(0, len(MOVABLE), size=m)
        xs = rng.integers(2, 44, size=m) / 2
        ys = rng.integers(2, 44, size=m) / 2
        objs = [dict(w) for w in walls]
        for i in range(m):
            objs.append({"id": f"o{i}", "class": MOVABLE[cls[i]], "x": float(xs[i]), "y": float(ys[i]),
                         "width": 2, "height": 2})
        scenes.append({"space": {"xmin": 0, "ymin": 0, "xmax": 24, "ymax": 24}, "objects": objs})
    return {"scenes": scenes}


def _time(fn, repeat: int) -> list[float]:
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--scenes", type=int, default=1000)
    ap.add_argument("--objects", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    import parcc
    from parcc.check import check
    from parcc.scene import load_scenes

    with tempfile.TemporaryDirectory() as tmp:
        spec_path, scenes_path = Path(tmp) / "bench.spec", Path(tmp) / "scenes.json"
        spec_path.write_text(SPEC)
        scenes_path.write_text(json.dumps(make_scenes(args.scenes, args.objects, args.seed)))
        spec = parcc.load_spec(spec_path)
        assert len(spec.clauses) == 20

        cmd = [sys.executable, "-m", "parcc", "check", str(spec_path), str(scenes_path)]
        codes = set()

        def whole():
            codes.add(subprocess.run(cmd, capture_output=True).returncode)

        proc = _time(whole, args.repeat)
        if codes - {0, 1}:
            print(f"parcc check failed with exit codes {sorted(codes)}", file=sys.stderr)
            return 2

        scenes = load_scenes(scenes_path)
        load = _time(lambda: load_scenes(scenes_path), args.repeat)
        chk = _time(lambda: check(spec, scenes, explain=False), args.repeat)
        chk_x = _time(lambda: check(spec, scenes, explain=True), args.repeat)
        result = check(spec, scenes)

    held = sum(s.holds for s in result.scenes)
    broken = sum(len(s.violations) for s in result.scenes) / max(1, len(result.scenes))
    print(f"parcc check: 20 clauses, {args.scenes} scenes x {args.objects} objects "
          f"({held} scenes hold, {broken:.1f} clauses violated per scene on average)")
    for name, ts in [("whole process (parcc check)", proc), ("load_scenes()", load),
                     ("check(explain=False)", chk), ("check(explain=True)", chk_x)]:
        print(f"  {name:30s} best {min(ts):.3f} s   median {statistics.median(ts):.3f} s")
    verdict = "met" if min(proc) < TARGET_S else "NOT met"
    print(f"target: whole process under {TARGET_S:.1f} s: {verdict} (best {min(proc):.3f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
