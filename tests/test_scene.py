"""Scenes (SPEC.md §1): the three file shapes, round trips and located validation errors."""

from __future__ import annotations

import copy
import io
import json

import pytest
from hypothesis import given

from parcc import Box, Scene, SceneError, Space, dump_scenes, load_scenes, loads_scenes
from parcc.scene import scenes_from_json, scenes_to_json, validate_scene
from parcc.testing import scene_lists

OBJ = {"id": "r1", "class": "R", "x": 5, "y": 5, "width": 2, "height": 2}
SCENE = {
    "space": {"xmin": 0, "ymin": 0, "xmax": 24, "ymax": 24},
    "objects": [
        {"id": "wallS", "class": "WallS", "x": 10, "y": 3.5, "width": 14, "height": 1, "fixed": True},
        OBJ,
    ],
}


def with_obj(**changes):
    d = copy.deepcopy(SCENE)
    for k, v in changes.items():
        if v is ...:
            del d["objects"][1][k]
        else:
            d["objects"][1][k] = v
    return d


def error(data, filename="f.json") -> SceneError:
    text = data if isinstance(data, (str, bytes)) else json.dumps(data)
    with pytest.raises(SceneError) as info:
        loads_scenes(text, filename)
    return info.value


# -- shapes and defaults --------------------------------------------------------------------


def test_example_scene():
    [s] = loads_scenes(json.dumps(SCENE))
    assert s.space == Space(0, 0, 24, 24)
    assert s.tolerance == 1e-9
    wall, r = s.objects
    assert wall.fixed and not r.fixed
    assert (r.xmin, r.xmax, r.ymin, r.ymax) == (4, 6, 4, 6)
    assert s.classes == ("WallS", "R") and s.class_counts() == {"WallS": 1, "R": 1}


@pytest.mark.parametrize("shape", ["one", "list", "scenes"])
def test_three_shapes(shape):
    data = {"one": SCENE, "list": [SCENE, SCENE], "scenes": {"scenes": [SCENE, SCENE]}}[shape]
    got = loads_scenes(json.dumps(data))
    assert len(got) == (1 if shape == "one" else 2)
    assert all(s == got[0] for s in got)


def test_default_ids_and_tolerance():
    d = copy.deepcopy(SCENE)
    for o in d["objects"]:
        del o["id"]
    d["tolerance"] = 0.25
    [s] = scenes_from_json(d)
    assert [o.id for o in s.objects] == ["o0", "o1"] and s.tolerance == 0.25


def test_meta_is_carried_but_not_compared():
    d = copy.deepcopy(SCENE)
    d["meta"] = {"who": "p1"}
    d["objects"][1]["meta"] = {"colour": "red"}
    [s] = scenes_from_json(d)
    assert s.meta == {"who": "p1"} and s.objects[1].meta == {"colour": "red"}
    assert s == scenes_from_json(SCENE)[0]
    assert s.to_dict()["meta"] == {"who": "p1"}


# -- round trips ----------------------------------------------------------------------------------


@given(scene_lists())
def test_dump_load_round_trip(ss):
    buf = io.StringIO()
    dump_scenes(ss, buf)
    assert loads_scenes(buf.getvalue()) == ss
    assert scenes_from_json(json.loads(json.dumps(scenes_to_json(ss)))) == ss


def test_dump_to_path_and_load(tmp_path):
    ss = loads_scenes(json.dumps([SCENE, SCENE]))
    p = tmp_path / "s.json"
    dump_scenes(ss, p)
    assert load_scenes(p) == ss
    assert json.loads(p.read_text())["scenes"][0]["objects"][0] == SCENE["objects"][0]
    assert load_scenes(str(p)) == ss


def test_load_from_stdin(monkeypatch):
    class Stdin:
        buffer = io.BytesIO(json.dumps(SCENE).encode())

    monkeypatch.setattr("sys.stdin", Stdin)
    assert load_scenes("-") == loads_scenes(json.dumps(SCENE))


def test_missing_positions_allowed_for_inventories():
    d = with_obj(x=..., y=...)
    with pytest.raises(SceneError):
        scenes_from_json(d)
    [s] = scenes_from_json(d, require_positions=False)
    assert s.objects[1].x != s.objects[1].x  # NaN
    # fixed objects still need their positions
    d2 = copy.deepcopy(SCENE)
    del d2["objects"][0]["x"]
    with pytest.raises(SceneError, match="'x'"):
        scenes_from_json(d2, require_positions=False)


# -- errors: every kind names the file, scene, object and field ----------------------------------


@pytest.mark.parametrize(
    "obj_changes, field, fragment",
    [
        ({"x": "5"}, "x", "must be a number"),
        ({"width": None}, "width", "missing"),
        ({"y": True}, "y", "must be a number"),
        ({"width": 0}, "width", "must be positive"),
        ({"height": -1.5}, "height", "must be positive"),
        ({"class": ""}, "class", "must not be empty"),
        ({"class": "  "}, "class", "must not be empty"),
        ({"class": 3}, "class", "must be a string"),
        ({"class": ...}, "class", "missing field"),
        ({"height": ...}, "height", "missing field"),
        ({"fixed": "yes"}, "fixed", "true or false"),
        ({"colour": "red"}, "colour", "unknown field"),
        ({"x": [1]}, "x", "must be a number"),
        ({"id": ""}, "id", "non-empty string"),
        ({"id": 7}, "id", "non-empty string"),
    ],
)
def test_object_errors(obj_changes, field, fragment):
    data = {"scenes": [SCENE, with_obj(**obj_changes)]}
    e = error(data)
    assert (e.filename, e.scene, e.field) == ("f.json", 1, field)
    assert e.obj in ("r1", 1)
    assert fragment in e.message
    assert str(e).startswith("f.json, scene 1, object ")
    assert f"field '{field}'" in str(e)


@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_non_finite_numbers(token):
    text = json.dumps([SCENE, SCENE]).replace('"x": 5,', f'"x": {token},', 1)
    assert token in text
    e = error(text)
    assert (e.scene, e.obj, e.field) == (0, "r1", "x")
    assert "finite" in e.message


def test_huge_integer():
    e = error([with_obj(width=10**400)])
    assert e.field == "width" and "too large" in e.message


def test_object_named_by_index_without_id():
    d = copy.deepcopy(SCENE)
    del d["objects"][1]["id"]
    d["objects"][1]["width"] = -1
    e = error(d)
    assert e.obj == 1 and e.scene is None and "object #1" in str(e)


def test_duplicate_id():
    d = copy.deepcopy(SCENE)
    d["objects"].append(dict(OBJ))
    e = error([SCENE, d])
    assert (e.scene, e.obj, e.field) == (1, "r1", "id") and "duplicate" in e.message
    # a default id clashes too
    d2 = copy.deepcopy(SCENE)
    d2["objects"] = [dict(OBJ, id="o1"), {k: v for k, v in OBJ.items() if k != "id"}]
    assert "duplicate" in error(d2).message


@pytest.mark.parametrize(
    "change, field, fragment",
    [
        (lambda d: d.pop("space"), "space", "missing"),
        (lambda d: d["space"].pop("ymax"), "space.ymax", "missing"),
        (lambda d: d["space"].update(xmin="0"), "space.xmin", "number"),
        (lambda d: d["space"].update(xmax=0), "space", "xmin must be less than xmax"),
        (lambda d: d.update(tolerance=-1), "tolerance", "negative"),
        (lambda d: d.update(tolerance="big"), "tolerance", "number"),
        (lambda d: d.update(tolerance=True), "tolerance", "number"),
        (lambda d: d["space"].update(ymin=False), "space.ymin", "number"),
        (lambda d: d["space"].update(xmax=float("nan")), "space.xmax", "finite"),
        (lambda d: d.update(space=[0, 0, 1, 1]), "space", "must be an object"),
        (lambda d: d.pop("objects"), "objects", "missing"),
        (lambda d: d.update(objects={}), "objects", "must be a list"),
        (lambda d: d.update(extra=1), "extra", "unknown field"),
        (lambda d: d["space"].update(zmax=3), "space.zmax", "unknown field"),   # was ignored
    ],
)
def test_scene_errors(change, field, fragment):
    d = copy.deepcopy(SCENE)
    change(d)
    e = error([SCENE, SCENE, d])
    assert (e.scene, e.obj, e.field) == (2, None, field)
    assert fragment in e.message and str(e).startswith("f.json, scene 2, field")


def test_bad_json_has_line_and_column():
    text = '{"scenes": [\n  {"space": {"xmin": 0,,}}\n]}'
    e = error(text)
    assert "invalid JSON at line 2, column 24" in str(e) and str(e).startswith("f.json: ")


def test_invalid_utf8():
    e = error(b'{"scenes": [], "meta": "\xff"}')
    assert "not valid UTF-8" in str(e) and "byte 24" in str(e)


@pytest.mark.parametrize("data", [3, "text", None, True, [1], {"scenes": {}}, {"scenes": [], "x": 1}])
def test_wrong_top_level_shape(data):
    e = error(data)
    assert e.filename == "f.json"
    assert str(e).startswith("f.json")


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(SceneError, match="no such file"):
        load_scenes(tmp_path / "nope.json")
    with pytest.raises(SceneError, match="directory"):
        load_scenes(tmp_path)


def test_error_names_the_file_on_disk(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"scenes": [with_obj(height=0)]}))
    with pytest.raises(SceneError) as info:
        load_scenes(p)
    assert str(info.value) == f"{p}, scene 0, object 'r1', field 'height': must be positive, got 0"


# -- validate_scene ---------------------------------------------------------------------------------


def test_validate_scene_reports():
    s = Scene(Space(0, 0, 10, 10), (
        Box("a", "A", 2, 2, 2, 2), Box("b", "A", 3, 2, 2, 2),   # overlap
        Box("c", "B", 5, 2, 2, 2),                               # touches b only
        Box("d", "B", 9.5, 5, 2, 2),                             # sticks out east
    ))
    r = validate_scene(s)
    assert r.overlaps == (("a", "b"),) and r.outside == ("d",)
    assert r.classes == {"A": 2, "B": 2} and not r.ok
    ok = validate_scene(s.with_objects(s.objects[:1] + s.objects[2:3]))
    assert ok.ok and ok.overlaps == () and ok.outside == ()


@given(scene_lists(max_size=2))
def test_validate_scene_against_pairs(ss):
    for s in ss:
        r = validate_scene(s, block=2)  # small blocks exercise the blocked loop
        t = s.tolerance
        want = [
            (a.id, b.id)
            for i, a in enumerate(s.objects) for b in s.objects[i + 1:]
            if min(a.xmax, b.xmax) - max(a.xmin, b.xmin) > t and min(a.ymax, b.ymax) - max(a.ymin, b.ymin) > t
        ]
        assert list(r.overlaps) == want
        sp = s.space
        assert list(r.outside) == [
            o.id for o in s.objects
            if o.xmin < sp.xmin - t or o.ymin < sp.ymin - t or o.xmax > sp.xmax + t or o.ymax > sp.ymax + t
        ]
