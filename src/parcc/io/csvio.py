"""CSV tables of objects: ``scene,id,class,x,y,width,height[,fixed]``.

One row per object, with a header row naming the columns (in any order).
Coordinates are already scene units, y up, ``x``/``y`` the centre.  Rows with
the same ``scene`` value form one scene; scenes come in order of first
appearance.  An empty ``id`` gets one made up (``Apple0`` …).  ``fixed`` is
``true``/``false`` (also ``1``/``0``, ``yes``/``no``; empty is false).

The space is ``--space xmin,ymin,xmax,ymax`` when given, or else the bounding
box of each scene's objects (a CSV file has no place for it, so exporting to
CSV and back keeps every relation but may shrink the space).

>>> text = "scene,id,class,x,y,width,height\\n0,a,R,1,1,2,2\\n0,,G,4,1,2,2\\n"
>>> s = csv_text_to_scenes(text)[0]
>>> [o.id for o in s.objects], s.space
(['a', 'G0'], Space(xmin=0.0, ymin=0.0, xmax=5.0, ymax=2.0))
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Sequence

from ..errors import UsageError
from ..scene import Scene, Space, read_text
from .common import AnnotationError, ImportOptions, RawObject, build_scene, finite

__all__ = ["load_csv", "csv_text_to_scenes", "scenes_to_csv", "COLUMNS"]

COLUMNS = ("scene", "id", "class", "x", "y", "width", "height")
_TRUE = {"true", "1", "yes", "y", "t"}
_FALSE = {"false", "0", "no", "n", "f", ""}


def load_csv(path: str | Path, opts: ImportOptions | None = None, *, space: Space | None = None) -> list[Scene]:
    """Read a CSV file (``-`` is standard input) into scenes."""
    raw, name = read_text(path)
    if isinstance(raw, bytes):
        try:
            raw = raw.decode("utf-8-sig")
        except UnicodeDecodeError as e:
            raise AnnotationError(f"not valid UTF-8 (byte {e.start})", filename=name) from None
    return csv_text_to_scenes(raw, opts, filename=name, space=space)


def csv_text_to_scenes(
    text: str, opts: ImportOptions | None = None, *, filename: str | None = None, space: Space | None = None
) -> list[Scene]:
    """Scenes from CSV text (see the module docstring)."""
    fn = filename
    reader = csv.reader(io.StringIO(text.lstrip("\ufeff")))
    try:
        header = next(reader)
    except StopIteration:
        raise AnnotationError("empty file: expected a header row " + ",".join(COLUMNS), filename=fn) from None
    except csv.Error as e:
        raise AnnotationError(f"bad CSV: {e}", filename=fn, line=reader.line_num) from None
    cols = [h.strip().lower() for h in header]
    for c in cols:
        if c not in COLUMNS and c != "fixed":
            raise AnnotationError(
                f"unknown column {c!r} (expected {', '.join(COLUMNS)} and maybe fixed)", filename=fn, line=1
            )
    missing = [c for c in COLUMNS if c not in cols]
    if missing:
        raise AnnotationError(f"missing column {missing[0]!r} in the header row", filename=fn, line=1)
    if len(set(cols)) != len(cols):
        raise AnnotationError("a column appears twice in the header row", filename=fn, line=1)
    at = {c: i for i, c in enumerate(cols)}

    groups: dict[str, list[RawObject]] = {}
    try:
        for row in reader:
            n = reader.line_num
            if not row or all(not v.strip() for v in row):
                continue
            if len(row) != len(cols):
                raise AnnotationError(f"expected {len(cols)} fields, got {len(row)}", filename=fn, line=n)
            fields = {c: row[k].strip() for c, k in at.items()}
            key = fields["scene"]
            if not key:
                raise AnnotationError("must not be empty", filename=fn, line=n, field="scene")
            cls = fields["class"]
            if not cls:
                raise AnnotationError("must not be empty", filename=fn, line=n, field="class")
            x, y = (finite(fields[c], filename=fn, line=n, fld=c) for c in ("x", "y"))
            w, h = (finite(fields[c], filename=fn, line=n, fld=c, positive=True) for c in ("width", "height"))
            fixed = False
            if "fixed" in at:
                v = fields["fixed"].lower()
                if v not in _TRUE | _FALSE:
                    raise AnnotationError(f"must be true or false, got {fields['fixed']!r}", filename=fn, line=n,
                                          field="fixed")
                fixed = v in _TRUE
            obj = RawObject(cls, x, y, w, h, fields["id"] or None, fixed, None, (fn, n, None))
            groups.setdefault(key, []).append(obj)
    except csv.Error as e:
        raise AnnotationError(f"bad CSV: {e}", filename=fn, line=reader.line_num) from None

    scenes = []
    for key, objs in groups.items():
        sp = space or Space(
            min(o.x - o.width / 2 for o in objs),
            min(o.y - o.height / 2 for o in objs),
            max(o.x + o.width / 2 for o in objs),
            max(o.y + o.height / 2 for o in objs),
        )
        scenes.append(build_scene(sp, objs, opts or ImportOptions(), meta={"source": "csv", "scene": key}, filename=fn))
    return scenes


def _fmt(v: float) -> str:
    return str(int(v)) if float(v).is_integer() and abs(v) < 2**53 else repr(float(v))


def scenes_to_csv(scenes: Sequence[Scene]) -> str:
    """CSV text with the columns ``scene,id,class,x,y,width,height,fixed``; ``scene`` is the index."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(COLUMNS + ("fixed",))
    for i, s in enumerate(scenes):
        for o in s.objects:
            if not o.placed:
                raise UsageError(f"scene {i}, object {o.id!r}: has no position, so it cannot be exported")
            w.writerow([i, o.id, o.cls, _fmt(o.x), _fmt(o.y), _fmt(o.width), _fmt(o.height),
                        "true" if o.fixed else "false"])
    return out.getvalue()
