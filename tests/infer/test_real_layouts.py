"""Inference on real layouts (issue #18): PubLayNet pages, --classes, --support, messages of `parcc infer`."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from parcc import Box, Scene, Space
from parcc.check import check
from parcc.errors import UsageError
from parcc.infer import infer
from parcc.io import coco_to_scenes
from parcc.io.contact import prepare_scenes
from parcc.logic.ast import Clause, Literal
from parcc.logic.printer import to_text
from parcc.scene import dump_scenes

REPO = Path(__file__).resolve().parents[2]
PUBLAYNET = REPO / "examples" / "publaynet" / "samples.json"
CAPTIONS = {"EC_N(figure, text)", "EC_S(table, text)"}


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    scenes = coco_to_scenes(json.loads(PUBLAYNET.read_text()))
    path = tmp_path_factory.mktemp("pub") / "pages.json"
    dump_scenes(scenes, path)
    return scenes, path


def test_paper_method_with_auto_tolerance_learns_the_caption_rules(pages):
    scenes, _ = pages
    demos, est = prepare_scenes(scenes, tolerance="auto")
    r = infer(demos, method="paper", progress=False)
    assert CAPTIONS <= {to_text(c) for c in r.spec.clauses}, est.describe() if est else ""


def test_bayes_method_with_auto_tolerance_learns_the_caption_rules(pages):
    # Packed pages: q₀'s places keep off the fixed objects only, so a figure that cannot move
    # on its page still tells that figures rest on text (a caption) by chance rarely.
    scenes, _ = pages
    demos, est = prepare_scenes(scenes, tolerance="auto")
    r = infer(demos, method="bayes", progress=False, minimal=False)
    learned = {to_text(c) for c in r.spec.clauses}
    assert CAPTIONS <= learned, est.describe() if est else ""
    assert "EC_N(title, text) | EC_N(title, title)" in learned      # README rule 4: 33 of 34 titles


def test_default_method_learns_the_caption_rules_from_the_imported_pages(tmp_path, run_cli):
    # Issue 18's "done when", as a user runs it: import with the tolerance found, then infer.
    pages = tmp_path / "pages.json"
    code, out, err = run_cli("import", "--from", "coco", str(PUBLAYNET), "--tolerance", "auto", "-o", str(pages))
    assert code == 0, err
    assert "tolerance auto" in err
    code, out, err = run_cli("infer", str(pages))
    assert code == 0, err
    spec = out.splitlines()[: out.splitlines().index("")]
    assert CAPTIONS <= set(spec), out


def test_conditional_method_runs_on_pages_of_different_sizes_without_the_planners_advice(pages, run_cli):
    # 2-decimal pixel boxes on five page sizes: no planning grid fits; inference says so in its own words.
    _, path = pages
    code, out, err = run_cli("infer", str(path), "--method", "conditional", "--tolerance", "12")
    assert code == 0, err
    assert "--resolution" not in err and "--resolution" not in out
    assert "judged against uniform scattering only" in err
    assert "EC_N(figure, text)" in out.splitlines()[: out.splitlines().index("")]


def test_the_planners_grid_error_never_reaches_infer(tmp_path, run_cli):
    # Real-like data, small: pages of two sizes, boxes with 2 decimals, a caption under each figure.
    scenes = []
    for k, (w, h) in enumerate([(596.0, 794.0), (612.0, 792.0)] * 3):
        fy = 500.13 + 7.31 * k
        scenes.append(Scene(Space(0, 0, w, h), (
            Box("f", "figure", 300.37, fy, 250.11, 180.07),
            Box("c", "text", 300.37, fy - 90.035 - 15.03 - 2.0, 250.11, 30.06),
        ), 3.0))
    path = tmp_path / "d.json"
    dump_scenes(scenes, path)
    for method in ("bayes", "conditional"):
        code, out, err = run_cli("infer", str(path), "--method", method)
        assert code == 0, err
        assert "resolution" not in err


def test_classes_restrict_the_search_and_unknown_names_are_refused(pages, run_cli):
    scenes, path = pages
    demos, _ = prepare_scenes(scenes, tolerance=12.0)
    r = infer(demos, method="paper", classes=["figure", "text"], progress=False)
    assert r.spec.clauses and all(set(c.classes) <= {"figure", "text"} for c in r.spec.clauses)
    with pytest.raises(UsageError, match="figur.*the classes are figure, list, table, text, title"):
        infer(demos, classes=["figur", "text"])
    code, _, err = run_cli("infer", str(path), "--method", "paper", "--classes", "figure,tabel")
    assert code == 2 and "tabel" in err
    code, _, err = run_cli("infer", str(path), "--classes", ",")
    assert code == 2 and "--classes names no class" in err


def test_support_reports_rules_with_exceptions_and_who_breaks_them(pages, run_cli):
    scenes, path = pages
    demos, _ = prepare_scenes(scenes, tolerance=12.0)
    full = infer(demos, method="paper", progress=False)
    some = infer(demos, method="paper", support=0.95, progress=False)
    assert {c for c in full.spec.clauses} <= set(some.spec.clauses)
    extra = [s for s in some.clauses if s.scene_share is not None]
    assert extra
    for s in extra:
        assert 0.95 <= s.scene_share < 1 and s.broken_in
        # the named demonstrations really break it, the others hold it
        res = check(s.clause, demos)
        broken = {sc.index for sc in res.scenes if not sc.holds}
        assert broken == {i for i, _ in s.broken_in}
    code, out, _ = run_cli("infer", str(path), "--method", "paper", "--tolerance", "12", "--support", "0.95",
                           "--format", "json")
    d = json.loads(out)
    rows = [c for c in d["clauses"] if "scene_support" in c]
    assert rows and all(r["broken_in"] and r["broken_in"][0]["name"].endswith(".jpg") for r in rows)
    code, out, _ = run_cli("infer", str(path), "--method", "paper", "--tolerance", "12", "--support", "0.95")
    assert "broken in #" in out and "--support" in out
    with pytest.raises(UsageError, match="bayes and paper"):
        infer(demos, method="conditional", support=0.9)
    code, _, err = run_cli("infer", str(path), "--support", "1.5")
    assert code == 2 and "(0, 1]" in err


def _patched(n: int = 30) -> list[Scene]:
    """Every A north of every B, but in scenes 0-2, where the A is under the B and, there alone, west of the C."""
    out = []
    for k in range(n):
        a_y, a_x = (2.0, 2.0 + k / 2) if k < 3 else (8.0, 6.0 + k % 3)
        objs = (Box("b", "B", 5.0, 5.0, 2.0, 2.0), Box("a", "A", a_x, a_y, 2.0, 2.0),
                Box("c", "C", 5.0 if k < 3 else 1.5, 8.5 - k % 2, 1.0, 1.0))
        out.append(Scene(Space(0, 0, 10, 10), objs, meta={"file_name": f"s{k}.png"}))
    return out


def test_bayes_support_cuts_a_literal_that_only_covers_exceptions():
    demos = _patched()
    exact = infer(demos, method="bayes", progress=False, minimal=False)
    north = Literal("DR", "N", "A", "B")
    # exact covers only: "north of every B" comes with a literal that covers scenes 0-2
    assert any(north in c.literals and len(c) > 1 for c in exact.spec.clauses)
    assert Clause((north,)) not in exact.spec.clauses
    r = infer(demos, method="bayes", support=0.9, progress=False, minimal=False)
    learned = {to_text(c): s for c, s in zip(r.spec.clauses, r.clauses, strict=True)}
    assert "DR_N(A, B)" in learned and not any(north in c.literals and len(c) > 1 for c in r.spec.clauses)
    row = learned["DR_N(A, B)"]
    assert row.scene_share == pytest.approx(0.9) and row.broken_in == ((0, "s0.png"), (1, "s1.png"), (2, "s2.png"))
    assert r.settings.support == 0.9 and r.settings.noise == pytest.approx(0.1)


def test_bayes_support_on_pages_keeps_only_literals_that_more_than_the_exceptions_need(pages, run_cli):
    scenes, path = pages
    demos, _ = prepare_scenes(scenes, tolerance="auto")
    r = infer(demos, method="bayes", support=0.9, progress=False, minimal=False)
    assert CAPTIONS <= {to_text(c) for c in r.spec.clauses}
    for s in r.clauses:
        res = check(s.clause, demos)
        broken = {sc.index for sc in res.scenes if not sc.holds}
        assert broken == {i for i, _ in s.broken_in}            # the named demonstrations, and only they
        with_class = [i for i, d in enumerate(demos) if any(o.cls == s.clause.literals[0].related for o in d.objects)]
        for lit in s.clause.literals if len(s.clause) > 1 else ():
            part = Clause(tuple(x for x in s.clause.literals if x != lit))
            held = sum(1 for sc in check(part, demos).scenes if sc.holds and sc.index in with_class)
            assert held / len(with_class) < 0.9, (to_text(s.clause), to_text(lit))
    code, out, err = run_cli("infer", str(path), "--tolerance", "auto", "--support", "0.9")
    assert code == 0, err
    assert "broken in #" in out and "audit the demonstrations named" in out


def test_a_large_corpus_allows_exceptions_by_default_and_says_so(pages, bench_dir):
    scenes, _ = pages
    demos, _ = prepare_scenes(scenes, tolerance="auto")
    r = infer(demos, progress=False, minimal=False)
    assert r.settings.support == 0.95 and r.settings.noise == pytest.approx(0.05)
    note = [n for n in r.settings.notes if "--support 0.95, the default here" in n]
    assert note and note[0].startswith("20 demonstrations have a text")
    exact = infer(demos, support=1.0, progress=False, minimal=False)
    assert exact.settings.support == 1.0 and not [n for n in exact.settings.notes if "--support" in n]
    assert infer(demos, method="paper", progress=False).settings.support == 1.0     # the paper's, exactly
    from parcc import load_scenes
    fruit = load_scenes(bench_dir / "fruit" / "demos.json")
    small = infer(fruit, progress=False, minimal=False)
    assert small.settings.support == 1.0 and not [n for n in small.settings.notes if "--support" in n]  # 8 demos
