"""The PARCC formula AST: frozen, hashable nodes that carry no semantics.

The nodes are

* :class:`Literal`: a class relation ``DR_d(A, B)`` or ``EC_d(A, B)``, maybe
  negated (the paper's negation, SPEC.md §3);
* :class:`Clause`: a disjunction of literals, read per object for literals
  that share a related class (SPEC.md §4);
* :class:`Spec`: a CNF, a conjunction of clauses;
* :class:`And`, :class:`Or`, :class:`Not`: general propositional formulas over
  the above, evaluated at the scene level.

Build them with the smart constructors :func:`clause`, :func:`spec`,
:func:`conj`, :func:`disj` and :func:`neg`.  They sort and deduplicate, so
formulas that are the same up to order and repetition of literals compare
equal, and they keep the invariants every interpreter relies on: literals
appear only inside clauses, a disjunction holds at most one clause (all its
literals, merged), ``Not`` never wraps a single literal (that is a negated
literal) nor another ``Not``.

>>> a = Literal("EC", "S", "O", "O"); b = Literal("EC", "N", "O", "O")
>>> clause(a, b) == clause(b, a, b)
True
>>> [str(l) for l in clause(a, b).literals]
['EC_N(O, O)', 'EC_S(O, O)']
>>> neg(clause(Literal("DR", "N", "A", "B")))
Clause(literals=(Literal(kind='DR', direction='N', related='A', target='B', negated=True),))
"""

from __future__ import annotations

import re
import unicodedata
from dataclasses import dataclass, field
from functools import singledispatch
from typing import Any, Callable, ClassVar, Iterable, Iterator, Sequence, Union

from ..errors import UsageError
from ..geometry import DIRECTIONS, KINDS

__all__ = [
    "Literal",
    "Clause",
    "Spec",
    "And",
    "Or",
    "Not",
    "Formula",
    "FormulaLike",
    "clause",
    "spec",
    "conj",
    "disj",
    "neg",
    "to_text",
    "CLASS_RE",
    "formula_name",
]

#: What a class name may look like (SPEC.md §5).
CLASS_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*\Z")
_DIR_ORDER = {d: i for i, d in enumerate(sorted(DIRECTIONS))}
_RESERVED = frozenset({"and", "or", "not"})
_RELATION_RE = re.compile(r"(DR|EC)_[NSEW]\Z")


def _nameable(name: object) -> bool:
    return isinstance(name, str) and bool(CLASS_RE.match(name)) and name not in _RESERVED \
        and not _RELATION_RE.match(name)


def formula_name(name: str) -> str:
    """``name`` if a formula can name the class, else a name it can (SPEC.md §5): each run of other
    characters made one '_' (and none at either end), a leading '_' before a digit, and a trailing '_'
    after a reserved word.

    >>> formula_name("traffic light"), formula_name("3d-glasses"), formula_name("and"), formula_name("Äpfel")
    ('traffic_light', '_3d-glasses', 'and_', 'Apfel')
    """
    if _nameable(name):
        return name
    # accents dropped first ("Äpfel" → "Apfel", not "pfel"); other letters are made '_' with the rest
    plain = "".join(c for c in unicodedata.normalize("NFKD", name) if not unicodedata.combining(c))
    out = re.sub(r"[^A-Za-z0-9_-]+", "_", plain.strip()).strip("_") or "_"
    if not (out[0].isalpha() or out[0] == "_") or not out[0].isascii():
        out = "_" + out
    return out if _nameable(out) else out + "_"


@dataclass(frozen=True, slots=True)
class Literal:
    """A class relation ``kind_direction(related, target)``, maybe negated.

    ``DR_N(A, B)`` is ``Literal("DR", "N", "A", "B")``; ``!EC_W(A, B)`` is
    ``Literal("EC", "W", "A", "B", negated=True)``.  ``~lit`` negates.
    """

    kind: str
    direction: str
    related: str
    target: str
    negated: bool = False
    # The hash, made once: literals are dictionary keys in inference's inner loops.
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.negated, bool):
            raise UsageError(f"negated must be True or False, got {self.negated!r}")
        if self.kind not in KINDS:
            raise UsageError(f"relation kind must be one of {KINDS}, got {self.kind!r}")
        if self.direction not in DIRECTIONS:
            raise UsageError(f"direction must be one of {DIRECTIONS}, got {self.direction!r}")
        for name in (self.related, self.target):
            if _nameable(name):
                continue
            if not isinstance(name, str) or not CLASS_RE.match(name):
                raise UsageError(f"not a valid class name for a formula: {name!r}")
            if name in _RESERVED or _RELATION_RE.match(name):
                # The grammar reserves these words, so the literal could not be printed and read back.
                raise UsageError(f"{name!r} is a reserved word and cannot be a class name in a formula")
        object.__setattr__(self, "_hash", hash((self.kind, self.direction, self.related, self.target, self.negated)))

    def __hash__(self) -> int:
        return self._hash

    def __reduce__(self) -> tuple[type, tuple[Any, ...]]:
        # built anew when unpickled: a string's hash differs between processes
        return (Literal, (self.kind, self.direction, self.related, self.target, self.negated))

    def __invert__(self) -> "Literal":
        return Literal(self.kind, self.direction, self.related, self.target, not self.negated)

    @property
    def positive(self) -> "Literal":
        """The literal without its negation."""
        return Literal(self.kind, self.direction, self.related, self.target) if self.negated else self

    @property
    def without_target(self) -> bool:
        """The literal's value for an object whose scene has no target object (SPEC.md §3).

        ``DR_d(a, B)`` holds (for all of none), ``EC_d(a, B)`` fails (for some of
        none); a negation flips it.  Where it is True, the literal holds wherever
        the object goes.
        """
        return (self.kind == "DR") != self.negated

    @property
    def relation(self) -> str:
        """``"DR_N"`` and so on."""
        return f"{self.kind}_{self.direction}"

    def sort_key(self) -> tuple[str, str, str, int, bool]:
        """The canonical order of literals within a clause.

        Related class, then kind (DR before EC), then target class, then
        direction (alphabetical), then positive before negated.  It is the
        order of the reference outputs in ``expected_paper.json``.
        """
        return (self.related, self.kind, self.target, _DIR_ORDER[self.direction], self.negated)

    def __str__(self) -> str:
        return f"{'!' if self.negated else ''}{self.kind}_{self.direction}({self.related}, {self.target})"


@dataclass(frozen=True, slots=True)
class Clause:
    """A disjunction of literals, sorted and without repeats (a set).

    Literals that share a related class are read per object: every object of
    that class satisfies one of them.  Literals of different related classes
    form groups joined at the scene level.
    """

    literals: tuple[Literal, ...]
    # Every class the clause mentions, and the hash, made once: inference asks for them in its inner loops.
    _classes: frozenset[str] = field(init=False, repr=False, compare=False)
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        lits = tuple(self.literals)
        if not lits:
            raise UsageError("a clause needs at least one literal")
        for l in lits:
            if not isinstance(l, Literal):
                raise UsageError(f"a clause holds literals, got {l!r}")
        # Canonical order, no repeats: clauses that mean the same compare equal.
        object.__setattr__(self, "literals", tuple(sorted(set(lits), key=Literal.sort_key)))
        object.__setattr__(self, "_classes", frozenset(c for l in lits for c in (l.related, l.target)))
        object.__setattr__(self, "_hash", hash((self.literals,)))

    def __hash__(self) -> int:
        return self._hash

    def __reduce__(self) -> tuple[type, tuple[Any, ...]]:
        # built anew when unpickled: a string's hash differs between processes
        return (Clause, (self.literals,))

    @property
    def related_classes(self) -> tuple[str, ...]:
        """The related classes of the clause's groups, sorted."""
        return tuple(dict.fromkeys(l.related for l in self.literals))

    def groups(self) -> dict[str, tuple[Literal, ...]]:
        """Literals grouped by related class (the per-object readings)."""
        out: dict[str, list[Literal]] = {}
        for l in self.literals:
            out.setdefault(l.related, []).append(l)
        return {k: tuple(v) for k, v in out.items()}

    @property
    def classes(self) -> frozenset[str]:
        """Every class the clause mentions."""
        return self._classes

    def __len__(self) -> int:
        return len(self.literals)

    def __iter__(self) -> Iterator[Literal]:
        return iter(self.literals)

    def issubset(self, other: "Clause") -> bool:
        """Every literal of this clause is in ``other`` (this one implies it)."""
        return set(self.literals) <= set(other.literals)

    def __str__(self) -> str:
        return to_text(self)


@dataclass(frozen=True, slots=True)
class Spec:
    """A specification: a conjunction of clauses (CNF).

    Clauses keep the order they were given in, without repeats.
    """

    clauses: tuple[Clause, ...]

    def __post_init__(self) -> None:
        cls = tuple(self.clauses)
        for c in cls:
            if not isinstance(c, Clause):
                raise UsageError(f"a specification holds clauses, got {c!r}")
        object.__setattr__(self, "clauses", tuple(dict.fromkeys(cls)))

    def __len__(self) -> int:
        return len(self.clauses)

    def __iter__(self) -> Iterator[Clause]:
        return iter(self.clauses)

    @property
    def classes(self) -> frozenset[str]:
        return frozenset(c for cl in self.clauses for c in cl.classes)

    def __str__(self) -> str:
        return to_text(self)

    #: How notebooks show a specification (a table of clauses and their English).
    #: Set by :mod:`parcc.io.notebook`: display belongs to ``parcc.io``, a layer
    #: above; while it is None, notebooks show the plain repr.
    notebook_html: ClassVar[Callable[[Spec], str] | None] = None

    def _repr_html_(self) -> str | None:
        show = Spec.notebook_html
        return None if show is None else show(self)


@dataclass(frozen=True, slots=True)
class And:
    """Scene-level conjunction of formulas that are not all clauses."""

    args: tuple["Formula", ...]

    def __post_init__(self) -> None:
        _formulas("And", self.args)

    @property
    def classes(self) -> frozenset[str]:
        """Every class the formula mentions."""
        return frozenset(c for a in self.args for c in a.classes)

    def __str__(self) -> str:
        return to_text(self)


@dataclass(frozen=True, slots=True)
class Or:
    """Scene-level disjunction; its literals are merged into one leading clause."""

    args: tuple["Formula", ...]

    def __post_init__(self) -> None:
        _formulas("Or", self.args)

    @property
    def classes(self) -> frozenset[str]:
        """Every class the formula mentions."""
        return frozenset(c for a in self.args for c in a.classes)

    def __str__(self) -> str:
        return to_text(self)


@dataclass(frozen=True, slots=True)
class Not:
    """Scene-level negation of a formula other than a single literal."""

    arg: "Formula"

    def __post_init__(self) -> None:
        if isinstance(self.arg, Literal) or (isinstance(self.arg, Clause) and len(self.arg.literals) == 1):
            # Not of one class relation is the paper's negation: a negated literal.
            raise UsageError("negate a single literal with neg() or ~literal, not Not()")
        _formulas("Not", (self.arg,))

    @property
    def classes(self) -> frozenset[str]:
        """Every class the formula mentions."""
        return self.arg.classes

    def __str__(self) -> str:
        return to_text(self)


def _formulas(node: str, args: Any) -> None:
    """Refuse a node whose parts are not formulas (``And(("x",))``): evaluating it would fail far from here."""
    if not isinstance(args, tuple) or not all(isinstance(a, (Clause, Spec, And, Or, Not)) for a in args):
        bad = args if not isinstance(args, tuple) else next(a for a in args
                                                            if not isinstance(a, (Clause, Spec, And, Or, Not)))
        raise UsageError(f"{node}() takes a tuple of formulas (Clause, Spec, And, Or, Not), got {bad!r}"
                         + (" (a literal becomes a formula as clause(literal))" if isinstance(bad, Literal) else ""))


Formula = Union[Clause, Spec, And, Or, Not]
#: What the functions that take a formula accept: a formula, or a literal (a one-literal clause).
FormulaLike = Union[Formula, Literal]


# ------------------------------------------------------------------------------
# Smart constructors


def clause(*literals: Literal | Iterable[Literal]) -> Clause:
    """A clause from literals (or iterables of them), sorted and deduplicated."""
    flat: list[Literal] = []
    for item in literals:
        if isinstance(item, Literal):
            flat.append(item)
        else:
            flat.extend(item)
    return Clause(tuple(flat))


def spec(*clauses: Clause | Literal | Iterable[Clause]) -> Spec:
    """A CNF from clauses (a literal counts as a one-literal clause); repeats dropped."""
    flat: list[Clause] = []
    for item in clauses:
        if isinstance(item, Literal):
            flat.append(clause(item))
        elif isinstance(item, Clause):
            flat.append(item)
        elif isinstance(item, Spec):
            flat.extend(item.clauses)
        else:
            for c in item:
                flat.append(clause(c) if isinstance(c, Literal) else c)
    return Spec(tuple(flat))


def _coerce(f: object) -> Formula:
    if isinstance(f, Literal):
        return clause(f)
    if isinstance(f, (Clause, Spec, And, Or, Not)):
        return f
    raise UsageError(f"not a PARCC formula: {f!r}")


def conj(*args: FormulaLike) -> Formula:
    """Conjunction.  All clauses: a :class:`Spec`; otherwise an :class:`And`."""
    items: list[Formula] = []
    for a in map(_coerce, args):
        if isinstance(a, Spec):
            items.extend(a.clauses)
        elif isinstance(a, And):
            items.extend(a.args)
        else:
            items.append(a)
    items = list(dict.fromkeys(items))
    if all(isinstance(i, Clause) for i in items):
        return Spec(tuple(items))  # type: ignore[arg-type]
    if len(items) == 1:
        return items[0]
    return And(tuple(items))


def disj(*args: FormulaLike) -> Formula:
    """Disjunction.  Every literal joins one clause, so the per-object reading
    spans all literals of a related class in the disjunction."""
    lits: list[Literal] = []
    others: list[Formula] = []
    clause_at = None
    for a in map(_coerce, args):
        parts = a.args if isinstance(a, Or) else (a,)
        for p in parts:
            if isinstance(p, Spec) and not p.clauses:
                # The empty conjunction is true, and so is any disjunction with it.
                return p
            if isinstance(p, Clause):
                if clause_at is None:
                    clause_at = len(others)
                lits.extend(p.literals)
            elif isinstance(p, Spec) and len(p.clauses) == 1:
                if clause_at is None:
                    clause_at = len(others)
                lits.extend(p.clauses[0].literals)
            else:
                others.append(p)
    others = list(dict.fromkeys(others))
    if lits:
        others.insert(clause_at or 0, clause(lits))
    if len(others) == 1:
        return others[0]
    if not others:
        raise UsageError("an empty disjunction")
    return Or(tuple(others))


def neg(f: FormulaLike) -> Formula:
    """Negation.  Of a single literal: the paper's negation (a negated literal)."""
    f = _coerce(f)
    if isinstance(f, Clause) and len(f.literals) == 1:
        return Clause((~f.literals[0],))
    if isinstance(f, Spec) and len(f.clauses) == 1 and len(f.clauses[0].literals) == 1:
        return Clause((~f.clauses[0].literals[0],))
    if isinstance(f, Spec) and len(f.clauses) == 1:
        f = f.clauses[0]
    if isinstance(f, Not):
        return f.arg
    return Not(f)


# ------------------------------------------------------------------------------
# The canonical text (parcc.logic.printer's to_text).  It lives with the nodes
# because their ``str()`` is that text: the nodes and their printer are one
# module, and no import goes round in a circle.


@singledispatch
def _text(f: object, level: int) -> str:
    """``level``: 0 top (a line), 1 inside '|', 2 inside '&', 3 inside '!'."""
    raise TypeError(f"not a PARCC formula: {f!r}")


@_text.register
def _(f: Literal, level: int) -> str:
    return str(f)


@_text.register
def _(f: Clause, level: int) -> str:
    body = " | ".join(str(l) for l in f.literals)
    if len(f.literals) > 1 and level >= 2:
        return f"({body})"
    return body


def _conjunction(items: Sequence[Formula], level: int) -> str:
    if level == 0:
        return "\n".join(_text(i, 0) for i in items)
    body = " & ".join(_text(i, 2) for i in items)
    return f"({body})" if len(items) > 1 else body


@_text.register
def _(f: Spec, level: int) -> str:
    return _conjunction(f.clauses, level)


@_text.register
def _(f: And, level: int) -> str:
    return _conjunction(f.args, level)


@_text.register
def _(f: Or, level: int) -> str:
    body = " | ".join(_text(a, 1) for a in f.args)
    return f"({body})" if level >= 2 else body


@_text.register
def _(f: Not, level: int) -> str:
    inner = _text(f.arg, 3)
    if not inner.startswith("("):
        inner = f"({inner})"
    return "!" + inner


def to_text(f: FormulaLike) -> str:
    """The canonical text of a literal, clause, specification or formula."""
    return _text(f, 0)
