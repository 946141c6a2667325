"""Inference of PARCC specifications from demonstrations (SPEC.md §6).

>>> from parcc import load_scenes
>>> from parcc.infer import infer
>>> demos = load_scenes("examples/fruit/demos.json")                 # doctest: +SKIP
>>> result = infer(demos, nonspec=load_scenes("examples/fruit/nonspec.json"))  # doctest: +SKIP
>>> print(result.spec)                                                # doctest: +SKIP

The modules: :mod:`.api` (``infer()`` and its input checks), :mod:`.result`
(what every method returns), :mod:`.templates`, :mod:`.truth` and
:mod:`.candidates` (Algorithm 1), :mod:`.paper` (the paper's method), the
default method's :mod:`.model` (likelihood and prior), :mod:`.positions` and
:mod:`.places` (q₀'s places), :mod:`.search`, :mod:`.joint` (the per-scene
reading of rules between movable classes) and :mod:`.bayes` (the run),
:mod:`.conditional` (the default before it), :mod:`.minimal` (the shortened
view).
"""

from .api import DEFAULT_BUDGET, METHODS, count_candidates, infer, with_minimal
from .paper import sample_rand_demos
from .progress import Cancelled, Watch, watching
from .result import InferenceResult, InferenceSettings, Preference, ScoredClause
from .templates import TEMPLATES, Template

__all__ = [
    "infer",
    "with_minimal",
    "InferenceResult",
    "InferenceSettings",
    "Preference",
    "ScoredClause",
    "Template",
    "TEMPLATES",
    "METHODS",
    "count_candidates",
    "sample_rand_demos",
    "DEFAULT_BUDGET",
    "Watch",
    "watching",
    "Cancelled",
]
