"""The K most probable specifications: the heap against every subset, and ``parcc infer --top K`` for bayes."""

from __future__ import annotations

import itertools
import json
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from parcc.infer.alternatives import most_probable
from parcc.infer.result import ScoredClause
from parcc.logic.ast import Clause, Literal

CLAUSES = [Clause((Literal(k, d, "A", "B"),)) for k in ("DR", "EC") for d in "NSEW"]


def _rows(zs: list[float], kept: list[bool]) -> list[ScoredClause]:
    return [ScoredClause(c, 0.0, None, 1, 0, k, score=z, threshold=0.0)
            for c, z, k in zip(CLAUSES, zs, kept, strict=False)]


def _sigmoid(z: float) -> float:
    return 1.0 / (1.0 + math.exp(-z))


@given(st.lists(st.floats(-8, 8, allow_nan=False), min_size=0, max_size=7), st.data())
def test_the_k_most_probable_are_those_of_every_subset(zs, data):
    kept = data.draw(st.lists(st.booleans(), min_size=len(zs), max_size=len(zs)))
    rows = _rows(zs, kept)
    everything = []
    for bits in itertools.product([False, True], repeat=len(rows)):
        p = math.prod(_sigmoid(r.score) if b else _sigmoid(-r.score) for r, b in zip(rows, bits, strict=True))
        everything.append((p, frozenset(r.clause for r, b in zip(rows, bits, strict=True) if b)))
    assert math.isclose(sum(p for p, _ in everything), 1.0)
    everything.sort(key=lambda x: -x[0])
    k = data.draw(st.integers(1, 2 ** len(rows)))
    got = most_probable(rows, k)
    assert len(got) == k
    by_spec = dict((s, p) for p, s in everything)
    answer = {r.clause for r in rows if r.kept}
    for a, (p, _) in zip(got, everything, strict=False):
        spec = frozenset(a.spec.clauses)
        # the probabilities in order, each the probability of the specification it names
        assert math.isclose(a.probability, p, rel_tol=1e-9, abs_tol=1e-300)
        assert math.isclose(a.probability, by_spec[spec], rel_tol=1e-9, abs_tol=1e-300)
        assert set(a.added) == spec - answer and set(a.removed) == answer - spec
    assert len({frozenset(a.spec.clauses) for a in got}) == k      # no specification twice


def test_the_answer_comes_first_when_it_keeps_exactly_the_positive_clauses():
    rows = _rows([4.0, 0.5, -0.2, -9.0], [True, True, False, False])
    got = most_probable(rows, 3)
    assert got[0].is_answer
    assert [str(c) for c in got[1].added] == ["DR_E(A, B)"] and not got[1].removed
    assert [str(c) for c in got[2].removed] == ["DR_S(A, B)"] and not got[2].added


def test_rows_without_a_posterior_are_refused():
    row = ScoredClause(CLAUSES[0], 0.01, 0.2, 3, 10, True)
    with pytest.raises(ValueError, match="log-odds"):
        most_probable([row], 2)


def test_cli_top_lists_specifications_for_bayes(run_cli, bench_dir):
    demos = str(bench_dir / "fruit" / "demos.json")
    code, out, _ = run_cli("infer", demos, "--top", "3")
    assert code == 0
    tail = out.split("the 3 most probable specifications")[1].splitlines()
    assert "the specification above" in tail[1]
    assert all(("with " in line or "without " in line) for line in tail[2:4])
    code, out, _ = run_cli("infer", demos, "--top", "3", "--format", "json")
    d = json.loads(out)
    specs = d["top_specs"]
    assert [s["answer"] for s in specs] == [True, False, False]
    assert specs[0]["spec"] == d["spec"]
    assert specs[0]["probability"] >= specs[1]["probability"] >= specs[2]["probability"]
    assert "top" not in d


def test_cli_top_lists_clauses_for_the_paper_method(run_cli, bench_dir):
    code, out, _ = run_cli("infer", str(bench_dir / "fruit" / "demos.json"), "--method", "paper", "--top", "2",
                           "--format", "json")
    d = json.loads(out)
    assert code == 0 and len(d["top"]) == 2 and "top_specs" not in d


def test_the_papers_top_clauses_are_those_of_smallest_p(bench_dir):
    """Its confidence 1 - p is 1.0 in floats for every p under about 1e-16: ranked by it, such clauses tied and
    came out by name, and a clause of p 3e-17 was listed above the clauses at the floor (1e-52)."""
    from parcc import load_scenes
    from parcc.infer import infer

    r = infer(load_scenes(bench_dir / "fruit" / "demos.json"), method="paper", progress=False)
    ps = [s.p for s in r.ranked()]
    assert ps == sorted(ps) and len(r.ranked(3)) == 3
    assert r.ranked(3)[-1].p == sorted(s.p for s in r.scored)[2]


def test_parts_of_a_statement_stay_with_it():
    """A kept part of "no A touches a B" whose own log-odds given the rest is below 0 is no decision of its own."""
    rows = _rows([4.0, -0.4, -6.0], [True, True, False])
    rows[1] = ScoredClause(rows[1].clause, 0.0, None, 1, 0, True, score=-0.4, threshold=0.0, null="never touches")
    got = most_probable(rows, 2)
    assert got[0].is_answer and rows[1].clause in got[0].spec.clauses and rows[1].clause in got[1].spec.clauses
    assert math.isclose(got[0].probability, _sigmoid(4.0) * _sigmoid(6.0))


def test_the_answer_is_the_most_probable_on_the_fruit_example(bench_dir):
    from parcc import load_scenes
    from parcc.infer import infer

    r = infer(load_scenes(bench_dir / "fruit" / "demos.json"), progress=False, minimal=False)
    got = most_probable(r.scored, 3)
    assert got[0].is_answer and got[0].probability > 0.5 and got[1].probability < got[0].probability
    stated = {s.clause for s in r.scored if s.kept and s.null in ("box", "never touches")}
    assert stated and all(stated <= set(a.spec.clauses) for a in got)
