"""The Markov-chain sampler of arrangements: uniform on feasible sets that can be counted."""

from __future__ import annotations

import itertools
from collections import Counter

import pytest
from scipy.stats import chisquare

from parcc import Box, Scene, Space, holds, parse
from parcc.plan.sample import Mixing, effective_sample_size, sample, split_rhat

TINY = Scene(Space(0, 0, 3, 3), (Box("a", "A", 0, 0, 1, 1), Box("b", "B", 0, 0, 1, 1)))


def _feasible(spec, inv: Scene) -> list[tuple]:
    """Every arrangement of the 1 × 1 movable objects on the unit grid: overlap-free, satisfying ``spec``."""
    f = parse(spec)
    movable = [i for i, o in enumerate(inv.objects) if not o.fixed]
    cells = [(x, y) for x in range(int(inv.space.xmax)) for y in range(int(inv.space.ymax))]
    out = []
    for pos in itertools.product(cells, repeat=len(movable)):
        objs = list(inv.objects)
        for i, (x, y) in zip(movable, pos, strict=True):
            objs[i] = objs[i].moved(x + 0.5, y + 0.5)
        s = inv.with_objects(objs)
        if len(set(pos)) == len(pos) and not any(
            o.fixed and min(o.xmax, x + 1) > max(o.xmin, x) and min(o.ymax, y + 1) > max(o.ymin, y)
            for o in s.objects for (x, y) in pos
        ) and holds(f, s):
            out.append(pos)
    return out


def _state(s: Scene) -> tuple:
    return tuple((int(o.xmin), int(o.ymin)) for o in s.objects if not o.fixed)


@pytest.mark.parametrize("spec, inv", [
    ("DR_N(A, B)", TINY),                         # order: 27 arrangements
    ("EC_N(A, B)", TINY),                         # a stack of two: moves only as a whole (translation)
    ("EC_N(A, B) | EC_E(A, B)", TINY),            # contact in one of two directions
    ("EC_N(A, Floor) | EC_N(A, A)", Scene(Space(0, 0, 3, 3), (
        Box("floor", "Floor", 1.5, 0.5, 3, 1, fixed=True), Box("a1", "A", 0, 0, 1, 1), Box("a2", "A", 0, 0, 1, 1)))),
    # unit rules about fixed objects narrow the uniform proposals (Hastings must use the narrowed domain)
    ("EC_N(B, Floor)\nDR_N(A, Floor)\nDR_W(A, Wall)", Scene(Space(0, 0, 4, 3), (
        Box("floor", "Floor", 2, 0.5, 4, 1, fixed=True), Box("wall", "Wall", 3.5, 2, 1, 2, fixed=True),
        Box("a", "A", 0, 0, 1, 1), Box("b", "B", 0, 0, 1, 1)))),
])
def test_samples_are_uniform_over_a_feasible_set_counted_by_enumeration(spec, inv):
    feasible = _feasible(spec, inv)
    assert 4 <= len(feasible) <= 40
    s = sample(spec, inv, 400, chains=2, burn_in=50, thin=50, seed=3)
    assert s.ok and len(s.scenes) == 400 and isinstance(s.mixing, Mixing)
    assert all(holds(parse(spec), x) for x in s.scenes)
    counts = Counter(_state(x) for x in s.scenes)
    assert set(counts) <= set(feasible)
    assert chisquare([counts[p] for p in feasible]).pvalue > 0.001
    assert s.mixing.rhat < 1.1 and 0 < s.mixing.acceptance < 1


def test_the_check_has_power_the_planners_first_solutions_are_not_uniform():
    from parcc.plan import plan

    feasible = _feasible("DR_N(A, B)", TINY)
    counts = Counter(_state(plan("DR_N(A, B)", TINY, seed=k, effort=0).scenes[0]) for k in range(108))
    assert chisquare([counts[p] for p in feasible]).pvalue < 0.001


def test_same_seed_same_samples_and_the_diagnostics_flag_stuck_chains():
    a = sample("DR_N(A, B)", TINY, 6, seed=5)
    b = sample("DR_N(A, B)", TINY, 6, seed=5)
    assert [_state(x) for x in a.scenes] == [_state(x) for x in b.scenes]
    assert split_rhat([[0.0] * 10 + [1.0] * 10, [5.0] * 20]) > 1.5
    assert effective_sample_size([[0.0, 1.0] * 50]) > 50          # anti-correlated: as good as independent
    assert effective_sample_size([[float(i // 25) for i in range(100)]]) < 20   # slow drift


def test_an_infeasible_spec_returns_the_planners_status():
    s = sample("EC_N(A, B)\nEC_S(A, B)", TINY, 2)
    assert not s.ok and s.status == "infeasible" and s.scenes == []
