"""The fidelity benchmark's own cases and its command line (the benchmark itself runs under bench/)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from parcc import parse
from parcc.logic.ast import Spec

BENCH = Path(__file__).resolve().parents[2] / "bench"
CASES = json.loads((BENCH / "fidelity" / "cases.json").read_text())


def test_own_cases_are_split_and_parse():
    splits = {c["split"] for c in CASES.values()}
    assert splits == {"dev", "heldout"}
    assert sum(c["split"] == "heldout" for c in CASES.values()) >= 8
    for name, c in CASES.items():
        spec = parse("\n".join(c["spec"]))
        assert isinstance(spec, Spec) and spec.clauses, name
        used = {x for cl in spec.clauses for x in cl.classes}
        assert set(c["sizes"]) <= used, f"{name}: a class with a size but no rule"
        assert all(len(wh) == 2 and min(wh) > 0 for wh in c["sizes"].values()), name


def test_cases_cover_what_the_issue_names():
    texts = {n: "\n".join(c["spec"]) for n, c in CASES.items()}
    assert any("!EC_" in t for t in texts.values())                                  # never touches
    assert any(s.count("|") >= 2 for t in texts.values() for s in t.splitlines())     # 3-literal rules
    assert any(len(c["sizes"]) >= 6 for c in CASES.values())                          # 6+ movable classes


@pytest.mark.parametrize("arg, said", [
    ("planned=none", "cannot be none"),
    ("recheck=on", "expected true or false"),
    ("nosuch=1", "expected K=V with K one of"),
    ("planned", "expected K=V"),
])
def test_bad_settings_are_refused_with_a_message(arg, said):
    r = subprocess.run([sys.executable, str(BENCH / "bench_fidelity.py"), "--set", arg, "--cases", "none"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and said in r.stderr and "Traceback" not in r.stderr


def test_settings_reach_every_conditional_method_and_keep_the_ablation():
    sys.path.insert(0, str(BENCH))
    import bench_fidelity as bf

    saved = {k: dict(v) for k, v in bf.METHODS.items()}
    try:
        bf._override(["thresholds=2,6,8", "planned=4", "max_length=2", "violations=1", "scene_floor=-3"])
        assert bf.METHODS["conditional"]["conditional"].violations == 1
        assert isinstance(bf.METHODS["conditional"]["conditional"].violations, int)
        assert bf.METHODS["conditional"]["conditional"].scene_floor == -3.0
        assert bf.METHODS["conditional"]["conditional"].thresholds == (2.0, 6.0, 8.0)
        assert bf.METHODS["conditional"]["max_length"] == 2
        assert bf.METHODS["cond-recheck"]["conditional"].recheck is False
        assert bf.METHODS["cond-recheck"]["conditional"].planned == 4
        assert "conditional" not in bf.METHODS["paper-N2"]
    finally:
        bf.METHODS.clear()
        bf.METHODS.update(saved)


def test_the_handwritten_suite_runs_and_reports_sparse_intent_in_json():
    r = subprocess.run([sys.executable, str(BENCH / "bench_fidelity.py"), "--suite", "handwritten", "--cases",
                        "fragile", "--methods", "paper-N2", "--inventories", "2", "--format", "json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    (row,) = json.loads(r.stdout)
    assert row["case"] == "fragile" and row["method"] == "paper-N2"
    assert 0 <= row["sparse_intent"] <= 1 and 0 <= row["intent"] <= 1 and 0 <= row["acceptance"] <= 1
