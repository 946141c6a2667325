"""The paper's method (``--method paper``) on a corpus too large for one process, by counts that add up.

What each of SPEC.md §6's steps needs from the demonstrations, and how it is
gathered shard by shard so that the result equals :func:`parcc.infer.infer`
on the whole corpus exactly:

* **Algorithm 1** asks, for a set of literals of one related class, whether
  every demonstration object satisfies one of them.  That depends only on
  the *set* of literal patterns that occur (which positive literals an object
  satisfies, as a bitset): a set covers every object iff it meets every
  pattern.  Each shard returns its distinct patterns; the union over shards
  is small, and the same search (:func:`parcc.infer.candidates.search_candidates`)
  runs on it.  A negated literal is the complement of its positive one.  A
  target class that a shard lacks reads as SPEC.md §3 says (DR holds, EC does
  not), so shards with different classes merge.
* **Algorithm 2** needs, per related class, the number of its objects in each
  demonstration (in order, so that ``p`` is the same product), and the
  non-specification fractions, which come from ℛ.
* **ℛ**: given (``nonspec``), it is read in this process, as the local
  engine does; sampled (``random`` K), SampleRandDemo draws K demonstrations
  with the same generator: the indices it draws depend only on each drawn
  demonstration's number of movable objects, which the counting pass returns,
  so the driver replays the draws, fetches just those K demonstrations from
  their shards, and runs :func:`parcc.infer.paper.sample_rand_demos` itself.

Templates whose clauses mix related classes (``free``) need whole scenes
(which group holds in which scene), and the default method (conditional)
re-plans demonstrations: both are refused with ``--engine dask``.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, overload

import numpy as np

from ..errors import BudgetExceeded, InferenceError, SceneError, UsageError
from ..geometry import DIRECTIONS, KINDS
from ..infer.api import DEFAULT_BUDGET, paper_settings
from ..infer.api import check_settings as check_common
from ..infer.candidates import search_candidates
from ..infer.paper import sample_rand_demos, score_clauses
from ..infer.progress import Progress
from ..infer.result import InferenceResult, InferenceSettings
from ..infer.templates import Template
from ..infer.truth import ObjectTruth
from ..io.parquet import read_shard
from ..logic.ast import Literal, Spec
from ..logic.printer import to_text
from ..scene import Scene, Space
from .check import corpus_shards
from .engine import map_shards

__all__ = ["infer_corpus", "check_settings", "count_shard", "draws", "PatternTruth"]


@dataclass
class _ShardCounts:
    """What one shard contributes to the paper's method."""

    numbers: np.ndarray                                   # (S,) scene numbers
    fixed: set[str]                                       # classes with a fixed object here
    loose: set[str]                                       # classes with a non-fixed object here
    per_scene: dict[str, np.ndarray]                      # class -> (S,) objects of it per scene
    n_loose: np.ndarray                                   # (S,) non-fixed objects per scene
    targets: list[str]                                    # the classes present, sorted
    patterns: dict[str, np.ndarray] = field(default_factory=dict)  # related -> (K, W) distinct packed patterns
    misfit: str | None = None                             # the first non-fixed object bigger than its space


def _positives(related: str, targets: Sequence[str]) -> list[Literal]:
    return [Literal(k, d, related, b) for k in KINDS for d in DIRECTIONS for b in targets]


def count_shard(path: str) -> _ShardCounts:
    """One task: the class counts and distinct literal patterns of one shard."""
    shard = read_shard(path)
    batch = shard.batch()
    present = sorted({shard.classes[c] for c in np.unique(shard.codes).tolist()})
    counts = shard.class_counts()
    code = {name: i for i, name in enumerate(shard.classes)}
    fixed = {shard.classes[c] for c in np.unique(shard.codes[shard.fixed]).tolist()}
    loose = {shard.classes[c] for c in np.unique(shard.codes[~shard.fixed]).tolist()}
    pos = np.repeat(np.arange(len(shard)), np.diff(shard.start))
    out = _ShardCounts(
        numbers=shard.numbers, fixed=fixed, loose=loose,
        per_scene={c: counts[:, code[c]].astype(np.int64) for c in present},
        n_loose=np.bincount(pos[~shard.fixed], minlength=len(shard)).astype(np.int64), targets=present,
    )
    sw = (shard.space[:, 2] - shard.space[:, 0])[pos]
    sh = (shard.space[:, 3] - shard.space[:, 1])[pos]
    big = np.flatnonzero(~shard.fixed & ((shard.width > sw) | (shard.height > sh)))
    if big.size:
        r = int(big[0])
        o = shard.scene(int(pos[r])).objects[r - int(shard.start[pos[r]])]
        out.misfit = (f"object {o.id!r} ({o.width} x {o.height}) does not fit in the space "
                      f"({float(sw[r])} x {float(sh[r])}), so no random scene can hold it")
    truth_of = ObjectTruth(batch)
    for c in sorted(loose - fixed):
        truth = np.stack([truth_of.vector(lit) for lit in _positives(c, present)], axis=1)
        out.patterns[c] = _distinct(np.packbits(truth, axis=1))
    return out


def _distinct(packed: np.ndarray) -> np.ndarray:
    """The distinct rows of (n, B) packed bytes, as (K, W) uint64 words (one sort of integers when W is 1)."""
    n, b = packed.shape
    w = max(1, -(-b // 8))
    words = np.zeros((n, w * 8), dtype=np.uint8)
    words[:, :b] = packed
    v = words.view(np.uint64)
    return np.unique(v[:, 0])[:, None] if w == 1 else np.unique(v, axis=0)


class PatternTruth(ObjectTruth):
    """Literal truth over the distinct patterns of a corpus instead of over its objects.

    Algorithm 1 only asks whether a set of literals covers every object,
    which the distinct patterns answer alike; Algorithm 2 reads the objects
    per scene, which are counted.  ``vector`` and ``matrix`` are over
    patterns, so fractions must not be taken from them (ℛ is an
    :class:`ObjectTruth` of real scenes).
    """

    def __init__(self, patterns: dict[str, tuple[dict[Literal, int], np.ndarray]],
                 per_scene: dict[str, np.ndarray], n_scenes: int) -> None:
        # No scenes to lay out: ObjectTruth's own state is not built.
        self.n_scenes = n_scenes
        self._patterns = patterns
        self._per_scene = per_scene

    def per_scene_count(self, cls: str) -> np.ndarray:
        return self._per_scene.get(cls, np.zeros(self.n_scenes, dtype=np.int64))

    def count(self, cls: str) -> int:
        return int(self.per_scene_count(cls).sum())

    def vector(self, lit: Literal) -> np.ndarray:
        cols, m = self._patterns[lit.related]
        v = m[:, cols[lit.positive]]
        return ~v if lit.negated else v

    def matrix(self, lits: Sequence[Literal]) -> np.ndarray:
        if not lits:
            return np.zeros((0, 0), dtype=bool)
        return np.stack([self.vector(l) for l in lits])


def _merge_patterns(parts: Sequence[_ShardCounts], related: str, classes: Sequence[str]
                    ) -> tuple[dict[Literal, int], np.ndarray]:
    """The union of every shard's patterns of one related class, over the corpus's literals."""
    lits = _positives(related, classes)
    cols = {l: i for i, l in enumerate(lits)}
    blocks = []
    for p in parts:
        packed = p.patterns.get(related)
        if packed is None or packed.shape[0] == 0:
            continue
        local = _positives(related, p.targets)
        raw = np.ascontiguousarray(packed).view(np.uint8)
        bits = np.unpackbits(raw, axis=1, count=len(local)).astype(bool)
        # A target class this shard lacks: DR holds over no object, EC never does (SPEC.md §3).
        full = np.tile(np.array([l.kind == "DR" for l in lits]), (bits.shape[0], 1))
        full[:, [cols[l] for l in local]] = bits
        blocks.append(full)
    if not blocks:
        return cols, np.zeros((0, len(lits)), dtype=bool)
    words = _distinct(np.packbits(np.concatenate(blocks), axis=1))
    m = np.unpackbits(np.ascontiguousarray(words).view(np.uint8), axis=1, count=len(lits)).astype(bool)
    # Rows are patterns, and each literal's column is read whole: column-major.
    return cols, np.asfortranarray(m)


class _Drawn(Sequence[Scene]):
    """The demonstrations as SampleRandDemo sees them: the drawn ones real, the rest empty stand-ins.

    SampleRandDemo lays out every demonstration first but copies only the ones
    it draws; a stand-in without objects has nothing to lay out.
    """

    def __init__(self, n: int, drawn: dict[int, Scene]) -> None:
        self.n, self.drawn = n, drawn
        self.empty = Scene(Space(0.0, 0.0, 1.0, 1.0), ())

    def __len__(self) -> int:
        return self.n

    @overload
    def __getitem__(self, i: int) -> Scene: ...

    @overload
    def __getitem__(self, i: slice) -> Sequence[Scene]: ...

    def __getitem__(self, i: int | slice) -> Scene | Sequence[Scene]:
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(self.n))]
        if i not in self.drawn:
            raise InferenceError(f"internal: demonstration {i} was drawn but not fetched")
        return self.drawn[i]

    def __iter__(self) -> Iterator[Scene]:
        for i in range(self.n):
            yield self.drawn.get(i, self.empty)


def draws(n_loose: np.ndarray, k: int, seed: int) -> list[int]:
    """The demonstrations that SampleRandDemo draws, from each one's number of movable objects.

    Each draw takes one integer, then two uniform vectors of the drawn
    demonstration's movable objects (x, then y): replaying the same calls
    consumes the generator alike.
    """
    rng = np.random.default_rng(seed)
    out = []
    S = int(n_loose.size)
    for _ in range(k):
        i = int(rng.integers(S))
        out.append(i)
        m = int(n_loose[i])
        rng.uniform(size=m)
        rng.uniform(size=m)
    return out


def take_scenes(path: str, positions: Sequence[int]) -> list[Scene]:
    """One task: the scenes at these positions of a shard."""
    return read_shard(path).take(positions)


def check_settings(*, template: str | Template, max_length: int | None, negation: bool,
                   nonspec: Sequence[Scene] | None, random: int | None, seed: int, p_cutoff: float | None,
                   epsilon: float | None) -> tuple[Template, int, int, float, float]:
    """The settings of :func:`infer_corpus` with their defaults, refused as ``infer`` refuses them, before any work."""
    max_length, random, epsilon, p_cutoff = paper_settings(max_length, random, epsilon, p_cutoff)
    tpl = check_common(max_length=max_length, seed=seed, random=random, epsilon=epsilon, nonspec=nonspec,
                       template=template, negation=negation)
    if tpl.mixes_related and max_length > 1:
        raise UsageError(f"--engine dask counts per related class; the template '{tpl.name}' mixes related classes, "
                         f"which needs whole scenes: use --engine local, or --template paper, strict or loose")
    if nonspec is not None and not nonspec:
        raise InferenceError("the non-specification scenes are empty")
    return tpl, max_length, random, epsilon, p_cutoff


def infer_corpus(
    corpus: str | Path,
    *,
    client: Any,
    template: str | Template = "paper",
    max_length: int | None = None,
    negation: bool = False,
    nonspec: Sequence[Scene] | None = None,
    random: int | None = None,
    seed: int = 0,
    p_cutoff: float | None = None,
    epsilon: float | None = None,
    budget: int = DEFAULT_BUDGET,
    progress: bool = True,
) -> InferenceResult:
    """``infer(scenes, method="paper", ...)`` on a Parquet corpus, shard by shard on Dask; the same result."""
    t0 = time.perf_counter()
    tpl, max_length, random, epsilon, p_cutoff = check_settings(
        template=template, max_length=max_length, negation=negation, nonspec=nonspec, random=random, seed=seed,
        p_cutoff=p_cutoff, epsilon=epsilon)
    shards = corpus_shards(corpus)

    # -- the counting pass ----------------------------------------------------
    parts: list[_ShardCounts] = list(map_shards(client, count_shard, shards, label="infer"))
    where: dict[int, str] = {}
    for path, p in zip(shards, parts, strict=True):
        for num in p.numbers.tolist():
            other = where.setdefault(num, path)
            if other != path:
                raise SceneError(f"this scene number is also used in {other}", filename=path, scene=num)
    S = sum(int(p.numbers.size) for p in parts)
    if S == 0:
        raise InferenceError("no demonstrations: inference needs at least one scene")
    fixed = set().union(*(p.fixed for p in parts))
    loose = set().union(*(p.loose for p in parts))
    movable, classes = sorted(loose - fixed), sorted(fixed | loose)
    if nonspec is not None:
        want = set(classes)
        for i, r in enumerate(nonspec):
            have = set(r.classes)
            if not have <= want:
                raise InferenceError(
                    f"non-specification scene {i} has classes {sorted(have - want)} that no demonstration has")
        got = {c for r in nonspec for c in r.classes}
        if got != want:
            raise InferenceError(
                f"the non-specification scenes lack classes {sorted(want - got)} that the demonstrations have")
    total = tpl.count(movable, classes, max_length)
    if total > budget:
        raise BudgetExceeded(total=total, budget=budget, template=tpl.name, max_length=max_length)
    per_scene = {c: np.concatenate([p.per_scene.get(c, np.zeros(p.numbers.size, np.int64)) for p in parts])
                 for c in classes}
    truth = PatternTruth({c: _merge_patterns(parts, c, classes) for c in movable}, per_scene, S)

    # -- Algorithm 1 on the merged patterns --------------------------------------
    bar = Progress(total, progress)
    try:
        cands = search_candidates(truth, tpl.groups(movable, classes), max_length, mixes_related=False,
                                  progress=bar)
    finally:
        bar.close()

    # -- R, then Algorithm 2 ---------------------------------------------------
    if nonspec is not None:
        null = list(nonspec)
    else:
        misfit = next((p.misfit for p in parts if p.misfit), None)
        if misfit:
            raise InferenceError(misfit)
        n_loose = np.concatenate([p.n_loose for p in parts])
        chosen = sorted(set(draws(n_loose, random, seed)))
        starts = np.cumsum([0] + [int(p.numbers.size) for p in parts])
        wanted: dict[int, list[int]] = {}
        for i in chosen:
            k = int(np.searchsorted(starts, i, side="right") - 1)
            wanted.setdefault(k, []).append(i - int(starts[k]))
        order = sorted(wanted)
        fetched: dict[int, Scene] = {}
        futures = client.map(take_scenes, [shards[k] for k in order], [wanted[k] for k in order], pure=False)
        for k, scenes in zip(order, client.gather(futures), strict=True):
            for j, s in zip(wanted[k], scenes, strict=True):
                fetched[int(starts[k]) + j] = s
        null = sample_rand_demos(_Drawn(S, fetched), random, seed)
    scores = score_clauses(cands, truth, ObjectTruth(null), p_cutoff=p_cutoff, epsilon=epsilon)
    kept = sorted((s for s in scores if s.kept), key=lambda s: to_text(s.clause))
    settings = InferenceSettings(
        method="paper", template=tpl.name, max_length=max_length, negation=tpl.negation,
        nonspec="given" if nonspec is not None else f"random {random}", seed=seed, epsilon=epsilon,
        p_cutoff=p_cutoff,
    )
    return InferenceResult(Spec(tuple(s.clause for s in kept)), tuple(kept), len(cands), settings, tuple(scores),
                           seconds=time.perf_counter() - t0)
