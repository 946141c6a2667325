"""Infeasible plans name the conjuncts that cannot hold together."""

from __future__ import annotations

import pytest

from parcc import parse
from parcc.plan import plan

from .helpers import inventory

AB = [{"class": "A", "width": 1, "height": 1, "count": 2}, {"class": "B", "width": 1, "height": 1, "count": 2}]


def core_of(text, objects=AB, **kw):
    res = plan(parse(text), inventory(objects=objects), time_limit=5, **kw)
    assert res.status == "infeasible" and not res.ok and not res.scenes
    return sorted(str(c) for c in res.core), res


def test_north_and_south_of_the_same_class():
    core, res = core_of("DR_E(B, A) | DR_N(B, A)\nDR_N(A, B)\nEC_N(B, B) | EC_S(B, B)\nDR_S(A, B)")
    assert core == ["DR_N(A, B)", "DR_S(A, B)"]
    assert res.core_minimal
    d = res.to_dict()
    assert d["status"] == "infeasible" and sorted(d["core"]) == core


def test_a_contact_with_a_missing_class():
    core, _ = core_of("DR_N(A, B)\nEC_N(A, C)")
    assert core == ["EC_N(A, C)"]


def test_three_way_conflict_is_kept_whole():
    # A east of B, B east of C, C east of A: a cycle; no two of them conflict.
    objs = AB + [{"class": "C", "width": 1, "height": 1}]
    core, res = core_of("DR_E(A, B)\nDR_E(B, C)\nDR_E(C, A)\nDR_N(A, A) | DR_S(A, A)", objs)
    assert core == ["DR_E(A, B)", "DR_E(B, C)", "DR_E(C, A)"]
    assert res.core_minimal


def test_conflict_through_the_space():
    # Two As stacked in contact need 2 cells of height; the space has 1.
    objs = [{"class": "A", "width": 1, "height": 1, "count": 2}]
    space = {"xmin": 0, "ymin": 0, "xmax": 5, "ymax": 1}
    res = plan(parse("EC_N(A, A) | EC_S(A, A)\nDR_E(A, A) | DR_W(A, A)"), inventory(space, objs), time_limit=5)
    assert res.status == "infeasible"
    assert [str(c) for c in res.core] == ["EC_N(A, A) | EC_S(A, A)"]


def test_objects_that_do_not_fit():
    objs = [{"class": "A", "width": 3, "height": 3, "count": 12}]
    res = plan(parse("DR_N(A, A) | DR_S(A, A)"), inventory(objects=objs), time_limit=5)
    assert res.status == "infeasible" and res.core == ()
    assert "do not fit" in res.message
    big = plan(parse("DR_N(A, A)"), inventory(objects=[{"class": "A", "width": 11, "height": 1}]), time_limit=5)
    assert big.status == "infeasible" and "does not fit inside the space" in big.message


@pytest.mark.parametrize("text", ["!DR_N(A, B) & DR_N(A, B)", "!(DR_N(A, B) | EC_W(A, B)) & (DR_N(A, B) | EC_W(A, B))"])
def test_general_formulas_report_their_conjuncts(text):
    core, _ = core_of(text)
    assert len(core) == 2
