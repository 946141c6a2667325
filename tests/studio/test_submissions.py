"""Submissions that cannot add data twice (issue 17, bug 2): a client-generated
submission id makes a demonstration or an answer idempotent, and a study
session stores no demonstration beyond its step's count."""

from __future__ import annotations

import sqlite3
import threading

from .conftest import error_text, new_session, scene


def _rows(tmp_path, table: str, sid: str) -> int:
    with sqlite3.connect(tmp_path / "studio.db") as conn:
        return conn.execute(f"SELECT COUNT(*) FROM {table} WHERE session_id = ?", (sid,)).fetchone()[0]


def test_a_repeated_submission_id_gets_the_first_response_and_stores_nothing(client, tmp_path):
    sid, h, _ = new_session(client)
    body = {"phase": "demonstration", "scene": scene(2), "submission": "tab1-demo-0001"}
    first = client.post(f"/api/sessions/{sid}/demonstrations", json=body, headers=h)
    again = client.post(f"/api/sessions/{sid}/demonstrations", json=body, headers=h)
    assert first.status_code == again.status_code == 201
    assert first.json() == again.json()
    assert _rows(tmp_path, "demonstrations", sid) == 1
    # Another scene under the same id is not a retry: refused, nothing stored.
    other = client.post(f"/api/sessions/{sid}/demonstrations", json={**body, "scene": scene(3)}, headers=h)
    assert other.status_code == 409 and "different demonstration" in error_text(other)
    assert other.json()["detail"][0]["loc"] == ["body", "submission"]
    # Without an id every post is new (the API's old behaviour), and ids are per session.
    client.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "demonstration", "scene": scene(2)}, headers=h)
    sid2, h2, _ = new_session(client)
    assert client.post(f"/api/sessions/{sid2}/demonstrations", json=body, headers=h2).status_code == 201
    assert _rows(tmp_path, "demonstrations", sid) == 2 and _rows(tmp_path, "demonstrations", sid2) == 1


def test_submission_ids_are_checked(client):
    sid, h, _ = new_session(client)
    for bad in ("short", "has space in it", "x" * 65):
        r = client.post(f"/api/sessions/{sid}/demonstrations",
                        json={"phase": "training", "scene": scene(), "submission": bad}, headers=h)
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "submission"], bad


def test_a_study_session_stores_no_demonstration_beyond_its_steps_count(client, tmp_path):
    sid, h, _ = new_session(client, "study")
    url = f"/api/sessions/{sid}/demonstrations"
    for i in range(5):  # the training step's count
        r = client.post(url, json={"phase": "training", "scene": scene(), "submission": f"training-{i:04d}"},
                        headers=h)
        assert r.status_code == 201, r.text
    # The retry of the 5th still gets its response; a 6th is refused.
    again = client.post(url, json={"phase": "training", "scene": scene(), "submission": "training-0004"}, headers=h)
    assert again.status_code == 201
    sixth = client.post(url, json={"phase": "training", "scene": scene(), "submission": "training-0005"}, headers=h)
    assert sixth.status_code == 409 and sixth.json()["detail"][0]["type"] == "conflict"
    assert "already has its 5 demonstrations" in error_text(sixth)
    assert client.post(url, json={"phase": "training", "scene": scene()}, headers=h).status_code == 409
    assert _rows(tmp_path, "demonstrations", sid) == 5
    # Everyday sessions have no steps, so no counts.
    sid2, h2, _ = new_session(client)
    for _ in range(6):
        assert client.post(f"/api/sessions/{sid2}/demonstrations", json={"phase": "training", "scene": scene()},
                           headers=h2).status_code == 201


def test_two_tabs_at_the_last_demonstration_store_it_once(client, tmp_path):
    """Both tabs at "8 of 8" press Done at once: one demonstration is stored, the other tab gets 409."""
    sid, h, _ = new_session(client, "study")
    url = f"/api/sessions/{sid}/demonstrations"
    for _ in range(7):
        assert client.post(url, json={"phase": "demonstration", "scene": scene()}, headers=h).status_code == 201
    codes: list[int] = []
    barrier = threading.Barrier(2)

    def done(tab: str) -> None:
        barrier.wait()
        r = client.post(url, json={"phase": "demonstration", "scene": scene(), "submission": f"{tab}-last-one"},
                        headers=h)
        codes.append(r.status_code)

    tabs = [threading.Thread(target=done, args=(t,)) for t in ("tabA", "tabB")]
    for t in tabs:
        t.start()
    for t in tabs:
        t.join()
    assert sorted(codes) == [201, 409]
    assert _rows(tmp_path, "demonstrations", sid) == 8


def test_answers_are_idempotent_too(client, tmp_path):
    sid, h, _ = new_session(client, "study")
    url = f"/api/sessions/{sid}/answers"
    body = {"key": "description", "value": "reds at the top", "submission": "description-0001"}
    first = client.post(url, json=body, headers=h)
    assert first.status_code == 201 and client.post(url, json=body, headers=h).json() == first.json()
    assert _rows(tmp_path, "answers", sid) == 1
    other = client.post(url, json={**body, "key": "specification", "value": "DR_N(R, G)"}, headers=h)
    assert other.status_code == 409 and "'description'" in error_text(other)


def test_the_repeat_of_a_rating_is_not_a_second_rating(client):
    from .test_infer_plan import EXAMPLES  # noqa: F401  (skips without infer/plan)

    sid, h, _ = new_session(client, "study")
    for s in EXAMPLES:
        assert client.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "demonstration", "scene": s},
                           headers=h).status_code == 201
    url = f"/api/sessions/{sid}/answers"
    assert client.post(url, json={"key": "specification", "value": "DR_N(R, WallS)"}, headers=h).status_code == 201
    assert client.post(f"/api/sessions/{sid}/comparison", headers=h).status_code == 200
    rating = {"key": "likert", "value": {"q1": 4, "q2": 2, "q3": 1}, "submission": "likert-0001"}
    first = client.post(url, json=rating, headers=h)
    assert first.status_code == 201
    assert client.post(url, json=rating, headers=h).json() == first.json()  # a retry
    second = client.post(url, json={**rating, "submission": "likert-0002"}, headers=h)
    assert second.status_code == 409  # a second rating still is refused


def test_a_database_of_schema_1_gains_submission_ids(tmp_path):
    from parcc.studio.db import MIGRATIONS, SCHEMA_VERSION, Database

    path = tmp_path / "old.db"
    with sqlite3.connect(path) as conn:
        conn.executescript(MIGRATIONS[0])
        conn.execute("CREATE TABLE schema_version (version INTEGER NOT NULL)")
        conn.execute("INSERT INTO schema_version VALUES (1)")
        conn.execute("INSERT INTO sessions VALUES ('s1', 'h', 'study', 'A', 0, '{}')")
        conn.execute("INSERT INTO demonstrations (session_id, phase, scene, created) "
                     "VALUES ('s1', 'training', '{}', 0)")
    db = Database(path)
    assert db.version() == SCHEMA_VERSION > 1
    assert [d["phase"] for d in db.demonstrations("s1")] == ["training"]
    added = db.add_submission("demonstrations", "s1", "training", {"x": 1}, submission="abcdefgh", limit=2)
    assert added.outcome == "new"
    assert db.add_submission("demonstrations", "s1", "training", {"x": 1}, submission="abcdefgh").outcome == "repeat"
    assert db.add_submission("demonstrations", "s1", "training", {"x": 2}, limit=2).outcome == "full"
