"""The library used from Python (session 21's review): a value of the wrong kind or out of range is refused
with a parcc error that names the argument, never read as another value or failing far inside.

Each test failed on the code before it: ``infer(negation="false")`` ran with negation on; ``Box`` took a NaN
width and ``holds`` then said True; ``plan(style="scatter", count=2)`` raised PlanBug; ``ImportOptions(
fixed="bottlex")`` made bottles fixed; ``holds(spec, "scene.json")`` was an AttributeError."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from parcc import Box, Scene, SceneError, Space, UsageError, check, holds, parse
from parcc.logic.ast import And, Literal, Not

BENCH = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "bench"
SPACE = Space(0, 0, 10, 10)


def _scene() -> Scene:
    return Scene(SPACE, (Box("wall", "Wall", 5, 0.5, 10, 1, fixed=True), Box("a", "A", 2, 2, 2, 2),
                         Box("b", "A", 6, 2, 2, 2)))


@pytest.mark.parametrize("make, said", [
    (lambda: Box("x", "A", 1, 1, math.nan, 2), "field 'width' must be a positive finite number"),
    (lambda: Box("x", "A", 1, 1, -2, 2), "field 'width' must be a positive finite number"),
    (lambda: Box("x", "A", "1", 1, 2, 2), "field 'x' must be a finite number"),
    (lambda: Box("x", "A", math.inf, 1, 2, 2), "field 'x' must be a finite number"),
    (lambda: Box("", "A", 1, 1, 2, 2), "the id and the class must be non-empty text"),
    (lambda: Box("x", "A", 1, 1, 2, 2, fixed="no"), "field 'fixed' must be True or False"),
    (lambda: Space(10, 10, 0, 0), "xmin < xmax and ymin < ymax"),
    (lambda: Scene(SPACE, (), -1), "field 'tolerance' must be a finite number ≥ 0"),
    (lambda: Scene(SPACE, (Box("a", "A", 2, 2, 2, 2), Box("a", "B", 6, 2, 2, 2))), "object id 'a' is used twice"),
    (lambda: Scene(SPACE, ("a",)), "a scene's objects must be Boxes"),
])
def test_scenes_built_in_python_keep_spec_s_rules(make, said):
    with pytest.raises(SceneError, match=said.replace("(", r"\(")):
        make()


def test_a_scene_s_objects_become_a_tuple_and_an_unplaced_object_is_allowed():
    s = Scene(SPACE, [Box("a", "A", 2, 2, 2, 2)])
    assert isinstance(s.objects, tuple) and hash(s) == hash(Scene(SPACE, (Box("a", "A", 2, 2, 2, 2),)))
    assert not Box("a", "A", math.nan, math.nan, 2, 2).placed


def test_formulas_are_judged_on_placed_scenes_only():
    f = parse("!EC_N(A, Wall)")
    inventory = Scene(SPACE, (Box("a", "A", math.nan, math.nan, 2, 2),))
    for judge in (lambda: holds(f, inventory), lambda: check(f, [inventory])):
        with pytest.raises(SceneError, match="object 'a' has no position"):
            judge()
    for judge, said in ((lambda: holds(f, "scene.json"), "read a file with parcc.load_scenes"),
                        (lambda: check(f, None), "must be a Scene or a list of Scenes, got NoneType"),
                        (lambda: check(f, [_scene(), "x"]), "a list holding str")):
        with pytest.raises(UsageError, match=said):
            judge()
    assert check(f, _scene()).holds == holds(f, _scene())     # one scene or a list of them


def test_formula_nodes_refuse_parts_that_are_not_formulas():
    lit = Literal("DR", "N", "A", "B")
    with pytest.raises(UsageError, match="negate a single literal"):
        Not(lit)
    with pytest.raises(UsageError, match=r"And\(\) takes a tuple of formulas"):
        And(("x",))
    with pytest.raises(UsageError, match="negated must be True or False"):
        Literal("DR", "N", "A", "B", negated="no")


@pytest.fixture(scope="module")
def fruit():
    from parcc import load_scenes, load_spec
    if not BENCH.exists():
        pytest.skip("the shared benchmark data are not beside the repository")
    return load_scenes(BENCH / "fruit" / "demos.json"), load_spec(BENCH / "fruit" / "gt.spec")


@pytest.mark.parametrize("kw, said", [
    ({"negation": "false"}, "negation must be True or False, got 'false'"),
    ({"minimal": "no"}, "minimal must be True or False or None"),
    ({"progress": 1}, "progress must be True or False"),
    ({"classes": "Apple"}, r"classes must be a list of names.*\['Apple'\]"),
    ({"method": "paper", "random": 2.5}, "random .* must be a whole number, got 2.5"),
    ({"method": "paper", "max_length": 2.0}, r"max_length \(the longest clause\) must be a whole number, got 2.0"),
    ({"method": "paper", "max_length": True}, "must be a whole number, got True"),
    ({"method": "paper", "p_cutoff": "0.05"}, "p_cutoff must be a finite number"),
    ({"budget": -1}, "budget must be at least 1"),
    ({"start": 3}, "start must be a specification"),
])
def test_infer_refuses_options_of_the_wrong_kind(fruit, kw, said):
    from parcc.errors import InferenceError
    from parcc.infer import infer
    with pytest.raises((UsageError, InferenceError), match=said):
        infer(fruit[0], progress=kw.pop("progress", False), **kw)


def test_infer_refuses_demonstrations_that_are_not_scenes_and_takes_a_start_as_text(fruit):
    from parcc.infer import infer
    with pytest.raises(UsageError, match="read a file with parcc.load_scenes"):
        infer("demos.json", progress=False)
    with pytest.raises(UsageError, match="a list holding dict"):
        infer([d.to_dict() for d in fruit[0]], progress=False)
    r = infer(fruit[0], start="DR_N(Apple, WallS)", progress=False, minimal=False)
    assert r.start == parse("DR_N(Apple, WallS)")
    assert len(repr(r)) < 200 and repr(r).startswith("<InferenceResult bayes:")


def test_plan_options_and_the_scatter_style(fruit):
    from parcc.plan import plan, sample
    demos, gt = fruit
    r = plan(gt, demos[0], style="scatter", count=2)
    assert r.ok and len(r.scenes) == 2 and all(holds(gt, s) for s in r.scenes)
    for kw, said in (({"soft": "no"}, "soft must be True or False"), ({"seed": "a"}, "seed must be a whole number"),
                     ({"effort": -1}, r"effort \(deterministic seconds\) must be at least 0")):
        with pytest.raises(UsageError, match=said):
            plan(gt, demos[0], **kw)
    with pytest.raises(UsageError, match="the inventory must be a Scene"):
        plan(gt, demos)
    with pytest.raises(UsageError, match="thin must be at least 1"):
        sample(gt, demos[0], 2, thin=0)


def test_import_options_take_sets_of_names():
    from parcc.io import ImportOptions
    with pytest.raises(UsageError, match=r"fixed must be a list of names.*\['bottlex'\]"):
        ImportOptions(fixed="bottlex")
    assert ImportOptions(fixed=["shelf"]).fixed == frozenset({"shelf"})
    with pytest.raises(UsageError, match="tolerance must be a finite number"):
        ImportOptions(tolerance="auto")
