"""Contact gaps in annotated scenes: the tolerance they call for, and relative (unit-square) scenes.

Boxes drawn by people or found by detectors rarely share an edge exactly: a
caption sits a few pixels under its figure.  ``--tolerance auto`` estimates
the gap that still counts as touching from the data itself.

**The sample.**  For every object and each of its four sides, the gap to the
nearest other object that faces that side (once per facing pair): one whose extent overlaps the
object's on the other axis (a box above, its x extent overlapping) and that
does not overlap the object.  Gaps are in scene units (pixels for images).

**The model** (a change point in the density of those gaps).  A gap is either
a *contact* gap, spread evenly over ``[0, τ]``, or an *apart* gap, ``τ`` plus a
memoryless (exponential) excess of mean ``m``.  Nearest gaps between objects
placed without regard to each other have a density that falls off from 0
(about exponential); contacts put a flat excess of mass near 0.  The maximum
likelihood ``τ`` lies at one of the sorted gaps, so every split is tried (one
pass over the sorted gaps).  The fit is compared with "no contact gap" (all
gaps exponential from 0): the contact component is kept when it gains more
than ``2 log n`` in log-likelihood (twice the BIC price of its two
parameters, the share and ``τ``: the change point is searched over all n
positions, and two objects that face each other are measured from both
sides); otherwise the estimate is the floor (no contacts found).

The floor is the scenes' own tolerance (an importer's quantisation, or 1e-9):
gaps of exactly touching boxes are at most that, so on exact scenes the
estimate is the floor.

>>> from parcc.scene import Box, Scene, Space
>>> s = Scene(Space(0, 0, 10, 10), (Box("a", "A", 2, 2, 2, 2), Box("b", "B", 2, 4.5, 2, 2)))
>>> facing_gaps([s]).tolist()
[0.5]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..geometry import Boxes
from ..scene import Box, Scene, Space

__all__ = ["facing_gaps", "ContactEstimate", "estimate_tolerance", "with_tolerance", "normalize_scenes",
           "prepare_scenes",
           "normalize_scene"]

#: Fewest gaps the estimate is made from; with fewer, it is the floor.
MIN_GAPS = 8


def facing_gaps(scenes: Sequence[Scene], *, block: int = 1024) -> np.ndarray:
    """The nearest facing gap on each side of each object, over all scenes (see the module docstring).

    Two objects that are each other's nearest (a figure and the caption under
    it) give one gap, not two: the sample is of facing pairs.
    """
    out: list[float] = []
    for s in scenes:
        objs = [o for o in s.objects if o.placed]
        n = len(objs)
        if n < 2:
            continue
        b = Boxes.of(objs)
        pairs: dict[tuple[int, int, int], float] = {}
        for start in range(0, n, block):
            stop = min(n, start + block)
            a = b.take(slice(start, stop))
            ox = np.minimum(a.xmax[:, None], b.xmax[None, :]) - np.maximum(a.xmin[:, None], b.xmin[None, :])
            oy = np.minimum(a.ymax[:, None], b.ymax[None, :]) - np.maximum(a.ymin[:, None], b.ymin[None, :])
            rows = np.arange(stop - start)
            self_ = np.zeros((stop - start, n), dtype=bool)
            self_[rows, np.arange(start, stop)] = True
            # Facing on y (north/south): x extents overlap; the gap is the y distance, >= 0.  Then on x.
            for axis, (overlap, lo_gap, hi_gap) in enumerate((
                (ox, b.ymin[None, :] - a.ymax[:, None], a.ymin[:, None] - b.ymax[None, :]),
                (oy, b.xmin[None, :] - a.xmax[:, None], a.xmin[:, None] - b.xmax[None, :]),
            )):
                for gap in (lo_gap, hi_gap):
                    g = np.where((overlap > 0) & (gap >= -s.tolerance) & ~self_, np.maximum(gap, 0.0), np.inf)
                    j = g.argmin(axis=1)
                    near = g[rows, j]
                    for r in np.flatnonzero(np.isfinite(near)):
                        i = start + int(r)
                        pairs[(min(i, int(j[r])), max(i, int(j[r])), axis)] = float(near[r])
        out.extend(pairs.values())
    return np.sort(np.asarray(out, dtype=float))


@dataclass(frozen=True)
class ContactEstimate:
    """A tolerance estimated from the facing gaps, and the evidence for it."""

    tolerance: float        # the estimate (at least the floor)
    floor: float            # the scenes' own tolerance
    gaps: int               # facing gaps measured
    contact: int            # of them, in the contact component ([0, tolerance])
    gain: float             # log-likelihood gained over "no contact gap"
    needed: float           # the gain the contact component needed (2 log of the number of gaps)
    apart_excess: float     # mean excess of the apart gaps over the tolerance
    scenes: int

    @property
    def found(self) -> bool:
        """Was a contact component found (rather than the floor kept)?"""
        return self.gain > self.needed

    def describe(self) -> str:
        """One line: the value and why."""
        head = f"tolerance auto: {self.tolerance:.4g}"
        if self.gaps < MIN_GAPS:
            return (f"{head} (the scenes' own): only {self.gaps} facing gap(s) in {self.scenes} scene(s), "
                    f"fewer than {MIN_GAPS} to estimate from")
        if not self.found:
            return (f"{head} (the scenes' own): the {self.gaps} nearest facing-edge gaps in {self.scenes} scenes "
                    f"show no excess of small gaps (a contact component gains {self.gain:.1f} in log-likelihood, "
                    f"needs > {self.needed:.1f})")
        return (f"{head}: of {self.gaps} nearest facing-edge gaps in {self.scenes} scenes, {self.contact} lie "
                f"evenly in [0, {self.tolerance:.4g}] (contact) and {self.gaps - self.contact} beyond, "
                f"{self.apart_excess:.3g} further on average (apart); the split gains {self.gain:.1f} in "
                f"log-likelihood over no contact gap (needed > {self.needed:.1f})")

    def to_dict(self) -> dict[str, float | int | bool]:
        return {"tolerance": self.tolerance, "floor": self.floor, "gaps": self.gaps, "contact": self.contact,
                "gain": self.gain, "needed": self.needed, "apart_excess": self.apart_excess,
                "scenes": self.scenes, "found": self.found}


def _fit(g: np.ndarray, floor: float) -> tuple[float, int, float, float]:
    """(τ, contact count, gain over no contact, apart mean excess) for sorted gaps ``g``."""
    n = len(g)
    m0 = float(g.mean())
    if m0 <= floor:   # every gap within the floor: all contact
        return floor, n, math.inf, 0.0
    ll0 = -n * math.log(m0) - n
    k = np.arange(1, n + 1)
    tau = np.maximum(g, floor)                    # τ_k = the k-th smallest gap (at least the floor)
    csum = np.cumsum(g)
    rest = n - k
    with np.errstate(divide="ignore", invalid="ignore"):
        excess = np.where(rest > 0, (csum[-1] - csum) / np.maximum(rest, 1) - tau, 0.0)
        ll = k * np.log(k / (n * tau))
        ll = ll + np.where(rest > 0, rest * (np.log(rest / n) - np.log(excess) - 1), 0.0)
    # A split must put every gap equal to τ on the contact side and leave a positive excess.
    nxt = np.append(g[1:], np.inf)
    ok = (nxt > g) & ((rest == 0) | (excess > 0))
    ll = np.where(ok, ll, -np.inf)
    i = int(np.argmax(ll))
    return float(tau[i]), int(k[i]), float(ll[i] - ll0), float(excess[i]) if rest[i] else 0.0


def estimate_tolerance(scenes: Sequence[Scene], *, floor: float | None = None) -> ContactEstimate:
    """The contact gap of ``scenes`` (see the module docstring); ``floor`` defaults to their largest tolerance."""
    if floor is None:
        floor = max((s.tolerance for s in scenes), default=0.0)
    g = facing_gaps(scenes)
    n = len(g)
    needed = 2 * math.log(max(n, 2))
    if n < MIN_GAPS:
        return ContactEstimate(floor, floor, n, 0, 0.0, needed, 0.0, len(scenes))
    tau, k, gain, excess = _fit(g, floor)
    if not gain > needed:
        return ContactEstimate(floor, floor, n, int(np.sum(g <= floor)), gain, needed, 0.0, len(scenes))
    return ContactEstimate(max(tau, floor), floor, n, k, gain, needed, excess, len(scenes))


def with_tolerance(scenes: Sequence[Scene], tolerance: float) -> list[Scene]:
    """The scenes with ``tolerance`` written into each."""
    return [replace(s, tolerance=tolerance) for s in scenes]


def normalize_scene(scene: Scene) -> Scene:
    """The scene mapped onto the unit square ``(0, 0, 1, 1)``: positions relative to its space.

    x and widths are divided by the space's width, y and heights by its
    height.  The tolerance becomes ``t / min(width, height)``, so that a gap
    within ``t`` on either axis is still within it.
    """
    sp = scene.space
    w, h = sp.width, sp.height
    objs = tuple(
        Box(o.id, o.cls, (o.x - sp.xmin) / w, (o.y - sp.ymin) / h, o.width / w, o.height / h, o.fixed, o.meta)
        for o in scene.objects
    )
    return Scene(Space(0.0, 0.0, 1.0, 1.0), objs, scene.tolerance / min(w, h), scene.meta)


def normalize_scenes(scenes: Sequence[Scene]) -> list[Scene]:
    """Every scene on the unit square (:func:`normalize_scene`)."""
    return [normalize_scene(s) for s in scenes]


def prepare_scenes(scenes: Sequence[Scene], *, tolerance: float | str | None = None,
                   normalize: bool = False) -> tuple[list[Scene], ContactEstimate | None]:
    """``--tolerance`` and ``--normalize`` applied to scenes, as ``parcc import`` and ``parcc infer`` do.

    A number is the tolerance in the scenes' own units, set before they are
    normalised (so it scales with each scene); ``"auto"`` is estimated on the
    scenes as they will be used (after normalising: relative gaps), with
    their own tolerance as the floor.  Returns the scenes and the estimate
    (None unless ``"auto"``).
    """
    out = list(scenes)
    if isinstance(tolerance, (int, float)) and not isinstance(tolerance, bool):
        out = with_tolerance(out, float(tolerance))
    if normalize:
        out = normalize_scenes(out)
    est = None
    if tolerance == "auto":
        est = estimate_tolerance(out)
        out = [s if s.tolerance >= est.tolerance else replace(s, tolerance=est.tolerance) for s in out]
    return out, est
