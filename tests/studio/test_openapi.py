"""The studio's OpenAPI document is its contract, and Schemathesis holds it to it.

``test_schemathesis_finds_no_failure`` starts ``parcc serve`` on a free
loopback port, creates a session, and runs ``schemathesis run`` with every
check, a fixed seed and a bounded number of examples: once with the session's
token and once with the admin token.  Any failure fails the test, with the
report in the message.  The other tests pin the parts of the document that
clients (and generated SDKs) rely on.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from .conftest import ADMIN, Server, error_text, http, new_session, scene

HERE = Path(__file__).parent

#: A small studio, so that each generated request is quick: inference on few
#: random scenes, plans of at most a second, scenes of at most 6 objects (the
#: document says so, and Schemathesis generates within it).
STUDIO_CONFIG = {
    "limits": {"max_objects": 6, "max_plan_count": 2, "max_time_limit": 1, "max_text_chars": 2000},
    "planning": {"time_limit": 1},
    "inference": {"random": 20},
}

SEED = 2025
MAX_EXAMPLES = 20  # per operation and phase: both runs together take 35-55 s on two shared cores

# Planning is the one operation whose acceptance the schema cannot state: the
# spec must parse (the PARCC grammar, SPEC.md §5), and the planner needs a
# grid of at most 20,000 cells across the space for the sizes given.  Its 422
# description says so; every other operation must accept every request that
# fits its schema (with the scene rules of schemathesis_hooks.py).
SCHEMATHESIS_TOML = """\
[parameters]
"path.id" = "{sid}"

[[operations]]
include-name = "POST /api/sessions/{{id}}/plan"
checks.positive_data_acceptance.expected-statuses = ["2xx", "401", "403", "404", "409", "422"]
"""


@pytest.fixture
def small_server(tmp_path):
    cfg = tmp_path / "studio.json"
    cfg.write_text(json.dumps(STUDIO_CONFIG))
    s = Server(tmp_path / "contract.db", cfg).start()
    try:
        yield s
    finally:
        s.stop()


@pytest.mark.parametrize("who", ["session", "admin"])
def test_schemathesis_finds_no_failure(small_server, tmp_path, who):
    status, created = http("POST", small_server.url + "/api/sessions", {"mode": "everyday"})
    assert status == 201, created
    token = created["token"] if who == "session" else ADMIN
    config = tmp_path / "schemathesis.toml"
    # The path's session id is pinned: with a session's token every other id
    # is rightly a 403, and nothing past the access check would be tested.
    config.write_text(SCHEMATHESIS_TOML.format(sid=created["id"]))
    cmd = [
        sys.executable, "-m", "schemathesis.cli", "--config-file", str(config),
        "run", small_server.url + "/openapi.json",
        "--checks", "all",
        "-H", f"Authorization: Bearer {token}",
        "--seed", str(SEED),
        "--max-examples", str(MAX_EXAMPLES),
        "--workers", "1",
        "--request-timeout", "20",
        "--generation-database", "none",
        "--no-color",
    ]
    env = dict(os.environ, SCHEMATHESIS_HOOKS="schemathesis_hooks",
               PYTHONPATH=os.pathsep.join(p for p in (str(HERE), os.environ.get("PYTHONPATH", "")) if p))
    started = time.perf_counter()
    run = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=180)
    seconds = time.perf_counter() - started
    report = run.stdout[-12_000:] + run.stderr[-4000:]
    assert run.returncode == 0, f"schemathesis ({who} token, {seconds:.0f} s):\n{report}"
    summary = run.stdout.strip().splitlines()[-1]
    # With a session's token the admin export is rightly a 403 every time,
    # which Schemathesis reports as a warning ("authentication failed"), not
    # as a failure.
    assert "failure" not in summary and "error" not in summary, report
    assert small_server.proc is not None and small_server.proc.poll() is None, "the server went down"


# -- the document itself --------------------------------------------------------------


@pytest.fixture
def document(client):
    return client.get("/openapi.json").json()


def _operations(document):
    for path, ops in document["paths"].items():
        for method, op in ops.items():
            yield path, method, op


def test_every_error_status_has_the_one_error_shape(document):
    schemas = document["components"]["schemas"]
    assert {"Error", "ErrorItem"} <= set(schemas)
    assert "HTTPValidationError" not in schemas  # FastAPI's default 422 is replaced, not added to
    for path, method, op in _operations(document):
        for status, resp in op["responses"].items():
            if status.startswith("4"):
                schema = resp["content"]["application/json"]["schema"]
                assert schema == {"$ref": "#/components/schemas/Error"}, (method, path, status)


def test_access_statuses_are_documented_where_a_token_is_needed(document):
    for path, method, op in _operations(document):
        if path.startswith("/api/sessions/{id}"):
            assert {"401", "403", "404"} <= set(op["responses"]), (method, path)
            assert op["security"] == [{"bearer": []}]
    assert document["components"]["securitySchemes"]["bearer"]["scheme"] == "bearer"


def test_scenes_are_described_field_by_field_with_the_configs_limits(tmp_path):
    from fastapi.testclient import TestClient

    from parcc.studio.app import create_app

    config = {"limits": {"max_objects": 7, "max_plan_count": 3}}
    with TestClient(create_app(tmp_path / "d.db", admin_token=ADMIN, config=config)) as c:
        doc = c.get("/openapi.json").json()
    schemas = doc["components"]["schemas"]
    assert schemas["DemonstrationIn"]["properties"]["scene"]["$ref"] == "#/components/schemas/SceneIn"
    assert schemas["PlanIn"]["properties"]["objects"]["$ref"] == "#/components/schemas/InventoryIn"
    demo = schemas["SceneIn"]
    assert demo["required"] == ["space", "objects"] and demo["additionalProperties"] is False
    assert demo["properties"]["objects"]["maxItems"] == 7
    obj = schemas["ObjectIn"]
    assert set(obj["required"]) == {"class", "x", "y", "width", "height"}
    assert obj["properties"]["width"]["exclusiveMinimum"] == 0
    inventory_obj = schemas["InventoryObjectIn"]
    assert set(inventory_obj["required"]) == {"class", "width", "height"}  # a movable object may leave out x and y
    assert schemas["PlanIn"]["properties"]["count"]["maximum"] == 3
    assert "x-limit" not in json.dumps(doc)


def test_operation_ids_are_the_route_names(document):
    ids = [op["operationId"] for _, _, op in _operations(document)]
    assert len(ids) == len(set(ids))
    assert {"create_session", "post_demonstration", "post_plan", "admin_export"} <= set(ids)


def test_csv_export_is_documented(document):
    content = document["paths"]["/api/admin/export"]["get"]["responses"]["200"]["content"]
    assert {"application/json", "text/csv"} <= set(content)


def test_a_null_scene_is_refused_in_the_error_shape(client):
    sid, h, _ = new_session(client)
    r = client.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "t", "scene": None}, headers=h)
    assert r.status_code == 422 and "a scene must be a JSON object, got null" in error_text(r)
    assert r.json()["detail"][0]["loc"] == ["body", "scene"]


def test_pydantic_validation_is_in_the_error_shape(client):
    sid, h, _ = new_session(client)
    r = client.post(f"/api/sessions/{sid}/events", json={"data": 1}, headers=h)
    assert r.status_code == 422
    assert r.json() == {"detail": [{"loc": ["body", "kind"], "msg": "kind: Field required", "type": "missing"}]}
    r = client.post(f"/api/sessions/{sid}/plan", json={"spec": "", "objects": scene(), "soft": 0}, headers=h)
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "soft"]  # strict: 0 is not false


def test_unreadable_body_is_a_400_in_the_error_shape(client):
    r = client.post("/api/validate", content=b'{"spec": "\xff"}', headers={"Content-Type": "application/json"})
    assert r.status_code in (400, 422), r.text
    error_text(r)


def test_access_errors_are_located(client):
    sid, h, _ = new_session(client)
    r = client.get(f"/api/sessions/{sid}")
    assert r.status_code == 401 and r.json()["detail"][0] == {
        "loc": ["header", "authorization"],
        "msg": "missing bearer token: send 'Authorization: Bearer <token>'",
        "type": "unauthorized",
    }
    r = client.get("/api/sessions/nope", headers=h)
    assert r.status_code == 404 and r.json()["detail"][0]["loc"] == ["path", "id"]


def test_method_not_allowed_names_every_method_of_the_path(client):
    sid, h, _ = new_session(client)
    for path, methods in ((f"/api/sessions/{sid}/answers", {"GET", "POST"}), ("/api/sessions", {"POST"})):
        for method in ("OPTIONS", "PUT", "DELETE"):
            r = client.request(method, path, headers=h)
            assert r.status_code == 405, (method, path)
            assert set(r.headers["allow"].split(", ")) == methods
            assert error_text(r)


def test_conflicts_are_409(client):
    sid, h, _ = new_session(client, "study")
    r = client.post(f"/api/sessions/{sid}/infer", json={}, headers=h)
    assert r.status_code == 409 and r.json()["detail"][0]["type"] == "conflict"
    r = client.post(f"/api/sessions/{sid}/comparison", headers=h)
    assert r.status_code == 409 and "specification" in error_text(r)
