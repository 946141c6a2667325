"""The canonical text form of formulas: ``parse(to_text(f)) == f``.

A specification prints one clause per line; literals print as
``EC_N(O, O) | EC_S(O, O)`` in the canonical order of :meth:`Literal.sort_key`.

>>> from parcc.logic.parser import parse
>>> print(to_text(parse("!( EC_N(A,B) | DR_S(A,C) ) & DR_N(A,B)")))
!(DR_S(A, C) | EC_N(A, B))
DR_N(A, B)
"""

from __future__ import annotations

from functools import singledispatch

from .ast import And, Clause, Literal, Not, Or, Spec

__all__ = ["to_text"]


@singledispatch
def _text(f, level: int) -> str:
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


def _conjunction(items, level: int) -> str:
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


def to_text(f) -> str:
    """The canonical text of a literal, clause, specification or formula."""
    return _text(f, 0)
