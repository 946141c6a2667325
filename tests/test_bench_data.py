"""The public benchmark cases: every gt.spec and every expected clause holds on its demonstrations."""

from __future__ import annotations

import json

import pytest

import parcc
from conftest import bench_cases
from parcc.logic import semantics
from parcc.logic.vector import evaluate

CASES = bench_cases() or ["(no data)"]


@pytest.mark.parametrize("case", CASES)
def test_gt_spec_holds_on_demos(case, bench_dir):
    spec = parcc.load_spec(bench_dir / case / "gt.spec", cnf=True)
    demos = parcc.load_scenes(bench_dir / case / "demos.json")
    assert len(spec.clauses) > 0 and len(demos) > 0
    r = parcc.check(spec, demos)
    assert r.holds, [(s.index, [(str(v.clause), v.objects) for v in s.violations]) for s in r.scenes if not s.holds]
    # the reference evaluator agrees, scene by scene
    assert all(semantics.holds(spec, d) for d in demos)


@pytest.mark.parametrize("case", CASES)
def test_expected_paper_clauses_hold_on_demos(case, bench_dir):
    demos = parcc.load_scenes(bench_dir / case / "demos.json")
    expected = json.loads((bench_dir / case / "expected_paper.json").read_text())
    assert expected
    for setting, entry in expected.items():
        assert entry["clauses"], setting
        for text in entry["clauses"]:
            c = parcc.parse(text)
            # the reference outputs are written in canonical form
            assert parcc.to_text(c) == text, (setting, text)
            assert evaluate(c, demos).all(), (setting, text)
            assert all(semantics.holds(c, d) for d in demos), (setting, text)


@pytest.mark.parametrize("case", CASES)
def test_case_files_are_valid(case, bench_dir):
    nonspec = parcc.load_scenes(bench_dir / case / "nonspec.json")
    demos = parcc.load_scenes(bench_dir / case / "demos.json")
    assert len(nonspec) == 100 and len(demos) == 8
    # gt.spec means the same after formatting (literal order aside, it is canonical)
    spec = parcc.parse((bench_dir / case / "gt.spec").read_text())
    assert parcc.parse(parcc.to_text(spec)) == spec


def test_bench_dir_lookup_honours_override(monkeypatch, tmp_path):
    from conftest import find_bench_dir

    monkeypatch.setenv("PARCC_BENCH_DIR", str(tmp_path / "absent"))
    assert find_bench_dir() is None
    monkeypatch.setenv("PARCC_BENCH_DIR", str(tmp_path))
    assert find_bench_dir() == tmp_path


def test_bench_check_script_runs(capsys):
    # The speed benchmark itself, on a tiny input, so that it does not rot.
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "bench" / "bench_check.py"
    spec = importlib.util.spec_from_file_location("bench_check", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    data = mod.make_scenes(3, 40, seed=1)
    assert [len(s["objects"]) for s in data["scenes"]] == [40, 40, 40]
    assert len(parcc.parse(mod.SPEC).clauses) == 20
    assert mod.main(["--scenes", "4", "--repeat", "1"]) == 0
    out = capsys.readouterr().out
    assert "whole process (parcc check)" in out and "target: whole process under 2.0 s" in out
