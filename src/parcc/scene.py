"""Scenes: a space and a list of classed boxes, their JSON form and its validation.

SPEC.md §1.  A file holds one scene, a JSON list of scenes, or
``{"scenes": [...]}``.  Coordinates are y-up; an object's ``x``, ``y`` is the
centre of its box.

Validation is written out here rather than delegated to a schema library: the
rules are few, every message must name the file, the scene, the object and the
field, and the command line must start fast (inference of a whole study runs in
well under a second, imports included).

>>> s = Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10},
...                      "objects": [{"class": "R", "x": 5, "y": 5, "width": 2, "height": 2}]})
>>> s.objects[0].id, s.objects[0].xmin
('o0', 4.0)
>>> Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10},
...                  "objects": [{"class": "R", "x": 5, "y": 5, "width": -2, "height": 2}]})
Traceback (most recent call last):
...
parcc.errors.SceneError: object #0, field 'width': must be positive, got -2
"""

from __future__ import annotations

import json
import math
import sys
from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import IO, Any, Callable, ClassVar, Iterable, Mapping, Sequence, cast

import numpy as np

from . import limits
from .errors import SceneError, UsageError
from .geometry import Boxes

__all__ = [
    "Space",
    "Box",
    "Scene",
    "SceneReport",
    "load_scenes",
    "loads_scenes",
    "scenes_from_json",
    "scenes_to_json",
    "dump_scenes",
    "validate_scene",
    "judged",
    "DEFAULT_TOLERANCE",
]

DEFAULT_TOLERANCE = 1e-9

_OBJECT_FIELDS = {"id", "class", "x", "y", "width", "height", "fixed", "meta"}
_SCENE_FIELDS = {"space", "tolerance", "objects", "meta"}
_SPACE_FIELDS = ("xmin", "ymin", "xmax", "ymax")


@dataclass(frozen=True, slots=True)
class Space:
    """The rectangle where objects may be placed."""

    xmin: float
    ymin: float
    xmax: float
    ymax: float

    def __post_init__(self) -> None:
        # SPEC.md §1 for a space built in Python, as for one read from JSON
        for name in _SPACE_FIELDS:
            if not _finite(getattr(self, name)):
                raise SceneError(f"space: field {name!r} must be a finite number, got {getattr(self, name)!r}")
        if not (self.xmin < self.xmax and self.ymin < self.ymax):
            raise SceneError(f"space: xmin < xmax and ymin < ymax are needed, got ({self.xmin}, {self.ymin}) to "
                             f"({self.xmax}, {self.ymax})")

    @property
    def width(self) -> float:
        """xmax − xmin."""
        return self.xmax - self.xmin

    @property
    def height(self) -> float:
        """ymax − ymin."""
        return self.ymax - self.ymin

    def to_dict(self) -> dict[str, float]:
        """The space as JSON (SPEC.md §1)."""
        return {"xmin": self.xmin, "ymin": self.ymin, "xmax": self.xmax, "ymax": self.ymax}


@dataclass(frozen=True, slots=True)
class Box:
    """One object: an axis-aligned box with a class, given by centre and extent.

    ``fixed`` marks parts of the environment (box walls) that are never moved.
    ``meta`` is free data carried along unchanged; it takes no part in
    comparisons.
    """

    id: str
    cls: str
    x: float
    y: float
    width: float
    height: float
    fixed: bool = False
    meta: Mapping[str, Any] | None = field(default=None, compare=False, hash=False, repr=False)

    def __post_init__(self) -> None:
        # SPEC.md §1 for an object built in Python, as for one read from JSON; a position may be NaN
        # (an inventory's object, not placed yet), never infinite.  Boxes are made in the samplers' and
        # planners' loops: the common case is one comparison chain, the messages come after it.
        w, h, x, y = self.width, self.height, self.x, self.y
        if type(w) is float and type(h) is float and type(x) is float and type(y) is float \
                and 0 < w < math.inf and 0 < h < math.inf and (-math.inf < x < math.inf or x != x) \
                and (-math.inf < y < math.inf or y != y) and type(self.id) is str and self.id \
                and type(self.cls) is str and self.cls and type(self.fixed) is bool:
            return
        if not (isinstance(self.id, str) and self.id and isinstance(self.cls, str) and self.cls):
            raise SceneError(f"object {self.id!r}: the id and the class must be non-empty text, got "
                             f"{self.id!r} and {self.cls!r}")
        for name in ("width", "height"):
            v = getattr(self, name)
            if not (_finite(v) and v > 0):
                raise SceneError(f"object {self.id!r}: field {name!r} must be a positive finite number, got {v!r}")
        for name in ("x", "y"):
            v = getattr(self, name)
            if not (_finite(v) or (isinstance(v, float) and math.isnan(v))):
                raise SceneError(f"object {self.id!r}: field {name!r} must be a finite number (or NaN for an "
                                 f"object not placed yet), got {v!r}")
        if not isinstance(self.fixed, bool):
            raise SceneError(f"object {self.id!r}: field 'fixed' must be True or False, got {self.fixed!r}")

    @property
    def placed(self) -> bool:
        """Whether the object has a position (an inventory's may not, yet)."""
        return not (math.isnan(self.x) or math.isnan(self.y))

    @property
    def xmin(self) -> float:
        return self.x - self.width / 2

    @property
    def xmax(self) -> float:
        return self.x + self.width / 2

    @property
    def ymin(self) -> float:
        return self.y - self.height / 2

    @property
    def ymax(self) -> float:
        return self.y + self.height / 2

    def moved(self, x: float, y: float) -> "Box":
        """The same object with its centre at (x, y)."""
        return replace(self, x=x, y=y)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "id": self.id,
            "class": self.cls,
            "x": _num_out(self.x),
            "y": _num_out(self.y),
            "width": _num_out(self.width),
            "height": _num_out(self.height),
        }
        if self.fixed:
            d["fixed"] = True
        if self.meta:
            d["meta"] = dict(self.meta)
        return d


@dataclass(frozen=True, slots=True)
class Scene:
    """A space, a tolerance and the objects in it."""

    space: Space
    objects: tuple[Box, ...]
    tolerance: float = DEFAULT_TOLERANCE
    meta: Mapping[str, Any] | None = field(default=None, compare=False, hash=False, repr=False)
    #: every object has a position (an inventory's objects may not, yet); found once, when the scene is made
    placed: bool = field(init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.space, Space):
            raise SceneError(f"a scene's space must be a Space, got {type(self.space).__name__}")
        if not isinstance(self.objects, tuple):
            object.__setattr__(self, "objects", tuple(self.objects))   # hashable, as a frozen scene should be
        bad = next((o for o in self.objects if type(o) is not Box and not isinstance(o, Box)), None)
        if bad is not None:
            raise SceneError(f"a scene's objects must be Boxes, got {type(bad).__name__}")
        if not (_finite(self.tolerance) and self.tolerance >= 0):
            raise SceneError(f"field 'tolerance' must be a finite number ≥ 0, got {self.tolerance!r}")
        if len({o.id for o in self.objects}) != len(self.objects):
            dup = next(i for i, k in Counter(o.id for o in self.objects).items() if k > 1)
            raise SceneError(f"object id {dup!r} is used twice: ids must be unique within a scene")
        object.__setattr__(self, "placed", all(o.x == o.x and o.y == o.y for o in self.objects))   # NaN ≠ NaN

    # -- views ---------------------------------------------------------------
    @property
    def classes(self) -> tuple[str, ...]:
        """The classes present, in order of first appearance."""
        return tuple(dict.fromkeys(o.cls for o in self.objects))

    def of_class(self, cls: str) -> tuple[Box, ...]:
        """The objects of one class, in scene order."""
        return tuple(o for o in self.objects if o.cls == cls)

    def class_counts(self) -> dict[str, int]:
        """How many objects of each class, in order of first appearance."""
        return dict(Counter(o.cls for o in self.objects))

    def by_id(self, id: str) -> Box:
        """The object with this id (a KeyError naming it, when there is none)."""
        for o in self.objects:
            if o.id == id:
                return o
        raise KeyError(f"no object with id {id!r} in this scene")

    def with_objects(self, objects: Iterable[Box]) -> "Scene":
        """The same space and tolerance with other objects."""
        return replace(self, objects=tuple(objects))

    # -- JSON ----------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"space": self.space.to_dict()}
        if self.tolerance != DEFAULT_TOLERANCE:
            d["tolerance"] = self.tolerance
        d["objects"] = [o.to_dict() for o in self.objects]
        if self.meta:
            d["meta"] = dict(self.meta)
        return d

    @classmethod
    def from_dict(
        cls,
        data: Any,
        *,
        index: int | None = None,
        filename: str | None = None,
        require_positions: bool = True,
    ) -> "Scene":
        """Validate one scene given as parsed JSON (SPEC.md §1)."""
        return _scene_from_json(data, index, filename, require_positions)

    #: How notebooks draw a scene (SVG text).  Set by :mod:`parcc.io.notebook`:
    #: pictures belong to ``parcc.io``, a layer above; while it is None,
    #: notebooks show the plain repr.
    notebook_svg: ClassVar[Callable[[Scene], str] | None] = None

    def _repr_svg_(self) -> str | None:
        draw = Scene.notebook_svg
        return None if draw is None else draw(self)


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def judged(scenes: Any, name: str = "scenes") -> list[Scene]:
    """``scenes`` (a Scene, or a list or tuple of them) as a list, every object placed: what a formula can be
    judged on.  A UsageError names what was given instead (a file name: read it with load_scenes), and a
    SceneError the object without a position (an inventory's, to be placed first)."""
    one = isinstance(scenes, Scene)
    items = [scenes] if one else scenes
    if not isinstance(items, (list, tuple)) or not all(isinstance(s, Scene) for s in items):
        got = type(scenes).__name__ if not isinstance(items, (list, tuple)) else \
            f"a list holding {type(next(s for s in items if not isinstance(s, Scene))).__name__}"
        hint = " (read a file with parcc.load_scenes)" if isinstance(scenes, (str, Path)) else ""
        raise UsageError(f"{name} must be a Scene or a list of Scenes, got {got}{hint}")
    for i, s in enumerate(items):
        if not s.placed:
            o = next(o for o in s.objects if not o.placed)
            where = "" if one else f"scene {i}, "
            raise SceneError(f"{where}object {o.id!r} has no position (an inventory's object?): a formula is "
                             "judged on placed objects; place it first (parcc.plan.plan)")
    return list(items)


def _num_out(v: float) -> float | int:
    return int(v) if float(v).is_integer() and abs(v) < 2**53 else v


# ------------------------------------------------------------------------------
# Validation


def _err(msg: str, filename: str | None, scene: int | None, obj: str | int | None = None,
         fld: str | None = None) -> SceneError:
    return SceneError(msg, filename=filename, scene=scene, obj=obj, field=fld)


def _number(value: Any, what: str, filename: str | None, scene: int | None, obj: str | int | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _err(f"must be a number, got {_show(value)}", filename, scene, obj, what)
    try:
        f = float(value)
    except OverflowError:
        raise _err(f"number is too large: {_show(value)}", filename, scene, obj, what) from None
    if not math.isfinite(f):
        raise _err(f"must be a finite number, got {_show(value)}", filename, scene, obj, what)
    return f


def _show(value: Any) -> str:
    try:
        text = json.dumps(value, allow_nan=True)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _scene_from_json(data: Any, index: int | None, filename: str | None, require_positions: bool) -> Scene:
    if not isinstance(data, dict):
        raise _err(f"a scene must be a JSON object, got {_show(data)}", filename, index)
    unknown = sorted(set(data) - _SCENE_FIELDS)
    if unknown:
        raise _err(f"unknown field (expected one of {sorted(_SCENE_FIELDS)})", filename, index, None, unknown[0])
    if "space" not in data:
        raise _err("missing field", filename, index, None, "space")
    space_d = data["space"]
    if not isinstance(space_d, dict):
        raise _err(f"must be an object with xmin, ymin, xmax, ymax, got {_show(space_d)}", filename, index, None,
                   "space")
    extra = sorted(set(space_d) - set(_SPACE_FIELDS))
    if extra:
        # as for scenes and objects: a misspelt or foreign key is refused, not ignored
        raise _err(f"unknown field (expected one of {list(_SPACE_FIELDS)})", filename, index, None,
                   f"space.{extra[0]}")
    vals = []
    for k in _SPACE_FIELDS:
        if k not in space_d:
            raise _err("missing field", filename, index, None, f"space.{k}")
        vals.append(_number(space_d[k], f"space.{k}", filename, index))
    xmin, ymin, xmax, ymax = vals
    if not (xmin < xmax):
        raise _err(f"xmin must be less than xmax, got {xmin} and {xmax}", filename, index, None, "space")
    if not (ymin < ymax):
        raise _err(f"ymin must be less than ymax, got {ymin} and {ymax}", filename, index, None, "space")
    space = Space(*vals)

    tol = DEFAULT_TOLERANCE
    if "tolerance" in data:
        tol = _number(data["tolerance"], "tolerance", filename, index)
        if tol < 0:
            raise _err(f"must not be negative, got {_show(data['tolerance'])}", filename, index, None, "tolerance")

    if "objects" not in data:
        raise _err("missing field", filename, index, None, "objects")
    objs_d = data["objects"]
    if not isinstance(objs_d, list):
        raise _err(f"must be a list, got {_show(objs_d)}", filename, index, None, "objects")
    limits.check_object_count(len(objs_d), filename, index)
    objects = []
    seen: dict[str, int] = {}
    for i, od in enumerate(objs_d):
        o = _object_from_json(od, i, index, filename, require_positions)
        if o.id in seen:
            raise _err(f"duplicate id (also object #{seen[o.id]})", filename, index, o.id, "id")
        seen[o.id] = i
        objects.append(o)
    meta = data.get("meta")
    if meta is not None and not isinstance(meta, dict):
        raise _err("must be an object", filename, index, None, "meta")
    return Scene(space, tuple(objects), tol, meta)


def _object_from_json(od: Any, i: int, scene: int | None, filename: str | None, require_positions: bool) -> Box:
    if not isinstance(od, dict):
        raise _err(f"an object must be a JSON object, got {_show(od)}", filename, scene, i)
    raw_id = od.get("id", f"o{i}")
    if not isinstance(raw_id, str) or raw_id == "":
        raise _err(f"must be a non-empty string, got {_show(raw_id)}", filename, scene, i, "id")
    ref: str | int = raw_id if "id" in od else i
    unknown = sorted(set(od) - _OBJECT_FIELDS)
    if unknown:
        raise _err(f"unknown field (expected one of {sorted(_OBJECT_FIELDS)})", filename, scene, ref, unknown[0])
    if "class" not in od:
        raise _err("missing field", filename, scene, ref, "class")
    cls = od["class"]
    if not isinstance(cls, str):
        raise _err(f"must be a string, got {_show(cls)}", filename, scene, ref, "class")
    if not cls.strip():
        raise _err("must not be empty", filename, scene, ref, "class")
    fixed = od.get("fixed", False)
    if not isinstance(fixed, bool):
        raise _err(f"must be true or false, got {_show(fixed)}", filename, scene, ref, "fixed")
    nums: dict[str, float] = {}
    for k in ("x", "y", "width", "height"):
        if k not in od or od[k] is None:
            if k in ("x", "y") and not require_positions and not fixed:
                nums[k] = math.nan
                continue
            raise _err("missing field", filename, scene, ref, k)
        nums[k] = _number(od[k], k, filename, scene, ref)
    for k in ("width", "height"):
        if nums[k] <= 0:
            raise _err(f"must be positive, got {_show(od[k])}", filename, scene, ref, k)
    meta = od.get("meta")
    if meta is not None and not isinstance(meta, dict):
        raise _err("must be an object", filename, scene, ref, "meta")
    return Box(raw_id, cls, nums["x"], nums["y"], nums["width"], nums["height"], fixed, meta)


# ------------------------------------------------------------------------------
# Files


def scenes_from_json(data: Any, filename: str | None = None, *, require_positions: bool = True) -> list[Scene]:
    """Scenes from parsed JSON in any of the three shapes of SPEC.md §1."""
    if isinstance(data, dict) and "scenes" in data and "objects" not in data:
        extra = sorted(set(data) - {"scenes", "meta"})
        if extra:
            raise _err("unknown top-level field next to 'scenes'", filename, None, None, extra[0])
        data = data["scenes"]
        if not isinstance(data, list):
            raise _err(f"must be a list, got {_show(data)}", filename, None, None, "scenes")
    if isinstance(data, list):
        limits.check_scene_count(len(data), filename)
        return [_scene_from_json(d, i, filename, require_positions) for i, d in enumerate(data)]
    if isinstance(data, dict):
        return [_scene_from_json(data, None, filename, require_positions)]
    raise _err(
        f"expected a scene, a list of scenes or {{\"scenes\": [...]}}, got {_show(data)}", filename, None
    )


def parse_json_text(text: str | bytes, filename: str | None = None) -> Any:
    """JSON text to data, within the limits of :mod:`parcc.limits`, with located errors."""
    limits.check_text(text, filename)
    if isinstance(text, bytes):
        try:
            # utf-8-sig: files saved by some Windows editors start with a byte-order mark.
            text = text.decode("utf-8-sig")
        except UnicodeDecodeError as e:
            raise _err(f"not valid UTF-8 (byte {e.start})", filename, None) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise _err(f"invalid JSON at line {e.lineno}, column {e.colno}: {e.msg}", filename, None) from None
    except RecursionError:
        raise _err("JSON nested too deeply", filename, None) from None
    except ValueError as e:  # e.g. an integer of over 4,300 digits
        raise _err(f"invalid JSON: {str(e).split(':')[0]}", filename, None) from None


def loads_scenes(text: str | bytes, filename: str | None = None, *, require_positions: bool = True) -> list[Scene]:
    """Parse and validate scene JSON text."""
    data = parse_json_text(text, filename)
    return scenes_from_json(data, filename, require_positions=require_positions)


def read_text(path: str | Path | IO[str]) -> tuple[bytes | str, str]:
    """The contents of a path (``-`` is standard input) and the name to report."""
    if hasattr(path, "read"):
        stream = cast(IO[str], path)
        return stream.read(), getattr(stream, "name", "<stream>")
    if str(path) == "-":
        return sys.stdin.buffer.read(), "<stdin>"
    p = Path(path)
    try:
        return p.read_bytes(), str(path)
    except FileNotFoundError:
        raise SceneError("no such file", filename=str(path)) from None
    except IsADirectoryError:
        raise SceneError("is a directory, not a file", filename=str(path)) from None
    except OSError as e:
        raise SceneError(f"cannot read: {e.strerror}", filename=str(path)) from None


def load_scenes(path: str | Path | IO[str], *, require_positions: bool = True) -> list[Scene]:
    """Read and validate a scenes file (``-`` reads standard input)."""
    text, name = read_text(path)
    return loads_scenes(text, name, require_positions=require_positions)


def scenes_to_json(scenes: Sequence[Scene]) -> dict[str, Any]:
    """``{"scenes": [...]}``, the canonical file shape."""
    return {"scenes": [s.to_dict() for s in scenes]}


def dump_scenes(scenes: Sequence[Scene], fp: IO[str] | str | Path) -> None:
    """Write scenes as ``{"scenes": [...]}`` JSON."""
    text = json.dumps(scenes_to_json(scenes), indent=1) + "\n"
    if isinstance(fp, (str, Path)):
        Path(fp).write_text(text)
    else:
        fp.write(text)


# ------------------------------------------------------------------------------
# Reports


@dataclass(frozen=True, slots=True)
class SceneReport:
    """What ``parcc validate`` reports for one scene."""

    overlaps: tuple[tuple[str, str], ...]
    outside: tuple[str, ...]
    classes: dict[str, int]

    @property
    def ok(self) -> bool:
        return not self.overlaps and not self.outside


def validate_scene(scene: Scene, block: int = 256) -> SceneReport:
    """Overlapping pairs (interiors meet by more than the tolerance), objects outside the space, class counts.

    Pairs are found by a sweep along x: with the objects sorted by their west edge, an object can only
    overlap those after it whose west edge lies before its east edge (less the tolerance).  A block of
    ``block`` objects is compared with that window alone, so time and memory grow with the objects that
    are near each other, not with the square of the scene (20,000 objects took 23 s and 1.4 GB before).
    """
    objs = scene.objects
    t = scene.tolerance
    b = Boxes.of(objs)
    sp = scene.space
    out_mask = (b.xmin < sp.xmin - t) | (b.ymin < sp.ymin - t) | (b.xmax > sp.xmax + t) | (b.ymax > sp.ymax + t)
    outside = tuple(objs[i].id for i in np.flatnonzero(out_mask))
    order = np.argsort(b.xmin, kind="stable")
    xmin, xmax, ymin, ymax = b.xmin[order], b.xmax[order], b.ymin[order], b.ymax[order]
    found: list[tuple[int, int]] = []
    n = len(objs)
    for start in range(0, n, block):
        stop = min(n, start + block)
        # the window: from this block on, up to the last west edge that the block's east edges pass
        hi = max(stop, int(np.searchsorted(xmin, float(xmax[start:stop].max()) - t, side="left")))
        ox = np.minimum(xmax[start:stop, None], xmax[None, start:hi]) - np.maximum(xmin[start:stop, None],
                                                                                   xmin[None, start:hi])
        oy = np.minimum(ymax[start:stop, None], ymax[None, start:hi]) - np.maximum(ymin[start:stop, None],
                                                                                   ymin[None, start:hi])
        ii, jj = np.nonzero((ox > t) & (oy > t))
        ii, jj = ii + start, jj + start
        keep = jj > ii
        for i, j in zip(order[ii[keep]], order[jj[keep]], strict=True):
            found.append((min(int(i), int(j)), max(int(i), int(j))))
    # in the scene's order, as before the sweep: by the first object, then the second
    pairs = [(objs[i].id, objs[j].id) for i, j in sorted(found)]
    return SceneReport(tuple(pairs), outside, scene.class_counts())
