"""The K most probable specifications (``parcc infer --top K`` with ``--method bayes``).

The Bayesian method judges every candidate clause c by its posterior
log-odds ``z_c`` given the rest of the specification
(:class:`parcc.infer.result.ScoredClause`'s ``score`` minus ``threshold``).
Read as independent decisions, the posterior of a specification S (a set of
candidates) is

    P(S) = Π_{c ∈ S} σ(z_c) · Π_{c ∉ S} σ(-z_c),

so the most probable one takes exactly the clauses with ``z_c > 0``, and every
other is that one with a set F of decisions flipped, less probable by the
factor ``exp(-Σ_{c ∈ F} |z_c|)``.  The K most probable specifications are
therefore the K subsets F of smallest total ``|z|``, enumerated in order
from a heap (each subset of the sorted weights is reached once: extend it by
the next weight, or move its last weight one place on).

The independence is an approximation: each ``z_c`` was judged given the
rest as accepted, so a pair of flips that interact (two rules that explain
the same objects) is priced as if they did not.  A kept part of a statement
of several clauses (a class's rules about the box, "no A touches a B") was
accepted with the statement and is not a decision of its own: it stays in
every specification listed, and the probabilities are given those
statements.  The method's own answer is then the most probable one unless it
keeps a single clause whose log-odds given the rest fell to zero or below;
each alternative is given as what it adds to and removes from the answer.

>>> from parcc.logic.parser import parse_clause
>>> from parcc.infer.result import ScoredClause
>>> rows = [ScoredClause(parse_clause(t), 0.0, None, 1, 0, z > 0, score=z, threshold=0.0)
...         for t, z in [("DR_N(A, B)", 3.0), ("DR_S(A, B)", -1.0), ("EC_N(A, B)", -5.0)]]
>>> [(round(a.probability, 3), [str(c) for c in a.added], [str(c) for c in a.removed])
...  for a in most_probable(rows, 3)]
[(0.692, [], []), (0.254, ['DR_S(A, B)'], []), (0.034, [], ['DR_N(A, B)'])]
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..logic.ast import Clause, Spec
from .result import ScoredClause

__all__ = ["Alternative", "most_probable"]

#: Hypothesis kinds (``ScoredClause.null`` for the bayes method) that state several clauses at once.
STATEMENTS = frozenset({"box", "never touches"})


@dataclass(frozen=True)
class Alternative:
    """One specification, as its difference from the method's answer, with its posterior probability."""

    probability: float
    added: tuple[Clause, ...]      # candidates it takes that the answer does not
    removed: tuple[Clause, ...]    # clauses of the answer it leaves out
    spec: Spec

    @property
    def is_answer(self) -> bool:
        """Whether this is the method's own answer."""
        return not self.added and not self.removed


def _log_sigmoid(z: float) -> float:
    """log σ(z), without overflow."""
    return -math.log1p(math.exp(-z)) if z >= 0 else z - math.log1p(math.exp(z))


def _smallest_sums(weights: Sequence[float], k: int) -> list[tuple[float, tuple[int, ...]]]:
    """The k subsets of indices of the ascending ``weights`` with the smallest sums, smallest first."""
    out: list[tuple[float, tuple[int, ...]]] = [(0.0, ())]
    if not weights:
        return out[:k]
    heap: list[tuple[float, tuple[int, ...]]] = [(weights[0], (0,))]
    while heap and len(out) < k:
        total, idx = heapq.heappop(heap)
        out.append((total, idx))
        last = idx[-1]
        if last + 1 < len(weights):
            heapq.heappush(heap, (total + weights[last + 1], idx + (last + 1,)))
            heapq.heappush(heap, (total - weights[last] + weights[last + 1], idx[:-1] + (last + 1,)))
    return out


def most_probable(scored: Sequence[ScoredClause], k: int) -> list[Alternative]:
    """The ``k`` most probable specifications among the candidates in ``scored`` (module docstring).

    Every row needs a log-odds (``score`` and ``threshold``): the paper's
    method has none, so its results have no such list.
    """
    if any(s.score is None or s.threshold is None for s in scored):
        raise ValueError("the K most probable specifications need every candidate's posterior log-odds")
    stated = {s.clause for s in scored if s.kept and s.null in STATEMENTS}
    z = {s.clause: float(s.score) - float(s.threshold)      # type: ignore[arg-type]
         for s in scored if s.clause not in stated}
    answer = {s.clause for s in scored if s.kept}
    best = stated | {c for c, v in z.items() if v > 0}
    order = sorted(z, key=lambda c: (abs(z[c]), str(c)))
    log_best = sum(_log_sigmoid(abs(v)) for v in z.values())
    out = []
    for total, idx in _smallest_sums([abs(z[c]) for c in order], k):
        spec = best ^ {order[i] for i in idx}
        out.append(Alternative(math.exp(log_best - total), tuple(sorted(spec - answer, key=str)),
                               tuple(sorted(answer - spec, key=str)), Spec(tuple(sorted(spec, key=str)))))
    return out
