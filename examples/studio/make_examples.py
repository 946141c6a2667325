"""Make the studio's default D_I: 8 scenes that satisfy ``default.spec``.

Run from the repository root::

    python examples/studio/make_examples.py [--planner]

With ``--planner`` the scenes come from ``parcc.plan.plan``; by default they
come from rejection sampling: random chains of objects along the walls on the
studio's grid, kept only when ``parcc.holds(spec, scene)`` and no two objects
overlap.  The shipped file was made by rejection sampling (seed 2025).
"""

from __future__ import annotations

import argparse
import json
import random
import sys
from pathlib import Path

import parcc
from parcc.scene import Box, Scene, validate_scene
from parcc.studio.config import load_config

HERE = Path(__file__).parent
OUT = HERE.parent.parent / "src" / "parcc" / "studio" / "static" / "default_examples.json"


def _inventory(cfg, rng: random.Random) -> list[tuple[str, float, float]]:
    items = []
    for cls, c in cfg.environment.classes.items():
        items += [(cls, c.width, c.height)] * rng.randint(c.min, c.max)
    return items


def _propose(cfg, rng: random.Random) -> Scene:
    """Chains growing from a wall: reds down from the north wall, greens up
    from the south wall, blues west from the east wall (lower-left corners on
    the integer grid)."""
    env = cfg.environment
    fixed = [Box(o["id"], o["class"], o["x"], o["y"], o["width"], o["height"], fixed=True) for o in env.fixed]
    placed: dict[str, list[tuple[float, float]]] = {}
    objs = list(fixed)
    for cls, w, h in _inventory(cfg, rng):
        mine = placed.setdefault(cls, [])
        parent = rng.choice(mine) if mine and rng.random() < 0.5 else None
        if cls == "R":
            x0 = parent[0] + rng.randint(-1, 1) if parent else rng.randint(4, 16 - int(w))
            y0 = parent[1] - h if parent else 16 - h
        elif cls == "G":
            x0 = parent[0] + rng.randint(-2, 2) if parent else rng.randint(4, 16 - int(w))
            y0 = parent[1] + h if parent else 4
        else:
            x0 = parent[0] - w if parent else 16 - w
            y0 = parent[1] + rng.randint(-2, 2) if parent else rng.randint(4, 16 - int(h))
        mine.append((x0, y0))
        objs.append(Box(f"{cls}{len(mine) - 1}", cls, x0 + w / 2, y0 + h / 2, w, h))
    return Scene(Scene.from_dict({"space": env.space, "objects": []}).space, tuple(objs), tolerance=env.tolerance)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--planner", action="store_true")
    ap.add_argument("--seed", type=int, default=2025)
    args = ap.parse_args()
    cfg = load_config({"study": {"steps": [{"kind": "consent"}]}})
    spec = parcc.load_spec(HERE / "default.spec")
    rng = random.Random(args.seed)
    scenes: list[Scene] = []
    if args.planner:
        from parcc.plan import plan

        for i in range(8):
            inv = _propose(cfg, rng)
            res = plan(spec, inv, seed=args.seed + i)
            if not res.ok:
                print(f"planner: {res.status}", file=sys.stderr)
                return 1
            scenes.append(res.scenes[0])
    else:
        tries = 0
        while len(scenes) < 8:
            tries += 1
            s = _propose(cfg, rng)
            if not validate_scene(s).overlaps and parcc.holds(spec, s):
                scenes.append(s)
        print(f"rejection sampling: {tries} proposals for 8 scenes", file=sys.stderr)
    assert all(parcc.holds(spec, s) for s in scenes)
    OUT.write_text(json.dumps(parcc.scene.scenes_to_json(scenes), indent=1) + "\n", encoding="utf-8")
    print(f"wrote {OUT}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
