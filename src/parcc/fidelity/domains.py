"""The domains that generated cases live in: a space, its fixed objects, and what "a place" means there.

* ``box``: the study's box-packing domain (``shared/data/bench/README.md``): a
  24 × 24 table with a box of four fixed walls ``WallS``, ``WallN``,
  ``WallW``, ``WallE``, whose inside runs from 4 to 16 on both axes.
* ``shelf``: a side view of a shelf with three fixed boards ``ShelfLow``
  (top face at y = 2), ``ShelfMid`` (7) and ``ShelfTop`` (12), each from
  x = 2 to 18, in a 20 × 16 space.  Things rest on a board or on each other.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..scene import Box, Scene, Space

__all__ = ["DOMAINS", "Domain", "box_domain", "shelf_domain"]


@dataclass(frozen=True)
class Domain:
    """A space with fixed objects, and the names families use in it.

    ``supports`` are the fixed classes that objects rest against, each with
    the direction from it to where objects stand (``("WallS", "N")``: an
    object against the south wall is north of it); ``floor`` is the support
    that stacks start from.  ``families`` names the rule families that make
    sense here (:data:`parcc.fidelity.families.FAMILIES`).
    """

    name: str
    template: Scene
    supports: tuple[tuple[str, str], ...]
    floor: str
    families: tuple[str, ...]
    default_location: str          # the family that places a class no drawn family placed
    free_area: float               # the area where located objects go (for the size budget)


def box_domain() -> Domain:
    walls = (
        Box("wallS", "WallS", 10.0, 3.5, 14, 1, fixed=True),
        Box("wallN", "WallN", 10.0, 16.5, 14, 1, fixed=True),
        Box("wallW", "WallW", 3.5, 10.0, 1, 12, fixed=True),
        Box("wallE", "WallE", 16.5, 10.0, 1, 12, fixed=True),
    )
    return Domain(
        "box", Scene(Space(0, 0, 24, 24), walls),
        (("WallS", "N"), ("WallN", "S"), ("WallW", "E"), ("WallE", "W")), "WallS",
        ("inside", "outside", "wall", "corner", "stack", "on", "order", "order_or", "never", "three"),
        "inside", 144.0,
    )


def shelf_domain() -> Domain:
    boards = (
        Box("low", "ShelfLow", 10.0, 1.5, 16, 1, fixed=True),
        Box("mid", "ShelfMid", 10.0, 6.5, 16, 1, fixed=True),
        Box("top", "ShelfTop", 10.0, 11.5, 16, 1, fixed=True),
    )
    return Domain(
        "shelf", Scene(Space(0, 0, 20, 16), boards),
        (("ShelfLow", "N"), ("ShelfMid", "N"), ("ShelfTop", "N")), "ShelfLow",
        ("level", "stack", "on", "order", "order_or", "never", "three"),
        "level", 3 * 16 * 4.0,
    )


DOMAINS = {"box": box_domain, "shelf": shelf_domain}
