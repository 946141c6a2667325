"""parcc: PARCC specifications of object placement, learned from demonstrations.

PARCC (positionally-augmented Region Connection Calculus; Cuellar, Siu and
Shah, IJCAI 2025) describes how classes of axis-aligned boxes sit relative to
each other.  This package parses, prints, evaluates, explains and describes
PARCC specifications, infers them from demonstrations and plans arrangements
that satisfy them.

>>> import parcc
>>> spec = parcc.parse("EC_N(O, O) | EC_S(O, O)")
>>> parcc.describe(spec)
'Every O is directly north or south of another O, touching it'
"""

from .check import CheckResult, check
from .errors import InferenceError, ParccError, ParseError, PlanError, SceneError, UsageError

# Sets the notebook display hooks of Scene and Spec: drawing lives in parcc.io, above both.
from .io import notebook as _notebook  # noqa: F401
from .logic import (
    And,
    Clause,
    Literal,
    Not,
    Or,
    Spec,
    clause,
    conj,
    describe,
    describe_lines,
    disj,
    holds,
    literal,
    load_spec,
    neg,
    parse,
    parse_spec,
    spec,
    to_text,
    violations,
)
from .scene import Box, Scene, Space, dump_scenes, load_scenes, loads_scenes, validate_scene
from .version import __version__

__all__ = [
    "Box", "Scene", "Space", "load_scenes", "loads_scenes", "dump_scenes", "validate_scene",
    "Literal", "Clause", "Spec", "And", "Or", "Not",
    "clause", "spec", "conj", "disj", "neg", "literal",
    "parse", "parse_spec", "load_spec", "to_text", "describe", "describe_lines",
    "holds", "violations", "check", "CheckResult",
    "ParccError", "ParseError", "SceneError", "InferenceError", "PlanError", "UsageError",
    "__version__",
]
