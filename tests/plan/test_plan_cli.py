"""parcc plan / parcc place: outputs and exit codes (0 found, 1 infeasible or unknown, 2 bad input)."""

from __future__ import annotations

import json

import pytest

from parcc import holds, load_scenes, parse
from parcc.cli import main

from .helpers import inventory

SPEC = "EC_N(O, O) | EC_S(O, O)\nDR_E(C, O)\n"


@pytest.fixture
def files(tmp_path):
    (tmp_path / "s.spec").write_text(SPEC)
    (tmp_path / "bad.spec").write_text("DR_N(O, C)\nDR_S(O, C)\n")
    (tmp_path / "inv.json").write_text(json.dumps(inventory(objects=[
        {"class": "O", "width": 1, "height": 1, "count": 3}, {"class": "C", "width": 2, "height": 1, "count": 2}])))
    (tmp_path / "scene.json").write_text(json.dumps(inventory(objects=[
        {"id": "o1", "class": "O", "x": 2.5, "y": 0.5, "width": 1, "height": 1}])))
    return tmp_path


def test_plan_writes_a_scenes_file(files, capsys):
    out = files / "out.json"
    assert main(["plan", str(files / "s.spec"), "--objects", str(files / "inv.json"), "--count", "2",
                 "--seed", "4", "-o", str(out)]) == 0
    scenes = load_scenes(out)
    assert len(scenes) == 2 and all(holds(parse(SPEC), s) for s in scenes)
    assert "feasible" in capsys.readouterr().err
    # The file is a scenes file that check accepts.
    assert main(["check", str(files / "s.spec"), str(out)]) == 0


def test_plan_warns_of_rules_about_classes_the_inventory_lacks(files, capsys):
    (files / "other.spec").write_text(SPEC + "DR_N(Apple, O)\n")
    assert main(["plan", str(files / "other.spec"), "--objects", str(files / "inv.json"), "--format", "json"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["absent_classes"] == ["Apple"]
    assert "warning: the specification names Apple, of which the inventory has no object (a misspelt" in out.err
    assert main(["plan", str(files / "s.spec"), "--objects", str(files / "inv.json"), "--format", "json"]) == 0
    out = capsys.readouterr()
    assert "absent_classes" not in json.loads(out.out) and "warning" not in out.err


def test_plan_json_format_and_stdout(files, capsys):
    assert main(["plan", str(files / "s.spec"), "--objects", str(files / "inv.json"), "--format", "json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["status"] == "feasible" and d["ok"] and len(d["scenes"]) == 1


def test_plan_infeasible_exits_1_with_the_core(files, capsys):
    assert main(["plan", str(files / "bad.spec"), "--objects", str(files / "inv.json"), "--format", "json"]) == 1
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert d["status"] == "infeasible" and sorted(d["core"]) == ["DR_N(O, C)", "DR_S(O, C)"]
    assert "infeasible" in cap.err and "DR_N(O, C)" in cap.err


def test_plan_soft(files, capsys):
    assert main(["plan", str(files / "bad.spec"), "--objects", str(files / "inv.json"), "--soft",
                 "--format", "json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["satisfied"] == 3 and d["instances"] == 6 and d["violated"]


@pytest.mark.parametrize("extra,needle", [
    (["--count", "0"], "count"),
    (["--time-limit", "-1"], "time limit"),
    (["--resolution", "0.3"], "does not divide"),
])
def test_plan_bad_options_exit_2(files, capsys, extra, needle):
    assert main(["plan", str(files / "s.spec"), "--objects", str(files / "inv.json"), *extra]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err


def test_plan_bad_inventory_exit_2(files, capsys):
    (files / "x.json").write_text('{"space": {"xmin": 0, "ymin": 0, "xmax": 5, "ymax": 5}, '
                                  '"objects": [{"class": "A", "width": 1, "count": 2}]}')
    assert main(["plan", str(files / "s.spec"), "--objects", str(files / "x.json")]) == 2
    err = capsys.readouterr().err
    assert "x.json" in err and "height" in err


def test_place(files, capsys):
    args = ["place", str(files / "s.spec"), "--scene", str(files / "scene.json"), "--object", "O:1x1"]
    assert main(args + ["-o", str(files / "p.json")]) == 0
    (s,) = load_scenes(files / "p.json")
    assert s.objects[0].x == 2.5 and len(s.objects) == 2 and holds(parse(SPEC), s)
    # A C alone breaks the stacking rule for o1; with an O still to come it can be completed.
    assert main(["place", str(files / "s.spec"), "--scene", str(files / "scene.json"), "--object", "C:2x1"]) == 1
    assert "cannot place" in capsys.readouterr().err
    assert main(["place", str(files / "s.spec"), "--scene", str(files / "scene.json"), "--object", "C:2x1",
                 "--inventory", str(files / "inv.json")]) == 0
    assert main(["place", str(files / "s.spec"), "--scene", str(files / "scene.json"), "--object", "C"]) == 2
