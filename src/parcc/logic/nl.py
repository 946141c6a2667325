"""Plain English for formulas: one sentence per clause.

>>> from parcc.logic.parser import parse
>>> describe(parse("EC_N(O, O) | EC_S(O, O)"))
'Every O is directly north or south of another O, touching it'
>>> describe(parse("DR_E(C, O)"))
'Every C lies east of every O'
>>> describe(parse("!EC_W(Can, WallE)"))
'No Can is directly west of a WallE, touching it'

``EC_d(A, B)`` says where A is: ``EC_S(R, WallN)``, "Every R is directly
south of a WallN, touching it", puts R below the wall, sharing an edge with
it.  ``DR`` allows touching: "lies east of" means no part of
it is west of any part of the other.  The studio's pages word the relations
only through :func:`relation_phrases`, so this module is the one place.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import singledispatch

from ..geometry import parcc_relation
from ..scene import Scene
from .ast import And, Clause, Formula, FormulaLike, Literal, Not, Or, Spec, _coerce

__all__ = ["describe", "describe_lines", "relation_phrases", "DIRECTION_WORDS", "RELATION_PHRASES"]

DIRECTION_WORDS = {"N": "north", "S": "south", "E": "east", "W": "west"}

#: ``(kind, negated) -> phrase template``; ``{dirs}`` holds the direction words.
RELATION_PHRASES = {
    ("DR", False): "lies {dirs} of every {target}",
    ("DR", True): "does not lie {dirs} of every {target}",
    ("EC", False): "is directly {dirs} of {a} {target}, touching it",
    ("EC", True): "is not directly {dirs} of any {target}, touching it",
}


def _article(word: str) -> str:
    return "an" if word[:1].lower() in "aeiou" else "a"


def _target(lit: Literal) -> tuple[str, str]:
    """(article, noun) of the target, "another O" for the related class itself."""
    if lit.target == lit.related:
        return "another", f"other {lit.target}" if lit.kind == "DR" or lit.negated else lit.target
    return _article(lit.target), lit.target


def _join(words: list[str]) -> str:
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " or " + words[-1]


def _phrase(lits: list[Literal]) -> str:
    """Verb phrase for literals that share kind, target and sign."""
    first = lits[0]
    art, noun = _target(first)
    dirs = [DIRECTION_WORDS[l.direction] for l in lits]
    template = RELATION_PHRASES[(first.kind, first.negated)]
    if first.kind == "EC" and first.target == first.related and not first.negated:
        art, noun = "another", first.target
    return template.format(
        dirs=_join(dirs),
        target=noun,
        a=art,
    )


def _group_phrases(lits: tuple[Literal, ...]) -> list[str]:
    buckets: dict[tuple[object, ...], list[Literal]] = {}
    for l in lits:
        # Negated literals are never merged: "is not directly north or south of
        # any B" would read as a conjunction.
        key = (l.kind, l.target, l.negated) + ((l.direction,) if l.negated else ())
        buckets.setdefault(key, []).append(l)
    return [_phrase(b) for b in buckets.values()]


def _clause_sentence(c: Clause) -> str:
    groups = c.groups()
    parts = []
    for cls, lits in groups.items():
        if len(lits) == 1 and lits[0].negated:
            pos = lits[0].positive
            parts.append(f"no {cls} {_phrase([pos])}")
        else:
            phrases = _group_phrases(lits)
            # "…, touching it or is …" would read as one phrase: a comma closes it.
            parts.append(f"every {cls} " + (", or " if any("," in p for p in phrases) else " or ").join(phrases))
    if len(parts) == 1:
        s = parts[0]
    else:
        s = "either " + ", or ".join(parts)
    return s[0].upper() + s[1:]


@singledispatch
def _describe(f: object) -> str:
    raise TypeError(f"not a PARCC formula: {f!r}")


@_describe.register
def _(f: Clause) -> str:
    return _clause_sentence(f)


@_describe.register
def _(f: Spec) -> str:
    if not f.clauses:
        return "Anything goes (no rules)"
    return "; ".join(_clause_sentence(c) if i == 0 else _lower(_clause_sentence(c)) for i, c in enumerate(f.clauses))


def _lower(s: str) -> str:
    return s[0].lower() + s[1:] if s[:5] in ("Every", "Eithe") or s[:3] == "No " else s


@_describe.register
def _(f: And) -> str:
    return "all of: " + "; ".join(f"({_nested(a)})" for a in f.args)


@_describe.register
def _(f: Or) -> str:
    return "at least one of: " + "; ".join(f"({_nested(a)})" for a in f.args)


@_describe.register
def _(f: Not) -> str:
    return f"it is not the case that ({_nested(f.arg)})"


def _nested(f: Formula) -> str:
    # Only the whole sentence starts with a capital, not a part in parentheses.  A conjunction of clauses
    # inside "at least one of" or "it is not the case that" says "all of", as And does: its "; " alone would
    # read as one more of the alternatives.
    if isinstance(f, Spec) and len(f.clauses) > 1:
        return "all of: " + "; ".join(f"({_nested(c)})" for c in f.clauses)
    return _lower(_describe(f))


def describe(f: FormulaLike) -> str:
    """One English sentence for a literal, clause or formula (no final period)."""
    if isinstance(f, Literal):
        f = Clause((f,))
    s = _describe(_coerce(f))
    return s[0].upper() + s[1:]


def describe_lines(f: FormulaLike) -> list[str]:
    """One sentence per top-level conjunct (per clause of a specification)."""
    f = _coerce(f)
    items = f.clauses if isinstance(f, Spec) else f.args if isinstance(f, And) else (f,)
    return [describe(i) for i in items]


def relation_phrases() -> dict[str, dict[str, str]]:
    """The phrase table of a user interface, in the words of :func:`describe`.

    ``directions`` maps ``N`` … ``W`` to their words; ``relations`` maps
    ``DR``, ``!DR``, ``EC`` and ``!EC`` to the verb phrase with ``…`` where
    the direction and the other class go (for a menu); ``literals`` maps
    every literal over the classes ``A`` and ``B``, by its text, to its
    sentence.  The studio serves this table, so that its pages hold no copy.

    >>> table = relation_phrases()
    >>> table["relations"]["DR"], table["relations"]["!EC"]
    ('lies … of every …', 'is not directly … of any …, touching it')
    >>> table["literals"]["EC_S(A, B)"]
    'Every A is directly south of a B, touching it'
    """
    gap = "…"
    relations = {
        ("!" if negated else "") + kind: template.format(dirs=gap, target=gap, a="a")
        for (kind, negated), template in RELATION_PHRASES.items()
    }
    literals = {
        f"{'!' if negated else ''}{kind}_{d}(A, B)": describe(Literal(kind, d, "A", "B", negated))
        for (kind, negated) in RELATION_PHRASES
        for d in DIRECTION_WORDS
    }
    return {"directions": dict(DIRECTION_WORDS), "relations": relations, "literals": literals}


# ------------------------------------------------------------------------------
# Where an object is: the words of an accessible label

#: The words of an object's place (``{enclosure}``: the area the fixed objects
#: enclose, such as "the box"; ``{things}``: what it touches).  The studio
#: serves this table, and its editor words each object's label with it exactly
#: as :func:`describe_place` does.
PLACE_WORDS = {"inside": "in {enclosure}", "outside": "outside {enclosure}", "contacts": "touching {things}",
               "and": "and"}

__all__ += ["describe_place", "PLACE_WORDS"]


def _and(words: list[str]) -> str:
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + f" {PLACE_WORDS['and']} " + words[-1]


def describe_place(scene: Scene, index: int, names: Mapping[str, str], enclosure: str | None = None) -> str:
    """Where object ``index`` of ``scene`` is, in words: inside or outside the
    area the fixed objects enclose (their bounding box; only with an
    ``enclosure`` name), and every object it touches (``EC`` in any
    direction, within the scene's tolerance), in the scene's order.

    ``names`` maps object ids to their words; an object without one is named by its class.

    >>> from parcc.scene import Scene
    >>> s = Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10}, "objects": [
    ...     {"id": "floor", "class": "WallS", "x": 5, "y": 0.5, "width": 10, "height": 1, "fixed": True},
    ...     {"id": "roof", "class": "WallN", "x": 5, "y": 9.5, "width": 10, "height": 1, "fixed": True},
    ...     {"id": "r", "class": "R", "x": 2, "y": 2, "width": 2, "height": 2},
    ...     {"id": "g", "class": "G", "x": 4, "y": 2, "width": 2, "height": 2}]})
    >>> describe_place(s, 2, {"floor": "the floor", "r": "red 1", "g": "green 1"}, "the room")
    'in the room, touching the floor and green 1'
    >>> describe_place(s, 3, {}, None)
    'touching WallS and R'
    """
    o = scene.objects[index]
    t = scene.tolerance
    parts = []
    fixed = [f for f in scene.objects if f.fixed]
    if enclosure is not None and fixed and not o.fixed:
        inside = (o.xmin >= min(f.xmin for f in fixed) - t and o.xmax <= max(f.xmax for f in fixed) + t
                  and o.ymin >= min(f.ymin for f in fixed) - t and o.ymax <= max(f.ymax for f in fixed) + t)
        parts.append(PLACE_WORDS["inside" if inside else "outside"].format(enclosure=enclosure))
    touching = [names.get(b.id, b.cls) for j, b in enumerate(scene.objects)
                if j != index and any(parcc_relation("EC", d, o, b, t) for d in DIRECTION_WORDS)]
    if touching:
        parts.append(PLACE_WORDS["contacts"].format(things=_and(touching)))
    return ", ".join(parts)
