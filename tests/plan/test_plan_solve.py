"""plan(): arrangements that the evaluator accepts, statuses, time limits, soft mode."""

from __future__ import annotations

import random
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import bench_cases
from parcc import Scene, holds, load_spec, parse, validate_scene
from parcc.errors import PlanError, UsageError
from parcc.logic.ast import clause, spec
from parcc.plan import PlanResult, mean_displacement, plan
from parcc.plan.inventory import inventory_from_dict

from .helpers import all_literals, bench_inventory, inventory, random_scene


def _satisfied_spec(scene: Scene, rng: random.Random, n: int):
    """Clauses of the paper template space (one related class; maybe mixed
    classes) that already hold in ``scene``, so the spec is satisfiable there."""
    classes = scene.classes
    lits = all_literals(classes)
    rng.shuffle(lits)
    # Mostly positive literals first: negated ones hold too easily to test much.
    lits.sort(key=lambda l: l.negated and rng.random() < 0.8)
    out = []
    for l in lits:
        if len(out) >= n:
            break
        partner = rng.choice(lits)
        c = clause(l, partner) if rng.random() < 0.5 else clause(l)
        if holds(c, scene):
            out.append(c)
    return spec(out)


@settings(max_examples=12)
@given(seed=st.integers(0, 10**6))
def test_random_satisfiable_spec_is_planned(seed):
    rng = random.Random(seed)
    witness = random_scene(rng, n=(3, 6), fixed_share=0.2)
    formula = _satisfied_spec(witness, rng, rng.randint(1, 6))
    assert holds(formula, witness)
    res = plan(formula, witness, seed=seed, time_limit=5)
    assert res.status == "feasible", res.message
    (s,) = res.scenes
    assert holds(formula, s)
    fixed = [o for o in witness.objects if o.fixed]
    assert [o for o in s.objects if o.fixed] == fixed  # fixed objects stay
    assert [o.id for o in s.objects] == [o.id for o in witness.objects]
    rep = validate_scene(s)
    assert not rep.outside and not [p for p in rep.overlaps if not all(s.by_id(i).fixed for i in p)]


@pytest.mark.parametrize("case", bench_cases())
def test_bench_ground_truth_is_planned(bench_dir, case):
    formula = load_spec(bench_dir / case / "gt.spec")
    inv = inventory_from_dict(bench_inventory(bench_dir, case, random.Random(case)))
    res = plan(formula, inv, count=2, seed=3, time_limit=8)
    assert res.ok and len(res.scenes) == 2, res.message
    assert all(holds(formula, s) for s in res.scenes)
    assert res.scenes[0] != res.scenes[1]
    assert mean_displacement(res.scenes) > 0


def test_same_seed_same_arrangements_other_seed_other():
    formula = parse("DR_N(A, B) | EC_E(A, B)\nEC_S(B, C) | DR_W(B, C)")
    inv = inventory(objects=[{"class": c, "width": 1, "height": 2, "count": 2} for c in "ABC"])
    a = plan(formula, inv, count=3, seed=11, time_limit=5)
    b = plan(formula, inv, count=3, seed=11, time_limit=5)
    c = plan(formula, inv, count=3, seed=12, time_limit=5)
    assert a.ok and len(a.scenes) == 3
    assert a.scenes == b.scenes
    assert a.scenes != c.scenes
    assert len(set(a.scenes)) == 3


def test_count_stops_when_no_distinct_arrangement_is_left():
    # One 2x2 box in a 2x3 space has exactly two places.
    inv = inventory({"xmin": 0, "ymin": 0, "xmax": 2, "ymax": 3}, [{"class": "A", "width": 2, "height": 2}])
    res = plan(parse("DR_N(A, A)"), inv, count=5, time_limit=5)
    assert res.ok and len(res.scenes) == 2
    assert "no further distinct arrangement" in res.message


def test_fixed_objects_may_overlap_and_stick_out():
    inv = inventory(objects=[
        {"id": "f1", "class": "F", "x": 1, "y": 1, "width": 4, "height": 4, "fixed": True},
        {"id": "f2", "class": "F", "x": 2, "y": 2, "width": 2, "height": 2, "fixed": True},
        {"id": "f3", "class": "G", "x": 10, "y": 5, "width": 4, "height": 2, "fixed": True},
        {"class": "A", "width": 1, "height": 1, "count": 2},
    ])
    res = plan(parse("EC_N(A, F) | EC_W(A, G)"), inv, time_limit=5)
    assert res.ok, res.message
    assert holds(parse("EC_N(A, F) | EC_W(A, G)"), res.scenes[0])


def test_off_grid_fixed_edges_are_exact():
    # The wall's edge at 3.3 is not on the grid of step 1: "A east of the wall" must
    # put A's left edge at 4 or more, never 3.
    inv = inventory(objects=[
        {"id": "w", "class": "W", "x": 3.3 - 0.5, "y": 5, "width": 1, "height": 10, "fixed": True},
        {"class": "A", "width": 1, "height": 1, "count": 3},
    ])
    res = plan(parse("DR_E(A, W)"), inv, resolution=1, time_limit=5)
    assert res.ok
    assert all(o.xmin >= 3.3 for o in res.scenes[0].objects if o.cls == "A")
    touching = plan(parse("EC_E(A, W)"), inv, resolution=1, time_limit=5)
    assert touching.status == "infeasible"  # no grid line at 3.3
    assert plan(parse("EC_E(A, W)"), inv, resolution=0.1, time_limit=5).ok


def test_derived_resolution_follows_the_sizes():
    inv = inventory(objects=[
        {"id": "w", "class": "W", "x": 0.25, "y": 5, "width": 0.5, "height": 10, "fixed": True},
        {"class": "A", "width": 1.5, "height": 1, "count": 2},
    ])
    res = plan(parse("EC_E(A, W)"), inv, time_limit=5)
    assert res.ok and res.resolution == 0.5
    with pytest.raises(PlanError, match="does not divide"):
        plan(parse("EC_E(A, W)"), inv, resolution=1)
    with pytest.raises(UsageError):
        plan(parse("EC_E(A, W)"), inv, resolution=0)


def test_soft_mode_maximises_satisfied_instances():
    inv = inventory(objects=[{"class": "A", "width": 2, "height": 2, "count": 2},
                             {"class": "B", "width": 1, "height": 1, "count": 2},
                             {"class": "C", "width": 1, "height": 1}])
    formula = parse("DR_N(A, B)\nDR_S(A, B)\nEC_N(C, B)")
    assert plan(formula, inv, time_limit=5).status == "infeasible"
    res = plan(formula, inv, soft=True, time_limit=5)
    # Each A is north of both B or south of both, not both; C can rest on a B.
    assert res.status == "optimal" and (res.satisfied, res.instances) == (3, 5)
    assert sorted(str(c) for c, _ in res.violated) == ["DR_N(A, B)", "DR_S(A, B)"]
    assert sorted(i for _, ids in res.violated for i in ids) == ["A0", "A1"]
    d = res.to_dict()
    assert d["satisfied"] == 3 and {v["clause"] for v in d["violated"]} == {"DR_N(A, B)", "DR_S(A, B)"}


def test_soft_mode_when_everything_can_hold():
    inv = inventory(objects=[{"class": "A", "width": 1, "height": 1, "count": 3}])
    res = plan(parse("EC_N(A, A) | EC_S(A, A)"), inv, soft=True, count=2, time_limit=5)
    assert res.status == "optimal" and res.satisfied == res.instances == 3 and not res.violated
    assert len(res.scenes) == 2 and all(holds(parse("EC_N(A, A) | EC_S(A, A)"), s) for s in res.scenes)


def _big_inventory():
    walls = [{"id": "wallS", "class": "WallS", "x": 16, "y": 3.5, "width": 26, "height": 1, "fixed": True},
             {"id": "wallN", "class": "WallN", "x": 16, "y": 28.5, "width": 26, "height": 1, "fixed": True},
             {"id": "wallW", "class": "WallW", "x": 3.5, "y": 16, "width": 1, "height": 24, "fixed": True},
             {"id": "wallE", "class": "WallE", "x": 28.5, "y": 16, "width": 1, "height": 24, "fixed": True}]
    return inventory({"xmin": 0, "ymin": 0, "xmax": 32, "ymax": 32}, walls + [
        {"class": "Apple", "width": 2, "height": 2, "count": 14},
        {"class": "Orange", "width": 2, "height": 2, "count": 13},
        {"class": "Can", "width": 2, "height": 3, "count": 13}])


def test_time_limit_is_respected_and_unknown_is_not_infeasible():
    formula = parse("\n".join([
        "DR_N(Apple, WallS)", "DR_S(Apple, WallN)", "DR_E(Apple, WallW)", "DR_W(Apple, WallE)",
        "DR_N(Orange, WallS)", "DR_S(Orange, WallN)", "DR_E(Orange, WallW)", "DR_W(Orange, WallE)",
        "DR_N(Can, WallS)", "DR_S(Can, WallN)", "DR_E(Can, WallW)", "DR_W(Can, WallE)",
        "EC_N(Orange, Orange) | EC_S(Orange, Orange)", "DR_E(Can, Orange)",
        "EC_W(Apple, WallE) | EC_W(Apple, Apple)"]))
    inv = _big_inventory()
    t = time.monotonic()
    res = plan(formula, inv, time_limit=0.3, count=3)
    elapsed = time.monotonic() - t
    assert elapsed < 0.3 + 2.0  # generous: model building is outside the solver's clock
    assert res.status in ("unknown", "feasible")
    if res.status == "unknown":
        assert not res.ok and not res.core and "time limit" in res.message
        assert "infeasible" not in res.message.split(";")[0]


def test_bad_arguments():
    inv = inventory(objects=[{"class": "A", "width": 1, "height": 1}])
    for kw in ({"count": 0}, {"time_limit": 0}, {"time_limit": float("inf")}, {"workers": 0}, {"count": 1.5}):
        with pytest.raises(UsageError):
            plan(parse("DR_N(A, A)"), inv, **kw)


def test_result_to_dict_and_text_spec():
    inv = inventory(objects=[{"class": "A", "width": 1, "height": 1, "count": 2}])
    res = plan("EC_E(A, A) | EC_W(A, A)", inv, time_limit=5)
    assert isinstance(res, PlanResult) and res.ok
    d = res.to_dict()
    assert d["status"] == "feasible" and d["ok"] and len(d["scenes"]) == 1 and d["resolution"] == 1.0
    assert Scene.from_dict(d["scenes"][0]).objects == res.scenes[0].objects


def test_a_wrong_encoding_fails_loudly(monkeypatch):
    from parcc.plan import PlanBug
    from parcc.plan.encode import Encoding

    real = Encoding.pair

    def swapped(self, kind, direction, a, b):  # a deliberate bug: north encoded as south
        return real(self, kind, "S" if (kind, direction) == ("DR", "N") else direction, a, b)

    monkeypatch.setattr(Encoding, "pair", swapped)
    inv = inventory(objects=[{"class": "A", "width": 1, "height": 1}, {"class": "B", "width": 1, "height": 1}])
    with pytest.raises(PlanBug, match=r"DR_N\(A, B\)"):
        plan(parse("DR_N(A, B)"), inv, time_limit=5)


def test_unknown_from_the_command_line(tmp_path, capsys):
    import json

    from parcc.cli import main

    (tmp_path / "s.spec").write_text("EC_N(Orange, Orange) | EC_S(Orange, Orange)\nDR_E(Can, Orange)\n"
                                     "EC_W(Apple, WallE) | EC_W(Apple, Apple)\nDR_N(Apple, WallS)\nDR_S(Can, WallN)\n")
    (tmp_path / "inv.json").write_text(json.dumps(_big_inventory()))
    rc = main(["plan", str(tmp_path / "s.spec"), "--objects", str(tmp_path / "inv.json"), "--time-limit", "0.01",
               "--format", "json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == (0 if d["ok"] else 1)
    if d["status"] == "unknown":
        assert "time limit" in d["message"] and "core" not in d


def test_a_model_that_aborts_cp_sat_with_probing_is_solved():
    """A placement model from generated benchmark seed 1197 on which OR-Tools 9.15's presolve probing fails
    an internal check and aborts the process; the planner's parameters (``solve._guard``) keep clear of
    it.  Run in a child process: an abort would take the test run with it."""
    import subprocess
    import sys
    from pathlib import Path

    model = Path(__file__).parent / "data" / "cpsat_probing_abort.pb.txt.gz"
    code = f"""
import gzip
from ortools.sat.python import cp_model
from parcc.plan.solve import _guard
m = cp_model.CpModel()
m.proto.parse_text_format(gzip.open({str(model)!r}, "rt").read())
solver = cp_model.CpSolver()
p = solver.parameters
p.max_time_in_seconds, p.random_seed, p.num_workers, p.max_deterministic_time = 20, 9479043, 1, 0.05
_guard(p)
print(solver.status_name(solver.solve(m)))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() in ("OPTIMAL", "FEASIBLE")
