"""Sparse-inventory intent (shared/data/bench/README.md): inventories with some classes absent."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from parcc import Box, Scene, Space, parse
from parcc.fidelity import fidelity, make_inventories

SIZES = {"A": (1, 1), "B": (2, 1), "C": (1, 2)}
WALL = Scene(Space(0, 0, 12, 6), (Box("wall", "WallE", 6.5, 3, 1, 6, fixed=True),))


def _ids(invs):  # unplaced objects have NaN positions, which never compare equal
    return [[(o.id, o.cls, o.width, o.height, o.fixed) for o in i.objects] for i in invs]


@given(seed=st.integers(0, 10_000))
@settings(max_examples=30, deadline=None)
def test_sparse_inventories_are_reproducible_and_never_empty(seed):
    a = make_inventories(WALL, SIZES, 10, seed, sparse=True)
    assert _ids(a) == _ids(make_inventories(WALL, SIZES, 10, seed, sparse=True))
    for inv in a:
        movable = {o.cls for o in inv.objects if not o.fixed}
        assert movable and movable <= set(SIZES)
        assert [o for o in inv.objects if o.fixed] == list(WALL.objects)
        for c in movable:
            assert 2 <= sum(o.cls == c for o in inv.objects) <= 4


def test_each_class_is_absent_about_a_third_of_the_time():
    inv = make_inventories(WALL, SIZES, 600, seed=1, sparse=True)
    for c in SIZES:
        absent = sum(c not in i.classes for i in inv) / len(inv)
        # 1/3, conditioned on not all three being absent: (1/3 - 1/27) / (1 - 1/27) = 0.308
        assert 0.25 < absent < 0.37, (c, absent)
    assert _ids(make_inventories(WALL, SIZES, 5, seed=1)) != _ids(make_inventories(WALL, SIZES, 5, seed=1, sparse=True))


def test_a_rule_implied_only_when_another_class_is_there_shows_in_sparse_intent():
    truth = parse("DR_W(A, WallE)")
    # On full inventories "A west of B, B west of the wall" implies "A west of the wall"; without B it does not.
    inferred = parse("DR_W(B, WallE)\nDR_W(A, B)")
    sizes = {"A": (1, 1), "B": (1, 1)}
    full = make_inventories(WALL, sizes, 6, seed=2)
    sparse = make_inventories(WALL, sizes, 40, seed=2, sparse=True)
    fd = fidelity(inferred, truth, full, seed=0, sparse=sparse)
    assert fd.intent == 1.0
    assert fd.sparse_intent < 1.0 and fd.sparse_n == 40
    same = fidelity(truth, truth, full, seed=0, sparse=sparse)
    assert same.sparse_intent == 1.0 and same.intent == 1.0 and same.acceptance == 1.0
