"""Generated fidelity cases: families, styles and noise do what they say (real planner, real evaluator)."""

from __future__ import annotations

import json
import math
import random
import subprocess
import sys
from pathlib import Path

import pytest

from parcc import holds, validate_scene
from parcc.fidelity import families as fam
from parcc.fidelity import styles
from parcc.fidelity.domains import DOMAINS
from parcc.fidelity.generate import STYLE_NAMES, _largest, demonstrate, generate_case
from parcc.fidelity.report import calibration, summarise
from parcc.logic.ast import Spec
from parcc.logic.parser import parse_spec
from parcc.logic.printer import to_text
from parcc.plan import plan

BENCH = Path(__file__).resolve().parents[2] / "bench" / "bench_fidelity.py"


def _draft(domain: str, family: str, seed: int) -> fam.Draft | None:
    """A small draft (3 classes, 1–2 objects of up to 2 × 2) with ``family`` applied, then the defaults."""
    rng = random.Random(f"{family}:{seed}")
    classes = ["A", "B", "C"]
    d = fam.Draft(DOMAINS[domain](), classes, {c: (rng.randint(1, 2), rng.randint(1, 2)) for c in classes},
                  {c: (1, 2) for c in classes})
    if not fam.FAMILIES[family](d, rng):
        return None
    fam.locate_default(d)
    return d


CASES = [(dom, f) for dom, mk in DOMAINS.items() for f in mk().families]


@pytest.mark.parametrize("domain, family", CASES)
def test_each_familys_truths_are_satisfiable_and_demonstrated(domain, family):
    made = 0
    for seed in range(6):
        d = _draft(domain, family, seed)
        if d is None:
            continue
        made += 1
        truth = parse_spec(d.text())
        assert truth.clauses
        p = plan(truth, _largest(d.domain.template, d.sizes, d.counts), seed=seed, time_limit=60, effort=0)
        assert p.ok, (family, d.text(), p.message)
        inv = _largest(d.domain.template, d.sizes, d.counts)
        demo = styles.sequential(truth, [inv], seed)[0]
        assert holds(truth, demo)
    assert made >= 3, f"{family} applied to only {made} of 6 drafts"


@pytest.mark.parametrize("style", STYLE_NAMES)
def test_each_styles_scenes_satisfy_the_truth(style):
    for seed in (1, 2):
        c = generate_case(seed, style=style, demos=3)
        assert c.style == style and len(c.demos) == 3
        assert all(holds(c.truth, d) for d in c.demos)
        moving = {o.id for d in c.demos for o in d.objects if not o.fixed}
        if style != "jittered":   # jittered touching objects may overlap by up to 0.2, as from a detector
            assert all(not [p for p in validate_scene(d).overlaps if p[0] in moving or p[1] in moving]
                       for d in c.demos)
        if style == "jittered":
            assert all(d.tolerance == styles.JITTER_TOLERANCE for d in c.demos)
        if c.base_style == "tidy":
            assert len(c.null) == 5 and {o.cls for n in c.null for o in n.objects} == \
                {o.cls for d in c.demos for o in d.objects}
        if style == "uniform":
            assert len(c.mixing) == 3 and all(m.acceptance > 0 for m in c.mixing)


def test_cases_are_reproducible_and_the_truth_does_not_depend_on_the_style():
    a, b = generate_case(4, demos=3), generate_case(4, demos=3)
    assert to_text(a.truth) == to_text(b.truth)
    assert [d.to_dict() for d in a.demos] == [d.to_dict() for d in b.demos]
    assert to_text(generate_case(4, style="tidy", demos=3).truth) == to_text(a.truth)
    assert 1 <= len(a.families) <= 5 and 2 <= len(a.sizes) <= 7
    assert all(1 <= lo <= hi <= 5 for lo, hi in a.counts.values())


@pytest.mark.parametrize("style", STYLE_NAMES)
def test_a_case_is_demonstrated_again_under_another_truth_with_the_same_streams(style):
    c = generate_case(3, style=style, demos=3, noise="move")
    # under its own truth: its demonstrations before noise, object for object
    assert [d.to_dict() for d in demonstrate(c, c.truth)] == [d.to_dict() for d in c.clean]
    # under a truth without its first statement: the same inventories, kept to the rest
    rest = parse_spec("\n".join(to_text(c.truth).splitlines()[1:]))
    again = demonstrate(c, rest)
    assert [sorted(o.id for o in d.objects) for d in again] == [sorted(o.id for o in d.objects) for d in c.clean]
    assert all(holds(rest, d) for d in again)
    # under no rules at all the person keeps none of the truth's (this case's truth is not a style's habit)
    assert not any(holds(c.truth, d) for d in demonstrate(c, Spec(())))


def test_noise_kinds():
    c = generate_case(6, style="projection", demos=8, noise="move")
    assert sum(not holds(c.truth, d) for d in c.demos) == 1
    assert all(holds(c.truth, d) for d in c.clean)
    c = generate_case(6, style="projection", demos=8, noise="two")
    assert sum(not holds(c.truth, d) for d in c.demos) == 2
    c = generate_case(6, style="projection", demos=8, noise="missing")
    assert sum(len(d.objects) for d in c.demos) == sum(len(d.objects) for d in c.clean) - 1
    c = generate_case(6, style="projection", demos=8, noise="extra")
    assert sum(len(d.objects) for d in c.demos) == sum(len(d.objects) for d in c.clean) + 1
    assert all(not validate_scene(d).overlaps for d in c.demos)


def test_summaries_and_calibration():
    rows = [{"method": "m", "style": "s", "families": ["a", "b"], "intent": i / 10, "acceptance": 1.0,
             "sparse_intent": 0.5, "seconds": 1.0} for i in range(11)]
    (all_,) = summarise(rows, ("method",))
    assert all_.n == 11 and all_.stats["intent"] == pytest.approx((0.5, 0.1, 0.0))
    per = summarise(rows, ("method", "families"))
    assert [s.key for s in per] == [("m", "a"), ("m", "b")] and all(s.n == 11 for s in per)
    cal = calibration([("m", 0.95, True)] * 9 + [("m", 0.91, False), ("m", 0.05, False)])
    assert cal["m"] == [(0.0, pytest.approx(0.1), 1, 0.0), (pytest.approx(0.9), 1.0, 10, pytest.approx(0.9))]


def test_the_bench_writes_one_json_object_per_case_and_method(tmp_path):
    r = subprocess.run([sys.executable, str(BENCH), "--generated", "--seeds", "3", "--methods", "paper-N2,bayes+truth",
                        "--inventories", "2", "--format", "json"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert [x["method"] for x in rows] == ["paper-N2", "bayes+truth"]
    # begun at the truth: what of it pays its prior is a part of it, measured on its own
    truth, kept = set(rows[1]["truth"].splitlines()), set(rows[1]["truth_kept"].splitlines())
    assert kept and kept <= truth and 0.0 <= rows[1]["truth_kept_intent"] <= 1.0
    (tmp_path / "rows.json").write_text(r.stdout)
    report = subprocess.run([sys.executable, str(BENCH), "--from", str(tmp_path / "rows.json")], capture_output=True,
                            text=True, timeout=60)
    assert report.returncode == 0 and "truth-kept" in report.stdout, report.stderr
    for k in ("seed", "style", "families", "demos", "noise", "method", "intent", "acceptance", "sparse_intent",
              "seconds"):
        assert k in rows[0]
    assert rows[0]["seed"] == 3 and rows[0]["style"] == STYLE_NAMES[3] and rows[0]["demos"] == 8
    # one entry per output clause, each saying whether the truth's arrangements keep it
    entries = rows[0]["kept"]
    assert sorted(k[0] for k in entries) == sorted(x for x in rows[0]["inferred"].splitlines() if x.strip())
    assert all(isinstance(k[-1], bool) and 0.0 <= k[2] <= 1.0 for k in entries)


def test_the_identifiability_bench_replays_each_statement_without_it(tmp_path):
    bench = BENCH.with_name("bench_identify.py")
    out = tmp_path / "rows.json"
    r = subprocess.run([sys.executable, str(bench), "--seeds", "6", "--out", str(out)], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rows = json.loads(out.read_text())
    c = generate_case(6)
    stated = [c for r in rows for c in r["statement"]]
    assert sorted(stated) == sorted(str(x) for x in c.truth.clauses)      # every clause, in one statement
    for row in rows:
        assert 0 <= row["kept_without"] <= row["n"] == 8
        assert row["E"] == pytest.approx(-8 * math.log((row["kept_without"] + 0.5) / 9), abs=1e-3)
    lines = r.stdout.splitlines()
    assert any("kept by all without" in x for x in lines)
    # the summary over styles counts every statement measured
    assert sum(int(x.split()[2]) for x in lines if x.startswith("all ")) == len(rows)
