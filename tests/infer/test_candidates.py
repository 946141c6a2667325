"""Algorithm 1's search on bitsets against its definition, and the one-pass robust candidates against the loop.

``minimal_covers`` and ``spared_minimal_covers`` are checked against a direct
enumeration with itertools on random truth tables; ``robust_candidates``
(one search with a spared demonstration) against ``leave_out_candidates``
(Algorithm 1 once per demonstration left out) on generated cases, clause for
clause and in the same order.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from parcc.fidelity.generate import generate_case
from parcc.infer.candidates import minimal_covers, spared_minimal_covers
from parcc.infer.conditional import leave_out_candidates, robust_candidates
from parcc.infer.templates import Template


def _covers(m: np.ndarray, idx, cols) -> bool:
    return bool(np.logical_or.reduce(m[list(idx)][:, cols], axis=0).all()) if len(cols) else True


def _minimal(m: np.ndarray, cols, max_length: int) -> set[tuple[int, ...]]:
    """Every set of ≤ max_length rows covering the columns ``cols``, none of whose proper subsets does."""
    out = set()
    for n in range(1, max_length + 1):
        for idx in combinations(range(m.shape[0]), n):
            if _covers(m, idx, cols) and not any(
                    _covers(m, sub, cols) for k in range(1, n) for sub in combinations(idx, k)):
                out.add(idx)
    return out


@st.composite
def tables(draw):
    scenes = draw(st.lists(st.integers(1, 4), min_size=1, max_size=5))      # objects per scene
    scene_of = np.repeat(np.arange(len(scenes)), scenes)
    L = draw(st.integers(1, 7))
    p = draw(st.sampled_from([0.3, 0.6, 0.85]))
    bits = draw(st.lists(st.floats(0, 1), min_size=L * scene_of.size, max_size=L * scene_of.size))
    m = np.array(bits).reshape(L, scene_of.size) < p
    allowed = np.array(draw(st.lists(st.booleans(), min_size=len(scenes), max_size=len(scenes))))
    return m, scene_of, allowed


@settings(max_examples=300, deadline=None)
@given(tables(), st.integers(1, 4))
def test_minimal_covers_are_the_minimal_covering_sets(table, max_length):
    m, _, _ = table
    got = minimal_covers(m, max_length)
    assert set(got) == _minimal(m, np.arange(m.shape[1]), max_length)
    assert got == sorted(got, key=lambda s: (len(s), s))


@settings(max_examples=300, deadline=None)
@given(tables(), st.integers(1, 4))
def test_spared_covers_are_the_union_of_the_minimal_covers_with_one_scene_left_out(table, max_length):
    m, scene_of, allowed = table
    spare = np.where(allowed[scene_of], scene_of, -1)
    every = np.arange(m.shape[1])
    want = {(idx, -1) for idx in _minimal(m, every, max_length)}
    for s in np.flatnonzero(allowed):
        cols = np.flatnonzero(scene_of != s)
        want |= {(idx, int(s)) for idx in _minimal(m, cols, max_length) if not _covers(m, idx, every)}
    got = spared_minimal_covers(m, spare, max_length)
    assert set(got) == want
    assert len(got) == len(want)


@pytest.mark.parametrize("seed", range(8))
def test_robust_candidates_equal_the_leave_one_out_loop(seed):
    styles = ("uniform", "projection", "tidy", "sequential", "jittered")
    case = generate_case(seed, style=styles[seed % 5], demos=8, noise=("none", "move", "missing", "extra")[seed % 4])
    tpl = Template.named("paper").with_negation(False)
    movable = sorted({o.cls for d in case.demos for o in d.objects if not o.fixed})
    every = sorted({o.cls for d in case.demos for o in d.objects})
    assert robust_candidates(case.demos, tpl, movable, every, 3, 1) == \
        leave_out_candidates(case.demos, tpl, movable, every, 3, 1)


@pytest.mark.parametrize("kept", [1, 2, 3])
def test_a_class_in_few_demonstrations_is_spared_as_the_loop_spares_it(kept):
    """In two demonstrations, leaving one out would leave the class one: neither path does; from three, both do."""
    case = generate_case(1, style="uniform", demos=8, noise="none")
    movable = sorted({o.cls for d in case.demos for o in d.objects if not o.fixed})
    rare = movable[0]
    demos = list(case.demos[:kept]) + [d.with_objects([o for o in d.objects if o.cls != rare])
                                       for d in case.demos[kept:]]
    tpl = Template.named("paper").with_negation(False)
    every = sorted({o.cls for d in demos for o in d.objects})
    assert robust_candidates(demos, tpl, movable, every, 3, 1) == leave_out_candidates(demos, tpl, movable, every, 3, 1)


# --- idle literals: a disjunction's literal that keeps objects only where its target is absent ---

from parcc import Box, Scene, Space  # noqa: E402
from parcc.infer.candidates import idle_literals, without_idle  # noqa: E402
from parcc.infer.truth import ObjectTruth  # noqa: E402
from parcc.logic.ast import Clause, Literal  # noqa: E402
from parcc.logic.semantics import literal_holds  # noqa: E402

_SPACE = Space(0, 0, 8, 8)


@st.composite
def class_scenes(draw):
    """1 to 4 scenes of 0 to 4 objects of classes A, B and C on a unit grid (some classes absent)."""
    out = []
    for _ in range(draw(st.integers(1, 4))):
        objs = []
        for k in range(draw(st.integers(0, 4))):
            objs.append(Box(f"o{k}", draw(st.sampled_from("ABC")), draw(st.integers(1, 7)) + 0.0,
                            draw(st.integers(1, 7)) + 0.0, 1.0, 1.0))
        out.append(Scene(_SPACE, tuple(objs)))
    return out


_LITS = st.builds(Literal, st.sampled_from(["DR", "EC"]), st.sampled_from("NSEW"), st.just("A"),
                  st.sampled_from("ABC"), st.booleans())


def _idle_by_definition(c: Clause, scenes) -> set[Literal]:
    """Literal by literal, object by object, with the evaluator."""
    idle = set()
    for lit in c.literals:
        used = False
        for s in scenes:
            for a in s.objects:
                if a.cls != lit.related or not literal_holds(lit, a, s):
                    continue
                alone = not any(literal_holds(o, a, s) for o in c.literals if o != lit)
                present = any(b.cls == lit.target and b is not a for b in s.objects)
                vacuous = not present and (lit.kind == "DR") != lit.negated
                used |= alone and not vacuous
        if not used:
            idle.add(lit)
    return idle


@settings(max_examples=200, deadline=None)
@given(class_scenes(), st.lists(_LITS, min_size=2, max_size=3, unique=True))
def test_idle_literals_match_their_definition(scenes, lits):
    c = Clause(tuple(lits))
    if not any(o.cls == "A" for s in scenes for o in s.objects):
        return      # no object of the related class: no truth vector to read
    assert set(idle_literals(c, ObjectTruth(scenes))) == _idle_by_definition(c, scenes)


def test_a_literal_true_only_where_its_target_is_absent_is_idle():
    # Two screens: on the first, the card sits between two ads (it breaks "north or south of every ad") and
    # there is no button, so "east of every button" keeps it vacuously; on the second, with a button, one card
    # is north and one south of the ad.
    col = lambda *ys: tuple(Box(f"{c}{i}", c, 4.0, y, 6.0, 1.0) for i, (c, y) in enumerate(ys))  # noqa: E731
    first = Scene(_SPACE, col(("ad", 1.0), ("card", 3.0), ("ad", 5.0)))
    second = Scene(_SPACE, col(("card", 6.0), ("ad", 4.0), ("button", 2.0), ("card", 0.6)))
    c = Clause((Literal("DR", "N", "card", "ad"), Literal("DR", "S", "card", "ad"),
                Literal("DR", "E", "card", "button")))
    truth = ObjectTruth([first, second])
    assert idle_literals(c, truth) == (Literal("DR", "E", "card", "button"),)
    assert without_idle([c, Clause(c.literals[:2])], truth) == [Clause(c.literals[:2])]
    # With a button beside the card on the first screen, the same literal says where the card went.
    first = Scene(_SPACE, (*first.objects, Box("b", "button", 0.5, 3.0, 1.0, 1.0)))
    c2 = Clause(c.literals[:2] + (Literal("DR", "E", "card", "button"),))
    assert idle_literals(c2, ObjectTruth([first, second])) == ()
