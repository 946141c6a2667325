"""place(): new objects go in, the others stay, the spec holds or stays completable."""

from __future__ import annotations

import pytest

from parcc import Box, Scene, holds, parse
from parcc.errors import UsageError
from parcc.plan import inventory_from_dict, place

from .helpers import inventory

STACK = parse("EC_N(O, O) | EC_S(O, O)\nDR_E(C, O)")


def start_scene():
    return Scene.from_dict(inventory(objects=[
        {"id": "wall", "class": "W", "x": 0.5, "y": 5, "width": 1, "height": 10, "fixed": True},
        {"id": "o1", "class": "O", "x": 4.5, "y": 0.5, "width": 1, "height": 1},
    ]))


def test_new_object_completes_the_spec_and_the_rest_stays():
    scene = start_scene()
    res = place(STACK, scene, ["O:1x1"], time_limit=5)
    assert res.ok, res.message
    (s,) = res.scenes
    assert s.objects[:2] == scene.objects  # untouched, in place
    new = s.objects[2]
    assert new.cls == "O" and new.id not in {"o1"} and (new.x, new.y) == (4.5, 1.5)  # on top of o1
    assert holds(STACK, s)


def test_impossible_placement_says_so():
    scene = start_scene()
    # A C must be east of every O, but o1 is at x 4..5 and a C of width 6 cannot fit east of it.
    res = place(STACK, scene, [("C", 6, 1), ("O", 1, 1)], time_limit=5)
    assert res.status == "infeasible" and not res.ok
    assert "cannot place" in res.message
    assert [str(c) for c in res.core] == ["DR_E(C, O)"]


def test_remaining_inventory_is_only_required_to_be_completable():
    scene = start_scene()
    # o1 alone violates the stacking rule; one more O (to come later) can fix it.
    rest = inventory_from_dict(inventory(objects=[{"class": "O", "width": 1, "height": 1, "count": 1}]))
    res = place(STACK, scene, [("C", 1, 1)], rest, time_limit=5)
    assert res.ok, res.message
    (s,) = res.scenes
    assert len(s.objects) == 3 and not holds(STACK, s)
    (full,) = res.completions
    assert holds(STACK, full) and len(full.objects) == 4
    assert full.objects[:3] == s.objects
    # Without the remaining O there is no way to satisfy the rule with a C alone.
    assert place(STACK, scene, [("C", 1, 1)], time_limit=5).status == "infeasible"


def test_remaining_objects_can_make_it_impossible():
    scene = start_scene()
    rest = [Box("big", "C", 0, 0, 9, 9)]
    res = place(STACK, scene, [("O", 1, 1)], rest, time_limit=5)
    assert res.status == "infeasible" and "completed with the remaining objects" in res.message


def test_bad_new_objects():
    with pytest.raises(UsageError):
        place(STACK, start_scene(), [], time_limit=5)
    with pytest.raises(UsageError):
        place(STACK, start_scene(), ["O:1"], time_limit=5)
    with pytest.raises(UsageError):
        place(STACK, start_scene(), [("O", -1, 1)], time_limit=5)
