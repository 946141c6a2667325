"""Schemathesis hooks for the studio's API test: the scene rules JSON Schema cannot state.

A scene's space needs ``xmin < xmax`` and ``ymin < ymax``, and its objects'
ids must be unique (SPEC.md §1).  The published schema says so in words (the
descriptions of ``SpaceIn`` and ``ObjectIn.id``) but cannot say it as a
constraint, so a generated scene of four zeros fits the schema and is rightly
refused.  These hooks make every generated scene keep those two rules, and
change nothing else (the request is adjusted just before it is sent): a value
that breaks the schema on purpose (negative data) still breaks it, since
neither rule is part of the schema.

Loaded by ``schemathesis run`` through ``SCHEMATHESIS_HOOKS=schemathesis_hooks``
(see test_openapi.py).
"""

from __future__ import annotations

import math
from typing import Any

import schemathesis

_LARGEST = 1.7976931348623157e308


def _number(v: Any) -> bool:
    """A number the schema allows (exact comparison: an int may be past any double)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and -_LARGEST <= v <= _LARGEST


def _ordered(lo: Any, hi: Any) -> tuple[Any, Any]:
    if not (_number(lo) and _number(hi)) or lo < hi:
        return lo, hi
    lo, hi = min(lo, hi), max(lo, hi)
    if lo == hi:
        # The next double up (or down, at the largest one): the smallest change.
        up = math.nextafter(float(hi), math.inf)
        if math.isfinite(up):
            hi = up
        else:
            lo = math.nextafter(float(lo), -math.inf)
    return lo, hi


def _keep_scene_rules(node: Any) -> None:
    if isinstance(node, dict):
        space = node.get("space")
        if isinstance(space, dict) and all(k in space for k in ("xmin", "xmax", "ymin", "ymax")):
            space["xmin"], space["xmax"] = _ordered(space["xmin"], space["xmax"])
            space["ymin"], space["ymax"] = _ordered(space["ymin"], space["ymax"])
        objects = node.get("objects")
        if isinstance(objects, list):
            # parcc.scene gives an object without an id the id o<index>, and
            # counts it among the ids that must be unique.
            seen: set[str] = set()
            for i, o in enumerate(objects):
                if not isinstance(o, dict):
                    continue
                oid = o.get("id", f"o{i}")
                if not isinstance(oid, str) or not oid:
                    continue
                while oid in seen:
                    oid = f"{oid}~{i}"
                if oid != o.get("id", f"o{i}"):
                    o["id"] = oid
                seen.add(oid)
        for v in node.values():
            _keep_scene_rules(v)
    elif isinstance(node, list):
        for v in node:
            _keep_scene_rules(v)


@schemathesis.hook
def before_call(context: Any, case: Any, kwargs: Any) -> None:
    # before_call rather than map_body: the coverage phase builds its cases
    # without the generation hooks, and every phase calls through here.
    _keep_scene_rules(case.body)
