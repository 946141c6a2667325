"""The places of one class's objects over every demonstration, as bitsets.

:class:`parcc.infer.positions.Layout` answers for one object at a time; the
search (:mod:`parcc.infer.search`) asks the same question of every object of
a class in every demonstration, for thousands of hypotheses.  :class:`ClassPlaces`
lays the objects' places end to end, each object's run padded to whole 64-bit
words (its own place first), so that a clause's reading for all of them is
an OR of packed rows and q₀'s masses are popcounts per run:

    m(bits) = (1-ρ) · |bits| / G + ρ · |bits ∧ contact| / n     (n > 0; |bits| / G otherwise)

with G the object's places and n the ones touching another object (the
weights of :meth:`Layout.weights`, summed).  Rows are made from the Layouts'
own readings, so both give the same answers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ..logic.ast import Clause, Literal
from .positions import Layout

__all__ = ["ClassPlaces"]


class ClassPlaces:
    """Every object of class ``cls`` across ``layouts``, with its places packed 64 to a word."""

    def __init__(self, layouts: Sequence[Layout], cls: str):
        self.layouts = layouts
        self.cls = cls
        self.objects: list[tuple[int, int]] = [
            (d, int(i)) for d, lay in enumerate(layouts) for i in lay.by_class.get(cls, np.zeros(0, np.intp))]
        counts = np.array([layouts[d].count(i) for d, i in self.objects], dtype=np.int64)
        words = -(-counts // 64)
        self.start = (np.cumsum(words) - words).astype(np.intp)                      # first word of each run
        self.n_words = int(words.sum())
        self.G = counts.astype(float)
        self._lits: dict[Literal, np.ndarray] = {}
        self._held: dict[Clause, np.ndarray] = {}
        self.contact = self.pack(lambda d, i: layouts[d].contact(i))
        self.n_contact = self.popcount(self.contact).astype(float)

    def __len__(self) -> int:
        return len(self.objects)

    def pack(self, read: Callable[[int, int], np.ndarray]) -> np.ndarray:
        """(words,) uint64: ``read(d, i)`` (G_i,) bool for every object, each run padded to whole words."""
        buf = np.zeros(self.n_words * 64, dtype=bool)
        for k, (d, i) in enumerate(self.objects):
            v = read(d, i)
            s = int(self.start[k]) * 64
            buf[s:s + v.size] = v
        return np.packbits(buf, bitorder="little").view(np.uint64)

    def popcount(self, bits: np.ndarray) -> np.ndarray:
        """(objects,) the set bits of each object's run."""
        if not self.objects:
            return np.zeros(0, dtype=np.int64)
        return np.add.reduceat(np.bitwise_count(bits).astype(np.int64), self.start)

    def first(self, bits: np.ndarray) -> np.ndarray:
        """(objects,) bool: the bit of each object's own place (the first of its run)."""
        if not self.objects:
            return np.zeros(0, dtype=bool)
        return (bits[self.start] & np.uint64(1)).astype(bool)

    def mass(self, bits: np.ndarray, habit: float) -> np.ndarray:
        """(objects,) q₀'s mass of the places set in ``bits``, per object (module docstring)."""
        uniform = self.popcount(bits) / self.G
        if habit <= 0:
            return uniform
        touching = self.popcount(bits & self.contact)
        with np.errstate(divide="ignore", invalid="ignore"):
            mixed = (1.0 - habit) * uniform + habit * touching / self.n_contact
        return np.where(self.n_contact > 0, mixed, uniform)

    def literal(self, lit: Literal) -> np.ndarray:
        """The per-object reading of ``lit`` at every place of every object (packed; kept)."""
        hit = self._lits.get(lit)
        if hit is None:
            shared: list[dict] = [{} for _ in self.layouts]   # one size's grid part, while packing only
            hit = self._lits[lit] = self.pack(lambda d, i: self.layouts[d].own(lit, i, shared[d]))
        return hit

    def clause(self, c: Clause) -> np.ndarray:
        """The per-object reading of the single-group clause ``c`` (the OR of its literals)."""
        bits = self.literal(c.literals[0])
        for lit in c.literals[1:]:
            bits = bits | self.literal(lit)
        return bits

    def holds(self, c: Clause, satisfying: Callable[[int], np.ndarray]) -> np.ndarray:
        """Where ``c`` holds for every object of its demonstration that keeps it as placed (packed; kept).

        ``satisfying(d)`` gives those objects (:meth:`Layout.satisfies`).
        """
        hit = self._held.get(c)
        if hit is None:
            def read(d: int, i: int) -> np.ndarray:
                lay, req = self.layouts[d], satisfying(d)
                return lay.clause_holds(c, i, req) if req.size else np.ones(lay.count(i), dtype=bool)

            hit = self._held[c] = self.pack(read)
        return hit
