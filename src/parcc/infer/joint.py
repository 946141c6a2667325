"""Scene-level evidence for a rule between movable classes: the whole scene drawn anew from q₀.

The search reads a clause's evidence one object at a time, with every other
object where the person put it (a pseudo-likelihood, :mod:`parcc.infer.search`).
For a clause whose target is a movable class that reading counts one thing
many times: every related object of a scene reads the same configuration of
its targets, and a coincidence of where the targets happen to lie is news for
each of them.  The model itself says a demonstration is one draw of the whole
arrangement from q₀ restricted to φ, so the size principle is a statement
about scenes (the issue's "per scene rather than per object where objects are
not independent"):

    log P(d | φ ∧ c) / P(d | φ) = −log P(c | φ),  P under q₀ restricted to φ, on d's inventory,

for a demonstration ``d`` that keeps ``c``.  :class:`SceneDraws` estimates
``P(c | φ)`` per demonstration from whole arrangements of its inventory: the
movable objects put down one at a time in a random order, each on its q₀
places (ρ included, and the kin habit ρ_k: that share of its mass on the
places touching its own class already down in that draw) restricted to the
accepted rules about its class and the fixed objects alone, and off the
objects already down (q₀'s arrangements do not overlap; a draw that leaves
some object no place is left out).  The
accepted rules among the clause's classes that name a movable class condition
by rejection:

    P(c | φ) ≈ (k(c ∧ φ) + ½) / (k(φ) + 1)

(the ½ keeps a count of none finite: the evidence of one demonstration is at
most log(2 (k(φ) + 1))).  Where fewer than :data:`ENOUGH` draws keep φ, the
demonstration's draws are made again, four times as many, up to :data:`MOST`.
An object that breaks ``c`` must have been misplaced: it counts log η, and the
chance is that of the others keeping ``c`` (each object is misplaced
independently, as in :mod:`parcc.infer.model`).  Which accepted rules condition
is the search's choice (:func:`parcc.infer.search.given_for`), so that nothing is
explained away by a class a new inventory may lack.

:func:`judge` reads the demonstrations one at a time and stops as soon as
every clause's verdict is settled: the evidence still to come from a
demonstration is at least the log η of its breaking objects (a keeping
demonstration adds a positive amount) and at most log(2 (M + 1)) more (M the most draws, :data:`MOST`), so
once the sum so far is past the prior's cost whatever the rest may say, the
rest is not drawn (the verdict is the one that reading them all would give,
with the same draws).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..logic.ast import Clause
from ..logic.vector import SceneBatch
from .positions import Layout

__all__ = ["ENOUGH", "MOST", "SAMPLES", "SceneDraws", "Verdict", "judge"]

#: Arrangements drawn per demonstration.  256 and 128 gave identical development results; 64 changed two
#: of 98 rows (every mean within 0.005) and keeps bench_infer's 40-demonstration case within the 10x speed
#: target (docs/inference.md, "Session 12").
SAMPLES = 64
#: The fewest draws keeping φ from which a demonstration's chance is estimated: with fewer (the rules among
#: the clause's classes leave the draws little room), the scene-level reading is not made.
ENOUGH = 16
#: The most arrangements drawn for one demonstration: where fewer than :data:`ENOUGH` of :data:`SAMPLES` keep φ,
#: its draws are made again four times as many, up to this many (rules that leave the draws little room are
#: read from more of them, not left unread).
MOST = 256
#: Places drawn for an object, one after another while the last overlaps an object already down, before
#: the whole conditional is computed (a bound on time, not on what is drawn: both draw from the same).
TRIES = 8
#: Draws that share one order of putting the objects down (the orders are drawn per block).
BLOCK = 32


@dataclass(frozen=True)
class Verdict:
    """A clause's scene-level judgement: ``kept`` (it pays its prior, whatever the demonstrations not read
    say), dropped, or ``None`` when the draws could not say (fewer than :data:`ENOUGH` kept φ)."""

    clause: Clause
    kept: bool | None
    log_ratio: float          # the evidence of the demonstrations read (nats)
    read: int                 # demonstrations read (with an object of the clause's related class)
    smallest: int             # the fewest draws that kept φ in a demonstration read


class SceneDraws:
    """Whole arrangements of each demonstration's inventory drawn from q₀ restricted to ``rules`` (the
    accepted rules about fixed objects alone), made once per demonstration when first asked for."""

    def __init__(self, layouts: Sequence[Layout], rules: Sequence[Clause], samples: int = SAMPLES,
                 seed: int = 0, most: int | None = None):
        self.layouts = layouts
        self.rules = list(rules)
        self.samples = samples
        self.most = max(MOST if most is None else most, samples)
        self.seed = seed
        self._made: dict[tuple[int, int], tuple[SceneBatch, np.ndarray] | None] = {}

    def batch(self, d: int, size: int | None = None) -> tuple[SceneBatch, np.ndarray] | None:
        """Demonstration ``d`` as placed (row 0), then ``size`` draws (:attr:`samples`); and which rows are
        draws in which every object found a place.  None when it has no movable object."""
        key = (d, size or self.samples)
        if key not in self._made:
            self._made[key] = self._draw(*key)
        return self._made[key]

    def chances(self, c: Clause, moving: Sequence[Clause], d: int) -> tuple[int, int, int] | None:
        """(draws keeping ``moving`` in which every object that keeps ``c`` as placed keeps it too, draws
        keeping ``moving``, objects that break ``c`` as placed) in demonstration ``d``; None where it has no
        object of ``c``'s related class.  Where fewer than :data:`ENOUGH` draws keep ``moving``, they are
        made again four times as many, up to :attr:`most`."""
        if c.literals[0].related not in self.layouts[d].by_class:
            return None
        size = self.samples
        while True:
            made = self.batch(d, size)
            if made is None:
                return None
            batch, whole = made
            phi = whole.copy()
            for r in moving:
                phi &= batch.clause(r)
            if phi.sum() >= ENOUGH or size >= self.most:
                break
            size = min(4 * size, self.most)
        keeps = batch.clause_objects(c)[c.literals[0].related]          # (1 + draws, objects)
        kept = keeps[0]
        return int((phi & np.all(keeps[:, kept], axis=1)).sum()), int(phi.sum()), int((~kept).sum())

    def _draw(self, d: int, m: int) -> tuple[SceneBatch, np.ndarray] | None:
        lay = self.layouts[d]
        ids = list(lay.movable)
        if not ids:
            return None
        # each size its own stream; the first size keeps the stream it always had (the same draws as before)
        rng = np.random.default_rng([self.seed, d] if m == self.samples else [self.seed, d, m])
        placed = lay.boxes
        edges = np.repeat(np.stack(placed)[:, None, :], m + 1, axis=1)       # (4, 1 + draws, objects)
        whole = np.ones(m + 1, dtype=bool)
        whole[0] = False                                                      # row 0: as placed
        weights = {i: _restricted(lay, i, self.rules) for i in ids}
        cdfs = {i: np.cumsum(w) for i, w in weights.items()}
        for start in range(1, m + 1, BLOCK):
            rows = np.arange(start, min(start + BLOCK, m + 1))
            down: list[int] = []
            for j in rng.permutation(len(ids)):
                i = ids[j]
                kin = [k for k in down if lay.cls[k] == lay.cls[i]]
                if lay.habit_kin > 0 and kin:
                    # q₀'s kin habit: its weights differ from draw to draw, as the kin already down do
                    w = _with_kin(lay, i, weights[i], edges[:, rows][:, :, kin])
                    pick, stuck = _put_down(lay, i, w, np.cumsum(w, axis=1), edges[:, rows][:, :, down], rng)
                else:
                    pick, stuck = _put_down(lay, i, weights[i], cdfs[i], edges[:, rows][:, :, down], rng)
                whole[rows[stuck]] = False
                p = lay.places(i)
                edges[:, rows, i] = p.xmin[pick], p.ymin[pick], p.xmax[pick], p.ymax[pick]
                down.append(i)
        return SceneBatch.arranged(lay.scene, edges), whole


def _put_down(lay: Layout, i: int, w: np.ndarray, cdf: np.ndarray, down: np.ndarray,
              rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """For each draw (rows of ``down``: (4, B, k) edges of the objects already down), a place of object ``i``
    off them, drawn by ``w`` (``cdf``: its running sum; (B, G) both for weights that differ from draw to
    draw); and which draws had none (those get a place by ``w`` alone).

    By rejection (a place drawn by ``w`` again while it overlaps an object
    down, :data:`TRIES` times), then for the draws left by the whole
    conditional (:func:`_free`).
    """
    p, t = lay.places(i), lay.t
    x0, y0, x1, y1 = down
    last = w.shape[-1] - 1

    def draw(rows: np.ndarray) -> np.ndarray:
        if cdf.ndim == 1:
            return np.minimum(np.searchsorted(cdf, rng.random(rows.size) * cdf[-1], side="right"), last)
        u = rng.random(rows.size) * cdf[rows, -1]
        return np.minimum((cdf[rows] <= u[:, None]).sum(axis=1), last)    # a row's own running sum

    todo = np.arange(x0.shape[0])
    pick = draw(todo)
    for _ in range(TRIES):
        q = pick[todo]
        bad = ((np.minimum(p.xmax[q][:, None], x1[todo]) - np.maximum(p.xmin[q][:, None], x0[todo]) > t)
               & (np.minimum(p.ymax[q][:, None], y1[todo]) - np.maximum(p.ymin[q][:, None], y0[todo]) > t)).any(axis=1)
        todo = todo[bad]
        if not todo.size:
            return pick, np.zeros(pick.size, dtype=bool)
        pick[todo] = draw(todo)
    stuck = np.zeros(pick.size, dtype=bool)
    pick[todo], stuck[todo] = _free(lay, i, w if w.ndim == 1 else w[todo], down[:, todo], rng)
    return pick, stuck


def _free(lay: Layout, i: int, w: np.ndarray, down: np.ndarray,
          rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_put_down` by the whole conditional: every place of object ``i`` tested against the objects
    down in each draw (``w``: (G,) weights, or (B, G) one row per draw).  A grid place is a pair of an x and
    a y entry (:meth:`Layout.axes`) and overlaps an object where both its extents do: the pairs that overlap
    some object are a matrix product of the two axes' tests over the objects down."""
    o, t = lay.scene.objects[i], lay.t
    xlo, xhi, ylo, yhi, _ = lay.axes(o.width, o.height)
    kx, ky = lay.pairs(o.width, o.height)
    x0, y0, x1, y1 = down                                                  # (B, k) each

    def over(lo: np.ndarray, hi: np.ndarray, a0: np.ndarray, a1: np.ndarray) -> np.ndarray:
        return (np.minimum(hi[None, None, :], a1[:, :, None]) - np.maximum(lo[None, None, :], a0[:, :, None])
                > t).astype(np.float32)                                   # (B, k, entries)

    grid = np.matmul(over(xlo, xhi, x0, x1).transpose(0, 2, 1), over(ylo, yhi, y0, y1)) > 0   # (B, X, Y)
    own = lay.places(i).take(slice(0, 1))
    own_clash = ((np.minimum(own.xmax, x1) - np.maximum(own.xmin, x0) > t)
                 & (np.minimum(own.ymax, y1) - np.maximum(own.ymin, y0) > t)).any(axis=1)
    clash = np.concatenate([own_clash[:, None], grid[:, kx, ky]], axis=1)  # (B, G)
    rows = np.broadcast_to(w, clash.shape)                                 # w: (G,), or (B, G) a row per draw
    probs = np.where(clash, 0.0, rows)
    stuck = probs.sum(axis=1) <= 0
    probs[stuck] = rows[stuck]
    cum = np.cumsum(probs, axis=1)
    u = rng.random(x0.shape[0]) * cum[:, -1]
    pick = np.minimum((cum < u[:, None]).sum(axis=1), clash.shape[1] - 1)
    return pick, stuck


def _with_kin(lay: Layout, i: int, w: np.ndarray, kin: np.ndarray) -> np.ndarray:
    """(B, G) q₀'s weights of object ``i``'s places in each draw, restricted as ``w`` (the restricted weights
    of :func:`_restricted`) is: ρ_k of q₀'s mass on the places touching its kin already down in that draw
    (``kin``: (4, B, k) their edges), the rest as ``w`` (where none is touched, ``w`` itself)."""
    near = _touching_kin(lay, i, kin)
    allowed = w > 0
    n = near.sum(axis=1)
    rho = lay.habit_kin
    # q₀ = (1-ρ_k)·q + ρ_k·kin restricted to the allowed places: q's share of them, then kin's, in each draw
    out = (1.0 - rho) * lay.weights(i)[allowed].sum() * w[None, :] + rho * (near & allowed) / np.maximum(n, 1)[:, None]
    out[n == 0] = w
    total = out.sum(axis=1, keepdims=True)
    return np.where(total > 0, out / np.where(total > 0, total, 1.0), w[None, :])


def _touching_kin(lay: Layout, i: int, kin: np.ndarray) -> np.ndarray:
    """(B, G) whether object ``i`` at each of its places touches one of the boxes of each draw (``kin``:
    (4, B, k) edges), EC on any side: :meth:`Layout.touching`'s tests, made on the places' two axes as
    :func:`_free` makes its overlaps (an EC side is an overlap on one axis and faces that meet on the other)."""
    o, t = lay.scene.objects[i], lay.t
    xlo, xhi, ylo, yhi, _ = lay.axes(o.width, o.height)
    kx, ky = lay.pairs(o.width, o.height)
    x0, y0, x1, y1 = (v[:, :, None] for v in kin)                           # (B, k, 1) each

    def over(lo: np.ndarray, hi: np.ndarray, a0: np.ndarray, a1: np.ndarray) -> np.ndarray:
        return np.minimum(hi, a1) - np.maximum(lo, a0) > t

    def faces(lo: np.ndarray, hi: np.ndarray, a0: np.ndarray, a1: np.ndarray) -> np.ndarray:
        return (np.abs(lo - a1) <= t) | (np.abs(hi - a0) <= t)

    ox, fx = (f(xlo, xhi, x0, x1).astype(np.float32) for f in (over, faces))  # (B, k, X entries)
    oy, fy = (f(ylo, yhi, y0, y1).astype(np.float32) for f in (over, faces))  # (B, k, Y entries)
    grid = (np.matmul(ox.transpose(0, 2, 1), fy) + np.matmul(fx.transpose(0, 2, 1), oy)) > 0   # (B, X, Y)
    p = lay.places(i)
    a = [np.asarray(v)[0] for v in (p.xmin, p.xmax, p.ymin, p.ymax)]
    own = ((over(a[0], a[1], x0, x1) & faces(a[2], a[3], y0, y1))
           | (faces(a[0], a[1], x0, x1) & over(a[2], a[3], y0, y1))).any(axis=(1, 2))
    return np.concatenate([own[:, None], grid[:, kx, ky]], axis=1)


def _restricted(lay: Layout, i: int, rules: Sequence[Clause]) -> np.ndarray:
    """q₀'s weights of object ``i``'s places, restricted to those of ``rules`` about its class (normalised)."""
    w = lay.weights(i).copy()
    for r in rules:
        if r.literals[0].related == lay.cls[i]:
            w *= lay.clause_own(r, i)
    total = w.sum()
    return lay.weights(i) if total <= 0 else w / total


def judge(checks: Sequence[tuple[Clause, Sequence[Clause], float]], draws: SceneDraws,
          noise: float) -> list[Verdict]:
    """The scene-level verdict on each (clause, the accepted rules naming a movable class it is judged given,
    its prior cost) of ``checks`` (module docstring): demonstrations are read in order, and only while some
    verdict is open."""
    n = len(checks)
    total, read, smallest = np.zeros(n), np.zeros(n, dtype=int), np.full(n, draws.most)
    verdict: list[bool | None] = [None] * n
    open_ = set(range(n))
    # what the demonstrations not read yet may still add: their breaking objects' log η at least, and at
    # most log(2 (M + 1)) more each
    # (and how many of them have the clause's related class)
    floor = np.zeros((n, len(draws.layouts) + 1))
    later = np.zeros((n, len(draws.layouts) + 1), dtype=int)
    placed = SceneBatch([lay.scene for lay in draws.layouts])             # the demonstrations as placed
    for j, (c, _, _) in enumerate(checks):
        rel = c.literals[0].related
        valid = placed.block(rel).valid
        broken = (~placed.clause_objects(c)[rel] & valid).sum(axis=1)    # per demonstration
        floor[j, :-1] = np.cumsum(broken[::-1])[::-1] * math.log(noise)
        present = np.asarray(valid.any(axis=1), dtype=int)                 # the class is in the demonstration
        later[j, :-1] = np.cumsum(present[::-1])[::-1]
    room = math.log(2 * (draws.most + 1))
    for d in range(len(draws.layouts)):
        for j in sorted(open_):
            c, moving, cost = checks[j]
            counts = draws.chances(c, moving, d)
            if counts is not None:
                k, m, broken = counts
                read[j] += 1
                smallest[j] = min(smallest[j], m)
                if m < ENOUGH:
                    open_.discard(j)            # the draws cannot say: no verdict
                    continue
                total[j] += broken * math.log(noise) - math.log((k + 0.5) / (m + 1))
            if total[j] + floor[j, d + 1] > cost:
                verdict[j] = True
            elif total[j] + floor[j, d + 1] + later[j, d + 1] * room <= cost:
                verdict[j] = False
            if verdict[j] is not None:
                open_.discard(j)
        if not open_:
            break
    return [Verdict(c, verdict[j], float(total[j]), int(read[j]), int(smallest[j]))
            for j, (c, _, _) in enumerate(checks)]
