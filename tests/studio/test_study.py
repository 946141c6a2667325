"""The study's logic (``parcc.studio.study``) over a real SQLite file, without HTTP."""

from __future__ import annotations

import csv
import io
import subprocess
import sys

import pytest

import parcc
from parcc.studio import study
from parcc.studio.config import load_config
from parcc.studio.db import Database, Session
from parcc.studio.models import InferIn, PlanIn

from .conftest import scene


@pytest.fixture
def db(tmp_path) -> Database:
    return Database(tmp_path / "study.db")


@pytest.fixture
def cfg():
    return load_config(None)


def _session(db: Database, cfg, mode: str = "study", sid: str = "s1") -> Session:
    db.create_session(sid, "hash", mode, lambda counts: study.choose_group(cfg, counts))
    s = db.session(sid)
    assert isinstance(s, Session)
    return s


def _demos(db, cfg, s, n: int = 3, phase: str = "demonstration") -> None:
    for k in range(n):
        study.add_demonstration(db, cfg, s, phase, scene(2, x0=4 + k))


def test_the_study_module_needs_no_web_framework():
    code = "import sys, parcc.studio.study; sys.exit('fastapi' in sys.modules or 'starlette' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_a_session_is_a_frozen_row(db, cfg):
    s = _session(db, cfg)
    assert (s.id, s.mode, s.group, s.token_hash) == ("s1", "study", "A", "hash")
    with pytest.raises(AttributeError):
        s.group = "B"  # type: ignore[misc]
    assert db.session("nope") is None


@pytest.mark.parametrize("rule, counts, want", [
    ("balanced", {"A": 2, "B": 1}, "B"),
    ("balanced", {}, "A"),
    ("alternate", {"A": 1, "B": 1}, "A"),
    ("B", {"B": 9}, "B"),
])
def test_choose_group(rule, counts, want):
    assert study.choose_group(load_config({"study": {"assignment": rule}}), counts) == want


def test_demonstrations_are_checked_against_the_scene_rules_and_limits(db, cfg):
    s = _session(db, cfg)
    with pytest.raises(study.StudyError, match=r"^scene: .*positive"):
        study.add_demonstration(db, cfg, s, "training",
                                {**scene(1), "objects": [dict(scene(1)["objects"][2], width=-1)]})
    small = load_config({"limits": {"max_objects": 2}})
    with pytest.raises(study.StudyError, match=r"limits\.max_objects"):
        study.add_demonstration(db, small, s, "training", scene(2))
    assert db.demonstrations("s1") == []
    assert study.add_demonstration(db, cfg, s, "training", scene(2)) == db.demonstrations("s1")[0]["id"]
    assert study.session_info(db, s)["progress"]["demonstrations"] == {"training": 1}


def test_answers_with_rules(db, cfg):
    s = _session(db, cfg)
    with pytest.raises(study.StudyError, match="consent"):
        study.add_answer(db, cfg, s, "consent", False)
    study.add_answer(db, cfg, s, "consent", True)
    with pytest.raises(study.StudyError, match=r"^specification: 1:"):
        study.add_answer(db, cfg, s, "specification", "DR_N(R,")
    study.add_answer(db, cfg, s, "specification",
                     {"text": "DR_N(R, WallS)\nEC_N(G, WallS) | EC_N(G, G)", "mode": "text"})
    assert db.latest("answers", "s1", "specification")["value"] == {
        "text": "DR_N(R, WallS)\nEC_N(G, WallS) | EC_N(G, G)",
        "canonical": "DR_N(R, WallS)\nEC_N(G, G) | EC_N(G, WallS)",
        "mode": "text", "clauses": 2, "unknown_classes": [], "confirmed": False,
    }
    with pytest.raises(study.StudyError, match="'q2'"):
        study.add_answer(db, cfg, s, "likert", {"q1": 3, "q2": True, "q3": 3})
    # A study participant rates a comparison: none yet is a step out of order.
    with pytest.raises(study.OutOfOrder):
        study.add_answer(db, cfg, s, "likert", {"q1": 3, "q2": 3, "q3": 3})
    everyday = _session(db, cfg, "everyday", "s2")
    study.add_answer(db, cfg, everyday, "likert", {"q1": 3, "q2": 3, "q3": 3})
    assert study.export_session(db, everyday)["answers"][0]["value"] == {"q1": 3, "q2": 3, "q3": 3}


def test_validate_is_a_result_not_an_error(cfg):
    ok = study.validate(cfg, "DR_N(R, WallS)\nEC_N(X, G)", ["R", "G", "WallS"])
    assert ok["ok"] and ok["english"] == parcc.describe_lines(parcc.parse_spec("DR_N(R, WallS)\nEC_N(X, G)"))
    assert ok["warnings"] == ["unknown class 'X' (the classes are R, G, WallS)"]
    bad = study.validate(cfg, "DR_N(R, WallS)\nEC_N(G, WallS) |", None)
    assert not bad["ok"] and bad["error"]["line"] == 2
    with pytest.raises(study.StudyError, match=r"limits\.max_text_chars"):
        study.validate(cfg, "x" * (cfg.limits.max_text_chars + 1))


def test_infer_stores_its_result(db, cfg):
    s = _session(db, cfg, "everyday")
    with pytest.raises(study.StudyError, match="no demonstrations in phase 'demonstration'"):
        study.infer(db, cfg, s, InferIn())
    _demos(db, cfg, s)
    out = study.infer(db, cfg, s, InferIn(max_length=1))
    assert out["phase"] == "demonstration" and len(out["demonstrations"]) == 3
    assert out["nonspec_source"]["kind"] == "random"
    assert out["english"] == parcc.describe_lines(parcc.parse_spec(out["spec"]))
    assert [r["data"] for r in db.results("s1", "inference")] == [out]


@pytest.mark.parametrize("over, key, budget", [
    ({"limits": {"max_candidates": 1000}}, "limits.max_candidates", "1,000"),
    ({"inference": {"budget": 2000}}, "inference.budget", "2,000"),
])
def test_a_budget_overrun_names_the_studio_setting(db, over, key, budget):
    cfg = load_config(over)
    s = _session(db, cfg, "everyday")
    _demos(db, cfg, s)
    with pytest.raises(study.StudyError) as err:
        study.infer(db, cfg, s, InferIn(template="free", negation=True, max_length=4))
    msg = str(err.value)
    # Built from the error's numbers: the studio's key, not the CLI's flags.
    assert f"the studio's budget of {budget} ({key} in the studio config)" in msg and "'free'" in msg
    assert "--" not in msg
    assert db.results("s1") == []


def test_plan_checks_its_request_and_stores_the_plan(db, cfg):
    s = _session(db, cfg, "everyday")
    inventory = {"space": scene()["space"], "objects": [o for o in scene(2)["objects"] if o.get("fixed")] + [
        {"id": "R0", "class": "R", "width": 2, "height": 2}]}
    with pytest.raises(study.StudyError, match=r"limits\.max_plan_count"):
        study.plan(db, cfg, s, PlanIn(spec="DR_N(R, WallS)", objects=inventory, count=cfg.limits.max_plan_count + 1))
    with pytest.raises(study.StudyError, match=r"^spec: "):
        study.plan(db, cfg, s, PlanIn(spec="DR_N(R", objects=inventory))
    out = study.plan(db, cfg, s, PlanIn(spec="DR_N(R, WallS)", objects=inventory))
    assert out["status"] in ("optimal", "feasible")
    assert parcc.holds(parcc.parse("DR_N(R, WallS)"), parcc.Scene.from_dict(out["scenes"][0]))
    assert db.results("s1", "plan")[0]["data"]["scenes"] == out["scenes"]


def test_comparison_needs_the_specification_and_then_stands(db, cfg):
    s = _session(db, cfg)
    _demos(db, cfg, s)
    with pytest.raises(study.OutOfOrder, match="specification"):
        study.comparison(db, cfg, s)
    study.add_answer(db, cfg, s, "specification", "DR_N(R, WallS)")
    pair = study.comparison(db, cfg, s)
    assert set(pair) == {"left", "right"} and pair["left"]["scene"] and pair["right"]["scene"]
    assert study.comparison(db, cfg, s) == pair
    assert sorted(r["kind"] for r in db.results("s1")) == ["comparison", "inference"]
    study.add_answer(db, cfg, s, "likert", {"q1": 4, "q2": 2, "q3": 1})
    rated = db.latest("answers", "s1", "likert")["value"]
    assert rated["left"] == db.results("s1", "comparison")[0]["data"]["left"]


def test_export_csv_is_one_row_per_record(db, cfg):
    s = _session(db, cfg)
    _demos(db, cfg, s, 2)
    db.add_event("s1", "step", {"step": "training"})
    rows = list(csv.reader(io.StringIO(study.export_csv(db.export()))))
    assert tuple(rows[0]) == study.CSV_COLUMNS
    assert [r[4] for r in rows[1:]] == ["session", "demonstration", "demonstration", "event"]
    assert all(r[:3] == ["s1", "study", "A"] for r in rows[1:])
