"""Class colours and hatch patterns for pictures of scenes.

The rule (also in ``docs/tutorial.md``):

1. The movable classes of the scenes being drawn (classes with a non-fixed
   object), **in sorted order**, take the paper's three styles first:
   red with horizontal lines, green with vertical lines, blue with diagonal
   lines.
2. Every other class gets a style chosen by a hash of its name (SHA-1, not
   Python's salted ``hash``), from :data:`EXTRA_COLOURS` × :data:`HATCHES`, so a
   class looks the same in every picture whatever else is drawn with it.
   Two classes may share a style by chance; the legend tells them apart.
3. Fixed objects (box walls, trays) are grey with a dark outline and no
   hatch, whatever their class.

>>> p = Palette.for_classes(["Orange", "Apple", "Can", "Plate"])
>>> [p.style("Apple").colour, p.style("Can").hatch, p.style("Orange").hatch]
['#d62728', 'vertical', 'diagonal']
>>> p.style("Plate") == hashed_style("Plate")
True
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Iterable, Sequence

__all__ = [
    "Style",
    "Palette",
    "PAPER_STYLES",
    "EXTRA_COLOURS",
    "HATCHES",
    "FIXED_STYLE",
    "hashed_style",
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


#: The paper's first three classes.
PAPER_STYLES = (
    _style("#d62728", "horizontal"),
    _style("#2ca02c", "vertical"),
    _style("#1f77b4", "diagonal"),
)

#: Colours for the other classes; none of them is close to the paper's three.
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


def hashed_style(cls: str) -> Style:
    """The style a class gets from its name alone (rule 2)."""
    h = int.from_bytes(hashlib.sha1(cls.encode("utf-8")).digest()[:8], "big")
    return _style(EXTRA_COLOURS[h % len(EXTRA_COLOURS)], HATCHES[(h // len(EXTRA_COLOURS)) % len(HATCHES)])


class Palette:
    """Class -> :class:`Style`, following the rule in the module docstring."""

    def __init__(self, first: Sequence[str] = ()):
        self._first = {c: PAPER_STYLES[i] for i, c in enumerate(sorted(set(first))[: len(PAPER_STYLES)])}

    @classmethod
    def for_classes(cls, movable: Iterable[str]) -> "Palette":
        """A palette whose first three (sorted) movable classes get the paper's styles."""
        return cls(tuple(movable))

    @classmethod
    def for_scenes(cls, scenes) -> "Palette":
        """A palette for drawing ``scenes`` together (their movable classes, rule 1)."""
        return cls(tuple({o.cls for s in scenes for o in s.objects if not o.fixed}))

    def style(self, cls: str, fixed: bool = False) -> Style:
        if fixed:
            return FIXED_STYLE
        return self._first.get(cls) or hashed_style(cls)
