"""Scenes -> annotations -> scenes keeps every PARCC relation; the y flip is right."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from parcc import Scene, dump_scenes, load_scenes
from parcc.geometry import DIRECTIONS, KINDS, PARCC_SCALAR
from parcc.io import (
    ImportOptions,
    coco_to_scenes,
    csv_text_to_scenes,
    export_yolo,
    load_yolo,
    scenes_to_coco,
    scenes_to_csv,
    voc_text_to_scene,
    yolo_text_to_scene,
)
from parcc.logic.ast import Literal
from parcc.logic.vector import SceneBatch
from parcc.testing import scenes as scene_strategy

REPO = Path(__file__).resolve().parents[2]
FRUIT = REPO / "examples" / "fruit" / "demos.json"


def relations(scene: Scene) -> dict[tuple[str, str, str, str], bool]:
    """Every PARCC relation between every ordered pair of objects, keyed by ids."""
    t = scene.tolerance
    out = {}
    for a in scene.objects:
        for b in scene.objects:
            if a is b:
                continue
            for kind in KINDS:
                for d in DIRECTIONS:
                    out[(a.id, b.id, kind, d)] = PARCC_SCALAR[(kind, d)](a, b, t)
    return out


def literal_truth(scenes: list[Scene]) -> dict[Literal, np.ndarray]:
    batch = SceneBatch(scenes)
    classes = sorted({o.cls for s in scenes for o in s.objects})
    return {
        lit: batch.literal(lit)
        for A in classes
        for B in classes
        for kind in KINDS
        for d in DIRECTIONS
        for lit in [Literal(kind, d, A, B)]
    }


def same_objects(a: Scene, b: Scene) -> None:
    assert [(o.id, o.cls, o.fixed) for o in a.objects] == [(o.id, o.cls, o.fixed) for o in b.objects]
    for p, q in zip(a.objects, b.objects, strict=True):
        assert q.width == pytest.approx(p.width, abs=1e-9)
        assert q.height == pytest.approx(p.height, abs=1e-9)


# --- the y flip, explicitly ---------------------------------------------------


def test_coco_object_near_the_top_of_the_image_is_north():
    # Image 100 × 80; "top" has a small image y (near the top edge), "bottom" a large one.
    data = {
        "images": [{"id": 1, "width": 100, "height": 80, "file_name": "a.jpg"}],
        "categories": [{"id": 1, "name": "cup"}, {"id": 2, "name": "plate"}],
        "annotations": [
            {"id": 1, "image_id": 1, "category_id": 1, "bbox": [10, 5, 20, 10]},
            {"id": 2, "image_id": 1, "category_id": 2, "bbox": [10, 60, 20, 10]},
        ],
    }
    (s,) = coco_to_scenes(data)
    cup, plate = s.objects
    assert (cup.x, cup.y) == (20.0, 80 - (5 + 5))
    assert (plate.x, plate.y) == (20.0, 80 - (60 + 5))
    assert PARCC_SCALAR[("DR", "N")](cup, plate, s.tolerance)
    assert not PARCC_SCALAR[("DR", "S")](cup, plate, s.tolerance)
    assert (s.space.xmin, s.space.ymin, s.space.xmax, s.space.ymax) == (0, 0, 100, 80)
    assert s.meta["file_name"] == "a.jpg"


def test_yolo_and_voc_flip_like_coco():
    # The same two boxes (top-left corners (10,5) and (10,60), 20 × 10, image 100 × 80) in each format.
    yolo = "0 0.2 0.125 0.2 0.125\n1 0.2 0.8125 0.2 0.125\n"
    voc = (
        "<annotation><size><width>100</width><height>80</height></size>"
        "<object><name>cup</name><bndbox><xmin>10</xmin><ymin>5</ymin><xmax>30</xmax><ymax>15</ymax></bndbox></object>"
        "<object><name>plate</name><bndbox><xmin>10</xmin><ymin>60</ymin><xmax>30</xmax><ymax>70</ymax></bndbox></object>"
        "</annotation>"
    )
    for s in (yolo_text_to_scene(yolo, ["cup", "plate"], (100, 80)), voc_text_to_scene(voc)):
        cup, plate = s.objects
        assert cup.y == pytest.approx(70.0) and plate.y == pytest.approx(15.0)
        assert cup.x == pytest.approx(20.0) and cup.height == pytest.approx(10.0)
        assert PARCC_SCALAR[("DR", "N")](cup, plate, 1e-9)


def test_coco_export_puts_north_objects_at_small_image_y():
    s = Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10}, "objects": [
        {"id": "hi", "class": "A", "x": 5, "y": 9, "width": 2, "height": 2},
        {"id": "lo", "class": "A", "x": 5, "y": 1, "width": 2, "height": 2}]})
    anns = scenes_to_coco([s])["annotations"]
    assert anns[0]["bbox"] == [4, 0, 2, 2]  # top-left of "hi" is the image's top edge
    assert anns[1]["bbox"] == [4, 8, 2, 2]


# --- round trips ----------------------------------------------------------------

wall_free = scene_strategy(min_objects=1, max_objects=6)


@settings(max_examples=40)
@given(st.lists(wall_free, min_size=1, max_size=3))
def test_coco_round_trip_keeps_relations(scenes):
    data = json.loads(json.dumps(scenes_to_coco(scenes)))  # through real JSON text
    back = coco_to_scenes(data)
    assert len(back) == len(scenes)
    for a, b in zip(scenes, back, strict=True):
        same_objects(a, b)
        assert b.tolerance == a.tolerance
        assert relations(b) == relations(a)


@settings(max_examples=30)
@given(st.lists(scene_strategy(min_objects=1, max_objects=6, tolerance=st.sampled_from([1e-9, 0.25, 0.5])),
                min_size=1, max_size=3))
def test_yolo_round_trip_keeps_relations(tmp_path_factory, scenes):
    out = tmp_path_factory.mktemp("yolo")
    w, h = export_yolo(scenes, out)
    assert (w, h) == (12.0, 12.0)
    fixed = {o.cls for s in scenes for o in s.objects if o.fixed}
    back = []
    for s, label in zip(scenes, sorted(p for p in out.glob("*.txt") if p.name != "classes.txt"), strict=True):
        # YOLO keeps neither tolerance nor fixedness: the importer's options give them back.
        (b,) = load_yolo(label, ImportOptions(fixed=frozenset(fixed), tolerance=s.tolerance),
                         classes=out / "classes.txt", image_size_=(w, h))
        back.append(b)
    for a, b in zip(scenes, back, strict=True):
        assert [(o.cls, o.fixed) for o in a.objects] == [(o.cls, o.fixed) for o in b.objects]
        # Ids are made up on import; relations are compared by position in the scene.
        ids = {o.id: p.id for o, p in zip(a.objects, b.objects, strict=True)}
        assert {(ids[x], ids[y], k, d): v for (x, y, k, d), v in relations(a).items()} == relations(b)


def test_fruit_round_trip_keeps_literal_truth(tmp_path):
    demos = load_scenes(FRUIT)
    fixed = frozenset(o.cls for o in demos[0].objects if o.fixed)
    via_coco = coco_to_scenes(scenes_to_coco(demos))
    export_yolo(demos, tmp_path)
    via_yolo = load_yolo(tmp_path, ImportOptions(fixed=fixed), classes=tmp_path / "classes.txt", image_size_=(24, 24))
    via_csv = csv_text_to_scenes(scenes_to_csv(demos))
    want = literal_truth(demos)
    for back in (via_coco, via_yolo, via_csv):
        assert len(back) == len(demos)
        assert [o.fixed for s in back for o in s.objects] == [o.fixed for s in demos for o in s.objects]
        got = literal_truth(back)
        assert got.keys() == want.keys()
        for lit in want:
            assert np.array_equal(got[lit], want[lit]), lit


def test_csv_round_trip_keeps_ids_fixed_and_relations():
    demos = load_scenes(FRUIT)
    back = csv_text_to_scenes(scenes_to_csv(demos))
    for a, b in zip(demos, back, strict=True):
        same_objects(a, b)
        assert relations(a) == relations(b)
        # The space becomes the objects' bounding box: here the walls' extent.
        assert (b.space.xmin, b.space.ymax) == (3.0, 17.0)


def test_coco_keeps_a_non_default_tolerance():
    s = load_scenes(FRUIT)[0]
    s = Scene(s.space, s.objects, 0.5)
    (b,) = coco_to_scenes(scenes_to_coco([s]))
    assert b.tolerance == 0.5
    (c,) = coco_to_scenes(scenes_to_coco([s]), ImportOptions(tolerance=2.0))
    assert c.tolerance == 2.0


def test_yolo_round_trip_of_a_whole_number_scene_needs_no_tolerance(tmp_path):
    """Whole numbers on a round-sized space come out as short decimals (50/100 is 0.5): written in their
    shortest form, they read back as values rounded to tenths, a tolerance of 2 units, and a gap of one
    unit became a contact."""
    s = Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 100, "ymax": 100}, "objects": [
        {"id": "a", "class": "A", "x": 45, "y": 50, "width": 10, "height": 10},
        {"id": "b", "class": "B", "x": 56, "y": 50, "width": 10, "height": 10}]})
    export_yolo([s], tmp_path)
    (b,) = load_yolo(tmp_path, classes=tmp_path / "classes.txt", image_size_=(100, 100))
    assert b.tolerance < 1e-9
    assert [v for o in b.objects for v in (o.x, o.y, o.width, o.height)] == pytest.approx(
        [v for o in s.objects for v in (o.x, o.y, o.width, o.height)], abs=1e-12)
    ids = {o.id: p.id for o, p in zip(s.objects, b.objects, strict=True)}
    assert {(ids[x], ids[y], k, d): v for (x, y, k, d), v in relations(s).items()} == relations(b)


def test_yolo_export_prints_the_options_that_read_it_back(tmp_path, capsys):
    """Followed literally, the import options the export prints give back every relation: YOLO keeps
    neither fixedness nor tolerance, so they are among them."""
    from parcc.cli import main

    shelves = Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 64, "ymax": 48}, "tolerance": 0.5, "objects": [
        {"id": "shelf", "class": "shelf", "x": 32, "y": 5, "width": 60, "height": 2, "fixed": True},
        {"id": "jar", "class": "jar", "x": 10, "y": 10.5, "width": 4, "height": 8},
        {"id": "box", "class": "box", "x": 20, "y": 8.5, "width": 6, "height": 3}]})
    src = tmp_path / "s.json"
    dump_scenes([shelves], src)
    assert main(["export", "--to", "yolo", str(src), "-o", str(tmp_path / "y")]) == 0
    options = capsys.readouterr().err.split("import them with ")[1].split()
    assert "--fixed" in options and "--tolerance" in options
    assert main(["import", "--from", "yolo", str(tmp_path / "y"), *options, "-o", str(tmp_path / "back.json")]) == 0
    (back,) = load_scenes(tmp_path / "back.json")
    assert back.tolerance == 0.5 and [o.fixed for o in back.objects] == [o.fixed for o in shelves.objects]
    ids = {o.id: p.id for o, p in zip(shelves.objects, back.objects, strict=True)}
    assert {(ids[x], ids[y], k, d): v for (x, y, k, d), v in relations(shelves).items()} == relations(back)


def test_coco_round_trip_keeps_a_detectors_score():
    data = {"images": [{"id": 1, "width": 10, "height": 10}], "categories": [{"id": 1, "name": "cup"}],
            "annotations": [{"id": 1, "image_id": 1, "category_id": 1, "bbox": [1, 1, 2, 2], "score": 0.875}]}
    (s,) = coco_to_scenes(data)
    assert s.objects[0].meta == {"score": 0.875}
    out = scenes_to_coco([s])
    assert out["annotations"][0]["score"] == 0.875
    assert coco_to_scenes(out)[0].objects[0].meta == {"score": 0.875}
