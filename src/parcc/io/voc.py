"""Pascal VOC XML annotations: one scene per file.

An ``<object>`` has a ``<name>`` (the class) and a ``<bndbox>`` with
``xmin``, ``ymin``, ``xmax``, ``ymax`` in image pixels, y down.  The object
becomes ``x = (xmin + xmax)/2``, ``y = H - (ymin + ymax)/2``,
``width = xmax - xmin``, ``height = ymax - ymin``; the space is the image,
``(0, 0, W, H)`` from ``<size>`` (or ``--image-size``).  The coordinates are
taken as they are, without VOC's old one-based pixel convention, so the same
boxes from VOC and from COCO give the same scene.

The XML is read with ``expat`` so that errors can name the line.

>>> xml = '''<annotation><size><width>100</width><height>50</height></size>
... <object><name>cup</name><bndbox><xmin>10</xmin><ymin>0</ymin><xmax>30</xmax><ymax>10</ymax></bndbox></object>
... </annotation>'''
>>> o = voc_text_to_scene(xml).objects[0]
>>> (o.cls, o.x, o.y, o.width, o.height)
('cup', 20.0, 45.0, 20.0, 10.0)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

from ..scene import Scene, Space
from .common import AnnotationError, ImportOptions, RawObject, build_scene, decimals, finite, quantisation

__all__ = ["load_voc", "voc_text_to_scene"]


@dataclass
class _Node:
    tag: str
    line: int
    children: list["_Node"] = field(default_factory=list)
    text: str = ""

    def find(self, tag: str) -> "_Node | None":
        return next((c for c in self.children if c.tag == tag), None)

    def all(self, tag: str) -> list["_Node"]:
        return [c for c in self.children if c.tag == tag]

    def line_of(self, tag: str) -> int:
        """The line of child ``tag``, or this node's own line without one."""
        child = self.find(tag)
        return self.line if child is None else child.line


def _parse_xml(data: bytes | str, filename: str | None) -> _Node:
    root = _Node("", 0)
    stack = [root]
    p = expat.ParserCreate()

    def start(tag, attrs):
        n = _Node(tag, p.CurrentLineNumber)
        stack[-1].children.append(n)
        stack.append(n)

    def end(tag):
        stack.pop()

    def chars(text):
        stack[-1].text += text

    p.StartElementHandler = start
    p.EndElementHandler = end
    p.CharacterDataHandler = chars
    try:
        p.Parse(data, True)
    except expat.ExpatError as e:
        raise AnnotationError(
            f"not well-formed XML at column {e.offset + 1}: {expat.ErrorString(e.code)}", filename=filename,
            line=e.lineno,
        ) from None
    return root.children[0]


def voc_text_to_scene(
    data: bytes | str, opts: ImportOptions | None = None, *, filename: str | None = None,
    image_size: tuple[float, float] | None = None,
) -> Scene:
    """One scene from the text of a VOC XML file."""
    fn = filename
    root = _parse_xml(data, fn)
    if root.tag != "annotation":
        raise AnnotationError(f"the root element must be <annotation>, got <{root.tag}>", filename=fn, line=root.line)

    def number(parent: _Node, tag: str, path: str, record=None, positive=False) -> float:
        n = parent.find(tag)
        if n is None:
            raise AnnotationError("missing", filename=fn, line=parent.line, record=record, field=path)
        return finite(n.text.strip(), filename=fn, line=n.line, record=record, fld=path, positive=positive)

    size = root.find("size")
    if size is not None and (size.find("width") is not None or image_size is None):
        W = number(size, "width", "size.width", positive=True)
        H = number(size, "height", "size.height", positive=True)
    elif image_size is not None:
        W, H = image_size
    else:
        raise AnnotationError("missing (or give --image-size WxH)", filename=fn, line=root.line, field="size")

    objects = []
    digits = 0
    for k, ob in enumerate(root.all("object")):
        rec = f"object #{k}"
        name = ob.find("name")
        if name is None or not name.text.strip():
            raise AnnotationError("missing or empty", filename=fn, line=(name or ob).line, record=rec, field="name")
        bb = ob.find("bndbox")
        if bb is None:
            raise AnnotationError("missing", filename=fn, line=ob.line, record=rec, field="bndbox")
        x0, y0, x1, y1 = (number(bb, t, f"bndbox.{t}", rec) for t in ("xmin", "ymin", "xmax", "ymax"))
        digits = max(digits, *(decimals(n.text) for t in ("xmin", "ymin", "xmax", "ymax")
                               if (n := bb.find(t)) is not None))
        if x1 <= x0:
            raise AnnotationError(f"xmax ({x1:g}) must be greater than xmin ({x0:g})", filename=fn,
                                  line=bb.line_of("xmax"), record=rec, field="bndbox.xmax")
        if y1 <= y0:
            raise AnnotationError(f"ymax ({y1:g}) must be greater than ymin ({y0:g})", filename=fn,
                                  line=bb.line_of("ymax"), record=rec, field="bndbox.ymax")
        # Image y runs down: the centre's height above the bottom edge is H - (ymin + ymax)/2.
        objects.append(RawObject(name.text.strip(), (x0 + x1) / 2, H - (y0 + y1) / 2, x1 - x0, y1 - y0,
                                 None, False, None, (fn, ob.line, rec)))
    meta = {"source": "voc"}
    fname = root.find("filename")
    if fname is not None and fname.text.strip():
        meta["file_name"] = fname.text.strip()
    return build_scene(Space(0.0, 0.0, W, H), objects, opts or ImportOptions(), tolerance=quantisation(digits),
                       meta=meta, filename=fn)


def load_voc(path: str | Path, opts: ImportOptions | None = None, *,
             image_size: tuple[float, float] | None = None) -> list[Scene]:
    """Scenes from a VOC XML file, or from every ``*.xml`` in a folder (sorted by name)."""
    p = Path(path)
    if p.is_dir():
        files = sorted(p.glob("*.xml"))
        if not files:
            raise AnnotationError("no annotation files (*.xml) in this folder", filename=str(p))
    elif p.is_file():
        files = [p]
    else:
        raise AnnotationError("no such file or folder", filename=str(p))
    scenes = []
    for f in files:
        try:
            data = f.read_bytes()
        except OSError as e:
            raise AnnotationError(f"cannot read: {e.strerror}", filename=str(f)) from None
        scenes.append(voc_text_to_scene(data, opts, filename=str(f), image_size=image_size))
    return scenes
