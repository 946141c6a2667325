"""Benchmark: inference on real-layout-like corpora (issue #18, item 3).

App screens in the manner of annotation sets made elsewhere: screens of
different sizes (360-430 x 640-930 px), 14 classes, boxes with two decimals
and gaps of a few pixels between blocks that touch, 200 screens.  A screen is
a status bar at the top, a toolbar under it (title, icons), a body of cards,
list items, texts, images, buttons, ads and tabs in a column, and a
navigation bar at the bottom with a floating button above it on some screens.

Printed, measured in this run: for each method (the default method as it
runs, with ``--support 0.95``, its default on a corpus this large, and with
``--support 1``),
the whole ``parcc infer`` process time (start-up included), the number of
clauses, of disjunctions and of three-literal ones, of clauses that some
screens break (each listed with them in the output), and whether the
rule every screen keeps by construction, ``EC_S(toolbar, statusbar)`` (the
toolbar sits directly under the status bar), was learned.

Target (issue #18): the default method within 60 s on 200 screens.

Run: ``python bench/bench_layouts.py [--screens 200] [--methods bayes,bayes@1,paper] [--show]``.
"""

from __future__ import annotations

import argparse
import json
import random as _random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from parcc import Box, Scene, Space
from parcc.scene import dump_scenes

BODY = ("card", "listitem", "text", "image", "button", "ad", "tab", "searchbox")
EXPECTED = ("EC_S(toolbar, statusbar)",)


def screen(rng: _random.Random, k: int) -> Scene:
    """One screen, y up: the status bar at the top edge, the navigation bar at the bottom."""
    w, h = rng.choice((360.0, 375.0, 393.0, 412.0, 430.0)), float(rng.randrange(640, 931))
    gap = lambda: round(rng.uniform(0.0, 4.0), 2)  # noqa: E731 - a touch, as annotated
    objs: list[Box] = []

    def put(cls: str, x0: float, y0: float, bw: float, bh: float) -> None:
        objs.append(Box(f"{cls}{len(objs)}", cls, round(x0 + bw / 2, 2), round(y0 + bh / 2, 2),
                        round(bw, 2), round(bh, 2)))

    sb = 24.0
    put("statusbar", 0, h - sb, w, sb)
    tb = rng.choice((48.0, 56.0, 64.0))
    top = h - sb - gap() - tb
    put("toolbar", 0, top, w, tb)
    put("title", 16, top + tb / 2 - 10, rng.uniform(100, 200), 20)
    for i in range(rng.randrange(1, 4)):
        put("icon", w - 40.0 * (i + 1), top + tb / 2 - 12, 24, 24)
    nav = rng.choice((0.0, 56.0, 64.0))
    if nav:
        put("navbar", 0, 0, w, nav)
    y = top - gap() - 8
    floor = nav + 8
    while True:
        cls = rng.choice(BODY)
        bh = {"card": rng.uniform(120, 220), "listitem": rng.uniform(48, 72), "text": rng.uniform(18, 60),
              "image": rng.uniform(140, 240), "button": 44.0, "ad": 50.0, "tab": 40.0,
              "searchbox": 40.0}[cls]
        bw = w - 32 if cls not in ("button",) else rng.uniform(100, w - 32)
        if y - bh < floor:
            break
        put(cls, 16, y - bh, bw, bh)
        y -= bh + rng.uniform(6, 16)
    if nav and rng.random() < 0.5:
        put("fab", w - 72, nav + 16, 56, 56)
    return Scene(Space(0, 0, w, h), tuple(objs), 4.0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--screens", type=int, default=200)
    ap.add_argument("--methods", default="bayes,bayes@1,paper",
                    help="comma-separated; METHOD@S runs it with --support S")
    ap.add_argument("--show", action="store_true", help="print each method's disjunctions")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = _random.Random(args.seed)
    scenes = [screen(rng, k) for k in range(args.screens)]
    classes = sorted({o.cls for s in scenes for o in s.objects})
    n = sum(len(s.objects) for s in scenes)
    print(f"== {len(scenes)} screens, {len(classes)} classes, {n} boxes, tolerance 4 px (whole process)")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "screens.json"
        dump_scenes(scenes, path)
        for run in [m for m in args.methods.split(",") if m]:
            method, _, support = run.partition("@")
            cmd = [sys.executable, "-m", "parcc", "infer", str(path), "--method", method, "--format", "json"]
            if support:
                cmd += ["--support", support]
            t = time.perf_counter()
            out = subprocess.run(cmd, capture_output=True, text=True)
            dt = time.perf_counter() - t
            if out.returncode != 0:
                print(f"  {run:12s} failed in {dt:.1f} s: {out.stderr.strip()[:300]}")
                continue
            d = json.loads(out.stdout)
            spec = [c["clause"] for c in d["clauses"]]
            found = [e for e in EXPECTED if e in spec]
            ors = [c for c in spec if " | " in c]
            three = [c for c in ors if c.count(" | ") >= 2]
            broken = sum(1 for c in d["clauses"] if "scene_support" in c)
            print(f"  {run:12s} {dt:7.1f} s   {len(spec)} clauses ({len(ors)} disjunctions, {len(three)} of 3 "
                  f"literals; {broken} broken in some screens)   learned {len(found)} of {len(EXPECTED)} "
                  f"built-in rules   target < 60 s (default method)")
            if args.show:
                for c in ors:
                    print(f"      {c}")

if __name__ == "__main__":
    main()
