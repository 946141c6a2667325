"""The CP-SAT encoding agrees with the reference evaluator, relation by relation.

Each test pins every movable object of a random scene to where it is, asks
the solver for the booleans of many literals and formulas at once, and
compares them with :func:`parcc.holds` / :func:`literal_holds`: a
differential test of the two interpreters of the same AST.
"""

from __future__ import annotations

import random
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ortools.sat.python import cp_model

from parcc import holds
from parcc.geometry import DIRECTIONS, KINDS, PARCC_SCALAR
from parcc.logic.semantics import literal_holds
from parcc.plan.encode import RELATION_BOUNDS, Encoding
from parcc.plan.grid import Grid
from parcc.testing import formulas

from .helpers import all_literals, random_scene


def pinned(scene, step):
    movable = [i for i, o in enumerate(scene.objects) if not o.fixed]
    # One symmetry group per object: the pinned order need not be lexicographic.
    enc = Encoding(scene, movable, Grid(Fraction(step)), symmetry_groups={o.id: o.id for o in scene.objects})
    for it in enc.movable:
        enc.model.add(it.var[0] == round(Fraction(it.box.xmin) / Fraction(step)))
        enc.model.add(it.var[1] == round(Fraction(it.box.ymin) / Fraction(step)))
    return enc


def values(enc, lits):
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.max_time_in_seconds = 10
    assert solver.solve(enc.model) in (cp_model.OPTIMAL, cp_model.FEASIBLE)
    return [l if isinstance(l, bool) else bool(solver.boolean_value(l)) for l in lits]


def test_every_relation_has_an_encoding():
    assert set(RELATION_BOUNDS) == set(PARCC_SCALAR) == {(k, d) for k in KINDS for d in DIRECTIONS}


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("step,tolerance,fixed_share", [
    (1.0, 1e-9, 0.0), (0.5, 1e-9, 0.3), (1.0, 0.5, 0.3), (1.0, 0.0, 0.3), (0.5, 0.0, 0.0), (1.0, 1.0, 0.2)])
def test_literals_match_the_evaluator(seed, step, tolerance, fixed_share):
    scene = random_scene(random.Random(seed), step=step, tolerance=tolerance, fixed_share=fixed_share)
    enc = pinned(scene, step)
    cases = [(lit, it) for lit in all_literals(("A", "B", "C")) for it in enc.by_class.get(lit.related, ())]
    got = values(enc, [enc.literal(lit, it) for lit, it in cases])
    want = [literal_holds(lit, it.box, scene) for lit, it in cases]
    bad = [(str(l), it.box.id) for (l, it), g, w in zip(cases, got, want, strict=True) if g != w]
    assert not bad, bad[:5]
    # The reading is not trivially constant: both truth values occur.
    assert any(got) and not all(got)


@settings(max_examples=25)
@given(seed=st.integers(0, 10**6), fs=st.lists(formulas(("A", "B", "C"), max_leaves=5), min_size=1, max_size=8))
def test_formulas_match_the_evaluator(seed, fs):
    scene = random_scene(random.Random(seed), fixed_share=0.2)
    enc = pinned(scene, 1)
    got = values(enc, [enc.truth(f) for f in fs])
    assert got == [holds(f, scene) for f in fs]
