"""Scenes as Parquet (issue #16, item 1): the same scenes as JSON, every row validated, errors located."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from parcc import load_scenes, parse
from parcc.check import check
from parcc.cli import main
from parcc.errors import SceneError
from parcc.io.corpus import load_corpus, read_corpus
from parcc.io.parquet import read_shard, shard_paths, write_parquet
from parcc.logic.vector import SceneBatch, evaluate, explain_batch
from parcc.scale.generate import SPEC, generate_corpus

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")

FRUIT = Path(__file__).resolve().parents[2] / "examples" / "fruit"


def fruit() -> list[Any]:
    return load_scenes(FRUIT / "demos.json") + load_scenes(FRUIT / "nonspec.json")


def test_round_trip_one_file_and_shards(tmp_path: Path) -> None:
    scenes = fruit()
    write_parquet(scenes, tmp_path / "all.parquet")
    assert load_corpus(tmp_path / "all.parquet") == scenes
    files = write_parquet(scenes, tmp_path / "shards", shard_size=25)
    assert len(files) == math.ceil(len(scenes) / 25) and shard_paths(tmp_path / "shards") == files
    got, numbers = read_corpus(tmp_path / "shards")
    assert got == scenes and numbers == list(range(len(scenes)))


def test_empty_scenes_default_ids_and_optional_columns(tmp_path: Path) -> None:
    path = tmp_path / "s.parquet"
    pq.write_table(pa.table({
        "scene": [4, 4, 9], "class": ["R", "G", None], "id": [None, "g", None],
        "x": [1.0, 4.0, None], "y": [1.0, 1.0, None], "width": [2, 2, None], "height": [2.0, 2.0, None],
        "space_xmin": [0, 0, 0], "space_ymin": [0, 0, 0], "space_xmax": [9, 9, 5], "space_ymax": [9, 9, 5],
    }), str(path))
    scenes, numbers = read_corpus(path)
    assert numbers == [4, 9]
    assert [o.id for o in scenes[0].objects] == ["o0", "g"] and not any(o.fixed for o in scenes[0].objects)
    assert scenes[1].objects == () and scenes[1].space.xmax == 5 and scenes[0].tolerance == 1e-9
    # Written back, the empty scene is one row without a class.
    write_parquet(scenes, tmp_path / "back.parquet")
    assert load_corpus(tmp_path / "back.parquet") == scenes


def _good() -> dict[str, list[Any]]:
    return {
        "scene": [0, 0, 1, 1], "id": ["a", "b", "a", "b"], "class": ["R", "G", "R", "G"],
        "x": [1.0, 4.0, 1.0, 4.0], "y": [1.0, 1.0, 1.0, 1.0], "width": [2.0, 2.0, 2.0, 2.0],
        "height": [2.0, 2.0, 2.0, 2.0], "fixed": [False, True, False, True],
        "space_xmin": [0.0] * 4, "space_ymin": [0.0] * 4, "space_xmax": [9.0] * 4, "space_ymax": [9.0] * 4,
        "tolerance": [0.1] * 4,
    }


def _with(**changes: Any) -> dict[str, list[Any]]:
    cols = _good()
    for k, v in changes.items():
        if v is None:
            del cols[k]
        elif isinstance(v, tuple):
            row, value = v
            cols[k][row] = value
        else:
            cols[k] = v
    return cols


@pytest.mark.parametrize(("cols", "fragments"), [
    (_with(width=(3, -2.0)), ["scene 1", "object 'b'", "field 'width'", "must be positive, got -2"]),
    (_with(x=(2, float("nan"))), ["scene 1", "object 'a'", "field 'x'", "finite number, got NaN"]),
    (_with(y=(1, float("inf"))), ["scene 0", "object 'b'", "field 'y'", "Infinity"]),
    (_with(height=(0, None)), ["scene 0", "object 'a'", "field 'height'", "missing field"]),
    (_with(id=(3, "a")), ["scene 1", "object 'a'", "field 'id'", "duplicate id (also object #0)"]),
    (_with(id=(1, "")), ["scene 0", "object #1", "field 'id'", "non-empty string"]),
    (_with(**{"class": (2, " ")}), ["scene 1", "object 'a'", "field 'class'", "must not be empty"]),
    (_with(**{"class": (2, None)}), ["scene 1", "object 'a'", "field 'class'", "missing field"]),
    (_with(scene=[0, 1, 0, 1]), ["scene 0", "not consecutive"]),
    (_with(space_xmax=(3, 8.0)), ["scene 1", "field 'space.xmax'", "differs between the rows"]),
    (_with(space_xmax=[0.0] * 4), ["scene 0", "field 'space'", "xmin must be less than xmax"]),
    (_with(tolerance=(0, -1.0)), ["scene 0", "field 'tolerance'", "must not be negative"]),
    (_with(width=["2"] * 4), ["field 'width'", "must be numbers"]),
    (_with(fixed=[1, 0, 1, 0]), ["field 'fixed'", "true or false"]),
    (_with(space_ymin=None), ["field 'space_ymin'", "missing column"]),
    (_with(colour=["red"] * 4), ["field 'colour'", "unknown column"]),
])
def test_bad_rows_are_named(tmp_path: Path, cols: dict[str, list[Any]], fragments: list[str]) -> None:
    path = tmp_path / "bad.parquet"
    pq.write_table(pa.table(cols), str(path))
    with pytest.raises(SceneError) as e:
        read_shard(path)
    msg = str(e.value)
    assert msg.startswith(str(path)), msg
    for f in fragments:
        assert f in msg, (f, msg)


def test_a_scene_number_in_two_shards_and_unreadable_files(tmp_path: Path) -> None:
    d = tmp_path / "c"
    d.mkdir()
    pq.write_table(pa.table(_good()), str(d / "a.parquet"))
    pq.write_table(pa.table(_good()), str(d / "b.parquet"))
    with pytest.raises(SceneError, match=r"b\.parquet, scene 0: this scene number is also used in .*a\.parquet"):
        read_corpus(d)
    (tmp_path / "junk.parquet").write_text("not parquet")
    with pytest.raises(SceneError, match="not a readable Parquet file"):
        read_shard(tmp_path / "junk.parquet")
    (tmp_path / "empty").mkdir()
    with pytest.raises(SceneError, match="has none"):
        shard_paths(tmp_path / "empty")


def test_the_columnar_batch_is_the_scene_batch(tmp_path: Path) -> None:
    generate_corpus(tmp_path / "g", scenes=300, objects=14, shard_size=300, seed=3, stray=0.3)
    shard = read_shard(tmp_path / "g" / "part-00000.parquet")
    scenes = shard.scenes()
    fast, slow = shard.batch(), SceneBatch(scenes)
    assert set(fast.blocks) == set(slow.blocks)
    for c, b in slow.blocks.items():
        f = fast.blocks[c]
        assert np.array_equal(f.index, b.index) and np.array_equal(f.valid, b.valid)
        assert all(np.array_equal(p, q) for p, q in zip(f.boxes, b.boxes, strict=True))
    spec = parse(SPEC)
    assert np.array_equal(evaluate(spec, fast), evaluate(spec, slow))
    assert explain_batch(spec, fast) == explain_batch(spec, slow)


def test_cli_export_import_and_every_reader(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    demos = FRUIT / "demos.json"
    assert main(["export", str(demos), "--to", "parquet", "-o", str(tmp_path / "d"), "--shard-size", "3"]) == 0
    assert "wrote 8 scenes to 3 Parquet files" in capsys.readouterr().err
    assert main(["import", str(tmp_path / "d"), "--from", "parquet", "-o", str(tmp_path / "back.json")]) == 0
    assert load_scenes(tmp_path / "back.json") == load_scenes(demos)
    capsys.readouterr()
    for args in (["check", str(FRUIT / "gt.spec"), "{}", "--format", "json"], ["validate", "{}", "--format", "json"],
                 ["infer", "{}", "--method", "paper", "--nonspec", str(FRUIT / "nonspec.json"), "--format", "json"]):
        outs = []
        for src in (str(demos), str(tmp_path / "d")):
            code = main([a.replace("{}", src) for a in args])
            text = capsys.readouterr().out
            outs.append((code, json.loads(text)))
        a, b = outs
        if args[0] == "infer":
            a[1].pop("seconds"), b[1].pop("seconds")
        assert a == b, args[0]
    assert main(["render", str(tmp_path / "d"), "-o", str(tmp_path / "d.svg")]) == 0
    assert main(["export", str(demos), "--to", "parquet"]) == 2
    assert "give one with -o" in capsys.readouterr().err


def test_local_check_writes_verdicts(tmp_path: Path) -> None:
    scenes = fruit()
    out = tmp_path / "v.parquet"
    assert main(["check", str(FRUIT / "gt.spec"), str(FRUIT / "nonspec.json"), "-o", str(out)]) == 1
    rows = pq.read_table(str(out)).to_pylist()
    result = check(parse((FRUIT / "gt.spec").read_text()), scenes[8:])
    assert [r["holds"] for r in rows] == [s.holds for s in result.scenes]
    assert [r["violations"] for r in rows] == [[v.to_dict() for v in s.violations] for s in result.scenes]
    assert [r["scene"] for r in rows] == list(range(len(rows)))


def test_the_generator_docstring() -> None:
    import doctest

    import parcc.scale.generate

    assert doctest.testmod(parcc.scale.generate).failed == 0
