"""The PARCC language: one AST (``ast``) and its interpreters.

``parser`` and ``printer`` go between text and nodes, ``semantics`` is the
reference evaluator, ``vector`` the NumPy evaluator over many scenes, ``nl``
the English rendering; the CP-SAT encoding lives in ``parcc.plan``.
"""

from .ast import And, Clause, Formula, Literal, Not, Or, Spec, clause, conj, disj, neg, spec
from .nl import describe, describe_lines
from .parser import literal, load_spec, parse, parse_clause, parse_literal, parse_spec
from .printer import to_text
from .semantics import holds, violations

__all__ = [
    "And", "Clause", "Formula", "Literal", "Not", "Or", "Spec",
    "clause", "conj", "disj", "literal", "neg", "spec",
    "describe", "describe_lines",
    "load_spec", "parse", "parse_clause", "parse_literal", "parse_spec",
    "to_text", "holds", "violations",
]
