"""Planning: arrangements that satisfy a PARCC specification, with OR-Tools CP-SAT.

* :func:`plan` places the movable objects of an inventory anew;
* :func:`place` adds objects to a scene without moving what is there;
* :func:`inventory_from_dict` / :func:`load_inventory` read inventories
  (SPEC.md §7), whose movable objects may omit ``x``/``y`` or carry a count.

The modules follow the model's shape: ``grid`` (resolution), ``encode`` (the
CP-SAT interpreter of the formula AST), ``solve`` (the solve loop, statuses,
decoding and the evaluator's re-check), ``diversity``, ``core``
(infeasibility explanations), ``place`` and ``sample`` (near-uniform
arrangements by a Markov chain, with its mixing diagnostics).  See ``docs/planner.md``.
"""

from .diversity import mean_displacement
from .encode import Encoding, encode
from .grid import derive_resolution
from .inventory import inventory_from_dict, load_inventory, loads_inventory
from .place import place
from .sample import Mixing, Sample, sample
from .solve import STATUSES, PlanBug, PlanResult, plan

__all__ = [
    "plan", "place", "PlanResult", "PlanBug", "STATUSES",
    "inventory_from_dict", "load_inventory", "loads_inventory",
    "mean_displacement", "derive_resolution", "Encoding", "encode",
    "sample", "Sample", "Mixing",
]
