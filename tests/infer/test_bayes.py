"""The Bayesian method: q₀'s places against the evaluator, the likelihood against a closed form, the search."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from parcc import Box, Scene, Space, holds, load_scenes, parse
from parcc.errors import UsageError
from parcc.geometry import PARCC_SCALAR
from parcc.infer import infer
from parcc.infer.api import classes_of
from parcc.infer.bayes import HABIT_INTERVAL, infer_bayes, statements
from parcc.infer.model import BayesSettings, habit_log_ratio, object_log_ratio, rule_log_odds
from parcc.infer.positions import HABIT_GRID, Layout, estimate_habit
from parcc.infer.progress import Cancelled, Watch, watching
from parcc.infer.search import Hypothesis, habit_profile, kin_profile, never_touches, score
from parcc.infer.truth import ObjectTruth
from parcc.logic.ast import Clause, Literal, Spec
from parcc.logic.printer import to_text

SPACE = Space(0, 0, 6, 6)


@st.composite
def small_scenes(draw):
    """Scenes of 2 to 5 objects of classes A and B and a fixed Floor, on a half-unit grid."""
    objs = [Box("floor", "Floor", 3.0, 0.5, 6.0, 1.0, fixed=True)]
    n = draw(st.integers(2, 5))
    for k in range(n):
        w = draw(st.sampled_from([1.0, 2.0]))
        x = draw(st.integers(int(w), int(12 - w))) / 2
        y = draw(st.integers(3, 11)) / 2
        objs.append(Box(f"o{k}", draw(st.sampled_from(["A", "B"])), x, y, w, 1.0))
    return Scene(SPACE, tuple(objs))


LITERALS = st.builds(Literal, st.sampled_from(["DR", "EC"]), st.sampled_from("NSEW"), st.sampled_from(["A", "B"]),
                     st.sampled_from(["A", "B", "Floor"]), st.booleans())


@settings(max_examples=60)
@given(scene=small_scenes(), lit=LITERALS, data=st.data())
def test_places_agree_with_the_evaluator(scene, lit, data):
    lay = Layout(scene, 0.5)
    i = data.draw(st.sampled_from(lay.movable))
    places = lay.places(i)
    own = lay.own(lit, i)
    related = lay.by_class.get(lit.related, np.zeros(0, np.intp))
    who = related[related != i]
    others = lay.others(lit, i, who) if who.size else None
    for g in data.draw(st.lists(st.integers(0, lay.count(i) - 1), min_size=1, max_size=6)):
        o = scene.objects[i]
        moved = list(scene.objects)
        moved[i] = o.moved((places.xmin[g] + places.xmax[g]) / 2, (places.ymin[g] + places.ymax[g]) / 2)
        truth = ObjectTruth([scene.with_objects(moved)])
        ref = truth.vector(lit)
        order = list(lay.by_class.get(lit.related, []))
        if scene.objects[i].cls == lit.related:
            assert own[g] == ref[order.index(i)]
        if others is not None:
            for k, a in enumerate(who.tolist()):
                assert others[g, k] == ref[order.index(a)]


def test_places_keep_off_the_fixed_objects_and_include_the_demonstrated_one():
    scene = Scene(SPACE, (Box("floor", "Floor", 3.0, 0.5, 6.0, 1.0, fixed=True), Box("a", "A", 1.0, 1.5, 2.0, 1.0),
                          Box("b", "A", 4.0, 4.5, 2.0, 1.0)))
    lay = Layout(scene, 0.5)
    p = lay.places(1)
    assert (p.xmin[0], p.ymin[0]) == (0.0, 1.0)
    # centres 1..5 in x and 1.5..5.5 in y (off the floor) on a 0.5 grid: 9 x 9, those overlapping
    # the other A included (q₀ draws whole arrangements: one object's place is near uniform off
    # the fixed objects); and the demonstrated one
    assert lay.count(1) == 1 + 9 * 9
    assert not ((p.ymin < 1.0) & (p.ymax > 0.0)).any()


def test_the_likelihood_is_the_size_principle_on_one_object():
    # One 1x1 object on a 6x6 table above a floor: 36 - 6 = 30 places on a unit grid, 6 of them
    # resting on the floor.  Without noise, "rests on the floor" earns log(30 / 6).
    scene = Scene(SPACE, (Box("floor", "Floor", 3.0, 0.5, 6.0, 1.0, fixed=True), Box("a", "A", 2.5, 1.5, 1.0, 1.0)))
    lay = Layout(scene, 1.0)
    assert lay.count(1) == 1 + 30
    h = Hypothesis((Clause((Literal("EC", "N", "A", "Floor"),)),), "clause")
    s = BayesSettings(noise=0.0)
    x = score(h, [], [lay], frozenset({"Floor"}), s, {})
    assert math.isclose(x.log_ratio, math.log(31 / 7))    # the demonstrated place counts once more
    assert math.isclose(object_log_ratio(m_c=7 / 31, m_phi=1.0, satisfied=True, noise=0.0), math.log(31 / 7))
    # with noise, a breaking object costs about log η
    assert object_log_ratio(m_c=7 / 31, m_phi=1.0, satisfied=False, noise=0.02) < math.log(0.02) + 0.1


def test_a_clause_the_rest_implies_earns_nothing():
    assert object_log_ratio(m_c=0.3, m_phi=0.3, satisfied=True, noise=0.02) == 0.0


def test_the_prior_charges_per_literal():
    from parcc.infer.model import prior_cost

    s = BayesSettings(cost=2.5)
    assert prior_cost(3, s) == 7.5 and prior_cost(1, s) == 2.5


@pytest.fixture(scope="module")
def fruit(bench_dir):
    return load_scenes(bench_dir / "fruit" / "demos.json")


def test_recovers_the_fruit_rules_exactly(fruit, bench_dir):
    truth = parse((bench_dir / "fruit" / "gt.spec").read_text())
    r = infer(fruit, method="bayes")
    assert r.settings.method == "bayes"
    learned = {to_text(c) for c in r.spec.clauses}
    assert {"EC_N(Orange, Orange) | EC_S(Orange, Orange)", "EC_W(Apple, Apple) | EC_W(Apple, WallE)",
            "DR_W(Orange, WallE)", "DR_N(Apple, WallS)"} <= learned
    assert learned & {"DR_E(Can, Orange)", "DR_W(Orange, Can)"}
    for d in fruit:
        assert holds(r.spec, d)
    # every learned clause holds on arrangements of the truth
    from parcc.plan import plan

    for i, d in enumerate(fruit[:3]):
        s = plan(truth, d, count=1, seed=i, style="scatter").scenes[0]
        assert holds(r.spec, s)
    # confidence is the posterior probability: in (0, 1], above one half for every accepted clause
    assert all(0.5 < row.confidence <= 1.0 for row in r.clauses)


def test_same_input_same_result(fruit):
    a = infer(fruit, method="bayes", minimal=False).to_dict()
    b = infer(fruit, method="bayes", minimal=False).to_dict()
    a.pop("seconds"), b.pop("seconds")
    assert a == b


def test_options_the_method_does_not_use_are_refused(fruit):
    for kw in ({"random": 50}, {"epsilon": 0.1}, {"p_cutoff": 0.01}):
        with pytest.raises(UsageError, match="not used by the bayes method"):
            infer(fruit, method="bayes", **kw)


def test_never_touches_off_considers_no_such_rule(fruit):
    on = infer(fruit, method="bayes", minimal=False)
    off = infer(fruit, method="bayes", minimal=False, bayes=BayesSettings(never_touches=False))
    assert on.settings.negation is True and off.settings.negation is False
    assert any(s.null == "never touches" for s in on.scored)
    assert not any(s.null == "never touches" or "!" in to_text(s.clause) for s in off.scored)
    assert off.candidates < on.candidates


class _StopAtRound(Watch):
    """A watch that records the stages and cancels itself when the search reports its first round."""

    def __init__(self) -> None:
        super().__init__()
        self.stages: list[str] = []

    def report(self, stage, done=None, total=None):
        super().report(stage, done, total)
        self.stages.append(stage)
        if stage.startswith("round"):
            self.cancel()


def test_the_search_reports_its_stages_and_stops_when_cancelled(fruit):
    w = _StopAtRound()
    with watching(w), pytest.raises(Cancelled, match="during round 1"):
        infer(fruit, method="bayes")
    assert w.stages[:3] == ["starting", "candidate clauses", "the places each object could have taken"]
    assert w.stages[3].startswith("round 1")


@settings(max_examples=40)
@given(scene=small_scenes(), data=st.data())
def test_contact_places_agree_with_the_evaluator(scene, data):
    """A place is a contact place exactly when the moved object touches another one (EC, any side)."""
    lay = Layout(scene, 0.5)
    i = data.draw(st.sampled_from(lay.movable))
    places, contact = lay.places(i), lay.contact(i)
    for g in data.draw(st.lists(st.integers(0, lay.count(i) - 1), min_size=1, max_size=6)):
        o = scene.objects[i]
        moved = o.moved((places.xmin[g] + places.xmax[g]) / 2, (places.ymin[g] + places.ymax[g]) / 2)
        others = [b for k, b in enumerate(scene.objects) if k != i]
        touching = any(PARCC_SCALAR[("EC", d)](moved, b, scene.tolerance) for b in others for d in "NSEW")
        assert contact[g] == touching


@settings(max_examples=40, deadline=None)
@given(st.floats(0.6, 4.4), st.floats(1.1, 4.0), st.sampled_from([0.05, 0.15]))
def test_every_face_has_a_place_against_it_on_a_coarse_grid(x, y, tol):
    # A box off the grid (a jittered scene, a page's floats) and a grid step far coarser than the tolerance:
    # the other object still has places resting on it and against each of its sides, as the evaluator reads them.
    b = Box("b", "B", x, y, 1.0, 1.0)
    a = Box("a", "A", 5.0, 5.5, 1.0, 1.0)
    scene = Scene(SPACE, (b, a), tolerance=tol)
    lay = Layout(scene, 1.5)
    p = lay.places(1)
    for d in "NSEW":
        moved = [a.moved((p.xmin[g] + p.xmax[g]) / 2, (p.ymin[g] + p.ymax[g]) / 2) for g in range(1, lay.count(1))]
        room = {"N": b.ymax + 1 <= 6, "S": b.ymin - 1 >= 0, "E": b.xmax + 1 <= 6, "W": b.xmin - 1 >= 0}[d]
        assert not room or any(PARCC_SCALAR[("EC", d)](m, b, tol) for m in moved), d


def test_contact_with_fixed_objects_is_read_as_the_evaluator_does():
    scene = Scene(SPACE, (Box("floor", "Floor", 3.0, 0.5, 6.0, 1.0, fixed=True), Box("a", "A", 2.5, 1.5, 1.0, 1.0),
                          Box("b", "B", 4.5, 3.5, 1.0, 1.0)))
    lay = Layout(scene, 1.0)
    p, c = lay.places(1), lay.contact_fixed(1)
    for g in range(lay.count(1)):
        moved = scene.objects[1].moved((p.xmin[g] + p.xmax[g]) / 2, (p.ymin[g] + p.ymax[g]) / 2)
        assert c[g] == any(PARCC_SCALAR[("EC", d)](moved, scene.objects[0], scene.tolerance) for d in "NSEW")
    assert c.sum() < lay.contact(1).sum()          # touching b counts as contact, not as contact with a fixed one


def test_q0_weights_put_the_habit_on_contact_places():
    scene = Scene(SPACE, (Box("floor", "Floor", 3.0, 0.5, 6.0, 1.0, fixed=True), Box("a", "A", 2.5, 1.5, 1.0, 1.0)))
    lay = Layout(scene, 1.0)
    lay.habit = 0.75
    w, c = lay.weights(1), lay.contact(1)
    G, n = lay.count(1), int(c.sum())
    assert math.isclose(w.sum(), 1.0)
    assert np.allclose(w[c], 0.25 / G + 0.75 / n) and np.allclose(w[~c], 0.25 / G)


def test_the_habit_is_estimated_by_maximum_likelihood():
    # Every object rests on the floor: the likeliest q₀ puts (almost) all its mass on contact places.
    floor = Box("floor", "Floor", 3.0, 0.5, 6.0, 1.0, fixed=True)
    resting = [Scene(SPACE, (floor, Box("a", "A", x, 1.5, 1.0, 1.0))) for x in (0.5, 2.5, 4.5)]
    assert estimate_habit([Layout(s, 1.0) for s in resting]) == pytest.approx(0.99)
    # No object touches anything: no habit.
    apart = [Scene(SPACE, (floor, Box("a", "A", x, 3.5, 1.0, 1.0))) for x in (1.5, 2.5, 4.5)]
    assert estimate_habit([Layout(s, 1.0) for s in apart]) == 0.0
    # One of two objects touches: the closed form (1-ρ)n/G + ρ = 1/2 at the optimum, per object alike.
    mixed = [Scene(SPACE, (floor, Box("a", "A", 2.5, y, 1.0, 1.0))) for y in (1.5, 3.5)]
    lays = [Layout(s, 1.0) for s in mixed]
    G, n = lays[0].count(1), int(lays[0].contact(1).sum())
    expected = (0.5 - n / G) / (1 - n / G)
    assert estimate_habit(lays) == pytest.approx(expected, abs=0.01)


@settings(max_examples=40, deadline=None)
@given(scenes=st.lists(small_scenes(), min_size=1, max_size=3), only=st.booleans())
def test_the_habit_profile_given_no_rules_is_estimate_habits(scenes, only):
    """Differential: with no clause found, the model's ρ profile (packed places) is estimate_habit's (per object)."""
    layouts = [Layout(s, 0.5) for s in scenes]
    profile = habit_profile((), layouts, ["A", "B"], only, 0.02, {})
    rho = estimate_habit(layouts, fixed_only=only)
    at = int(np.argmin(np.abs(HABIT_GRID - rho)))
    assert profile[at] == pytest.approx(profile.max(), abs=1e-9)


def test_the_kin_profile_is_its_closed_form_on_two_kin():
    """Two As side by side and a lone B, no rules: each A is placed on a kin place, the B has none (its
    uniform share), so the profile is Σ log((1-ρ_k)·q + ρ_k·k) over the three, q each one's q₀ probability
    of its own place at ρ and k its kin share (1 / its kin places, or q for the B)."""
    floor = Box("floor", "Floor", 3.0, 0.5, 6.0, 1.0, fixed=True)
    scene = Scene(SPACE, (floor, Box("a1", "A", 1.5, 3.5, 1.0, 1.0), Box("a2", "A", 2.5, 3.5, 1.0, 1.0),
                          Box("b", "B", 4.5, 4.5, 1.0, 1.0)))
    lay = Layout(scene, 1.0)
    lay.habit = 0.3
    kin = kin_profile((), [lay], ["A", "B"], 0.02, {})
    want = np.zeros(HABIT_GRID.size)
    for i in lay.movable:
        q = lay.weights(i)[0]
        kin_of = [j for j in lay.by_class[lay.cls[i]].tolist() if j != i]
        near = lay.touching(i, lay.boxes.take(np.array(kin_of, dtype=np.intp))).any(axis=1) if kin_of else None
        k = 1.0 / near.sum() if near is not None and near.any() else 1.0 / lay.count(i)
        want += np.log((1 - HABIT_GRID) * q + HABIT_GRID * k)
    assert kin == pytest.approx(want, rel=1e-9)
    # the As touch as placed: their kin habit is more likely than none
    assert kin.argmax() > 0


def _shelf_demos(floating: bool = False) -> list[Scene]:
    """Eight demonstrations of three As resting on a shelf (EC_N(A, Shelf)); with ``floating``, one A of the
    first is put above the shelf, touching nothing (a slip)."""
    import random

    rng = random.Random(5)
    shelf = Box("shelf", "Shelf", 6.0, 4.5, 12.0, 1.0, fixed=True)
    demos = []
    for d in range(8):
        xs = rng.sample([0.5 + k for k in range(12)], 3)
        objs = [Box(f"a{k}", "A", x, 5.5, 1.0, 1.0) for k, x in enumerate(xs)]
        if floating and d == 0:
            objs[0] = objs[0].moved(objs[0].x, 9.5)
        demos.append(Scene(Space(0, 0, 12, 12), (shelf, *objs)))
    return demos


def test_contacts_a_rule_explains_are_no_habit():
    demos = _shelf_demos()
    layouts = [Layout(s, 1.0) for s in demos]
    # Read as draws from q₀ alone, every A touching the shelf says people put things against things ...
    assert estimate_habit(layouts) == pytest.approx(0.99)
    # ... but under the rule that they rest on it every place left is a contact: only the chance of a slip
    # (η, drawn from q₀ alone) still depends on ρ, and too little for the data to reject ρ = 0.
    rule = parse("EC_N(A, Shelf)").clauses[0]
    flat = habit_profile((rule,), layouts, ["A"], False, 0.02, {})
    assert flat.max() - flat.min() < HABIT_INTERVAL
    assert habit_profile((), layouts, ["A"], False, 0.02, {}).argmax() == HABIT_GRID.size - 1
    result = infer(demos)
    assert rule in result.spec.clauses
    assert "0.00 of it on places touching something (estimated with the rules found" in result.settings.nonspec


def test_a_slip_does_not_turn_resting_into_above():
    # One A of 24 put above the shelf: under a habit estimated from every object as if no rule held
    # (ρ 0.96), "rests on the shelf" and "above it" left the same mass and the slip chose "above".
    result = infer(_shelf_demos(floating=True))
    texts = {to_text(c) for c in result.spec.clauses}
    assert "EC_N(A, Shelf)" in texts and "DR_N(A, Shelf)" not in texts


def _walls():
    return (Box("wallS", "WallS", 10.0, 3.5, 14, 1, fixed=True), Box("wallN", "WallN", 10.0, 16.5, 14, 1, fixed=True),
            Box("wallW", "WallW", 3.5, 10.0, 1, 12, fixed=True), Box("wallE", "WallE", 16.5, 10.0, 1, 12, fixed=True))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_one_misplaced_object_does_not_take_a_wall_out_of_the_box_rules(seed):
    # Eight demonstrations of one A inside the box, one of them put north of it by mistake.  The box
    # rules are one statement: its north wall, weak alone given the other three (the table north of
    # the box is as open as the box), stays unless the rest explains it.
    import random

    rng = random.Random(seed)
    demos = []
    for d in range(8):
        x, y = (9.5, 20.5) if d == 0 else (rng.randrange(5, 16) + 0.5, rng.randrange(5, 16) + 0.5)
        demos.append(Scene(Space(0, 0, 24, 24), (*_walls(), Box("a", "A", x, y, 1, 1))))
    r = infer(demos, progress=False, minimal=False)
    assert {to_text(c) for c in r.spec.clauses} >= {"DR_N(A, WallS)", "DR_S(A, WallN)", "DR_E(A, WallW)",
                                                     "DR_W(A, WallE)"}


def _column(north: bool, k: int, c_everywhere: bool = False) -> Scene:
    """An A above (or below) two Bs, and a C: in the last scene only, east of the A; or in every scene,
    west of an A below the Bs and at mid-width under one above them (so "east of every C" leaves it half
    the table)."""
    a_y, b_y = (12.0, 9.0) if north else (3.0, 9.0)     # north of the Bs leaves an A little room
    objs = [Box("a", "A", 3.0 + k % 3, a_y, 2.0, 2.0), Box("b0", "B", 3.0, b_y, 2.0, 2.0),
            Box("b1", "B", 7.0, b_y, 2.0, 2.0)]
    if c_everywhere:
        objs.append(Box("c", "C", 6.0 if north else 0.5, 1.0, 1.0, 1.0))
    elif k == 11:
        objs.append(Box("c", "C", 10.0, 12.0, 1.0, 1.0))
    return Scene(Space(0, 0, 12, 14), tuple(objs))


@pytest.mark.parametrize("broken, c_everywhere, shrinks", [(2, True, True), (6, True, False), (6, False, True)])
def test_a_disjunction_gives_way_to_its_part_when_the_posterior_prefers_it(broken, c_everywhere, shrinks):
    """"A north of the Bs, or east of every C" holds everywhere; two scenes of twelve break "A north of the
    Bs": the stronger rule is likelier (two misplaced As); six of twelve: it is not, where the C is there to
    say so.  Where C is absent from every scene the A is south, "east of every C" holds there only for want
    of a C: it is judged on the one scene with a C, where it adds nothing, and the part wins."""
    from parcc.infer.positions import grid_step
    from parcc.infer.search import _shrink

    whole = Clause((Literal("DR", "N", "A", "B"), Literal("DR", "E", "A", "C")))
    part = Clause((Literal("DR", "N", "A", "B"),))
    demos = [_column(k >= broken, k, c_everywhere) for k in range(12)]
    assert all(holds(Spec((whole,)), d) for d in demos) and sum(not holds(Spec((part,)), d) for d in demos) == broken
    step = grid_step(demos, 48)
    layouts = [Layout(d, step) for d in demos]
    accepted = [whole]
    s = BayesSettings()
    n = _shrink(accepted, layouts, frozenset(), s, lambda c: 3.0 * len(c), {}, {})
    assert (accepted, n) == (([part], 1) if shrinks else ([whole], 0))


@pytest.mark.parametrize("broken, c_everywhere, shrinks", [(2, True, True), (6, True, False), (6, False, True)])
def test_an_accepted_clause_gives_way_to_a_wider_candidate_when_the_posterior_prefers_it(broken, c_everywhere,
                                                                                         shrinks):
    """The shrink's cases the other way: "A north of the Bs" accepted, "... or east of every C" a candidate.
    The wider rule replaces it exactly where the shrink would not have narrowed the wider one: six broken
    scenes of twelve with a C in each; not for two, nor where a C is in one scene only (there "east of every
    C" covers the broken scenes for want of a C, and is judged where it can say something)."""
    from parcc.infer.positions import grid_step
    from parcc.infer.search import Hypothesis, _widen

    whole = Clause((Literal("DR", "N", "A", "B"), Literal("DR", "E", "A", "C")))
    part = Clause((Literal("DR", "N", "A", "B"),))
    demos = [_column(k >= broken, k, c_everywhere) for k in range(12)]
    step = grid_step(demos, 48)
    layouts = [Layout(d, step) for d in demos]
    accepted, last = [part], {}
    hyps = [Hypothesis((c,), "clause", 3.0 * len(c)) for c in (part, whole)]
    n = _widen(accepted, hyps, layouts, frozenset(), BayesSettings(), lambda c: 3.0 * len(c), {}, last, set())
    assert (accepted, n) == (([part], 0) if shrinks else ([whole], 1))
    assert (whole in last) == (not shrinks)


def test_a_narrow_rule_accepted_first_gives_way_to_the_wider_true_one():
    """Development seed 5 (uniform, a shelf): every fork rests on the low shelf or on another fork.  One fork
    of the 24 is stacked, past the shelf's end; "every fork rests on the low shelf" is accepted first (it
    reads that fork as misplaced), after which the true disjunction, which it implies, earned nothing.
    Judged against the same rest of φ the wider rule is ahead, and replaces it."""
    from parcc.fidelity.generate import generate_case

    got = {to_text(Spec((c,))) for c in infer(generate_case(5).demos, progress=False).spec.clauses}
    assert "EC_N(Fork, Fork) | EC_N(Fork, ShelfLow)" in got
    assert "EC_N(Fork, ShelfLow)" not in got


def test_an_object_that_breaks_the_rest_says_nothing_about_a_new_rule():
    """The model's third case: an object that breaks φ as placed is misplaced under φ and under φ ∧ c alike."""
    floor = Box("floor", "Floor", 3.0, 0.5, 6.0, 1.0, fixed=True)
    scene = Scene(SPACE, (floor, Box("a0", "A", 1.0, 1.5, 1.0, 1.0), Box("a1", "A", 3.0, 1.5, 1.0, 1.0),
                          Box("a2", "A", 5.0, 4.5, 1.0, 1.0)))        # a2 floats: it breaks "rests on the floor"
    lay = Layout(scene, 0.5)
    on_floor = Clause((Literal("EC", "N", "A", "Floor"),))
    north = Hypothesis((Clause((Literal("DR", "N", "A", "Floor"),)),), "clause", 3.0)
    x = score(north, [on_floor], [lay], frozenset({"Floor"}), BayesSettings(), {})
    assert (x.satisfied, x.violating) == (2, 0)
    assert x.log_ratio == 0.0       # on the floor, lying north of it is implied: nothing to learn
    alone = score(north, [], [lay], frozenset({"Floor"}), BayesSettings(), {})
    assert alone.satisfied == 3


# -- the person's unprompted arrangements: habits told from rules ------------------------------------------


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.booleans(), st.floats(0.05, 0.95)), min_size=1, max_size=6),
       st.floats(0.5, 6.0), st.floats(0.5, 6.0))
def test_the_habit_likelihood_integrates_the_keeping_rate(rows, a, b):
    """The beta-binomial of habit_log_ratio against integrating f over its Beta(a, b) numerically."""
    from scipy import integrate, stats

    keeps = np.array([k for k, _ in rows])
    m_c = np.array([m for _, m in rows])
    m_phi = np.ones(len(rows))
    chance = np.prod(np.where(keeps, m_c, 1 - m_c))      # each object's own place, q₀ restricted to φ: 1
    def joint(f):
        # under the habit an object keeps c with chance f, then lands uniformly on c's places (or off them)
        return stats.beta.pdf(f, a, b) * np.prod(np.where(keeps, f, 1 - f))
    habit = integrate.quad(joint, 0, 1)[0]
    assert habit_log_ratio(keeps, m_c, m_phi, a, b) == pytest.approx(math.log(habit / chance), rel=1e-6, abs=1e-6)


def test_rule_log_odds_without_a_habit_and_with_one():
    # The unprompted arrangements rule the habit out: the rule's own log-odds.
    assert rule_log_odds(10.0, -80.0, 8.0, 3.0)[0] == pytest.approx(7.0)
    # They show it plainly, and it explains the demonstrations as well as the rule: nothing is left for the rule.
    odds, habit = rule_log_odds(10.0, 80.0, 10.0, 3.0)
    assert odds == pytest.approx(-3.0) and habit == pytest.approx(1.0)
    # The demonstrations keep it far more often than the person does unprompted: a rule after all.
    assert rule_log_odds(10.0, 80.0, -20.0, 3.0)[0] == pytest.approx(27.0)
    # Not seen unprompted (P(H | U) small) and no better a fit: were it no rule, chance would explain it.
    assert rule_log_odds(1.0, -80.0, 1.0, 3.0)[1] < 1e-6


def _pairs(rng, n, b_east: bool) -> list[Scene]:
    """Two As touching side by side and two Bs; the Bs east of every A when ``b_east``, else anywhere free."""
    out = []
    space = Space(0, 0, 20, 20)
    while len(out) < n:
        x, y = int(rng.integers(1, 7)), int(rng.integers(1, 19))
        objs = [Box("a0", "A", x, y, 2.0, 2.0), Box("a1", "A", x + 2, y, 2.0, 2.0)]
        for k in range(2):
            lo = 12 if b_east else 1
            bx, by = int(rng.integers(lo, 19)), int(rng.integers(1, 19))
            objs.append(Box(f"b{k}", "B", bx, by, 2.0, 2.0))
        s = Scene(space, tuple(objs))
        boxes = s.objects
        apart = all(abs(p.x - q.x) >= 2 or abs(p.y - q.y) >= 2 for i, p in enumerate(boxes) for q in boxes[i + 1:])
        if apart and (b_east or any(q.xmin < 5 for q in boxes[2:])):
            out.append(s)
    return out


def test_a_habit_the_person_keeps_unprompted_is_a_preference_not_a_rule():
    rng = np.random.default_rng(3)
    demos = _pairs(rng, 8, b_east=True)
    unprompted = _pairs(rng, 6, b_east=False)
    pair = parse("EC_E(A, A) | EC_W(A, A)").clauses[0]
    # every A west of every B, or every B east of every A: the same order, either way round
    orders = set(parse("DR_W(A, B)\nDR_E(B, A)").clauses)
    plain = infer(demos, progress=False, minimal=False)
    assert pair in plain.spec.clauses and orders & set(plain.spec.clauses)
    told = infer(demos, nonspec=unprompted, progress=False, minimal=False)
    # The As touch unprompted as well: a habit; the Bs lie anywhere unprompted: east of the As is a rule.
    assert orders & set(told.spec.clauses) and pair not in told.spec.clauses
    habit = next(p for p in told.preferences if p.clause == pair)
    assert habit.unprompted == 1.0 and habit.demos == 8 and habit.statement == (pair,)
    assert "6 unprompted arrangements" in told.settings.nonspec
    assert told.to_dict()["preferences"][0]["unprompted"] == 1.0


def test_the_command_line_lists_habits_apart_from_the_rules(run_cli, tmp_path):
    from parcc.scene import dump_scenes

    rng = np.random.default_rng(3)
    dump_scenes(_pairs(rng, 8, b_east=True), tmp_path / "demos.json")
    dump_scenes(_pairs(rng, 6, b_east=False), tmp_path / "free.json")
    code, out, err = run_cli("infer", str(tmp_path / "demos.json"), "--nonspec", str(tmp_path / "free.json"))
    assert code == 0, err
    spec, habits = out.split("habits, not rules")
    rules = spec.split("\n\n")[0].splitlines()
    assert "EC_E(A, A) | EC_W(A, A)" not in rules and {"DR_W(A, B)", "DR_E(B, A)"} & set(rules)
    assert "EC_E(A, A) | EC_W(A, A)  (8 of 8 demonstrations; 100% of the objects of the unprompted" in habits
    assert "6 unprompted arrangements" in spec


def test_the_confidence_is_the_probability_that_a_clause_holds(fruit):
    from parcc.infer.bayes import holds_probability
    from parcc.infer.model import posterior

    assert holds_probability(0.0, -math.inf) == pytest.approx(0.5)       # an even rule that nothing else keeps
    assert holds_probability(-50.0, 0.0) == pytest.approx(1.0)            # no rule, but the rules imply it
    assert holds_probability(-3.0, math.log(0.5)) == pytest.approx(posterior(-3.0) + (1 - posterior(-3.0)) * 0.5)
    r = infer(fruit, method="bayes", minimal=False)
    for s in r.scored:
        # at least the posterior that it is a rule; more where its objects keep it anyway
        assert s.confidence is not None and posterior(s.score) - 1e-12 <= s.confidence <= 1.0
    # a clause the accepted rules imply for every object earns nothing as a rule, yet holds
    implied = [s for s in r.scored if not s.kept and s.p == 1.0 and s.support > 0 and s.violating == 0]
    assert implied and all(s.confidence == pytest.approx(1.0) for s in implied)


def test_each_part_of_a_statement_has_its_own_confidence(fruit):
    """A "never touches" statement judged as four clauses: when it is no rule, each part holds or not on its own.

    The apples rest on the floor of the box (``EC_N(Apple, WallS)`` for some), so "no apple touches the south
    wall" is no rule; of its parts, "no apple touches it from below" is what the box rules (``DR_N(Apple,
    WallS)``: every apple above the south wall) already say, and holds wherever they do.
    """
    r = infer(fruit, method="bayes", minimal=False)
    assert parse("DR_N(Apple, WallS)").clauses[0] in r.spec.clauses
    by = {str(s.clause): s for s in r.scored}
    below, on = by["!EC_S(Apple, WallS)"], by["!EC_N(Apple, WallS)"]
    assert not below.kept and not on.kept and below.null == on.null == "never touches"
    assert below.score == on.score                      # judged together, as one statement
    assert below.confidence == pytest.approx(1.0) and on.confidence < 0.1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_an_accepted_rule_reports_the_judgement_it_was_kept_on(seed):
    """A hypothesis scored again once its clause is accepted is judged given itself (evidence 0); that
    score is no posterior of the rule and must not replace the one it was accepted with. Seed 0's
    "every can lies south of the south wall" was reported at confidence 0.047 before (σ(-3))."""
    from parcc.fidelity.generate import generate_case

    r = infer(generate_case(seed).demos, progress=False, minimal=False)
    kept = [s for s in r.scored if s.kept]
    assert kept and all(s.score > 0 for s in kept), [(to_text(s.clause), s.score) for s in kept if s.score <= 0]
    if seed == 0:
        can = next(s for s in kept if to_text(s.clause) == "DR_S(Can, WallS)")
        assert can.confidence > 0.99


def test_an_order_the_objects_keep_only_one_at_a_time_is_refused_on_the_whole_scene():
    """Development seed 3: read one ball at a time with the dice, jars and plates where the person put them,
    "every ball is south of every die or every jar, or west of every plate" pays its prior of 9 nats; on
    whole arrangements drawn from q₀ it does not (the balls share one configuration of their targets).
    The true "every card north of every ball" stands."""
    from parcc.fidelity.generate import generate_case

    r = infer(generate_case(3).demos, progress=False, minimal=False)
    kept = {to_text(c) for c in r.spec.clauses}
    assert "DR_N(Card, Ball)" in kept
    assert "DR_S(Ball, Dice) | DR_S(Ball, Jar) | DR_W(Ball, Plate)" not in kept
    row = next(s for s in r.scored if to_text(s.clause) == "DR_S(Ball, Dice) | DR_S(Ball, Jar) | DR_W(Ball, Plate)")
    assert row.score < 0 and not row.kept                  # the scene-level log-odds is what the row reports
    assert "(1 refused" in r.settings.nonspec


def test_a_rule_a_refused_clause_explained_away_is_found_again():
    """Development seed 31 (projection): "every tool touches another tool east or west" is accepted and, held
    where the person put them, the row pins each tool, so the true "every tool is west of every cup" is
    pruned given it.  The scene reading refuses the row (tools put against their kin already down make rows
    often enough); φ is then searched again without it, and the order comes back."""
    from parcc.fidelity.generate import generate_case

    result = infer(generate_case(31).demos, progress=False)
    got = {to_text(Spec((c,))) for c in result.spec.clauses}
    assert "DR_W(Tool, Cup)" in got
    assert "EC_E(Tool, Tool) | EC_W(Tool, Tool)" not in got
    refused = int(result.settings.nonspec.rsplit("(", 1)[1].split()[0])
    assert refused >= 1


#: The fruit example bundled with the package's repository (the public case's demonstrations).
EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "fruit" / "demos.json"


@pytest.fixture(scope="module")
def bundled_fruit():
    return load_scenes(EXAMPLE)


def test_a_rule_the_scene_draws_cannot_judge_is_named_in_a_note(bundled_fruit, run_cli):
    """The fruit example: every orange rests against another orange, and so few whole arrangements drawn from q₀
    keep that pairing that "every can is east of every orange" is not judged on whole scenes. It stands on the
    one-object reading, and the output says so (a note, and the count beside the refused ones)."""
    from parcc.infer.bayes import _between_movable
    from parcc.infer.joint import ENOUGH, SceneDraws
    from parcc.infer.positions import grid_step
    from parcc.infer.search import given_for

    movable, classes = classes_of(bundled_fruit)
    run = infer_bayes(bundled_fruit, movable, classes)
    order = parse("DR_E(Can, Orange)").clauses[0]
    assert order in run.scene_unjudged and set(run.scene_unjudged) <= set(run.spec.clauses)
    fixed = frozenset(o.cls for d in bundled_fruit for o in d.objects if o.fixed)
    assert all(_between_movable(c, fixed) for c in run.scene_unjudged)
    # by the definition: in some demonstration fewer than ENOUGH of the most draws keep the rules it is judged given
    s = BayesSettings()
    layouts = [Layout(d, grid_step(list(bundled_fruit), s.cells), s.cells) for d in bundled_fruit]
    draws = SceneDraws(layouts, [c for c in run.spec.clauses if all(lit.target in fixed for lit in c.literals)])
    h = Hypothesis((order,), "clause", 3.0)
    rest = [c for c in given_for([c for c in run.spec.clauses if c != order], h, fixed)
            if any(lit.target not in fixed for lit in c.literals)]
    assert parse("EC_N(Orange, Orange) | EC_S(Orange, Orange)").clauses[0] in rest
    assert min(draws.chances(order, rest, d)[1] for d in range(len(layouts))) < ENOUGH

    result = infer(bundled_fruit, progress=False, minimal=False)
    note = next(n for n in result.settings.notes if "could not be judged on whole arrangements" in n)
    assert "DR_E(Can, Orange)" in note and note.startswith(f"{len(run.scene_unjudged)} rule")
    assert f"{len(run.scene_unjudged)} not judged there)" in result.settings.nonspec
    code, out, err = run_cli("infer", str(EXAMPLE))
    assert code == 0 and "parcc: note: " in err and "DR_E(Can, Orange)" in err.split("parcc: note: ", 1)[1]


def test_no_note_where_every_rule_between_movable_classes_was_judged():
    """Development seed 3: the draws judge every clause between movable classes (one is refused, the true
    "every card north of every ball" kept), so no note and no count of unjudged ones."""
    from parcc.fidelity.generate import generate_case

    r = infer(generate_case(3).demos, progress=False, minimal=False)
    assert "DR_N(Card, Ball)" in {to_text(c) for c in r.spec.clauses}
    assert not [n for n in r.settings.notes if "could not be judged" in n]
    assert r.settings.nonspec.endswith("(1 refused)")


def test_the_search_started_at_its_own_result_stays_there(bundled_fruit):
    """A fixed point: φ begun at what the search found is judged again clause by clause and kept, and the rounds
    find nothing more to add."""
    movable, classes = classes_of(bundled_fruit)
    found = infer_bayes(bundled_fruit, movable, classes).spec
    run = infer_bayes(bundled_fruit, movable, classes, start=found)
    assert run.spec == found
    assert run.start_kept is not None and set(run.start_kept.clauses) == set(found.clauses)


def test_a_start_rule_beyond_the_searchs_reach_is_kept_when_it_pays_its_prior(bundled_fruit):
    """Clauses of one literal only: the oranges' pairing is no hypothesis of the search, but begun with, it pays
    its prior given the rest and stays."""
    movable, classes = classes_of(bundled_fruit)
    short = BayesSettings(max_length=1)
    pair = parse("EC_N(Orange, Orange) | EC_S(Orange, Orange)")
    assert pair.clauses[0] not in infer_bayes(bundled_fruit, movable, classes, settings=short).spec.clauses
    assert pair.clauses[0] in infer_bayes(bundled_fruit, movable, classes, settings=short, start=pair).spec.clauses


def test_a_start_clause_the_demonstrations_break_is_dropped_and_the_rest_is_found(bundled_fruit):
    movable, classes = classes_of(bundled_fruit)
    found = infer_bayes(bundled_fruit, movable, classes).spec
    wrong = parse("DR_N(Can, Orange)").clauses[0]
    assert not all(holds(Spec((wrong,)), d) for d in bundled_fruit)
    run = infer_bayes(bundled_fruit, movable, classes, start=Spec((wrong,)))
    assert run.start_kept == Spec(())
    assert run.spec == found


def test_a_specification_is_stated_as_the_search_states_it():
    spec = parse("DR_N(A, WallS) & DR_S(A, WallN) & !EC_N(A, B) & !EC_S(A, B) & !EC_E(A, B) & !EC_W(A, B) "
                 "& (EC_N(B, B) | EC_N(B, WallS)) & !EC_N(B, WallS) & DR_E(B, WallW)")
    fixed = frozenset({"WallS", "WallN", "WallW"})
    got = {(h.kind, to_text(Spec(h.clauses)), h.cost) for h in statements(spec, fixed, BayesSettings())}
    assert got == {
        ("box", "DR_N(A, WallS)\nDR_S(A, WallN)", 3.0),
        ("never touches", to_text(Spec(never_touches("A", "B", 3.0).clauses)), 3.0),
        ("clause", "EC_N(B, B) | EC_N(B, WallS)", 6.0),
        ("clause", "!EC_N(B, WallS)", 3.0),          # three directions short of "never touches"
        ("clause", "DR_E(B, WallW)", 3.0),           # alone: no box statement of one clause
    }


def test_the_command_line_starts_from_a_specification_file(run_cli, tmp_path):
    demos = str(EXAMPLE)
    (tmp_path / "start.spec").write_text("EC_N(Orange, Orange) | EC_S(Orange, Orange)\nDR_N(Can, Orange)\n")
    code, out, err = run_cli("infer", demos, "--start", str(tmp_path / "start.spec"), "--max-length", "1",
                             "--format", "json")
    assert code == 0, err
    d = json.loads(out)
    assert d["start"] == {"supported": ["EC_N(Orange, Orange) | EC_S(Orange, Orange)"],
                          "dropped": ["DR_N(Can, Orange)"], "not_in_result": []}
    assert "EC_N(Orange, Orange) | EC_S(Orange, Orange)" in d["spec"].splitlines()
    assert "of the 2 clauses to start from, 1 paid their prior given the others; dropped: DR_N(Can, Orange)" in err


def test_a_start_clause_that_paid_its_prior_and_was_narrowed_later_is_named(run_cli, tmp_path):
    """It was listed as supported while the result held only its narrower part, as though it were kept."""
    wide = "EC_W(Apple, Apple) | EC_W(Apple, WallE) | EC_N(Apple, WallN)"
    (tmp_path / "start.spec").write_text(wide + "\n")
    code, out, err = run_cli("infer", str(EXAMPLE), "--start", str(tmp_path / "start.spec"), "--max-length", "1",
                             "--format", "json")
    assert code == 0, err
    d = json.loads(out)
    assert wide not in d["spec"].splitlines()
    assert d["start"]["supported"] == [wide] and d["start"]["not_in_result"] == [wide]
    assert f"not in the result (the search went on and narrowed, widened or dropped them): {wide}" in err


@pytest.mark.parametrize("text, args, said", [
    ("EC_N(Orange, Orange) |\n", (), "start.spec:1:23:"),
    ("DR_N(Pear, Orange)\n", (), "no demonstration has a Pear"),
    ("DR_N(Can, Orange)\n", ("--method", "paper"), "is for the bayes method, not 'paper'"),
])
def test_a_bad_specification_to_start_from_is_refused_with_its_place(run_cli, tmp_path, text, args, said):
    (tmp_path / "start.spec").write_text(text)
    code, out, err = run_cli("infer", str(EXAMPLE), "--start",
                             str(tmp_path / "start.spec"), *args)
    assert code == 2 and said in err and "Traceback" not in err


def test_the_specification_to_start_from_and_the_demonstrations_cannot_both_be_standard_input(run_cli):
    code, out, err = run_cli("infer", "-", "--start", "-")
    assert code == 2 and "only one input can be read from standard input" in err
