"""The canonical text form of formulas: ``parse(to_text(f)) == f``.

A specification prints one clause per line; literals print as
``EC_N(O, O) | EC_S(O, O)`` in the canonical order of :meth:`Literal.sort_key`.
The printer itself is written beside the nodes in :mod:`parcc.logic.ast`,
because ``str()`` of a node is this text; this module is its public name.

>>> from parcc.logic.parser import parse
>>> print(to_text(parse("!( EC_N(A,B) | DR_S(A,C) ) & DR_N(A,B)")))
!(DR_S(A, C) | EC_N(A, B))
DR_N(A, B)
"""

from __future__ import annotations

from typing import Any

from .ast import to_text

__all__ = ["to_text", "to_line"]


def to_line(f: Any) -> str:
    """:func:`to_text` on one line, its conjuncts joined by `` & `` (messages, tables, a line of output).

    >>> from parcc.logic.parser import parse
    >>> to_line(parse("DR_N(A, B) & EC_S(A, C)"))
    'DR_N(A, B) & EC_S(A, C)'
    """
    return to_text(f).replace("\n", " & ")
