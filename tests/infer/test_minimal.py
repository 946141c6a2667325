"""The shortened view (``--minimal``): a clause is left out only when the rest implies it for every inventory.

The property test searches, independently of the solver, for a scene within the
bound (any count of each class up to the bound, overlaps, objects sticking out
of the space) where the shortened view holds and the whole specification does
not, and must find none.
"""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from parcc import Box, Scene, Space, holds, load_scenes, parse
from parcc.infer import infer
from parcc.infer.minimal import bound_of, can_break, shorten
from parcc.logic.ast import Clause, Literal, Spec, clause, spec
from parcc.logic.printer import to_text
from parcc.plan import plan
from parcc.testing import clauses

SPACE = Space(0, 0, 10, 10)
FLOOR = Box("floor", "Floor", 5.0, 0.5, 10.0, 1.0, fixed=True)
SIDE = Box("side", "Side", 9.5, 5.0, 1.0, 10.0, fixed=True)


def _demo(n_a: int = 2, n_b: int = 0) -> Scene:
    objs = [FLOOR, SIDE]
    objs += [Box(f"a{i}", "A", 1.0 + 2 * i, 2.0, 2.0, 2.0) for i in range(n_a)]
    objs += [Box(f"b{i}", "B", 1.5 + i, 6.0, 1.0, 1.0) for i in range(n_b)]
    return Scene(SPACE, tuple(objs))


def _texts(s: Spec) -> set[str]:
    return {to_text(c) for c in s.clauses}


def test_supersets_and_converses_go_for_every_scene():
    whole = parse("EC_N(A, Floor)\nEC_N(A, Floor) | EC_S(A, A)\nDR_N(A, B)\nDR_S(B, A)")
    short = shorten(whole, [_demo(2, 1)])
    assert _texts(short.spec) == {"EC_N(A, Floor)", "DR_N(A, B)"}
    assert short.implied[parse("EC_N(A, Floor) | EC_S(A, A)").clauses[0]] == (parse("EC_N(A, Floor)").clauses[0],)


def test_resting_on_the_one_floor_implies_lying_north_of_it():
    short = shorten(parse("EC_N(A, Floor)\nDR_N(A, Floor)"), [_demo()])
    assert _texts(short.spec) == {"EC_N(A, Floor)"}
    assert short.solves >= 1 and not short.undecided


def test_resting_on_some_B_does_not_imply_lying_north_of_every_B():
    # With one B in every demonstration the two agree; with two Bs (within the bound) they do not.
    short = shorten(parse("EC_N(A, B)\nDR_N(A, B)"), [_demo(2, 1)])
    assert _texts(short.spec) == {"EC_N(A, B)", "DR_N(A, B)"}


def test_overlaps_are_scenes_too():
    # Without overlaps, an A against the side wall could not reach below the floor's top;
    # SPEC.md §1 allows overlapping scenes, so "north of the floor" is not implied.
    short = shorten(parse("EC_W(A, Side)\nDR_N(A, Floor)"), [_demo()])
    assert _texts(short.spec) == {"EC_W(A, Side)", "DR_N(A, Floor)"}
    half_in = Scene(SPACE, (FLOOR, SIDE, Box("a0", "A", 8.0, 1.0, 2.0, 2.0)))
    assert holds(parse("EC_W(A, Side)"), half_in) and not holds(parse("DR_N(A, Floor)"), half_in)


def test_a_class_may_be_absent():
    # Bs west of As and As west of the side wall say nothing about Bs when there is no A.
    whole = parse("DR_W(B, A)\nDR_W(A, Side)\nDR_W(B, Side)")
    short = shorten(whole, [_demo(2, 2)])
    assert "DR_W(B, Side)" in _texts(short.spec)


def test_can_break_is_scene_level_negation():
    # "every A rests on the floor" is broken by one A off the floor, far short of "no A on the floor".
    c = Clause((Literal("EC", "N", "A", "Floor"),))
    b = bound_of([_demo()])
    lay = b.layouts[0]
    assert can_break(Spec(()), c, b, lay, 2.0) is True
    assert can_break(Spec((c,)), c, b, lay, 2.0) is False


def test_the_bound_is_what_the_demonstrations_saw_plus_one():
    b = bound_of([_demo(2, 1), _demo(3, 0)])
    assert b.counts == {"A": 4, "B": 2}
    assert b.sizes == {"A": ((2.0, 2.0),), "B": ((1.0, 1.0),)}
    assert len(b.layouts) == 1
    assert "A 0-4" in b.describe() and "overlaps allowed" in b.describe()
    # the proofs place objects exactly, and the bound says so, with the tolerance it does not search
    assert "at exact positions" in b.describe() and f"here {_demo().tolerance:g}" in b.describe()


# ------------------------------------------------------------------------------
# The property: no scene within the bound tells the shortened view from the whole


def _random_scene(rng: random.Random, bound, layout: Scene) -> Scene:
    objs = list(layout.objects)
    sp = layout.space
    for cls in sorted(bound.counts):
        for i in range(rng.randint(0, bound.counts[cls])):
            w, h = rng.choice(bound.sizes[cls])
            # Half-unit positions a little beyond the space: contacts, overlaps and
            # objects sticking out all come up often.
            x = rng.randint(int(2 * sp.xmin) - 4, int(2 * sp.xmax) + 4) / 2
            y = rng.randint(int(2 * sp.ymin) - 4, int(2 * sp.ymax) + 4) / 2
            objs.append(Box(f"{cls}{i}", cls, x, y, w, h))
    return layout.with_objects(objs)


def _chained(rng: random.Random, scene: Scene) -> Scene:
    """Move each movable object to rest against another object, so contact clauses hold often."""
    objs = list(scene.objects)
    for j, o in enumerate(objs):
        if o.fixed or rng.random() < 0.3:
            continue
        b = rng.choice([p for k, p in enumerate(objs) if k != j])
        side = rng.choice("NSEW")
        dx = rng.choice([-0.5, 0.0, 0.5])
        if side == "N":
            objs[j] = o.moved(b.x + dx, b.ymax + o.height / 2)
        elif side == "S":
            objs[j] = o.moved(b.x + dx, b.ymin - o.height / 2)
        elif side == "E":
            objs[j] = o.moved(b.xmax + o.width / 2, b.y + dx)
        else:
            objs[j] = o.moved(b.xmin - o.width / 2, b.y + dx)
    return scene.with_objects(objs)


def _counterexample(short: Spec, whole: Spec, demos, seed: int, tries: int = 400) -> Scene | None:
    rng = random.Random(seed)
    b = bound_of(demos)
    for _ in range(tries):
        s = _random_scene(rng, b, rng.choice(b.layouts))
        for cand in (s, _chained(rng, s), _chained(rng, _chained(rng, s))):
            if holds(short, cand) and not holds(whole, cand):
                return cand
    return None


def _weaken(c: Clause, rng: random.Random) -> Clause:
    """A clause that is often, not always, implied by ``c``: EC read as DR, or one literal more."""
    lits = list(c.literals)
    if rng.random() < 0.5:
        lits = [Literal("DR", l.direction, l.related, l.target, l.negated) if l.kind == "EC" else l for l in lits]
    else:
        l0 = lits[0]
        lits.append(Literal(rng.choice(("DR", "EC")), rng.choice("NSEW"), l0.related, rng.choice(("A", "B", "Floor"))))
    return clause(*lits)


CLASSES = ("A", "B")
TARGETS = ("A", "B", "Floor", "Side")


@settings(max_examples=25)
@given(
    base=st.lists(clauses(CLASSES, max_literals=2, negation=False, targets=TARGETS), min_size=1, max_size=3),
    n_a=st.integers(0, 2),
    n_b=st.integers(0, 1),
    seed=st.integers(0, 10_000),
)
def test_no_scene_within_the_bound_tells_the_view_from_the_whole(base, n_a, n_b, seed):
    rng = random.Random(seed)
    whole = spec(*base, *(_weaken(c, rng) for c in base))
    demos = [_demo(n_a, n_b), _demo(max(n_a - 1, 0), n_b)]
    short = shorten(whole, demos, time_limit=1.0)
    assert set(short.spec.clauses) <= set(whole.clauses)
    bad = _counterexample(short.spec, whole, demos, seed)
    assert bad is None, (to_text(short.spec), to_text(whole), bad)


def test_the_search_finds_what_an_unsound_view_would_miss():
    # The property test's search is strong enough to catch the old shortening's mistake.
    whole = parse("DR_W(B, A)\nDR_W(A, Side)\nDR_W(B, Side)")
    unsound = parse("DR_W(B, A)\nDR_W(A, Side)")
    assert _counterexample(unsound, whole, [_demo(2, 2)], seed=1) is not None


# ------------------------------------------------------------------------------
# The README's example, as a new user tried it (the regression of the issue)


@pytest.fixture(scope="module")
def fruit_learned(bench_dir):
    demos = load_scenes(bench_dir / "fruit" / "demos.json")
    return demos, infer(demos, seed=0)


def test_the_written_specification_keeps_the_wall_rules(fruit_learned):
    demos, r = fruit_learned
    assert {"DR_W(Orange, WallE)", "DR_S(Apple, WallN)", "DR_W(Can, WallE)"} <= _texts(r.spec)
    assert set(r.minimal.clauses) <= set(r.spec.clauses)


def test_without_cans_the_oranges_stay_in_the_box(fruit_learned, bench_dir):
    demos, r = fruit_learned
    truth = parse((bench_dir / "fruit" / "gt.spec").read_text())
    nocans = demos[0].with_objects([o for o in demos[0].objects if o.cls != "Can"])
    out = plan(r.spec, nocans, count=5, seed=0)
    assert out.ok and len(out.scenes) == 5
    assert all(holds(truth, s) for s in out.scenes)


def test_an_apple_pushed_into_the_south_wall_breaks_the_written_specification(fruit_learned):
    demos, r = fruit_learned
    d = demos[0]
    wall = next(o for o in d.objects if o.cls == "WallS")
    objs = list(d.objects)
    i = next(j for j, o in enumerate(objs) if o.cls == "Apple")
    objs[i] = objs[i].moved(objs[i].x, wall.ymax)      # half into the wall
    assert not holds(parse("DR_N(Apple, WallS)"), d.with_objects(objs))
    assert not holds(r.spec, d.with_objects(objs))


def test_cli_writes_the_whole_and_prints_the_view_on_request(bench_dir, run_cli, tmp_path):
    out_spec = tmp_path / "learned.spec"
    demos = str(bench_dir / "fruit" / "demos.json")
    code, out, err = run_cli("infer", demos, "-o", str(out_spec), "--minimal", "--show-implied")
    assert code == 0, err
    written = parse(out_spec.read_text())
    assert "DR_W(Orange, WallE)" in _texts(written)
    printed = out.split("\n\n")[0].splitlines()
    implied = [line.split("  <=")[0].strip() for line in out.split("left out of the shortened view:")[1].splitlines()
               if "<=" in line]
    assert set(printed) == _texts(written) - set(implied)
    assert "proven for: every inventory with Apple 0-" in out


def test_p_cutoff_is_refused_by_the_conditional_method(bench_dir, run_cli):
    from parcc.errors import UsageError

    demos = load_scenes(bench_dir / "fruit" / "demos.json")
    with pytest.raises(UsageError, match="p-cutoff"):
        infer(demos, p_cutoff=0.01)
    code, out, err = run_cli("infer", str(bench_dir / "fruit" / "demos.json"), "--p-cutoff", "0.01")
    assert code == 2 and "--method paper" in err


_LIT = st.builds(Literal, st.sampled_from(["DR", "EC"]), st.sampled_from("NSEW"), st.sampled_from(["A", "B", "C"]),
                 st.sampled_from(["A", "B", "C", "Floor", "Side"]), st.booleans())


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(_LIT, min_size=1, max_size=2), min_size=1, max_size=4), st.lists(_LIT, min_size=1, max_size=2))
def test_a_witness_of_the_own_classes_first_answers_as_the_whole_bound(rest_lits, c_lits):
    """The proof tries the clause's own classes first; its answer is the whole bound's whenever that one decides."""
    from parcc.infer.minimal import Prover, _can_break

    demo = _demo(2, 1).with_objects(list(_demo(2, 1).objects) + [Box("c0", "C", 5.0, 8.0, 1.0, 1.0)])
    b = bound_of([demo])
    rest = Spec(tuple(Clause(tuple(x)) for x in rest_lits if len({l.related for l in x}) == 1))
    c = Clause(tuple(l for l in c_lits if l.related == c_lits[0].related))
    classes = set(c.classes) | {k for o in rest.clauses for k in o.classes}
    whole, _ = Prover((*rest.clauses, c), b, b.layouts[0], classes).solve(rest.clauses, c, 2.0)
    got, _ = _can_break(rest, c, b, b.layouts[0], 2.0)
    if whole is not None and got is not None:
        assert got == whole


def test_a_spent_budget_keeps_the_clauses_it_did_not_try():
    """With no solver time left, nothing is left out that needs a proof, and the view says which went untried."""
    whole = parse("EC_N(A, Floor)\nDR_N(A, Floor)")
    short = shorten(whole, [_demo()], total_time=0.0)
    assert _texts(short.spec) == _texts(whole)
    assert short.solves == 0 and [to_text(c) for c in short.untried] == ["DR_N(A, Floor)"]
    assert short.witnessed == 1           # EC_N(A, Floor) breaks with an A moved up: no solver needed
    alone = shorten(whole, [_demo()], total_time=0.0, witnesses=False)
    assert [to_text(c) for c in alone.untried] == ["DR_N(A, Floor)", "EC_N(A, Floor)"]


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(_LIT, min_size=1, max_size=2), min_size=1, max_size=4), st.lists(_LIT, min_size=1, max_size=2),
       st.integers(0, 3))
def test_every_witness_is_a_scene_of_the_bound_that_keeps_the_rest_and_breaks_the_clause(rest_lits, c_lits, shift):
    """A witness found by moving one object is a real counterexample (the reference evaluator says so), and the
    solver, asked on its own, never proves the clause implied."""
    from parcc.infer.minimal import _can_break
    from parcc.infer.witness import Witnesses

    demos = [_demo(2, 1).with_objects(list(_demo(2, 1).objects) + [Box("c0", "C", 5.0, 8.0 - shift, 1.0, 1.0)]),
             _demo(1, 1)]
    b = bound_of(demos)
    rest = tuple(Clause(tuple(x)) for x in rest_lits if len({l.related for l in x}) == 1)
    c = Clause(tuple(l for l in c_lits if l.related == c_lits[0].related))
    w = Witnesses(demos, [*rest, c], set(b.counts), (float(b.margin[0]), float(b.margin[1]))).find(c, rest)
    if w is None:
        return
    scene = w.scene(demos)
    assert holds(Spec(rest), scene) and not holds(c, scene)
    # the demonstration, some movable objects perhaps left out, and at most one moved: a scene of the bound
    demo = demos[w.demo]
    moved = [o for o in scene.objects if o not in demo.objects]
    assert len(moved) <= 1 and all(not o.fixed and o.cls in b.counts for o in moved)
    assert {o.id for o in scene.objects} <= {o.id for o in demo.objects}
    assert all(o in scene.objects for o in demo.objects if o.fixed)
    assert all(_can_break(Spec(rest), c, b, lay, 2.0)[0] is not False for lay in b.layouts)


def test_witnesses_leave_the_view_as_the_solver_alone_makes_it(fruit_learned):
    demos, r = fruit_learned
    fast, slow = shorten(r.spec, demos), shorten(r.spec, demos, witnesses=False)
    assert fast.spec == slow.spec and fast.implied == slow.implied
    assert fast.witnessed > 0 and fast.solves < slow.solves


def test_a_clause_breaks_by_moving_an_object_of_its_target_class():
    """Every A lies north of every B, and the As are held to the floor: moving an A cannot break it, moving a B can."""
    from parcc.infer.witness import Witnesses

    demo = _demo(2, 1)
    c = parse("DR_N(B, A)").clauses[0]
    rest = parse("EC_N(A, Floor)").clauses
    w = Witnesses([demo], [*rest, c], {"A", "B"}, (10.0, 10.0)).find(c, rest)
    assert w is not None and w.object == "b0"
    assert holds(Spec(rest), w.scene([demo])) and not holds(c, w.scene([demo]))


@settings(max_examples=30, deadline=None)
@given(st.lists(st.lists(_LIT, min_size=1, max_size=2), min_size=2, max_size=5), st.data())
def test_one_model_for_every_question_answers_as_a_model_per_question(all_lits, data):
    """A Prover holds every clause of a view behind its switch; the clauses a question leaves out constrain
    nothing, so its answers are those of a model made for that question alone."""
    from parcc.infer.minimal import Prover, Provers

    demo = _demo(2, 1).with_objects(list(_demo(2, 1).objects) + [Box("c0", "C", 5.0, 8.0, 1.0, 1.0)])
    b = bound_of([demo])
    clauses = list(dict.fromkeys(Clause(tuple(x)) for x in all_lits if len({l.related for l in x}) == 1))
    if len(clauses) < 2:
        return
    shared = Provers(clauses, b, b.layouts[0])
    for c in clauses:
        rest = data.draw(st.lists(st.sampled_from([o for o in clauses if o != c]), unique=True))
        alone = Prover((*rest, c), b, b.layouts[0], set(b.counts))
        got, _ = shared.can_break(rest, c, 2.0)
        want, _ = alone.solve(rest, c, 2.0)
        if got is not None and want is not None:
            assert got == want, (to_text(Spec(tuple(rest))), to_text(c))
