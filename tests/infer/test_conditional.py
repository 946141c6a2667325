"""The conditional method (the default): behaviour, determinism, CLI."""

from __future__ import annotations

import json

import pytest

from parcc import holds, load_scenes, parse
from parcc.infer import infer
from parcc.infer.conditional import ConditionalSettings
from parcc.logic.printer import to_text

FAST = ConditionalSettings(random=150, planned=2)
EXAMPLES = __import__("pathlib").Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def fruit(bench_dir):
    return load_scenes(bench_dir / "fruit" / "demos.json")


@pytest.fixture(scope="module")
def fruit_result(fruit):
    return infer(fruit, method="conditional", conditional=FAST, seed=0)


def test_the_conditional_method_searches_clauses_of_three_literals(fruit_result):
    assert fruit_result.settings.method == "conditional"
    assert fruit_result.settings.max_length == 3


def test_default_method_is_bayes(fruit):
    # the benchmark's choice (docs/inference.md): the generated cases, development and report seeds
    r = infer(fruit, minimal=False, progress=False)
    assert r.settings.method == "bayes" and r.settings.max_length == 3


def test_kept_clauses_hold_but_for_the_violation_budget(fruit, fruit_result):
    k = fruit_result.settings.violation_budget
    for row in fruit_result.scored:
        if row.kept:
            assert sum(not holds(row.clause, d) for d in fruit) <= k


def test_recovers_the_relational_rules_of_fruit(fruit, fruit_result, bench_dir):
    from parcc.plan import plan

    spec = set(to_text(c) for c in fruit_result.spec.clauses)
    assert "EC_N(Orange, Orange) | EC_S(Orange, Orange)" in spec
    assert spec & {"DR_E(Can, Orange)", "DR_W(Orange, Can)"}
    assert "EC_W(Apple, Apple) | EC_W(Apple, WallE)" in spec
    # and nothing that the true rules do not allow: every learned clause holds on
    # arrangements of the demonstrations' inventories planned anew from the truth
    truth = parse((bench_dir / "fruit" / "gt.spec").read_text())
    for i, demo in enumerate(fruit[:4]):
        planned = plan(truth, demo, count=1, seed=i, style="scatter").scenes
        assert planned
        for c in fruit_result.spec.clauses:
            assert holds(c, planned[0]), (i, to_text(c))


def test_same_seed_same_result(fruit):
    a = infer(fruit, method="conditional", conditional=FAST, seed=3).to_dict()
    b = infer(fruit, method="conditional", conditional=FAST, seed=3).to_dict()
    a.pop("seconds"), b.pop("seconds")
    assert a == b


def test_the_specification_is_every_accepted_clause(fruit_result):
    d = fruit_result.to_dict()
    accepted = sorted(to_text(r.clause) for r in fruit_result.scored if r.kept)
    assert d["spec"].splitlines() == [c["clause"] for c in d["clauses"]] == accepted
    # the shortened view is a view: its left-out clauses are accepted ones, each with reasons
    assert d["implied"] and d["minimal"]["bound"]
    for row in d["implied"]:
        assert row["clause"] in accepted and row["clause"] not in d["minimal"]["spec"].splitlines()
        assert row["implied_by"]


def test_one_corrupted_demonstration_keeps_the_contact_rule(fruit):
    # Move one orange away from its stack: the rule breaks in that demonstration only.
    d = fruit[0]
    objs = list(d.objects)
    i = next(j for j, o in enumerate(objs) if o.cls == "Orange")
    objs[i] = objs[i].moved(11.0, 10.0)
    bad = [d.with_objects(objs)] + list(fruit[1:])
    assert not holds(parse("EC_N(Orange, Orange) | EC_S(Orange, Orange)"), bad[0])
    r = infer(bad, method="conditional", conditional=FAST, seed=0)
    assert "EC_N(Orange, Orange) | EC_S(Orange, Orange)" in {to_text(c) for c in r.spec.clauses}


def test_an_object_put_outside_the_box_is_set_aside(fruit):
    # An apple put down on the table outside the box breaks its class's rules about
    # the box, and with them the apples' contact rule: one slip, set aside, and the
    # contact rule is still learned.
    from parcc.geometry import O

    d = fruit[2]
    objs = list(d.objects)
    i = next(j for j, o in enumerate(objs) if o.cls == "Apple")
    objs[i] = objs[i].moved(21.0, 21.0)
    assert not any(O(objs[i], b, d.tolerance) for j, b in enumerate(objs) if j != i)
    bad = list(fruit[:2]) + [d.with_objects(objs)] + list(fruit[3:])
    rule = parse("EC_W(Apple, Apple) | EC_W(Apple, WallE)")
    assert not holds(rule, bad[2])
    r = infer(bad, method="conditional", conditional=FAST, seed=0)
    assert any(objs[i].id in n and "scene 2" in n for n in r.settings.notes)  # numbered as check does
    assert "EC_W(Apple, Apple) | EC_W(Apple, WallE)" in {to_text(c) for c in r.spec.clauses}
    off = infer(bad, method="conditional", conditional=__import__("dataclasses").replace(FAST, set_aside=False),
                seed=0)
    assert not any("misplaced" in n for n in off.settings.notes)


# ------------------------------------------------------------------------------
# Command line


def test_cli_top_show_implied_and_output(bench_dir, run_cli, tmp_path):
    out_spec = tmp_path / "learned.spec"
    code, out, err = run_cli("infer", str(bench_dir / "kitting" / "demos.json"), "--method", "conditional",
                             "--top", "3", "--show-implied", "-o", str(out_spec))
    assert code == 0, err
    assert "the 3 most confident candidates:" in out and "left out of the shortened view" in out
    assert "proven for: every inventory with" in out
    learned = parse(out_spec.read_text())
    assert learned.clauses and all(to_text(c) in out for c in learned.clauses)


def test_cli_json_has_the_spec_shape(bench_dir, run_cli):
    code, out, err = run_cli("infer", str(bench_dir / "stacking" / "demos.json"), "--method", "conditional",
                             "--format", "json", "--top", "4")
    assert code == 0, err
    d = json.loads(out)
    assert {"spec", "clauses", "candidates", "implied", "minimal", "preferences", "top"} <= set(d)
    assert len(d["top"]) == 4
    for c in d["clauses"]:
        assert {"clause", "p", "f", "confidence", "support"} <= set(c)


def test_bad_settings_are_refused_early(fruit, run_cli, tmp_path):
    from parcc.errors import UsageError

    with pytest.raises(UsageError, match="seed"):
        infer(fruit, method="conditional", seed=-1)
    with pytest.raises(UsageError, match="one related class"):
        infer(fruit, method="conditional", template="free")
    for args, msg in [(("--top", "-3"), "--top"), (("-o", str(tmp_path)), "directory"),
                      (("-o", str(tmp_path / "no" / "x.spec")), "no such directory")]:
        code, out, err = run_cli("infer", str(EXAMPLES / "fruit" / "demos.json"), *args)
        assert code == 2 and msg in err and "internal error" not in err


def test_a_class_in_one_demonstration_is_not_excused(fruit):
    # Apples only in demonstration 0: leaving it out must not make every apple literal vacuous.
    only = [fruit[0]] + [d.with_objects(o for o in d.objects if o.cls != "Apple") for d in fruit[1:]]
    r = infer(only, method="conditional", conditional=FAST, seed=0)
    for c in r.spec.clauses:
        assert holds(c, only[0]), to_text(c)


def test_rows_say_how_many_null_objects_f_was_measured_on(fruit_result):
    rows = [r for r in fruit_result.scored if r.f is not None]
    assert rows and all(r.tested > 0 for r in rows)
    assert all(0 <= r.f <= 1 for r in rows)


def test_candidates_count_the_never_touches_hypotheses(fruit, fruit_result):
    from dataclasses import replace

    without = infer(fruit, method="conditional", conditional=replace(FAST, negation=False, conditional=False), seed=0)
    touch = {(r.clause.literals[0].related, r.clause.literals[0].target)
             for r in fruit_result.scored if r.clause.literals[0].negated}
    assert touch and fruit_result.candidates == without.candidates + len(touch)


def _bench_case(name: str, corrupted: bool = False):
    """(truth, demonstrations) of a case of the fidelity benchmark, as it builds them."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
    import bench_fidelity as bf

    spec = json.loads((Path(bf.__file__).parent / "fidelity" / "cases.json").read_text())[name]
    from parcc.fidelity import corrupt, make_demonstrations, make_inventories

    truth = parse("\n".join(spec["spec"]))
    inv = make_inventories(bf._box_template(), spec["sizes"], 8, seed=bf.hash_seed(name))
    demos = make_demonstrations(truth, inv, seed=bf.hash_seed(name))
    return truth, (corrupt(demos, truth, seed=bf.hash_seed(name) + 1) if corrupted else demos)


@pytest.fixture(scope="module")
def crates():
    """The fidelity benchmark's `crates` case: crates on the floor or on a crate, beads on either."""
    return _bench_case("crates")


def test_a_misplaced_object_does_not_cost_a_weak_rule():
    # The benchmark's corrupted `sizes` case: one big box moved outside the box.  The
    # rule "a big box rests on the floor or on a big box" has little evidence (the
    # geometry nearly forces it); the misplaced box would have cost it.
    from dataclasses import replace

    truth, demos = _bench_case("sizes", corrupted=True)
    rule = "EC_N(Big, Big) | EC_N(Big, WallS)"
    assert sum(not holds(parse(rule), d) for d in demos) == 1
    on = infer(demos, method="conditional", seed=0)
    off = infer(demos, method="conditional", seed=0, conditional=replace(ConditionalSettings(), set_aside=False))
    assert rule in {to_text(c) for c in on.spec.clauses}
    assert rule not in {to_text(c) for c in off.spec.clauses}
    assert any("misplaced" in n for n in on.settings.notes)


def test_the_rule_that_explains_another_is_the_one_kept(crates):
    # Placed near random targets, crates that rest on the floor or on a crate end up
    # in stacks in every demonstration: "every crate has a crate above or below" is
    # true of them all, but follows from the floor rule; the floor rule is learned.
    truth, demos = crates
    assert all(holds(parse("EC_N(Crate, Crate) | EC_S(Crate, Crate)"), d) for d in demos)
    r = infer(demos, method="conditional", seed=0)
    spec = {to_text(c) for c in r.spec.clauses}
    assert "EC_N(Crate, Crate) | EC_N(Crate, WallS)" in spec
    assert "EC_N(Crate, Crate) | EC_S(Crate, Crate)" not in spec
    assert "EC_N(Bead, Bead) | EC_N(Bead, Crate)" in spec
    assert r.settings.rechecks >= 1
