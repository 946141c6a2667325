"""Coverage-guided fuzzing with atheris (libFuzzer) of the grammar and the scene loader.

    pip install atheris
    python fuzz/atheris_fuzz.py spec   [-runs=100000] [-max_len=512] [corpus_dir]
    python fuzz/atheris_fuzz.py scenes [-runs=100000] [-max_len=4096] [corpus_dir]

Any exception other than a located ``ParccError`` is a crash; libFuzzer saves
the input as ``crash-*`` and stops.  Seeds come from the benchmark cases when
no corpus directory is given.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import atheris

with atheris.instrument_imports(include=["parcc"]):
    from parcc.errors import ParseError, SceneError
    from parcc.logic.parser import parse
    from parcc.scene import loads_scenes

ROOT = Path(__file__).resolve().parents[1]


def spec_input(data: bytes) -> None:
    text = atheris.FuzzedDataProvider(data).ConsumeUnicodeNoSurrogates(len(data))
    try:
        parse(text, "fuzz.spec")
    except ParseError as e:
        if e.line < 1 or e.column < 1 or not str(e).startswith("fuzz.spec:"):
            raise AssertionError(f"badly located: {e!s}") from e


def scenes_input(data: bytes) -> None:
    try:
        loads_scenes(data, "fuzz.json")
    except SceneError as e:
        if not str(e).startswith("fuzz.json"):
            raise AssertionError(f"not located: {e!s}") from e


def seeds(kind: str) -> str:
    """A corpus of valid inputs: the benchmark specs, or small valid scene files
    (a truncated benchmark file would be invalid JSON and teach the fuzzer nothing)."""
    sys.path.insert(0, str(ROOT))
    from tests.reliability.targets import SEED_SPECS, base_scene

    d = Path(tempfile.mkdtemp(prefix=f"parcc-{kind}-corpus-"))
    if kind == "spec":
        items = [t.encode() for t in SEED_SPECS]
    else:
        one = base_scene(3)
        items = [json.dumps(x).encode() for x in (one, [one, base_scene(1)], {"scenes": [one]}, base_scene(0))]
    for i, data in enumerate(items):
        (d / f"seed{i}").write_bytes(data)
    return str(d)


def main() -> None:
    if len(sys.argv) < 2 or sys.argv[1] not in ("spec", "scenes"):
        raise SystemExit(__doc__)
    kind = sys.argv.pop(1)
    args = sys.argv[:]
    if not any(not a.startswith("-") for a in args[1:]):
        args.append(seeds(kind))
    atheris.Setup(args, spec_input if kind == "spec" else scenes_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
