"""COCO detection files: one scene per image.

A COCO box ``bbox = [x, y, w, h]`` has its top-left corner at ``(x, y)`` in
image coordinates, y pointing down.  A scene is y-up with centre coordinates,
so the object becomes ``x_c = x + w/2``, ``y_c = H - (y + h/2)`` for an image
of height ``H``; the space is the image, ``(0, 0, W, H)``.  The category name
is the class.  Crowd regions (``iscrowd: 1``) mark groups of objects, not
objects, and are left out.

The exporter writes two extra keys that the importer reads back, so a round
trip keeps ids and fixed objects: ``parcc_id`` and ``parcc_fixed`` on each
annotation; and ``parcc_tolerance`` on each image.  Other COCO tools ignore them.

Without ``parcc_tolerance``, an image's tolerance covers the rounding of its
boxes: ``2 * 10**-d`` for boxes written with ``d`` decimals (``0.02`` for two),
and the exact default for whole pixels (:func:`parcc.io.common.quantisation`).

>>> data = {"images": [{"id": 1, "width": 100, "height": 50}],
...         "categories": [{"id": 3, "name": "cup"}],
...         "annotations": [{"id": 7, "image_id": 1, "category_id": 3, "bbox": [10, 0, 20, 10]}]}
>>> s = coco_to_scenes(data)[0]
>>> o = s.objects[0]
>>> (o.cls, o.x, o.y, o.width, o.height), s.space.ymax
(('cup', 20.0, 45.0, 20.0, 10.0), 50.0)
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Sequence

from ..errors import UsageError
from ..scene import Scene, Space, read_text
from .common import AnnotationError, ImportOptions, RawObject, build_scene, decimals, finite, quantisation

__all__ = ["load_coco", "coco_to_scenes", "scenes_to_coco"]


def load_coco(path: str | Path, opts: ImportOptions | None = None, *,
              image_size: tuple[float, float] | None = None) -> list[Scene]:
    """Read a COCO JSON file (``-`` is standard input) into scenes."""
    raw, name = read_text(path)
    if isinstance(raw, bytes):
        try:
            raw = raw.decode("utf-8-sig")  # some editors start the file with a byte-order mark
        except UnicodeDecodeError as e:
            raise AnnotationError(f"not valid UTF-8 (byte {e.start})", filename=name) from None
    try:
        data = json.loads(raw)
    except json.JSONDecodeError as e:
        raise AnnotationError(f"invalid JSON at column {e.colno}: {e.msg}", filename=name, line=e.lineno) from None
    except RecursionError:
        raise AnnotationError("JSON nested too deeply", filename=name) from None
    return coco_to_scenes(data, opts, filename=name, image_size=image_size)


def _key(v: Any) -> Any:
    # COCO ids are ints, but some exporters write them as strings.
    return v if isinstance(v, (int, str)) and not isinstance(v, bool) else None


def _number(value: Any, **where: Any) -> float:
    """:func:`finite`, for JSON: a number written as a string (``"15"``) is refused, as JSON tells the two apart."""
    if isinstance(value, str):
        raise AnnotationError(f"must be a number, got the string {value[:40]!r}", filename=where.get("filename"),
                              record=where.get("record"), field=where.get("fld"))
    return finite(value, **where)


def coco_to_scenes(
    data: Any, opts: ImportOptions | None = None, *, filename: str | None = None,
    image_size: tuple[float, float] | None = None,
) -> list[Scene]:
    """Scenes from parsed COCO JSON, one per image, in the order of ``images``."""
    opts = opts or ImportOptions()
    fn = filename

    def err(msg, record=None, fld=None):
        return AnnotationError(msg, filename=fn, record=record, field=fld)

    if not isinstance(data, dict):
        raise err("a COCO file is a JSON object with 'images', 'annotations' and 'categories'")
    images = data.get("images")
    if not isinstance(images, list):
        raise err("missing, or not a list", fld="images")
    # A file without the key is another kind of file (a list of images, a results file): say so, rather
    # than read every image as empty.  An empty list is an image set without boxes.
    if "annotations" not in data:
        raise err("missing: a COCO file lists its boxes under 'annotations' (an empty list if there are none)",
                  fld="annotations")
    anns = data["annotations"]
    if not isinstance(anns, list):
        raise err("must be a list", fld="annotations")
    if "categories" not in data and anns:
        raise err("missing: the annotations' category_id are names listed under 'categories'", fld="categories")
    cats = data.get("categories", [])
    if not isinstance(cats, list):
        raise err("must be a list", fld="categories")

    names: dict[Any, str] = {}
    for i, c in enumerate(cats):
        rec = f"categories[{i}]"
        if not isinstance(c, dict):
            raise err("must be an object", rec)
        cid = _key(c.get("id"))
        if cid is None:
            raise err("missing, or not an integer or string", rec, "id")
        if cid in names:
            raise err(f"duplicate category id {cid!r}", rec, "id")
        name = c.get("name")
        if not isinstance(name, str) or not name.strip():
            raise err("must be a non-empty string", rec, "name")
        names[cid] = name

    order: list[Any] = []
    info: dict[Any, dict[str, Any]] = {}
    for i, im in enumerate(images):
        rec = f"images[{i}]"
        if not isinstance(im, dict):
            raise err("must be an object", rec)
        iid = _key(im.get("id"))
        if iid is None:
            raise err("missing, or not an integer or string", rec, "id")
        if iid in info:
            raise err(f"duplicate image id {iid!r}", rec, "id")
        if ("width" not in im or "height" not in im) and image_size is not None:
            w, h = image_size
        else:
            for k in ("width", "height"):
                if k not in im:
                    raise err("missing (or give --image-size WxH)", rec, k)
            w = _number(im["width"], filename=fn, record=rec, fld="width", positive=True)
            h = _number(im["height"], filename=fn, record=rec, fld="height", positive=True)
        tol = None
        if "parcc_tolerance" in im:
            tol = _number(im["parcc_tolerance"], filename=fn, record=rec, fld="parcc_tolerance")
            if tol < 0:
                raise err("must not be negative", rec, "parcc_tolerance")
        image_meta: dict[str, Any] = {"source": "coco", "image_id": iid}
        if isinstance(im.get("file_name"), str):
            image_meta["file_name"] = im["file_name"]
        info[iid] = {"w": w, "h": h, "tol": tol, "meta": image_meta, "objects": [], "digits": 0}
        order.append(iid)

    for i, a in enumerate(anns):
        rec = f"annotations[{i}]"
        if not isinstance(a, dict):
            raise err("must be an object", rec)
        if "id" in a:
            rec = f"annotations[{i}] (id {a['id']!r})"
        iid = _key(a.get("image_id"))
        if iid is None:
            raise err("missing, or not an integer or string", rec, "image_id")
        if iid not in info:
            raise err(f"no image has id {iid!r}", rec, "image_id")
        cid = _key(a.get("category_id"))
        if cid is None:
            raise err("missing, or not an integer or string", rec, "category_id")
        if cid not in names:
            raise err(f"no category has id {cid!r}", rec, "category_id")
        if a.get("iscrowd") in (1, True):
            continue
        bbox = a.get("bbox")
        if not isinstance(bbox, list) or len(bbox) != 4:
            raise err("must be a list [x, y, width, height]", rec, "bbox")
        x = _number(bbox[0], filename=fn, record=rec, fld="bbox[0] (x)")
        y = _number(bbox[1], filename=fn, record=rec, fld="bbox[1] (y)")
        w = _number(bbox[2], filename=fn, record=rec, fld="bbox[2] (width)", positive=True)
        h = _number(bbox[3], filename=fn, record=rec, fld="bbox[3] (height)", positive=True)
        oid = a.get("parcc_id")
        if oid is not None and (not isinstance(oid, str) or not oid):
            raise err("must be a non-empty string", rec, "parcc_id")
        fixed = a.get("parcc_fixed", False)
        if not isinstance(fixed, bool):
            raise err("must be true or false", rec, "parcc_fixed")
        meta = None
        if "score" in a:
            meta = {"score": _number(a["score"], filename=fn, record=rec, fld="score")}
        im = info[iid]
        im["digits"] = max(im["digits"], *(decimals(v) for v in bbox))
        # Top-left, y down -> centre, y up.
        im["objects"].append(
            RawObject(names[cid], x + w / 2, im["h"] - (y + h / 2), w, h, oid, fixed, meta, (fn, None, rec))
        )

    return [
        build_scene(Space(0.0, 0.0, info[k]["w"], info[k]["h"]), info[k]["objects"], opts,
                    tolerance=info[k]["tol"] if info[k]["tol"] is not None else quantisation(info[k]["digits"]),
                    meta=info[k]["meta"], filename=fn)
        for k in order
    ]


def scenes_to_coco(scenes: Sequence[Scene]) -> dict[str, Any]:
    """A COCO dict for ``scenes``: image ``i + 1`` is scene ``i``; categories in sorted class order.

    The image is the scene's space: its top-left corner is ``(space.xmin, space.ymax)``.
    """
    classes = sorted({o.cls for s in scenes for o in s.objects})
    cat_id = {c: k + 1 for k, c in enumerate(classes)}
    images: list[dict[str, Any]] = []
    anns: list[dict[str, Any]] = []
    for i, s in enumerate(scenes):
        sp = s.space
        meta = s.meta or {}
        im: dict[str, Any] = {
            "id": i + 1,
            "file_name": meta.get("file_name") if isinstance(meta.get("file_name"), str) else f"scene_{i:04d}.png",
            "width": _num(sp.width),
            "height": _num(sp.height),
        }
        # Always written: without it, the importer would take the file's decimals for rounding.
        im["parcc_tolerance"] = s.tolerance
        images.append(im)
        for o in s.objects:
            if not (_finite(o.x) and _finite(o.y)):
                raise UsageError(f"scene {i}, object {o.id!r}: has no position, so it cannot be exported")
            a: dict[str, Any] = {
                "id": len(anns) + 1,
                "image_id": i + 1,
                "category_id": cat_id[o.cls],
                "bbox": [_num(o.xmin - sp.xmin), _num(sp.ymax - o.ymax), _num(o.width), _num(o.height)],
                "area": _num(o.width * o.height),
                "iscrowd": 0,
                "parcc_id": o.id,
            }
            if o.fixed:
                a["parcc_fixed"] = True
            score = (o.meta or {}).get("score")
            if isinstance(score, (int, float)) and not isinstance(score, bool) and _finite(score):
                a["score"] = score        # a detector's confidence, which the importer keeps in meta
            anns.append(a)
    return {
        "info": {"description": "exported by parcc"},
        "images": images,
        "annotations": anns,
        "categories": [{"id": cat_id[c], "name": c} for c in classes],
    }


def _finite(v: float) -> bool:
    return v == v and abs(v) != float("inf")


def _num(v: float) -> float | int:
    return int(v) if float(v).is_integer() and abs(v) < 2**53 else v
