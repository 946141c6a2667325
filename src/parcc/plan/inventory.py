"""Inventories: what the planner is asked to place (SPEC.md §7).

An inventory is a scene file whose first scene gives the space, the fixed
objects (which stay where they are) and the movable objects (which are placed
anew).  A movable object may omit ``x`` and ``y``, and a line
``{"class": "Apple", "width": 2, "height": 2, "count": 3}`` stands for three
such objects, with ids ``Apple0``, ``Apple1``, ``Apple2`` (skipping ids
already taken).

>>> inv = inventory_from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10},
...     "objects": [{"class": "A", "width": 1, "height": 2, "count": 2}]})
>>> [(o.id, o.width, o.height) for o in inv.objects]
[('A0', 1.0, 2.0), ('A1', 1.0, 2.0)]
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import IO, Any

from ..errors import SceneError, UsageError
from ..logic.ast import formula_name
from ..scene import Box, Scene, parse_json_text, read_text

__all__ = ["inventory_from_dict", "load_inventory", "loads_inventory", "parse_object_arg"]

_COUNT_FIELDS = {"class", "width", "height", "count", "id", "meta"}


def _err(msg: str, filename, scene, obj=None, fld=None) -> SceneError:
    return SceneError(msg, filename=filename, scene=scene, obj=obj, field=fld)


def _first_scene(data: Any, filename: str | None) -> tuple[Any, int | None]:
    if isinstance(data, dict) and "scenes" in data and "objects" not in data:
        data = data["scenes"]
        if not isinstance(data, list):
            raise _err("must be a list of scenes", filename, None, None, "scenes")
    if isinstance(data, list):
        if not data:
            raise _err("holds no scene; an inventory needs one", filename, None)
        return data[0], 0
    return data, None


def _expand(objs: list, filename, scene) -> list:
    if not any(isinstance(o, dict) and "count" in o for o in objs):
        return objs
    taken = {o.get("id") for o in objs if isinstance(o, dict) and "count" not in o}
    out = []
    for i, od in enumerate(objs):
        if not isinstance(od, dict) or "count" not in od:
            if isinstance(od, dict) and "id" not in od and f"o{i}" not in taken:
                # The default id of SPEC §1 counts objects as written, not as expanded.
                od = {"id": f"o{i}", **od}
                taken.add(od["id"])
            out.append(od)
            continue
        ref = od["id"] if isinstance(od.get("id"), str) else i
        unknown = sorted(set(od) - _COUNT_FIELDS)
        if unknown:
            raise _err(f"unknown field for a counted object (expected one of {sorted(_COUNT_FIELDS)})",
                       filename, scene, ref, unknown[0])
        n = od["count"]
        if isinstance(n, bool) or not isinstance(n, int):
            raise _err(f"must be a whole number, got {json.dumps(n)}", filename, scene, ref, "count")
        if n < 0:
            raise _err(f"must not be negative, got {n}", filename, scene, ref, "count")
        for fld in ("class", "width", "height"):
            if fld not in od:
                raise _err("missing field", filename, scene, ref, fld)
        cls = od["class"]
        if not isinstance(cls, str) or not cls.strip():
            raise _err(f"must be a non-empty string, got {json.dumps(cls)}", filename, scene, ref, "class")
        # ids: the "id" field, if given, is a prefix; otherwise the class name.
        prefix = od.get("id", cls)
        if not isinstance(prefix, str) or not prefix:
            raise _err("must be a non-empty string", filename, scene, ref, "id")
        k = 0
        for _ in range(n):
            while f"{prefix}{k}" in taken:
                k += 1
            oid = f"{prefix}{k}"
            taken.add(oid)
            item = {"id": oid, "class": cls, "width": od["width"], "height": od["height"]}
            if "meta" in od:
                item["meta"] = od["meta"]
            out.append(item)
    return out


def inventory_from_dict(data: Any, filename: str | None = None) -> Scene:
    """The inventory scene from parsed JSON (a scene, a list, or ``{"scenes": [...]}``).

    Movable objects may lack ``x`` and ``y`` (they get NaN) or carry a
    ``count``; errors name the file, the scene, the object and the field.
    """
    if isinstance(data, Scene):
        return data
    scene_d, index = _first_scene(data, filename)
    if isinstance(scene_d, dict) and isinstance(scene_d.get("objects"), list):
        scene_d = dict(scene_d, objects=_expand(scene_d["objects"], filename, index))
    return Scene.from_dict(scene_d, index=index, filename=filename, require_positions=False)


def loads_inventory(text: str | bytes, filename: str | None = None) -> Scene:
    """An inventory from JSON text."""
    data = parse_json_text(text, filename)
    return inventory_from_dict(data, filename)


def load_inventory(path: str | Path | IO[str]) -> Scene:
    """Read an inventory file (``-`` is standard input)."""
    text, name = read_text(path)
    return loads_inventory(text, name)


_OBJECT_ARG = re.compile(
    r"(?P<cls>[A-Za-z_][A-Za-z0-9_-]*):(?P<w>[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)[xX*]"
    r"(?P<h>[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\Z"
)


def parse_object_arg(text: str, taken: set[str] | None = None, counters: dict[str, int] | None = None) -> Box:
    """A new object from ``CLASS:WxH`` (e.g. ``Apple:2x2``), with a fresh id.  ``counters``: where each class's
    search for a free number starts, kept between calls (thousands of objects of one class, each found
    without going through the numbers taken before)."""
    m = _OBJECT_ARG.match(text.strip())
    if not m:
        cls = text.strip().partition(":")[0]
        if ":" in text and cls and formula_name(cls) != cls:
            raise UsageError(f"--object {text!r}: the class {cls!r} is not a name a specification can hold "
                             f"(a letter or '_', then letters, digits, '_' or '-'); say {formula_name(cls)!r}")
        raise UsageError(f"--object {text!r}: expected CLASS:WIDTHxHEIGHT, e.g. Apple:2x2")
    w, h = float(m["w"]), float(m["h"])
    if not (0 < w < math.inf and 0 < h < math.inf):
        raise UsageError(f"--object {text!r}: width and height must be positive finite numbers")
    taken = taken if taken is not None else set()
    k = counters.get(m["cls"], 0) if counters is not None else 0
    while f"{m['cls']}{k}" in taken:
        k += 1
    oid = f"{m['cls']}{k}"
    taken.add(oid)
    if counters is not None:
        counters[m["cls"]] = k + 1
    return Box(oid, m["cls"], float("nan"), float("nan"), w, h)
