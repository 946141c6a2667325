"""YOLO label files: one scene per ``.txt`` file.

Each line is ``class cx cy w h`` (optionally followed by a confidence), with
the centre and size normalised by the image's width and height and ``cy``
measured downwards.  An object becomes ``x = cx·W``, ``y = H - cy·H``,
``width = w·W``, ``height = h·H``; the space is ``(0, 0, W, H)``.

Class names come from ``--classes names.txt`` (one name per line, line k is
class k), or else from a ``classes.txt`` or ``obj.names`` file beside the
labels or one folder up.  Image sizes come from ``--image-size WxH``, or else
from the image beside each label file (same name, ``.png``/``.jpg``/…, in the
same folder or in the ``images`` folder next to a ``labels`` folder).

>>> s = yolo_text_to_scene("0 0.5 0.25 0.2 0.1\\n", ["cup"], (100, 50))
>>> o = s.objects[0]
>>> (o.cls, o.x, o.y, o.width, o.height)
('cup', 50.0, 37.5, 20.0, 5.0)
"""

from __future__ import annotations

from decimal import Decimal
from pathlib import Path
from typing import Sequence

from ..errors import UsageError
from ..scene import Scene, Space
from .common import (
    AnnotationError,
    ImportOptions,
    RawObject,
    build_scene,
    decimals,
    finite,
    fresh_folder,
    image_size,
    quantisation,
)

__all__ = ["load_yolo", "yolo_text_to_scene", "export_yolo", "read_names", "NAMES_FILES", "IMAGE_SUFFIXES"]

NAMES_FILES = ("classes.txt", "obj.names", "names.txt")
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".PNG", ".JPG", ".JPEG", ".gif", ".bmp")


def read_names(path: str | Path) -> list[str]:
    """Class names, one per line (blank lines at the end are ignored)."""
    p = Path(path)
    try:
        lines = p.read_text(encoding="utf-8-sig").splitlines()
    except FileNotFoundError:
        raise AnnotationError("no such file", filename=str(p)) from None
    except (OSError, UnicodeDecodeError) as e:
        raise AnnotationError(f"cannot read: {getattr(e, 'strerror', None) or e}", filename=str(p)) from None
    while lines and not lines[-1].strip():
        lines.pop()
    for k, line in enumerate(lines):
        if not line.strip():
            raise AnnotationError(f"empty class name (class {k})", filename=str(p), line=k + 1)
    if not lines:
        raise AnnotationError("no class names", filename=str(p))
    return [line.strip() for line in lines]


def yolo_text_to_scene(
    text: str,
    names: Sequence[str],
    size: tuple[float, float],
    opts: ImportOptions | None = None,
    *,
    filename: str | None = None,
) -> Scene:
    """One scene from the text of a YOLO label file."""
    W, H = size
    objects = []
    digits = 0
    for n, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        fields = s.split()
        if len(fields) not in (5, 6):
            raise AnnotationError(
                f"expected 'class cx cy w h' (and maybe a confidence), got {len(fields)} fields",
                filename=filename, line=n,
            )
        try:
            k = int(fields[0])
        except ValueError:
            raise AnnotationError(f"must be a class index, got {fields[0]!r}", filename=filename, line=n,
                                  field="class") from None
        if not 0 <= k < len(names):
            raise AnnotationError(
                f"class index {k} is out of range: there are {len(names)} class names", filename=filename, line=n,
                field="class",
            )
        cx = finite(fields[1], filename=filename, line=n, fld="cx")
        cy = finite(fields[2], filename=filename, line=n, fld="cy")
        w = finite(fields[3], filename=filename, line=n, fld="w", positive=True)
        h = finite(fields[4], filename=filename, line=n, fld="h", positive=True)
        digits = max(digits, *(decimals(f) for f in fields[1:5]))
        meta = {"score": finite(fields[5], filename=filename, line=n, fld="confidence")} if len(fields) == 6 else None
        # Normalised, y down -> scene units, y up.
        objects.append(RawObject(names[k], cx * W, H - cy * H, w * W, h * H, None, False, meta, (filename, n, None)))
    scene_meta = {"source": "yolo"}
    if filename:
        scene_meta["file_name"] = Path(filename).name
    # Normalised values rounded to `digits` decimals: the rounding is in units of the image's longer side.
    return build_scene(Space(0.0, 0.0, float(W), float(H)), objects, opts or ImportOptions(),
                       tolerance=quantisation(digits, max(W, H)), meta=scene_meta, filename=filename)


def _find_names(folder: Path) -> Path | None:
    for d in (folder, folder.parent):
        for n in NAMES_FILES:
            if (d / n).is_file():
                return d / n
    return None


def _find_image(label: Path) -> Path | None:
    dirs = [label.parent]
    if label.parent.name == "labels":
        dirs.append(label.parent.parent / "images")
    for d in dirs:
        for suf in IMAGE_SUFFIXES:
            p = d / (label.stem + suf)
            if p.is_file():
                return p
    return None


def load_yolo(
    path: str | Path,
    opts: ImportOptions | None = None,
    *,
    classes: str | Path | None = None,
    image_size_: tuple[float, float] | None = None,
) -> list[Scene]:
    """Scenes from a folder of YOLO label files (sorted by name), or from one label file."""
    p = Path(path)
    if p.is_dir():
        labels = sorted(q for q in p.glob("*.txt") if q.name not in NAMES_FILES)
        if not labels:
            raise AnnotationError("no label files (*.txt) in this folder", filename=str(p))
        folder = p
    elif p.is_file():
        labels, folder = [p], p.parent
    else:
        raise AnnotationError("no such file or folder", filename=str(p))
    names_file = Path(classes) if classes else _find_names(folder)
    if names_file is None:
        raise UsageError(
            f"YOLO labels in {str(folder)!r} carry class numbers only: give --classes names.txt (one name per line)"
        )
    names = read_names(names_file)
    scenes = []
    for label in labels:
        size = image_size_
        if size is None:
            img = _find_image(label)
            if img is None:
                raise AnnotationError(
                    "image size unknown: give --image-size WxH, or put the image beside the label file",
                    filename=str(label),
                )
            size = image_size(img)
        try:
            text = label.read_text(encoding="utf-8-sig")
        except UnicodeDecodeError as e:
            raise AnnotationError(f"not valid UTF-8 (byte {e.start})", filename=str(label)) from None
        except OSError as e:
            raise AnnotationError(f"cannot read: {e.strerror}", filename=str(label)) from None
        scenes.append(yolo_text_to_scene(text, names, size, opts, filename=str(label)))
    return scenes


def _stems(scenes: Sequence[Scene]) -> list[str]:
    stems = []
    for i, s in enumerate(scenes):
        name = (s.meta or {}).get("file_name")
        stems.append(Path(name).stem if isinstance(name, str) and name else f"scene_{i:04d}")
    if len(set(stems)) != len(stems) or any(st in {Path(n).stem for n in NAMES_FILES} for st in stems):
        stems = [f"scene_{i:04d}" for i in range(len(scenes))]
    return stems


def _exact(v: float) -> str:
    """``v`` as written to read back as the same double, with at least 12 decimals.

    The importer reads the rounding of a file from the decimals written (:func:`quantisation`): ``0.75``, the
    shortest form of an exact value, would read as rounded to hundredths, a tolerance of two hundredths of
    the image.  Zeros added to the shortest form change nothing of the value.

    >>> _exact(0.75), _exact(1 / 3), _exact(1.2345678901234567e-05)
    ('0.750000000000', '0.3333333333333333', '0.000012345678901234568')
    """
    # the shortest form that reads back as v, in positional notation (repr writes tiny values with an exponent)
    text = format(Decimal(repr(v)), "f")
    whole, _, frac = text.partition(".")
    return f"{whole}.{frac.ljust(12, '0')}"


def export_yolo(scenes: Sequence[Scene], folder: str | Path) -> tuple[float, float]:
    """Write ``classes.txt`` and one label file per scene into ``folder``; returns the image size.

    YOLO labels hold no image size, so every scene must have a space of the
    same size; import them back with ``--image-size WxH`` (``parcc export``
    prints the options that read them back as they were).  Numbers are written
    exactly (:func:`_exact`), so relations survive the round trip.
    """
    if not scenes:
        raise UsageError("there are no scenes to export")
    sizes = {(s.space.width, s.space.height) for s in scenes}
    if len(sizes) != 1:
        raise UsageError(
            "YOLO labels carry no image size, and these scenes have spaces of different sizes: export them separately"
        )
    (W, H), = sizes
    classes = sorted({o.cls for s in scenes for o in s.objects})
    index = {c: k for k, c in enumerate(classes)}
    out = fresh_folder(folder, "*.txt", "label files", ignore=NAMES_FILES)
    (out / "classes.txt").write_text("".join(c + "\n" for c in classes), encoding="utf-8")
    for i, (s, stem) in enumerate(zip(scenes, _stems(scenes), strict=True)):
        lines = []
        sp = s.space
        for o in s.objects:
            if o.x != o.x or o.y != o.y:
                raise UsageError(f"scene {i}, object {o.id!r}: has no position, so it cannot be exported")
            cx = (o.x - sp.xmin) / W
            cy = (sp.ymax - o.y) / H
            lines.append(f"{index[o.cls]} " + " ".join(_exact(v) for v in (cx, cy, o.width / W, o.height / H)) + "\n")
        (out / f"{stem}.txt").write_text("".join(lines), encoding="utf-8")
    return W, H
