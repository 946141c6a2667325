"""What the specification answer records for the report (issue 17, bugs 3 and 4),
the validation's unknown classes, and the planner's core in English (bug 7)."""

from __future__ import annotations

from .conftest import new_session


def test_the_specification_answer_records_empty_rules_and_unknown_classes(client):
    sid, h, _ = new_session(client, "study")
    url = f"/api/sessions/{sid}/answers"

    def stored(value):
        r = client.post(url, json={"key": "specification", "value": value}, headers=h)
        assert r.status_code == 201, r.text
        return client.get(url, headers=h).json()[-1]["value"]

    empty = stored({"text": "", "mode": "builder", "confirmed": True})
    assert (empty["clauses"], empty["unknown_classes"], empty["confirmed"]) == (0, [], True)
    apple = stored({"text": "DR_N(Apple, WallS)\nEC_S(R, WallN)", "mode": "text", "confirmed": True})
    assert (apple["clauses"], apple["unknown_classes"], apple["confirmed"]) == (2, ["Apple"], True)
    plain = stored({"text": "EC_S(R, WallN)", "mode": "text"})
    assert (plain["clauses"], plain["unknown_classes"], plain["confirmed"]) == (1, [], False)
    r = client.post(url, json={"key": "specification", "value": {"text": "", "confirmed": "yes"}}, headers=h)
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "value", "confirmed"]


def test_validate_names_the_unknown_classes_and_the_known_ones(client):
    r = client.post("/api/validate", json={"spec": "DR_N(Apple, WallS)", "classes": ["R", "G", "WallS"]}).json()
    assert r["ok"] and r["unknown_classes"] == ["Apple"]
    assert r["warnings"] == ["unknown class 'Apple' (the classes are R, G, WallS)"]


def test_an_infeasible_plan_gives_its_core_in_english(client):
    from parcc.logic.nl import describe
    from parcc.logic.parser import parse_spec

    from .conftest import scene

    sid, h, _ = new_session(client)
    spec = "EC_N(R, WallS)\nEC_S(R, WallN)"
    r = client.post(f"/api/sessions/{sid}/plan", json={"spec": spec, "objects": scene(1), "time_limit": 5},
                    headers=h)
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["status"] == "infeasible" and out["core"]
    assert out["core_english"] == [describe(parse_spec(c).clauses[0]) for c in out["core"]]
    assert any("directly north of a WallS, touching it" in e for e in out["core_english"])


def test_an_empty_or_unknown_class_specification_is_refused_until_confirmed(client):
    """Bugs 3 and 4: "block until fixed or confirmed" holds on the server, not only on the page."""
    from .conftest import error_text

    sid, h, _ = new_session(client, "study")
    url = f"/api/sessions/{sid}/answers"
    client.post(url, json={"key": "consent", "value": True}, headers=h)
    for value in ("", "  \n", {"text": "", "mode": "builder"}, {"text": "", "confirmed": False}):
        r = client.post(url, json={"key": "specification", "value": value, "submission": "sub-empty-1"}, headers=h)
        assert r.status_code == 422, (value, r.text)
        assert r.json()["detail"][0]["type"] == "unconfirmed"
        assert r.json()["detail"][0]["loc"] == ["body", "value", "confirmed"]
        assert "no rule" in error_text(r)
    r = client.post(url, json={"key": "specification", "value": {"text": "DR_N(Apple, WallS)\nDR_N(R, Pear)"}},
                    headers=h)
    assert r.status_code == 422 and r.json()["detail"][0]["type"] == "unconfirmed"
    msg = error_text(r)
    assert "Apple, Pear" in msg and "the classes are R, G, B, WallS, WallN, WallW, WallE" in msg
    # Nothing was stored, so the same submission id may carry the confirmed answer.
    assert [a["key"] for a in client.get(url, headers=h).json()] == ["consent"]
    r = client.post(url, json={"key": "specification", "value": {"text": "", "confirmed": True},
                               "submission": "sub-empty-1"}, headers=h)
    assert r.status_code == 201, r.text
    assert [a["key"] for a in client.get(url, headers=h).json()] == ["consent", "specification"]


def test_the_participants_typed_text_is_kept_with_a_menus_answer(client):
    sid, h, _ = new_session(client, "study")
    url = f"/api/sessions/{sid}/answers"
    r = client.post(url, json={"key": "specification", "value": {"text": "DR_N(G, WallS)", "mode": "builder",
                                                                  "typed": "DR_N(R, WallS)  # mine"}}, headers=h)
    assert r.status_code == 201, r.text
    assert client.get(url, headers=h).json()[-1]["value"]["typed"] == "DR_N(R, WallS)  # mine"
    r = client.post(url, json={"key": "specification", "value": {"text": "DR_N(G, WallS)", "typed": 3}}, headers=h)
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "value", "typed"]
