"""Geometry: PARCC and RCC identities, and vectorised == scalar (SPEC.md §2)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from parcc import geometry as g
from parcc.scene import Box
from parcc.testing import TOLERANCES, box_pairs, boxes

tols = st.sampled_from(TOLERANCES)
RELS = [(k, d) for k in g.KINDS for d in g.DIRECTIONS]


def B(x, y, w, h):
    return Box("b", "A", x, y, w, h)


# -- the tables -------------------------------------------------------------------


def test_every_relation_in_every_table():
    assert set(g.PARCC_SCALAR) == set(g.PARCC_VECTOR) == set(RELS)
    assert set(g.RCC8) <= set(g.RCC_SCALAR)
    assert set(g.RCC_SCALAR) == {"C", "DC", "O", "DR", "EC", "PO", "EQ", "P", "PP", "TPP", "NTPP",
                                 "Pi", "PPi", "TPPi", "NTPPi"}


# -- examples straight from the SPEC table ------------------------------------------

# a spans y 6..8 over b spanning y 4..6; both span x 4..6.
A_ON_B = (B(5, 7, 2, 2), B(5, 5, 2, 2))


@pytest.mark.parametrize(
    "rel, a, b, expected",
    [
        (("DR", "N"), *A_ON_B, True),
        (("EC", "N"), *A_ON_B, True),
        (("DR", "S"), *A_ON_B, False),
        (("EC", "S"), *A_ON_B, False),
        # corner contact only: DR in both N and E, EC in none
        (("DR", "N"), B(7, 7, 2, 2), B(5, 5, 2, 2), True),
        (("DR", "E"), B(7, 7, 2, 2), B(5, 5, 2, 2), True),
        (("EC", "N"), B(7, 7, 2, 2), B(5, 5, 2, 2), False),
        (("EC", "E"), B(7, 7, 2, 2), B(5, 5, 2, 2), False),
        # a gap: DR but not EC
        (("DR", "W"), B(1, 5, 2, 2), B(5, 5, 2, 2), True),
        (("EC", "W"), B(1, 5, 2, 2), B(5, 5, 2, 2), False),
        (("EC", "W"), B(3, 5, 2, 2), B(5, 5, 2, 2), True),
        # overlapping: no DR
        (("DR", "N"), B(5, 5.5, 2, 2), B(5, 5, 2, 2), False),
    ],
)
def test_parcc_examples(rel, a, b, expected):
    assert g.PARCC_SCALAR[rel](a, b, 1e-9) is expected
    v = g.PARCC_VECTOR[rel](g.Boxes.of([a]), g.Boxes.of([b]), 1e-9)
    assert v.tolist() == [expected]


def test_tolerance_closes_a_small_gap():
    a, b = B(5, 7.1, 2, 2), B(5, 5, 2, 2)  # gap 0.1 above b
    assert not g.ec_n(a, b, 1e-9) and g.ec_n(a, b, 0.2)
    assert g.dr_n(a, b, 0.0)
    # overlap 0.1 is forgiven by the tolerance for DR
    c = B(5, 6.9, 2, 2)
    assert not g.dr_n(c, b, 1e-9) and g.dr_n(c, b, 0.2)


def test_ec_needs_a_shared_edge_longer_than_the_tolerance():
    a, b = B(6.5, 7, 2, 2), B(5, 5, 2, 2)  # share 0.5 of edge
    assert g.ec_n(a, b, 0.25) and not g.ec_n(a, b, 0.5)


def test_rcc8_examples():
    b = B(5, 5, 4, 4)
    cases = {
        "DC": B(10, 10, 1, 1), "EC": B(8, 5, 2, 2), "PO": B(7, 5, 2, 2), "EQ": B(5, 5, 4, 4),
        "TPP": B(4, 5, 2, 2), "NTPP": B(5, 5, 1, 1), "TPPi": B(5, 4, 6, 6), "NTPPi": B(5, 5, 6, 6),
    }
    for name, a in cases.items():
        assert g.rcc8(a, b) == name, name
        assert g.RCC8[int(g.rcc8_v(g.Boxes.of([a]), g.Boxes.of([b]))[0])] == name


def test_corner_contact_is_rcc_ec():
    assert g.rcc8(B(7, 7, 2, 2), B(5, 5, 2, 2)) == "EC"


# -- properties --------------------------------------------------------------------


@given(box_pairs(), tols)
def test_converses(pair, t):
    a, b = pair
    for kind in g.KINDS:
        for d in g.DIRECTIONS:
            assert g.PARCC_SCALAR[(kind, d)](a, b, t) == g.PARCC_SCALAR[(kind, g.OPPOSITE[d])](b, a, t)


@given(box_pairs(), tols)
def test_ec_implies_dr(pair, t):
    a, b = pair
    for d in g.DIRECTIONS:
        if g.PARCC_SCALAR[("EC", d)](a, b, t):
            assert g.PARCC_SCALAR[("DR", d)](a, b, t)


@given(box_pairs(), tols)
def test_ec_in_some_direction_is_rcc_ec(pair, t):
    a, b = pair
    if any(g.PARCC_SCALAR[("EC", d)](a, b, t) for d in g.DIRECTIONS):
        assert g.EC(a, b, t)
    if any(g.PARCC_SCALAR[("DR", d)](a, b, t) for d in g.DIRECTIONS):
        assert g.DR(a, b, t)


@given(box_pairs(), tols)
def test_exactly_one_rcc8_relation(pair, t):
    a, b = pair
    true = [r for r in g.RCC8 if g.RCC_SCALAR[r](a, b, t)]
    assert true == [g.rcc8(a, b, t)]


@given(box_pairs(), tols)
def test_rcc_identities(pair, t):
    a, b = pair
    R = {name: f(a, b, t) for name, f in g.RCC_SCALAR.items()}
    Rb = {name: f(b, a, t) for name, f in g.RCC_SCALAR.items()}
    assert R["DC"] == (not R["C"])
    assert R["DR"] == (not R["O"])
    assert R["EC"] == (R["C"] and not R["O"])
    assert R["PP"] == (R["TPP"] or R["NTPP"])
    assert R["P"] == (R["EQ"] or R["PP"])
    for x in ("P", "PP", "TPP", "NTPP"):
        assert R[x + "i"] == Rb[x], x
    for sym in ("C", "DC", "O", "DR", "EC", "PO", "EQ"):
        assert R[sym] == Rb[sym], sym
    if R["P"]:
        assert R["C"] and (R["O"] or R["EQ"])


@given(box_pairs())
def test_rcc_textbook_without_tolerance(pair):
    # With t = 0 on the exact grid the cascade agrees with the textbook definitions.
    a, b = pair
    ox, oy = g.overlap_x(a, b), g.overlap_y(a, b)
    assert g.C(a, b, 0.0) == (ox >= 0 and oy >= 0)
    assert g.O(a, b, 0.0) == (ox > 0 and oy > 0)
    inside = a.xmin >= b.xmin and a.xmax <= b.xmax and a.ymin >= b.ymin and a.ymax <= b.ymax
    assert g.P(a, b, 0.0) == inside


@given(st.lists(boxes(), min_size=1, max_size=6), st.lists(boxes(), min_size=1, max_size=6), tols)
def test_vector_equals_scalar_all_pairs(xs, ys, t):
    va, vb = g.Boxes.of(xs), g.Boxes.of(ys)
    a2 = g.Boxes(*(e[:, None] for e in va))
    b2 = g.Boxes(*(e[None, :] for e in vb))
    for rel in RELS:
        m = g.PARCC_VECTOR[rel](a2, b2, t)
        assert m.shape == (len(xs), len(ys))
        expected = [[g.PARCC_SCALAR[rel](a, b, t) for b in ys] for a in xs]
        assert m.tolist() == expected, rel
        assert g.relation(*rel, a2, b2, t).tolist() == expected
    codes = g.rcc8_v(a2, b2, t)
    assert [[g.RCC8[c] for c in row] for row in codes.tolist()] == [[g.rcc8(a, b, t) for b in ys] for a in xs]


@given(box_pairs(), tols)
def test_vector_equals_scalar_touching_pairs(pair, t):
    a, b = pair
    va, vb = g.Boxes.of([a]), g.Boxes.of([b])
    for rel in RELS:
        assert bool(g.PARCC_VECTOR[rel](va, vb, t)[0]) == g.PARCC_SCALAR[rel](a, b, t), rel
    assert g.RCC8[int(g.rcc8_v(va, vb, t)[0])] == g.rcc8(a, b, t)


def test_vector_tolerance_per_scene_broadcasts():
    a = g.Boxes.of([B(5, 7.1, 2, 2)] * 2)
    b = g.Boxes.of([B(5, 5, 2, 2)] * 2)
    assert g.ec("N", a, b, np.array([1e-9, 0.2])).tolist() == [False, True]


def test_boxes_from_centres_and_take():
    bx = g.Boxes.from_centres([1, 5], [2, 6], [2, 4], [2, 2])
    assert bx.xmin.tolist() == [0, 3] and bx.ymax.tolist() == [3, 7]
    assert bx.take([1]).xmax.tolist() == [7]


# -- the strategies reach the cases that matter ---------------------------------------------

from hypothesis import Phase, find, settings  # noqa: E402

# No shrinking: these only show that an example exists.
FIND = settings(max_examples=2000, phases=[Phase.generate], database=None)


@pytest.mark.parametrize("name", g.RCC8)
def test_box_pairs_reach_every_rcc8_relation(name):
    find(box_pairs(), lambda p: g.rcc8(p[0], p[1], 1e-9) == name, settings=FIND)


@pytest.mark.parametrize("rel", RELS)
def test_box_pairs_reach_every_parcc_relation_at_equality(rel):
    kind, d = rel
    edge = {"N": lambda a, b: a.ymin == b.ymax, "S": lambda a, b: a.ymax == b.ymin,
            "E": lambda a, b: a.xmin == b.xmax, "W": lambda a, b: a.xmax == b.xmin}[d]
    find(box_pairs(), lambda p: g.PARCC_SCALAR[rel](*p, 1e-9) and edge(*p), settings=FIND)


def test_box_pairs_reach_corner_contacts():
    find(box_pairs(), lambda p: g.rcc8(*p) == "EC" and not any(g.PARCC_SCALAR[("EC", d)](*p) for d in g.DIRECTIONS),
         settings=FIND)
