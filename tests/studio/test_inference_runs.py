"""Inference in the studio (issue 17, bugs 6 and 9): one run at a time per
session, its progress, a cancel that stops it, and the negation switch."""

from __future__ import annotations

import threading
import time

import pytest

from .conftest import error_text, new_session
from .test_infer_plan import EXAMPLES  # skips without infer/plan

SLOW = {"method": "conditional", "max_length": 3}  # several seconds for the 8 examples


def _with_examples(client):
    sid, h, _ = new_session(client)
    for s in EXAMPLES:
        assert client.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "demonstration", "scene": s},
                           headers=h).status_code == 201
    return sid, h


def _start(client, sid, h, body):
    """POST /infer on a thread; returns (thread, box for the response)."""
    box: dict = {}

    def go():
        box["r"] = client.post(f"/api/sessions/{sid}/infer", json=body, headers=h)
        box["at"] = time.monotonic()

    t = threading.Thread(target=go)
    t.start()
    return t, box


def _wait_running(client, sid, h, timeout=20.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        p = client.get(f"/api/sessions/{sid}/infer/progress", headers=h).json()
        if p["running"]:
            return p
        time.sleep(0.05)
    raise AssertionError("the inference never showed as running")


def test_one_inference_at_a_time_per_session_with_progress_and_cancel(client):
    sid, h = _with_examples(client)
    assert client.get(f"/api/sessions/{sid}/infer/progress", headers=h).json() == {"running": False}
    t, box = _start(client, sid, h, SLOW)
    try:
        _cancel_and_check(client, sid, h, box, t)
    finally:  # never leave the run going when an assertion fails
        client.post(f"/api/sessions/{sid}/infer/cancel", headers=h)
        t.join(60)
    # And the session can infer again.
    again = client.post(f"/api/sessions/{sid}/infer", json={"method": "paper"}, headers=h)
    assert again.status_code == 200, again.text


def _cancel_and_check(client, sid, h, box, t):
    p = _wait_running(client, sid, h)
    assert p["stage"] and p["seconds"] >= 0 and p["cancelled"] is False
    # A double click: the second request is refused while the first runs.
    second = client.post(f"/api/sessions/{sid}/infer", json=SLOW, headers=h)
    assert second.status_code == 409 and second.json()["detail"][0]["type"] == "running"
    assert "already running" in error_text(second)
    # Another session is not held up by this one's run.
    other, h2, _ = new_session(client)
    assert client.get(f"/api/sessions/{other}/infer/progress", headers=h2).json() == {"running": False}
    # Progress moves on while it runs.
    time.sleep(1.0)
    later = client.get(f"/api/sessions/{sid}/infer/progress", headers=h).json()
    assert later["running"] and later["seconds"] >= p["seconds"]
    cancelled_at = time.monotonic()
    c = client.post(f"/api/sessions/{sid}/infer/cancel", headers=h)
    assert c.status_code == 200 and c.json()["cancelled"] is True
    t.join(30)
    r = box["r"]
    assert r.status_code == 409 and r.json()["detail"][0]["type"] == "cancelled", r.text
    # Stopped for real: soon after the cancel, not when the run would have ended.
    assert box["at"] - cancelled_at < 4.0
    assert client.get(f"/api/sessions/{sid}/infer/progress", headers=h).json() == {"running": False}
    assert client.get(f"/api/sessions/{sid}/export", headers=h).json()["results"] == []  # nothing stored
    nothing = client.post(f"/api/sessions/{sid}/infer/cancel", headers=h)
    assert nothing.status_code == 409 and "no inference" in error_text(nothing)


def test_the_negation_switch_acts_on_the_conditional_method(client):
    sid, h = _with_examples(client)
    url = f"/api/sessions/{sid}/infer"
    on = client.post(url, json={**SLOW, "negation": True}, headers=h).json()
    off = client.post(url, json={**SLOW, "negation": False}, headers=h).json()
    assert any(c["clause"].startswith("!") for c in on["clauses"]), on["spec"]
    assert not any("!" in c["clause"] for c in off["clauses"]), off["spec"]
    assert on["settings"]["negation"] is True and off["settings"]["negation"] is False


def test_the_comparison_is_the_sessions_one_run_too(tmp_path):
    """The comparison step's inference and planning are guarded like /infer: a second
    request while it runs is 409 'running', its progress is readable, and a cancel
    stops it with nothing stored; the next request makes the comparison."""
    from fastapi.testclient import TestClient

    from parcc.studio.app import create_app

    from .conftest import ADMIN

    app = create_app(tmp_path / "c.db", admin_token=ADMIN, config={"inference": SLOW | {"template": "paper"}})
    with TestClient(app) as client:
        sid, h, _ = new_session(client, "study")
        url = f"/api/sessions/{sid}"
        client.post(f"{url}/answers", json={"key": "consent", "value": True}, headers=h)
        for s in EXAMPLES:
            assert client.post(f"{url}/demonstrations", json={"phase": "demonstration", "scene": s},
                               headers=h).status_code == 201
        assert client.post(f"{url}/answers", json={"key": "specification", "value": "DR_N(R, WallS)"},
                           headers=h).status_code == 201
        box: dict = {}

        def go():
            box["r"] = client.post(f"{url}/comparison", headers=h)
            box["at"] = time.monotonic()

        t = threading.Thread(target=go)
        t.start()
        try:
            p = _wait_running(client, sid, h)
            assert p["stage"]
            second = client.post(f"{url}/comparison", headers=h)
            assert second.status_code == 409 and second.json()["detail"][0]["type"] == "running", second.text
            infer = client.post(f"{url}/infer", json={"method": "paper"}, headers=h)
            assert infer.status_code == 409 and infer.json()["detail"][0]["type"] == "running"
            cancelled_at = time.monotonic()
            assert client.post(f"{url}/infer/cancel", headers=h).status_code == 200
            t.join(60)
        finally:
            client.post(f"{url}/infer/cancel", headers=h)
            t.join(60)
        r = box["r"]
        assert r.status_code == 409 and r.json()["detail"][0]["type"] == "cancelled", r.text
        assert box["at"] - cancelled_at < 4.0
        assert client.get(f"{url}/export", headers=h).json()["results"] == []  # nothing stored
        done = client.post(f"{url}/comparison", headers=h)
        assert done.status_code == 200, done.text
        assert set(done.json()) == {"left", "right"}
        kinds = [r["kind"] for r in client.get(f"{url}/export", headers=h).json()["results"]]
        assert kinds == ["inference", "comparison"]


def test_withdrawing_while_the_comparison_runs_stops_it_and_stores_nothing(tmp_path):
    """A participant who withdraws on the 'Please wait' page: the run is cancelled, no 500,
    and nothing is written for the deleted session."""
    from fastapi.testclient import TestClient

    from parcc.studio.app import create_app

    from .conftest import ADMIN

    app = create_app(tmp_path / "w.db", admin_token=ADMIN, config={"inference": SLOW | {"template": "paper"}})
    with TestClient(app, raise_server_exceptions=False) as client:
        sid, h, created = new_session(client, "study")
        url = f"/api/sessions/{sid}"
        client.post(f"{url}/answers", json={"key": "consent", "value": True}, headers=h)
        for s in EXAMPLES:
            client.post(f"{url}/demonstrations", json={"phase": "demonstration", "scene": s}, headers=h)
        client.post(f"{url}/answers", json={"key": "specification", "value": "DR_N(R, WallS)"}, headers=h)
        box: dict = {}
        t = threading.Thread(target=lambda: box.setdefault("r", client.post(f"{url}/comparison", headers=h)))
        t.start()
        try:
            _wait_running(client, sid, h)
            at = time.monotonic()
            w = client.post("/api/withdraw", json={"code": created["code"]})
            assert w.status_code == 200, w.text
        finally:
            t.join(60)
        r = box["r"]
        assert r.status_code in (404, 409) and r.json()["detail"][0]["type"] in ("cancelled", "not_found"), r.text
        assert time.monotonic() - at < 4.0
        admin = {"Authorization": f"Bearer {ADMIN}"}
        export = client.get("/api/admin/export", headers=admin).json()
        assert export["sessions"] == [] and len(export["withdrawals"]) == 1


def test_a_result_for_a_session_withdrawn_meanwhile_is_a_404_not_a_500(tmp_path):
    from parcc.studio import study
    from parcc.studio.config import load_config
    from parcc.studio.db import Database
    from parcc.studio.models import PlanIn

    from .conftest import scene

    db, cfg = Database(tmp_path / "g.db"), load_config(None)
    created = study.create_session(db, cfg, "h", "s1", "study", {}, None)
    stale = db.session("s1")  # the request's session, read before the withdrawal
    study.withdraw(db, created["code"])
    request = PlanIn.model_validate({"spec": "DR_N(R, WallS)", "objects": scene(1)})
    with pytest.raises(study.NotFound, match="withdrawn while its planning ran"):
        study.plan(db, cfg, stale, request)
    assert db.results("s1") == []


# -- the bayes method (the library's default, the workbench's since issue 14) ------------------

NEVER = ("!EC_N", "!EC_S", "!EC_E", "!EC_W")


def test_the_bayes_method_is_accepted_and_its_options_act(client):
    from parcc.infer import infer
    from parcc.scene import scenes_from_json

    sid, h = _with_examples(client)
    url = f"/api/sessions/{sid}/infer"
    on = client.post(url, json={"method": "bayes"}, headers=h)
    assert on.status_code == 200, on.text
    on = on.json()
    # The bayes method's own defaults, not the config's paper protocol (max_length 2, no negation).
    assert on["settings"]["method"] == "bayes" and on["settings"]["max_length"] == 3
    assert on["nonspec_source"]["kind"] == "none"
    assert on["spec"] == infer(scenes_from_json(EXAMPLES), method="bayes").to_dict()["spec"]
    # "never touches" hypotheses are judged (the default examples keep none of them: their contacts are the
    # rules', and a habit of touching is not what they show)
    scored = infer(scenes_from_json(EXAMPLES), method="bayes").scored
    assert any(str(s.clause).startswith(NEVER) for s in scored)
    # negation off: no "never touches" rule is even considered.
    off = client.post(url, json={"method": "bayes", "negation": False}, headers=h).json()
    assert off["settings"]["negation"] is False and on["settings"]["negation"] is True
    assert not any("!" in c["clause"] for c in off["clauses"]), off["spec"]
    assert off["candidates"] < on["candidates"]
    # max_length and template act too.
    short = client.post(url, json={"method": "bayes", "max_length": 1}, headers=h).json()
    assert short["settings"]["max_length"] == 1 and not any("|" in c["clause"] for c in short["clauses"])
    strict = client.post(url, json={"method": "bayes", "template": "strict"}, headers=h).json()
    assert strict["settings"]["template"] == "strict" and strict["spec"] != on["spec"]
    for c in strict["clauses"]:  # strict: the literals of a clause share their target class
        assert len({lit.split(", ")[1] for lit in c["clause"].split(" | ")}) == 1, c["clause"]


def test_the_bayes_method_refuses_random_non_specification_scenes(client):
    sid, h = _with_examples(client)
    r = client.post(f"/api/sessions/{sid}/infer", json={"method": "bayes", "nonspec": "random"}, headers=h)
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "nonspec"], r.text
    assert "draws no random scenes" in error_text(r)


def test_the_bayes_method_without_training_scenes_says_it_ran_without_them(client):
    sid, h = _with_examples(client)
    r = client.post(f"/api/sessions/{sid}/infer", json={"method": "bayes", "nonspec": "training"}, headers=h)
    assert r.status_code == 200, r.text
    assert "ran without them" in str(r.json()), r.json()


def test_a_bayes_run_shows_its_stages_and_a_cancel_stops_it(client):
    sid, h, _ = new_session(client)
    for s in EXAMPLES * 12:  # 96 demonstrations: over a second of bayes's search on this machine
        assert client.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "demonstration", "scene": s},
                           headers=h).status_code == 201
    t, box = _start(client, sid, h, {"method": "bayes"})
    try:
        # The search reports its rounds (a stage only its checkpoints report) ...
        deadline = time.monotonic() + 30
        while not (p := client.get(f"/api/sessions/{sid}/infer/progress", headers=h).json()).get(
                "stage", "").startswith("round") and time.monotonic() < deadline:
            assert "r" not in box, "the run ended before its search showed a round"
            time.sleep(0.02)
        assert p["stage"].startswith("round 1") and p["total"] > 0, p
        second = client.post(f"/api/sessions/{sid}/infer", json={"method": "bayes"}, headers=h)
        assert second.status_code == 409 and second.json()["detail"][0]["type"] == "running"
        # ... and stops within a second or two of the cancel, mid-search.
        cancelled_at = time.monotonic()
        assert client.post(f"/api/sessions/{sid}/infer/cancel", headers=h).status_code == 200
        t.join(30)
    finally:
        client.post(f"/api/sessions/{sid}/infer/cancel", headers=h)
        t.join(60)
    r = box["r"]
    assert r.status_code == 409 and r.json()["detail"][0]["type"] == "cancelled", r.text
    assert box["at"] - cancelled_at < 2.0
    assert client.get(f"/api/sessions/{sid}/export", headers=h).json()["results"] == []
