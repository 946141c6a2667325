"""The studio's API against a real SQLite file: sessions, access, validation, export."""

from __future__ import annotations

import csv
import io
import json
import sqlite3

import pytest

from .conftest import ADMIN, error_text, new_session, scene

ADMIN_H = {"Authorization": f"Bearer {ADMIN}"}


def test_session_and_demonstration_roundtrip(client, tmp_path):
    sid, h, d = new_session(client)
    assert set(d) >= {"id", "token"} and len(d["token"]) >= 40
    r = client.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "training", "scene": scene(3)}, headers=h)
    assert r.status_code == 201 and isinstance(r.json()["id"], int)
    r2 = client.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "demonstration", "scene": scene(2)},
                     headers=h)
    got = client.get(f"/api/sessions/{sid}/demonstrations", headers=h).json()
    assert [g["id"] for g in got] == [r.json()["id"], r2.json()["id"]]
    assert [g["phase"] for g in got] == ["training", "demonstration"]
    assert [o["id"] for o in got[0]["scene"]["objects"]] == ["wallS", "wallN", "R0", "R1", "R2"]
    only = client.get(f"/api/sessions/{sid}/demonstrations", params={"phase": "demonstration"}, headers=h).json()
    assert [g["id"] for g in only] == [r2.json()["id"]]
    # Committed to the file itself, not only visible through the app.
    with sqlite3.connect(tmp_path / "studio.db") as conn:
        assert conn.execute("SELECT COUNT(*) FROM demonstrations WHERE session_id = ?", (sid,)).fetchone()[0] == 2
        assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    info = client.get(f"/api/sessions/{sid}", headers=h).json()
    assert info["progress"]["demonstrations"] == {"training": 1, "demonstration": 1}


@pytest.mark.parametrize(
    "mutate, expected, loc",
    [
        (lambda s: s["objects"][2].update(width=-2), "object 'R0', field 'width': must be positive",
         ["objects", 2, "width"]),
        (lambda s: s["objects"][3].pop("x"), "object 'R1', field 'x'", ["objects", 3, "x"]),
        (lambda s: s["objects"][3].update(id="R0"), "R0", ["objects", 3, "id"]),  # the later of the two
        (lambda s: s["objects"][2].update({"class": ""}), "field 'class'", ["objects", 2, "class"]),
        (lambda s: s.pop("space"), "space", ["space"]),
        (lambda s: s["space"].update(xmax=0), "xmin must be less than xmax", ["space"]),
    ],
)
def test_invalid_scene_gets_located_422(client, mutate, expected, loc):
    sid, h, _ = new_session(client)
    bad = scene(2)
    mutate(bad)
    r = client.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "training", "scene": bad}, headers=h)
    assert r.status_code == 422
    assert expected in error_text(r), r.text
    assert r.json()["detail"] == [{"loc": ["body", "scene", *loc], "msg": error_text(r), "type": "invalid_scene"}]
    assert client.get(f"/api/sessions/{sid}/demonstrations", headers=h).json() == []


def test_scene_error_text_is_the_libraries_message(client):
    from parcc.errors import SceneError
    from parcc.scene import Scene

    bad = scene(1)
    bad["objects"][2]["height"] = "tall"
    with pytest.raises(SceneError) as e:
        Scene.from_dict(bad)
    sid, h, _ = new_session(client)
    r = client.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "x", "scene": bad}, headers=h)
    assert r.status_code == 422 and str(e.value) in error_text(r)


def test_access_rules(client):
    a, ha, _ = new_session(client)
    b, hb, _ = new_session(client)
    client.post(f"/api/sessions/{a}/demonstrations", json={"phase": "training", "scene": scene()}, headers=ha)
    url = f"/api/sessions/{a}/demonstrations"
    assert client.get(url).status_code == 401
    assert client.get(url, headers={"Authorization": "Basic abc"}).status_code == 401
    assert client.get(url, headers={"Authorization": "Bearer "}).status_code == 401
    assert client.get(url, headers=hb).status_code == 403
    assert client.get(url, headers={"Authorization": "Bearer not-a-token"}).status_code == 403
    assert client.post(url, json={"phase": "training", "scene": scene()}, headers=hb).status_code == 403
    r = client.post(f"/api/sessions/{a}/answers", json={"key": "description", "value": "x"}, headers=hb)
    assert r.status_code == 403
    assert len(client.get(url, headers=ha).json()) == 1
    assert len(client.get(url, headers=ADMIN_H).json()) == 1  # the admin reads everything
    assert client.get("/api/sessions/nosuchsession/demonstrations", headers=ha).status_code == 404
    # A session token is not an admin token.
    assert client.get("/api/admin/export", headers=ha).status_code == 403
    assert client.get("/api/admin/export").status_code == 401
    r = client.get("/api/sessions/" + a, headers={})
    assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer"


def test_tokens_are_stored_hashed(client, tmp_path):
    sid, h, d = new_session(client)
    client.post(f"/api/sessions/{sid}/events", json={"kind": "x"}, headers=h)
    files = [p for p in tmp_path.iterdir() if p.name.startswith("studio.db")]  # the file, its WAL and shm
    assert files and all(d["token"].encode() not in p.read_bytes() for p in files)
    from parcc.studio.auth import hash_token

    assert any(hash_token(d["token"]).encode() in p.read_bytes() for p in files)  # what is stored instead


def test_admin_disabled_without_token(tmp_path, monkeypatch):
    from fastapi.testclient import TestClient

    from parcc.studio.app import create_app

    monkeypatch.delenv("PARCC_ADMIN_TOKEN", raising=False)
    with TestClient(create_app(tmp_path / "x.db")) as c:
        for headers in ({}, {"Authorization": "Bearer "}, {"Authorization": "Bearer anything"},
                        {"Authorization": "Bearer None"}):
            r = c.get("/api/admin/export", headers=headers)
            assert r.status_code == 403 and "disabled" in error_text(r)
    monkeypatch.setenv("PARCC_ADMIN_TOKEN", ADMIN)
    with TestClient(create_app(tmp_path / "x.db")) as c:
        assert c.get("/api/admin/export", headers=ADMIN_H).status_code == 200
    with TestClient(create_app(tmp_path / "x.db", admin_token="")) as c:  # "" disables whatever the environment says
        assert c.get("/api/admin/export", headers=ADMIN_H).status_code == 403


def test_short_admin_token_is_refused(tmp_path):
    from parcc.errors import UsageError
    from parcc.studio.app import create_app

    with pytest.raises(UsageError, match="too short"):
        create_app(tmp_path / "x.db", admin_token="short")


def test_answers_validation(client):
    sid, h, _ = new_session(client, "study")

    def post(key, value):
        return client.post(f"/api/sessions/{sid}/answers", json={"key": key, "value": value}, headers=h)

    assert post("consent", False).status_code == 422
    assert post("consent", True).status_code == 201
    assert post("description", 12).status_code == 422
    assert post("description", "x" * 20_001).status_code == 422
    r = post("specification", "DR_N(R, WallS)\nEC_N(G, G) |")
    assert r.status_code == 422 and "2:" in error_text(r) and "specification" in error_text(r)
    (item,) = r.json()["detail"]
    assert (item["loc"], item["type"], item["line"]) == (["body", "value"], "invalid_spec", 2)
    # a value of the wrong kind is named in words, not as a Python type ("got NoneType")
    r = post("specification", {"mode": "text"})
    assert r.status_code == 422 and "must be text, got nothing (null)" in error_text(r), r.text
    assert post("specification", {"text": "DR_N(R,WallS)", "mode": "text"}).status_code == 201
    assert post("likert", {"q1": 3, "q2": 3, "q3": 3}).status_code == 409  # nothing to rate yet
    answers = client.get(f"/api/sessions/{sid}/answers", headers=h).json()
    assert [a["key"] for a in answers] == ["consent", "specification"]
    assert answers[1]["value"] == {"text": "DR_N(R,WallS)", "canonical": "DR_N(R, WallS)", "mode": "text",
                                   "clauses": 1, "unknown_classes": [], "confirmed": False}


@pytest.mark.parametrize("bad", [
    {"q1": 0, "q2": 3, "q3": 3},
    {"q1": 6, "q2": 3, "q3": 3},
    {"q1": 3, "q2": 3},
    {"q1": True, "q2": 3, "q3": 3},
    {"q1": 2.5, "q2": 3, "q3": 3},
    [1, 2, 3],
])
def test_likert_range(client, bad):
    sid, h, _ = new_session(client)
    r = client.post(f"/api/sessions/{sid}/answers", json={"key": "likert", "value": bad}, headers=h)
    assert r.status_code == 422


def test_events(client):
    sid, h, _ = new_session(client)
    r = client.post(f"/api/sessions/{sid}/events", json={"kind": "drag", "data": {"object": "R0"}}, headers=h)
    assert r.status_code == 201
    r = client.post(f"/api/sessions/{sid}/events", json={"kind": "bad kind!", "data": 1}, headers=h)
    assert r.status_code == 422
    exp = client.get(f"/api/sessions/{sid}/export", headers=h).json()
    assert [e["kind"] for e in exp["events"]] == ["drag"] and exp["events"][0]["data"] == {"object": "R0"}


def test_validate(client):
    ok = client.post("/api/validate", json={"spec": "EC_N(O, O) | EC_S(O, O)\nDR_W(R, WallE)",
                                            "classes": ["O", "R"]}).json()
    assert ok["ok"] and ok["clauses"] == 2
    assert ok["english"] == ["Every O is directly north or south of another O, touching it",
                             "Every R lies west of every WallE"]
    assert ok["warnings"] == ["unknown class 'WallE' (the classes are O, R)"]
    bad = client.post("/api/validate", json={"spec": "DR_N(R, G)\nDR_Q(R, G)"}).json()
    assert not bad["ok"] and bad["error"]["line"] == 2 and bad["error"]["column"] >= 1
    assert bad["error"]["text"].startswith("2:")
    empty = client.post("/api/validate", json={"spec": ""}).json()
    assert empty["ok"] and empty["clauses"] == 0


def test_export_json_and_csv(client):
    a, ha, _ = new_session(client, "study")
    b, hb, _ = new_session(client)
    client.post(f"/api/sessions/{a}/demonstrations", json={"phase": "training", "scene": scene(2)}, headers=ha)
    client.post(f"/api/sessions/{a}/answers", json={"key": "description", "value": 'reds "first", then\ngreens, <b>'},
                headers=ha)
    client.post(f"/api/sessions/{b}/demonstrations", json={"phase": "demonstration", "scene": scene(1)}, headers=hb)
    data = client.get("/api/admin/export", headers=ADMIN_H).json()
    assert data["schema_version"] >= 1
    by_id = {s["id"]: s for s in data["sessions"]}
    assert set(by_id) == {a, b}
    assert by_id[a]["group"] in ("A", "B") and by_id[b]["group"] is None
    assert by_id[a]["answers"][0]["value"] == 'reds "first", then\ngreens, <b>'
    assert len(by_id[a]["demonstrations"][0]["scene"]["objects"]) == 4
    r = client.get("/api/admin/export", params={"format": "csv"}, headers=ADMIN_H)
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(r.text)))
    kinds = sorted((row["session"], row["record"]) for row in rows)
    assert kinds == sorted([(a, "session"), (a, "demonstration"), (a, "answer"), (b, "session"), (b, "demonstration")])
    ans = next(row for row in rows if row["record"] == "answer")
    assert json.loads(ans["data"]) == 'reds "first", then\ngreens, <b>'
    demo = next(row for row in rows if row["record"] == "demonstration" and row["session"] == b)
    assert demo["name"] == "demonstration" and len(json.loads(demo["data"])["objects"]) == 3
    assert client.get("/api/admin/export", params={"format": "xml"}, headers=ADMIN_H).status_code == 422


def test_limits(tmp_path):
    from fastapi.testclient import TestClient

    from parcc.studio.app import create_app

    app = create_app(tmp_path / "l.db", admin_token=ADMIN,
                     config={"limits": {"max_body_bytes": 4096, "max_objects": 5}})
    with TestClient(app) as c:
        sid, h, _ = new_session(c)
        r = c.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "t", "scene": scene(4)}, headers=h)
        assert r.status_code == 422 and "6 objects" in error_text(r) and "limits.max_objects" in error_text(r)
        assert r.json()["detail"][0]["type"] == "limit"
        r = c.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "t", "scene": scene(3)}, headers=h)
        assert r.status_code == 201
        big = {"key": "notes", "value": "x" * 5000}
        r = c.post(f"/api/sessions/{sid}/answers", json=big, headers=h)
        assert r.status_code == 413 and "limits.max_body_bytes" in error_text(r)

        # A streamed body without Content-Length is counted too.
        def chunks():
            yield b'{"key": "notes", "value": "'
            for _ in range(10):
                yield b"y" * 1000
            yield b'"}'

        r = c.post(f"/api/sessions/{sid}/answers", content=chunks(), headers={**h, "Content-Type": "application/json"})
        assert r.status_code == 413
        assert [a["key"] for a in c.get(f"/api/sessions/{sid}/answers", headers=h).json()] == []


def test_group_assignment_is_balanced(client):
    groups = [new_session(client, "study")[2]["group"] for _ in range(6)]
    assert groups.count("A") == groups.count("B") == 3
    assert new_session(client, "everyday")[2]["group"] is None


def test_group_assignment_configurable(tmp_path):
    from fastapi.testclient import TestClient

    from parcc.studio.app import create_app

    with TestClient(create_app(tmp_path / "g.db", admin_token=ADMIN, config={"study": {"assignment": "B"}})) as c:
        assert {new_session(c, "study")[2]["group"] for _ in range(3)} == {"B"}


def test_schema_is_versioned_and_reopens(tmp_path):
    from parcc.studio.db import SCHEMA_VERSION, Database

    db = Database(tmp_path / "v.db")
    assert db.version() == SCHEMA_VERSION
    db.create_session("s1", "h", "everyday", lambda c: None)
    db2 = Database(tmp_path / "v.db")  # migrating again is a no-op
    assert db2.version() == SCHEMA_VERSION and db2.session("s1").mode == "everyday"
    with sqlite3.connect(tmp_path / "v.db") as conn:
        conn.execute("UPDATE schema_version SET version = 999")
    with pytest.raises(RuntimeError, match="newer"):
        Database(tmp_path / "v.db")


def test_foreign_keys_are_enforced(tmp_path):
    from parcc.studio.db import Database

    db = Database(tmp_path / "fk.db")
    with pytest.raises(sqlite3.IntegrityError):
        db.add_demonstration("no-such-session", "training", scene())


def test_docs_and_headers(client):
    # No /docs page: FastAPI's loads Swagger UI from a CDN, blank offline (issue 17, bug 8).
    for path in ("/docs", "/redoc", "/docs/oauth2-redirect"):
        r = client.get(path)
        assert r.status_code == 404 and r.json()["detail"][0]["type"] == "not_found", path
    assert "/docs" not in client.get("/").text and "/openapi.json" in client.get("/").text
    spec = client.get("/openapi.json").json()
    for path in ["/api/sessions", "/api/sessions/{id}/demonstrations", "/api/sessions/{id}/infer",
                 "/api/sessions/{id}/plan", "/api/admin/export", "/api/validate", "/api/sessions/{id}/answers",
                 "/api/sessions/{id}/events", "/api/sessions/{id}/comparison"]:
        assert path in spec["paths"], path
    page = client.get("/study")
    assert page.status_code == 200 and "study.js" in page.text
    assert "default-src 'self'" in page.headers["content-security-policy"]
    assert page.headers["x-content-type-options"] == "nosniff"
    assert "access-control-allow-origin" not in client.get("/api/config", headers={"Origin": "http://evil.example"}).headers
    for name in ("index.html", "workbench.html"):
        assert client.get("/" if name == "index.html" else "/workbench").status_code == 200
    assert client.get("/static/editor.js").status_code == 200


def test_config_endpoint_has_environment_and_examples(client):
    cfg = client.get("/api/config").json()
    env = cfg["environment"]
    assert {c: v["pattern"] for c, v in env["classes"].items()} == {"R": "horizontal", "G": "vertical", "B": "diagonal"}
    assert [o["class"] for o in env["fixed"]] == ["WallS", "WallN", "WallW", "WallE"]
    assert len(cfg["examples"]) == 8
    kinds = [s["kind"] for s in cfg["study"]["steps"]]
    assert kinds == ["consent", "training", "examples", "demonstrations", "description", "specification", "comparison",
                     "likert", "thanks"]
    assert cfg["study"]["steps"][1]["count"] == 5 and cfg["study"]["steps"][3]["count"] == 8
    assert "max_body_bytes" not in cfg["limits"]


def test_static_pages_never_put_data_in_inner_html():
    from pathlib import Path

    import parcc.studio

    static = Path(parcc.studio.__file__).parent / "static"
    for js in static.glob("*.js"):
        text = js.read_text()
        for bad in ("innerHTML", "outerHTML", "insertAdjacentHTML", "document.write", "eval("):
            assert bad not in text, f"{js.name} uses {bad}"


def test_relation_phrases_are_served_from_nl_not_copied(client):
    import re
    from pathlib import Path

    import parcc.studio
    from parcc.logic.nl import relation_phrases

    phrases = relation_phrases()
    assert client.get("/api/config").json()["phrases"] == phrases
    static = Path(parcc.studio.__file__).parent / "static"
    # The words that say a relation: "lies north of", "is directly north of …, touching it".
    verbs = {"lies", "directly", "touching"}
    assert all(any(v in p for p in phrases["relations"].values()) for v in verbs)
    for path in [*static.glob("*.js"), *static.glob("*.html")]:
        text = path.read_text()
        for words in [*phrases["relations"].values(), *phrases["literals"].values()]:
            assert words not in text, f"{path.name} copies {words!r}"
        for verb in verbs:
            assert not re.search(rf"\b{verb}\b", text), f"{path.name} words a relation itself: {verb!r}"
        for word in phrases["directions"].values():
            assert not re.search(rf"[\"'`]{word}[\"'`]", text), f"{path.name} holds the direction word {word!r}"
