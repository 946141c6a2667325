"""Fuzz targets and their strategies, shared by the CI tests and ``fuzz/run_fuzz.py``.

Each target takes one generated input and asserts the contract for bad input:
the outcome is a value, or a :class:`parcc.errors.ParccError` subclass with a
located message; any other exception is a failure.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from hypothesis import strategies as st

from parcc.errors import ParccError, ParseError, SceneError
from parcc.logic.ast import Formula
from parcc.logic.parser import parse
from parcc.logic.printer import to_text
from parcc.scene import Scene, loads_scenes

REPO = Path(__file__).resolve().parents[2]
FILENAME = "fuzz.json"

# ------------------------------------------------------------------------------
# Specification text


def _seed_specs() -> list[str]:
    """The benchmark ground truths (and the fruit example), as mutation seeds."""
    found = []
    for base in (REPO, *REPO.parents):
        bench = base / "shared" / "data" / "bench"
        if bench.is_dir():
            found += [p.read_text() for p in sorted(bench.glob("*/gt.spec"))]
            break
    fruit = REPO / "examples" / "fruit" / "gt.spec"
    if fruit.is_file():
        found.append(fruit.read_text())
    # Always at least these, so that the target runs without the data too.
    found += [
        "DR_N(Apple, WallS)\nEC_N(Orange, Orange) | EC_S(Orange, Orange)\n",
        "!EC_W(A, B) | (DR_N(A, C) & DR_S(B, C))  # a comment\n",
    ]
    return list(dict.fromkeys(found))


SEED_SPECS = _seed_specs()

# Heavy in the grammar's own characters, so that random text gets deep into it.
SPEC_ALPHABET = st.sampled_from(
    list("DR_N( ,)|&!#\n") * 4 + list("ECSWAB_0123456789 \t\r\"'\\{}[]:;.-")
    + ["DR_", "EC_", "or", "and", "not", "\u00e9", "\x00", "\u2028"]
)

spec_texts = st.lists(SPEC_ALPHABET, max_size=80).map("".join)


@st.composite
def mutated_specs(draw) -> str:
    """A valid specification with a few characters inserted, deleted or swapped."""
    text = draw(st.sampled_from(SEED_SPECS))
    for _ in range(draw(st.integers(1, 6))):
        op = draw(st.sampled_from(("insert", "delete", "swap", "duplicate")))
        i = draw(st.integers(0, max(len(text) - 1, 0)))
        if op == "insert":
            text = text[:i] + draw(SPEC_ALPHABET) + text[i:]
        elif op == "delete":
            text = text[:i] + text[i + 1 :]
        elif op == "swap" and i + 1 < len(text):
            text = text[:i] + text[i + 1] + text[i] + text[i + 2 :]
        elif op == "duplicate":
            j = draw(st.integers(i, min(len(text), i + 12)))
            text = text[:j] + text[i:j] + text[j:]
    return text


def check_parse(text: str) -> str:
    """``parse`` gives a formula that prints and re-parses to itself, or a
    located :class:`ParseError`.  Returns ``"ok"`` or ``"error"``."""
    try:
        f = parse(text, "fuzz.spec")
    except ParseError as e:
        assert e.line >= 1 and e.column >= 1, (e.line, e.column, str(e))
        assert e.line <= text.count("\n") + text.count("\r") + 2, (e.line, str(e))
        assert str(e).startswith(f"fuzz.spec:{e.line}:{e.column}: "), str(e)
        assert "\n" not in str(e), "the CLI prints one line"
        return "error"
    assert isinstance(f, Formula)
    assert parse(to_text(f)) == f, (text, to_text(f))
    return "ok"


# ------------------------------------------------------------------------------
# Scenes


def _finite(x: float) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def check_scene_outcome(run) -> str:
    """Run ``run()`` (a scene load); a value is a list of valid scenes, a
    failure a :class:`SceneError` naming the file.  Returns ``"ok"``/``"error"``."""
    try:
        scenes = run()
    except SceneError as e:
        msg = str(e)
        assert msg.startswith(FILENAME), msg
        assert e.message and len(msg) < 1000, msg
        return "error"
    except ParccError as e:  # pragma: no cover - a loader raising another kind is still a contract breach
        raise AssertionError(f"expected a SceneError, got {type(e).__name__}: {e}") from e
    assert isinstance(scenes, list) and all(isinstance(s, Scene) for s in scenes)
    for s in scenes:
        assert s.space.xmin < s.space.xmax and s.space.ymin < s.space.ymax
        for o in s.objects:
            assert all(_finite(v) for v in (o.x, o.y, o.width, o.height)) and o.width > 0 and o.height > 0
    return "ok"


def check_scene_text(text: str | bytes) -> str:
    return check_scene_outcome(lambda: loads_scenes(text, FILENAME))


json_scalars = (
    st.none()
    | st.booleans()
    | st.integers(-(10**30), 10**30)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8)
)
json_values = st.recursive(
    json_scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(
        st.text(max_size=6) | st.sampled_from(["space", "objects", "scenes", "x", "class"]), inner, max_size=4),
    max_leaves=20,
)

#: Numbers at the edges: huge, tiny, negative zero, and the literals Python's
#: json accepts although JSON does not.
NUMBER_LITERALS = st.sampled_from(
    ["NaN", "-NaN", "Infinity", "-Infinity", "1e999", "-1e999", "1e-999", "5e-324", "-0", "-0.0",
     "1.7976931348623157e308", "0", "1" + "0" * 400, "123456789012345678901234567890",
     "0.000000000000000000000000001", "1E5", "2e", "01", "+1", ".5", "0x10"]
) | st.floats(allow_nan=False, allow_infinity=False).map(repr) | st.integers(-(10**400), 10**400).map(str)

#: What goes where a number should: type confusion.
CONFUSED = st.one_of(
    st.text(max_size=5).map(json.dumps),
    st.sampled_from(["true", "false", "null", "[]", "{}", "[1]", '{"x": 1}', '"1"', '""']),
    NUMBER_LITERALS,
)


def base_scene(n: int = 3) -> dict:
    objs = [{"id": f"o{i}", "class": "AB"[i % 2], "x": 2 + 2 * i, "y": 2, "width": 1, "height": 1} for i in range(n)]
    objs.append({"id": "w", "class": "Wall", "x": 5, "y": 0.5, "width": 10, "height": 1, "fixed": True})
    return {"space": {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10}, "tolerance": 0.001, "objects": objs}


_PATHS = [("space", k) for k in ("xmin", "ymin", "xmax", "ymax")] + [("tolerance",)] + [
    ("objects", i, k) for i in range(4) for k in ("x", "y", "width", "height", "class", "id", "fixed")
] + [("objects",), ("space",), ("objects", 0), ("meta",)]

_MARK = "\u0000MARK\u0000"


@st.composite
def confused_scene_texts(draw) -> str:
    """A valid scene file with one value replaced by raw JSON text of another type."""
    d = base_scene()
    path = draw(st.sampled_from(_PATHS))
    node = d
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = _MARK
    text = json.dumps(d)
    shape = draw(st.sampled_from(("scene", "list", "scenes")))
    if shape == "list":
        text = f"[{text}]"
    elif shape == "scenes":
        text = f'{{"scenes": [{text}]}}'
    return text.replace(json.dumps(_MARK), draw(CONFUSED))


@st.composite
def corrupted_bytes(draw) -> bytes:
    """A valid scenes file with invalid UTF-8, control bytes or truncation."""
    data = json.dumps({"scenes": [base_scene()]}).encode()
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(data)))
        op = draw(st.sampled_from(("bad", "truncate", "bom", "nul")))
        if op == "bad":
            bad = draw(st.sampled_from([b"\xff", b"\xfe", b"\xc3", b"\xed\xa0\x80", b"\xf4\x90\x80\x80", b"\x80"]))
            data = data[:i] + bad + data[i:]
        elif op == "truncate":
            data = data[:i]
        elif op == "bom":
            data = b"\xef\xbb\xbf" + data
        else:
            data = data[:i] + b"\x00" + data[i:]
    return data


@st.composite
def deep_texts(draw) -> str:
    """Nesting from a few levels to 100,000, of arrays, objects or a mix."""
    n = draw(st.sampled_from([10, 60, 65, 100, 999, 1000, 5000, 100_000]))
    kind = draw(st.sampled_from(("list", "dict", "mixed", "unclosed")))
    if kind == "list":
        return "[" * n + "]" * n
    if kind == "dict":
        return '{"a":' * n + "1" + "}" * n
    if kind == "mixed":
        return '[{"objects":' * (n // 2) + "[]" + "}]" * (n // 2)
    return "[" * n
