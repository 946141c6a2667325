"""Templates: which clauses the candidate search may consider (SPEC.md §6).

A template is a production rule in two parts:

* **which literals may be used**: related classes are the movable classes
  (at least one non-fixed object and no fixed one), targets are any class,
  negated literals only with ``negation=True``, and an optional predicate
  narrows that further;
* **which literals may share a clause**: literals whose *group key* is equal.
  ``paper`` groups by (related class, kind), ``strict`` by (related, kind,
  target), ``loose`` by related class, ``free`` puts every literal in one group
  (so a clause may mix related classes).

Both parts are closed under taking subsets, which keeps Algorithm 1's subset
test exact, and lets the number of allowed clauses be counted exactly before
any search (the guard rail of ``--budget``).

A custom template is a built-in one narrowed with :meth:`Template.where` or
given a new grouping with :meth:`Template.grouped_by`:

>>> only_walls = Template.named("paper").where(lambda lit: lit.target.startswith("Wall"))
>>> only_walls.count(["Apple", "Can"], ["Apple", "Can", "WallN", "WallS"], max_length=2)
144

(two related classes × two kinds, each with 2 wall targets × 4 directions = 8
literals: 8 clauses of one literal and 28 of two per group).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from math import comb
from typing import Callable, Hashable, Iterable, Sequence

from ..errors import UsageError
from ..geometry import DIRECTIONS, KINDS
from ..logic.ast import Literal

__all__ = ["Template", "TEMPLATES", "literal_universe"]

GroupKey = Callable[[Literal], Hashable]


def _paper(l: Literal):
    return (l.related, l.kind)


def _strict(l: Literal):
    return (l.related, l.kind, l.target)


def _loose(l: Literal):
    return (l.related,)


def _free(l: Literal):
    return ()


@dataclass(frozen=True)
class Template:
    """A production rule for candidate clauses; see the module docstring."""

    name: str
    group_key: GroupKey
    negation: bool = False
    predicate: Callable[[Literal], bool] | None = None

    @staticmethod
    def named(name: str, *, negation: bool = False) -> "Template":
        """One of the built-in templates: ``paper``, ``strict``, ``loose``, ``free``."""
        try:
            key = TEMPLATES[name]
        except KeyError:
            raise UsageError(f"unknown template {name!r}: choose one of {', '.join(TEMPLATES)}") from None
        return Template(name, key, negation)

    def where(self, predicate: Callable[[Literal], bool]) -> "Template":
        """The same template, using only the literals for which ``predicate`` holds."""
        old = self.predicate
        both = predicate if old is None else (lambda l: old(l) and predicate(l))
        return replace(self, name=f"{self.name}+custom", predicate=both)

    def grouped_by(self, key: GroupKey) -> "Template":
        """The same literals, but literals may share a clause when ``key`` agrees."""
        return replace(self, name=f"{self.name}+custom", group_key=key)

    def with_negation(self, negation: bool = True) -> "Template":
        return replace(self, negation=negation)

    @property
    def mixes_related(self) -> bool:
        """Can a clause of this template hold literals of several related classes?"""
        a = Literal("DR", "N", "A", "B")
        b = Literal("DR", "N", "B", "B")
        return self.group_key(a) == self.group_key(b)

    # -- the literal universe and its groups ----------------------------------
    def literals(self, related: Sequence[str], targets: Sequence[str]) -> list[Literal]:
        """Every literal the template may use, in canonical order."""
        return [l for l in literal_universe(related, targets, self.negation)
                if self.predicate is None or self.predicate(l)]

    def groups(self, related: Sequence[str], targets: Sequence[str]) -> dict[Hashable, list[Literal]]:
        """The literals split into groups that may share a clause."""
        out: dict[Hashable, list[Literal]] = {}
        for l in self.literals(related, targets):
            out.setdefault(self.group_key(l), []).append(l)
        return out

    def count(self, related: Sequence[str], targets: Sequence[str], max_length: int) -> int:
        """The exact number of clauses of length 1..max_length the template allows."""
        return sum(
            comb(len(g), n) for g in self.groups(related, targets).values() for n in range(1, max_length + 1)
        )


#: The built-in templates by name (their group keys).
TEMPLATES: dict[str, GroupKey] = {"paper": _paper, "strict": _strict, "loose": _loose, "free": _free}


def literal_universe(related: Iterable[str], targets: Iterable[str], negation: bool) -> list[Literal]:
    """All literals over the given classes, in canonical order."""
    return list(_universe(tuple(sorted(set(related))), tuple(sorted(set(targets))), negation))


@lru_cache(maxsize=16)
def _universe(related: tuple[str, ...], targets: tuple[str, ...], negation: bool) -> tuple[Literal, ...]:
    signs = (False, True) if negation else (False,)
    out = [
        Literal(kind, d, a, b, neg)
        for a in related
        for kind in KINDS
        for b in targets
        for d in DIRECTIONS
        for neg in signs
    ]
    out.sort(key=Literal.sort_key)
    return tuple(out)
