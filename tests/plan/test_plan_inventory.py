"""Inventories: movable objects without positions, counted objects, located errors."""

from __future__ import annotations

import json
import math
from fractions import Fraction

import pytest

from parcc import Scene
from parcc.errors import SceneError
from parcc.plan import inventory_from_dict, load_inventory, loads_inventory
from parcc.plan.grid import derive_resolution, gcd_of
from parcc.plan.inventory import parse_object_arg

from .helpers import inventory


def test_counted_objects_expand_with_fresh_ids():
    inv = inventory_from_dict(inventory(objects=[
        {"id": "Apple1", "class": "Apple", "width": 2, "height": 2},
        {"class": "Apple", "width": 2, "height": 2, "count": 3},
        {"class": "Can", "width": 1, "height": 3, "count": 0},
        {"class": "Nut", "width": 1, "height": 1, "x": 3, "y": 4},
    ]))
    assert [o.id for o in inv.objects] == ["Apple1", "Apple0", "Apple2", "Apple3", "o3"]
    assert all(math.isnan(o.x) for o in inv.objects[:4])
    assert inv.objects[4].x == 3


def test_first_scene_of_a_scenes_file(tmp_path):
    p = tmp_path / "inv.json"
    p.write_text(json.dumps({"scenes": [inventory(objects=[{"class": "A", "width": 1, "height": 1, "count": 2}]),
                                        inventory(objects=[])]}))
    inv = load_inventory(p)
    assert isinstance(inv, Scene) and len(inv.objects) == 2


@pytest.mark.parametrize("obj,field", [
    ({"class": "A", "width": 1, "height": 1, "count": -1}, "count"),
    ({"class": "A", "width": 1, "height": 1, "count": True}, "count"),
    ({"class": "A", "height": 1, "count": 2}, "width"),
    ({"class": "A", "width": 1, "height": 1, "count": 2, "x": 3}, "x"),
    ({"class": "", "width": 1, "height": 1, "count": 2}, "class"),
    ({"class": "A", "width": -1, "height": 1, "count": 2}, "width"),
    ({"class": "A", "width": 1}, "height"),
])
def test_bad_inventory_is_located(obj, field):
    text = json.dumps(inventory(objects=[{"class": "B", "width": 1, "height": 1}, obj]))
    with pytest.raises(SceneError) as e:
        loads_inventory(text, "inv.json")
    assert e.value.field == field and e.value.filename == "inv.json"
    assert "inv.json" in str(e.value) and field in str(e.value)


def test_bad_json_and_empty_file():
    with pytest.raises(SceneError, match="line 1"):
        loads_inventory("{", "x.json")
    with pytest.raises(SceneError, match="no scene"):
        loads_inventory("[]", "x.json")


def test_object_arguments():
    taken = {"Apple0"}
    b = parse_object_arg("Apple:2x1.5", taken)
    assert (b.id, b.cls, b.width, b.height) == ("Apple1", "Apple", 2.0, 1.5)


def test_resolution_is_the_gcd_of_extents_and_edges():
    assert gcd_of([Fraction(3, 2), Fraction(2), Fraction(0)]) == Fraction(1, 2)
    inv = inventory_from_dict(inventory(objects=[
        {"class": "W", "x": 3.5, "y": 5, "width": 1, "height": 10, "fixed": True},
        {"class": "A", "width": 2, "height": 2, "count": 2},
    ]))
    assert derive_resolution(inv, [1, 2]) == Fraction(1)  # wall edges 3 and 4
    inv2 = inventory_from_dict(inventory(objects=[
        {"class": "W", "x": 3.25, "y": 5, "width": 1, "height": 10, "fixed": True},
        {"class": "A", "width": 2, "height": 2},
    ]))
    assert derive_resolution(inv2, [1]) == Fraction(1, 4)
    # An irrational-looking fixed edge is left out of the divisor.
    inv3 = inventory_from_dict(inventory(objects=[
        {"class": "W", "x": math.pi, "y": 5, "width": 1, "height": 10, "fixed": True},
        {"class": "A", "width": 2, "height": 2},
    ]))
    assert derive_resolution(inv3, [1]) == Fraction(2)  # the width 2 and the edges 0, 10
