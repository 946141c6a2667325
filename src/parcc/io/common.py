"""What the importers share: options, class names, located errors, image sizes.

Every importer reads its format into *raw objects* (a source class name and a
box in y-up scene coordinates) and hands them to :func:`build_scene`, which
applies the options in this order:

1. ``rename``: the source name (or its cleaned form) -> a new name; renaming
   two classes to one name merges them;
2. cleaning: characters that a class name in a formula cannot hold (SPEC.md §5)
   become ``_`` ("traffic light" -> ``traffic_light``), and a name that starts
   with a digit gets a leading ``_``;
3. ``only``: keep the objects of these (final) classes;
4. ``fixed``: mark the objects of these (final) classes as fixed.

Object ids are kept when the source has them; otherwise they are the class
followed by a counter, ``Apple0``, ``Apple1``, … within each scene.
"""

from __future__ import annotations

import math
import re
import struct
from dataclasses import dataclass, field
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from ..arguments import names, number
from ..errors import SceneError, UsageError
from ..logic.ast import formula_name
from ..scene import DEFAULT_TOLERANCE, Box, Scene, Space

__all__ = [
    "AnnotationError",
    "ImportOptions",
    "RawObject",
    "build_scene",
    "clean_class",
    "fresh_folder",
    "parse_rename",
    "parse_class_list",
    "parse_image_size",
    "parse_space",
    "image_size",
    "finite",
    "decimals",
    "quantisation",
]


class AnnotationError(SceneError):
    """An annotation file that cannot be read, located by file, line or record, and field.

    ``str(err)`` is like ``labels/a.txt:3, field 'width': must be positive, got -0.1``
    or ``coco.json, annotations[4], field 'bbox': ...``.
    """

    def __init__(
        self,
        message: str,
        *,
        filename: str | None = None,
        line: int | None = None,
        record: str | None = None,
        field: str | None = None,
    ) -> None:
        self.line = line
        self.record = record
        super().__init__(message, filename=filename, field=field)

    def _located(self) -> str:
        parts = []
        if self.filename:
            parts.append(f"{self.filename}:{self.line}" if self.line is not None else self.filename)
        if self.record:
            parts.append(self.record)
        if self.field is not None:
            parts.append(f"field {self.field!r}")
        where = ", ".join(parts)
        return f"{where}: {self.message}" if where else self.message


@dataclass(frozen=True)
class ImportOptions:
    """The options common to every importer (see the module docstring)."""

    fixed: frozenset[str] = frozenset()
    rename: Mapping[str, str] = field(default_factory=dict)
    only: frozenset[str] | None = None
    tolerance: float | None = None  # None: the source's, else the scene default

    def __post_init__(self) -> None:
        # a set of names: a string would be matched as its substrings ("bottlex" made bottles fixed)
        object.__setattr__(self, "fixed", frozenset(names("fixed", self.fixed) or ()))
        if self.only is not None:
            object.__setattr__(self, "only", frozenset(names("only", self.only) or ()))
        if not isinstance(self.rename, Mapping) or not all(isinstance(k, str) and isinstance(v, str)
                                                          for k, v in self.rename.items()):
            raise UsageError(f"rename must map class names to class names, got {self.rename!r}")
        if self.tolerance is not None and number("tolerance", self.tolerance) < 0:
            raise UsageError(f"tolerance must be a finite number >= 0, got {self.tolerance}")


@dataclass
class RawObject:
    """One object as read from a file, in y-up scene coordinates."""

    cls: str
    x: float
    y: float
    width: float
    height: float
    id: str | None = None
    fixed: bool = False
    meta: dict[str, Any] | None = None
    where: tuple = ()  # (filename, line, record) for errors found after reading


#: A class name usable in formulas (SPEC.md §5): ``clean_class("traffic light") == "traffic_light"``.
clean_class = formula_name


def _final_class(raw: str, opts: ImportOptions) -> str:
    new = opts.rename.get(raw)
    if new is None:
        new = opts.rename.get(clean_class(raw), raw)
    return clean_class(new)


def build_scene(
    space: Space,
    objects: Sequence[RawObject],
    opts: ImportOptions,
    *,
    tolerance: float | None = None,
    meta: Mapping[str, Any] | None = None,
    filename: str | None = None,
) -> Scene:
    """A validated :class:`Scene` from raw objects and the import options."""
    boxes: list[Box] = []
    taken: set[str] = {o.id for o in objects if o.id}
    counters: dict[str, int] = {}
    seen: dict[str, tuple] = {}
    for o in objects:
        cls = _final_class(o.cls, opts)
        if opts.only is not None and cls not in opts.only:
            continue
        if o.id:
            oid = o.id
            if oid in seen:
                fn, line, record = (o.where + (None, None, None))[:3]
                raise AnnotationError(f"duplicate id {oid!r}", filename=fn or filename, line=line, record=record,
                                      field="id")
            seen[oid] = o.where
        else:
            k = counters.get(cls, 0)
            while f"{cls}{k}" in taken:
                k += 1
            counters[cls] = k + 1
            oid = f"{cls}{k}"
            taken.add(oid)
        boxes.append(Box(oid, cls, o.x, o.y, o.width, o.height, o.fixed or cls in opts.fixed, o.meta or None))
    if opts.tolerance is not None:
        tol = opts.tolerance
    elif tolerance is not None:
        tol = tolerance
    else:
        tol = DEFAULT_TOLERANCE
    return Scene(space, tuple(boxes), tol, dict(meta) if meta else None)


# ------------------------------------------------------------------------------
# Option values


def parse_class_list(values: Iterable[str] | str | None) -> frozenset[str]:
    """``["A,B", "C"]`` -> ``{"A", "B", "C"}`` (cleaned class names)."""
    if values is None:
        return frozenset()
    if isinstance(values, str):
        values = [values]
    out = set()
    for v in values:
        for part in v.split(","):
            if part.strip():
                out.add(clean_class(part))
    return frozenset(out)


def parse_rename(values: Iterable[str] | None) -> dict[str, str]:
    """``["cup=Cup", "mug=Cup"]`` -> ``{"cup": "Cup", "mug": "Cup"}`` (a merge)."""
    out: dict[str, str] = {}
    for v in values or ():
        for part in v.split(","):
            if not part.strip():
                continue
            old, eq, new = part.partition("=")
            if not eq or not old.strip() or not new.strip():
                raise UsageError(f"--rename wants OLD=NEW, got {part!r}")
            out[old.strip()] = new.strip()
    return out


def parse_image_size(text: str | None) -> tuple[float, float] | None:
    """``"640x480"`` -> ``(640.0, 480.0)``."""
    if text is None:
        return None
    m = re.fullmatch(r"\s*([0-9.eE+]+)\s*[xX×]\s*([0-9.eE+]+)\s*", text)
    try:
        w, h = (float(m.group(1)), float(m.group(2))) if m else (math.nan, math.nan)
    except ValueError:
        w = h = math.nan
    if not (math.isfinite(w) and math.isfinite(h) and w > 0 and h > 0):
        raise UsageError(f"--image-size wants WIDTHxHEIGHT with positive numbers, like 640x480, got {text!r}")
    return w, h


def parse_space(text: str | None) -> Space | None:
    """``"0,0,24,24"`` -> ``Space(0, 0, 24, 24)``."""
    if text is None:
        return None
    parts = text.split(",")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        vals = []
    if len(vals) != 4 or not all(math.isfinite(v) for v in vals) or vals[0] >= vals[2] or vals[1] >= vals[3]:
        raise UsageError(f"--space wants xmin,ymin,xmax,ymax with xmin < xmax and ymin < ymax, got {text!r}")
    return Space(*vals)


# ------------------------------------------------------------------------------
# Image sizes from file headers (no image library needed)


def image_size(path: str | Path) -> tuple[int, int]:
    """Width and height of a PNG, JPEG, GIF or BMP file, read from its header."""
    p = Path(path)
    try:
        with p.open("rb") as f:
            head = f.read(32)
            if head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR":
                w, h = struct.unpack(">II", head[16:24])
                return w, h
            if head[:6] in (b"GIF87a", b"GIF89a"):
                w, h = struct.unpack("<HH", head[6:10])
                return w, h
            if head[:2] == b"BM" and len(head) >= 26:
                w, h = struct.unpack("<ii", head[18:26])
                return abs(w), abs(h)
            if head[:2] == b"\xff\xd8":
                f.seek(2)
                return _jpeg_size(f, str(p))
    except OSError as e:
        raise AnnotationError(f"cannot read image: {e.strerror}", filename=str(p)) from None
    raise AnnotationError("not a PNG, JPEG, GIF or BMP image (cannot read its size)", filename=str(p))


def _jpeg_size(f, name: str) -> tuple[int, int]:
    # Walk the marker segments up to a start-of-frame, which holds the size.
    while True:
        b = f.read(1)
        while b == b"\xff":
            b = f.read(1)
        if not b:
            break
        marker = b[0]
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:
            continue
        seg = f.read(2)
        if len(seg) < 2:
            break
        (length,) = struct.unpack(">H", seg)
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            data = f.read(5)
            if len(data) < 5:
                break
            h, w = struct.unpack(">HH", data[1:5])
            return w, h
        f.seek(length - 2, 1)
    raise AnnotationError("JPEG without a frame header (cannot read its size)", filename=name)


def finite(value: Any, *, filename: str | None, line: int | None = None, record: str | None = None,
           fld: str | None = None, positive: bool = False) -> float:
    """A finite float from ``value``, or a located :class:`AnnotationError`."""

    def bad(msg: str) -> AnnotationError:
        return AnnotationError(msg, filename=filename, line=line, record=record, field=fld)

    if isinstance(value, bool):
        raise bad(f"must be a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        shown = repr(value) if len(repr(value)) <= 40 else repr(value)[:37] + "..."
        raise bad(f"must be a number, got {shown}") from None
    if not math.isfinite(v):
        raise bad(f"must be a finite number, got {value!r}")
    if positive and v <= 0:
        raise bad(f"must be positive, got {value!r}")
    return v


def fresh_folder(path: str | Path, pattern: str, what: str, ignore: Iterable[str] = ()) -> Path:
    """``path`` as a folder to export into, made if need be; refused when it already holds files of ``pattern``
    (other than those named in ``ignore``, which the export writes anew).

    An importer reads every such file of a folder: old ones left beside the new would be read with them,
    as scenes that were never exported (and under the new class names).
    """
    out = Path(path)
    skip = set(ignore)
    old = sorted(p for p in out.glob(pattern) if p.name not in skip) if out.is_dir() else []
    if old:
        raise UsageError(f"{out}: already holds {what} ({old[0].name}, ...): reading the folder back would mix "
                         f"them with the ones written now; export into a new or empty folder")
    out.mkdir(parents=True, exist_ok=True)
    return out


# ------------------------------------------------------------------------------
# Quantisation: the default tolerance of an importer


def decimals(value: Any) -> int:
    """Digits after the decimal point of a number as written (``"0.123456"`` -> 6, ``12`` -> 0, at most 12).

    A whole number written as a float (``10.0``, as many tools write whole pixels) has none: rounding to
    whole pixels, not to tenths.

    >>> decimals("0.123456"), decimals(12), decimals(10.0), decimals("10.0"), decimals("10.50")
    (6, 0, 0, 0, 2)
    """
    if isinstance(value, int) and not isinstance(value, bool):
        return 0
    try:
        if float(value).is_integer():
            return 0
    except (TypeError, ValueError, OverflowError):
        return 0
    text = value.strip() if isinstance(value, str) else repr(float(value))
    try:
        exp = Decimal(text).as_tuple().exponent
    except (InvalidOperation, ValueError):
        return 0
    return min(12, -exp) if isinstance(exp, int) and exp < 0 else 0


def quantisation(digits: int, scale: float = 1.0) -> float | None:
    """The tolerance that covers rounding to ``digits`` decimals of values in units of ``scale``.

    An edge given by one rounded value (a corner) or by two (a corner plus an
    extent, a centre minus half an extent) is off by at most one unit of the
    last digit, so the gap between two edges that meet is off by at most two:
    ``2 * 10**-digits * scale``.  None for whole numbers (``digits`` 0): tools
    that write whole pixels snap boxes to the pixel grid, where touching boxes
    share an edge exactly.
    """
    if digits <= 0:
        return None
    return 2.0 * 10.0 ** -digits * scale
