"""Class colours and hatch patterns for pictures of scenes.

A class looks the same in every picture, whatever else is drawn with it and in
whatever run: its style depends on its name alone (or on a palette file).  The
rule (also in ``docs/tutorial.md``):

1. A class named for a colour gets that colour: the names in
   :data:`COLOUR_NAMES`, compared without case.  ``R``, ``G`` and ``B`` are red
   with horizontal lines, green with vertical lines and blue with diagonal
   lines, as in the paper's figures; ``Red``, ``green``, ``BLUE`` likewise;
   ``Y`` and ``Yellow``, ``Orange``, ``Purple``, ``Pink``, ``Brown``,
   ``Grey``/``Gray``, ``Black`` and ``Cyan`` get their colour and a hatch from
   the hash below.  ``White`` is not on the list (it would vanish on the white
   background), nor are other single letters (``W``, ``K`` are as likely
   "wall" or "knife" as colours).
2. Every other class gets a colour from :data:`EXTRA_COLOURS` and a hatch from
   :data:`HATCHES`, both chosen by a hash of its name (SHA-1, not Python's
   salted ``hash``, so the choice is the same in every run).  None of the extra
   colours is one of the paper's three.  Two classes may share a style by
   chance; the legend tells them apart, and a palette file can part them.
3. Fixed objects (box walls, trays) are grey with a dark outline and no hatch,
   whatever their class.
4. A palette file (``parcc render --palette FILE``, :func:`load_palette`)
   overrides rules 1 and 2 for the classes it names.  It is a JSON object from
   class names to a colour, or to ``{"colour": ..., "hatch": ...}`` with
   either key left out to keep the class's own; a colour is ``#rrggbb``,
   ``#rgb`` or a name of :data:`COLOUR_NAMES`, a hatch one of :data:`HATCHES`
   or ``null`` for none::

       {"Apple": "#c62828", "Can": {"colour": "grey", "hatch": "dots"}, "Plate": {"hatch": null}}

>>> p = Palette()
>>> [p.style("R").colour, p.style("r").hatch, p.style("Blue").hatch]
['#d62728', 'horizontal', 'diagonal']
>>> p.style("Plate") == hashed_style("Plate")
True
>>> Palette({"Plate": Style("#000000", "#c7c7c7", None)}).style("Plate").hatch is None
True
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..errors import UsageError

__all__ = [
    "Style",
    "Palette",
    "COLOUR_NAMES",
    "PAPER_STYLES",
    "EXTRA_COLOURS",
    "HATCHES",
    "FIXED_STYLE",
    "hashed_style",
    "named_style",
    "load_palette",
    "palette_from_json",
]

#: Hatch names, in the order the hash picks from.
HATCHES = ("horizontal", "vertical", "diagonal", "antidiagonal", "cross", "grid", "dots")


@dataclass(frozen=True, slots=True)
class Style:
    """How the objects of one class are drawn."""

    colour: str          # outline and hatch lines, ``#rrggbb``
    fill: str            # background of the box, ``#rrggbb``
    hatch: str | None    # one of :data:`HATCHES`, or None


def _tint(colour: str, amount: float = 0.78) -> str:
    """``colour`` mixed with white; the hatch lines stay readable on it."""
    r, g, b = (int(colour[i : i + 2], 16) for i in (1, 3, 5))
    mix = [round(c + (255 - c) * amount) for c in (r, g, b)]
    return "#" + "".join(f"{c:02x}" for c in mix)


def _style(colour: str, hatch: str | None) -> Style:
    return Style(colour, _tint(colour), hatch)


_RED, _GREEN, _BLUE = "#d62728", "#2ca02c", "#1f77b4"

#: The paper's three classes (R, G, B): red horizontal, green vertical, blue diagonal.
PAPER_STYLES = (
    _style(_RED, "horizontal"),
    _style(_GREEN, "vertical"),
    _style(_BLUE, "diagonal"),
)

#: Class names (lower case) that are colours: the colour, and the hatch (None: from the hash).
COLOUR_NAMES: Mapping[str, tuple[str, str | None]] = {
    "r": (_RED, "horizontal"),
    "red": (_RED, "horizontal"),
    "g": (_GREEN, "vertical"),
    "green": (_GREEN, "vertical"),
    "b": (_BLUE, "diagonal"),
    "blue": (_BLUE, "diagonal"),
    "y": ("#d4a000", None),
    "yellow": ("#d4a000", None),
    "orange": ("#ff7f0e", None),
    "purple": ("#9467bd", None),
    "pink": ("#e377c2", None),
    "brown": ("#8c564b", None),
    "grey": ("#7f7f7f", None),
    "gray": ("#7f7f7f", None),
    "black": ("#212121", None),
    "cyan": ("#17becf", None),
}

#: Colours for the other classes; none of them is one of the paper's three.
EXTRA_COLOURS = (
    "#ff7f0e",  # orange
    "#9467bd",  # purple
    "#8c564b",  # brown
    "#e377c2",  # pink
    "#bcbd22",  # olive
    "#17becf",  # cyan
    "#b8860b",  # dark gold
    "#006d6f",  # teal
    "#7b1fa2",  # deep violet
    "#3949ab",  # indigo
)

FIXED_STYLE = Style("#404040", "#bdbdbd", None)


def _hash(cls: str) -> int:
    return int.from_bytes(hashlib.sha1(cls.encode("utf-8")).digest()[:8], "big")


def _hashed_hatch(cls: str) -> str:
    return HATCHES[(_hash(cls) // len(EXTRA_COLOURS)) % len(HATCHES)]


def hashed_style(cls: str) -> Style:
    """The style a class that is not named for a colour gets from its name (rule 2)."""
    return _style(EXTRA_COLOURS[_hash(cls) % len(EXTRA_COLOURS)], _hashed_hatch(cls))


def named_style(cls: str) -> Style | None:
    """The style of a class named for a colour (rule 1), or None."""
    named = COLOUR_NAMES.get(cls.lower())
    if named is None:
        return None
    colour, hatch = named
    return _style(colour, hatch or _hashed_hatch(cls.lower()))


class Palette:
    """Class -> :class:`Style`, following the rule in the module docstring.

    ``styles`` overrides the rule for the classes it names (a palette file).
    """

    def __init__(self, styles: Mapping[str, Style] | None = None) -> None:
        self._styles = dict(styles or {})

    @property
    def overrides(self) -> dict[str, Style]:
        """The styles given explicitly, by class."""
        return dict(self._styles)

    def style(self, cls: str, fixed: bool = False) -> Style:
        """How the objects of class ``cls`` are drawn (``fixed``: a fixed object)."""
        if fixed:
            return FIXED_STYLE
        return self._styles.get(cls) or named_style(cls) or hashed_style(cls)


# ------------------------------------------------------------------------------
# Palette files

_HEX = re.compile(r"#(?:[0-9a-fA-F]{3}|[0-9a-fA-F]{6})\Z")
_FIELDS = ("colour", "color", "hatch")


def _colour(value: Any, where: str) -> str:
    if isinstance(value, str) and _HEX.match(value):
        v = value.lower()
        return "#" + "".join(c * 2 for c in v[1:]) if len(v) == 4 else v
    if isinstance(value, str) and value.lower() in COLOUR_NAMES:
        return COLOUR_NAMES[value.lower()][0]
    raise UsageError(f"{where}, field 'colour': must be '#rrggbb', '#rgb' or a colour name "
                     f"({', '.join(sorted(n for n in COLOUR_NAMES if len(n) > 1))}), got {json.dumps(value)}")


def _hatch(value: Any, where: str) -> str | None:
    if value is None or value == "none":
        return None
    if isinstance(value, str) and value in HATCHES:
        return value
    raise UsageError(f"{where}, field 'hatch': must be one of {', '.join(HATCHES)} or null, got {json.dumps(value)}")


def palette_from_json(data: Any, filename: str = "palette") -> Palette:
    """A palette from the parsed JSON of a palette file (rule 4 of the module docstring).

    Errors name the file, the class and the field.
    """
    if not isinstance(data, dict):
        raise UsageError(f"{filename}: a palette is a JSON object from class names to colours, "
                         f"got {type(data).__name__}")
    styles: dict[str, Style] = {}
    for cls, value in data.items():
        where = f"{filename}: class {cls!r}"
        if not cls:
            raise UsageError(f"{filename}: a class name must not be empty")
        default = named_style(cls) or hashed_style(cls)
        if isinstance(value, str):
            styles[cls] = _style(_colour(value, where), default.hatch)
            continue
        if not isinstance(value, dict):
            raise UsageError(f"{where}: must be a colour or an object with 'colour' and 'hatch', "
                             f"got {json.dumps(value)}")
        unknown = sorted(set(value) - set(_FIELDS))
        if unknown:
            raise UsageError(f"{where}, field {unknown[0]!r}: unknown field (a class takes 'colour' and 'hatch')")
        if "colour" in value and "color" in value:
            raise UsageError(f"{where}, field 'color': give 'colour' or 'color', not both")
        if "colour" in value or "color" in value:
            colour = _colour(value["colour"] if "colour" in value else value["color"], where)
        else:
            colour = default.colour
        hatch = _hatch(value["hatch"], where) if "hatch" in value else default.hatch
        styles[cls] = _style(colour, hatch)
    return Palette(styles)


def load_palette(path: str | Path) -> Palette:
    """Read a palette file (rule 4 of the module docstring); a bad file raises :class:`UsageError`."""
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except OSError as e:
        raise UsageError(f"{name}: cannot read the palette file ({e.strerror})") from None
    except UnicodeDecodeError as e:
        raise UsageError(f"{name}: not valid UTF-8 (byte {e.start})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise UsageError(f"{name}: line {e.lineno}, column {e.colno}: not valid JSON ({e.msg})") from None
    return palette_from_json(data, name)
