"""The limits of :mod:`parcc.limits`: defaults, overrides, messages, and
large scenes that stay well inside them."""

from __future__ import annotations

import json
import time

import pytest
from hypothesis import given, settings

from parcc import limits
from parcc.errors import ParseError, SceneError, UsageError

from .targets import json_values


def _scene(n: int) -> dict:
    side = int(n**0.5) + 1
    objs = [{"id": f"o{i}", "class": "AB"[i % 2], "x": 1 + 2 * (i % side), "y": 1 + 2 * (i // side),
             "width": 1, "height": 1} for i in range(n)]
    return {"space": {"xmin": 0, "ymin": 0, "xmax": 2 * side + 2, "ymax": 2 * side + 2}, "objects": objs}


def _names_limit(msg: str, env: str, value: str) -> None:
    assert env in msg and "raise" in msg and value in msg, msg


# -- the limits themselves ---------------------------------------------------------


@pytest.mark.parametrize("name", sorted(limits.LIMITS))
def test_every_limit_has_a_default_and_an_override(name, monkeypatch):
    lim = limits.LIMITS[name]
    assert lim.env.startswith("PARCC_MAX_") and lim.default >= 1
    monkeypatch.delenv(lim.env, raising=False)
    assert limits.limit(name) == lim.default
    monkeypatch.setenv(lim.env, "7")
    assert limits.limit(name) == 7
    for bad in ("lots", "0", "-3", "1.5"):
        monkeypatch.setenv(lim.env, bad)
        with pytest.raises(UsageError, match=lim.env):
            limits.limit(name)


def test_object_and_scene_counts(monkeypatch):
    limits.check_object_count(limits.LIMITS["objects"].default, "f.json", 0)
    monkeypatch.setenv("PARCC_MAX_OBJECTS", "10")
    limits.check_object_count(10, "f.json", 3)
    with pytest.raises(SceneError) as e:
        limits.check_object_count(11, "f.json", 3)
    assert e.value.filename == "f.json" and e.value.scene == 3
    _names_limit(str(e.value), "PARCC_MAX_OBJECTS", "11 objects")
    assert "limit of 10 objects per scene" in str(e.value)
    monkeypatch.setenv("PARCC_MAX_SCENES", "2")
    with pytest.raises(SceneError) as e:
        limits.check_scene_count(3, "f.json")
    _names_limit(str(e.value), "PARCC_MAX_SCENES", "3 scenes")


def test_file_size(monkeypatch):
    monkeypatch.setenv("PARCC_MAX_FILE_BYTES", "100")
    limits.check_text("x" * 100, "f.json")
    limits.check_text(b"x" * 100, "f.json")
    with pytest.raises(SceneError) as e:
        limits.check_text("\u00e9" * 51, "f.json")  # 102 bytes in UTF-8
    _names_limit(str(e.value), "PARCC_MAX_FILE_BYTES", "102 bytes")


def _depth(v) -> int:
    if isinstance(v, list):
        return 1 + max((_depth(x) for x in v), default=0)
    if isinstance(v, dict):
        return 1 + max((_depth(x) for x in v.values()), default=0)
    return 0


@settings(max_examples=150, deadline=None)
@given(json_values)
def test_json_depth_agrees_with_the_parsed_value(value):
    # Differential: the scan of the text against the depth of the parsed value
    # (strings full of brackets and escaped quotes must not count).
    text = json.dumps(value, allow_nan=True)
    assert limits.json_depth(text)[0] == _depth(value)
    assert limits.json_depth(text.encode())[0] == _depth(value)


def test_json_depth_ignores_brackets_in_strings():
    assert limits.json_depth(r'["[\"[[", "\\", {"k]": "{"}]')[0] == 2
    assert limits.json_depth('["\u00e9[[["]')[0] == 1


def test_deep_json_is_refused_fast(monkeypatch):
    t0 = time.perf_counter()
    with pytest.raises(SceneError) as e:
        limits.check_text("[" * 100_000 + "]" * 100_000, "deep.json")
    assert time.perf_counter() - t0 < 2
    assert "line 1, column 65" in str(e.value)
    _names_limit(str(e.value), "PARCC_MAX_JSON_DEPTH", "64 levels")
    limits.check_text("[" * 64 + "]" * 64, "ok.json")
    monkeypatch.setenv("PARCC_MAX_JSON_DEPTH", "1000")
    limits.check_text("[" * 1000 + "]" * 1000, "ok.json")


def test_spec_text_limits(monkeypatch):
    from .targets import SEED_SPECS

    for text in SEED_SPECS:
        limits.check_spec_text(text)
    limits.check_spec_text("!(" * 49 + "DR_N(A, B)" + ")" * 49)
    # '#' starts a comment: brackets after it do not count.
    limits.check_spec_text("DR_N(A, B) # " + "(" * 500 + "\n")
    with pytest.raises(ParseError) as e:
        limits.check_spec_text("DR_N(A, B)\n" + "!(" * 600 + "DR_N(A, B)" + ")" * 600, "deep.spec")
    assert e.value.line == 2 and e.value.column >= 1
    assert str(e.value).startswith("deep.spec:2:")
    _names_limit(str(e.value), "PARCC_MAX_FORMULA_DEPTH", "100 levels")
    monkeypatch.setenv("PARCC_MAX_SPEC_BYTES", "10")
    with pytest.raises(ParseError, match="PARCC_MAX_SPEC_BYTES"):
        limits.check_spec_text("DR_N(A, B) | DR_S(A, B)")


def test_formula_depth_limit_is_below_the_parsers_stack_limit():
    # The default must refuse before the parser's recursion gives out.
    from parcc.logic.parser import parse

    n = limits.LIMITS["formula_depth"].default // 2 - 1  # each "!(" is two levels
    text = "!(" * n + "DR_N(A, B)" + ")" * n
    limits.check_spec_text(text)
    parse(text)


def test_candidate_budget_names_the_limit():
    from parcc.errors import InferenceError
    from parcc.infer import infer
    from parcc.scene import Scene

    demo = Scene.from_dict(_scene(6))
    with pytest.raises(InferenceError) as e:
        infer([demo], budget=3)
    assert "budget of 3" in str(e.value) and "raise --budget" in str(e.value)


# -- through the loaders (once wired) --------------------------------------------------


def test_loads_scenes_refuses_too_many_objects(monkeypatch):
    from parcc.scene import loads_scenes

    monkeypatch.setenv("PARCC_MAX_OBJECTS", "5")
    loads_scenes(json.dumps(_scene(5)), "f.json")
    with pytest.raises(SceneError) as e:
        loads_scenes(json.dumps([_scene(2), _scene(6)]), "f.json")
    assert e.value.scene == 1
    _names_limit(str(e.value), "PARCC_MAX_OBJECTS", "6 objects")


def test_loads_scenes_refuses_too_many_scenes(monkeypatch):
    from parcc.scene import loads_scenes

    monkeypatch.setenv("PARCC_MAX_SCENES", "3")
    with pytest.raises(SceneError, match="PARCC_MAX_SCENES"):
        loads_scenes(json.dumps({"scenes": [_scene(1)] * 4}), "f.json")


def test_loads_scenes_refuses_big_files_and_deep_json(monkeypatch):
    from parcc.scene import loads_scenes

    with pytest.raises(SceneError, match="PARCC_MAX_JSON_DEPTH"):
        loads_scenes("[" * 100_000, "f.json")
    monkeypatch.setenv("PARCC_MAX_FILE_BYTES", "1000")
    with pytest.raises(SceneError, match="PARCC_MAX_FILE_BYTES"):
        loads_scenes(json.dumps(_scene(40)).encode(), "f.json")


def test_loads_scenes_refuses_a_5000_digit_integer():
    # Python's int() refuses > 4300 digits with a ValueError that is not a
    # JSONDecodeError: it must still come out as a located SceneError.
    from parcc.scene import loads_scenes

    with pytest.raises(SceneError) as e:
        loads_scenes('{"space": {"xmin": ' + "1" * 5000 + "}}", "f.json")
    assert str(e.value).startswith("f.json")


def test_parse_refuses_deep_formulas_with_a_located_error():
    from parcc.logic.parser import parse

    with pytest.raises(ParseError) as e:
        parse("!(" * 600 + "DR_N(A, B)" + ")" * 600, "deep.spec")
    assert e.value.line == 1 and e.value.column >= 1
    assert "PARCC_MAX_FORMULA_DEPTH" in str(e.value)


# -- large scenes stay fast -------------------------------------------------------------


def test_ten_thousand_objects_load_and_check_in_seconds(tmp_path):
    from parcc.check import check
    from parcc.logic.parser import parse
    from parcc.scene import loads_scenes

    text = json.dumps(_scene(10_000))
    t0 = time.perf_counter()
    (scene,) = loads_scenes(text, "big.json")
    formula = parse("DR_N(A, B) | DR_S(A, B) | DR_E(A, B) | DR_W(A, B)\nEC_E(A, B) | EC_W(B, A)")
    result = check(formula, [scene], explain=True)
    elapsed = time.perf_counter() - t0
    assert len(scene.objects) == 10_000
    assert result.holds is False and result.scenes[0].violations  # real work was done
    assert elapsed < 60, f"load + check of 10,000 objects took {elapsed:.1f} s"
