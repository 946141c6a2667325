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

from ..logic.ast import Literal
from ..logic.vector import SceneBatch
from ..scene import Scene

__all__ = ["ObjectTruth", "pack_bits"]


class ObjectTruth:
    """Literal truth per object of the related class, over a list of scenes."""

    def __init__(self, scenes: Sequence[Scene]):
        self.batch = SceneBatch(scenes)
        self.n_scenes = len(scenes)
        self._flat: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._vec: dict[Literal, np.ndarray] = {}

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
            valid, _ = self.objects(lit.related)
            v = self._vec[lit] = self.batch.literal(lit)[valid]
        return v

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
