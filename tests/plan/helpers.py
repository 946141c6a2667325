"""Small scenes and inventories for the planner tests."""

from __future__ import annotations

import json
import random
from pathlib import Path

from parcc import Box, Scene, Space
from parcc.geometry import DIRECTIONS, KINDS
from parcc.logic.ast import Literal

SPACE = {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10}


def inventory(space=SPACE, objects=(), tolerance=None) -> dict:
    d = {"space": dict(space), "objects": list(objects)}
    if tolerance is not None:
        d["tolerance"] = tolerance
    return d


def random_scene(rng: random.Random, *, classes=("A", "B", "C"), n=(3, 6), size=10, step=1.0,
                 fixed_share=0.0, tolerance=1e-9) -> Scene:
    """Non-overlapping boxes on a grid of ``step``, inside a ``size`` square.

    Small integers make contacts (the EC relations) frequent.
    """
    target = rng.randint(*n)
    objs: list[Box] = []
    tries = 0
    sizes = {c: (rng.randint(1, 3) * step, rng.randint(1, 3) * step) for c in classes}
    while len(objs) < target and tries < 500:
        tries += 1
        cls = rng.choice(classes)
        w, h = sizes[cls]
        cells = int(size / step)
        x0 = rng.randint(0, cells - int(w / step)) * step
        y0 = rng.randint(0, cells - int(h / step)) * step
        b = Box(f"{cls}{len(objs)}", cls, x0 + w / 2, y0 + h / 2, w, h, rng.random() < fixed_share)
        if any(min(b.xmax, o.xmax) - max(b.xmin, o.xmin) > 0 and min(b.ymax, o.ymax) - max(b.ymin, o.ymin) > 0
               for o in objs):
            continue
        objs.append(b)
    return Scene(Space(0, 0, size, size), tuple(objs), tolerance)


def all_literals(classes) -> list[Literal]:
    return [Literal(k, d, a, b, neg) for k in KINDS for d in DIRECTIONS for a in classes for b in classes
            for neg in (False, True)]


def bench_inventory(bench_dir: Path, case: str, rng: random.Random, lo=2, hi=4) -> dict:
    """The case's box (its fixed walls) with lo..hi fresh objects of each class."""
    demos = json.loads((bench_dir / case / "demos.json").read_text())
    first = demos["scenes"][0] if isinstance(demos, dict) else demos[0]
    sizes = json.loads((bench_dir / case / "sizes.json").read_text())
    walls = [o for o in first["objects"] if o.get("fixed")]
    items = [{"class": c, "width": w, "height": h, "count": rng.randint(lo, hi)} for c, (w, h) in sizes.items()]
    return {"space": first["space"], "objects": walls + items}
