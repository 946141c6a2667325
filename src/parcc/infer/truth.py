"""Per-object truth vectors: the data that inference works on.

For a set of scenes and a related class A, every literal ``L(A, B)`` becomes
one boolean vector over all objects of class A across all scenes (scene by
scene, in scene order).  A clause whose literals share the related class holds
on every scene exactly when the OR of its literals' vectors is all true; its
non-specification fraction is the mean of that OR over the null scenes.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..geometry import PARCC_VECTOR, Boxes
from ..logic.ast import Literal
from ..logic.vector import SceneBatch
from ..scene import Scene

__all__ = ["ObjectTruth", "pack_bits"]


class ObjectTruth:
    """Literal truth per object of the related class, over a list of scenes."""

    def __init__(self, scenes: Sequence[Scene] | SceneBatch):
        # A SceneBatch made already (parcc.scale lays one out from Parquet columns) is used as it is.
        self.batch = scenes if isinstance(scenes, SceneBatch) else SceneBatch(scenes)
        self.n_scenes = len(self.batch)
        self._flat: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._vec: dict[Literal, np.ndarray] = {}
        # Every class side by side along the object axis, so that one comparison
        # covers all targets and a segmented reduction splits them by class.
        self._targets = sorted(self.batch.blocks)
        self._col = {c: i for i, c in enumerate(self._targets)}
        blocks = [self.batch.blocks[c] for c in self._targets]
        widths = [b.width for b in blocks]
        self._offsets = np.cumsum([0] + widths[:-1]).astype(np.intp)
        # (with no targets, the offsets are [0]: zip drops it)
        self._start = dict(zip(self._targets, self._offsets.tolist(), strict=False))
        if blocks:
            self._all = Boxes(*(np.concatenate([b.boxes[k] for b in blocks], axis=1)[:, None, :] for k in range(4)))
            self._all_valid = np.concatenate([b.valid for b in blocks], axis=1)[:, None, :]

    def objects(self, cls: str) -> tuple[np.ndarray, np.ndarray]:
        """(valid mask (S, m), scene index of each object (n,)) for a class."""
        hit = self._flat.get(cls)
        if hit is None:
            valid = self.batch.block(cls).valid
            scene_of = np.nonzero(valid)[0]
            hit = self._flat[cls] = (valid, scene_of)
        return hit

    def count(self, cls: str) -> int:
        """Objects of the class over all scenes."""
        return int(self.objects(cls)[1].size)

    def per_scene_count(self, cls: str) -> np.ndarray:
        """(S,) objects of the class in each scene."""
        return self.objects(cls)[0].sum(axis=1)

    def vector(self, lit: Literal) -> np.ndarray:
        """(n,) bool: the per-object reading of ``lit`` for each object of its related class."""
        v = self._vec.get(lit)
        if v is None:
            pos = lit.positive
            base = self._vec.get(pos)
            if base is None:
                self._relation(pos.related, pos.kind, pos.direction)
                base = self._vec.get(pos)
            if base is None:
                # A target class that no scene has: DR holds vacuously, EC never.
                base = self._vec[pos] = np.full(self.count(lit.related), pos.kind == "DR", dtype=bool)
            v = ~base if lit.negated else base
            self._vec[lit] = v
        return v

    def _relation(self, related: str, kind: str, direction: str) -> None:
        """Per-object truth of ``kind_direction(related, B)`` for every class B at once."""
        valid, _ = self.objects(related)
        n = int(valid.sum())
        blk = self.batch.blocks.get(related)
        if blk is None or not self._targets:
            red = np.zeros((n, len(self._targets)), dtype=bool)
        else:
            a = Boxes(*(e[:, :, None] for e in blk.boxes))
            rel = PARCC_VECTOR[(kind, direction)](a, self._all, self.batch.tolerance[:, None, None])
            mask = np.broadcast_to(self._all_valid, rel.shape).copy()
            # b ≠ a: an object is never its own target.
            start = self._start[related]
            idx = np.arange(blk.width)
            mask[:, idx, start + idx] = False
            if kind == "DR":
                red = np.logical_and.reduceat(rel | ~mask, self._offsets, axis=2)
            else:
                red = np.logical_or.reduceat(rel & mask, self._offsets, axis=2)
            red = red[valid]
        for b, col in self._col.items():
            self._vec[Literal(kind, direction, related, b)] = np.ascontiguousarray(red[:, col])

    def matrix(self, lits: Sequence[Literal]) -> np.ndarray:
        """(len(lits), n) bool for literals that share a related class."""
        if not lits:
            return np.zeros((0, 0), dtype=bool)
        return np.stack([self.vector(l) for l in lits]) if lits else np.zeros((0, 0), bool)


def pack_bits(m: np.ndarray) -> np.ndarray:
    """(L, n) bool -> (L, W) uint64 bitsets, the padding bits set to 1.

    With padding set, "covers every object" is "every word is all ones".
    """
    L, n = m.shape
    W = max(1, -(-n // 64))
    padded = np.ones((L, W * 64), dtype=bool)
    padded[:, :n] = m
    # little-endian bit order inside each byte, bytes in order: a stable layout.
    packed = np.packbits(padded, axis=1, bitorder="little")
    return packed.view(np.uint64).reshape(L, W)
