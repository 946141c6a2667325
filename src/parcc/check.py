"""Checking scenes against a specification, with explanations.

>>> from parcc import Scene, parse
>>> s = Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 9, "ymax": 9}, "objects": [
...     {"id": "c", "class": "C", "x": 1, "y": 1, "width": 2, "height": 2},
...     {"id": "o", "class": "O", "x": 5, "y": 1, "width": 2, "height": 2}]})
>>> r = check(parse("DR_E(C, O)"), [s])
>>> r.holds, r.scenes[0].violations[0].objects
(False, ('c',))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

from .logic.ast import FormulaLike, _coerce
from .logic.printer import to_line
from .logic.vector import SceneBatch, evaluate, explain_batch
from .scene import Scene, judged

__all__ = ["check", "CheckResult", "SceneCheck", "Violation"]


@dataclass(frozen=True, slots=True)
class Violation:
    """A violated clause (or conjunct) and the objects that break it."""

    clause: Any
    objects: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"clause": to_line(self.clause), "objects": list(self.objects)}


@dataclass(frozen=True, slots=True)
class SceneCheck:
    index: int
    holds: bool
    violations: tuple[Violation, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"index": self.index, "holds": self.holds, "violations": [v.to_dict() for v in self.violations]}


@dataclass(frozen=True, slots=True)
class CheckResult:
    """Whether every scene satisfies the formula, and per scene why not."""

    holds: bool
    scenes: tuple[SceneCheck, ...]

    def to_dict(self) -> dict[str, Any]:
        """The JSON shape of ``parcc check --format json`` (SPEC.md §7)."""
        return {"holds": self.holds, "scenes": [s.to_dict() for s in self.scenes]}


def check(formula: FormulaLike, scenes: Sequence[Scene] | Scene, *, explain: bool = True) -> CheckResult:
    """Evaluate ``formula`` on every scene (vectorised), with explanations."""
    scenes = judged(scenes)
    f = _coerce(formula)
    batch = SceneBatch(scenes)
    ok = evaluate(f, batch)
    expl = explain_batch(f, batch) if explain and not ok.all() else [[] for _ in scenes]
    results = tuple(
        SceneCheck(i, bool(ok[i]), tuple(Violation(c, ids) for c, ids in expl[i])) for i in range(len(scenes))
    )
    return CheckResult(bool(ok.all()), results)
