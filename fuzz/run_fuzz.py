"""The fuzz targets of ``tests/reliability`` for longer: the grammar and the
scene loader, many more cases than CI runs.

    python fuzz/run_fuzz.py [--count 5000] [--seed 0] [--targets grammar_random ...]

For each target, prints the cases run, how many were accepted and refused
(a value vs. a located ``ParccError``), the failures (any other outcome, with
Hypothesis' shrunk example) and the time.  Exits 1 on any failure.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import traceback
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # for tests.reliability.targets

from hypothesis import HealthCheck, given, seed, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from tests.reliability import targets as T  # noqa: E402

TARGETS = {
    "grammar_random": (T.spec_texts, T.check_parse),
    "grammar_mutated": (T.mutated_specs(), T.check_parse),
    "loader_random_json": (T.json_values, lambda v: T.check_scene_text(json.dumps(v, allow_nan=True))),
    "loader_type_confusion": (T.confused_scene_texts(), T.check_scene_text),
    "loader_bytes": (T.corrupted_bytes(), T.check_scene_text),
    "loader_deep": (T.deep_texts(), T.check_scene_text),
    "loader_numbers": (
        st.tuples(T.NUMBER_LITERALS, st.sampled_from(["xmin", "ymax"])).map(
            lambda t: json.dumps(T.base_scene()).replace(f'"{t[1]}": 0' if t[1] == "xmin" else f'"{t[1]}": 10', f'"{t[1]}": {t[0]}')
        ),
        T.check_scene_text,
    ),
}


def run(name: str, count: int, rng_seed: int) -> tuple[int, Counter, list[str], float]:
    strategy, target = TARGETS[name]
    outcomes: Counter = Counter()
    calls = 0

    @seed(rng_seed)
    @settings(max_examples=count, deadline=None, database=None, derandomize=False,
              suppress_health_check=list(HealthCheck))
    @given(strategy)
    def case(x):
        nonlocal calls
        calls += 1
        outcomes[target(x)] += 1

    failures: list[str] = []
    t0 = time.perf_counter()
    try:
        case()
    except Exception as e:  # a broken contract: Hypothesis has shrunk it already
        notes = "\n".join(getattr(e, "__notes__", []))
        failures.append(f"{type(e).__name__}: {str(e)[:300]}\n{notes[:600]}\n" + "".join(traceback.format_exception(e)[-3:]))
    return calls, outcomes, failures, time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=5000, help="examples per target")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--targets", nargs="+", choices=sorted(TARGETS), default=list(TARGETS))
    args = ap.parse_args()
    total_calls = total_fail = 0
    print(f"{'target':<24} {'cases':>7} {'accepted':>9} {'refused':>8} {'failures':>8} {'seconds':>8}")
    for name in args.targets:
        calls, outcomes, failures, secs = run(name, args.count, args.seed)
        total_calls += calls
        total_fail += len(failures)
        print(f"{name:<24} {calls:>7} {outcomes['ok']:>9} {outcomes['error']:>8} {len(failures):>8} {secs:>8.1f}", flush=True)
        for f in failures:
            print("    " + f.replace("\n", "\n    "))
    print(f"{'total':<24} {total_calls:>7} {'':>9} {'':>8} {total_fail:>8}")
    return 1 if total_fail else 0


if __name__ == "__main__":
    sys.exit(main())
