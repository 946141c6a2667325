"""The per-object and mixed-class readings (SPEC.md §3–4) against a plain evaluator.

``plain_holds`` below is written straight from the SPEC text, with its own
relation table, and shares no code with ``parcc.logic.semantics`` or
``parcc.logic.vector``; both are compared with it on random scenes and formulas.
"""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

import parcc
from parcc import And, Clause, Literal, Not, Or, Scene, Spec, clause, conj, disj, neg, parse
from parcc.logic import semantics, vector
from parcc.scene import Box, Space
from parcc.testing import CLASSES, clauses, formulas, literals, scene_lists, scenes, specs

WALLS = ("WallS", "WallN", "WallW", "WallE")
TARGETS = CLASSES + WALLS

# -- the plain evaluator -------------------------------------------------------------


def _ox(a, b):
    return min(a.xmax, b.xmax) - max(a.xmin, b.xmin)


def _oy(a, b):
    return min(a.ymax, b.ymax) - max(a.ymin, b.ymin)


# SPEC.md §2, the table, row by row.
PLAIN_REL = {
    ("DR", "N"): lambda a, b, t: a.ymin >= b.ymax - t,
    ("DR", "S"): lambda a, b, t: a.ymax <= b.ymin + t,
    ("DR", "E"): lambda a, b, t: a.xmin >= b.xmax - t,
    ("DR", "W"): lambda a, b, t: a.xmax <= b.xmin + t,
    ("EC", "N"): lambda a, b, t: abs(a.ymin - b.ymax) <= t and _ox(a, b) > t,
    ("EC", "S"): lambda a, b, t: abs(a.ymax - b.ymin) <= t and _ox(a, b) > t,
    ("EC", "E"): lambda a, b, t: abs(a.xmin - b.xmax) <= t and _oy(a, b) > t,
    ("EC", "W"): lambda a, b, t: abs(a.xmax - b.xmin) <= t and _oy(a, b) > t,
}


def plain_literal(lit: Literal, a: Box, scene: Scene) -> bool:
    """§3: DR over all other b of B (true if none); EC for some other b (false if none)."""
    rel = PLAIN_REL[(lit.kind, lit.direction)]
    t = scene.tolerance
    targets = [b for b in scene.objects if b.cls == lit.target and b.id != a.id]
    if lit.kind == "DR":
        value = True
        for b in targets:
            if not rel(a, b, t):
                value = False
    else:
        value = False
        for b in targets:
            if rel(a, b, t):
                value = True
    return (not value) if lit.negated else value


def plain_failing(c: Clause, scene: Scene) -> dict[str, list[str]]:
    """§4: per related class, the objects satisfying none of the clause's literals of that class."""
    out: dict[str, list[str]] = {}
    for lit in c.literals:
        out.setdefault(lit.related, [])
    for cls in out:
        mine = [l for l in c.literals if l.related == cls]
        for a in scene.objects:
            if a.cls == cls and not any(plain_literal(l, a, scene) for l in mine):
                out[cls].append(a.id)
    return out


def plain_clause(c: Clause, scene: Scene) -> bool:
    # ∃ group: ∀ a of its class: some literal of the group holds (vacuous with no a).
    return any(len(bad) == 0 for bad in plain_failing(c, scene).values())


def plain_holds(f, scene: Scene) -> bool:
    if isinstance(f, Literal):
        return plain_clause(Clause((f,)), scene)
    if isinstance(f, Clause):
        return plain_clause(f, scene)
    if isinstance(f, Spec):
        return all(plain_clause(c, scene) for c in f.clauses)
    if isinstance(f, And):
        return all(plain_holds(x, scene) for x in f.args)
    if isinstance(f, Or):
        return any(plain_holds(x, scene) for x in f.args)
    if isinstance(f, Not):
        return not plain_holds(f.arg, scene)
    raise TypeError(f)


def plain_violations(f, scene: Scene):
    conjuncts = f.clauses if isinstance(f, Spec) else f.args if isinstance(f, And) else (f,)
    out = []
    for c in conjuncts:
        if isinstance(c, Clause):
            bad = plain_failing(c, scene)
            if all(bad.values()):
                out.append((c, tuple(i for cls in sorted(bad) for i in bad[cls])))
        elif not plain_holds(c, scene):
            out.append((c, ()))
    return out


# -- small scenes by hand -------------------------------------------------------------

SPACE = Space(0, 0, 20, 20)


def scene(*objs, tolerance=1e-9):
    return Scene(SPACE, tuple(Box(i, c, x, y, w, h) for i, c, x, y, w, h in objs), tolerance)


def L(text):
    return parse(text)


# Two O stacked (o1 below o2), one C east of both.
STACK = scene(("o1", "O", 2, 2, 2, 2), ("o2", "O", 2, 4, 2, 2), ("c1", "C", 7, 2, 2, 2))


def test_same_class_disjunction_is_per_object():
    f = L("EC_N(O, O) | EC_S(O, O)")
    assert parcc.holds(f, STACK)
    # Neither disjunct holds for all O on its own: the reading is per object.
    assert not parcc.holds(L("EC_N(O, O)"), STACK) and not parcc.holds(L("EC_S(O, O)"), STACK)
    # Parentheses around the literals do not change the reading.
    assert parcc.holds(L("(EC_N(O, O)) | (EC_S(O, O))"), STACK)


def test_target_excludes_the_object_itself():
    lone = scene(("o1", "O", 2, 2, 2, 2))
    # EC over an empty set of others is false, DR over it is true.
    assert not parcc.holds(L("EC_N(O, O)"), lone)
    assert parcc.holds(L("DR_N(O, O)"), lone)
    # An object is never "north of itself"; with two, each must be north of the other.
    assert not parcc.holds(L("DR_N(O, O)"), STACK)


def test_missing_related_class_is_vacuous():
    for text in ("DR_N(X, O)", "EC_N(X, O)", "!DR_N(X, O)", "!EC_N(X, O)"):
        assert parcc.holds(L(text), STACK), text


def test_missing_target_class():
    assert parcc.holds(L("DR_N(O, X)"), STACK)       # all of nothing
    assert not parcc.holds(L("EC_N(O, X)"), STACK)   # some of nothing
    assert not parcc.holds(L("!DR_N(O, X)"), STACK)
    assert parcc.holds(L("!EC_N(O, X)"), STACK)


def test_paper_negation():
    # !DR_E(C, O): no C lies east of all O.  c1 does, so it fails.
    assert parcc.holds(L("DR_E(C, O)"), STACK)
    assert not parcc.holds(L("!DR_E(C, O)"), STACK)
    # !EC_N(O, O): no O touches another on its north... o2 does (on o1's north face).
    assert not parcc.holds(L("!EC_N(O, O)"), STACK)
    # The paper's negation is not the scene-level negation: neither EC_N(O,O) nor !EC_N(O,O).
    assert not parcc.holds(L("EC_N(O, O)"), STACK)
    assert parcc.holds(L("!(EC_N(O, O) | EC_S(C, O))"), STACK) == (not parcc.holds(L("EC_N(O, O) | EC_S(C, O)"), STACK))


def test_mixed_class_clause_is_a_scene_level_disjunction():
    # The C group holds (c1 east of every O), the O group fails.
    f = L("DR_E(C, O) | EC_N(O, C)")
    assert parcc.holds(f, STACK)
    g = L("DR_W(C, O) | EC_N(O, C)")
    assert not parcc.holds(g, STACK)
    assert parcc.violations(g, STACK) == [(g.clauses[0], ("c1", "o1", "o2"))]


def test_explanations_name_culprits():
    f = L("DR_E(C, O)\nEC_N(O, O)")
    assert parcc.violations(f, STACK) == [(clause(Literal("EC", "N", "O", "O")), ("o1",))]
    r = parcc.check(f, [STACK, STACK])
    assert not r.holds and [v.objects for v in r.scenes[1].violations] == [("o1",)]


def test_general_formula_conjunct_has_no_culprits():
    f = L("DR_E(C, O) & !(DR_E(C, O) | EC_N(O, O))")
    assert isinstance(f, And)
    assert parcc.violations(f, STACK) == [(f.args[1], ())]


# -- properties: plain == reference == vectorised -------------------------------------

scenes_w = scenes(CLASSES)
literals_w = literals(CLASSES, targets=TARGETS)
clauses_w = clauses(CLASSES, targets=TARGETS)
specs_w = specs(CLASSES, targets=TARGETS)
formulas_w = formulas(CLASSES, targets=TARGETS)


@given(scenes_w, literals_w)
def test_literal_per_object(s, lit):
    for a in s.objects:
        if a.cls == lit.related:
            assert semantics.literal_holds(lit, a, s) == plain_literal(lit, a, s)


@given(scene_lists(CLASSES), literals_w)
def test_vector_literal_per_object(ss, lit):
    batch = vector.SceneBatch(ss)
    got = batch.literal(lit)
    blk = batch.block(lit.related)
    for si, s in enumerate(ss):
        for j in range(blk.width):
            if not blk.valid[si, j]:
                assert not got[si, j]
                continue
            a = s.objects[blk.index[si, j]]
            assert a.cls == lit.related
            assert bool(got[si, j]) == plain_literal(lit, a, s)


@given(scene_lists(CLASSES), clauses_w)
def test_clauses(ss, c):
    want = [plain_clause(c, s) for s in ss]
    assert [parcc.holds(c, s) for s in ss] == want
    assert vector.evaluate(c, ss).tolist() == want


@given(scene_lists(CLASSES), specs_w)
def test_specs(ss, f):
    want = [plain_holds(f, s) for s in ss]
    assert [parcc.holds(f, s) for s in ss] == want
    assert vector.evaluate(f, ss).tolist() == want
    assert [r.holds for r in parcc.check(f, ss).scenes] == want


@given(scene_lists(CLASSES), formulas_w)
def test_formulas(ss, f):
    want = [plain_holds(f, s) for s in ss]
    assert [parcc.holds(f, s) for s in ss] == want
    assert vector.evaluate(f, ss).tolist() == want
    assert vector.compile_formula(f)(vector.SceneBatch(ss)).tolist() == want


@given(scene_lists(CLASSES), st.one_of(specs_w, formulas_w))
def test_explanations(ss, f):
    ref = [parcc.violations(f, s) for s in ss]
    assert vector.explain_batch(f, ss) == ref
    assert ref == [plain_violations(f, s) for s in ss]
    res = parcc.check(f, ss)
    for s, sc, r in zip(ss, res.scenes, ref, strict=True):
        assert [(v.clause, v.objects) for v in sc.violations] == r
        # A scene holds exactly when nothing is violated.
        assert sc.holds == (not r) == plain_holds(f, s)


@given(scenes_w, clauses_w)
def test_culprits_are_objects_of_related_classes_satisfying_no_literal(s, c):
    for cl, ids in semantics.failing_objects(c, s).items():
        mine = [l for l in c.literals if l.related == cl]
        assert set(ids) == {a.id for a in s.objects if a.cls == cl and not any(plain_literal(l, a, s) for l in mine)}


@given(scenes_w, literals_w, literals_w)
def test_per_object_reading_is_weaker_than_scene_disjunction(s, l1, l2):
    # ∀a (L1(a) ∨ L2(a)) follows from (∀a L1(a)) ∨ (∀a L2(a)); equal for different related classes.
    either = parcc.holds(l1, s) or parcc.holds(l2, s)
    both = parcc.holds(clause(l1, l2), s)
    assert both or not either
    if l1.related != l2.related:
        assert both == either


@given(scenes_w, literals_w)
def test_paper_negation_is_per_object(s, lit):
    objs = [a for a in s.objects if a.cls == lit.related]
    assert parcc.holds(~lit, s) == all(not plain_literal(lit, a, s) for a in objs)
    # With at least one object, L and !L cannot both hold.
    if objs:
        assert not (parcc.holds(lit, s) and parcc.holds(~lit, s))


@given(scenes_w, formulas_w, formulas_w)
def test_connectives(s, f, g):
    hf, hg = parcc.holds(f, s), parcc.holds(g, s)
    assert parcc.holds(conj(f, g), s) == (hf and hg)
    assert parcc.holds(disj(f, g), s) >= (hf or hg)   # per-object merge can only add
    cs = f.clauses if isinstance(f, Spec) else (f,)
    if len(cs) == 1 and isinstance(cs[0], Clause) and len(cs[0].literals) == 1:
        # One class relation: the paper's negation, per object.
        assert neg(f) == clause(~cs[0].literals[0])
    else:
        assert parcc.holds(neg(f), s) == (not hf)


def test_disjunction_merges_literals_into_one_clause():
    a, b = Literal("EC", "N", "O", "O"), Literal("EC", "S", "O", "O")
    f = disj(clause(a), clause(b))
    assert f == clause(a, b)
    assert parcc.holds(f, STACK) and not (parcc.holds(a, STACK) or parcc.holds(b, STACK))


# -- the strategies reach the interesting cases -----------------------------------------------

from hypothesis import Phase, find, settings  # noqa: E402

# No shrinking: these only show that an example exists.
FIND = settings(max_examples=2000, phases=[Phase.generate], database=None)


def test_scenes_reach_same_class_contacts_and_per_object_disjunctions():
    per_object = clause(Literal("EC", "N", "A", "A"), Literal("EC", "S", "A", "A"))
    find(scenes_w, lambda s: len(s.of_class("A")) >= 2 and plain_holds(per_object, s)
         and not plain_holds(Literal("EC", "N", "A", "A"), s) and not plain_holds(Literal("EC", "S", "A", "A"), s),
         settings=FIND)


def test_scenes_reach_missing_classes_and_walls():
    find(scenes_w, lambda s: "A" not in s.classes and "B" in s.classes and "WallS" in s.classes, settings=FIND)


def test_formulas_reach_every_node_type():
    for t in (And, Or, Not, Spec, Clause):
        find(formulas_w, lambda f, t=t: isinstance(f, t), settings=FIND)
