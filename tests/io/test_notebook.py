"""Notebook display: Scene and Spec show pictures and tables through hooks that parcc.io sets."""

from __future__ import annotations

import subprocess
import sys

import pytest

import parcc
from parcc import Scene, parse
from parcc.io.notebook import spec_html
from parcc.io.render import scene_svg
from parcc.logic.ast import Spec


def test_import_parcc_sets_the_hooks() -> None:
    assert Scene.notebook_svg is scene_svg
    assert Spec.notebook_html is spec_html


def test_spec_shows_a_table_of_clauses_and_their_english() -> None:
    html = parse("DR_N(A, B)\nEC_S(A, B) | EC_N(A, B)")._repr_html_()
    assert html is not None
    assert html.startswith("<table><tr><th>clause</th><th>meaning</th></tr>")
    assert html.count("<tr>") == 3 and "<code>DR_N(A, B)</code>" in html
    assert parcc.describe(parse("DR_N(A, B)")) in html


def test_without_a_hook_notebooks_fall_back_to_the_plain_repr(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(Scene, "notebook_svg", None)
    monkeypatch.setattr(Spec, "notebook_html", None)
    s = Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 4, "ymax": 4}, "objects": []})
    assert s._repr_svg_() is None
    assert parse("DR_N(A, B)")._repr_html_() is None


def test_scene_and_logic_load_without_io_when_imported_alone() -> None:
    # The layers hold at run time too: a scene or a formula module never pulls in the drawing code by itself.
    code = (
        "import sys, importlib.util, types\n"
        "sys.modules['parcc'] = types.ModuleType('parcc'); sys.modules['parcc'].__path__ = [sys.argv[1]]\n"
        "import parcc.scene, parcc.logic, parcc.check\n"
        "print(sorted(m for m in sys.modules if m.startswith('parcc.io')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code, parcc.__path__[0]], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
