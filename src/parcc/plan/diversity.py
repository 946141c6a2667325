"""Diverse arrangements: random objectives, a distance to earlier ones, and a measure.

Each arrangement after the first is asked to lie at least a given distance
from every earlier one: the sum over movable objects of the Manhattan
displacement of their corners, in grid units.  Movable objects of one class
and one size are kept in lexicographic order by the encoding (symmetry
breaking), so a mere swap of two identical objects does not count as a new
arrangement.  Each solve also maximises a random linear function of the
positions, which pushes objects towards different sides each time.

:func:`mean_displacement` measures the result: for two arrangements of the
same objects, the mean distance an object moves between them, matching the
objects of each class optimally (so swaps of identical objects cost nothing).
"""

from __future__ import annotations

import itertools
import random as _random
from typing import Sequence

import numpy as np
from ortools.sat.python import cp_model

from ..errors import MissingDependency
from ..scene import Scene
from .encode import Encoding, Item

#: Grid corners of the movable objects of one arrangement, by id.
Position = dict[str, tuple[int, int]]

__all__ = ["random_objective", "scatter_objective", "add_distance", "mean_displacement", "pairwise_displacement"]


def position(it: Item) -> tuple[cp_model.IntVar, cp_model.IntVar]:
    """The grid corner variables of a movable item (fixed items have none)."""
    return it.corner()


def random_objective(enc: Encoding, rng: _random.Random) -> cp_model.LinearExprT:
    """A random linear function of the movable positions (to maximise)."""
    terms = []
    for it in enc.movable:
        wx, wy = rng.randint(-100, 100), rng.randint(-100, 100)
        terms.append(wx * position(it)[0] + wy * position(it)[1])
    return sum(terms)


def scatter_objective(enc: Encoding, rng: _random.Random) -> cp_model.LinearExprT:
    """The total distance from random target positions (to minimise).

    Each movable object gets a target drawn uniformly over its domain; the
    solver moves objects as little as the specification and the other objects
    require.  Arrangements look scattered, like a person's placing at random
    and then fixing what breaks a rule, rather than packed against one side.
    """
    m = enc.model
    m.clear_hints()   # each arrangement of a --count run starts at its own targets (a hint twice is refused)
    parts = []
    for it in enc.movable:
        for axis in (0, 1):
            lo, hi = it.dom[axis]
            target = rng.randint(lo, hi)
            m.add_hint(position(it)[axis], target)  # start the search at the targets
            d = m.new_int_var(0, max(hi - target, target - lo), f"t{axis}[{it.box.id}]")
            m.add_abs_equality(d, position(it)[axis] - target)
            parts.append(d)
    return sum(parts)


def add_distance(enc: Encoding, previous: Position, distance: int) -> cp_model.IntVar:
    """The total displacement from ``previous`` (grid units), required to be at least ``distance``.

    Returns the variable holding the total: its lower bound is the required
    distance, which a caller may lower and solve again.
    """
    m = enc.model
    parts = []
    top = 0
    for it in enc.movable:
        for axis, p in enumerate(previous[it.box.id]):
            lo, hi = it.dom[axis]
            big = max(abs(hi - p), abs(p - lo))
            d = m.new_int_var(0, big, f"d{axis}[{it.box.id}]")
            m.add_abs_equality(d, position(it)[axis] - p)
            parts.append(d)
            top += big
    total = m.new_int_var(min(distance, top), top, "distance")
    m.add(total == sum(parts))
    return total


def _displacement(a: Scene, b: Scene) -> float:
    try:
        # scipy only to measure how far apart plans are (not to plan): the [report] extra, and slow to import.
        from scipy.optimize import linear_sum_assignment
    except ImportError:
        raise MissingDependency("scipy", "report", "measuring how far apart plans are") from None

    total, n = 0.0, 0
    for cls in a.classes:
        pa = [(o.x, o.y) for o in a.of_class(cls) if not o.fixed]
        pb = [(o.x, o.y) for o in b.of_class(cls) if not o.fixed]
        if not pa or len(pa) != len(pb):
            continue
        A, B = np.array(pa), np.array(pb)
        cost = np.hypot(A[:, None, 0] - B[None, :, 0], A[:, None, 1] - B[None, :, 1])
        r, c = linear_sum_assignment(cost)
        total += float(cost[r, c].sum())
        n += len(pa)
    return total / n if n else 0.0


def pairwise_displacement(scenes: Sequence[Scene]) -> list[float]:
    """The mean displacement per movable object for every pair of arrangements."""
    return [_displacement(a, b) for a, b in itertools.combinations(scenes, 2)]


def mean_displacement(scenes: Sequence[Scene]) -> float:
    """Mean over pairs of arrangements of the mean (optimally matched) displacement
    per movable object, in scene units; 0 for fewer than two arrangements."""
    d = pairwise_displacement(scenes)
    return float(np.mean(d)) if d else 0.0
