"""Fidelity: did inference recover what was meant?  (``shared/data/bench/README.md``)

The package sits above :mod:`parcc.infer` and :mod:`parcc.plan` (it uses
both; neither imports it).  Modules:

* :mod:`~parcc.fidelity.measure`: intent, acceptance and sparse intent over
  inventories, with the planner (:func:`fidelity`), and the inventories;
* :mod:`~parcc.fidelity.domains`: the box and the shelf;
* :mod:`~parcc.fidelity.families`: rule families that truths are drawn from;
* :mod:`~parcc.fidelity.styles`: demonstration styles (models of people);
* :mod:`~parcc.fidelity.noise`: noise kinds;
* :mod:`~parcc.fidelity.generate`: seeded cases (:func:`generate_case`);
* :mod:`~parcc.fidelity.report`: aggregation and the calibration table.
"""

from .generate import Case, generate_case
from .measure import (
    SPARSE_ABSENT,
    Fidelity,
    corrupt,
    fidelity,
    make_demonstrations,
    make_inventories,
)

__all__ = [
    "SPARSE_ABSENT",
    "Case",
    "Fidelity",
    "corrupt",
    "fidelity",
    "generate_case",
    "make_demonstrations",
    "make_inventories",
]
