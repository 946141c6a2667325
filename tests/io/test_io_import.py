"""Importers and exporters through the command line: options, located errors, exit codes."""

from __future__ import annotations

import json
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import pytest

from parcc import load_scenes
from parcc.cli import main
from parcc.io import AnnotationError, ImportOptions, clean_class, coco_to_scenes, image_size
from parcc.io.common import parse_image_size, parse_rename

REPO = Path(__file__).resolve().parents[2]
EXAMPLE_COCO = REPO / "examples" / "coco" / "shelves.json"


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def coco(images=None, anns=None, cats=None):
    return {
        "images": images if images is not None else [{"id": 1, "width": 100, "height": 80}],
        "categories": cats if cats is not None else [{"id": 1, "name": "cup"}, {"id": 2, "name": "mug"},
                                                     {"id": 3, "name": "dining table"}],
        "annotations": anns if anns is not None else [
            {"id": 1, "image_id": 1, "category_id": 1, "bbox": [0, 0, 10, 10]},
            {"id": 2, "image_id": 1, "category_id": 2, "bbox": [20, 0, 10, 10]},
            {"id": 3, "image_id": 1, "category_id": 3, "bbox": [0, 40, 100, 40]},
        ],
    }


def write(tmp_path: Path, name: str, data) -> Path:
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    return p


def png_bytes(w: int, h: int) -> bytes:
    """A real (tiny, 1-bit) PNG of w × h pixels."""
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
    raw = b"".join(b"\x00" + b"\x00" * ((w + 7) // 8) for _ in range(h))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 1, 0, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def jpeg_bytes(w: int, h: int) -> bytes:
    """The start of a JPEG: SOI, an APP0 segment, then a baseline frame header."""
    app0 = b"\xff\xe0" + struct.pack(">H", 16) + b"JFIF\x00\x01\x01\x00\x00\x01\x00\x01\x00\x00"
    sof0 = b"\xff\xc0" + struct.pack(">HBHHB", 11, 8, h, w, 1) + b"\x01\x11\x00"
    return b"\xff\xd8" + app0 + sof0 + b"\xff\xd9"


# --- COCO -----------------------------------------------------------------------


def test_import_coco_rename_merge_fixed_and_clean_names(tmp_path, capsys):
    src = write(tmp_path, "in.json", coco())
    out = tmp_path / "scenes.json"
    code, _, err = run(["import", "--from", "coco", src, "--rename", "mug=cup", "--fixed", "dining_table",
                        "--tolerance", "2", "-o", out], capsys)
    assert code == 0, err
    (s,) = load_scenes(out)
    assert [o.cls for o in s.objects] == ["cup", "cup", "dining_table"]
    assert [o.id for o in s.objects] == ["cup0", "cup1", "dining_table0"]
    assert [o.fixed for o in s.objects] == [False, False, True]
    assert s.tolerance == 2.0
    assert "wrote 1 scene, 3 objects" in err


def test_import_coco_only_and_stdout(tmp_path, capsys):
    src = write(tmp_path, "in.json", coco())
    code, out, _ = run(["import", "--from", "coco", src, "--only", "mug"], capsys)
    assert code == 0
    (s,) = json.loads(out)["scenes"]
    assert [o["class"] for o in s["objects"]] == ["mug"]


def test_coco_crowd_regions_are_left_out():
    data = coco()
    data["annotations"][0]["iscrowd"] = 1
    (s,) = coco_to_scenes(data)
    assert [o.cls for o in s.objects] == ["mug", "dining_table"]


def test_clean_class_names_and_option_parsers():
    assert clean_class("traffic light") == "traffic_light"
    assert clean_class("9lives") == "_9lives"
    # reserved words of the grammar too: "and" was kept, and no specification could name it; a renamed
    # "and_" was cleaned back to "and"
    assert clean_class("and") == clean_class("and_") == "and_"
    assert clean_class("Apple_") == "Apple_"
    assert clean_class("Äpfel") == "Apfel" and clean_class("crème brûlée") == "creme_brulee"   # was "pfel"
    assert parse_rename(["a=b,c=b"]) == {"a": "b", "c": "b"}
    assert parse_image_size("640x480") == (640.0, 480.0)


@pytest.mark.parametrize(
    "mutate, where",
    [
        (lambda d: d["annotations"][1].__setitem__("bbox", [1, 2, -3, 4]),
         "annotations[1] (id 2), field 'bbox[2] (width)'"),
        (lambda d: d["annotations"][2].__setitem__("bbox", [1, 2, 3]), "annotations[2] (id 3), field 'bbox'"),
        (lambda d: d["annotations"][0].__setitem__("image_id", 9), "annotations[0] (id 1), field 'image_id'"),
        (lambda d: d["annotations"][0].__setitem__("category_id", 7), "annotations[0] (id 1), field 'category_id'"),
        (lambda d: d["annotations"][0].__setitem__("bbox", [1, "x", 3, 4]),
         "annotations[0] (id 1), field 'bbox[1] (y)'"),
        (lambda d: d["images"][0].pop("height"), "images[0], field 'height'"),
        (lambda d: d["categories"][1].__setitem__("name", ""), "categories[1], field 'name'"),
        (lambda d: d.pop("images"), "field 'images'"),
    ],
)
def test_malformed_coco_is_a_located_error_and_exit_2(tmp_path, capsys, mutate, where):
    data = coco()
    mutate(data)
    src = write(tmp_path, "bad.json", data)
    code, out, err = run(["import", "--from", "coco", src, "-o", tmp_path / "o.json"], capsys)
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("parcc: error: ")
    assert f"{src}, {where}" in err
    assert not (tmp_path / "o.json").exists()


def test_coco_json_syntax_error_names_the_line(tmp_path, capsys):
    src = write(tmp_path, "bad.json", '{"images": [\n  {"id": 1,,}\n]}')
    code, _, err = run(["import", "--from", "coco", src], capsys)
    assert code == 2 and f"{src}:2: invalid JSON" in err


def test_missing_input_is_exit_2(tmp_path, capsys):
    code, _, err = run(["import", "--from", "coco", tmp_path / "nope.json"], capsys)
    assert code == 2 and "no such file" in err


# --- YOLO -----------------------------------------------------------------------


def test_yolo_folder_with_names_file_and_images(tmp_path, capsys):
    labels = tmp_path / "labels"
    images = tmp_path / "images"
    labels.mkdir()
    images.mkdir()
    (tmp_path / "classes.txt").write_text("cup\nplate\n")
    (labels / "a.txt").write_text("0 0.5 0.25 0.2 0.1\n1 0.5 0.75 0.4 0.1 0.93\n")
    (labels / "b.txt").write_text("\n1 0.1 0.1 0.1 0.1\n")
    (images / "a.png").write_bytes(png_bytes(200, 100))
    (images / "b.jpg").write_bytes(jpeg_bytes(64, 48))
    out = tmp_path / "s.json"
    code, _, err = run(["import", "--from", "yolo", labels, "-o", out], capsys)
    assert code == 0, err
    a, b = load_scenes(out)
    assert (a.space.xmax, a.space.ymax) == (200, 100) and (b.space.xmax, b.space.ymax) == (64, 48)
    cup, plate = a.objects
    assert (cup.x, cup.y, cup.width, cup.height) == (100, 75, 40, 10)
    assert plate.meta == {"score": 0.93}
    assert a.meta["file_name"] == "a.txt"


def test_image_headers(tmp_path):
    import io

    from matplotlib.figure import Figure

    # A PNG written by matplotlib, a hand-made JPEG header, and something else.
    fig = Figure(figsize=(1.5, 0.7), dpi=100)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    p = tmp_path / "img"
    p.write_bytes(buf.getvalue())
    assert image_size(p) == (150, 70)
    p.write_bytes(jpeg_bytes(321, 123))
    assert image_size(p) == (321, 123)
    p.write_bytes(b"not an image")
    with pytest.raises(AnnotationError, match="not a PNG"):
        image_size(p)


@pytest.mark.parametrize(
    "text, where",
    [
        ("0 0.5 0.5 0.1 0.1\n0 0.5 0.5 0.1\n", ":2: expected 'class cx cy w h'"),
        ("0 0.5 0.5 0.1 0.1\n\n5 0.5 0.5 0.1 0.1\n", ":3, field 'class': class index 5 is out of range"),
        ("x 0.5 0.5 0.1 0.1\n", ":1, field 'class'"),
        ("0 0.5 0.5 0 0.1\n", ":1, field 'w': must be positive"),
        ("0 0.5 nan 0.1 0.1\n", ":1, field 'cy': must be a finite number"),
    ],
)
def test_malformed_yolo_names_file_and_line(tmp_path, capsys, text, where):
    (tmp_path / "names.txt").write_text("cup\nplate\n")
    lab = tmp_path / "img1.txt"
    lab.write_text(text)
    code, out, err = run(["import", "--from", "yolo", tmp_path, "--classes", tmp_path / "names.txt",
                          "--image-size", "640x480"], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1
    assert f"{lab}{where}" in err


def test_yolo_without_sizes_or_names_is_exit_2(tmp_path, capsys):
    (tmp_path / "a.txt").write_text("0 0.5 0.5 0.1 0.1\n")
    code, _, err = run(["import", "--from", "yolo", tmp_path, "--image-size", "10x10"], capsys)
    assert code == 2 and "--classes" in err
    (tmp_path / "classes.txt").write_text("cup\n")
    code, _, err = run(["import", "--from", "yolo", tmp_path], capsys)
    assert code == 2 and "image size unknown" in err and str(tmp_path / "a.txt") in err
    code, _, err = run(["import", "--from", "yolo", tmp_path, "--image-size", "10by10"], capsys)
    assert code == 2 and "--image-size" in err


# --- VOC ------------------------------------------------------------------------

VOC = """<annotation>
  <filename>k.jpg</filename>
  <size><width>100</width><height>80</height><depth>3</depth></size>
  <object>
    <name>bottle</name>
    <bndbox><xmin>10</xmin><ymin>20</ymin><xmax>30</xmax><ymax>60</ymax></bndbox>
  </object>
  <object>
    <name>tray</name>
    <bndbox><xmin>0</xmin><ymin>60</ymin><xmax>100</xmax><ymax>80</ymax></bndbox>
  </object>
</annotation>
"""


def test_voc_folder(tmp_path, capsys):
    (tmp_path / "k.xml").write_text(VOC)
    (tmp_path / "l.xml").write_text(VOC.replace("bottle", "can"))
    code, out, _ = run(["import", "--from", "voc", tmp_path, "--fixed", "tray"], capsys)
    assert code == 0
    k, l = json.loads(out)["scenes"]
    assert k["objects"][0] == {"id": "bottle0", "class": "bottle", "x": 20, "y": 40, "width": 20, "height": 40}
    assert k["objects"][1]["fixed"] is True and l["objects"][0]["class"] == "can"
    assert k["meta"]["file_name"] == "k.jpg"


@pytest.mark.parametrize(
    "text, where",
    [
        (VOC.replace("<xmax>30</xmax>", "<xmax>5</xmax>"),
         ":6, object #0, field 'bndbox.xmax': xmax (5) must be greater"),
        (VOC.replace("<ymin>60</ymin>", "<ymin>sixty</ymin>"), ":10, object #1, field 'bndbox.ymin': must be a number"),
        (VOC.replace("<name>tray</name>", ""), ":8, object #1, field 'name'"),
        (VOC.replace("</object>\n  <object>", "</object>\n  <objec>"), ":11: not well-formed XML"),
        (VOC.replace("<width>100</width>", ""), ":3, field 'size.width': missing"),
    ],
)
def test_malformed_voc_names_file_and_line(tmp_path, capsys, text, where):
    p = tmp_path / "bad.xml"
    p.write_text(text)
    code, out, err = run(["import", "--from", "voc", p], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert f"{p}{where}" in err


# --- CSV ------------------------------------------------------------------------


def test_csv_import_with_space_and_fixed_column(tmp_path, capsys):
    p = write(tmp_path, "t.csv", "scene,id,class,x,y,width,height,fixed\n"
                                 "a,w,Wall,5,0.5,10,1,true\na,,Cup,5,2,2,2,\nb,,Cup,1,1,2,2,no\n")
    code, out, _ = run(["import", "--from", "csv", p, "--space", "0,0,10,10"], capsys)
    assert code == 0
    a, b = json.loads(out)["scenes"]
    assert a["space"] == {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10}
    assert [(o["id"], o.get("fixed", False)) for o in a["objects"]] == [("w", True), ("Cup0", False)]
    assert a["meta"] == {"source": "csv", "scene": "a"} and len(b["objects"]) == 1


@pytest.mark.parametrize(
    "text, where",
    [
        ("scene,id,class,x,y,width\n0,a,R,1,1,2\n", ":1: missing column 'height'"),
        ("scene,id,class,x,y,width,height,colour\n", ":1: unknown column 'colour'"),
        ("scene,id,class,x,y,width,height\n0,a,R,1,1,2,2\n0,b,R,1,one,2,2\n", ":3, field 'y': must be a number"),
        ("scene,id,class,x,y,width,height\n0,a,R,1,1,2,2\n0,a,R,5,1,2,2\n", ":3, field 'id': duplicate id 'a'"),
        ("scene,id,class,x,y,width,height\n0,a,R,1,1,2\n", ":2: expected 7 fields, got 6"),
        ("scene,id,class,x,y,width,height,fixed\n0,a,R,1,1,2,2,maybe\n", ":2, field 'fixed'"),
        ("", ": empty file"),
    ],
)
def test_malformed_csv_names_file_and_line(tmp_path, capsys, text, where):
    p = write(tmp_path, "bad.csv", text)
    code, out, err = run(["import", "--from", "csv", p], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert f"{p}{where}" in err


def test_option_misuse_is_exit_2(tmp_path, capsys):
    src = write(tmp_path, "in.json", coco())
    for extra in (["--classes", "n.txt"], ["--space", "0,0,1,1"], ["--rename", "cup"], ["--tolerance", "-1"]):
        code, _, err = run(["import", "--from", "coco", src, *extra], capsys)
        assert code == 2 and err.count("\n") == 1, extra


# --- export ---------------------------------------------------------------------


def test_export_then_import_through_the_cli(tmp_path, capsys):
    fruit = REPO / "examples" / "fruit" / "demos.json"
    walls = "WallS,WallN,WallW,WallE"
    code, _, _ = run(["export", "--to", "coco", fruit, "-o", tmp_path / "c.json"], capsys)
    assert code == 0
    code, _, _ = run(["import", "--from", "coco", tmp_path / "c.json", "-o", tmp_path / "back.json"], capsys)
    assert code == 0
    code, _, err = run(["export", "--to", "yolo", fruit, "-o", tmp_path / "y"], capsys)
    assert code == 0 and "--image-size 24x24" in err
    code, _, _ = run(["import", "--from", "yolo", tmp_path / "y", "--image-size", "24x24", "--fixed", walls,
                      "-o", tmp_path / "yback.json"], capsys)
    assert code == 0
    spec = REPO / "examples" / "fruit" / "gt.spec"
    for f in ("back.json", "yback.json"):
        code, out, _ = run(["check", spec, tmp_path / f], capsys)
        assert code == 0 and "holds on 8 of 8 scenes" in out
    code, out, _ = run(["export", "--to", "csv", fruit], capsys)
    assert code == 0 and out.startswith("scene,id,class,x,y,width,height,fixed\n0,wallS,WallS,10,3.5,14,1,true\n")


def test_yolo_export_refuses_mixed_image_sizes(tmp_path, capsys):
    p = write(tmp_path, "s.json", {"scenes": [
        {"space": {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10}, "objects": []},
        {"space": {"xmin": 0, "ymin": 0, "xmax": 20, "ymax": 10}, "objects": []}]})
    code, _, err = run(["export", "--to", "yolo", p, "-o", tmp_path / "y"], capsys)
    assert code == 2 and "different sizes" in err


def test_example_coco_file_imports():
    from parcc.io import load_coco

    scenes = load_coco(EXAMPLE_COCO, ImportOptions(fixed=frozenset({"shelf"})))
    assert len(scenes) >= 3
    assert all(any(o.fixed for o in s.objects) for s in scenes)


def test_python_dash_m_exit_code_and_single_line(tmp_path):
    bad = write(tmp_path, "bad.json", coco(anns=[{"image_id": 1, "category_id": 1, "bbox": [0, 0, 0, 1]}]))
    r = subprocess.run([sys.executable, "-m", "parcc", "import", "--from", "coco", str(bad)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "Traceback" not in r.stderr
    assert "annotations[0], field 'bbox[2] (width)': must be positive" in r.stderr


def test_tolerance_decides_whether_noisy_boxes_touch():
    # docs/importers.md: the shelf photos have 2 px of noise per edge; 4 px of tolerance recovers the contacts.
    infer = pytest.importorskip("parcc.infer").infer
    from parcc.io import load_coco

    exact = load_coco(EXAMPLE_COCO, ImportOptions(fixed=frozenset({"shelf"})))
    noisy_ok = load_coco(EXAMPLE_COCO, ImportOptions(fixed=frozenset({"shelf"}), tolerance=4))
    kinds = lambda r: {l.kind for c in r.spec.clauses for l in c.literals}  # noqa: E731
    # The paper's method: its positive literals show the contacts directly.
    assert kinds(infer(exact, method="paper")) == {"DR"}
    assert "EC" in kinds(infer(noisy_ok, method="paper"))


@pytest.mark.parametrize(
    "mutate, where",
    [
        (lambda d: d.pop("annotations"), "field 'annotations': missing"),
        (lambda d: d.pop("categories"), "field 'categories': missing"),
        (lambda d: d["annotations"][0].__setitem__("bbox", [0, "15", 3, 4]),
         "annotations[0] (id 1), field 'bbox[1] (y)': must be a number, got the string '15'"),
        (lambda d: d["images"][0].__setitem__("width", "100"), "images[0], field 'width': must be a number"),
    ],
)
def test_coco_that_is_not_quite_coco_is_refused(tmp_path, capsys, mutate, where):
    """A file without boxes or names was read as empty scenes, and numbers written as strings were read as
    numbers: JSON tells the two apart, and such a file is seldom what was meant."""
    data = coco()
    mutate(data)
    code, _, err = run(["import", "--from", "coco", write(tmp_path, "bad.json", data), "-o", tmp_path / "o.json"],
                       capsys)
    assert code == 2 and where in err
    assert not (tmp_path / "o.json").exists()


@pytest.mark.parametrize("option", ["--only", "--fixed"])
def test_a_class_named_in_only_or_fixed_that_no_object_has_is_refused(tmp_path, capsys, option):
    src = write(tmp_path, "c.json", coco())
    code, _, err = run(["import", "--from", "coco", src, option, "Cup", "-o", tmp_path / "o.json"], capsys)
    assert code == 2 and f"{option}: no object read has the class 'Cup'" in err and "are cup, dining_table, mug" in err
    code, _, _ = run(["import", "--from", "coco", src, option, "cup", "-o", tmp_path / "o.json"], capsys)
    assert code == 0


@pytest.mark.parametrize("to, extra", [("yolo", []), ("parquet", ["--shard-size", "1"])])
def test_export_into_a_folder_that_holds_earlier_exports_is_refused(tmp_path, capsys, to, extra):
    """Old label files or shards left beside the new ones were read back with them, as scenes never exported."""
    pytest.importorskip("pyarrow") if to == "parquet" else None
    three = write(tmp_path, "three.json", {"scenes": [
        {"space": {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10},
         "objects": [{"id": "a", "class": "A", "x": k + 1, "y": 5, "width": 1, "height": 1}]} for k in range(3)]})
    out = tmp_path / "out"
    assert run(["export", "--to", to, three, *extra, "-o", out], capsys)[0] == 0
    before = sorted(p.name for p in out.iterdir())
    code, _, err = run(["export", "--to", to, three, *extra, "-o", out], capsys)
    assert code == 2 and "export into a new or empty folder" in err
    assert sorted(p.name for p in out.iterdir()) == before
