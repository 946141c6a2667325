"""What a study operator needs (issue #17): consent text, recruitment ids, withdrawal,
progress, completion, balancing by completed sessions, exports in ISO 8601."""

from __future__ import annotations

import csv
import io
import sqlite3
from datetime import datetime

import pytest

from parcc.studio import study
from parcc.studio.config import load_config
from parcc.studio.db import MIGRATIONS, Database, GroupCounts
from parcc.studio.markdown import markdown_tree

from .conftest import ADMIN, error_text, scene

ADMIN_H = {"Authorization": f"Bearer {ADMIN}"}

#: A short study: consent, one description, the end.
SHORT = {"study": {"steps": [{"kind": "consent"}, {"kind": "description", "minutes": 5}, {"kind": "thanks"}],
                   "recruitment": {"id_parameter": "PROLIFIC_PID", "completion_code": "C0DE42",
                                   "completion_url": "https://example.org/done?cc=C0DE42"}}}


@pytest.fixture
def short(tmp_path):
    from fastapi.testclient import TestClient

    from parcc.studio.app import create_app

    with TestClient(create_app(tmp_path / "short.db", admin_token=ADMIN, config=SHORT)) as c:
        yield c


def _start(c, **body):
    r = c.post("/api/sessions", json={"mode": "study", **body})
    assert r.status_code == 201, r.text
    d = r.json()
    return d, {"Authorization": f"Bearer {d['token']}"}


def _iso(text: str) -> datetime:
    t = datetime.fromisoformat(text)
    assert t.tzinfo is not None, text
    return t


# ------------------------------------------------------------------------------
# Consent text


def test_consent_text_is_safe_markdown_with_paragraphs_and_links():
    tree = markdown_tree("First *paragraph*.\n\nSee [the sheet](https://example.org/s) or "
                         "[this](javascript:alert(1)) <script>alert(2)</script>\n\n- one\n- two")
    assert tree[0] == ["p", {}, "First ", ["em", {}, "paragraph"], "."]
    second = tree[1]
    assert second[0] == "p" and ["a", {"href": "https://example.org/s"}, "the sheet"] in second
    # A javascript: link is no link, and raw HTML stays text.
    assert not any(isinstance(n, list) and n[0] == "a" and "javascript" in n[1].get("href", "") for n in second)
    assert any(isinstance(n, str) and "<script>alert(2)</script>" in n for n in second)
    assert tree[2] == ["ul", {}, ["li", {}, "one"], ["li", {}, "two"]]
    # Headings sit below the page's own h1; relative links lose the link.
    assert markdown_tree("# Title\n\n[x](/admin)") == [["h2", {}, "Title"], ["p", {}, "x"]]


def test_config_serves_the_consent_tree_and_hides_the_completion_code(short):
    cfg = short.get("/api/config").json()
    assert cfg["study"]["consent"] and cfg["study"]["consent"][0][0] == "p"
    assert cfg["study"]["recruitment"] == {"id_parameter": "PROLIFIC_PID", "required": False}
    assert "C0DE42" not in short.get("/api/config").text
    assert [s["minutes"] for s in cfg["study"]["steps"]] == [1, 5, 0]


# ------------------------------------------------------------------------------
# Recruitment ids, completion


def test_one_session_per_participant_id(short):
    d, _ = _start(short, participant="5f1a2b")
    r = short.post("/api/sessions", json={"mode": "study", "participant": "5f1a2b"})
    assert r.status_code == 409 and r.json()["detail"][0]["type"] == "duplicate_participant"
    assert r.json()["detail"][0]["loc"] == ["body", "participant"] and "'5f1a2b'" in error_text(r)
    _start(short, participant="other")  # another id is fine
    # Any session may carry a recruitment id; it is still one session per id.
    assert short.post("/api/sessions", json={"mode": "everyday", "participant": "x"}).status_code == 201
    assert short.post("/api/sessions", json={"mode": "study", "participant": "x"}).status_code == 409
    r = short.post("/api/sessions", json={"mode": "study", "participant": "has space"})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "participant"]
    exp = short.get("/api/admin/export", headers=ADMIN_H).json()
    assert {s["participant"] for s in exp["sessions"]} == {"5f1a2b", "other", "x"}


def test_a_required_participant_id(tmp_path):
    from fastapi.testclient import TestClient

    from parcc.studio.app import create_app

    config = {"study": {"recruitment": {"required": True, "id_parameter": "PID"}}}
    with TestClient(create_app(tmp_path / "r.db", admin_token=ADMIN, config=config)) as c:
        r = c.post("/api/sessions", json={"mode": "study"})
        assert r.status_code == 422 and "?PID=" in error_text(r)
        _start(c, participant="p1")
        assert c.post("/api/sessions", json={"mode": "everyday"}).status_code == 201


def test_steps_progress_and_completion(short):
    d, h = _start(short, participant="p1")
    sid = d["id"]
    info = short.get(f"/api/sessions/{sid}", headers=h).json()
    assert info["step"] == {"index": 0, "number": 1, "of": 2, "kind": "consent", "minutes_left": 6}
    r = short.post(f"/api/sessions/{sid}/complete", headers=h)
    assert r.status_code == 409 and "step 1 of 2 (consent)" in error_text(r)
    short.post(f"/api/sessions/{sid}/answers", json={"key": "consent", "value": True}, headers=h)
    info = short.get(f"/api/sessions/{sid}", headers=h).json()
    assert info["step"]["number"] == 2 and info["step"]["minutes_left"] == 5 and info["completed"] is None
    short.post(f"/api/sessions/{sid}/answers", json={"key": "description", "value": "reds up"}, headers=h)
    info = short.get(f"/api/sessions/{sid}", headers=h).json()
    assert info["step"]["kind"] == "thanks" and info["step"]["number"] == 2 and _iso(info["completed"])
    done = short.post(f"/api/sessions/{sid}/complete", headers=h).json()
    assert done["completion_code"] == "C0DE42" and done["completion_url"].startswith("https://example.org/done")
    assert done["completed"] == info["completed"]  # the first completion stands
    s = next(s for s in short.get("/api/admin/export", headers=ADMIN_H).json()["sessions"] if s["id"] == sid)
    assert s["step"] == {"index": 2, "kind": "thanks"} and s["completed"] == info["completed"]
    everyday = short.post("/api/sessions", json={}).json()
    r = short.post(f"/api/sessions/{everyday['id']}/complete", headers={"Authorization": f"Bearer {everyday['token']}"})
    assert r.status_code == 409


def test_a_completion_url_must_be_http():
    from parcc.errors import UsageError

    with pytest.raises(UsageError, match="study.recruitment.completion_url"):
        load_config({"study": {"recruitment": {"completion_url": "javascript:alert(1)"}}})


# ------------------------------------------------------------------------------
# Withdrawal


def test_a_participant_code_withdraws_the_session_and_is_logged(short):
    d, h = _start(short, participant="p9")
    keep, hk = _start(short)
    assert d["code"] and len(d["code"].replace("-", "")) == 12
    for sid, hh in ((d["id"], h), (keep["id"], hk)):
        short.post(f"/api/sessions/{sid}/answers", json={"key": "consent", "value": True}, headers=hh)
        short.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "x", "scene": scene(1)}, headers=hh)
    typed = " " + d["code"].lower().replace("-", " ") + " "  # as a person may type it
    r = short.post("/api/withdraw", json={"code": typed})
    assert r.status_code == 200, r.text
    assert r.json()["deleted"] == {"demonstrations": 1, "answers": 1, "events": 0, "results": 0}
    assert short.get(f"/api/sessions/{d['id']}", headers=ADMIN_H).status_code == 404
    r = short.post("/api/withdraw", json={"code": d["code"]})
    assert r.status_code == 404 and r.json()["detail"][0]["loc"] == ["body", "code"]
    assert short.post("/api/withdraw", json={"code": "--"}).status_code == 404
    exp = short.get("/api/admin/export", headers=ADMIN_H).json()
    assert [s["id"] for s in exp["sessions"]] == [keep["id"]]
    (w,) = exp["withdrawals"]
    assert w["session"] == d["id"] and w["step"] == {"index": 1, "kind": "description"}
    assert "p9" not in str(w) and _iso(w["created"]) >= _iso(w["session_created"])
    # The id is gone with the data: the person could start again.
    _start(short, participant="p9")
    assert short.post("/api/sessions", json={}).json()["code"] is None  # everyday sessions have none


# ------------------------------------------------------------------------------
# Group balancing


def test_balancing_counts_completed_sessions_only():
    cfg = load_config(None)
    # A has more sessions started (abandoned ones), B more completed: A is next.
    assert study.choose_group(cfg, GroupCounts(completed={"A": 1, "B": 2}, started={"A": 9, "B": 2})) == "A"
    # As many completed: the group with fewer started sessions.
    assert study.choose_group(cfg, GroupCounts(completed={"A": 2, "B": 2}, started={"A": 3, "B": 5})) == "A"
    assert study.choose_group(cfg, GroupCounts(completed={}, started={"A": 1})) == "B"


def test_balancing_over_the_database(tmp_path):
    cfg = load_config(SHORT)
    db = Database(tmp_path / "b.db")

    def start(i):
        return study.create_session(db, cfg, "h", f"s{i}", "study", {}, None)["group"]

    def finish(i):
        s = db.session(f"s{i}")
        db.add_answer(s.id, "consent", True)
        db.add_answer(s.id, "description", "x")
        study.advance(db, cfg, s)

    assert [start(0), start(1)] == ["A", "B"]
    finish(1)  # B: 1 completed; A: 1 abandoned
    assert start(2) == "A"
    assert start(3) == "A"  # still 0 completed in A (two started)
    finish(2)
    finish(3)
    assert start(4) == "B"


# ------------------------------------------------------------------------------
# Exports


def test_exports_have_iso_timestamps(client):
    r = client.post("/api/sessions", json={"mode": "study"}).json()
    h = {"Authorization": f"Bearer {r['token']}"}
    client.post(f"/api/sessions/{r['id']}/answers", json={"key": "consent", "value": True}, headers=h)
    client.post(f"/api/sessions/{r['id']}/events", json={"kind": "step", "data": {}}, headers=h)
    data = client.get("/api/admin/export", headers=ADMIN_H).json()
    assert data["format"] == "parcc-studio-export/1" and _iso(data["exported"])
    assert data["config"]["study"]["steps"][0]["kind"] == "consent"
    (s,) = data["sessions"]
    assert _iso(s["created"]) and s["completed"] is None
    assert all(_iso(x["created"]) >= _iso(s["created"]) for x in s["answers"] + s["events"])
    mine = client.get(f"/api/sessions/{r['id']}/export", headers=h).json()
    assert mine["created"] == s["created"] and _iso(mine["answers"][0]["created"])
    rows = list(csv.DictReader(io.StringIO(client.get("/api/admin/export", params={"format": "csv"},
                                                      headers=ADMIN_H).text)))
    assert rows and all(_iso(row["created"]) and _iso(row["session_created"]) for row in rows)


def test_a_version_1_database_is_migrated_with_its_data(tmp_path):
    path = tmp_path / "old.db"
    with sqlite3.connect(path) as conn:
        conn.executescript(MIGRATIONS[0])
        conn.execute("CREATE TABLE schema_version (version INTEGER NOT NULL)")
        conn.execute("INSERT INTO schema_version VALUES (1)")
        conn.execute("INSERT INTO sessions (id, token_hash, mode, grp, created) VALUES ('old', 'h', 'study', 'A', 1)")
    db = Database(path)
    s = db.session("old")
    assert s is not None and s.participant is None and s.completed is None
    assert db.export()["sessions"][0]["created"] == "1970-01-01T00:00:01.000+00:00"


def test_the_expected_time_counts_down_within_a_demonstration_step(client):
    """'About M minutes left' drops with each demonstration made, not only between steps."""
    from .conftest import scene

    d, h = _start(client)
    sid = d["id"]
    client.post(f"/api/sessions/{sid}/answers", json={"key": "consent", "value": True}, headers=h)
    seen = []
    for _ in range(5):
        step = client.get(f"/api/sessions/{sid}", headers=h).json()["step"]
        seen.append((step["number"], step["minutes_left"]))
        assert client.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "training", "scene": scene()},
                           headers=h).status_code == 201
    step = client.get(f"/api/sessions/{sid}", headers=h).json()["step"]
    # The paper's protocol: 5 practice demonstrations of 0.75 minutes, then 25 minutes of the rest.
    assert seen == [(2, 29), (2, 28), (2, 27), (2, 27), (2, 26)] and (step["number"], step["minutes_left"]) == (3, 25)
