"""Pictures of scenes: SVG written directly, PNG drawn with matplotlib.

Both come from one layout (a list of rectangles and texts in pixels, y down),
so the SVG and the PNG of the same scenes look alike and have the same size.
Scene coordinates are y-up; the layout flips them.

Elements of the SVG carry CSS classes, so that a picture can be styled or
inspected: ``scene`` (one group per scene), ``space``, ``object`` (every
object; fixed ones are ``object fixed``), ``violation`` (a highlight around an
object that breaks a clause), ``clause`` (a violated clause named under the
scene), ``holds``, ``title``, ``id``, ``legend``, ``legend-entry``.

Size in pixels (the same for SVG and PNG), for ``n`` scenes::

    C       = columns, or min(n, 4)              R = ceil(n / C)
    panel_w = size + 2*12
    panel_h = 12 + (20 if titles) + size + 12 + (16 * explain_lines if explain)
    width   = C * panel_w
    legend  = 12 + 20 * ceil(entries / max(1, (width - 24) // 120))   (0 without a legend)
    height  = R * panel_h + legend

``entries`` is the number of legend entries: the styled classes drawn, plus one
for fixed objects if there are any.  :func:`picture_size` computes it.

>>> from parcc import Scene
>>> s = Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10},
...     "objects": [{"class": "R", "x": 5, "y": 8, "width": 2, "height": 2}]})
>>> svg = scene_svg(s)
>>> svg.count('class="object"'), 'class="legend"' in svg
(1, True)
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field
from html import escape
from io import BytesIO
from pathlib import Path
from typing import Any, Sequence, Union

from ..check import SceneCheck
from ..check import check as check_scenes
from ..errors import MissingDependency, UsageError
from ..logic.ast import Formula, Literal
from ..logic.parser import parse
from ..logic.printer import to_line
from ..scene import Scene
from .palette import FIXED_STYLE, Palette, Style

__all__ = [
    "scene_svg",
    "scenes_svg",
    "scenes_png",
    "render",
    "picture_size",
    "DEFAULT_SIZE",
]

DEFAULT_SIZE = 240          # pixels of the longer side of a scene's drawing
PAD = 12
TITLE_H = 20
LINE_H = 16
EXPLAIN_LINES = 4
LEGEND_W = 120
LEGEND_ROW_H = 20
FONT = 12
MIN_SIZE, MAX_SIZE = 16, 4000   # pixels for a scene's longer side
CHAR_W = 0.56               # average glyph width of a sans-serif font, in ems
HIGHLIGHT = "#ff00d4"       # violation outline: far from every class colour
FONT_FAMILY = "DejaVu Sans, Helvetica, Arial, sans-serif"


# ------------------------------------------------------------------------------
# The layout: rectangles and texts in pixels, y down


@dataclass
class _Rect:
    x: float
    y: float
    w: float
    h: float
    css: str
    fill: str | None = None
    hatch: str | None = None
    hatch_colour: str | None = None
    stroke: str | None = None
    stroke_width: float = 1.0
    tooltip: str | None = None
    data: dict[str, str] = field(default_factory=dict)


@dataclass
class _Text:
    x: float
    y: float
    text: str
    css: str
    size: float = FONT
    anchor: str = "start"       # start | middle
    middle: bool = False        # vertically centred on y, else y is the baseline
    colour: str = "#000000"
    bold: bool = False
    tooltip: str | None = None
    vertical: bool = False      # read bottom to top (ids of tall, narrow boxes)


@dataclass
class _Group:
    css: str
    items: list = field(default_factory=list)
    data: dict[str, str] = field(default_factory=dict)


@dataclass
class _Picture:
    width: int
    height: int
    groups: list[_Group]


@dataclass(frozen=True)
class _Options:
    size: int = DEFAULT_SIZE
    columns: int | None = None
    ids: bool = False
    legend: bool = True
    explain: Any = None
    titles: tuple[str, ...] | None = None
    explain_lines: int = EXPLAIN_LINES
    palette: Palette | None = None


def _legend_entries(scenes: Sequence[Scene], palette: Palette) -> list[tuple[str, Style]]:
    movable = sorted({o.cls for s in scenes for o in s.objects if not o.fixed})
    entries = [(c, palette.style(c)) for c in movable]
    if any(o.fixed for s in scenes for o in s.objects):
        entries.append(("fixed", FIXED_STYLE))
    return entries


def picture_size(
    n_scenes: int,
    legend_entries: int = 0,
    *,
    size: int = DEFAULT_SIZE,
    columns: int | None = None,
    titles: bool = True,
    explain: bool = False,
    explain_lines: int = EXPLAIN_LINES,
) -> tuple[int, int]:
    """Width and height in pixels of a picture (the formula of the module docstring).

    >>> picture_size(1, 4)
    (264, 336)
    >>> picture_size(8, 4, columns=4, explain=True)
    (1056, 728)
    """
    cols, panel_w, panel_h = _grid(n_scenes, size, columns, titles, explain, explain_lines)
    rows = math.ceil(n_scenes / cols)
    width = cols * panel_w
    legend_h = 0
    if legend_entries:
        per_row = max(1, (width - 2 * PAD) // LEGEND_W)
        legend_h = PAD + LEGEND_ROW_H * math.ceil(legend_entries / per_row)
    return width, rows * panel_h + legend_h


def _grid(n_scenes: int, size: int, columns: int | None, titles: bool, explain: bool, explain_lines: int):
    """Columns, panel width and panel height of the grid."""
    if n_scenes < 1:
        raise UsageError("there are no scenes to draw")
    # more columns than scenes would only draw empty panels
    cols = min(columns, n_scenes) if columns else min(n_scenes, 4)
    panel_h = PAD + (TITLE_H if titles else 0) + size + PAD + (LINE_H * explain_lines if explain else 0)
    return cols, size + 2 * PAD, panel_h


def _fit(text: str, width_px: float, size: float = FONT, *, middle: bool = False) -> str:
    """``text`` cut with an ellipsis to fit ``width_px`` (estimated glyph widths).  ``middle``: cut in the
    middle, keeping the end (an id's number, the colour in ``ContainerLargeRed``) that tells names apart."""
    most = max(1, int(width_px / (size * CHAR_W)))
    if len(text) <= most:
        return text
    if not middle or most < 3:
        return text[: most - 1] + "…"
    digits = len(text) - len(text.rstrip("0123456789"))
    tail = min(digits or (most - 1) // 2, most - 2)
    return text[: most - 1 - tail] + "…" + text[-tail:]


def _coerce_formula(explain):
    if explain is None or explain is False:
        return None
    if isinstance(explain, str):
        return parse(explain)
    return explain


def _layout(scenes: Sequence[Scene], opt: _Options) -> _Picture:
    scenes = list(scenes)
    if not scenes:
        raise UsageError("there are no scenes to draw")
    if not MIN_SIZE <= opt.size <= MAX_SIZE:
        raise UsageError(f"size must be from {MIN_SIZE} to {MAX_SIZE} pixels, got {opt.size}")
    if opt.columns is not None and opt.columns < 1:
        raise UsageError(f"columns must be at least 1, got {opt.columns}")
    if opt.explain_lines < 1:
        raise UsageError(f"explain_lines must be at least 1, got {opt.explain_lines}")
    formula = _coerce_formula(opt.explain)
    palette = opt.palette or Palette()
    entries = _legend_entries(scenes, palette) if opt.legend else []
    titles = opt.titles
    width, height = picture_size(
        len(scenes),
        len(entries),
        size=opt.size,
        columns=opt.columns,
        titles=titles is not None,
        explain=formula is not None,
        explain_lines=opt.explain_lines,
    )
    checks = None
    if formula is not None:
        checks = check_scenes(formula, scenes, explain=True).scenes

    cols, panel_w, panel_h = _grid(
        len(scenes), opt.size, opt.columns, titles is not None, checks is not None, opt.explain_lines
    )
    groups = []
    for i, scene in enumerate(scenes):
        px, py = (i % cols) * panel_w, (i // cols) * panel_h
        groups.append(
            _scene_group(
                scene,
                i,
                px,
                py,
                opt,
                palette,
                title=titles[i] if titles is not None else None,
                check=checks[i] if checks is not None else None,
            )
        )
    if entries:
        groups.append(_legend_group(entries, width, (len(scenes) + cols - 1) // cols * panel_h))
    return _Picture(width, height, groups)


def _scene_group(scene: Scene, index: int, px: float, py: float, opt: _Options, palette: Palette, *,
                 title: str | None, check: SceneCheck | None) -> _Group:
    g = _Group("scene", data={"index": str(index)})
    top = py + PAD
    if title is not None:
        g.items.append(_Text(px + PAD, top + 14, _fit(title, opt.size), "title", bold=True))
        top += TITLE_H
    S = opt.size
    drawn = [o for o in scene.objects if o.placed]
    sp = scene.space
    # The drawing covers the space and anything sticking out of it.
    exmin = min([sp.xmin] + [o.xmin for o in drawn])
    exmax = max([sp.xmax] + [o.xmax for o in drawn])
    eymin = min([sp.ymin] + [o.ymin for o in drawn])
    eymax = max([sp.ymax] + [o.ymax for o in drawn])
    s = S / max(exmax - exmin, eymax - eymin)
    ox = px + PAD + (S - (exmax - exmin) * s) / 2
    oy = top + (S - (eymax - eymin) * s) / 2

    def box(xmin: float, ymin: float, xmax: float, ymax: float) -> tuple[float, float, float, float]:
        # y flips here: the top edge of a box is its ymax.
        return ox + (xmin - exmin) * s, oy + (eymax - ymax) * s, (xmax - xmin) * s, (ymax - ymin) * s

    g.items.append(_Rect(*box(sp.xmin, sp.ymin, sp.xmax, sp.ymax), "space", fill="#ffffff", stroke="#9e9e9e"))
    bad: set[str] = set()
    if check is not None:
        for v in check.violations:
            bad.update(v.objects)
    # Fixed objects first, so that movable ones resting on them stay visible.
    for o in sorted(drawn, key=lambda o: not o.fixed):
        st = palette.style(o.cls, o.fixed)
        g.items.append(
            _Rect(
                *box(o.xmin, o.ymin, o.xmax, o.ymax),
                "object fixed" if o.fixed else "object",
                fill=st.fill,
                hatch=st.hatch,
                hatch_colour=st.colour,
                stroke=st.colour,
                stroke_width=1.5 if o.fixed else 1.2,
                tooltip=f"{o.id} ({o.cls}{', fixed' if o.fixed else ''})",
                data={"id": o.id, "class": o.cls},
            )
        )
    for o in drawn:
        if o.id in bad:
            x, y, w, h = box(o.xmin, o.ymin, o.xmax, o.ymax)
            g.items.append(
                _Rect(x - 1.5, y - 1.5, w + 3, h + 3, "violation", stroke=HIGHLIGHT, stroke_width=3,
                      tooltip=f"{o.id} breaks a clause", data={"id": o.id})
            )
    if opt.ids:
        for o in drawn:
            x, y, w, h = box(o.xmin, o.ymin, o.xmax, o.ymax)
            # Tall, narrow boxes get their id written upwards, so that it fits.
            vertical = h > 1.5 * w
            across, along = (w, h) if vertical else (h, w)
            # a smaller font, down to 6 px, before a cut
            size = max(6.0, min(10.0, across * 0.7, (along - 4) / (CHAR_W * max(1, len(o.id)))))
            g.items.append(_Text(x + w / 2, y + h / 2, _fit(o.id, max(along - 4, 2 * size * CHAR_W), size,
                                                             middle=True), "id", size=size,
                                 anchor="middle", middle=True, vertical=vertical))
    if check is not None:
        _explain_lines(g, check, px + PAD, top + S + PAD, opt)
    return g


def _explain_lines(g: _Group, check, x: float, y: float, opt: _Options) -> None:
    width = opt.size
    if check.holds:
        g.items.append(_Text(x, y + 12, "satisfies the specification", "holds", size=11, colour="#1b5e20"))
        return
    vs = list(check.violations)
    room = opt.explain_lines
    shown = vs if len(vs) <= room else vs[: room - 1]
    for k, v in enumerate(shown):
        text = to_line(v.clause)
        who = ", ".join(v.objects) if v.objects else "the scene"
        full = f"✗ {text}  ({who})"
        g.items.append(_Text(x, y + 12 + k * LINE_H, _fit(full, width, 11), "clause", size=11, colour="#b00020",
                             tooltip=full))
    if len(shown) < len(vs):
        more = f"… and {len(vs) - len(shown)} more violated clauses"
        g.items.append(_Text(x, y + 12 + len(shown) * LINE_H, more, "more", size=11, colour="#b00020"))


def _legend_group(entries, width: int, top: float) -> _Group:
    g = _Group("legend")
    per_row = max(1, (width - 2 * PAD) // LEGEND_W)
    for k, (name, st) in enumerate(entries):
        x = PAD + (k % per_row) * LEGEND_W
        y = top + PAD / 2 + (k // per_row) * LEGEND_ROW_H
        e = _Group("legend-entry", data={"class": name})
        e.items.append(_Rect(x, y + 3, 14, 14, "swatch", fill=st.fill, hatch=st.hatch, hatch_colour=st.colour,
                             stroke=st.colour))
        e.items.append(_Text(x + 20, y + 10, _fit(name, LEGEND_W - 24, middle=True), "legend-label",
                             middle=True))
        g.items.append(e)
    return g


# ------------------------------------------------------------------------------
# SVG


_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def _x(text: str) -> str:
    """Text escaped for XML; characters that XML cannot hold at all become U+FFFD."""
    return escape(_NOT_XML.sub("\ufffd", text))


def _pattern_id(hatch: str, colour: str) -> str:
    return f"hatch-{hatch}-{colour.lstrip('#')}"


_PATTERN_LINES = {
    # (lines in a 6 × 6 tile, rotation): the diagonals are rotated verticals so
    # that the tiles join without seams.
    "horizontal": (["M0 3H6"], 0),
    "vertical": (["M3 0V6"], 0),
    "diagonal": (["M3 0V6"], 45),
    "antidiagonal": (["M3 0V6"], -45),
    "cross": (["M3 0V6", "M0 3H6"], 45),
    "grid": (["M3 0V6", "M0 3H6"], 0),
}


def _pattern_svg(hatch: str, colour: str, fill: str) -> str:
    pid = _pattern_id(hatch, colour)
    head = f'<pattern id="{pid}" patternUnits="userSpaceOnUse" width="6" height="6"'
    if hatch == "dots":
        body = f'<rect width="6" height="6" fill="{fill}"/><circle cx="3" cy="3" r="1.1" fill="{colour}"/>'
        return f"{head}>{body}</pattern>"
    paths, angle = _PATTERN_LINES[hatch]
    if angle:
        head += f' patternTransform="rotate({angle})"'
    lines = "".join(f'<path d="{d}" stroke="{colour}" stroke-width="1.1"/>' for d in paths)
    return f'{head}><rect width="6" height="6" fill="{fill}"/>{lines}</pattern>'


def _n(v: float) -> str:
    return f"{v:.2f}".rstrip("0").rstrip(".")


def _svg_item(item, out: list[str], patterns: dict[str, str]) -> None:
    if isinstance(item, _Group):
        data = "".join(f' data-{k}="{_x(v)}"' for k, v in item.data.items())
        out.append(f'<g class="{item.css}"{data}>')
        for sub in item.items:
            _svg_item(sub, out, patterns)
        out.append("</g>")
    elif isinstance(item, _Rect):
        fill = item.fill or "none"
        if item.hatch and item.hatch_colour:
            pid = _pattern_id(item.hatch, item.hatch_colour)
            patterns.setdefault(pid, _pattern_svg(item.hatch, item.hatch_colour, item.fill or "#ffffff"))
            fill = f"url(#{pid})"
        attrs = (f'class="{item.css}" x="{_n(item.x)}" y="{_n(item.y)}" '
                 f'width="{_n(item.w)}" height="{_n(item.h)}" fill="{fill}"')
        if item.stroke:
            attrs += f' stroke="{item.stroke}" stroke-width="{_n(item.stroke_width)}"'
        attrs += "".join(f' data-{k}="{_x(v)}"' for k, v in item.data.items())
        if item.tooltip:
            out.append(f"<rect {attrs}><title>{_x(item.tooltip)}</title></rect>")
        else:
            out.append(f"<rect {attrs}/>")
    elif isinstance(item, _Text):
        attrs = f'class="{item.css}" x="{_n(item.x)}" y="{_n(item.y)}" font-size="{_n(item.size)}"'
        if item.anchor != "start":
            attrs += f' text-anchor="{item.anchor}"'
        if item.middle:
            attrs += ' dominant-baseline="central"'
        if item.bold:
            attrs += ' font-weight="bold"'
        if item.colour != "#000000":
            attrs += f' fill="{item.colour}"'
        if item.vertical:
            attrs += f' transform="rotate(-90 {_n(item.x)} {_n(item.y)})"'
        tip = f"<title>{_x(item.tooltip)}</title>" if item.tooltip and item.tooltip != item.text else ""
        out.append(f"<text {attrs}>{tip}{_x(item.text)}</text>")


def _to_svg(pic: _Picture) -> str:
    body: list[str] = []
    patterns: dict[str, str] = {}
    for g in pic.groups:
        _svg_item(g, body, patterns)
    head = (
        f'<svg xmlns="http://www.w3.org/2000/svg" class="parcc" width="{pic.width}" height="{pic.height}" '
        f'viewBox="0 0 {pic.width} {pic.height}" font-family="{FONT_FAMILY}">'
    )
    defs = "<defs>" + "".join(patterns[k] for k in sorted(patterns)) + "</defs>"
    bg = f'<rect class="background" width="{pic.width}" height="{pic.height}" fill="#ffffff"/>'
    return "\n".join([head, defs, bg, *body, "</svg>"]) + "\n"


# ------------------------------------------------------------------------------
# PNG (matplotlib, imported only when a PNG is asked for)

_MPL_HATCH = {
    "horizontal": "---",
    "vertical": "|||",
    "diagonal": "///",
    "antidiagonal": "\\\\\\",
    "cross": "xxx",
    "grid": "+++",
    "dots": "..",
}
_DPI = 100
_PT = 72 / _DPI  # points per pixel


def _to_png(pic: _Picture) -> bytes:
    try:
        # matplotlib only when a PNG is asked for: the [png] extra, and slow to import.
        import matplotlib

        # The Agg canvas is used directly: no pyplot, no global backend switch.
        from matplotlib.backends.backend_agg import FigureCanvasAgg  # the [png] extra, as above
        from matplotlib.figure import Figure  # the [png] extra, as above
        from matplotlib.patches import Rectangle  # the [png] extra, as above
    except ImportError:
        raise MissingDependency("matplotlib", "png", "drawing PNG pictures") from None

    with matplotlib.rc_context({"hatch.linewidth": 0.8, "font.family": "DejaVu Sans"}):
        fig = Figure(figsize=(pic.width / _DPI, pic.height / _DPI), dpi=_DPI, facecolor="#ffffff")
        FigureCanvasAgg(fig)
        ax = fig.add_axes((0, 0, 1, 1))
        ax.set_xlim(0, pic.width)
        ax.set_ylim(pic.height, 0)  # pixels, y down, as in the SVG
        ax.set_axis_off()

        def draw(item):
            if isinstance(item, _Group):
                for sub in item.items:
                    draw(sub)
            elif isinstance(item, _Rect):
                ax.add_patch(
                    Rectangle(
                        (item.x, item.y),
                        item.w,
                        item.h,
                        facecolor=item.fill or "none",
                        edgecolor=item.stroke or "none",
                        linewidth=item.stroke_width * _PT if item.stroke else 0,
                        hatch=_MPL_HATCH.get(item.hatch) if item.hatch else None,
                    )
                )
            elif isinstance(item, _Text):
                ax.text(
                    item.x,
                    item.y,
                    _NOT_XML.sub("\ufffd", item.text),
                    fontsize=item.size * _PT,
                    ha="center" if item.anchor == "middle" else "left",
                    va="center" if item.middle else "baseline",
                    color=item.colour,
                    fontweight="bold" if item.bold else "normal",
                    rotation=90 if item.vertical else 0,
                    parse_math=False,  # a class named "$x" is text, not TeX
                    rotation_mode="anchor",
                )

        for g in pic.groups:
            draw(g)
        buf = BytesIO()
        with warnings.catch_warnings():
            # Names in scripts the bundled font lacks are drawn as boxes; no need to warn on stderr.
            warnings.filterwarnings("ignore", message="Glyph .* missing from font")
            fig.savefig(buf, format="png", dpi=_DPI, facecolor="#ffffff")
    return buf.getvalue()


# ------------------------------------------------------------------------------
# Public functions


#: What ``explain`` takes: a formula, its text, or None (no explanations).
Explain = Union[Formula, Literal, str, None]


def _options(scenes: Sequence[Scene], *, ids: bool, legend: bool, explain: Explain, columns: int | None, size: int,
             titles: Sequence[str] | None, explain_lines: int, palette: Palette | None) -> _Options:
    if titles is not None:
        titles = tuple(titles)
        if len(titles) != len(scenes):
            raise UsageError(f"{len(titles)} titles for {len(scenes)} scenes")
    return _Options(size=size, columns=columns, ids=ids, legend=legend, explain=explain, titles=titles,
                    explain_lines=explain_lines, palette=palette)


def _scene_list(scenes: Sequence[Scene] | Scene) -> list[Scene]:
    if isinstance(scenes, Scene):
        return [scenes]
    return list(scenes)


def scene_svg(scene: Scene, *, ids: bool = False, legend: bool = True, explain: Explain = None,
              title: str | None = None, size: int = DEFAULT_SIZE, palette: Palette | None = None) -> str:
    """One scene as SVG text; no title row unless ``title`` is given.

    ``explain`` is a formula (or its text): objects that break a clause are
    outlined and the violated clauses are listed under the scene.  ``palette``
    overrides the class styles of :mod:`parcc.io.palette`.
    """
    opt = _options([scene], ids=ids, legend=legend, explain=explain, columns=1, size=size,
                   titles=None if title is None else [title], explain_lines=EXPLAIN_LINES, palette=palette)
    return _to_svg(_layout([scene], opt))


def _default_titles(scenes: Sequence[Scene], titles: Sequence[str] | None) -> Sequence[str]:
    return [f"scene {i}" for i in range(len(scenes))] if titles is None else titles


def scenes_svg(scenes: Sequence[Scene] | Scene, *, ids: bool = False, legend: bool = True, explain: Explain = None,
               columns: int | None = None, size: int = DEFAULT_SIZE, titles: Sequence[str] | None = None,
               explain_lines: int = EXPLAIN_LINES, palette: Palette | None = None) -> str:
    """Several scenes as one SVG grid, titled ``scene 0``, ``scene 1``, … unless ``titles`` are given."""
    scenes = _scene_list(scenes)
    opt = _options(scenes, ids=ids, legend=legend, explain=explain, columns=columns, size=size,
                   titles=_default_titles(scenes, titles), explain_lines=explain_lines, palette=palette)
    return _to_svg(_layout(scenes, opt))


def scenes_png(scenes: Sequence[Scene] | Scene, *, ids: bool = False, legend: bool = True, explain: Explain = None,
               columns: int | None = None, size: int = DEFAULT_SIZE, titles: Sequence[str] | None = None,
               explain_lines: int = EXPLAIN_LINES, palette: Palette | None = None) -> bytes:
    """The same picture as :func:`scenes_svg`, as PNG bytes of :func:`picture_size` pixels."""
    scenes = _scene_list(scenes)
    opt = _options(scenes, ids=ids, legend=legend, explain=explain, columns=columns, size=size,
                   titles=_default_titles(scenes, titles), explain_lines=explain_lines, palette=palette)
    return _to_png(_layout(scenes, opt))


def render(scenes: Sequence[Scene] | Scene, path: str | Path, **options: Any) -> None:
    """Write ``scenes`` to ``path``: SVG or PNG, chosen by the file's suffix (``options``: as :func:`scenes_svg`)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".svg":
        Path(path).write_text(scenes_svg(scenes, **options), encoding="utf-8")
    elif suffix == ".png":
        Path(path).write_bytes(scenes_png(scenes, **options))
    else:
        raise UsageError(f"cannot tell the picture format of {str(path)!r}: use a name ending in .svg or .png")
