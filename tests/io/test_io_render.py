"""Pictures: SVG structure, styles, the y flip, explanations, PNG sizes."""

from __future__ import annotations

import os
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from parcc import Scene, load_scenes, parse
from parcc.cli import main
from parcc.io import Palette, SceneList, picture_size, scene_svg, scenes_png, scenes_svg
from parcc.io.palette import FIXED_STYLE, PAPER_STYLES, hashed_style
from parcc.testing import scenes as scene_strategy

REPO = Path(__file__).resolve().parents[2]
FRUIT = REPO / "examples" / "fruit"
SVG_NS = "{http://www.w3.org/2000/svg}"


def scene(objects, space=(0, 0, 10, 10)):
    edges = dict(zip(("xmin", "ymin", "xmax", "ymax"), space, strict=True))
    return Scene.from_dict({"space": edges, "objects": objects})


def elements(svg: str):
    root = ET.fromstring(svg)  # the SVG must be well-formed XML
    assert root.tag == SVG_NS + "svg"
    return root, list(root.iter())


def class_counts(svg: str) -> Counter:
    _, els = elements(svg)
    c = Counter()
    for e in els:
        for token in e.get("class", "").split():
            c[token] += 1
    return c


EXPLAIN = scene([
    {"id": "a1", "class": "A", "x": 2, "y": 8, "width": 2, "height": 2},
    {"id": "a2", "class": "A", "x": 8, "y": 2, "width": 2, "height": 2},
    {"id": "b1", "class": "B", "x": 5, "y": 5, "width": 2, "height": 2},
    {"id": "w", "class": "Wall", "x": 5, "y": 0.5, "width": 10, "height": 1, "fixed": True},
])
GOOD = scene([
    {"id": "a1", "class": "A", "x": 2, "y": 8, "width": 2, "height": 2},
    {"id": "b1", "class": "B", "x": 5, "y": 6, "width": 2, "height": 2},
])


def test_golden_structure_of_a_grid_with_explanations():
    spec = parse("DR_N(A, B)\nDR_W(A, B)\nEC_N(B, A)")
    svg = scenes_svg([EXPLAIN, GOOD], explain=spec, ids=True)
    counts = class_counts(svg)
    assert counts["scene"] == 2
    assert counts["object"] == 6 and counts["fixed"] == 1
    assert counts["space"] == 2
    assert counts["title"] == 2
    assert counts["id"] == 6
    # EXPLAIN breaks all three clauses: a2 breaks the first two, b1 the third; GOOD holds except EC_N.
    assert counts["violation"] == 2 + 1
    assert counts["clause"] == 3 + 1
    assert counts["holds"] == 0
    assert counts["legend"] == 1 and counts["legend-entry"] == 3  # A, B, fixed
    root, els = elements(svg)
    titles = [e.text for e in els if e.get("class") == "title"]
    assert titles == ["scene 0", "scene 1"]
    highlighted = sorted(e.get("data-id") for e in els if e.get("class") == "violation")
    assert highlighted == ["a2", "b1", "b1"]
    clauses = [e.itertext() for e in els if e.get("class") == "clause"]
    assert any("DR_N(A, B)" in "".join(t) for t in clauses)


def test_a_scene_that_holds_says_so():
    counts = class_counts(scenes_svg([GOOD], explain="DR_N(A, B)"))
    assert counts["holds"] == 1 and counts["violation"] == 0 and counts["clause"] == 0


def test_y_is_flipped_and_boxes_are_scaled():
    svg = scene_svg(scene([
        {"id": "top", "class": "A", "x": 5, "y": 9, "width": 2, "height": 2},
        {"id": "bottom", "class": "A", "x": 5, "y": 1, "width": 4, "height": 2},
    ]), legend=False, size=100)
    _, els = elements(svg)
    rect = {e.get("data-id"): e for e in els if e.get("class") == "object"}
    # 100 px for 10 units: the top object's top edge (y = 10) is the drawing's top edge.
    space = next(e for e in els if e.get("class") == "space")
    assert float(rect["top"].get("y")) == pytest.approx(float(space.get("y")))
    assert float(rect["bottom"].get("y")) == pytest.approx(float(space.get("y")) + 80)
    assert float(rect["bottom"].get("width")) == pytest.approx(40)


def fills(svg: str) -> dict[str, str]:
    _, els = elements(svg)
    return {e.get("data-class"): e.get("fill") for e in els if "object" in e.get("class", "").split()}


def test_classes_named_for_colours_get_them_and_the_papers_hatches():
    svg = scene_svg(scene([{"class": c, "x": 1 + 2 * i, "y": 5, "width": 1, "height": 1}
                           for i, c in enumerate(["R", "G", "B", "red", "Orange"])]))
    fill = fills(svg)
    assert fill["R"] == fill["red"] == "url(#hatch-horizontal-d62728)"
    assert fill["G"] == "url(#hatch-vertical-2ca02c)"
    assert fill["B"] == "url(#hatch-diagonal-1f77b4)"
    assert fill["Orange"].endswith("-ff7f0e)")


def test_fruit_picture_styles():
    svg = scene_svg(load_scenes(FRUIT / "demos.json")[0])
    fill = fills(svg)
    assert fill["Apple"] == "url(#hatch-{}-{})".format(hashed_style("Apple").hatch, hashed_style("Apple").colour[1:])
    assert fill["WallS"] == FIXED_STYLE.fill
    _, els = elements(svg)
    ids = {e.get("id") for e in els if e.tag == SVG_NS + "pattern"}
    assert ids == {fill[c][5:-1] for c in ("Apple", "Can", "Orange")}


def test_a_class_keeps_its_style_whatever_is_drawn_with_it():
    # Issue #15: the same class was red in one picture and blue in another, by the classes beside it.
    few = scene([{"class": c, "x": 1 + 2 * i, "y": 5, "width": 1, "height": 1} for i, c in enumerate(["Plate", "Cup"])])
    many = scene([{"class": c, "x": 1 + 2 * i, "y": 5, "width": 1, "height": 1}
                  for i, c in enumerate(["A", "Apple", "Bowl", "Cup", "Plate"])])
    f1, f2 = fills(scenes_svg([few])), fills(scenes_svg([many, few]))
    assert f1["Plate"] == f2["Plate"] and f1["Cup"] == f2["Cup"]
    assert Palette().style("Plate") == hashed_style("Plate")
    assert Palette().style("R", fixed=True) == FIXED_STYLE
    # Hashed styles never take the paper's colours.
    assert all(hashed_style(c).colour not in {s.colour for s in PAPER_STYLES} for c in map(str, range(200)))


def test_styles_are_the_same_in_another_run():
    # Not Python's salted hash(): a fresh interpreter with another hash seed picks the same styles.
    code = "from parcc.io.palette import Palette; p = Palette(); print([p.style(c) for c in ('Plate', 'Cup', 'Y')])"
    runs = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                           env={**os.environ, "PYTHONHASHSEED": seed}).stdout for seed in ("1", "2")}
    assert len(runs) == 1
    assert str(Palette().style("Plate")) in runs.pop()


def test_legend_can_be_left_out_and_sizes_follow_the_formula():
    s = load_scenes(FRUIT / "demos.json")[0]
    with_legend = scene_svg(s)
    without = scene_svg(s, legend=False)
    assert class_counts(without)["legend"] == 0
    r1, _ = elements(with_legend)
    r2, _ = elements(without)
    # 240 + 2·12 wide; 12 + 240 + 12 high, plus a legend of 4 entries in 2 rows: 12 + 2·20.
    assert (r1.get("width"), r1.get("height")) == ("264", str(264 + 52))
    assert (r2.get("width"), r2.get("height")) == ("264", "264")


def png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.mark.parametrize(
    "n, opts, size",
    [
        (1, {}, (264, 336)),                               # one row of legend per two entries
        (1, {"legend": False, "size": 100}, (124, 144)),   # 100 + 24; 12 + 20 + 100 + 12
        (8, {"columns": 4}, (1056, 600)),                  # 2 rows of 284, legend 12 + 20
        (3, {"columns": 2, "explain": "DR_N(Apple, WallS)"}, (528, 2 * 348 + 32)),
    ],
)
def test_png_dimensions(n, opts, size):
    scenes = load_scenes(FRUIT / "demos.json")[:n]
    data = scenes_png(scenes, **opts)
    assert png_size(data) == size
    svg_root, _ = elements(scenes_svg(scenes, **opts))
    assert (int(svg_root.get("width")), int(svg_root.get("height"))) == size


def test_picture_size_rejects_nothing_to_draw():
    from parcc.errors import UsageError

    with pytest.raises(UsageError):
        picture_size(0)
    with pytest.raises(UsageError):
        scenes_svg([])


def test_notebook_displays():
    s = load_scenes(FRUIT / "demos.json")
    assert class_counts(s[0]._repr_svg_())["object"] == len(s[0].objects)
    grid = SceneList(s[:3])
    assert class_counts(grid._repr_svg_())["scene"] == 3
    assert grid._repr_html_().startswith('<figure class="parcc-scenes"><svg')
    assert SceneList()._repr_svg_() is None


def test_inventory_objects_without_positions_are_skipped():
    inv = Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 9, "ymax": 9}, "objects": [
        {"id": "w", "class": "W", "x": 4, "y": 0.5, "width": 9, "height": 1, "fixed": True},
        {"id": "a", "class": "A", "width": 2, "height": 2}]}, require_positions=False)
    assert class_counts(scene_svg(inv))["object"] == 1


def test_render_cli(tmp_path, capsys):
    demos = FRUIT / "demos.json"
    assert main(["render", str(demos), "-o", str(tmp_path / "d.svg"), "--ids", "--columns", "2",
                 "--explain", str(FRUIT / "gt.spec")]) == 0
    counts = class_counts((tmp_path / "d.svg").read_text())
    assert counts["scene"] == 8 and counts["holds"] == 8 and counts["violation"] == 0
    assert main(["render", str(FRUIT / "nonspec.json"), "-o", str(tmp_path / "n.png"), "--no-legend",
                 "--columns", "10", "--size", "50"]) == 0
    assert png_size((tmp_path / "n.png").read_bytes()) == (10 * 74, 10 * (12 + 20 + 50 + 12))
    assert main(["render", str(demos), "-o", "-"]) == 0
    assert capsys.readouterr().out.startswith("<svg")


@pytest.mark.parametrize(
    "extra, message",
    [
        (["-o", "x.gif"], "use a name ending in .svg or .png"),
        (["-o", "x.svg", "--explain", "nope.spec"], "nope.spec"),
        (["-o", "x.svg", "--columns", "0"], "--columns"),
    ],
)
def test_render_cli_errors(tmp_path, capsys, monkeypatch, extra, message):
    monkeypatch.chdir(tmp_path)
    assert main(["render", str(FRUIT / "demos.json"), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_render_explains_only_scenes_whose_objects_all_have_positions(tmp_path, capsys):
    """An object without x was read as NaN: the picture judged it (DR_E and DR_W both broken) without drawing it."""
    inv = tmp_path / "inv.json"
    inv.write_text('{"space": {"xmin": 0, "ymin": 0, "xmax": 9, "ymax": 9}, "objects": ['
                   '{"id": "a", "class": "A", "x": 2, "y": 2, "width": 2, "height": 2},'
                   '{"id": "b", "class": "B", "y": 5, "width": 2, "height": 2}]}')
    spec = tmp_path / "s.spec"
    spec.write_text("DR_E(A, B)\n")
    assert main(["render", str(inv), "-o", str(tmp_path / "x.svg"), "--explain", str(spec)]) == 2
    err = capsys.readouterr().err
    assert "object 'b', field 'x': missing" in err and not (tmp_path / "x.svg").exists()
    assert main(["render", str(inv), "-o", str(tmp_path / "x.svg")]) == 0     # drawn, as an inventory


def test_render_cli_bad_spec_is_located(tmp_path, capsys):
    bad = tmp_path / "bad.spec"
    bad.write_text("DR_N(A, B)\nDR_Q(A, B)\n")
    assert main(["render", str(FRUIT / "demos.json"), "-o", str(tmp_path / "x.svg"), "--explain", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:2:" in err and err.count("\n") == 1


def test_every_hatch_draws_in_both_backends():
    from parcc.io.palette import HATCHES

    # Enough classes that the hash reaches every hatch pattern.
    names = [f"K{i}" for i in range(40)]
    assert {hashed_style(n).hatch for n in names} == set(HATCHES)
    objs = [{"id": n, "class": n, "x": 1 + (i % 8) * 2.5, "y": 1 + (i // 8) * 2.5, "width": 2, "height": 2}
            for i, n in enumerate(names)]
    s = scene(objs, space=(0, 0, 20, 13))
    svg = scene_svg(s, legend=False)
    _, els = elements(svg)
    patterns = {e.get("id") for e in els if e.tag == SVG_NS + "pattern"}
    used = {e.get("fill")[5:-1] for e in els if e.get("class") == "object"}
    assert used == patterns  # every fill refers to a defined pattern, and no pattern is unused
    assert png_size(scenes_png([s], legend=False)) == (264, 12 + 20 + 240 + 12)


@settings(max_examples=25)
@given(st.lists(scene_strategy(), min_size=1, max_size=5), st.text(min_size=1, max_size=8).filter(str.strip))
def test_svg_is_well_formed_and_counts_objects(scenes, odd):
    # Class names and ids may hold any text (only formulas restrict them): escape everything.
    scenes = [s.with_objects(replace(o, id=f"{odd}{o.id}", cls=o.cls + odd) for o in s.objects) for s in scenes]
    counts = class_counts(scenes_svg(scenes, ids=True))
    assert counts["scene"] == len(scenes)
    assert counts["object"] == counts["id"] == sum(len(s.objects) for s in scenes)
    assert counts["fixed"] == sum(o.fixed for s in scenes for o in s.objects)


def test_png_draws_odd_names_as_plain_text():
    s = scene([{"id": "$x^{", "class": "cost $5", "x": 5, "y": 5, "width": 4, "height": 2},
               {"id": "b\x08", "class": "_{y}", "x": 5, "y": 2, "width": 4, "height": 2}])
    assert png_size(scenes_png([s], ids=True)) == (264, 336 - 20)


def test_png_of_names_the_font_lacks_warns_nothing(recwarn):
    s = scene([{"id": "碗", "class": "碗", "x": 5, "y": 5, "width": 4, "height": 2}])
    scenes_png([s], ids=True)
    assert not [w for w in recwarn if "Glyph" in str(w.message)]
