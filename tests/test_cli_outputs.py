"""What using the commands in a terminal found (session 21), each reproduced first: an output that names an
input, ``-o -``, names that do not print, the place command's messages, and render's labels.

Each test failed on the code before it: ``place -o SPEC`` turned the specification into scene JSON, ``-o -``
wrote a file named ``-``, a kept object breaking a clause got "a finer --resolution may find one" at every
step, ``--object Apple:1e400x2`` was an internal error, every orange was labelled "Oran…", and a class with
a newline printed a fake line of ``validate``'s output."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from parcc import Box, Scene, Space, load_scenes
from parcc.cli import main

REPO = Path(__file__).resolve().parents[1]


def _cli(capsys, *args) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def box(tmp_path):
    """A box with three cans east of two oranges, and a specification about them."""
    walls = [Box("wallS", "WallS", 6, 0.5, 12, 1, fixed=True)]
    objs = [Box(f"Orange{i}", "Orange", 2 + 2 * i, 2, 2, 2) for i in range(2)] + \
           [Box(f"Can{i}", "Can", 8 + i, 2, 1, 2) for i in range(3)]
    scene = Scene(Space(0, 0, 12, 12), walls + objs)
    (tmp_path / "scene.json").write_text(json.dumps(scene.to_dict()))
    (tmp_path / "ok.spec").write_text("DR_E(Can, Orange)\nDR_N(Apple, WallS)\n")
    return tmp_path


@pytest.mark.parametrize("which", ["spec", "scene"])
def test_place_refuses_an_output_that_names_an_input(box, capsys, which):
    target = box / ("ok.spec" if which == "spec" else "scene.json")
    before = target.read_bytes()
    code, _, err = _cli(capsys, "place", box / "ok.spec", "--scene", box / "scene.json", "--object", "Apple:1x1",
                        "-o", target)
    assert code == 2 and "-o names the" in err and "nothing was written" in err
    assert target.read_bytes() == before


def test_every_command_with_an_output_refuses_its_own_input(box, capsys):
    spec, scene = box / "ok.spec", box / "scene.json"
    inv = box / "inv.json"
    inv.write_text(scene.read_text())
    cases = [
        ("plan", spec, "--objects", inv, "-o", inv),
        ("render", scene, "-o", scene),     # refused before the suffix is looked at
        ("import", "--from", "csv", scene, "-o", scene),
        ("export", scene, "--to", "csv", "-o", scene),
        ("infer", scene, "-o", scene),
        ("check", spec, scene, "-o", spec),
    ]
    for args in cases:
        before = {p: p.read_bytes() for p in (spec, scene, inv)}
        code, _, err = _cli(capsys, *args)
        assert code == 2 and "-o names the" in err, (args, err)
        assert {p: p.read_bytes() for p in (spec, scene, inv)} == before, args


def test_place_and_plan_write_to_standard_output_for_a_dash(box, capsys):
    code, out, _ = _cli(capsys, "place", box / "ok.spec", "--scene", box / "scene.json", "--object", "Apple:1x1",
                        "-o", "-")
    assert code == 0 and json.loads(out)["scenes"] and not Path("-").exists()


def test_place_names_the_kept_objects_that_already_break_a_rule(box, capsys):
    (box / "v.spec").write_text("DR_W(Can, Orange)\nDR_N(Apple, WallS)\n")
    code, _, err = _cli(capsys, "place", box / "v.spec", "--scene", box / "scene.json", "--object", "Apple:1x1")
    assert code == 1
    assert "the scene's own objects already break DR_W(Can, Orange) (Can0, Can1, Can2)" in err
    assert "--resolution" not in err
    # a rule about the class being placed is still the solver's to judge
    (box / "w.spec").write_text("DR_W(Apple, Orange)\n")
    code, _, err = _cli(capsys, "place", box / "w.spec", "--scene", box / "scene.json", "--object", "Apple:1x1")
    assert code == 0


def test_place_warns_of_classes_that_nothing_has(box, capsys):
    (box / "b.spec").write_text("DR_N(Apple, Banana)\n")
    code, out, err = _cli(capsys, "place", box / "b.spec", "--scene", box / "scene.json", "--object", "Apple:1x1",
                          "--format", "json")
    assert code == 0 and json.loads(out)["absent_classes"] == ["Banana"]
    assert "names Banana, of which the inventory has no object" in err


@pytest.mark.parametrize("args, said", [
    (("--object", "Apple:1e400x2"), "width and height must be positive finite numbers"),
    (("--object", "Apple:1x1", "--resolution", "inf"), "the resolution must be a positive finite number"),
    (("--object", "Big Box:1x1"), "the class 'Big Box' is not a name a specification can hold"),
])
def test_place_refuses_what_it_cannot_use_in_one_line(box, capsys, args, said):
    code, _, err = _cli(capsys, "place", box / "ok.spec", "--scene", box / "scene.json", *args)
    assert code == 2 and said in err and err.count("\n") == 1 and "internal error" not in err


def test_render_labels_keep_what_tells_objects_and_classes_apart():
    from parcc.io.render import _fit

    assert _fit("Orange3", 30, 10, middle=True) == "Ora…3"
    assert _fit("ContainerLargeBlue", 96, 12, middle=True) != _fit("ContainerLargeRed", 96, 12, middle=True)
    assert _fit("Apple", 200, 10, middle=True) == "Apple"
    bench = REPO.parent / "shared" / "data" / "bench" / "fruit" / "demos.json"
    if not bench.exists():
        pytest.skip("the shared benchmark data are not beside the repository")
    from parcc.io.render import scenes_svg

    svg = scenes_svg(load_scenes(bench)[:1], ids=True)
    labels = [t.split(">", 1)[1].split("<", 1)[0] for t in svg.split('class="id"')[1:]]
    oranges = [x for x in labels if x.startswith("Or")]
    assert len(oranges) > 1 and len(set(oranges)) == len(oranges), labels


def test_render_says_what_it_does_not_draw_and_which_classes_nothing_has(box, capsys):
    inv = {"space": {"xmin": 0, "ymin": 0, "xmax": 4, "ymax": 4},
           "objects": [{"id": "a", "class": "A", "width": 1, "height": 1}]}
    (box / "inv.json").write_text(json.dumps(inv))
    code, _, err = _cli(capsys, "render", box / "inv.json", "-o", box / "inv.svg")
    assert code == 0 and "1 object without a position is not drawn" in err
    (box / "b.spec").write_text("DR_N(Banana, WallS)\n")
    code, _, err = _cli(capsys, "render", box / "scene.json", "-o", box / "s.svg", "--explain", box / "b.spec")
    assert code == 0 and "names Banana, of which no scene has an object" in err
    code, _, err = _cli(capsys, "render", box / "scene.json", "-o", box / "s.png", "--size", "20000")
    assert code == 2 and "size must be from 16 to 4000 pixels" in err


def test_names_that_do_not_print_cannot_fake_a_line_of_output(tmp_path):
    objs = [{"id": "x\ny", "class": "A\nscene 1: ok", "x": 1, "y": 1, "width": 1, "height": 1},
            {"id": "z", "class": "Äpfel", "x": 1.2, "y": 1, "width": 1, "height": 1}]
    (tmp_path / "nl.json").write_text(json.dumps({"space": {"xmin": 0, "ymin": 0, "xmax": 4, "ymax": 4},
                                                  "objects": objs}))
    r = subprocess.run([sys.executable, "-m", "parcc", "validate", str(tmp_path / "nl.json")], capture_output=True,
                       env={"PYTHONIOENCODING": "ascii", "PATH": "/usr/bin:/bin"}, timeout=60, cwd=REPO)
    text = r.stdout.decode("ascii")
    assert r.returncode == 1 and "internal error" not in r.stderr.decode()
    assert not any(line.startswith("scene 1") for line in text.splitlines()), text
    assert "'x\\ny' and z" in text and "\\xc4pfel" in text


def test_place_tells_by_area_when_the_objects_cannot_fit(box, capsys):
    """5000 unit boxes in a 12 x 12 space: said at once (the time limit was overrun threefold), in a line
    that names the first and last new ids, not all 5000."""
    from parcc.plan import place

    (scene,) = load_scenes(box / "scene.json")
    res = place("DR_N(Z, WallS)", scene, ["Z:1x1"] * 5000, time_limit=5)
    assert res.status == "infeasible" and res.elapsed < 1.0
    assert "5000 new objects (Z0, Z1, … Z4999)" in res.message and "cover 5000 square units" in res.message
    assert "cannot be satisfied" not in res.message and len(res.message) < 400
