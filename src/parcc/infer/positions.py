"""Where each object of a demonstration could have been put: the support of the base distribution q₀.

The Bayesian method (:mod:`parcc.infer.bayes`) asks, for one object of a
demonstration with every other object where the person put it, how many of
the places the object could have taken satisfy a rule.  q₀'s places for an
object are a grid over the space (step :attr:`Layout.step`: the data's own
resolution, or twice the tolerance when that is coarser, at most ``cells``
positions per axis), never overlapping a fixed object; q₀ gives every place
the same probability, or, with a contact habit ρ (:func:`estimate_habit`),
puts ρ of its mass evenly on the places where the object touches another.
The object's own position is always one of its places, so a demonstration
never has probability zero.

:class:`Layout` holds one demonstration as arrays: its grids, q₀'s weights
and contacts, and, for object ``i`` moved to each of its places at once, the
per-object reading of a literal (SPEC.md §3) for ``i`` itself and for the
objects that have ``i`` as a target (:meth:`Layout.own`,
:meth:`Layout.others_hold`).  The search reads those for every object of a
class at once (:class:`parcc.infer.places.ClassPlaces`); the per-object
readings here are the plain path that the tests hold it to.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction

import numpy as np

from ..geometry import PARCC_VECTOR, Boxes
from ..logic.ast import Clause, Literal
from ..plan.grid import as_fraction, gcd_of
from ..scene import Scene

__all__ = ["Layout", "axis_test", "estimate_habit", "grid_step"]


def grid_step(scenes: list[Scene], cells: int) -> float:
    """q₀'s grid step: the data's resolution or twice the tolerance, whichever is coarser, within ``cells``.

    The resolution is the greatest common divisor of the edges and extents
    as rationals (each distinct value once: the divisor does not depend on
    order or repetition), none when some value is not one.
    """
    values: list[Fraction] = []
    exact = True
    for v in {v for s in scenes for o in s.objects for v in (o.xmin, o.ymin, o.width, o.height)}:
        f = as_fraction(v)
        if f is None:
            exact = False
            break
        values.append(f)
    span = max(max(s.space.width, s.space.height) for s in scenes)
    r = float(gcd_of(values) or Fraction(1)) if exact else 0.0
    tol = max(s.tolerance for s in scenes)
    return max(r, 2 * tol, span / cells)


def _dr_all(direction: str, p: Boxes, tb: Boxes, t: float) -> np.ndarray:
    """(len(p),) ``DR_direction(a, b)`` for every target ``b`` in ``tb``, for ``a`` at each of the places ``p``.

    The same comparisons as :data:`parcc.geometry.PARCC_VECTOR`'s, made once
    against the extreme target: ``a.ymin >= b.ymax - t`` for all ``b`` is
    ``a.ymin >= max(b.ymax) - t``.
    """
    if direction == "N":
        return p.ymin >= tb.ymax.max() - t
    if direction == "S":
        return p.ymax <= tb.ymin.min() + t
    if direction == "E":
        return p.xmin >= tb.xmax.max() - t
    return p.xmax <= tb.xmin.min() + t


def axis_test(kind: str, direction: str, axis: str, a_lo: np.ndarray, a_hi: np.ndarray, b_lo: np.ndarray,
              b_hi: np.ndarray, t: np.ndarray | float) -> np.ndarray | None:
    """The part on one axis of ``kind_direction(a, b)``, from the boxes' extents along it (arrays broadcast).

    :data:`parcc.geometry.PARCC_VECTOR`'s comparisons, split: along the
    direction's axis (y for N and S, x for E and W) the face test, across it
    the overlap for EC and nothing (None) for DR.  The relation is the AND of
    the two parts.
    """
    along = "y" if direction in "NS" else "x"
    if axis != along:
        return None if kind == "DR" else (np.minimum(a_hi, b_hi) - np.maximum(a_lo, b_lo)) > t
    if kind == "DR":
        return a_lo >= b_hi - t if direction in "NE" else a_hi <= b_lo + t
    return np.abs(a_lo - b_hi) <= t if direction in "NE" else np.abs(a_hi - b_lo) <= t


class Layout:
    """One demonstration, with the places q₀ gives each movable object."""

    def __init__(self, scene: Scene, step: float, cells: int = 48):
        self.scene = scene
        objs = scene.objects
        self.n = len(objs)
        self.t = scene.tolerance
        self.boxes = Boxes.of(objs)
        self.cls = [o.cls for o in objs]
        groups: dict[str, list[int]] = {}
        for i, c in enumerate(self.cls):
            groups.setdefault(c, []).append(i)
        self.by_class: dict[str, np.ndarray] = {c: np.array(v, dtype=np.intp) for c, v in groups.items()}
        self.movable = [i for i, o in enumerate(objs) if not o.fixed]
        self._fixed = np.array([o.fixed for o in objs], dtype=bool)
        self._places: dict[int, Boxes] = {}
        self._pairs: dict[tuple[str, str, str, str], np.ndarray] = {}
        self._all: dict[tuple[str, str], np.ndarray] = {}
        self._own: dict[tuple[Literal, int], np.ndarray] = {}
        self._as_placed: dict[Literal, np.ndarray] = {}
        self._contact: dict[int, np.ndarray] = {}
        self._contact_fixed: dict[int, np.ndarray] = {}
        self._weights: dict[tuple[int, bool], np.ndarray] = {}
        self._grids: dict[tuple[float, float], Boxes] = {}
        self._axes: dict[tuple[float, float], tuple[np.ndarray, ...]] = {}
        self._grid_pairs: dict[tuple[float, float], tuple[np.ndarray, np.ndarray]] = {}
        self._touch: dict[tuple[float, float], np.ndarray] = {}
        self._touch_ax: dict[tuple[float, float], tuple[np.ndarray, ...]] = {}
        self._lines: dict[tuple[str, float], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
        self._line_floats: dict[tuple[str, float, bool], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._size_contacts: dict[tuple[float, float, bool], tuple[np.ndarray, np.ndarray]] = {}
        self._touch_placed: np.ndarray | None = None
        self._touch_counts: dict[tuple, np.ndarray] = {}
        self.step = step
        self.cells = cells    # the most face-aligned centres an axis gets (beyond them, the grid alone)
        self.habit = 0.0      # ρ: q₀'s share of mass on places touching something (set by the caller)
        self.habit_fixed = 0.0  # the same for places touching a fixed object (rules about fixed objects alone)
        self.habit_kin = 0.0    # ρ_k: the share of a whole-scene draw's mass on places touching its kin already down

    # -- places -------------------------------------------------------------------

    def grid(self, width: float, height: float) -> Boxes:
        """(G-1,) the grid places of a ``width`` x ``height`` object, off the fixed objects (shared by its size).

        Not off the other movable objects: under q₀ a whole arrangement is
        drawn at once, and one object's place in it is close to uniform over
        the free table however packed the scene; held where the person put
        them, the others would leave an object of a packed page or box no
        room, and its rules no evidence (docs/inference.md).
        """
        key = (width, height)
        hit = self._grids.get(key)
        if hit is not None:
            return hit
        # the grid's two axes (the same floats as the places' edges) and which of their pairs are places
        (xlo, xhi, over_x, _), (ylo, yhi, over_y, _) = self._line("x", width), self._line("y", height)
        blocked = np.zeros((xlo.size, ylo.size), dtype=bool)
        fixed = self._fixed
        if fixed.any():
            # a place overlaps a fixed object where its x extent and its y extent both do: per axis, then paired
            blocked = over_x[:, fixed] @ over_y[:, fixed].T
        keep = np.flatnonzero(~blocked.ravel())
        kx, ky = np.divmod(keep, ylo.size)
        b = Boxes(xlo[kx], ylo[ky], xhi[kx], yhi[ky])
        self._axes[key] = (xlo, xhi, ylo, yhi, keep)
        self._grid_pairs[key] = (kx, ky)
        self._grids[key] = b
        return b

    def _line(self, name: str, extent: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One axis of the grids of objects ``extent`` long along ``name`` ("x" or "y"), shared by the sizes of
        that extent (kept): the places' low and high edges along it, and (entries, n) against each object the
        overlap by more than the tolerance and a face within it (:func:`axis_test`; one side's, both faces)."""
        key = (name, extent)
        hit = self._lines.get(key)
        if hit is None:
            sp, bx, t = self.scene.space, self.boxes, self.t
            start, stop = (sp.xmin, sp.xmax) if name == "x" else (sp.ymin, sp.ymax)
            b_lo, b_hi = (bx.xmin, bx.xmax) if name == "x" else (bx.ymin, bx.ymax)
            c = _with_faces(_axis(start, stop, extent, self.step), b_lo, b_hi, extent, start, stop, self.cells)
            zero, ext = np.zeros(c.size), np.full(c.size, extent)
            edges = Boxes.from_centres(c, zero, ext, zero) if name == "x" else Boxes.from_centres(zero, c, zero, ext)
            lo, hi = (edges.xmin, edges.xmax) if name == "x" else (edges.ymin, edges.ymax)
            # EC_N's test across its direction is on x, EC_E's on y; the faces along the axis are E and W on x
            over, one, other = (axis_test("EC", d, name, lo[:, None], hi[:, None], b_lo, b_hi, t)
                                for d in ("NEW" if name == "x" else "ENS"))
            assert over is not None and one is not None and other is not None     # EC tests both axes
            hit = self._lines[key] = (lo, hi, over, one | other)
        return hit

    def axes(self, width: float, height: float) -> tuple[np.ndarray, ...]:
        """The grid's two axes for a ``width`` x ``height`` object: (x lows, x highs, y lows, y highs, keep).

        The edges are the same floats as the places'; ``keep`` (G-1,) is each
        grid place's index ``ix * len(y lows) + iy`` among the axes' pairs.
        """
        self.grid(width, height)
        return self._axes[(width, height)]

    def pairs(self, width: float, height: float) -> tuple[np.ndarray, np.ndarray]:
        """(G-1,) each grid place's x and y positions on :meth:`axes` (``divmod(keep, len(y lows))``)."""
        self.grid(width, height)
        return self._grid_pairs[(width, height)]

    def read_grid(self, lit: Literal, width: float, height: float, b: np.ndarray) -> np.ndarray:
        """(G-1,) :meth:`_read` of ``lit`` at the grid places of a ``width`` x ``height`` object.

        The places are the pairs of an x and a y position, and each PARCC
        relation is a test on x alone and a test on y alone, so the reading is
        made on the two axes and combined: ∀b for DR (one test against the
        extreme target), ∃b for EC (a boolean product of the per-axis tests
        over the targets).  The same comparisons of the same floats as
        :data:`parcc.geometry.PARCC_VECTOR` on the places.
        """
        xlo, xhi, ylo, yhi, keep = self.axes(width, height)
        d, t = lit.direction, self.t
        if b.size == 0:
            v = np.full(keep.size, lit.kind == "DR")
        elif lit.kind == "DR":
            # the x edges along the x axis, the y edges along the y one: _dr_all reads one pair of them
            on = _dr_all(d, Boxes(xlo, ylo, xhi, yhi), self.boxes.take(b), t)
            on2 = on[None, :] if d in "NS" else on[:, None]
            v = np.broadcast_to(on2, (xlo.size, ylo.size)).ravel()[keep]
        else:
            tb = self.boxes.take(b)
            over_x = (np.minimum(xhi[:, None], tb.xmax[None, :]) - np.maximum(xlo[:, None], tb.xmin[None, :])) > t
            over_y = (np.minimum(yhi[:, None], tb.ymax[None, :]) - np.maximum(ylo[:, None], tb.ymin[None, :])) > t
            if d == "N":
                xs_ok, ys_ok = over_x, np.abs(ylo[:, None] - tb.ymax[None, :]) <= t
            elif d == "S":
                xs_ok, ys_ok = over_x, np.abs(yhi[:, None] - tb.ymin[None, :]) <= t
            elif d == "E":
                xs_ok, ys_ok = np.abs(xlo[:, None] - tb.xmax[None, :]) <= t, over_y
            else:
                xs_ok, ys_ok = np.abs(xhi[:, None] - tb.xmin[None, :]) <= t, over_y
            v = (xs_ok @ ys_ok.T).ravel()[keep]       # (x, y): some target passes both tests
        return ~v if lit.negated else v

    def places(self, i: int) -> Boxes:
        """(G,) the boxes of object ``i`` at each of its places; index 0 is where it was put, then :meth:`grid`."""
        hit = self._places.get(i)
        if hit is None:
            o = self.scene.objects[i]
            g = self.grid(o.width, o.height)
            own = self.boxes.take(slice(i, i + 1))
            hit = self._places[i] = Boxes(*(np.concatenate([a, b]) for a, b in zip(own, g, strict=True)))
        return hit

    def count(self, i: int) -> int:
        """How many places object ``i`` has under q₀ (where it was put, and its size's grid)."""
        o = self.scene.objects[i]
        return 1 + int(self.grid(o.width, o.height).xmin.shape[0])

    def contact(self, i: int) -> np.ndarray:
        """(G,) whether object ``i`` at each of its places touches another object (EC, any side)."""
        hit = self._contact.get(i)
        if hit is None:
            hit = self._contact[i] = self._touches(i, fixed_only=False)
        return hit

    def contact_fixed(self, i: int) -> np.ndarray:
        """(G,) whether object ``i`` at each of its places touches a fixed object (EC, any side)."""
        hit = self._contact_fixed.get(i)
        if hit is None:
            hit = self._contact_fixed[i] = self._touches(i, fixed_only=True)
        return hit

    def _touches(self, i: int, fixed_only: bool) -> np.ndarray:
        """(G,) object ``i`` at each of its places touches another object (``fixed_only``: a fixed one).

        At the grid places: how many of those objects each place touches
        (counted once per object size), less ``i`` itself where it is one of
        them and touched.
        """
        o = self.scene.objects[i]
        touch = self._touch_grid(o.width, o.height)
        key = (o.width, o.height, fixed_only)
        counts = self._touch_counts.get(key)
        if counts is None:
            counts = self._touch_counts[key] = (touch[:, self._fixed] if fixed_only else touch).sum(axis=1)
        rest = counts - touch[:, i] > 0 if self._fixed[i] or not fixed_only else counts > 0
        placed = self._placed_touch()[i]
        first = placed[self._fixed].any() if fixed_only else placed.any()
        return np.concatenate([[first], rest])

    def contacts(self, ids: np.ndarray, fixed_only: bool = False) -> np.ndarray:
        """(len(ids), G) :meth:`contact` (``fixed_only``: :meth:`contact_fixed`) of the objects ``ids`` at once,
        all of one size.

        The same tests as :meth:`_touches`, without its (places, objects)
        table: the count of objects each grid place touches is made on the
        axes (:meth:`_touch_counts_on_axes`), and the table's columns only for
        ``ids``.
        """
        o = self.scene.objects[int(ids[0])]
        key = (o.width, o.height, fixed_only)
        hit = self._size_contacts.get(key)
        if hit is None:
            # every object of the size at once, read once whichever of them is asked for
            same = np.array([i for i, b in enumerate(self.scene.objects) if (b.width, b.height) == key[:2]],
                            dtype=np.intp)
            # both kinds at once: q₀'s habit and the fixed-contact habit each ask for every movable object's
            for only, rows in zip((False, True), self._contacts_of(same, o.width, o.height), strict=True):
                self._size_contacts[(o.width, o.height, only)] = (same, rows)
            hit = self._size_contacts[key]
        same, rows = hit
        return np.take(rows, np.searchsorted(same, ids), axis=0)      # rows: take is the quicker

    def _contacts_of(self, ids: np.ndarray, width: float, height: float) -> tuple[np.ndarray, np.ndarray]:
        """(len(ids), G) :meth:`contacts` of objects ``ids`` of a ``width`` x ``height`` size, read: touching any
        object, and touching a fixed one (one table of where each of ``ids`` is touched serves both)."""
        over_x, face_x, over_y, face_y, gx, gy = self._touch_axes(width, height)
        placed = self._placed_touch()[ids]
        out = []
        for fixed_only in (False, True):
            counts = self._touch_counts_on_axes(width, height, fixed_only)
            first = (placed[:, self._fixed] if fixed_only else placed).any(axis=1)
            counted = np.flatnonzero(self._fixed[ids] | (not fixed_only))   # each is among the objects counted
            # a place touches another than i where the count, less i itself if counted and touched, stays above
            # zero: where the count is one, that is where i is not the one touched (whole numbers: exact)
            rows = np.empty((ids.size, counts.size + 1), dtype=bool)
            rows[:, 0], rows[:, 1:] = first, counts > 0
            one = np.flatnonzero(counts == 1)
            if one.size and counted.size:
                a, b, me = gx[one], gy[one], ids[counted]
                # the tables' columns of the objects counted first (few), then their entries at the places
                ox, fx, oy, fy = (v[:, me].T for v in (over_x, face_x, over_y, face_y))
                mine = ((np.take(ox, a, axis=1) & np.take(fy, b, axis=1))
                        | (np.take(fx, a, axis=1) & np.take(oy, b, axis=1)))              # (counted, places)
                if counted.size == ids.size:
                    rows[:, one + 1] = ~mine
                else:
                    rows[counted[:, None], one[None, :] + 1] = ~mine
            out.append(rows)
        return out[0], out[1]

    def sizes(self, ids: Sequence[int] | np.ndarray) -> list[np.ndarray]:
        """Positions in ``ids`` (objects of this demonstration) grouped by their objects' size, sizes in order of
        first appearance, positions ascending."""
        groups: dict[tuple[float, float], list[int]] = {}
        for k, i in enumerate(ids):
            o = self.scene.objects[i]
            groups.setdefault((o.width, o.height), []).append(k)
        return [np.array(v, dtype=np.intp) for v in groups.values()]

    def _touch_counts_on_axes(self, width: float, height: float, fixed_only: bool) -> np.ndarray:
        """(G-1,) how many objects (``fixed_only``: fixed ones) a ``width`` x ``height`` object at each grid place
        touches, summed on the axes (kept).

        Touching b is ``over_x ∧ face_y ∨ face_x ∧ over_y`` at the place's pair
        of entries, so the count over b is ``over_x·face_yᵀ + face_x·over_yᵀ
        - (over_x ∧ face_x)·(face_y ∧ over_y)ᵀ``: products of 0/1 tables,
        whole numbers far below 2⁵³ (exact).
        """
        key = (width, height, fixed_only, "axes")
        hit = self._touch_counts.get(key)
        if hit is None:
            (ox, fx, oxfx), (oy, fy, oyfy) = self._line_tables("x", width, fixed_only), \
                self._line_tables("y", height, fixed_only)
            counts = ox @ fy.T + fx @ oy.T - oxfx @ oyfy.T          # (x entries, y entries)
            hit = self._touch_counts[key] = np.rint(counts).astype(np.int64).ravel()[self.axes(width, height)[4]]
        return hit

    def _line_tables(self, name: str, extent: float, fixed_only: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`_line`'s overlap and face tables as 0/1 floats, and their product, against every object
        (``fixed_only``: the fixed ones), for :meth:`_touch_counts_on_axes` (kept: sizes of one extent share them)."""
        key = (name, extent, fixed_only)
        hit = self._line_floats.get(key)
        if hit is None:
            _, _, over, face = self._line(name, extent)
            cols = self._fixed if fixed_only else slice(None)
            o, f = over[:, cols].astype(float), face[:, cols].astype(float)
            hit = self._line_floats[key] = (o, f, o * f)
        return hit

    def _placed_touch(self) -> np.ndarray:
        """(n, n) every object as placed touching every other (kept)."""
        if self._touch_placed is None:
            self._touch_placed = self._touching(self.boxes, self.boxes) & ~np.eye(self.n, dtype=bool)
        return self._touch_placed

    def _touch_axes(self, width: float, height: float) -> tuple[np.ndarray, ...]:
        """A ``width`` x ``height`` object's touching, on its grid's two axes, against each object: (overlap along
        x, a face within tolerance along x, the same along y), each (entries, n), and each grid place's pair of
        entries (kept)."""
        key = (width, height)
        hit = self._touch_ax.get(key)
        if hit is None:
            (_, _, over_x, face_x), (_, _, over_y, face_y) = self._line("x", width), self._line("y", height)
            hit = self._touch_ax[key] = (over_x, face_x, over_y, face_y, *self.pairs(width, height))
        return hit

    def _touch_grid(self, width: float, height: float) -> np.ndarray:
        """(G-1, n) whether a ``width`` x ``height`` object at each grid place touches each object (EC, any side).

        Read on the grid's two axes, as :meth:`read_grid` does: touching is a
        side's x-test and y-test, the overlap across that side and the face
        within tolerance along it, so the (places, objects) matrix is two
        products of per-axis tables; the same comparisons of the same floats
        as :meth:`_touching` on the places.
        """
        key = (width, height)
        hit = self._touch.get(key)
        if hit is None:
            over_x, face_x, over_y, face_y, gx, gy = self._touch_axes(width, height)
            hit = self._touch[key] = (over_x[gx] & face_y[gy]) | (face_x[gx] & over_y[gy])
        return hit

    def touching(self, i: int, objs: Boxes) -> np.ndarray:
        """(G, len(objs)) whether object ``i`` at each of its places touches each box of ``objs`` (EC, any side)."""
        return self._touching(self.places(i), objs)

    def _touching(self, places: Boxes, objs: Boxes) -> np.ndarray:
        """(len(places), len(objs)) whether each place touches each object (EC, any side)."""
        a = Boxes(*(v[:, None] for v in places))
        b = Boxes(*(v[None, :] for v in objs))
        out = np.zeros((places.xmin.shape[0], objs.xmin.shape[0]), dtype=bool)
        for d in "NSEW":
            out |= np.asarray(PARCC_VECTOR[("EC", d)](a, b, self.t), dtype=bool)
        return out

    def weights(self, i: int, fixed_only: bool = False) -> np.ndarray:
        """(G,) q₀'s probability of each place of object ``i``: uniform, with ``habit`` of it on contact places
        (``fixed_only``: ``habit_fixed`` on the places touching a fixed object)."""
        key = (i, fixed_only)
        hit = self._weights.get(key)
        if hit is not None:
            return hit
        G = self.count(i)
        w = np.full(G, 1.0 / G)
        rho = self.habit_fixed if fixed_only else self.habit
        if rho > 0:
            c = self.contact_fixed(i) if fixed_only else self.contact(i)
            n = int(c.sum())
            if n:
                w = (1.0 - rho) * w + rho * c / n
        self._weights[key] = w
        return w


    # -- literals --------------------------------------------------------------------

    def _pair(self, kind: str, direction: str, related: str, target: str) -> np.ndarray:
        """(n_A, n_B) the relation between every A and every B as placed, False on the diagonal."""
        key = (kind, direction, related, target)
        hit = self._pairs.get(key)
        if hit is None:
            a = self.by_class.get(related, np.zeros(0, np.intp))
            b = self.by_class.get(target, np.zeros(0, np.intp))
            hit = self._pairs[key] = self._all_pairs(kind, direction)[a[:, None], b[None, :]]
        return hit

    def _all_pairs(self, kind: str, direction: str) -> np.ndarray:
        """(n, n) the relation between every two objects as placed, False on the diagonal (kept)."""
        key = (kind, direction)
        hit = self._all.get(key)
        if hit is None:
            bx = self.boxes
            rel = PARCC_VECTOR[(kind, direction)](Boxes(*(v[:, None] for v in bx)), Boxes(*(v[None, :] for v in bx)),
                                                  self.t)
            hit = self._all[key] = np.asarray(rel, dtype=bool) & ~np.eye(self.n, dtype=bool)
        return hit

    def own(self, lit: Literal, i: int) -> np.ndarray:
        """(G,) the per-object reading of ``lit`` for object ``i`` at each of its places (kept).

        The plain reading, one object at a time: the search reads every object
        of a class at once (:class:`parcc.infer.places.ClassPlaces`), and the
        tests hold the two equal.
        """
        key = (lit, i)
        hit = self._own.get(key)
        if hit is None:
            b = self.by_class.get(lit.target, np.zeros(0, np.intp))
            b = b[b != i]                   # against the other objects of the target class
            o = self.scene.objects[i]
            first = self._read(lit, self.boxes.take(slice(i, i + 1)), b)
            hit = self._own[key] = np.concatenate([first, self.read_grid(lit, o.width, o.height, b)])
        return hit

    def _read(self, lit: Literal, p: Boxes, b: np.ndarray) -> np.ndarray:
        """(len(p),) the per-object reading of ``lit`` at places ``p`` against the targets ``b``."""
        v: np.ndarray
        if b.size == 0:
            v = np.full(p.xmin.shape, lit.kind == "DR")
        elif lit.kind == "DR":
            # ∀b: a one-sided test against each b, so against the extreme b (the same floats: x - t is monotone)
            v = _dr_all(lit.direction, p, self.boxes.take(b), self.t)
        else:
            tb = self.boxes.take(b)
            rel = PARCC_VECTOR[(lit.kind, lit.direction)](
                Boxes(p.xmin[:, None], p.ymin[:, None], p.xmax[:, None], p.ymax[:, None]),
                Boxes(tb.xmin[None, :], tb.ymin[None, :], tb.xmax[None, :], tb.ymax[None, :]), self.t)
            v = np.asarray(rel.any(axis=1), dtype=bool)
        return ~v if lit.negated else v

    def others(self, lit: Literal, i: int, who: np.ndarray) -> np.ndarray:
        """(G, len(who)) the per-object reading of ``lit`` for objects ``who`` (≠ i) with ``i`` at each place."""
        G = self.count(i)
        a_all = self.by_class.get(lit.related, np.zeros(0, np.intp))
        pos = {int(x): k for k, x in enumerate(a_all)}
        rows = np.array([pos[int(w)] for w in who], dtype=np.intp)
        pair = self._pair(lit.kind, lit.direction, lit.related, lit.target)[rows]     # (m, n_B)
        b_all = self.by_class.get(lit.target, np.zeros(0, np.intp))
        is_target = bool((b_all == i).any())
        if is_target:
            col = int(np.flatnonzero(b_all == i)[0])
            rest = np.delete(pair, col, axis=1)
            a = self.boxes.take(np.asarray(who, dtype=np.intp))
            p = self.places(i)
            rel = np.asarray(PARCC_VECTOR[(lit.kind, lit.direction)](
                Boxes(a.xmin[None, :], a.ymin[None, :], a.xmax[None, :], a.ymax[None, :]),
                Boxes(p.xmin[:, None], p.ymin[:, None], p.xmax[:, None], p.ymax[:, None]), self.t), dtype=bool)
            if lit.kind == "DR":
                # b ≠ a: the diagonal is False in the pair matrix, and must not count for DR
                same = np.delete(a_all[rows][:, None] == b_all[None, :], col, axis=1)
                base = (rest | same).all(axis=1)
                v = base[None, :] & rel
            else:
                v = np.asarray(rest.any(axis=1), dtype=bool)[None, :] | rel
        else:
            if lit.kind == "DR":
                same = a_all[rows][:, None] == b_all[None, :]
                base = (pair | same).all(axis=1)
            else:
                base = pair.any(axis=1)
            v = np.broadcast_to(base[None, :], (G, rows.size))
        return ~v if lit.negated else v

    def clause_own(self, c: Clause, i: int) -> np.ndarray:
        """(G,) object ``i`` satisfies the single-group clause ``c`` at each place."""
        v = self.own(c.literals[0], i)
        for lit in c.literals[1:]:
            v = v | self.own(lit, i)
        return v

    def clause_holds(self, c: Clause, i: int, required: np.ndarray) -> np.ndarray:
        """(G,) object ``i`` (of ``c``'s class) and every other object of ``required`` satisfy ``c``,
        with ``i`` at each place.

        At ``i``'s own place this is False when ``i`` breaks ``c`` as placed:
        it is misplaced under φ, and the model reads no evidence from it.
        """
        ok = self.others_hold(c, i, required)
        if self.cls[i] == c.literals[0].related:
            ok &= self.clause_own(c, i)
        return ok

    def others_hold(self, c: Clause, i: int, required: np.ndarray) -> np.ndarray:
        """(G,) every object of ``required`` but ``i`` satisfies ``c`` with object ``i`` at each place.

        Those objects keep ``c`` as placed; moving ``i`` changes their reading
        only when ``i``'s class is a target of ``c``.
        """
        ok = np.ones(self.count(i), dtype=bool)
        if not any(lit.target == self.cls[i] for lit in c.literals):
            return ok
        who = required[required != i]
        if who.size:
            v = self.others(c.literals[0], i, who)
            for lit in c.literals[1:]:
                v = v | self.others(lit, i, who)
            ok &= v.all(axis=1)
        return ok

    def satisfies(self, c: Clause) -> np.ndarray:
        """Indices of the objects of ``c``'s related class that satisfy it as placed."""
        a = self.by_class.get(c.literals[0].related, np.zeros(0, np.intp))
        if a.size == 0:
            return a
        keep = self.placed(c.literals[0])
        for lit in c.literals[1:]:
            keep = keep | self.placed(lit)
        return a[keep]

    def placed(self, lit: Literal) -> np.ndarray:
        """(n_A,) the per-object reading of ``lit`` for each object of its related class as placed (kept)."""
        hit = self._as_placed.get(lit)
        if hit is None:
            a = self.by_class.get(lit.related, np.zeros(0, np.intp))
            b = self.by_class.get(lit.target, np.zeros(0, np.intp))
            w: np.ndarray
            if b.size == 0:
                w = np.full(a.size, lit.kind == "DR")
            else:
                pair = self._pair(lit.kind, lit.direction, lit.related, lit.target)
                same = a[:, None] == b[None, :]
                w = np.asarray((pair | same).all(axis=1) if lit.kind == "DR" else pair.any(axis=1), dtype=bool)
            hit = self._as_placed[lit] = ~w if lit.negated else w
        return hit


def _axis(lo: float, hi: float, extent: float, step: float) -> np.ndarray:
    """Centres along one axis that keep a box of ``extent`` inside [lo, hi], ``step`` apart."""
    first, last = lo + extent / 2, hi - extent / 2
    if last < first:
        return np.array([(lo + hi) / 2])
    k = int(math.floor((last - first) / step + 1e-9))
    return first + step * np.arange(k + 1)


def _with_faces(axis: np.ndarray, lo: np.ndarray, hi: np.ndarray, extent: float, start: float,
                stop: float, most: int) -> np.ndarray:
    """The axis's centres and those where an object of ``extent`` meets a face of some object (sorted, unique).

    A contact is a band of width 2·tolerance around a face; a regular grid
    coarser than that falls between the bands of objects placed off it (a
    jittered scene, a page's floats), and q₀ would have no place on top of a
    book for the next book.  Face-aligned centres give every face its row,
    unless there are more than ``most`` of them off the grid: then the axis
    stays as it is (a cost bound: q₀'s places grow with the square).
    """
    faces = np.concatenate([hi + extent / 2, lo - extent / 2])
    faces = faces[(faces >= start + extent / 2) & (faces <= stop - extent / 2)]
    out = np.unique(np.concatenate([axis, faces]))
    return axis if out.size - axis.size > most else out


#: The values of ρ that its estimates choose from.
HABIT_GRID = np.linspace(0.0, 0.99, 100)


def estimate_habit(layouts: Sequence[Layout], fixed_only: bool = False) -> float:
    """ρ, q₀'s share of mass on contact places, by maximum likelihood over every movable object as placed.

    Under q₀ alone an object lands on a contact place with chance
    ``(1-ρ)·n/G + ρ`` and on a given place with ``(1-ρ)/G + ρ/n`` (contact) or
    ``(1-ρ)/G`` (not); ρ is the grid value in [0, 0.99] that makes the placed
    objects likeliest.
    """
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    for lay in layouts:
        # every object's places, contact places and contact as placed, read a size at a time (Layout.contacts)
        places, touching, placed = np.zeros(lay.n), np.zeros(lay.n), np.zeros(lay.n, dtype=bool)
        movable = np.array(lay.movable, dtype=np.intp)
        for pos in lay.sizes(lay.movable):
            ids = movable[pos]
            c = lay.contacts(ids, fixed_only)
            places[ids], touching[ids], placed[ids] = c.shape[1], c.sum(axis=1), c[:, 0]
        parts.append((places[lay.movable], touching[lay.movable], placed[lay.movable]))
    if not any(p[0].size for p in parts):
        return 0.0
    G, n, hit = (np.concatenate([p[k] for p in parts]) for k in range(3))
    rho = HABIT_GRID[:, None]
    # each object's log-likelihood at every ρ, each object's case alone: placed on a contact, off one, none
    on, off, none = hit & (n > 0), ~hit & (n > 0), ~(n > 0)
    per = np.empty((rho.size, G.size))
    with np.errstate(divide="ignore"):
        per[:, on] = np.log((1 - rho) / G[on] + rho / np.maximum(n[on], 1))
        per[:, off] = np.log((1 - rho) / G[off])
        per[:, none] = np.log(1 / G[none])
    return float(rho[int(np.argmax(per.sum(axis=1))), 0])
