"""Large scenes: load and check time for 1,000 and 10,000 objects (and more
with ``--sizes``), in-process and through ``parcc check``; and how fast the
limits refuse absurd input.

    python bench/bench_limits.py [--sizes 1000 10000] [--repeat 3]

Prints the best of ``--repeat`` runs for each step.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from parcc import limits
from parcc.check import check
from parcc.errors import ParccError
from parcc.logic.parser import parse
from parcc.scene import loads_scenes, validate_scene

SPEC = "DR_N(A, B) | DR_S(A, B) | DR_E(A, B) | DR_W(A, B)\nEC_E(A, B) | EC_W(B, A)\nDR_N(A, Wall)\n"


def scene_json(n: int) -> str:
    side = int(n**0.5) + 1
    objs = [{"id": f"o{i}", "class": "AB"[i % 2], "x": 1 + 2 * (i % side), "y": 3 + 2 * (i // side),
             "width": 1, "height": 1}
            for i in range(n - 1)]
    objs.append({"id": "wall", "class": "Wall", "x": side + 1, "y": 0.5, "width": 2 * side + 2, "height": 1,
                 "fixed": True})
    return json.dumps({"space": {"xmin": 0, "ymin": 0, "xmax": 2 * side + 2, "ymax": 2 * side + 4}, "objects": objs})


def best(fn, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10_000])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    formula = parse(SPEC)
    with tempfile.TemporaryDirectory() as tmp:
        spec_path = Path(tmp) / "s.spec"
        spec_path.write_text(SPEC)
        print(f"{'objects':>8} {'MB':>6} {'limits':>8} {'load':>8} {'check':>8} {'explain':>8} {'validate':>9}"
              f" {'parcc check':>12}")
        for n in args.sizes:
            text = scene_json(n)
            t_lim, _ = best(lambda text=text: limits.check_text(text, "big.json"), args.repeat)
            t_load, scenes = best(lambda text=text: loads_scenes(text, "big.json"), args.repeat)
            t_check, res = best(lambda scenes=scenes: check(formula, scenes, explain=False), args.repeat)
            t_explain, res_x = best(lambda scenes=scenes: check(formula, scenes, explain=True), args.repeat)
            t_val, _ = best(lambda scenes=scenes: validate_scene(scenes[0]), args.repeat)
            path = Path(tmp) / f"big{n}.json"
            path.write_text(text)

            def cli(path=path):
                cmd = [sys.executable, "-m", "parcc", "check", str(spec_path), str(path)]
                return subprocess.run(cmd, capture_output=True)

            t_cli, p = best(cli, args.repeat)
            assert p.returncode in (0, 1), p.stderr
            viol = sum(len(s.violations) for s in res_x.scenes)
            print(f"{n:>8,} {len(text) / 1e6:>6.2f} {t_lim:>7.3f}s {t_load:>7.3f}s {t_check:>7.3f}s"
                  f" {t_explain:>7.3f}s {t_val:>8.3f}s {t_cli:>11.3f}s"
                  f"   (holds={res.holds}, {viol} violated clauses, exit {p.returncode})")

        print("refusals (time to refuse):")
        for name, fn in [
            ("100,000 '[' (JSON depth)", lambda: loads_scenes("[" * 100_000, "deep.json")),
            ("10 MB of '[' (JSON depth)", lambda: limits.check_text("[" * 10_000_000, "deep.json")),
            ("formula of 100,000 '!(' (formula depth)", lambda: limits.check_spec_text("!(" * 100_000, "deep.spec")),
        ]:
            t0 = time.perf_counter()
            try:
                fn()
                msg = "accepted"
            except ParccError as e:
                msg = str(e)
            print(f"  {name}: {time.perf_counter() - t0:.3f} s: {msg}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
