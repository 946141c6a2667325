"""The search's score over packed places (fast path) against the same model object by object (plain path).

The plain path reads one object at a time from :class:`Layout` (its places,
q₀'s weights, the clause at each place, where the given clauses hold), sums
the weights with NumPy and the log ratios with :func:`object_log_ratio` in
Python; the fast path is :func:`parcc.infer.search.score` over
:class:`ClassPlaces`.
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from parcc import Box, Scene, Space
from parcc.fidelity.generate import generate_case
from parcc.infer.conditional import robust_candidates
from parcc.infer.model import BayesSettings, object_log_ratio
from parcc.infer.places import ClassPlaces
from parcc.infer.positions import Layout, estimate_habit, grid_step
from parcc.infer.search import Hypothesis, given_for, score
from parcc.infer.templates import Template
from parcc.logic.ast import Clause, Literal


def plain_score(h: Hypothesis, accepted, layouts, fixed, s: BayesSettings) -> tuple[float, int, int]:
    given = given_for(accepted, h, fixed)
    total, sat, viol = 0.0, 0, 0
    for lay in layouts:
        for i in lay.by_class.get(h.related, np.zeros(0, np.intp)).tolist():
            phi = np.ones(lay.count(i), dtype=bool)
            for c in given:
                phi &= lay.clause_holds(c, i, lay.satisfies(c))
            if not phi[0]:
                continue
            own = np.ones(lay.count(i), dtype=bool)
            for c in h.clauses:
                own &= lay.clause_own(c, i)
            # a rule placing the class among fixed objects alone: the habit of touching fixed objects
            w = lay.weights(i, fixed_only=all(l.target in fixed and not l.negated for c in h.clauses
                                              for l in c.literals))
            ok = bool(own[0])
            sat += ok
            viol += not ok
            total += object_log_ratio(m_c=float(w[phi & own].sum()), m_phi=float(w[phi].sum()), satisfied=ok,
                                      noise=s.noise)
    return total * (0.5 if _converse_pair(h) else 1.0), sat, viol


def _converse_pair(h: Hypothesis) -> bool:
    """A clause of h has a literal about its own class and the same literal facing the other way."""
    flip = {"N": "S", "S": "N", "E": "W", "W": "E"}
    own = [l for c in h.clauses for l in c.literals if l.target == l.related]
    return any(Literal(l.kind, flip[l.direction], l.related, l.target, l.negated) in own for l in own)


def _layouts(demos, habit: float | None = None):
    step = grid_step(list(demos), 48)
    layouts = [Layout(d, step) for d in demos]
    rho = estimate_habit(layouts) if habit is None else habit
    rho_fixed = estimate_habit(layouts, fixed_only=True) if habit is None else habit
    for lay in layouts:
        lay.habit, lay.habit_fixed = rho, rho_fixed
    return layouts


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4, 7])
def test_the_packed_score_is_the_per_object_score(seed):
    styles = ("uniform", "projection", "tidy", "sequential", "jittered")
    case = generate_case(seed, style=styles[seed % 5], demos=8, noise=("none", "move")[seed % 2])
    fixed = frozenset(o.cls for d in case.demos for o in d.objects if o.fixed)
    movable = sorted({o.cls for d in case.demos for o in d.objects if not o.fixed})
    every = sorted({o.cls for d in case.demos for o in d.objects})
    cands = robust_candidates(case.demos, Template.named("paper").with_negation(False), movable, every, 3, 1)
    rng = random.Random(seed)
    s = BayesSettings()
    for habit in (None, 0.0):
        layouts = _layouts(case.demos, habit)
        cache: dict = {}
        for _ in range(25):
            h = Hypothesis(tuple(rng.sample(cands, 1 if rng.random() < 0.7 else 2)), "clause")
            if len({c.literals[0].related for c in h.clauses}) > 1:
                continue
            accepted = rng.sample(cands, min(len(cands), rng.randint(0, 6)))
            got = score(h, accepted, layouts, fixed, s, cache)
            total, sat, viol = plain_score(h, accepted, layouts, fixed, s)
            assert (got.satisfied, got.violating) == (sat, viol)
            assert math.isclose(got.log_ratio, total, rel_tol=1e-9, abs_tol=1e-9) or got.log_ratio == total


@st.composite
def scenes(draw):
    objs = [Box("floor", "Floor", 4.0, 0.5, 8.0, 1.0, fixed=True)]
    for k in range(draw(st.integers(1, 6))):
        w, hgt = draw(st.sampled_from([(1.0, 1.0), (2.0, 1.0), (1.0, 3.0)]))
        x = draw(st.integers(int(w), int(16 - w))) / 2
        y = draw(st.integers(2 + int(hgt), int(16 - hgt))) / 2
        objs.append(Box(f"o{k}", draw(st.sampled_from(["A", "B"])), x, y, w, hgt))
    return Scene(Space(0, 0, 8, 8), tuple(objs))


LITERALS = st.builds(Literal, st.sampled_from(["DR", "EC"]), st.sampled_from("NSEW"), st.just("A"),
                     st.sampled_from(["A", "B", "Floor"]), st.booleans())


@settings(max_examples=80, deadline=None)
@given(st.lists(scenes(), min_size=1, max_size=4), st.lists(LITERALS, min_size=1, max_size=3),
       st.lists(st.lists(st.builds(Literal, st.sampled_from(["DR", "EC"]), st.sampled_from("NSEW"),
                                   st.sampled_from(["A", "B"]), st.sampled_from(["A", "B", "Floor"])),
                         min_size=1, max_size=2), max_size=3),
       st.sampled_from([0.0, 0.4]))
def test_packed_and_plain_agree_on_small_scenes(demos, lits, given_lits, habit):
    """Runs that do not fill whole words, classes some demonstrations lack, given clauses about either class."""
    layouts = _layouts(demos, habit)
    fixed = frozenset({"Floor"})
    h = Hypothesis((Clause(tuple(lits)),), "clause")
    accepted = [Clause(tuple(g)) for g in given_lits if len({l.related for l in g}) == 1]
    s = BayesSettings()
    got = score(h, accepted, layouts, fixed, s, {})
    total, sat, viol = plain_score(h, accepted, layouts, fixed, s)
    assert (got.satisfied, got.violating) == (sat, viol)
    assert got.log_ratio == pytest.approx(total, rel=1e-9, abs=1e-9)


def test_runs_are_padded_to_whole_words_and_start_with_the_own_place():
    scene = Scene(Space(0, 0, 8, 8), (Box("a", "A", 1.0, 1.0, 2.0, 2.0), Box("b", "A", 6.0, 6.0, 1.0, 1.0)))
    lay = _layouts([scene], 0.0)[0]
    cp = ClassPlaces([lay], "A")
    assert cp.start.tolist() == [0, -(-lay.count(0) // 64)]
    lit = Literal("DR", "E", "A", "A")
    bits = cp.literal(lit)
    assert cp.first(bits).tolist() == [bool(lay.own(lit, 0)[0]), bool(lay.own(lit, 1)[0])]
    assert cp.popcount(bits).tolist() == [int(lay.own(lit, 0).sum()), int(lay.own(lit, 1).sum())]


@settings(max_examples=120, deadline=None)
@given(scenes(), st.builds(Literal, st.sampled_from(["DR", "EC"]), st.sampled_from("NSEW"), st.just("A"),
                           st.sampled_from(["A", "B", "Floor"]), st.booleans()),
       st.sampled_from([0.0, 0.25]), st.sampled_from([0.5, 1.0]))
def test_grid_readings_on_the_axes_are_the_relations_at_every_place(scene, lit, tol, step):
    """Layout.read_grid (per-axis tests, combined) against the vectorised relation at each grid place."""
    from parcc.geometry import PARCC_VECTOR, Boxes

    scene = Scene(scene.space, scene.objects, tol)
    lay = Layout(scene, step)
    for w, h in {(o.width, o.height) for o in scene.objects if not o.fixed}:
        g = lay.grid(w, h)
        b = lay.by_class.get(lit.target, np.zeros(0, np.intp))
        if lit.target == lit.related and b.size:
            b = b[1:]                              # some object of the class left out, as for its own reading
        got = lay.read_grid(lit, w, h, b)
        if b.size == 0:
            want = np.full(g.xmin.size, lit.kind == "DR")
        else:
            tb = lay.boxes.take(b)
            rel = PARCC_VECTOR[(lit.kind, lit.direction)](Boxes(*(v[:, None] for v in g)),
                                                          Boxes(*(v[None, :] for v in tb)), lay.t)
            want = rel.all(axis=1) if lit.kind == "DR" else rel.any(axis=1)
        assert np.array_equal(got, ~want if lit.negated else want)


def test_a_relation_that_keeps_a_clause_for_both_its_ends_is_counted_once():
    """``EC_E(A, A) | EC_W(A, A)``: one contact keeps it for the A on the east and for the one on the
    west; read object by object, that contact is counted for each, so the clause's evidence is halved.
    One-sided clauses, and pairs about another class, are not."""
    from parcc.infer.search import _shared
    from parcc.logic.parser import parse_clause

    def h(text: str) -> Hypothesis:
        return Hypothesis((parse_clause(text),), "clause")

    assert _shared(h("EC_E(A, A) | EC_W(A, A)")) == 0.5
    assert _shared(h("DR_N(A, A) | DR_S(A, A) | EC_N(A, B)")) == 0.5
    assert _shared(h("EC_N(A, A) | EC_N(A, Floor)")) == 1.0        # a stack: a on b keeps it for a only
    assert _shared(h("EC_E(A, B) | EC_W(A, B)")) == 1.0            # b is of another class
    assert _shared(h("EC_E(A, A) | DR_W(A, A)")) == 1.0            # not one relation read both ways
    from parcc.infer.search import never_touches
    assert _shared(never_touches("A", "A", 3.0)) == 0.5             # "no A touches another A", from both ends
    assert _shared(never_touches("A", "B", 3.0)) == 1.0
    pairs = [Scene(Space(0, 0, 8, 8), (Box("floor", "Floor", 4.0, 0.5, 8.0, 1.0, fixed=True),
                                       Box("a", "A", 2.0 + k, 3.0, 2.0, 1.0), Box("b", "A", 4.0 + k, 3.0, 2.0, 1.0)))
             for k in range(3)]
    layouts = _layouts(pairs, 0.0)
    s = BayesSettings()
    both = score(h("EC_E(A, A) | EC_W(A, A)"), [], layouts, frozenset({"Floor"}), s, {})
    east = score(h("EC_E(A, A)"), [], layouts, frozenset({"Floor"}), s, {})
    total, sat, _ = plain_score(h("EC_E(A, A) | EC_W(A, A)"), [], layouts, frozenset({"Floor"}), s)
    assert both.satisfied == sat == 6 and both.log_ratio == pytest.approx(total)
    assert both.log_ratio > 0 and east.violating == 3      # the pair rule has its evidence, halved


def _plain_rows(cp: ClassPlaces, read) -> np.ndarray:
    """``read(d, i)`` for every object of ``cp``, packed as ClassPlaces packs its rows (the per-object reading)."""
    buf = np.zeros(cp.n_words * 64, dtype=bool)
    for k, (d, i) in enumerate(cp.objects):
        v = read(d, i)
        s = int(cp.start[k]) * 64
        buf[s:s + v.size] = v
    return np.packbits(buf, bitorder="little").view(np.uint64)


def _check_axes_readings(layouts, lits, clauses):
    """Every literal and clause read on the axes for all objects at once against Layout's one object at a time."""
    for cls in sorted({c for lay in layouts for c in lay.by_class if not lay.scene.objects[lay.by_class[c][0]].fixed}):
        cp = ClassPlaces(layouts, cls)
        for lit in lits:
            lit = Literal(lit.kind, lit.direction, cls, lit.target, lit.negated)
            want = _plain_rows(cp, lambda d, i, lit=lit: layouts[d].own(lit, i))
            assert np.array_equal(cp.literal(lit), want), lit
        for c in clauses:
            held = {d: lay.satisfies(c) for d, lay in enumerate(layouts)}
            plain = Layout.clause_holds if c.literals[0].related == cls else Layout.others_hold
            want = _plain_rows(cp, lambda d, i, c=c, held=held, plain=plain: plain(layouts[d], c, i, held[d]))
            assert np.array_equal(cp.holds(c, held.__getitem__), want), (c, cls)


@st.composite
def mixed_scenes(draw):
    """Scenes with objects of several sizes per class, off the half-unit grid at times, and a tolerance."""
    objs = [Box("floor", "Floor", 4.0, 0.5, 8.0, 1.0, fixed=True), Box("post", "Post", 7.5, 4.0, 1.0, 2.0, fixed=True)]
    for k in range(draw(st.integers(1, 7))):
        w, hgt = draw(st.sampled_from([(1.0, 1.0), (2.0, 1.0), (1.0, 3.0), (1.5, 0.5)]))
        x = draw(st.integers(int(2 * w), int(16 - 2 * w))) / 4
        y = draw(st.integers(4 + int(2 * hgt), int(32 - 2 * hgt))) / 4
        objs.append(Box(f"o{k}", draw(st.sampled_from(["A", "B"])), x, y, w, hgt))
    return Scene(Space(0, 0, 8, 8), tuple(objs), draw(st.sampled_from([0.0, 0.05, 0.25])))


ANY_LITERAL = st.builds(Literal, st.sampled_from(["DR", "EC"]), st.sampled_from("NSEW"), st.just("A"),
                        st.sampled_from(["A", "B", "Floor", "Post"]), st.booleans())
ANY_CLAUSE = st.lists(st.builds(Literal, st.sampled_from(["DR", "EC"]), st.sampled_from("NSEW"),
                                st.sampled_from(["A", "B"]), st.sampled_from(["A", "B", "Floor"]), st.booleans()),
                      min_size=1, max_size=3)


@settings(max_examples=100, deadline=None)
@given(st.lists(mixed_scenes(), min_size=1, max_size=4), st.lists(ANY_LITERAL, min_size=1, max_size=4),
       st.lists(ANY_CLAUSE, max_size=3), st.sampled_from([0.5, 1.0]))
def test_readings_on_the_axes_are_the_per_object_readings(demos, lits, clauses, step):
    """ClassPlaces reads every object at once (shared grids, bitmasks over targets); Layout one at a time."""
    layouts = [Layout(d, step) for d in demos]
    clauses = [Clause(tuple(Literal(l.kind, l.direction, c[0].related, l.target, l.negated) for l in c))
               for c in clauses]
    _check_axes_readings(layouts, lits, clauses)


def test_readings_on_the_axes_with_more_than_64_targets():
    """Bitmasks of more than one word: 70 As and 66 Bs in a row, touching, in two demonstrations."""
    rng = random.Random(3)
    demos = []
    for shift in (0.0, 0.5):
        objs = [Box("floor", "Floor", 40.0, 0.5, 80.0, 1.0, fixed=True)]
        objs += [Box(f"a{k}", "A", 0.5 + k + shift, 1.5, 1.0, 1.0) for k in range(70)]
        objs += [Box(f"b{k}", "B", 0.5 + k, 2.5 + rng.choice([0.0, 0.5]), 1.0, 1.0) for k in range(66)]
        demos.append(Scene(Space(0, 0, 80, 6), tuple(objs)))
    layouts = [Layout(d, 1.0, cells=16) for d in demos]
    lits = [Literal(k, d, "A", t) for k in ("DR", "EC") for d in "NSEW" for t in ("A", "B")]
    clauses = [Clause((Literal("EC", "N", "B", "A"),)),
               Clause((Literal("EC", "E", "A", "A"), Literal("EC", "W", "A", "A"))),
               Clause((Literal("DR", "N", "B", "A"), Literal("EC", "S", "B", "B", True))),
               # one DR or one negated EC about another class: "the others keep it" read on the shared grid
               Clause((Literal("DR", "N", "B", "A"),)), Clause((Literal("EC", "S", "B", "A", True),))]
    _check_axes_readings(layouts, lits, clauses)


@pytest.mark.parametrize("seed", [0, 5, 11])
def test_contact_on_the_axes_is_the_relation_at_every_place(seed):
    """Layout.contact / contact_fixed (per-axis tables, counted per size) against EC on every side at every place."""
    from parcc.geometry import PARCC_VECTOR, Boxes

    case = generate_case(seed, style=("tidy", "jittered", "projection")[seed % 3], demos=4)
    for lay in _layouts(case.demos, 0.0):
        fixed = np.array([o.fixed for o in lay.scene.objects])
        for i in lay.movable:
            p = lay.places(i)
            rel = np.zeros((p.xmin.size, lay.n), dtype=bool)
            for d in "NSEW":
                rel |= PARCC_VECTOR[("EC", d)](Boxes(*(v[:, None] for v in p)), Boxes(*(v[None, :] for v in lay.boxes)),
                                               lay.t)
            others = np.arange(lay.n) != i
            assert np.array_equal(lay.contact(i), rel[:, others].any(axis=1))
            assert np.array_equal(lay.contact_fixed(i), rel[:, others & fixed].any(axis=1))


@settings(max_examples=100, deadline=None)
@given(st.lists(mixed_scenes(), min_size=1, max_size=3), st.sampled_from([0.5, 1.0]))
def test_contacts_of_a_size_at_once_are_the_per_object_contacts(demos, step):
    """Layout.contacts (counts on the axes, every object of a size at once) against contact / contact_fixed one
    object at a time, fixed objects too; and ClassPlaces' packed contact rows against the per-object ones."""
    layouts, plain = [Layout(d, step) for d in demos], [Layout(d, step) for d in demos]
    for lay, ref in zip(layouts, plain, strict=True):
        every = np.arange(lay.n, dtype=np.intp)
        for pos in lay.sizes(every):
            ids = every[pos]
            for fixed_only in (False, True):
                want = [ref.contact_fixed(i) if fixed_only else ref.contact(i) for i in ids.tolist()]
                assert np.array_equal(lay.contacts(ids, fixed_only), np.array(want)), (ids, fixed_only)
    for cls in sorted({o.cls for d in demos for o in d.objects if not o.fixed}):
        cp = ClassPlaces(layouts, cls)
        assert np.array_equal(cp.contact, _plain_rows(cp, lambda d, i: plain[d].contact(i)))
        assert np.array_equal(cp.contact_fixed, _plain_rows(cp, lambda d, i: plain[d].contact_fixed(i)))
        assert np.array_equal(cp.valid, _plain_rows(cp, lambda d, i: np.ones(plain[d].count(i), dtype=bool)))


@settings(max_examples=100, deadline=None)
@given(st.lists(mixed_scenes(), min_size=1, max_size=4), st.lists(ANY_CLAUSE, min_size=1, max_size=4),
       st.sampled_from([0.5, 1.0]))
def test_objects_keeping_a_clause_as_placed_packed_and_plain(demos, clauses, step):
    """The search reads which objects keep a clause as placed off the packed own places (when its cache holds
    the class's ClassPlaces), every demonstration at once; Layout.satisfies one demonstration at a time."""
    from parcc.infer.search import _places, _satisfying

    layouts = [Layout(d, step) for d in demos]
    cache: dict = {}
    for c in clauses:
        c = Clause(tuple(Literal(l.kind, l.direction, c[0].related, l.target, l.negated) for l in c))
        _places(layouts, c.literals[0].related, cache)
        packed = _satisfying(layouts, c, cache)
        for d, lay in enumerate(layouts):
            assert np.array_equal(packed(d), lay.satisfies(c)), (c, d)
            assert packed(d).dtype == lay.satisfies(c).dtype


@settings(max_examples=60, deadline=None)
@given(st.lists(scenes(), min_size=1, max_size=3), st.lists(LITERALS, min_size=1, max_size=2))
def test_kin_shares_are_the_per_object_shares_of_places_touching_their_class(demos, lits):
    """ClassPlaces.kin_shares against each object read alone: its places touching another object of its class
    (Layout.touching), the share of them a clause keeps, or its own place's; the uniform share where it has
    none."""
    layouts = _layouts(demos)
    cp = ClassPlaces(layouts, "A")
    c = Clause(tuple(lits))
    bits = cp.clause(c)
    got, own = cp.kin_shares(bits), cp.kin_shares()
    for k, (d, i) in enumerate(cp.objects):
        lay = layouts[d]
        kin = [j for j in lay.by_class["A"].tolist() if j != i]
        near = (lay.touching(i, lay.boxes.take(np.array(kin, dtype=np.intp))).any(axis=1) if kin
                else np.zeros(lay.count(i), dtype=bool))
        keeps = lay.clause_own(c, i)
        if near.any():
            assert got[k] == pytest.approx((keeps & near).sum() / near.sum())
            assert own[k] == pytest.approx(near[0] / near.sum())
        else:
            assert got[k] == pytest.approx(keeps.sum() / lay.count(i))
            assert own[k] == pytest.approx(1 / lay.count(i))
