"""Minimal output: drop clauses that the others imply.

A clause φ is implied by the rest Φ' of a specification, for the inventories
at hand, when no arrangement of any of those inventories satisfies Φ' and
breaks φ.  Two cheap tests come first:

* φ contains another clause of Φ (a superset of literals): implied;
* φ is the converse of a unit DR clause in Φ (``DR_E(A, B)`` and
  ``DR_W(B, A)`` say the same): implied.

The rest is asked of the solver: Φ' holds and φ is false (at the scene
level: some object of its class satisfies none of its literals) on each
inventory (the demonstrations' own objects, re-placed), with a short time
limit; an arrangement found means φ stays.  A solver limit reached keeps φ too, so
nothing is ever dropped without proof.  The limits are in deterministic solver
time and in a number of solves, so the result does not depend on the machine.
"""

from __future__ import annotations

from typing import Sequence

from ..geometry import OPPOSITE
from ..logic.ast import Clause, Literal, Spec
from ..scene import Scene

__all__ = ["drop_implied"]


def _converse(c: Clause) -> Clause | None:
    if len(c) != 1:
        return None
    l = c.literals[0]
    if l.kind != "DR" or l.negated:
        return None
    return Clause((Literal("DR", OPPOSITE[l.direction], l.target, l.related),))


def can_break(rest, c, inventory: Scene, time_limit: float) -> bool | None:
    """Is there an arrangement of ``inventory`` where ``rest`` holds and ``c`` does not?

    True: yes; False: proved not (``rest`` can hold there, but only with ``c``);
    None: no information (nothing can be arranged, ``rest`` alone cannot hold,
    ``c`` is constant on this inventory, or time ran out).
    """
    from ortools.sat.python import cp_model

    from ..plan.encode import Encoding
    from ..plan.grid import Grid, derive_resolution

    movable = [i for i, o in enumerate(inventory.objects) if not o.fixed]
    enc = Encoding(inventory, movable, Grid(derive_resolution(inventory, movable)))
    if enc.unfit:
        return None  # no arrangement at all: this inventory tells nothing
    enc.enforce(rest)
    lit = enc.truth(c)
    if isinstance(lit, bool):
        return True if not lit else None  # constant here (e.g. no object of its class): no information
    broken = enc.model.new_bool_var("broken")
    enc.model.add_bool_or([enc.negate(lit)]).only_enforce_if(broken)
    enc.model.add_hint(broken, 1)
    enc.model.maximize(broken)
    solver = cp_model.CpSolver()
    # Deterministic time, not wall-clock: the same input gives the same answer on any machine.
    solver.parameters.max_deterministic_time = max(time_limit, 1e-3)
    solver.parameters.max_time_in_seconds = 30.0
    solver.parameters.num_workers = 1
    # These models are small; presolve costs more than it saves (about half the time).
    solver.parameters.cp_model_presolve = False
    code = solver.solve(enc.model)
    if code in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        if solver.value(broken):
            return True
        # The rest holds only where c holds too: proof when optimal.
        return False if code == cp_model.OPTIMAL else None
    return None  # the rest alone cannot hold here, or time ran out: no information


def drop_implied(
    spec: Spec,
    inventories: Sequence[Scene],
    *,
    max_inventories: int = 3,
    time_limit: float = 0.5,
    max_solves: int = 60,
    threads: int = 2,
) -> tuple[Spec, dict[Clause, tuple[Clause, ...]]]:
    """(the specification without implied clauses, {dropped clause: what implies it})."""
    clauses = list(spec.clauses)
    why: dict[Clause, tuple[Clause, ...]] = {}
    # -- syntactic: supersets and converses ---------------------------------------------
    for c in sorted(clauses, key=lambda c: (-len(c), str(c))):
        others = [o for o in clauses if o != c]
        sub = [o for o in others if o.issubset(c)]
        if sub:
            why[c] = (sub[0],)
            clauses.remove(c)
            continue
        conv = _converse(c)
        if conv is not None and conv in others and str(conv) < str(c):
            why[c] = (conv,)
            clauses.remove(c)
    # -- semantic, with the solver: longest clauses first -------------------------------------
    # The inventories of one clause are solved at once (``threads``); every answer is
    # deterministic, so the result does not depend on which finishes first.
    from concurrent.futures import ThreadPoolExecutor

    solves = 0
    with ThreadPoolExecutor(max_workers=max(1, threads)) as pool:
        for c in sorted(list(clauses), key=lambda c: (-len(c), str(c))):
            if solves >= max_solves:
                break
            rest = [o for o in clauses if o != c]
            if not rest:
                continue
            # Only inventories that hold the clause's classes can test it.
            need = c.classes
            invs = [inv for inv in inventories if need <= {o.cls for o in inv.objects}]
            invs = sorted(invs, key=lambda s: -len(s.objects))[:max_inventories]
            if not invs:
                continue
            rest_spec = Spec(tuple(rest))
            jobs = [pool.submit(can_break, rest_spec, c, inv, time_limit) for inv in invs]
            # Read the answers in order and charge the solves up to the first that
            # settles the clause, as if they had run one after the other.
            implied = True
            for job in jobs:
                solves += 1
                if solves > max_solves or job.result() is not False:
                    implied = False
                    break
            for job in jobs:
                job.cancel()
            if implied:
                why[c] = tuple(rest)
                clauses.remove(c)
    final = tuple(clauses)
    kept = set(final)
    # Name reasons that are in the printed specification.
    why = {c: (r if all(x in kept for x in r) else final) for c, r in why.items()}
    return Spec(final), why
