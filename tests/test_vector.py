"""The vectorised evaluator's batch layout, and its agreement with the reference on big batches."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import parcc
from parcc import Literal, Scene, parse
from parcc.logic import semantics
from parcc.logic.vector import SceneBatch, compile_formula, evaluate, explain_batch
from parcc.scene import Box, Space
from parcc.testing import CLASSES, formulas, scene_lists, specs

SPACE = Space(0, 0, 10, 10)


def sc(*objs, tolerance=1e-9):
    return Scene(SPACE, tuple(Box(i, c, x, y, 2, 2) for i, c, x, y in objs), tolerance)


S0 = sc(("a1", "A", 1, 1), ("b1", "B", 3, 1), ("a2", "A", 5, 5))
S1 = sc(("b1", "B", 1, 1))
S2 = sc()


def test_layout_per_class():
    batch = SceneBatch([S0, S1, S2])
    a, b = batch.block("A"), batch.block("B")
    assert a.valid.tolist() == [[True, True], [False, False], [False, False]]
    assert a.index.tolist() == [[0, 2], [-1, -1], [-1, -1]]
    assert b.index.tolist() == [[1], [0], [-1]]
    assert a.boxes.xmin.shape == (3, 2) and a.boxes.xmin[0].tolist() == [0, 4]
    assert a.width == 2
    z = batch.block("Z")
    assert z.width == 0 and z.valid.shape == (3, 0)
    assert len(batch) == 3


def test_literal_truth_per_object_and_padding():
    batch = SceneBatch([S0, S1, S2])
    lit = Literal("DR", "W", "A", "B")
    v = batch.literal(lit)
    assert v.tolist() == [[True, False], [False, False], [False, False]]
    assert batch.literal(~lit).tolist() == [[False, True], [False, False], [False, False]]
    # a class missing everywhere gives vacuous truth at the scene level
    assert evaluate(parse("EC_N(Z, A)"), batch).tolist() == [True, True, True]
    assert evaluate(parse("EC_N(A, Z)"), batch).tolist() == [False, True, True]
    assert evaluate(parse("DR_N(A, Z)"), batch).tolist() == [True, True, True]


def test_same_class_diagonal_is_excluded():
    s = sc(("a1", "A", 1, 1), ("a2", "A", 1, 3))
    batch = SceneBatch([s])
    assert batch.literal(Literal("EC", "N", "A", "A")).tolist() == [[False, True]]
    assert batch.literal(Literal("DR", "N", "A", "A")).tolist() == [[False, True]]


def test_cache_does_not_change_answers():
    batch = SceneBatch([S0, S1, S2])
    lit = Literal("DR", "W", "A", "B")
    first = batch.literal(~lit).copy()
    batch.literal(lit)
    assert (batch.literal(~lit) == first).all()
    assert (batch.literal(lit) == SceneBatch([S0, S1, S2]).literal(lit)).all()


def test_empty_batch():
    assert evaluate(parse("DR_N(A, B)"), []).shape == (0,)
    assert explain_batch(parse("DR_N(A, B)"), []) == []
    r = parcc.check(parse("DR_N(A, B)"), [])
    assert r.holds and r.scenes == ()


def test_per_scene_tolerance():
    near = sc(("a", "A", 1, 3.3), ("b", "B", 1, 1), tolerance=0.5)
    far = sc(("a", "A", 1, 3.3), ("b", "B", 1, 1))
    assert evaluate(parse("EC_N(A, B)"), [near, far]).tolist() == [True, False]


def test_compile_once_apply_to_many():
    f = parse("EC_N(A, B) | !DR_W(A, B)\nDR_S(B, A)")
    run = compile_formula(f)
    for batch in ([S0], [S1, S2], [S0, S0, S1]):
        assert run(SceneBatch(batch)).tolist() == [semantics.holds(f, s) for s in batch]


def test_a_literal_is_a_formula():
    lit = Literal("DR", "W", "A", "B")
    assert evaluate(lit, [S0]).tolist() == [semantics.holds(lit, S0)] == [False]
    assert parcc.check(lit, S0).scenes[0].violations[0].objects == ("a2",)


@settings(max_examples=25)
@given(scene_lists(CLASSES, min_size=10, max_size=30, max_objects=9), specs(CLASSES, max_clauses=6),
       formulas(CLASSES))
def test_big_batches_agree_with_reference(ss, f, g):
    batch = SceneBatch(ss)
    for h in (f, g):
        assert evaluate(h, batch).tolist() == [semantics.holds(h, s) for s in ss]
        assert explain_batch(h, batch) == [semantics.violations(h, s) for s in ss]


@given(scene_lists(CLASSES, max_size=4), st.data())
def test_batch_order_does_not_matter(ss, data):
    f = data.draw(specs(CLASSES))
    perm = data.draw(st.permutations(range(len(ss))))
    a = evaluate(f, ss)
    b = evaluate(f, [ss[i] for i in perm])
    assert b.tolist() == a[np.array(perm, dtype=int)].tolist()


def test_check_without_explanations():
    f = parse("DR_W(A, B)")
    r = parcc.check(f, [S0, S1], explain=False)
    assert [s.holds for s in r.scenes] == [False, True]
    assert all(s.violations == () for s in r.scenes)
    assert parcc.check(f, [S0, S1]).scenes[0].violations[0].objects == ("a2",)


@settings(max_examples=40)
@given(scene_lists(CLASSES, min_size=1, max_size=3, max_objects=6), specs(CLASSES, max_clauses=5), st.data())
def test_moved_variants_read_as_the_scenes_with_the_object_moved(ss, f, data):
    """SceneBatch.moved (one scene, one object at many corners) against the reference on each moved scene."""
    batch = SceneBatch(ss)
    s = data.draw(st.integers(0, len(ss) - 1))
    if not ss[s].objects:
        return
    i = data.draw(st.integers(0, len(ss[s].objects) - 1))
    obj = ss[s].objects[i]
    col = int(np.flatnonzero(batch.block(obj.cls).index[s] == i)[0])
    # corners on a half-unit grid, so that contact (edges meeting exactly) comes up often
    corners = data.draw(st.lists(st.tuples(st.integers(-2, 24), st.integers(-2, 24)), min_size=1, max_size=8))
    xs = np.array([a / 2 for a, _ in corners])
    ys = np.array([b / 2 for _, b in corners])
    got = compile_formula(f)(batch.moved(s, obj.cls, col, xs, ys)).tolist()
    moved = [ss[s].with_objects([o.moved(x + o.width / 2, y + o.height / 2) if k == i else o
                                 for k, o in enumerate(ss[s].objects)]) for x, y in zip(xs, ys, strict=True)]
    assert got == [semantics.holds(f, m) for m in moved]


@settings(max_examples=40)
@given(scene_lists(CLASSES, min_size=1, max_size=1, max_objects=6), specs(CLASSES, max_clauses=5), st.data())
def test_arrangements_read_as_the_scenes_with_every_object_moved(ss, f, data):
    """SceneBatch.arranged (one scene, every object somewhere else in each arrangement) against the reference."""
    scene = ss[0]
    n = len(scene.objects)
    k = data.draw(st.integers(1, 5))
    corners = data.draw(st.lists(st.tuples(st.integers(-2, 24), st.integers(-2, 24)), min_size=n * k,
                                 max_size=n * k))
    xs = np.array([a / 2 for a, _ in corners]).reshape(k, n)
    ys = np.array([b / 2 for _, b in corners]).reshape(k, n)
    w = np.array([o.width for o in scene.objects])
    h = np.array([o.height for o in scene.objects])
    edges = np.stack([xs, ys, xs + w, ys + h])
    got = compile_formula(f)(SceneBatch.arranged(scene, edges)).tolist()
    want = [semantics.holds(f, scene.with_objects([o.moved(xs[r, i] + o.width / 2, ys[r, i] + o.height / 2)
                                                    for i, o in enumerate(scene.objects)])) for r in range(k)]
    assert got == want
