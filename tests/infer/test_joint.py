"""The scene-level reading (parcc.infer.joint): its draws against exact enumeration, and what it counts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from parcc import Box, Scene, Space
from parcc.geometry import PARCC_VECTOR, Boxes
from parcc.infer.joint import ENOUGH, SceneDraws, judge
from parcc.infer.positions import Layout
from parcc.logic.ast import Clause, Literal

SPACE = Space(0, 0, 6, 6)
FLOOR = Box("floor", "Floor", 3.0, 0.5, 6.0, 1.0, fixed=True)
ON_FLOOR = Clause((Literal("EC", "N", "A", "Floor"),))


def _pairwise(p: Boxes, q: Boxes, test) -> np.ndarray:
    return np.asarray(test(Boxes(*(v[:, None] for v in p)), Boxes(*(v[None, :] for v in q))), dtype=bool)


def _exact(lay: Layout, kind: str, direction: str, floor_rule: bool) -> float:
    """P(kind_direction(A, B)) for the scene's one A and one B put down as :class:`SceneDraws` does: in a
    random order, each by its q₀ weights (A's restricted to resting on the floor if ``floor_rule``) among
    the places off the one already down.  Every pair of places enumerated."""
    ia, ib = int(lay.by_class["A"][0]), int(lay.by_class["B"][0])
    a, b = lay.places(ia), lay.places(ib)
    wa, wb = lay.weights(ia).copy(), lay.weights(ib)
    if floor_rule:
        wa *= lay.clause_own(ON_FLOOR, ia)
        wa /= wa.sum()
    t = lay.t

    def overlap(p, q):
        return ((np.minimum(p.xmax, q.xmax) - np.maximum(p.xmin, q.xmin) > t)
                & (np.minimum(p.ymax, q.ymax) - np.maximum(p.ymin, q.ymin) > t))

    free = ~_pairwise(a, b, overlap)                                   # (A places, B places)
    rel = _pairwise(a, b, lambda p, q: PARCC_VECTOR[(kind, direction)](p, q, t))
    # a draw where the second object finds no place is left out: it is conditioned away
    za = (wb[None, :] * free).sum(axis=1, keepdims=True)
    zb = (wa[:, None] * free).sum(axis=0, keepdims=True)
    a_first = np.where(za > 0, wa[:, None] * wb[None, :] * free / np.where(za > 0, za, 1.0), 0.0)
    b_first = np.where(zb > 0, wb[None, :] * wa[:, None] * free / np.where(zb > 0, zb, 1.0), 0.0)
    return float(((a_first + b_first) * rel).sum() / (a_first + b_first).sum())


@settings(max_examples=12, deadline=None)
@given(st.sampled_from([("DR", "N"), ("DR", "E"), ("EC", "N"), ("EC", "W")]), st.booleans(),
       st.sampled_from([0.0, 0.6]), st.integers(0, 2**16))
def test_the_draws_agree_with_exact_enumeration(rel, floor_rule, habit, seed):
    scene = Scene(SPACE, (FLOOR, Box("a", "A", 1.5, 1.5, 1.0, 1.0), Box("b", "B", 4.0, 3.5, 2.0, 1.0)))
    lay = Layout(scene, 1.0)
    lay.habit = habit
    c = Clause((Literal(rel[0], rel[1], "A", "B"),))
    p = _exact(lay, *rel, floor_rule)
    batch, whole = SceneDraws([lay], [ON_FLOOR] if floor_rule else [], samples=4000, seed=seed).batch(0)
    assert not whole[0] and whole[1:].all()  # the demonstration first, then draws that each found a place
    k, n = int(batch.clause(c)[1:].sum()), 4000
    assert abs(k / n - p) <= 4.5 * math.sqrt(max(p * (1 - p), 1e-4) / n) + 1e-9


def test_no_two_objects_of_a_draw_overlap():
    objs = [Box(f"a{i}", "A", 1.0 + 1.5 * (i % 3), 2.0 + 1.5 * (i // 3), 1.0, 1.0) for i in range(6)]
    lay = Layout(Scene(SPACE, (FLOOR, *objs)), 0.5)
    batch, whole = SceneDraws([lay], [], samples=200).batch(0)
    assert whole.mean() > 0.9
    for s, ok in zip(batch.scenes, whole, strict=True):
        mov = [o for o in s.objects if not o.fixed]
        if ok:
            assert not any(min(p.xmax, q.xmax) - max(p.xmin, q.xmin) > s.tolerance
                           and min(p.ymax, q.ymax) - max(p.ymin, q.ymin) > s.tolerance
                           for j, p in enumerate(mov) for q in mov[j + 1:])


def test_an_object_that_breaks_the_clause_counts_log_noise():
    kept = Scene(SPACE, (FLOOR, Box("a", "A", 1.5, 4.5, 1.0, 1.0), Box("b", "B", 4.0, 1.5, 2.0, 1.0)))
    broken = Scene(SPACE, (FLOOR, Box("a", "A", 1.5, 1.5, 1.0, 1.0), Box("b", "B", 4.0, 4.5, 2.0, 1.0)))
    c = Clause((Literal("DR", "N", "A", "B"),))
    draws = SceneDraws([Layout(kept, 1.0), Layout(broken, 1.0)], [], samples=2000)
    (k, n, _), (k2, n2, broken_here) = draws.chances(c, [], 0), draws.chances(c, [], 1)
    # the one A breaks it there: it was misplaced (log η), and no other object's keeping it says anything
    assert broken_here == 1 and k2 == n2
    total = -math.log((k + 0.5) / (n + 1)) + math.log(0.02) - math.log((k2 + 0.5) / (n2 + 1))
    # a cost just above the whole evidence: the first demonstration cannot settle it, both are read
    (v,) = judge([(c, [], total + 0.5)], draws, noise=0.02)
    assert v.kept is False and v.read == 2 and v.smallest == 2000
    assert v.log_ratio == pytest.approx(total)


def test_the_reading_stops_once_the_verdict_is_settled():
    # A north of B in every demonstration: a cheap clause is settled by the first one alone
    demos = [Scene(SPACE, (FLOOR, Box("a", "A", 1.5 + i % 3, 4.5, 1.0, 1.0), Box("b", "B", 4.0, 1.5, 2.0, 1.0)))
             for i in range(6)]
    draws = SceneDraws([Layout(d, 1.0) for d in demos], [], samples=200)
    c = Clause((Literal("DR", "N", "A", "B"),))
    (v,) = judge([(c, [], 0.1)], draws, noise=0.02)
    assert v.kept is True and v.read == 1
    assert set(draws._made) == {(0, 200)}     # the other demonstrations were never drawn
    # and a cost that six demonstrations' most could not pay is refused as early
    (w,) = judge([(c, [], 1e6)], SceneDraws([Layout(d, 1.0) for d in demos], [], samples=200), noise=0.02)
    assert w.kept is False and w.read == 1


def test_rules_that_leave_the_draws_no_room_make_no_verdict():
    # "every A rests on a B": draws put an A on the B too rarely to estimate the chance of DR_E(A, B)
    # given it
    scene = Scene(SPACE, (FLOOR, Box("a", "A", 4.0, 3.5, 1.0, 1.0), Box("b", "B", 4.0, 2.0, 2.0, 2.0)))
    rest = [Clause((Literal("EC", "N", "A", "B"),))]
    (v,) = judge([(Clause((Literal("DR", "E", "A", "B"),)), rest, 3.0)],
                 SceneDraws([Layout(scene, 1.0)], [], 64, most=64), noise=0.02)
    assert v.smallest < ENOUGH and v.kept is None


def test_rules_that_leave_few_draws_are_read_from_more():
    # "A north of B" keeps few of 32 draws; drawn again four times as many (and again), the chance of
    # "A west of B" given it is read where 32 draws alone could not say
    scene = Scene(SPACE, (FLOOR, Box("a", "A", 1.5, 4.5, 1.0, 1.0), Box("b", "B", 4.0, 1.5, 2.0, 1.0)))
    rest = [Clause((Literal("DR", "N", "A", "B"),))]
    c = Clause((Literal("DR", "W", "A", "B"),))
    few = SceneDraws([Layout(scene, 1.0)], [], samples=32, most=32)
    assert few.chances(c, rest, 0)[1] < ENOUGH
    draws = SceneDraws([Layout(scene, 1.0)], [], samples=32, most=2048)
    k, n, broken = draws.chances(c, rest, 0)
    assert n >= ENOUGH and 0 < k <= n and broken == 0
    sizes = sorted(size for _, size in draws._made)
    assert sizes[0] == 32 and len(sizes) > 1 and sizes[-1] <= 2048
    (v,) = judge([(c, rest, 3.0)], SceneDraws([Layout(scene, 1.0)], [], samples=32, most=2048), noise=0.02)
    assert v.kept is not None and v.smallest >= ENOUGH


def test_same_input_same_draws():
    scene = Scene(SPACE, (FLOOR, Box("a", "A", 1.5, 1.5, 1.0, 1.0), Box("b", "B", 4.0, 3.5, 2.0, 1.0)))
    c = Clause((Literal("DR", "N", "A", "B"),))
    runs = [SceneDraws([Layout(scene, 1.0)], [], samples=300).chances(c, [], 0) for _ in range(2)]
    assert runs[0] == runs[1]


@pytest.mark.parametrize("tries", [0, 8])
def test_rejection_and_the_whole_conditional_draw_alike(tries, monkeypatch):
    # a crowded table, so that places overlap the objects down: with no tries every place comes from
    # the whole conditional, with some from rejection first; both must match the enumeration
    import parcc.infer.joint as joint

    monkeypatch.setattr(joint, "TRIES", tries)
    scene = Scene(Space(0, 0, 4, 4), (Box("a", "A", 1.0, 1.0, 2.0, 2.0), Box("b", "B", 3.0, 3.0, 2.0, 1.0)))
    lay = Layout(scene, 1.0)
    c = Clause((Literal("DR", "E", "A", "B"),))
    p = _exact(lay, "DR", "E", False)
    batch, whole = SceneDraws([lay], [], samples=6000, seed=3).batch(0)
    k, n = int((batch.clause(c) & whole).sum()), int(whole.sum())
    assert abs(k / n - p) <= 4.5 * math.sqrt(p * (1 - p) / n)


@settings(max_examples=25, deadline=None)
@given(st.floats(-10.0, 40.0), st.lists(st.tuples(st.floats(0.5, 5.5), st.floats(1.5, 5.5)), min_size=2,
                                         max_size=5), st.sampled_from(["N", "E", "S"]))
def test_stopping_early_gives_the_verdict_of_reading_everything(cost, spots, direction):
    demos = [Scene(SPACE, (FLOOR, Box("a", "A", x, y, 1.0, 1.0), Box("b", "B", 3.0, 3.5, 1.0, 1.0)))
             for x, y in spots]
    demos = [d for d in demos if not (abs(d.objects[1].x - 3.0) < 1 and abs(d.objects[1].y - 3.5) < 1)]
    if not demos:
        return
    c = Clause((Literal("DR", direction, "A", "B"),))
    draws = SceneDraws([Layout(d, 0.5) for d in demos], [], samples=64, seed=1)
    full = 0.0
    for d in range(len(demos)):
        k, n, broken = draws.chances(c, [], d)
        full += broken * math.log(0.02) - math.log((k + 0.5) / (n + 1))
    (v,) = judge([(c, [], cost)], draws, noise=0.02)
    assert v.kept is (full > cost)


KIN = Clause(tuple(Literal("EC", d, "A", "A") for d in "NSEW"))


def _exact_kin(lay: Layout) -> float:
    """P(the scene's two As touch) for draws made as :class:`SceneDraws` makes them with a kin habit: in a
    random order, the first A by its q₀ weights, the second by ``(1-ρ_k)·q₀ + ρ_k·(its places touching the
    first) / their number`` among its places off the first.  Every pair of places enumerated."""
    i, j = (int(k) for k in lay.by_class["A"])
    t, rho = lay.t, lay.habit_kin

    def overlap(p, q):
        return ((np.minimum(p.xmax, q.xmax) - np.maximum(p.xmin, q.xmin) > t)
                & (np.minimum(p.ymax, q.ymax) - np.maximum(p.ymin, q.ymin) > t))

    total = 0.0
    for first, second in ((i, j), (j, i)):
        pf = lay.places(first)
        touch = lay.touching(second, pf)                                   # (second's places, first's)
        free = ~_pairwise(lay.places(second), pf, overlap)
        n = touch.sum(axis=0, keepdims=True)
        w = (1 - rho) * lay.weights(second)[:, None] + rho * touch / np.maximum(n, 1)
        w = np.where(n > 0, w, lay.weights(second)[:, None]) * free
        w = w / w.sum(axis=0, keepdims=True)                               # the second given the first
        total += 0.5 * float((lay.weights(first)[None, :] * w * touch).sum())
    return total


@settings(max_examples=8, deadline=None)
@given(st.sampled_from([0.0, 0.5, 0.9]), st.sampled_from([0.0, 0.6]), st.integers(0, 2**16))
def test_the_kin_habit_draws_agree_with_exact_enumeration(kin, habit, seed):
    scene = Scene(SPACE, (FLOOR, Box("a1", "A", 1.5, 1.5, 1.0, 1.0), Box("a2", "A", 4.0, 3.5, 2.0, 1.0)))
    lay = Layout(scene, 1.0)
    lay.habit, lay.habit_kin = habit, kin
    p = _exact_kin(lay)
    batch, whole = SceneDraws([lay], [], samples=4000, seed=seed).batch(0)
    k, n = int((batch.clause(KIN) & whole)[1:].sum()), int(whole[1:].sum())
    assert abs(k / n - p) <= 4.5 * math.sqrt(max(p * (1 - p), 1e-4) / n) + 1e-9


def test_a_strong_kin_habit_piles_the_class_and_keeps_to_the_rules():
    objs = [Box(f"a{i}", "A", 1.0 + 1.5 * (i % 3), 2.0 + 1.5 * (i // 3), 1.0, 1.0) for i in range(4)]
    scene = Scene(SPACE, (FLOOR, *objs))
    plain, kin = Layout(scene, 0.5), Layout(scene, 0.5)
    kin.habit_kin = 0.9
    # with a strong kin habit the As pile: every A touches another far more often than without
    piled, apart = (SceneDraws([lay], [], samples=256, seed=1).batch(0) for lay in (kin, plain))
    assert piled[0].clause(KIN)[1:].mean() > apart[0].clause(KIN)[1:].mean() + 0.3
    # the kin's places are restricted as the rest of q₀ is: drawn on the floor, every A stays on it
    batch, whole = SceneDraws([kin], [ON_FLOOR], samples=256, seed=2).batch(0)
    assert whole[1:].any() and batch.clause(ON_FLOOR)[1:][whole[1:]].all()


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(1, 10), st.integers(3, 10), st.sampled_from([(1.0, 1.0), (2.0, 1.0)])),
                min_size=2, max_size=5), st.sampled_from([0.5, 1.0]), st.integers(0, 2**16))
def test_kin_contacts_on_the_axes_are_the_relation_at_every_place(spots, step, seed):
    """joint._touching_kin (axes, a matrix product) against Layout.touching (the EC relations, every place
    against every box), on boxes put down at random."""
    import parcc.infer.joint as joint

    objs = [Box(f"a{k}", "A", x / 2 + 0.5, y / 2 + 0.5, w, h) for k, (x, y, (w, h)) in enumerate(spots)]
    lay = Layout(Scene(SPACE, (FLOOR, *objs)), step)
    rng = np.random.default_rng(seed)
    i = int(lay.by_class["A"][0])
    b, k = 5, len(objs) - 1
    lo = rng.integers(0, 10, size=(2, b, k)) / 2
    kin = np.stack([lo[0], lo[1], lo[0] + rng.integers(1, 4, size=(b, k)) / 2,
                    lo[1] + rng.integers(1, 4, size=(b, k)) / 2])               # (4, B, k)
    want = lay.touching(i, Boxes(*(v.ravel() for v in kin)))
    want = want.reshape(want.shape[0], b, k).any(axis=2).T
    assert np.array_equal(joint._touching_kin(lay, i, kin), want)
