"""Algorithm 1 (candidate clauses), exactly, on bitsets.

The paper enumerates clauses of length 1..N, skips any clause that contains an
already-found clause, and keeps those that every demonstration satisfies.
Adding a literal to a clause can only make it true on more objects, so the
clauses it returns are exactly the **minimal covering sets**: clauses that
hold on every demonstration while none of their proper subsets does.  That is
what this module computes, level by level:

* level 1: literals whose truth vector is all true;
* level n: extend each *non-covering* set of level n-1 by a literal of a
  larger index (so every set is built once, and supersets of candidates are
  never built: subsumption is pruned by construction); a covering extension
  is a candidate when none of its (n-1)-subsets covers.

For clauses whose literals share a related class a set covers when the OR of
its packed truth vectors has every bit set; the work is array operations over
all sets of a level at once.  Clauses that mix related classes (the ``free``
template) are checked scene by scene, as SPEC.md §4 reads them.
"""

from __future__ import annotations

from itertools import combinations
from typing import Callable, Sequence

import numpy as np

from ..logic.ast import Clause, Literal
from .truth import ObjectTruth, pack_bits

__all__ = ["idle_literals", "minimal_covers", "search_candidates", "spared_minimal_covers", "without_idle"]

_ALL = np.uint64(0xFFFFFFFFFFFFFFFF)


def _covering(bits: np.ndarray) -> np.ndarray:
    """(K, W) -> (K,) bool: every bit set."""
    if bits.shape[1] == 1:
        return bits[:, 0] == _ALL
    return np.all(bits == _ALL, axis=1)


def minimal_covers(
    truth: np.ndarray, max_length: int, progress: Callable[[int], None] | None = None
) -> list[tuple[int, ...]]:
    """Index sets of size ≤ max_length whose rows OR to all-true, minimal under inclusion.

    ``truth`` is (L, n) bool, one row per literal.  Results come level by level,
    each level in lexicographic order.
    """
    return [idx for idx, _ in _covers(truth, max_length, progress, None)]


def spared_minimal_covers(
    truth: np.ndarray, spare: np.ndarray, max_length: int
) -> list[tuple[tuple[int, ...], int]]:
    """Minimal covers of all objects, or of all but the objects of one spared scene, in one search.

    ``spare`` (n,) gives, for each object (column), the scene it belongs to
    when a set may leave that scene's objects uncovered, and -1 when it may
    not; objects of one scene are adjacent.  Returns ``(index set, scene)``:
    scene -1 for a set that covers every object and no proper subset of which
    does; scene s for a set that covers every object outside s, misses one in
    s, and no proper subset of which covers every object outside s.  That is,
    exactly the union over s of the minimal covers with scene s's objects
    removed, each with the scene it needs removed (-1 where none is).
    """
    return _covers(truth, max_length, None, spare)


def _codes(bits: np.ndarray, spare: np.ndarray | None) -> np.ndarray:
    """(K, W) OR bitsets -> (K,) int: -1 all covered; s ≥ 0 the uncovered ones all in spared scene s; else -2."""
    cov = _covering(bits)
    code = np.where(cov, -1, -2)
    if spare is None or cov.all():
        return code
    rows = np.flatnonzero(~cov)
    fail = ~bits[rows]                      # padding bits are set in ``bits``: never "uncovered"
    nz = fail != 0
    W = fail.shape[1]
    fw = nz.argmax(axis=1)
    lw = W - 1 - nz[:, ::-1].argmax(axis=1)
    r = np.arange(rows.size)
    a, b = fail[r, fw], fail[r, lw]
    low = np.bitwise_count((a & (~a + np.uint64(1))) - np.uint64(1)).astype(np.intp)   # lowest set bit
    for sh in (1, 2, 4, 8, 16, 32):
        b = b | (b >> np.uint64(sh))
    high = np.bitwise_count(b).astype(np.intp) - 1                                      # highest set bit
    first, last = spare[fw * 64 + low], spare[lw * 64 + high]
    ok = (first >= 0) & (first == last)    # objects of a scene are adjacent: first and last in s → all in s
    code[rows[ok]] = first[ok]
    return code


def _covers(
    truth: np.ndarray, max_length: int, progress: Callable[[int], None] | None, spare: np.ndarray | None
) -> list[tuple[tuple[int, ...], int]]:
    """The level-by-level search of :func:`minimal_covers`, each set with its code (:func:`_codes`).

    A set is minimal when no subset leaves uncovered only objects that it
    leaves uncovered itself; by monotonicity the subsets one smaller suffice,
    and each such subset is either found already or contains a found one.
    """
    L = truth.shape[0]
    if L == 0:
        return []
    bits = pack_bits(truth)
    code1 = _codes(bits, spare)
    out: list[tuple[tuple[int, ...], int]] = [((int(i),), int(code1[i])) for i in np.flatnonzero(code1 >= -1)]
    # Literals that cover alone, or are never true, are in no larger minimal set.
    usable = np.flatnonzero((code1 != -1) & truth.any(axis=1))
    if max_length < 2 or usable.size < 2:
        return out
    level = _Level(usable, bits[usable], code1[usable], spare)
    out.extend(level.pairs())
    if progress:
        progress(level.iu.size)
    if max_length >= 3:
        out.extend(level.deeper(max_length, progress))
    return _sorted_levels(out)


class _Level:
    """The search of :func:`_covers` from pairs on, over the ``usable`` literals (local indices 0..U-1) with
    their packed bits ``ub`` and single-literal codes ``uc``."""

    def __init__(self, usable: np.ndarray, ub: np.ndarray, uc: np.ndarray, spare: np.ndarray | None):
        self.usable, self.ub, self.uc, self.spare = usable, ub, uc, spare
        U = usable.size
        self.iu, self.ju = np.triu_indices(U, k=1)
        self.pair_bits = ub[self.iu] | ub[self.ju]
        self.pc = _codes(self.pair_bits, spare)
        self.code2 = np.full((U, U), -2, dtype=self.pc.dtype)
        self.code2[self.iu, self.ju] = self.pc
        self.code2[self.ju, self.iu] = self.pc
        self.found: dict[tuple[int, ...], int] = {}      # minimal sets of three and more, local indices

    def _global(self, loc: tuple[int, ...]) -> tuple[int, ...]:
        return tuple(int(self.usable[x]) for x in loc)

    def pairs(self) -> list[tuple[tuple[int, ...], int]]:
        """The minimal pairs: covering, or leaving uncovered less than either literal alone."""
        iu, ju, pc, uc = self.iu, self.ju, self.pc, self.uc
        pmin = (pc == -1) | ((pc >= 0) & (uc[iu] != pc) & (uc[ju] != pc))
        return [((int(self.usable[i]), int(self.usable[j])), int(c))
                for i, j, c in zip(iu[pmin], ju[pmin], pc[pmin], strict=True)]

    def deeper(self, max_length: int, progress: Callable[[int], None] | None) -> list[tuple[tuple[int, ...], int]]:
        """The minimal sets of three literals and more, one level at a time from the frontier of sets that do not
        cover every object (local indices (K, n) and OR bits (K, W))."""
        out: list[tuple[tuple[int, ...], int]] = []
        front = self.pc != -1
        sets = np.stack([self.iu[front], self.ju[front]], axis=1)
        sbits = self.pair_bits[front]
        U = self.usable.size
        for n in range(3, max_length + 1):
            new_sets, new_bits = [], []
            last = sets[:, -1] if sets.size else np.zeros(0, dtype=np.int64)
            # One extension literal k at a time keeps memory at K × W.
            for k in range(U):
                rows = np.flatnonzero(last < k)
                if rows.size == 0:
                    continue
                ext = sbits[rows] | self.ub[k]
                ec = _codes(ext, self.spare)
                out.extend(self._extended(n, sets, rows, k, ec))
                if n < max_length:
                    keep = rows[ec != -1]
                    if keep.size:
                        new_sets.append(np.concatenate([sets[keep], np.full((keep.size, 1), k, dtype=sets.dtype)],
                                                       axis=1))
                        new_bits.append(ext[ec != -1])
            if progress:
                progress(int(sets.shape[0]) * U)
            if n >= max_length or not new_sets:
                break
            # Sort the next frontier lexicographically so results stay in a stable order.
            sets, sbits = np.concatenate(new_sets), np.concatenate(new_bits)
            order = np.lexsort(sets.T[::-1])
            sets, sbits = sets[order], sbits[order]
        return out

    def _extended(self, n: int, sets: np.ndarray, rows: np.ndarray, k: int,
                  ec: np.ndarray) -> list[tuple[tuple[int, ...], int]]:
        """The minimal sets among the frontier's ``rows`` extended by literal ``k`` (their codes ``ec``)."""
        cand = ec >= -1
        if not cand.any():
            return []
        hit, hc = rows[cand], ec[cand]
        out: list[tuple[tuple[int, ...], int]] = []
        if n == 3:
            code2 = self.code2
            cab, cak, cbk = code2[sets[hit, 0], sets[hit, 1]], code2[sets[hit, 0], k], code2[sets[hit, 1], k]
            ok = (cak != -1) & (cbk != -1) & ((hc == -1) | ((cab != hc) & (cak != hc) & (cbk != hc)))
            for r, c in zip(hit[ok], hc[ok], strict=True):
                loc: tuple[int, ...] = (int(sets[r, 0]), int(sets[r, 1]), k)
                self.found[loc] = int(c)
                out.append((self._global(loc), int(c)))
            return out
        for r, c in zip(hit, hc, strict=True):
            loc = tuple(int(x) for x in sets[r]) + (k,)
            if not _has_covering_subset(loc, self.found, self.code2, int(c)):
                self.found[loc] = int(c)
                out.append((self._global(loc), int(c)))
        return out


def _has_covering_subset(cand: tuple[int, ...], found: dict[tuple[int, ...], int], code2: np.ndarray,
                         code: int) -> bool:
    """Whether a subset of ``cand`` leaves uncovered only what ``cand`` does (code -1, or ``code`` itself)."""
    for a, b in combinations(cand, 2):
        if code2[a, b] == -1 or code2[a, b] == code:
            return True
    for size in range(3, len(cand)):
        for sub in combinations(cand, size):
            c = found.get(sub)
            if c is not None and (c == -1 or c == code):
                return True
    return False


def _sorted_levels(sets: list[tuple[tuple[int, ...], int]]) -> list[tuple[tuple[int, ...], int]]:
    return sorted(sets, key=lambda s: (len(s[0]), s[0]))


# ------------------------------------------------------------------------------
# Clauses that mix related classes: checked scene by scene.


class _MixedChecker:
    """Scene-level coverage of clauses whose literals have several related classes."""

    def __init__(self, truth: ObjectTruth, literals: Sequence[Literal]):
        self.truth = truth
        self.S = truth.n_scenes
        self.vec = {l: truth.vector(l) for l in literals}
        self.scene_of = {c: truth.objects(c)[1] for c in {l.related for l in literals}}

    def group_scene_truth(self, lits: Sequence[Literal]) -> np.ndarray:
        """(S,) bool: every object of the group's class satisfies one of ``lits``."""
        v = self.vec[lits[0]]
        for l in lits[1:]:
            v = v | self.vec[l]
        failing = np.bincount(self.scene_of[lits[0].related][~v], minlength=self.S)
        return failing == 0

    def covers(self, lits: Sequence[Literal]) -> bool:
        groups: dict[str, list[Literal]] = {}
        for l in lits:
            groups.setdefault(l.related, []).append(l)
        ok = np.zeros(self.S, dtype=bool)
        for g in groups.values():
            ok |= self.group_scene_truth(g)
        return bool(ok.all())


def _mixed_candidates(
    truth: ObjectTruth,
    literals: Sequence[Literal],
    max_length: int,
    covering_single: set[Literal],
    covering_same: set[frozenset],
) -> list[Clause]:
    """Minimal covering clauses of 2..N literals that span ≥ 2 related classes."""
    if max_length < 2:
        return []
    lits = [l for l in literals if l not in covering_single]
    if len({l.related for l in lits}) < 2:
        return []
    chk = _MixedChecker(truth, lits)
    # Scene truth of single literals, as bitsets over scenes, for a fast pair test.
    st = {l: chk.group_scene_truth([l]) for l in lits}
    out: list[Clause] = []
    found: set[frozenset] = set(covering_same)
    for n in range(2, max_length + 1):
        for combo in combinations(lits, n):
            if len({l.related for l in combo}) < 2:
                continue
            if any(frozenset(sub) in found for k in range(2, n) for sub in combinations(combo, k)):
                continue
            if n == 2:
                if not (st[combo[0]] | st[combo[1]]).all():
                    continue
            elif not chk.covers(combo):
                continue
            # Minimal: no (n-1)-subset covers (for n = 2 the singles were excluded).
            if n > 2 and any(chk.covers(sub) for sub in combinations(combo, n - 1)):
                continue
            found.add(frozenset(combo))
            out.append(Clause(combo))
    return out


# ------------------------------------------------------------------------------


def search_candidates(
    truth: ObjectTruth,
    groups: dict[object, list[Literal]],
    max_length: int,
    *,
    mixes_related: bool,
    progress: Callable[[int], None] | None = None,
) -> list[Clause]:
    """Algorithm 1 over a template's literal groups: every minimal covering clause.

    ``groups`` maps a template group key to the literals that may share a
    clause.  Within a group, clauses of one related class are searched on
    per-object bitsets; with ``mixes_related``, clauses spanning several related
    classes are searched scene by scene.
    """
    out: list[Clause] = []
    for lits in groups.values():
        by_related: dict[str, list[Literal]] = {}
        for l in lits:
            by_related.setdefault(l.related, []).append(l)
        single: set[Literal] = set()
        same: set[frozenset] = set()
        for rl in by_related.values():
            m = truth.matrix(rl)
            for idx in minimal_covers(m, max_length, progress):
                c = [rl[i] for i in idx]
                if len(c) == 1:
                    single.add(c[0])
                same.add(frozenset(c))
                out.append(Clause(tuple(c)))
        if mixes_related and len(by_related) > 1:
            out.extend(_mixed_candidates(truth, lits, max_length, single, same))
    return out


def _vacuous(truth: ObjectTruth, lit: Literal) -> np.ndarray:
    """(n,) bool: the objects of ``lit``'s related class for which it holds only because no target is there.

    ``DR_d(a, B)`` and ``!EC_d(a, B)`` hold wherever ``a`` goes when its scene
    has no B other than ``a`` (:attr:`Literal.without_target`).
    """
    _, scene_of = truth.objects(lit.related)
    if not lit.without_target:
        return np.zeros(scene_of.size, dtype=bool)
    others = truth.per_scene_count(lit.target)[scene_of] - (1 if lit.target == lit.related else 0)
    return others <= 0


def idle_literals(c: Clause, truth: ObjectTruth) -> tuple[Literal, ...]:
    """The literals of a disjunction that keep no object as placed except where their target is absent.

    A literal is *used* when some object keeps it, keeps no other literal of
    the clause, and has a target in its scene: it then says where that object
    went.  An idle one covers the other literals' exceptions only on the
    inventories that lack its target (``DR_E(card, button)`` on screens
    without buttons): the clause then holds because of which scenes lack a
    class, not because of where anything was put.  Clauses of one literal, or
    whose literals have several related classes, have none.
    """
    groups = c.groups()
    if len(c) < 2 or len(groups) != 1:
        return ()
    vec = [truth.vector(l) for l in c.literals]
    out = []
    for i, lit in enumerate(c.literals):
        others = np.zeros_like(vec[i])
        for j, v in enumerate(vec):
            if j != i:
                others |= v
        if not (vec[i] & ~others & ~_vacuous(truth, lit)).any():
            out.append(lit)
    return tuple(out)


def without_idle(clauses: Sequence[Clause], truth: ObjectTruth) -> list[Clause]:
    """The clauses with no idle literal (:func:`idle_literals`), in order."""
    return [c for c in clauses if not idle_literals(c, truth)]
