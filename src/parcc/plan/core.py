"""Why a plan is infeasible: a small set of conjuncts that cannot hold together.

Each top-level conjunct (each clause of a CNF) is enforced only under its own
assumption literal.  When CP-SAT proves the model infeasible under all of
them, ``sufficient_assumptions_for_infeasibility()`` names a subset that is
already infeasible; that subset is then shrunk by deletion: drop one
conjunct, solve again briefly, and keep it dropped if the rest is still
infeasible.  The result is minimal (no conjunct can be removed) unless a
short solve could not decide, which the caller reports.

An empty core means the objects do not fit without any conjunct at all.
"""

from __future__ import annotations

import time
from typing import Mapping, Sequence

from ortools.sat.python import cp_model

from ..logic.ast import Formula
from ..scene import Scene
from .encode import Encoding, conjuncts
from .grid import Grid

__all__ = ["find_core", "SHRINK_TIME"]

#: Wall-clock seconds allowed to each solve while shrinking a core.
SHRINK_TIME = 1.0


def find_core(
    formula: Formula,
    scene: Scene,
    movable: Sequence[int],
    grid: Grid,
    deadline: float,
    seed: int = 0,
    roles: Mapping[str, object] | None = None,
) -> tuple[list, bool]:
    """(conjuncts that cannot hold together, whether that set is proven minimal)."""
    cs = list(conjuncts(formula))
    # -- variables and constraints, each conjunct under an assumption ------------
    enc = Encoding(scene, movable, grid, symmetry_groups=roles)
    assume = [enc.model.new_bool_var(f"assume[{i}]") for i in range(len(cs))]
    for c, a in zip(cs, assume, strict=True):
        enc.enforce(c, when=a)
    position = {a.index: i for i, a in enumerate(assume)}

    def run(subset: list[int], budget: float):
        """True and a core, False (feasible), or None (undecided in time)."""
        left = min(budget, deadline - time.monotonic())
        if left <= 0:
            return None, None
        enc.model.clear_assumptions()
        enc.model.add_assumptions([assume[i] for i in subset])
        solver = cp_model.CpSolver()
        solver.parameters.max_time_in_seconds = left
        solver.parameters.num_workers = 1  # cores come from the sequential search
        solver.parameters.random_seed = seed % (2**31 - 1)
        solver.parameters.stop_after_first_solution = True
        code = solver.solve(enc.model)
        if code == cp_model.INFEASIBLE:
            core = [position[v] for v in solver.sufficient_assumptions_for_infeasibility() if v in position]
            return True, sorted(set(core) & set(subset))
        if code in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            return False, None
        return None, None

    verdict, core = run(list(range(len(cs))), deadline - time.monotonic())
    if verdict is not True:
        return cs, False
    if not core:
        # Either the geometry alone is infeasible or the solver gave no subset.
        verdict, _ = run([], SHRINK_TIME)
        if verdict is True:
            return [], True
        core = list(range(len(cs)))

    # -- shrink by deletion ------------------------------------------------------
    # A conjunct whose removal makes the rest feasible is in every infeasible
    # subset of the current core, so it stays necessary as the core shrinks.
    minimal = True
    kept: set[int] = set()
    while True:
        todo = [c for c in core if c not in kept]
        if not todo:
            break
        trial = [c for c in core if c != todo[0]]
        verdict, sub = run(trial, SHRINK_TIME)
        if verdict is True:
            core = sub if sub else trial
        else:
            kept.add(todo[0])
            minimal = minimal and verdict is False
    return [cs[i] for i in core], minimal
