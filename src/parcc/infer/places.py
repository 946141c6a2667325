"""The places of one class's objects over every demonstration, as bitsets.

:class:`parcc.infer.positions.Layout` answers for one object at a time; the
search (:mod:`parcc.infer.search`) asks the same question of every object of
a class in every demonstration, for thousands of hypotheses.  :class:`ClassPlaces`
lays the objects' places end to end, each object's run padded to whole 64-bit
words (its own place first), so that a clause's reading for all of them is
an OR of packed rows and q₀'s masses are popcounts per run:

    m(bits) = (1-ρ) · |bits| / G + ρ · |bits ∧ contact| / n     (n > 0; |bits| / G otherwise)

with G the object's places and n the ones touching another object (the
weights of :meth:`Layout.weights`, summed).

A literal is read for every place of every object at once, on the places'
two axes (:meth:`Layout.axes`): each place is a pair of an x entry and a y
entry (an object's own place is one more pair, its own box's), and each PARCC
relation is a test on x alone and a test on y alone (:func:`axis_test`).
The tests are made per entry (for DR, against the extreme target; for EC,
as bitmasks over the targets) and each bit of the packed rows reads its
pair's.  The objects of one demonstration and size share their grid, so a
literal about another class is read once per such group and each object's
own place apart; its EC tests are made once against every object of the
demonstration, and each target class keeps its own columns.  The same comparisons of the same floats as
:meth:`Layout.own` and :meth:`Layout.others_hold`, which read one object at a
time (the reference, tests/infer/test_places.py).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..geometry import PARCC_VECTOR, Boxes
from ..logic.ast import Clause, Literal
from .positions import Layout, axis_test

__all__ = ["ClassPlaces"]

_OPPOSITE = {"N": "S", "S": "N", "E": "W", "W": "E"}


@dataclass(frozen=True, eq=False)     # a cache key by identity
class _Axis:
    """One axis of every object's places: entries (an extent along the axis, of one object) and each bit's entry."""

    lo: np.ndarray       # (E,) the entries' low edges
    hi: np.ndarray       # (E,) and high edges
    owner: np.ndarray    # (E,) the object each belongs to (its index in ClassPlaces.objects)
    at: np.ndarray       # (bits,) the entry of each bit of the packed rows (padding: its object's own place)


class ClassPlaces:
    """Every object of class ``cls`` across ``layouts``, with its places packed 64 to a word."""

    def __init__(self, layouts: Sequence[Layout], cls: str):
        self.layouts = layouts
        self.cls = cls
        members = [lay.by_class.get(cls, np.zeros(0, np.intp)) for lay in layouts]
        self.objects: list[tuple[int, int]] = [(d, int(i)) for d, m in enumerate(members) for i in m]
        # (demonstration, places in ``objects``, indices in the demonstration): the objects of one size there
        self.groups: list[tuple[int, np.ndarray, np.ndarray]] = []
        counts = np.zeros(len(self.objects), dtype=np.int64)
        first = 0
        for d, m in enumerate(members):
            for pos in layouts[d].sizes(m):
                self.groups.append((d, first + pos, m[pos]))
                counts[first + pos] = layouts[d].count(int(m[pos[0]]))
            first += m.size
        words = self.words = -(-counts // 64)
        self.start = (np.cumsum(words) - words).astype(np.intp)                      # first word of each run
        self._own_byte = self.start * 8               # the byte of each run's first bit (packbits: its bit 0)
        self.n_words = int(words.sum())
        self.G = counts.astype(float)
        self._lits: dict[Literal, np.ndarray] = {}
        self._held: dict[Clause, np.ndarray] = {}
        self._target_tables: dict[str, tuple[Boxes, np.ndarray, np.ndarray]] = {}
        self._bounds: dict[tuple[str, str], np.ndarray] = {}
        self._tolerances: dict[_Axis, np.ndarray] = {}
        self._overlaps: dict[tuple[str, _Axis], np.ndarray] = {}
        self._edges: dict[tuple[str, _Axis, str], tuple[np.ndarray, np.ndarray]] = {}
        self._class_columns: dict[str, np.ndarray] = {}
        self._kin_places: tuple[np.ndarray, np.ndarray] | None = None
        self.contact = self.pack(lambda lay, ids: lay.contacts(ids))
        self.valid = self.pack(lambda lay, ids: np.ones((ids.size, lay.count(int(ids[0]))), dtype=bool))  # real places
        self.n_contact = self.popcount(self.contact).astype(float)
        self.contact_fixed = self.pack(lambda lay, ids: lay.contacts(ids, fixed_only=True))
        self.n_contact_fixed = self.popcount(self.contact_fixed).astype(float)
        # q₀'s habit places (all contacts, contacts with fixed objects): the bits, their counts, the counts to
        # divide by (one where there are none: mass() takes the uniform mass there), and whether all have some
        self._habit_places = {only: (bits, n, np.where(n > 0, n, 1.0), bool((n > 0).all())) for only, bits, n in (
            (False, self.contact, self.n_contact), (True, self.contact_fixed, self.n_contact_fixed))}

    def __len__(self) -> int:
        return len(self.objects)

    def pack(self, read: Callable[[Layout, np.ndarray], np.ndarray]) -> np.ndarray:
        """(words,) uint64: ``read(layout, ids)`` (len(ids), G) bool for each group of objects of one
        demonstration and size (:attr:`groups`), each object's run padded to whole words."""
        buf = np.zeros(self.n_words * 64, dtype=bool)
        for d, ks, ids in self.groups:
            rows = read(self.layouts[d], ids)
            s0, w = int(self.start[ks[0]]) * 64, int(self.words[ks[0]]) * 64
            if ks[-1] - ks[0] + 1 == ks.size:      # consecutive runs of one length: one block
                buf[s0:s0 + ks.size * w].reshape(ks.size, w)[:, :rows.shape[1]] = rows
            else:
                buf[(self.start[ks] * 64)[:, None] + np.arange(rows.shape[1])] = rows
        return _words(buf)

    def popcount(self, bits: np.ndarray) -> np.ndarray:
        """(objects,) the set bits of each object's run; (k, objects) for ``bits`` (k, words)."""
        if not self.objects:
            return np.zeros(bits.shape[:-1] + (0,), dtype=np.int64)
        return np.add.reduceat(np.bitwise_count(bits), self.start, axis=-1, dtype=np.int64)

    def first(self, bits: np.ndarray) -> np.ndarray:
        """(objects,) bool: the bit of each object's own place (the first of its run)."""
        if not self.objects:
            return np.zeros(0, dtype=bool)
        # the first byte of the run, whatever the machine's byte order: packbits put place 0 in its bit 0
        return (bits.view(np.uint8)[self._own_byte] & 1).view(bool)

    def mass(self, bits: np.ndarray, habit: float, fixed_only: bool = False) -> np.ndarray:
        """(objects,) q₀'s mass of the places set in ``bits``, per object (module docstring); ``fixed_only``:
        the habit's places are those touching a fixed object."""
        if habit <= 0:
            return self.popcount(bits) / self.G
        uniform, touching, divisor, n, everywhere = self._counts(bits, fixed_only)
        mixed = (1.0 - habit) * uniform + habit * touching / divisor
        return mixed if everywhere else np.where(n > 0, mixed, uniform)

    def shares(self, bits: np.ndarray, fixed_only: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(uniform, contact): per object, the share of its places set in ``bits``, and of its habit's places
        (the uniform share where it has none); q₀'s mass of ``bits`` at habit ρ is ``(1-ρ)·uniform + ρ·contact``
        (:meth:`mass`, for many ρ at once)."""
        uniform, touching, divisor, n, everywhere = self._counts(bits, fixed_only)
        share = touching / divisor
        return uniform, (share if everywhere else np.where(n > 0, share, uniform))

    def _counts(self, bits: np.ndarray, fixed_only: bool
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]:
        """Per object: (share of all its places set in ``bits``, how many of its habit's places are set, what to
        divide those by, how many habit places it has, whether every object has some): one count for both."""
        contact, n, divisor, everywhere = self._habit_places[fixed_only]
        both = self.popcount(np.stack([bits, bits & contact]))
        return both[0] / self.G, both[1], divisor, n, everywhere

    def kin_shares(self, bits: np.ndarray | None = None) -> np.ndarray:
        """(objects,) per object, the share of its *kin places* (touching another object of its class, as the
        others were placed) set in ``bits``, or taken by its own place where ``bits`` is None; the uniform
        share where it has none (q₀'s kin habit, :func:`parcc.infer.search.kin_profile`)."""
        kin, n = self._kin()
        if bits is None:
            return np.where(n > 0, self.first(kin) / np.maximum(n, 1.0), 1.0 / self.G)
        uniform = self.popcount(bits) / self.G
        return np.where(n > 0, self.popcount(bits & kin) / np.maximum(n, 1.0), uniform)

    def _kin(self) -> tuple[np.ndarray, np.ndarray]:
        """(bits, counts): each object's places touching another object of its class (kept)."""
        hit = self._kin_places
        if hit is None:
            bits = self.clause(Clause(tuple(Literal("EC", d, self.cls, self.cls) for d in "NSEW")))
            hit = self._kin_places = (bits, self.popcount(bits).astype(float))
        return hit

    def own_shares(self, fixed_only: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`shares` of each object's own place alone (where it was put)."""
        contact, n, divisor, _ = self._habit_places[fixed_only]
        uniform = 1.0 / self.G
        return uniform, np.where(n > 0, self.first(contact) / divisor, uniform)

    def literal(self, lit: Literal) -> np.ndarray:
        """The per-object reading of ``lit`` at every place of every object (packed; kept)."""
        hit = self._lits.get(lit)
        if hit is None and lit.negated:
            hit = self._lits[lit] = ~self.literal(lit.positive) & self.valid
        if hit is None and lit.kind == "EC":
            # EC_N and EC_S (EC_E and EC_W) share their test across the direction: read together
            self._lits.update(self._read_faces(lit) if lit.target != self.cls else self._read_own_faces(lit))
            hit = self._lits[lit]
        if hit is None:
            hit = self._lits[lit] = self._read(lit)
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
                bits = bits & self._others_keep(c, satisfying)
            hit = self._held[c] = bits
        return hit

    # -- reading on the axes ----------------------------------------------------------

    @cached_property
    def _boxes(self) -> tuple[Boxes, np.ndarray]:
        """Every demonstration's boxes end to end, and where each demonstration's begin (an object's global id)."""
        boxes = [lay.boxes for lay in self.layouts]
        offset = np.cumsum([0] + [lay.n for lay in self.layouts])
        return Boxes(*(np.concatenate([getattr(b, f) for b in boxes]) if boxes else np.zeros(0)
                       for f in ("xmin", "ymin", "xmax", "ymax"))), offset

    @cached_property
    def _t(self) -> np.ndarray:
        """(objects,) the tolerance of each object's demonstration."""
        return np.array([self.layouts[d].t for d, _ in self.objects], dtype=float)

    @cached_property
    def _axes(self) -> tuple[_Axis, _Axis]:
        """The x and y axes of every object's places: its own place (its box's edges), then its size's grid axes.

        Each object's entries are its own box's edges, then its group's grid's (:attr:`groups`: one
        demonstration and size, one grid), in the order of :attr:`objects`; each bit names its place's pair.
        """
        sizes = [self._size(d, int(ids[0])) for d, _, ids in self.groups]
        grids = [self.layouts[d].axes(*wh) for (d, _, _), wh in zip(self.groups, sizes, strict=True)]
        group = np.zeros(len(self), dtype=np.intp)           # each object's group
        for j, (_, ks, _) in enumerate(self.groups):
            group[ks] = j
        boxes, _ = self._boxes
        own = boxes.take(self._ids)
        x = _entries([g[0] for g in grids], [g[1] for g in grids], group, own.xmin, own.xmax)
        y = _entries([g[2] for g in grids], [g[3] for g in grids], group, own.ymin, own.ymax)
        # 32-bit entries: a bit's pair of entries is the largest thing kept per place
        (lo_x, hi_x, n_x, ex), (lo_y, hi_y, n_y, ey) = x, y
        at_x, at_y = np.repeat(ex, self.words * 64), np.repeat(ey, self.words * 64)   # the own place and padding
        for (d, ks, _), wh in zip(self.groups, sizes, strict=True):
            for at, grid in zip((at_x, at_y), self.layouts[d].pairs(*wh), strict=True):
                self._add_grid(at, ks, grid + 1)
        return _axis(lo_x, hi_x, n_x, at_x), _axis(lo_y, hi_y, n_y, at_y)

    def _add_grid(self, bits: np.ndarray, ks: np.ndarray, values: np.ndarray) -> None:
        """Add ``values`` (K,) to the per-bit ``bits`` at the grid places (bits 1 to K) of the runs of the objects
        ``ks``, of one size (one run length): as one strided block where they are consecutive."""
        w, s0 = int(self.words[ks[0]]) * 64, int(self.start[ks[0]]) * 64
        if ks[-1] - ks[0] + 1 == ks.size:
            bits[s0:s0 + ks.size * w].reshape(ks.size, w)[:, 1:1 + values.size] += values.astype(bits.dtype)
        else:
            bits[(self.start[ks] * 64 + 1)[:, None] + np.arange(values.size)] += values.astype(bits.dtype)

    def _size(self, d: int, i: int) -> tuple[float, float]:
        """Object ``i`` of demonstration ``d``'s width and height."""
        o = self.layouts[d].scene.objects[i]
        return o.width, o.height

    def _targets(self, cls: str) -> tuple[Boxes, np.ndarray, np.ndarray]:
        """:meth:`_table` of the objects of class ``cls`` (kept)."""
        hit = self._target_tables.get(cls)
        if hit is None:
            classes, _ = self._everyone
            hit = self._target_tables[cls] = self._table(np.flatnonzero(classes == cls))
        return hit

    def _table(self, ids: np.ndarray) -> tuple[Boxes, np.ndarray, np.ndarray]:
        """(objects, M): for each object, the objects ``ids`` (global ids, ascending) of its demonstration other
        than itself, as M columns: their boxes, their global ids (:attr:`_boxes`), and which columns are real."""
        boxes, _ = self._boxes
        _, demo_of = self._everyone
        counts = np.bincount(demo_of[ids], minlength=len(self.layouts))
        first = np.cumsum(counts) - counts                   # each demonstration's first in ``ids``
        mine = self._object_demos
        m = int(counts[mine].max(initial=0))
        col = np.arange(m)
        real = col[None, :] < counts[mine][:, None]
        table = ids[np.minimum(first[mine][:, None] + col[None, :], max(ids.size - 1, 0))] if ids.size else \
            np.zeros(real.shape, dtype=np.intp)
        table = np.where(real, table, 0)
        real &= table != self._ids[:, None]
        return boxes.take(table), table, real

    @cached_property
    def _everyone(self) -> tuple[np.ndarray, np.ndarray]:
        """(every object of every demonstration,) its class and its demonstration, by global id."""
        classes = np.array([c for lay in self.layouts for c in lay.cls], dtype=object)
        demos = np.repeat(np.arange(len(self.layouts), dtype=np.intp), [lay.n for lay in self.layouts])
        return classes, demos

    @cached_property
    def _object_demos(self) -> np.ndarray:
        """(objects,) each object's demonstration."""
        return np.array([d for d, _ in self.objects], dtype=np.intp)

    @cached_property
    def _ids(self) -> np.ndarray:
        """(objects,) each object's global id (:attr:`_boxes`)."""
        offset = self._boxes[1]
        return np.array([offset[d] + i for d, i in self.objects], dtype=np.intp)

    @cached_property
    def demos(self) -> list[tuple[int, slice]]:
        """Each demonstration that has objects of the class, and theirs (consecutive)."""
        out: list[tuple[int, slice]] = []
        for k, (d, _) in enumerate(self.objects):
            if out and out[-1][0] == d:
                out[-1] = (d, slice(out[-1][1].start, k + 1))
            else:
                out.append((d, slice(k, k + 1)))
        return out

    @cached_property
    def _shared(self) -> _Shared:
        """The objects of one demonstration and size share their grid places, so their readings of a literal about
        another class differ only where each was put: the first of each such group stands for it (:class:`_Shared`)."""
        ax, ay = self._axes
        firsts = np.array([ks[0] for _, ks, _ in self.groups], dtype=np.intp)     # ascending (:attr:`groups`)
        w = self.words[firsts]
        where = np.cumsum(w) - w                    # each group's first word among the first objects' runs
        word_of = np.zeros(self.n_words, dtype=np.intp)
        for (_, ks, _), at, n in zip(self.groups, where.tolist(), w.tolist(), strict=True):
            runs = np.arange(at, at + n)
            s0 = int(self.start[ks[0]])
            if ks[-1] - ks[0] + 1 == ks.size:       # consecutive runs of one length: one block
                word_of[s0:s0 + ks.size * n].reshape(ks.size, n)[:] = runs
            else:
                word_of[self.start[ks][:, None] + np.arange(n)] = runs
        spans = [(int(self.start[k]) * 64, int(self.start[k] + self.words[k]) * 64) for k in firsts.tolist()]
        at_x = np.concatenate([ax.at[a:b] for a, b in spans]) if spans else np.zeros(0, dtype=ax.at.dtype)
        at_y = np.concatenate([ay.at[a:b] for a, b in spans]) if spans else np.zeros(0, dtype=ay.at.dtype)
        own = self.start * 64
        x, own_x = _entries_at(ax, at_x, ax.at[own])
        y, own_y = _entries_at(ay, at_y, ay.at[own])
        return _Shared(x, y, word_of, own_x, own_y)

    def _read(self, lit: Literal) -> np.ndarray:
        """The per-object reading of the positive ``lit`` (its related class this one) at every place, packed.

        Tested per entry of each axis against each target of its object (the
        objects of the target class but itself, :func:`axis_test`), then read
        at each place's pair of entries (:func:`_at_pairs`).  Against another
        class, the grid is read once per group of objects that share it
        (:attr:`_shared`), and each object's own place on its own.
        """
        if lit.target == self.cls:
            ax, ay = self._axes
            return _words(_at_pairs(self._entry_tests(lit, ax, ay), ax.at, ay.at)) & self.valid
        g = self._shared
        tests = self._entry_tests(lit, g.x, g.y)
        return self._spread(_at_pairs(tests, g.x.at, g.y.at), _at_pairs(tests, g.own_x, g.own_y))

    def _spread(self, grid: np.ndarray, own: np.ndarray) -> np.ndarray:
        """Packed, from a reading at the bits of :attr:`_shared` (the grid runs of the first object of each group,
        ``x.at``) and at each object's own place: every object of a group reads its group's grid."""
        words = _words(grid)[self._shared.word_of]
        first = words.view(np.uint8)[self._own_byte]     # place 0 is bit 0 of the run's first byte (packbits)
        words.view(np.uint8)[self._own_byte] = (first & 0xFE) | own
        return words & self.valid

    def _read_faces(self, lit: Literal) -> dict[Literal, np.ndarray]:
        """:meth:`_read` of the positive EC ``lit`` about another class and of its opposite face (N and S, E and W),
        which test the same overlap across their direction: its places are picked and read once for both
        (:func:`_faces_at_pairs`), on the tests against every object (:attr:`_contacts`) kept to the target's."""
        g, tests = self._shared, self._contacts
        pair = (lit, Literal("EC", _OPPOSITE[lit.direction], lit.related, lit.target))
        across_x = lit.direction in "NS"          # the overlap is the x test for N and S, the y test for E and W
        (over_axis, face_axis), (own_over, own_face) = ((g.x, g.y), (g.own_x, g.own_y)) if across_x else \
            ((g.y, g.x), (g.own_y, g.own_x))
        mine = self._columns_of(lit.target)
        over = tests.over["x" if across_x else "y"] & np.take(mine, over_axis.owner, axis=1)
        faces = [tests.face[x.direction] & np.take(mine, face_axis.owner, axis=1) for x in pair]
        out: dict[Literal, np.ndarray] = {}
        grids = _faces_at_pairs(over, faces, over_axis.at, face_axis.at)
        for x, grid, own in zip(pair, grids, _faces_at_pairs(over, faces, own_over, own_face), strict=True):
            out[x] = self._spread(grid, own)
        return out

    def _read_own_faces(self, lit: Literal) -> dict[Literal, np.ndarray]:
        """:meth:`_read` of the positive EC ``lit`` about this class and of its opposite face, on every object's
        axes (:attr:`_axes`: its targets are the others of its class), their places picked and read once for both
        (:func:`_faces_at_pairs`)."""
        ax, ay = self._axes
        pair = (lit, Literal("EC", _OPPOSITE[lit.direction], lit.related, lit.target))
        tests = [self._entry_tests(x, ax, ay) for x in pair]
        across_x = lit.direction in "NS"          # the overlap is the x test for N and S, the y test for E and W
        over = tests[0][0] if across_x else tests[0][1]
        faces = [f for f in (t[1] if across_x else t[0] for t in tests) if f is not None]
        assert over is not None and len(faces) == 2      # EC tests both axes
        grids = _faces_at_pairs(over, faces, *((ax.at, ay.at) if across_x else (ay.at, ax.at)))
        return {x: _words(grid) & self.valid for x, grid in zip(pair, grids, strict=True)}

    @cached_property
    def _contacts(self) -> _Contacts:
        """The EC tests of the shared entries (:attr:`_shared`) against every object of their demonstration, as
        bitmasks over its objects (:func:`_bitmask`, the columns of :meth:`_table`): each axis's overlap, each
        direction's face test on its axis (``axis_test``'s comparisons, made once for every target class)."""
        g = self._shared
        tb, _, _ = self._everyone_table
        over: dict[str, np.ndarray] = {}
        face: dict[str, np.ndarray] = {}
        for name, axis, lo, hi, low_dirs in (("x", g.x, tb.xmin, tb.xmax, "W"), ("y", g.y, tb.ymin, tb.ymax, "S")):
            lo_e, hi_e, t = _rows(lo, axis.owner), _rows(hi, axis.owner), self._t_at(axis)
            a_lo, a_hi = axis.lo[:, None], axis.hi[:, None]
            test = axis_test("EC", "N" if name == "x" else "E", name, a_lo, a_hi, lo_e, hi_e, t)
            assert test is not None
            over[name] = _bitmask(test)
            for d in ("EW" if name == "x" else "NS"):
                edge = lo_e if d in low_dirs else hi_e     # the face test reads the targets' facing edge alone
                test = axis_test("EC", d, name, a_lo, a_hi, edge, edge, t)
                assert test is not None
                face[d] = _bitmask(test)
        return _Contacts(over, face)

    @cached_property
    def _everyone_table(self) -> tuple[Boxes, np.ndarray, np.ndarray]:
        """:meth:`_table` of every object."""
        return self._table(np.arange(self._boxes[1][-1], dtype=np.intp))

    @cached_property
    def _column_classes(self) -> tuple[dict[str, int], np.ndarray]:
        """Each class's number, and (objects, M) the number of the class of each column of
        :attr:`_everyone_table` (-1 where none is real)."""
        classes, _ = self._everyone
        number = {c: k for k, c in enumerate(dict.fromkeys(classes.tolist()))}
        codes = np.array([number[c] for c in classes.tolist()], dtype=np.intp)
        _, ids, real = self._everyone_table
        return number, np.where(real, codes[ids], -1)

    def _columns_of(self, cls: str) -> np.ndarray:
        """(W, objects) the columns of :attr:`_everyone_table` that are real objects of class ``cls``, per object,
        as :func:`_bitmask` words (kept)."""
        hit = self._class_columns.get(cls)
        if hit is None:
            number, columns = self._column_classes
            hit = self._class_columns[cls] = _bitmask(columns == number.get(cls, -2))
        return hit

    def _entry_tests(self, lit: Literal, ax: _Axis, ay: _Axis) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The x and y tests of the positive ``lit`` at the entries of ``ax`` and ``ay`` against their objects'
        targets.

        DR (every target): one axis's (E,) bool, against the extreme target
        (:meth:`_extreme`), and None for the other (free); EC (some target):
        each axis's bitmask over the targets (:func:`_bitmask`), the face
        test along the direction and the overlap across it (:meth:`_overlap`,
        of real targets only).
        """
        if lit.kind == "DR":
            bound = self._extreme(lit.target, lit.direction)
            axis = ay if lit.direction in "NS" else ax
            if lit.direction in "NE":
                return _dr_pair(axis.lo >= bound[axis.owner], lit.direction)
            return _dr_pair(axis.hi <= bound[axis.owner], lit.direction)
        across, along = ("x", "y") if lit.direction in "NS" else ("y", "x")
        axis = ay if along == "y" else ax
        # the face test reads the targets' facing edge alone (ymax for N, ymin for S, ...)
        low, high = self._edges_at(lit.target, axis, along)
        edge = high if lit.direction in "NE" else low
        face = axis_test("EC", lit.direction, along, axis.lo[:, None], axis.hi[:, None], edge, edge, self._t_at(axis))
        assert face is not None
        over = self._overlap(lit.target, ax if across == "x" else ay, across)
        return (over, _bitmask(face)) if across == "x" else (_bitmask(face), over)

    def _extreme(self, cls: str, direction: str) -> np.ndarray:
        """(objects,) the bound each object's edge must pass for ``DR_direction`` of every target of class ``cls``
        (±inf where there is none): ``max(ymax) - t`` for N, ``min(ymin) + t`` for S, and so on.

        Against every target is against the extreme one: ``a >= b - t`` for
        all b is ``a >= max(b) - t``, the same floats (``x - t`` is monotone),
        as :func:`parcc.infer.positions._dr_all` reads it.
        """
        key = (cls, direction)
        hit = self._bounds.get(key)
        if hit is None:
            tb, _, real = self._targets(cls)
            if direction in "NE":
                edge = tb.ymax if direction == "N" else tb.xmax
                hit = np.where(real, edge, -np.inf).max(axis=1, initial=-np.inf) - self._t
            else:
                edge = tb.ymin if direction == "S" else tb.xmin
                hit = np.where(real, edge, np.inf).min(axis=1, initial=np.inf) + self._t
            self._bounds[key] = hit
        return hit

    def _overlap(self, cls: str, axis: _Axis, name: str) -> np.ndarray:
        """The bitmask over each entry's real targets of class ``cls`` that it overlaps along ``axis`` by more
        than the tolerance: the part of EC across its direction, the same for both faces (kept)."""
        key = (cls, axis)
        hit = self._overlaps.get(key)
        if hit is None:
            _, _, real = self._targets(cls)
            lo, hi = self._edges_at(cls, axis, name)
            over = axis_test("EC", "N" if name == "x" else "E", name, axis.lo[:, None], axis.hi[:, None],
                             lo, hi, self._t_at(axis))
            assert over is not None
            hit = self._overlaps[key] = _bitmask(over & _rows(real, axis.owner))
        return hit

    def _edges_at(self, cls: str, axis: _Axis, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(E, M) the low and high edges along ``name`` of the targets of class ``cls`` of each entry's object
        (:meth:`_targets`), for the entries of ``axis`` (kept: the overlap and two faces read them)."""
        key = (cls, axis, name)
        hit = self._edges.get(key)
        if hit is None:
            tb, _, _ = self._targets(cls)
            lo, hi = (tb.xmin, tb.xmax) if name == "x" else (tb.ymin, tb.ymax)
            hit = self._edges[key] = (_rows(lo, axis.owner), _rows(hi, axis.owner))
        return hit

    def _t_at(self, axis: _Axis) -> np.ndarray:
        """(E, 1) the tolerance at each entry of ``axis`` (kept)."""
        hit = self._tolerances.get(axis)
        if hit is None:
            hit = self._tolerances[axis] = self._t[axis.owner, None]
        return hit

    def _others_keep(self, c: Clause, satisfying: Callable[[int], np.ndarray]) -> np.ndarray:
        """Packed: with each object at each of its places, the other objects of its demonstration that keep ``c``
        as placed (``satisfying(d)``) all still keep it (:meth:`Layout.others_hold`, for every object at once).

        For each of them ``a``, a literal whose target class is another is
        read as placed; one about this class reads ``a`` against the other
        targets as placed and against the moved object at its place, a test
        on each axis (DR: ``base ∧ rel``, EC: ``base ∨ rel`` =
        ``(base ∨ rel_x) ∧ (base ∨ rel_y)``).  Those readings are bitmasks
        over the ``a``s per entry, and each bit ORs its literals' and asks
        that every ``a`` be covered.
        """
        offset = self._boxes[1]
        keeping = [offset[d] + np.asarray(satisfying(d), dtype=np.intp) for d, _ in self.demos]
        who, wid, real = self._table(np.sort(np.concatenate(keeping)) if keeping else np.zeros(0, dtype=np.intp))
        lit = c.literals[0]
        if len(c.literals) == 1 and (lit.kind == "DR") != lit.negated and lit.related != self.cls:
            return self._others_keep_shared(lit, who, wid, real)
        ax, ay = self._axes
        need = real.copy()            # (objects, P): the a's still to keep c, given the literals read as placed
        terms: list[tuple[np.ndarray | None, np.ndarray | None, bool]] = []
        for lit in c.literals:
            base = self._placed(lit, who, wid)
            if lit.target != self.cls:
                need &= base if lit.negated else ~base
                continue
            free = "x" if lit.direction in "NS" else "y"     # DR has no test across its direction
            rel_x = None if lit.kind == "DR" and free == "x" else axis_test(
                lit.kind, lit.direction, "x", _rows(who.xmin, ax.owner), _rows(who.xmax, ax.owner), ax.lo[:, None],
                ax.hi[:, None], self._t_at(ax))
            rel_y = None if lit.kind == "DR" and free == "y" else axis_test(
                lit.kind, lit.direction, "y", _rows(who.ymin, ay.owner), _rows(who.ymax, ay.owner), ay.lo[:, None],
                ay.hi[:, None], self._t_at(ay))
            if lit.kind == "DR":      # base ∧ rel, rel a test on one axis
                if rel_x is not None:
                    rel_x = rel_x & _rows(base, ax.owner)
                else:
                    rel_y = rel_y & _rows(base, ay.owner)
            else:
                rel_x, rel_y = rel_x | _rows(base, ax.owner), rel_y | _rows(base, ay.owner)
            terms.append((None if rel_x is None else _bitmask(rel_x), None if rel_y is None else _bitmask(rel_y),
                          lit.negated))
        one = {"x" if my is None else "y" if mx is None else "both" for mx, my, _ in terms}
        if one in ({"x"}, {"y"}):
            # every test on one axis (DR about this class): each bit reads its entry on that axis, so read per entry
            axis = ax if one == {"x"} else ay
            on_axis = [(mx if one == {"x"} else my, negated) for mx, my, negated in terms]
            return _words(np.take(_all_kept(on_axis, _rows(need, axis.owner)), axis.at)) & self.valid
        need_x = _bitmask(_rows(need, ax.owner))
        ok = np.ones(ax.at.size, dtype=bool)
        for w in range(need_x.shape[0]):
            kept = np.zeros(ax.at.size, dtype=need_x.dtype)
            for mx, my, negated in terms:
                v = _both(None if mx is None else mx[w], None if my is None else my[w], ax.at, ay.at)
                kept |= ~v if negated else v
            ok &= (np.take(need_x[w], ax.at) & ~kept) == 0
        return _words(ok) & self.valid

    def _others_keep_shared(self, lit: Literal, who: Boxes, wid: np.ndarray, need: np.ndarray) -> np.ndarray:
        """:meth:`_others_keep` of one DR or one negated EC literal about another class (the a's, ``who``;
        ``need``: the real ones) with this one as its target, read on the shared grid (:attr:`_shared`).

        An a keeps DR with the moved object at a place where it keeps it against the other targets as placed
        (``base``, per object) and against the moved one there (``rel``): ``need ⊆ base ∧ rel`` is ``need ⊆
        base`` and ``need ⊆ rel``; it keeps !EC where it touches neither: ``need ∩ (base ∨ rel_x ∧ rel_y) = ∅``
        is ``need ∩ base = ∅`` and ``need ∩ rel_x ∩ rel_y = ∅``.  The a's of a demonstration are the same for
        each of its objects (none is of this class), so the second part is the same for every object of a
        group at a grid place, and the first holds or fails for an object at all its places.
        """
        base = self._placed(lit, who, wid)
        g = self._shared
        if lit.kind == "DR":
            every = ~(need & ~base).any(axis=1)
            axis, own, name = (g.y, g.own_y, "y") if lit.direction in "NS" else (g.x, g.own_x, "x")
            rel = self._moved_test(lit, who, axis, name)
            kept = ~(_rows(need, axis.owner) & ~rel).any(axis=1)
            grid, mine = np.take(kept, axis.at), np.take(kept, own)
        else:
            every = ~(need & base).any(axis=1)
            tests = (_bitmask(self._moved_test(lit, who, g.x, "x") & _rows(need, g.x.owner)),
                     _bitmask(self._moved_test(lit, who, g.y, "y")))
            grid, mine = ~_at_pairs(tests, g.x.at, g.y.at), ~_at_pairs(tests, g.own_x, g.own_y)
        words = self._spread(grid, mine)
        words[~np.repeat(every, self.words)] = 0
        return words

    def _moved_test(self, lit: Literal, who: Boxes, axis: _Axis, name: str) -> np.ndarray:
        """(E, P) the test on axis ``name`` of the positive ``lit`` for each of ``who`` (per entry, its object's row)
        against the moved object at each entry of ``axis``."""
        lo, hi = (who.xmin, who.xmax) if name == "x" else (who.ymin, who.ymax)
        rel = axis_test(lit.kind, lit.direction, name, _rows(lo, axis.owner), _rows(hi, axis.owner), axis.lo[:, None],
                        axis.hi[:, None], self._t_at(axis))
        assert rel is not None                    # asked only of an axis the relation tests
        return rel

    def _placed(self, lit: Literal, who: Boxes, wid: np.ndarray) -> np.ndarray:
        """(objects, P) ``lit`` for each of ``who`` as placed, against its targets other than itself and the
        object of the row (:meth:`Layout.others`' ``base``)."""
        tb, tid, real = self._targets(lit.target)
        rel = PARCC_VECTOR[(lit.kind, lit.direction)](Boxes(*(v[:, :, None] for v in who)),
                                                      Boxes(*(v[:, None, :] for v in tb)), self._t[:, None, None])
        real = real[:, None, :] & (wid[:, :, None] != tid[:, None, :])
        return (rel | ~real).all(axis=2) if lit.kind == "DR" else (rel & real).any(axis=2)


@dataclass(frozen=True)
class _Shared:
    """Entries enough to read a literal about another class: the grid runs of the first object of each group
    sharing one (their bits' entries in ``x.at`` and ``y.at``), then every object's own place."""

    x: _Axis
    y: _Axis
    word_of: np.ndarray   # (words,) each object's words among the packed runs of ``x.at``
    own_x: np.ndarray     # (objects,) the entries of each object's own place
    own_y: np.ndarray


@dataclass(frozen=True)
class _Contacts:
    """:attr:`ClassPlaces._contacts`: bitmasks (W, E) over the objects of each entry's demonstration."""

    over: dict[str, np.ndarray]   # "x", "y": the entry overlaps the object along the axis by more than the tolerance
    face: dict[str, np.ndarray]   # "N", "S" (y entries), "E", "W" (x entries): the face test of EC_d


def _entries_at(axis: _Axis, at: np.ndarray, own: np.ndarray) -> tuple[_Axis, np.ndarray]:
    """``axis`` with only the entries that ``at`` and ``own`` name, and those two renumbered (at, own)."""
    at = at.astype(np.intp)          # indexing with 32-bit indices takes the slow path
    used = np.zeros(axis.lo.size, dtype=bool)
    used[at] = True
    used[own] = True
    renumbered = np.cumsum(used) - 1
    return _Axis(axis.lo[used], axis.hi[used], axis.owner[used], np.take(renumbered, at)), renumbered[own]


def _axis(lows: np.ndarray, highs: np.ndarray, counts: np.ndarray, at: np.ndarray) -> _Axis:
    """An :class:`_Axis` from its entries' edges and how many entries each object has, in order."""
    owner = np.repeat(np.arange(counts.size, dtype=np.intp), counts)
    return _Axis(lows, highs, owner, at)


def _entries(lows: list[np.ndarray], highs: list[np.ndarray], group: np.ndarray, own_lo: np.ndarray,
             own_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One axis's entries (:meth:`ClassPlaces._axes`): each object's own edges (``own_lo``, ``own_hi``), then
    its group's grid's (``lows[group]``, ``highs[group]``), object after object, as (lows, highs, each
    object's number of entries, its first entry (int32))."""
    sizes = np.array([v.size for v in lows], dtype=np.intp)
    n = 1 + sizes[group]
    first = np.cumsum(n) - n
    # entry e of object k: its own edge at e = first[k], else grid entry e - first[k] - 1 of its group's
    where = np.cumsum(sizes) - sizes + own_lo.size - 1           # the grid's first entry in the pool, less one
    pick = np.repeat(where[group] - first, n) + np.arange(int(n.sum()), dtype=np.intp)
    pick[first] = np.arange(first.size)
    pool_lo = np.concatenate([own_lo, *lows])
    pool_hi = np.concatenate([own_hi, *highs])
    return pool_lo[pick], pool_hi[pick], n, first.astype(np.int32)


def _rows(table: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``table[index]``, rows gathered (``np.take`` along axis 0: several times quicker than indexing for rows)."""
    return np.take(table, index, axis=0)


def _dr_pair(test: np.ndarray, direction: str) -> tuple[np.ndarray | None, np.ndarray | None]:
    """A DR test on the direction's axis as an (x, y) pair of :meth:`ClassPlaces._entry_tests`."""
    return (None, test) if direction in "NS" else (test, None)


def _all_kept(terms: list[tuple[np.ndarray | None, bool]], need: np.ndarray) -> np.ndarray:
    """(E,) whether at each entry every ``a`` that ``need`` (E, P) names is kept by some term, each a bitmask
    over the ``a``s per entry ((W, E), :func:`_bitmask`), maybe negated (:meth:`ClassPlaces._others_keep`)."""
    need_e = _bitmask(need)
    ok = np.ones(need.shape[0], dtype=bool)
    for w in range(need_e.shape[0]):
        kept = np.zeros(need.shape[0], dtype=need_e.dtype)
        for m, negated in terms:
            assert m is not None
            kept |= ~m[w] if negated else m[w]
        ok &= (need_e[w] & ~kept) == 0
    return ok


def _bitmask(b: np.ndarray) -> np.ndarray:
    """(E, M) bool as (W, E) unsigned words: column m in bit m % n of word m // n, n the narrowest of 8, 16, 32
    and 64 bits that holds every column in one word, else 64 (at least one word)."""
    e, m = b.shape
    n, dtype = next(((n, t) for n, t in ((8, np.uint8), (16, np.uint16), (32, np.uint32)) if m <= n), (64, np.uint64))
    out = np.zeros((max(1, -(-m // n)), e), dtype=dtype)
    if m > 8:
        # the columns padded to whole words and packed, bit k of a row in bit k % 8 of its byte k // 8: the
        # words read little-endian hold their n columns in order (quicker than the products for many columns)
        rows = np.zeros((e, out.shape[0] * n), dtype=bool)
        rows[:, :m] = b
        words = np.packbits(rows, bitorder="little").view(np.dtype(dtype).newbyteorder("<")).reshape(e, out.shape[0])
        out[:] = words.T
        return out
    for w in range(out.shape[0]):
        cols = b[:, n * w:n * (w + 1)]
        # distinct powers of two: their sum is their OR
        powers = np.left_shift(np.ones(cols.shape[1], dtype=dtype), np.arange(cols.shape[1], dtype=dtype))
        out[w] = cols.astype(dtype) @ powers
    return out


def _at_pairs(tests: tuple[np.ndarray | None, np.ndarray | None], at_x: np.ndarray, at_y: np.ndarray) -> np.ndarray:
    """(len(at_x),) a literal's reading at the places given as pairs of entries, from :meth:`ClassPlaces._entry_tests`:
    a DR axis's test at its entry, or whether the EC bitmasks of the x entry and the y entry share a target.

    For EC, only the places whose entry on the sparser axis has some target
    are read (a face within tolerance of a target's is rare).
    """
    x, y = tests
    if x is None or y is None:
        return _both(x, y, at_x, at_y)
    if at_x.size < 4096:
        maybe = np.arange(at_x.size)
    else:
        some_x, some_y = (x != 0).any(axis=0), (y != 0).any(axis=0)
        maybe = np.flatnonzero(np.take(some_x, at_x) if some_x.mean() <= some_y.mean() else np.take(some_y, at_y))
    sub_x, sub_y = at_x[maybe], at_y[maybe]
    hit = np.zeros(maybe.size, dtype=bool)
    for w in range(x.shape[0]):
        hit |= _both(x[w], y[w], sub_x, sub_y) != 0
    out = np.zeros(at_x.size, dtype=bool)
    out[maybe] = hit
    return out


def _faces_at_pairs(over: np.ndarray, faces: list[np.ndarray], at_over: np.ndarray,
                    at_face: np.ndarray) -> list[np.ndarray]:
    """:func:`_at_pairs` of EC tests that share the bitmask ``over`` across their direction, one bitmask of
    ``faces`` each along it; ``at_over`` and ``at_face``: each place's entries on those axes.

    The places read are those whose face entry has some target for one of the faces (a place outside them
    has no target passing both tests for any), and the overlap is taken there once.
    """
    if at_over.size < 4096:
        maybe = np.arange(at_over.size)
    else:
        some = (faces[0] != 0).any(axis=0)
        for f in faces[1:]:
            some |= (f != 0).any(axis=0)
        maybe = np.flatnonzero(np.take(some, at_face))
    sub_o, sub_f = at_over[maybe], at_face[maybe]
    over_at = [np.take(over[w], sub_o) for w in range(over.shape[0])]
    outs: list[np.ndarray] = []
    for f in faces:
        hit = np.zeros(maybe.size, dtype=bool)
        for w in range(f.shape[0]):
            hit |= (over_at[w] & np.take(f[w], sub_f)) != 0
        out = np.zeros(at_over.size, dtype=bool)
        out[maybe] = hit
        outs.append(out)
    return outs


def _both(x: np.ndarray | None, y: np.ndarray | None, at_x: np.ndarray, at_y: np.ndarray) -> np.ndarray:
    """``x[at_x] & y[at_y]``, a side that is None being no condition (not both)."""
    if x is None:
        assert y is not None
        return np.take(y, at_y)
    if y is None:
        return np.take(x, at_x)
    return np.take(x, at_x) & np.take(y, at_y)


def _words(buf: np.ndarray) -> np.ndarray:
    """Bools, a multiple of 64 of them, as uint64 words: place k of a run in bit k % 8 of byte k // 8."""
    return np.packbits(buf, bitorder="little").view(np.uint64)
