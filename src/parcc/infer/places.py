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
        words = self.words = -(-counts // 64)
        self.start = (np.cumsum(words) - words).astype(np.intp)                      # first word of each run
        self.n_words = int(words.sum())
        self.G = counts.astype(float)
        # the objects of each demonstration that has some: (d, their indices in it, their positions here)
        runs: dict[int, list[int]] = {}
        for k, (d, _) in enumerate(self.objects):
            runs.setdefault(d, []).append(k)
        self._runs: list[tuple[int, np.ndarray, np.ndarray]] = [
            (d, np.array([self.objects[k][1] for k in ks], dtype=np.intp), np.array(ks, dtype=np.intp))
            for d, ks in runs.items()]
        self._lits: dict[Literal, np.ndarray] = {}
        self._held: dict[Clause, np.ndarray] = {}
        self.contact = self.pack(lambda d, i: layouts[d].contact(i))
        self.valid = self.pack(lambda d, i: np.ones(layouts[d].count(i), dtype=bool))   # every real place
        self.n_contact = self.popcount(self.contact).astype(float)
        self.contact_fixed = self.pack(lambda d, i: layouts[d].contact_fixed(i))
        self.n_contact_fixed = self.popcount(self.contact_fixed).astype(float)

    def __len__(self) -> int:
        return len(self.objects)

    def pack(self, read: Callable[[int, int], np.ndarray]) -> np.ndarray:
        """(words,) uint64: ``read(d, i)`` (G_i,) bool for every object, each run padded to whole words."""
        buf = np.zeros(self.n_words * 64, dtype=bool)
        for k, (d, i) in enumerate(self.objects):
            v = read(d, i)
            s = int(self.start[k]) * 64
            buf[s:s + v.size] = v
        return _words(buf)

    def popcount(self, bits: np.ndarray) -> np.ndarray:
        """(objects,) the set bits of each object's run."""
        if not self.objects:
            return np.zeros(0, dtype=np.int64)
        return np.add.reduceat(np.bitwise_count(bits).astype(np.int64), self.start)

    def first(self, bits: np.ndarray) -> np.ndarray:
        """(objects,) bool: the bit of each object's own place (the first of its run)."""
        if not self.objects:
            return np.zeros(0, dtype=bool)
        # the first byte of the run, whatever the machine's byte order: packbits put place 0 in its bit 0
        return (bits.view(np.uint8)[self.start * 8] & 1).astype(bool)

    def mass(self, bits: np.ndarray, habit: float, fixed_only: bool = False) -> np.ndarray:
        """(objects,) q₀'s mass of the places set in ``bits``, per object (module docstring); ``fixed_only``:
        the habit's places are those touching a fixed object."""
        uniform = self.popcount(bits) / self.G
        if habit <= 0:
            return uniform
        contact, n = (self.contact_fixed, self.n_contact_fixed) if fixed_only else (self.contact, self.n_contact)
        touching = self.popcount(bits & contact)
        with np.errstate(divide="ignore", invalid="ignore"):
            mixed = (1.0 - habit) * uniform + habit * touching / n
        return np.where(n > 0, mixed, uniform)

    def literal(self, lit: Literal) -> np.ndarray:
        """The per-object reading of ``lit`` at every place of every object (packed; kept)."""
        hit = self._lits.get(lit)
        if hit is None and lit.negated:
            hit = self._lits[lit] = ~self.literal(lit.positive) & self.valid
        if hit is None:
            buf = np.zeros(self.n_words * 64, dtype=bool)
            for d, idx, ks in self._runs:
                first, rest = self.layouts[d].own_parts(lit, idx, {})
                at = self.start[ks] * 64
                buf[at] = first
                for s, g in zip(at.tolist(), rest, strict=True):
                    buf[s + 1:s + 1 + g.size] = g
            hit = self._lits[lit] = _words(buf)
        return hit

    def clause(self, c: Clause) -> np.ndarray:
        """The per-object reading of the single-group clause ``c`` (the OR of its literals)."""
        bits = self.literal(c.literals[0])
        for lit in c.literals[1:]:
            bits = bits | self.literal(lit)
        return bits

    def holds(self, c: Clause, satisfying: Callable[[int], np.ndarray]) -> np.ndarray:
        """Where ``c`` holds for every object of its demonstration that keeps it as placed (packed; kept).

        ``satisfying(d)`` gives those objects (:meth:`Layout.satisfies`).  An
        object of ``c``'s class must keep it (one that breaks it where it was
        put reads as misplaced: no evidence); the others of ``c``'s class that
        keep it must too, which moving this one can change only when this class
        is one of ``c``'s targets (:meth:`Layout.others_hold`).
        """
        hit = self._held.get(c)
        if hit is None:
            bits = self.valid
            if c.literals[0].related == self.cls:
                bits = self.clause(c)     # an object that breaks it as placed is misplaced under φ
            if any(lit.target == self.cls for lit in c.literals):
                bits = bits & self.pack(lambda d, i: self.layouts[d].others_hold(c, i, satisfying(d)))
            hit = self._held[c] = bits
        return hit


def _words(buf: np.ndarray) -> np.ndarray:
    """Bools, a multiple of 64 of them, as uint64 words: place k of a run in bit k % 8 of byte k // 8."""
    return np.packbits(buf, bitorder="little").view(np.uint64)
