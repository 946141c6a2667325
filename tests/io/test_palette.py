"""Palette files: ``parcc render --palette FILE`` and :func:`parcc.io.palette.load_palette`."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from parcc import Scene
from parcc.cli import main
from parcc.errors import UsageError
from parcc.io import scenes_svg
from parcc.io.palette import COLOUR_NAMES, Palette, hashed_style, load_palette, named_style, palette_from_json

SVG_NS = "{http://www.w3.org/2000/svg}"


def scene(classes: list[str]) -> Scene:
    return Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 20, "ymax": 4}, "objects": [
        {"class": c, "x": 1 + 2 * i, "y": 2, "width": 1, "height": 1} for i, c in enumerate(classes)]})


def fills(svg: str) -> dict[str, str]:
    root = ET.fromstring(svg)
    return {e.get("data-class", ""): e.get("fill", "") for e in root.iter() if e.get("class") == "object"}


def write(tmp_path: Path, data: object, name: str = "palette.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def test_a_palette_file_overrides_colour_and_hatch(tmp_path: Path) -> None:
    p = load_palette(write(tmp_path, {"Apple": "#C62", "Can": {"colour": "grey", "hatch": "dots"},
                                      "R": {"hatch": None}, "Plate": {"color": "#123456"}}))
    assert p.style("Apple").colour == "#cc6622" and p.style("Apple").hatch == hashed_style("Apple").hatch
    assert (p.style("Can").colour, p.style("Can").hatch) == (COLOUR_NAMES["grey"][0], "dots")
    assert p.style("R").colour == "#d62728" and p.style("R").hatch is None
    assert p.style("Plate").colour == "#123456"
    assert p.style("Bowl") == Palette().style("Bowl")  # classes it does not name keep the rule


def test_named_colours_ignore_case_and_other_names_are_not_colours() -> None:
    assert named_style("RED") == named_style("r") == named_style("Red")
    assert named_style("White") is None and named_style("W") is None and named_style("Apple") is None


def test_render_cli_takes_a_palette(tmp_path: Path) -> None:
    scenes = tmp_path / "s.json"
    scenes.write_text(json.dumps(scene(["Apple", "R"]).to_dict()), encoding="utf-8")
    pal = write(tmp_path, {"Apple": {"colour": "#000000", "hatch": "grid"}})
    out = tmp_path / "s.svg"
    assert main(["render", str(scenes), "-o", str(out), "--palette", str(pal)]) == 0
    f = fills(out.read_text(encoding="utf-8"))
    assert f["Apple"] == "url(#hatch-grid-000000)"
    assert f["R"] == "url(#hatch-horizontal-d62728)"
    assert fills(scenes_svg([scene(["Apple"])], palette=load_palette(pal)))["Apple"] == f["Apple"]


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"Apple": {"colour": "#12345"}}, "class 'Apple', field 'colour': must be '#rrggbb'"),
        ({"Apple": {"colour": "mauve"}}, "class 'Apple', field 'colour'"),
        ({"Apple": 3}, "class 'Apple': must be a colour or an object"),
        ({"Can": {"hatch": "zigzag"}}, "class 'Can', field 'hatch': must be one of horizontal"),
        ({"Can": {"colour": "red", "shade": 1}}, "class 'Can', field 'shade': unknown field"),
        ({"Can": {"colour": "red", "color": "blue"}}, "class 'Can', field 'color'"),
        (["Apple"], "a palette is a JSON object"),
    ],
)
def test_a_bad_palette_file_is_located_and_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                   data: object, message: str) -> None:
    pal = write(tmp_path, data)
    with pytest.raises(UsageError, match="^" + str(pal).replace("\\", "\\\\")):
        palette_from_json(data, str(pal))
    scenes = tmp_path / "s.json"
    scenes.write_text(json.dumps(scene(["Apple"]).to_dict()), encoding="utf-8")
    assert main(["render", str(scenes), "-o", str(tmp_path / "x.svg"), "--palette", str(pal)]) == 2
    err = capsys.readouterr().err
    assert f"{pal}: {message}" in err and err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "x.svg").exists()


def test_unreadable_or_broken_palette_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    broken = tmp_path / "broken.json"
    broken.write_text('{"Apple": "#fff",\n}', encoding="utf-8")
    with pytest.raises(UsageError, match=r"broken.json: line 2, column 1: not valid JSON"):
        load_palette(broken)
    with pytest.raises(UsageError, match=r"missing.json: cannot read the palette file"):
        load_palette(tmp_path / "missing.json")
