"""The paper's method: exact against expected_paper.json, and fast == plain."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from parcc import Box, Scene, Space, load_scenes
from parcc.errors import InferenceError, UsageError
from parcc.infer import Template, count_candidates, infer, sample_rand_demos
from parcc.logic.printer import to_text

from . import oracle

CASES = ("fruit", "kitting", "stacking")


def _settings(key):
    n, tpl, neg = key.split("-")
    return int(n[1:]), tpl, neg == "neg"


def test_every_expected_entry_exactly(bench_dir):
    checked = 0
    for case in CASES:
        d = bench_dir / case
        demos, null = load_scenes(d / "demos.json"), load_scenes(d / "nonspec.json")
        for key, want in json.loads((d / "expected_paper.json").read_text()).items():
            N, tpl, neg = _settings(key)
            r = infer(demos, method="paper", nonspec=null, max_length=N, template=tpl, negation=neg)
            assert r.candidates == want["candidates"], (case, key)
            assert sorted(to_text(s.clause) for s in r.clauses) == want["clauses"], (case, key)
            checked += 1
    assert checked >= 21


def test_cli_json_matches_expected(bench_dir, run_cli):
    d = bench_dir / "stacking"
    want = json.loads((d / "expected_paper.json").read_text())["N3-paper-pos"]
    code, out, err = run_cli(
        "infer", str(d / "demos.json"), "--method", "paper", "--nonspec", str(d / "nonspec.json"),
        "--max-length", "3", "--template", "paper", "--format", "json",
    )
    assert code == 0, err
    got = json.loads(out)
    assert got["candidates"] == want["candidates"]
    assert sorted(c["clause"] for c in got["clauses"]) == want["clauses"]
    assert got["spec"].splitlines() == sorted(want["clauses"])
    for c in got["clauses"]:
        assert 0 <= c["p"] < 0.05 and (c["f"] is None or 0 <= c["f"] <= 1)


def test_exact_on_bench_matches_oracle(bench_dir):
    d = bench_dir / "kitting"
    demos, null = load_scenes(d / "demos.json"), load_scenes(d / "nonspec.json")
    cands = oracle.algorithm1(demos, "paper", 2, False)
    kept = oracle.algorithm2(demos, null, cands)
    r = infer(demos, method="paper", nonspec=null, max_length=2)
    assert r.candidates == len(cands)
    assert {s.clause for s in r.clauses} == set(kept)
    for s in r.clauses:
        assert math.isclose(s.p, kept[s.clause], rel_tol=1e-9, abs_tol=1e-300)


# ------------------------------------------------------------------------------
# Differential: random small problems, fast == plain.

COORDS = st.integers(min_value=1, max_value=9).map(float)


@st.composite
def small_problem(draw):
    space = Space(0, 0, 10, 10)
    wall = Box("wall", "Wall", 5.0, 0.5, 10.0, 1.0, fixed=True)

    def scene(prefix):
        objs = [wall]
        for cls, lo in (("A", 1), ("B", 0)):
            for i in range(draw(st.integers(lo, 3))):
                objs.append(Box(f"{prefix}{cls}{i}", cls, draw(COORDS), draw(COORDS), 2.0, 2.0))
        return Scene(space, tuple(objs))

    demos = [scene(f"d{k}") for k in range(draw(st.integers(1, 3)))]
    null = [scene(f"r{k}") for k in range(draw(st.integers(1, 4)))]
    # The same class sets on both sides (the inputs' contract).
    want = {c for d in demos for c in d.classes}
    null = [r.with_objects(o for o in r.objects if o.cls in want) for r in null]
    if {c for r in null for c in r.classes} != want:
        null = null + demos
    return demos, null


@settings(max_examples=40)
@given(small_problem(), st.sampled_from(["paper", "strict", "loose", "free"]), st.integers(1, 3), st.booleans())
def test_fast_equals_plain(problem, template, N, negation):
    demos, null = problem
    if template == "free" and (N > 2 or negation):
        N = min(N, 2)
        negation = False
    want_c = oracle.algorithm1(demos, template, N, negation)
    want_k = oracle.algorithm2(demos, null, want_c)
    r = infer(demos, method="paper", nonspec=null, max_length=N, template=template, negation=negation)
    assert r.candidates == len(want_c)
    assert {s.clause for s in r.scored} == set(want_c)
    assert {s.clause for s in r.clauses} == set(want_k)
    for s in r.clauses:
        assert math.isclose(s.p, want_k[s.clause], rel_tol=1e-9, abs_tol=1e-300)


@settings(max_examples=25)
@given(small_problem(), st.integers(1, 3))
def test_inferred_spec_holds_on_every_demonstration(problem, N):
    from parcc import holds

    demos, _ = problem
    r = infer(demos, method="paper", max_length=N, random=20, seed=1)
    for d in demos:
        assert holds(r.spec, d)


# ------------------------------------------------------------------------------
# Random scenes, seeds, counting, guard rails, bad input.


def test_sample_rand_demo_keeps_fixed_and_stays_inside(bench_dir):
    demos = load_scenes(bench_dir / "fruit" / "demos.json")
    rs = sample_rand_demos(demos, 50, seed=3)
    assert len(rs) == 50
    for r in rs:
        assert any(r.objects == d.objects or [o for o in r.objects if o.fixed] == [o for o in d.objects if o.fixed]
                   for d in demos)
        for o in r.objects:
            if not o.fixed:
                assert r.space.xmin <= o.xmin and o.xmax <= r.space.xmax
                assert r.space.ymin <= o.ymin and o.ymax <= r.space.ymax
    assert [s.objects for s in rs] == [s.objects for s in sample_rand_demos(demos, 50, seed=3)]
    assert [s.objects for s in rs] != [s.objects for s in sample_rand_demos(demos, 50, seed=4)]


def test_same_seed_same_result(bench_dir):
    demos = load_scenes(bench_dir / "fruit" / "demos.json")
    a = infer(demos, method="paper", random=60, seed=7).to_dict()
    b = infer(demos, method="paper", random=60, seed=7).to_dict()
    a.pop("seconds"), b.pop("seconds")
    assert a == b


def test_count_is_exact_against_enumeration(bench_dir):
    demos = load_scenes(bench_dir / "stacking" / "demos.json")
    movable, all_classes = oracle.classes(demos)
    for tpl in ("paper", "strict", "loose", "free"):
        for neg in (False, True):
            t = Template.named(tpl, negation=neg)
            want = sum(
                sum(1 for _ in oracle.template_clauses(movable, all_classes, tpl, n, neg)) for n in (1, 2)
            )
            assert count_candidates(demos, t, 2) == want


def test_custom_template_only_walls(bench_dir):
    d = bench_dir / "fruit"
    demos, null = load_scenes(d / "demos.json"), load_scenes(d / "nonspec.json")
    walls = Template.named("paper").where(lambda lit: lit.target.startswith("Wall"))
    r = infer(demos, method="paper", nonspec=null, template=walls)
    assert r.clauses and all(l.target.startswith("Wall") for s in r.clauses for l in s.clause.literals)
    full = infer(demos, method="paper", nonspec=null)
    assert {s.clause for s in r.clauses} == {
        s.clause for s in full.clauses if all(l.target.startswith("Wall") for l in s.clause.literals)
    }


def test_budget_refuses_with_count(bench_dir):
    demos = load_scenes(bench_dir / "fruit" / "demos.json")
    with pytest.raises(InferenceError, match=r"allows 32,809,322 candidate clauses.*--budget"):
        infer(demos, method="paper", template="free", max_length=4)
    with pytest.raises(InferenceError, match="budget of 100"):
        infer(demos, budget=100)


def test_bad_inputs():
    sp = Space(0, 0, 10, 10)
    a = Scene(sp, (Box("a", "A", 5, 5, 1, 1),))
    b = Scene(Space(0, 0, 12, 10), (Box("a", "A", 5, 5, 1, 1),))
    with pytest.raises(InferenceError, match="no demonstrations"):
        infer([])
    # different spaces are allowed (SPEC.md §8): each null scene is drawn in its demonstration's own space
    assert infer([a, b], method="paper").spec is not None
    with pytest.raises(InferenceError, match="at least 1"):
        infer([a], max_length=0)
    other = Scene(sp, (Box("c", "C", 5, 5, 1, 1),))
    with pytest.raises(InferenceError, match="classes"):
        infer([a], method="paper", nonspec=[other])
    with pytest.raises(UsageError, match="unknown template"):
        infer([a], template="nope")
    with pytest.raises(UsageError, match="unknown method"):
        infer([a], method="nope")


def test_cli_bad_input_exit_2(tmp_path, run_cli, bench_dir):
    d = bench_dir / "fruit"
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"space": {"xmin": 0, "ymin": 0, "xmax": 24, "ymax": 24},
                                 "objects": [{"class": "Pear", "x": 5, "y": 5, "width": 1, "height": 1}]}))
    for args, msg in [
        (("infer", str(d / "demos.json"), "--max-length", "0"), "--max-length"),
        (("infer", str(d / "demos.json"), "--method", "paper", "--nonspec", str(other)), "classes"),
        # the default (bayes) reads them as the person's unprompted arrangements: the same classes, too
        (("infer", str(d / "demos.json"), "--nonspec", str(other)), "classes ['Pear'] that no demonstration has"),
        (("infer", str(tmp_path / "missing.json")), "no such file"),
    ]:
        code, out, err = run_cli(*args)
        assert code == 2 and msg in err and "Traceback" not in err
        assert len(err.strip().splitlines()) == 1
    empty = tmp_path / "empty.json"
    empty.write_text("[]")
    code, _, err = run_cli("infer", str(empty))
    assert code == 2 and "no demonstrations" in err


def test_text_table(bench_dir, run_cli):
    d = bench_dir / "fruit"
    code, out, err = run_cli("infer", str(d / "demos.json"), "--method", "paper", "--nonspec", str(d / "nonspec.json"))
    assert code == 0
    lines = out.splitlines()
    assert lines[0] == "DR_E(Apple, WallW)"
    header = next(l for l in lines if l.startswith("clause"))
    for col in ("meaning", "p", "f", "support"):
        assert col in header
    assert "Every Orange is directly north or south of another Orange, touching it" in out
    assert lines[-1].startswith("17 of 17 candidate clauses kept")


def test_random_scenes_are_drawn_in_each_demonstrations_own_space():
    small = Scene(Space(0, 0, 10, 10), (Box("a", "A", 5, 5, 1, 1),))
    wide = Scene(Space(0, 0, 40, 10), (Box("a", "A", 30, 5, 1, 1),))
    for r in sample_rand_demos([small, wide], 200, seed=1):
        o = r.objects[0]
        assert r.space.xmin <= o.xmin and o.xmax <= r.space.xmax
    assert {r.space.xmax for r in sample_rand_demos([small, wide], 50, seed=2)} == {10, 40}


@pytest.mark.parametrize("method", ["paper", "bayes"])
def test_a_class_with_a_fixed_object_and_movable_ones_is_noted(bench_dir, method):
    """SPEC.md §6: a class with a fixed object is no movable class, so no rule has it as its related class.
    One object marked fixed by mistake removed every rule about cans, and nothing said so."""
    from dataclasses import replace as dc_replace

    demos = load_scenes(bench_dir / "fruit" / "demos.json")
    first = demos[0]
    can = next(i for i, o in enumerate(first.objects) if o.cls == "Can")
    objects = list(first.objects)
    objects[can] = dc_replace(objects[can], fixed=True)
    demos = [first.with_objects(objects), *demos[1:]]
    r = infer(demos, method=method, progress=False, minimal=False)
    notes = [n for n in r.settings.notes if "'Can' has a fixed object" in n]
    assert len(notes) == 1 and f"{objects[can].id!r} in scene 0" in notes[0]
    assert not any(lit.related == "Can" for c in r.spec.clauses for lit in c.literals)
    clean = infer(load_scenes(bench_dir / "fruit" / "demos.json"), method=method, progress=False, minimal=False)
    assert not any("has a fixed object" in n for n in clean.settings.notes)


def test_the_command_line_names_the_file_of_a_bad_non_specification_scene(run_cli, bench_dir, tmp_path):
    """The library's message said "non-specification scene 3 ..." and not which file it was in."""
    scenes = json.loads((bench_dir / "fruit" / "nonspec.json").read_text())
    scenes = scenes["scenes"] if isinstance(scenes, dict) else scenes
    scenes[3]["objects"][5]["class"] = "Pear"
    bad = tmp_path / "pear.json"
    bad.write_text(json.dumps(scenes))
    code, _, err = run_cli("infer", str(bench_dir / "fruit" / "demos.json"), "--method", "paper", "--nonspec",
                           str(bad))
    assert code == 2 and f"{bad}, non-specification scene 3 has classes ['Pear']" in err


@pytest.mark.parametrize("name, suggested", [("traffic light", "traffic_light"), ("and", "and_")])
def test_a_class_no_formula_can_name_is_refused_with_a_name_that_can(run_cli, tmp_path, name, suggested):
    """Scenes may hold any class name (SPEC.md §1), a formula may not (§5): inference names the object and
    a name to use instead, and that name is one inference takes."""
    def scenes(cls):
        objects = [{"id": "a", "class": cls, "x": 1, "y": 1, "width": 1, "height": 1},
                   {"id": "b", "class": "Car", "x": 4, "y": 4, "width": 1, "height": 1}]
        return [{"space": {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10}, "objects": objects}] * 2
    bad = tmp_path / "odd.json"
    bad.write_text(json.dumps(scenes(name)))
    code, _, err = run_cli("infer", str(bad))
    assert code == 2 and f"{bad}, demonstration 0, object 'a': the class {name!r} cannot be written" in err
    assert f"say to {suggested!r}" in err and "Traceback" not in err
    good = tmp_path / "good.json"
    good.write_text(json.dumps(scenes(suggested)))
    assert run_cli("infer", str(good))[0] == 0
