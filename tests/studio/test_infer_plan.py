"""Inference, planning and the study's comparison step through the API.

These need ``parcc.infer`` and ``parcc.plan``; without them they skip.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from .conftest import ADMIN, error_text, new_session

pytest.importorskip("parcc.infer")
pytest.importorskip("parcc.plan")

import parcc  # noqa: E402
from parcc.infer import infer  # noqa: E402
from parcc.scene import Scene, scenes_from_json  # noqa: E402

ADMIN_H = {"Authorization": f"Bearer {ADMIN}"}
STATIC = Path(parcc.__file__).parent / "studio" / "static"
EXAMPLES = json.loads((STATIC / "default_examples.json").read_text())["scenes"]
TRUTH = parcc.load_spec(STATIC / "default_examples.spec")


def _post_all(client, sid, h, scenes, phase="demonstration"):
    for s in scenes:
        r = client.post(f"/api/sessions/{sid}/demonstrations", json={"phase": phase, "scene": s}, headers=h)
        assert r.status_code == 201


def test_default_examples_satisfy_the_default_spec():
    scenes = scenes_from_json(EXAMPLES)
    assert len(scenes) == 8 and all(parcc.holds(TRUTH, s) for s in scenes)


def test_infer_matches_the_library(client):
    sid, h, _ = new_session(client)
    _post_all(client, sid, h, EXAMPLES)
    r = client.post(f"/api/sessions/{sid}/infer", json={}, headers=h)
    assert r.status_code == 200, r.text
    got = r.json()
    # The studio's default inference is the paper's protocol (config "inference").
    want = infer(scenes_from_json(EXAMPLES), method="paper", max_length=2, seed=0).to_dict()
    assert got["spec"] == want["spec"] and got["candidates"] == want["candidates"]
    assert [c["clause"] for c in got["clauses"]] == [c["clause"] for c in want["clauses"]]
    assert got["english"] == parcc.describe_lines(parcc.parse(got["spec"]))
    assert got["nonspec_source"]["kind"] == "random"
    # the learned spec holds on every demonstration, but for at most the violation budget
    broken = sum(not parcc.holds(parcc.parse(got["spec"]), s) for s in scenes_from_json(EXAMPLES))
    assert broken <= (got["settings"]["violation_budget"] or 0)


def test_infer_needs_demonstrations_of_the_phase(client):
    sid, h, _ = new_session(client)
    r = client.post(f"/api/sessions/{sid}/infer", json={"phase": "demonstration"}, headers=h)
    assert r.status_code == 409 and "no demonstrations" in error_text(r)  # a state conflict: demonstrate first
    assert client.post(f"/api/sessions/{sid}/infer", json={}).status_code == 401


def test_group_b_uses_earlier_training_scenes(client):
    # Group A first (balanced assignment), with training scenes.
    a, ha, da = new_session(client, "study")
    assert da["group"] == "A"
    _post_all(client, a, ha, EXAMPLES[:4], phase="training")
    b, hb, db = new_session(client, "study")
    assert db["group"] == "B"
    _post_all(client, b, hb, EXAMPLES, phase="demonstration")
    got = client.post(f"/api/sessions/{b}/infer", json={}, headers=hb).json()
    assert got["nonspec_source"] == {"kind": "training", "groups": ["A"], "count": 4}
    want = infer(scenes_from_json(EXAMPLES), method="paper", max_length=2,
                 nonspec=scenes_from_json(EXAMPLES[:4])).to_dict()
    assert got["spec"] == want["spec"]
    # Group A itself samples random scenes.
    _post_all(client, a, ha, EXAMPLES, phase="demonstration")
    assert client.post(f"/api/sessions/{a}/infer", json={}, headers=ha).json()["nonspec_source"]["kind"] == "random"


def test_bayes_reads_earlier_training_scenes_as_unprompted_arrangements(client):
    a, ha, _ = new_session(client, "study")
    _post_all(client, a, ha, EXAMPLES[:4], phase="training")
    b, hb, _ = new_session(client, "study")
    _post_all(client, b, hb, EXAMPLES, phase="demonstration")
    got = client.post(f"/api/sessions/{b}/infer", json={"method": "bayes", "nonspec": "training"}, headers=hb)
    assert got.status_code == 200, got.text
    got = got.json()
    assert got["nonspec_source"] == {"kind": "training", "groups": ["A"], "count": 4}
    want = infer(scenes_from_json(EXAMPLES), nonspec=scenes_from_json(EXAMPLES[:4]), progress=False).to_dict()
    assert got["spec"] == want["spec"] and got["preferences"] == want["preferences"]
    assert "4 unprompted arrangements" in got["settings"]["nonspec"]


def test_a_sessions_own_unprompted_arrangements_are_read_as_its_habits(client):
    """``nonspec: 'mine'``: the session's phase-'unprompted' arrangements, as the library's ``nonspec=``."""
    sid, h, _ = new_session(client)
    _post_all(client, sid, h, EXAMPLES)
    r = client.post(f"/api/sessions/{sid}/infer", json={"method": "bayes", "nonspec": "mine"}, headers=h)
    assert r.status_code == 409 and "no arrangements of phase 'unprompted'" in error_text(r)
    assert r.json()["detail"][0]["loc"] == ["body", "nonspec"]
    _post_all(client, sid, h, EXAMPLES[:4], phase="unprompted")
    got = client.post(f"/api/sessions/{sid}/infer", json={"method": "bayes", "nonspec": "mine"}, headers=h)
    assert got.status_code == 200, got.text
    got = got.json()
    assert got["nonspec_source"] == {"kind": "mine", "phase": "unprompted", "count": 4}
    assert len(got["demonstrations"]) == 8          # the unprompted ones are not demonstrations
    want = infer(scenes_from_json(EXAMPLES), nonspec=scenes_from_json(EXAMPLES[:4]), progress=False).to_dict()
    assert got["spec"] == want["spec"] and got["preferences"] == want["preferences"]
    # arrangements that keep every rule, given as unprompted: the rules look like habits
    assert got["preferences"] and all("unprompted" in p for p in got["preferences"])
    # the other methods read them as their non-specification scenes
    paper = client.post(f"/api/sessions/{sid}/infer", json={"method": "paper", "nonspec": "mine"}, headers=h).json()
    want = infer(scenes_from_json(EXAMPLES), method="paper", max_length=2,
                 nonspec=scenes_from_json(EXAMPLES[:4])).to_dict()
    assert paper["spec"] == want["spec"] and paper["nonspec_source"]["kind"] == "mine"


def test_plan_endpoint(client):
    sid, h, _ = new_session(client)
    inv = dict(EXAMPLES[0])
    inv["objects"] = [o if o.get("fixed") else {k: v for k, v in o.items() if k not in ("x", "y")}
                      for o in inv["objects"]]
    text = parcc.to_text(TRUTH)
    r = client.post(f"/api/sessions/{sid}/plan", json={"spec": text, "objects": inv, "count": 2}, headers=h)
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["status"] in ("feasible", "optimal") and 1 <= len(out["scenes"]) <= 2
    for s in out["scenes"]:
        sc = Scene.from_dict(s)
        assert parcc.holds(TRUTH, sc)
        assert sorted(o.cls for o in sc.objects) == sorted(o["class"] for o in inv["objects"])
    bad = client.post(f"/api/sessions/{sid}/plan", json={"spec": "DR_N(R, G) |", "objects": inv}, headers=h)
    assert bad.status_code == 422 and "1:" in error_text(bad)
    worse = client.post(f"/api/sessions/{sid}/plan", json={"spec": text, "objects": {"space": {}, "objects": []}},
                        headers=h)
    assert worse.status_code == 422 and "objects" in error_text(worse)
    infeasible = client.post(f"/api/sessions/{sid}/plan", json={"spec": "EC_S(R, G)\nDR_N(R, G)", "objects": inv},
                             headers=h).json()
    assert infeasible["status"] == "infeasible" and infeasible["scenes"] == []
    assert out["absent_classes"] == []
    # Classes the specification names and the inventory lacks (a misspelt name, or another inventory's): named.
    vacuous = client.post(f"/api/sessions/{sid}/plan", json={"spec": "DR_N(Apple, R)\nDR_S(R, Can)", "objects": inv},
                          headers=h).json()
    assert vacuous["status"] == "feasible" and vacuous["absent_classes"] == ["Apple", "Can"]
    # a grid too fine for the planner is named as such, without the command line's --resolution
    huge = {"space": {"xmin": 0, "ymin": 0, "xmax": 1e6, "ymax": 1e6},
            "objects": [{"class": "R", "width": 0.001, "height": 0.001}]}
    r = client.post(f"/api/sessions/{sid}/plan", json={"spec": "DR_N(R, R)", "objects": huge}, headers=h)
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "objects"]
    assert "more than 20000 cells" in error_text(r) and "--resolution" not in error_text(r)


def test_comparison_and_likert_record_the_sides(client):
    sid, h, _ = new_session(client, "study")
    _post_all(client, sid, h, EXAMPLES)
    assert client.post(f"/api/sessions/{sid}/comparison", headers=h).status_code == 409  # no Φ_S yet
    client.post(f"/api/sessions/{sid}/answers",
                json={"key": "specification", "value": {"text": "DR_N(R, WallS)", "mode": "text"}}, headers=h)
    r = client.post(f"/api/sessions/{sid}/comparison", headers=h)
    assert r.status_code == 200, r.text
    pair = r.json()
    assert set(pair) == {"left", "right"} and pair["left"]["scene"] and pair["right"]["scene"]
    again = client.post(f"/api/sessions/{sid}/comparison", headers=h).json()
    assert again == pair  # not re-randomised on reload
    results = client.get(f"/api/sessions/{sid}/export", headers=h).json()["results"]
    comp = [x for x in results if x["kind"] == "comparison"]
    assert len(comp) == 1
    c = comp[0]["data"]
    assert {c["left"], c["right"]} == {"C_D", "C_S"}
    assert pair["left"]["scene"] == c[c["left"]]["scene"]
    phi_d = parcc.parse(c["phi_d"])
    assert parcc.holds(phi_d, Scene.from_dict(c["C_D"]["scene"]))
    assert parcc.holds(parcc.parse("DR_N(R, WallS)"), Scene.from_dict(c["C_S"]["scene"]))
    assert c["phi_s"] == "DR_N(R, WallS)"
    r = client.post(f"/api/sessions/{sid}/answers", json={"key": "likert", "value": {"q1": 5, "q2": 2, "q3": 1}},
                    headers=h)
    assert r.status_code == 201
    lik = client.get(f"/api/sessions/{sid}/answers", headers=h).json()[-1]["value"]
    assert lik == {"q1": 5, "q2": 2, "q3": 1, "left": c["left"], "comparison": comp[0]["id"]}
    # The first rating stands, as the first comparison does: a second is a conflict.
    r = client.post(f"/api/sessions/{sid}/answers", json={"key": "likert", "value": {"q1": 1, "q2": 1, "q3": 1}},
                    headers=h)
    assert r.status_code == 409 and "already rated" in error_text(r)


def test_sides_are_randomised(tmp_path):
    from fastapi.testclient import TestClient

    from parcc.studio.app import create_app

    lefts = set()
    with TestClient(create_app(tmp_path / "r.db", admin_token=ADMIN)) as c:
        for _ in range(12):
            sid, h, _ = new_session(c, "study")
            _post_all(c, sid, h, EXAMPLES[:3])
            c.post(f"/api/sessions/{sid}/answers", json={"key": "specification", "value": "DR_N(G, WallS)"}, headers=h)
            assert c.post(f"/api/sessions/{sid}/comparison", headers=h).status_code == 200
        data = c.get("/api/admin/export", headers=ADMIN_H).json()
    lefts = [next(r["data"]["left"] for r in s["results"] if r["kind"] == "comparison") for s in data["sessions"]]
    assert set(lefts) == {"C_D", "C_S"}  # 12 fair coin flips: all-equal has probability 1/2048


def test_comparison_survives_a_spec_without_arrangements(client):
    sid, h, _ = new_session(client, "study")
    _post_all(client, sid, h, EXAMPLES[:3])
    # Contradictory: no arrangement, not even softly for every clause; the
    # step still completes and says so instead of blocking the participant.
    client.post(f"/api/sessions/{sid}/answers", json={"key": "specification", "value": "EC_S(R, G)\nDR_N(R, G)"},
                headers=h)
    r = client.post(f"/api/sessions/{sid}/comparison", headers=h)
    assert r.status_code == 200, r.text
    results = client.get(f"/api/sessions/{sid}/export", headers=h).json()["results"]
    comp = next(x for x in results if x["kind"] == "comparison")["data"]
    assert comp["C_S"]["soft"] is True
    assert comp["C_S"]["scene"] is None or not parcc.holds(parcc.parse("EC_S(R, G)\nDR_N(R, G)"),
                                                           Scene.from_dict(comp["C_S"]["scene"]))
    r = client.post(f"/api/sessions/{sid}/answers", json={"key": "likert", "value": {"q1": 1, "q2": 1, "q3": 3}},
                    headers=h)
    assert r.status_code == 201
