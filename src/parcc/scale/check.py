"""Checking a corpus shard by shard on Dask: a summary, and one verdict row per scene.

Each task reads one Parquet shard, lays it out as a
:class:`~parcc.logic.vector.SceneBatch` straight from the columns, and runs
the same vectorised evaluation and explanation as :func:`parcc.check.check`;
only the scenes that break a clause are made into :class:`~parcc.Scene`
objects, to name their objects.  The driver adds up the per-clause counts,
keeps the first :data:`EXAMPLES` violations in corpus order, and writes the
verdicts in shard order to a temporary file that takes the final name only
when every shard is in: a run that fails leaves no verdict file.

:func:`summarise` and :func:`write_verdicts` give the same summary and file
for a :class:`~parcc.check.CheckResult` of the local engine, so the two
engines can be compared exactly.
"""

from __future__ import annotations

import os
import resource
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..check import CheckResult
from ..errors import SceneError, UsageError
from ..io.parquet import is_parquet, pyarrow_module, read_shard, shard_paths
from ..logic.ast import And, Formula, FormulaLike, Spec, _coerce
from ..logic.printer import to_line
from ..logic.vector import evaluate, explain_batch
from .engine import map_shards

__all__ = [
    "EXAMPLES", "CorpusCheck", "check_corpus", "check_output", "check_shard", "corpus_shards", "summarise",
    "verdict_table", "write_verdicts",
]

#: Example violations a summary shows.
EXAMPLES = 20

Explained = Sequence[tuple[Any, Sequence[str]]]


def _conjuncts(f: Formula) -> Sequence[Formula]:
    return f.clauses if isinstance(f, Spec) else f.args if isinstance(f, And) else (f,)


def _text(c: Any) -> str:
    return to_line(c)


@dataclass
class _Part:
    """What one shard contributes: counts per conjunct, the first examples, its verdict rows."""

    numbers: np.ndarray
    holding: int
    scenes: list[int]
    objects: list[int]
    examples: list[dict[str, Any]]
    table: Any | None
    peak_rss: int = 0


def _part(formula: Formula, numbers: np.ndarray, holds: np.ndarray, expl: Sequence[Explained],
          verdicts: bool) -> _Part:
    texts = [_text(c) for c in _conjuncts(formula)]
    col = {t: i for i, t in enumerate(texts)}
    scenes, objects = [0] * len(texts), [0] * len(texts)
    examples: list[dict[str, Any]] = []
    rows: list[list[dict[str, Any]]] = []
    for num, violations in zip(numbers.tolist(), expl, strict=True):
        row = []
        for clause, ids in violations:
            t = _text(clause)
            scenes[col[t]] += 1
            objects[col[t]] += len(ids)
            if len(examples) < EXAMPLES:
                examples.append({"scene": num, "clause": t, "objects": list(ids)})
            row.append({"clause": t, "objects": list(ids)})
        rows.append(row)
    table = verdict_table(numbers, holds, rows) if verdicts else None
    return _Part(numbers, int(holds.sum()), scenes, objects, examples, table)


def verdict_table(numbers: np.ndarray, holds: np.ndarray, rows: Sequence[Sequence[dict[str, Any]]]) -> Any:
    """Verdict rows: ``scene`` (int64), ``holds`` (bool), ``violations`` (list of {clause, objects})."""
    pa = pyarrow_module()
    vtype = pa.list_(pa.struct([("clause", pa.string()), ("objects", pa.list_(pa.string()))]))
    return pa.table({"scene": pa.array(numbers, type=pa.int64()), "holds": pa.array(holds, type=pa.bool_()),
                     "violations": pa.array(list(rows), type=vtype)})


def check_shard(path: str, formula: Formula, verdicts: bool = True) -> _Part:
    """One task: check every scene of one shard (read and validated here, on the worker)."""
    shard = read_shard(path)
    batch = shard.batch()
    ok = evaluate(formula, batch)
    expl: Sequence[Explained] = explain_batch(formula, batch) if not ok.all() else [[] for _ in range(len(shard))]
    part = _part(formula, shard.numbers, ok, expl, verdicts)
    # Peak resident memory of this worker process so far (KiB on Linux).
    part.peak_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return part


@dataclass
class CorpusCheck:
    """The summary of a corpus check; ``peak_rss`` is each task's worker peak memory in bytes."""

    formula: Formula
    scenes: int
    holding: int
    clause_scenes: list[int]
    clause_objects: list[int]
    examples: list[dict[str, Any]]
    peak_rss: list[int] = field(default_factory=list)

    @property
    def holds(self) -> bool:
        return self.holding == self.scenes

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``parcc check --engine dask --format json``."""
        return {
            "holds": self.holds,
            "scenes": self.scenes,
            "holding": self.holding,
            "clauses": [{"clause": _text(c), "scenes": s, "objects": o} for c, s, o in
                        zip(_conjuncts(self.formula), self.clause_scenes, self.clause_objects, strict=True)],
            "examples": self.examples,
        }

    def to_text(self) -> str:
        lines = [f"holds on {self.holding} of {self.scenes} scene{'s' if self.scenes != 1 else ''}"]
        rows = [(_text(c), s, o) for c, s, o in
                zip(_conjuncts(self.formula), self.clause_scenes, self.clause_objects, strict=True) if s]
        if rows:
            w = max(len(r[0]) for r in rows + [("clause", 0, 0)])
            lines += ["", f"{'clause':<{w}}  scenes  objects"]
            lines += [f"{t:<{w}}  {s:>6}  {o:>7}" for t, s, o in rows]
        if self.examples:
            lines += ["", f"first {len(self.examples)} violations:"]
            lines += [f"  scene {e['scene']}: {e['clause']}: {', '.join(e['objects']) or '(the scene as a whole)'}"
                      for e in self.examples]
        return "\n".join(lines)


def _merge(formula: Formula, parts: Sequence[_Part]) -> CorpusCheck:
    n = len(_conjuncts(formula))
    out = CorpusCheck(formula, 0, 0, [0] * n, [0] * n, [])
    for p in parts:
        _add(out, p)
    return out


def _add(out: CorpusCheck, p: _Part) -> None:
    out.scenes += int(p.numbers.size)
    out.holding += p.holding
    out.clause_scenes = [a + b for a, b in zip(out.clause_scenes, p.scenes, strict=True)]
    out.clause_objects = [a + b for a, b in zip(out.clause_objects, p.objects, strict=True)]
    out.examples.extend(p.examples[: EXAMPLES - len(out.examples)])
    out.peak_rss.append(p.peak_rss)


def summarise(formula: FormulaLike, result: CheckResult, numbers: Sequence[int]) -> CorpusCheck:
    """The summary of a local :func:`parcc.check.check` result (``numbers``: each scene's number)."""
    f = _coerce(formula)
    holds = np.array([s.holds for s in result.scenes], dtype=bool)
    expl = [[(v.clause, v.objects) for v in s.violations] for s in result.scenes]
    part = _part(f, np.asarray(numbers, dtype=np.int64), holds, expl, verdicts=False)
    return _merge(f, [part])


class _Writer:
    """Verdict tables to ``path``, through a temporary file renamed when complete."""

    def __init__(self, path: str) -> None:
        target = Path(path)
        if target.is_dir() or not target.parent.is_dir():
            raise UsageError(f"cannot write verdicts to {path}: "
                             + ("it is a directory" if target.is_dir() else "no such directory"))
        self.path = str(target)
        self.tmp = str(target.with_name(f".{target.name}.partial-{os.getpid()}"))
        self.writer: Any = None

    def write(self, table: Any) -> None:
        pa = pyarrow_module()
        if self.writer is None:
            self.writer = pa.parquet.ParquetWriter(self.tmp, table.schema)
        self.writer.write_table(table)

    def finish(self, empty: Any) -> None:
        if self.writer is None:
            self.write(empty)
        self.writer.close()
        os.replace(self.tmp, self.path)

    def abandon(self) -> None:
        if self.writer is not None:
            self.writer.close()
        if os.path.exists(self.tmp):
            os.unlink(self.tmp)


def _empty_table() -> Any:
    return verdict_table(np.zeros(0, np.int64), np.zeros(0, bool), [])


def write_verdicts(result: CheckResult, numbers: Sequence[int], path: str) -> None:
    """The verdict file of a local check result (the same rows as ``check_corpus`` writes)."""
    holds = np.array([s.holds for s in result.scenes], dtype=bool)
    rows = [[v.to_dict() for v in s.violations] for s in result.scenes]
    w = _Writer(path)
    try:
        w.write(verdict_table(np.asarray(numbers, dtype=np.int64), holds, rows))
        w.finish(_empty_table())
    except BaseException:
        w.abandon()
        raise


def corpus_shards(corpus: str | Path) -> list[str]:
    """The shards of a Parquet corpus, or a UsageError saying how to make one."""
    if not is_parquet(corpus):
        raise UsageError(f"--engine dask reads Parquet (a .parquet file or a folder of shards), not {corpus}: "
                         f"convert it with 'parcc export {corpus} --to parquet -o scenes.parquet'")
    return shard_paths(corpus)


def check_output(path: str | None) -> None:
    """Refuse, before any work, a verdict file that cannot be written."""
    if path is not None:
        _Writer(path)


def check_corpus(formula: FormulaLike, corpus: str | Path, *, client: Any, verdicts: str | None = None,
                 after: Callable[[int], None] | None = None) -> CorpusCheck:
    """Check every scene of a Parquet corpus on a Dask cluster; with ``verdicts``, write one row per scene."""
    f = _coerce(formula)
    shards = corpus_shards(corpus)
    writer = _Writer(verdicts) if verdicts is not None else None
    out = _merge(f, [])
    seen: dict[int, str] = {}
    try:
        for i, part in enumerate(map_shards(client, check_shard, shards, f, writer is not None, label="check",
                                            after=after)):
            for num in part.numbers.tolist():
                other = seen.setdefault(num, shards[i])
                if other != shards[i]:
                    raise SceneError(f"this scene number is also used in {other}", filename=shards[i], scene=num)
            _add(out, part)
            if writer is not None:
                writer.write(part.table)
        if writer is not None:
            writer.finish(_empty_table())
    except BaseException:
        if writer is not None:
            writer.abandon()
        raise
    return out
