"""Fuzzing in CI: the grammar and the scene loader never fail with anything
but a located ``ParccError`` (bounded example counts; ``fuzz/run_fuzz.py``
runs the same targets for longer)."""

from __future__ import annotations

import json

import pytest
from hypothesis import example, given, settings

from parcc.errors import SceneError
from parcc.scene import loads_scenes, scenes_from_json

from .targets import (
    FILENAME,
    check_parse,
    check_scene_outcome,
    check_scene_text,
    confused_scene_texts,
    corrupted_bytes,
    deep_texts,
    json_values,
    mutated_specs,
    spec_texts,
)

CI = settings(max_examples=150, deadline=None)


@CI
@given(spec_texts)
@example("")
@example("\n\n#\n")
@example("DR_N(A, B) |")
@example("DR_N(A,B)\r\nDR_S(A,B)\r")
@example("!" * 50 + "DR_N(A, B)")
@example("(" * 50 + "DR_N(A, B)" + ")" * 50)
def test_grammar_random_text(text):
    check_parse(text)


@CI
@given(mutated_specs())
def test_grammar_mutated_specifications(text):
    check_parse(text)


@CI
@given(json_values)
def test_loader_random_json(value):
    text = json.dumps(value, allow_nan=True)
    check_scene_text(text)
    check_scene_outcome(lambda: scenes_from_json(value, FILENAME))


@CI
@given(confused_scene_texts())
def test_loader_type_confusion_and_extreme_numbers(text):
    check_scene_text(text)


def test_type_confusion_is_refused_not_coerced():
    # Values that Python would happily coerce must not pass as numbers.
    from .targets import base_scene

    for bad in ("true", '"3"', "[3]", "null", "NaN", "Infinity", "1e999"):
        text = json.dumps(base_scene()).replace('"x": 2,', f'"x": {bad},', 1)
        with pytest.raises(SceneError) as e:
            loads_scenes(text, FILENAME)
        assert e.value.field == "x" and e.value.obj == "o0", str(e.value)


@CI
@given(corrupted_bytes())
def test_loader_invalid_utf8_and_truncation(data):
    check_scene_text(data)


@settings(max_examples=20, deadline=None)
@given(deep_texts())
def test_loader_deep_nesting_never_recursionerror(text):
    check_scene_text(text)
    check_scene_text(text.encode())
