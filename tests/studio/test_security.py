"""Hostile input and web safety: bodies that never give a 500, headers on every
response, CORS off, parameterised SQL, tokens, and a SIGKILL inside a
multi-row transaction."""

from __future__ import annotations

import ast
import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .conftest import ADMIN, error_text, new_session, scene

ADMIN_H = {"Authorization": f"Bearer {ADMIN}"}
STUDIO_SRC = Path(__file__).resolve().parents[2] / "src" / "parcc" / "studio"

json_values = st.recursive(
    (st.none() | st.booleans() | st.integers(-(10**20), 10**20)
     | st.floats(allow_nan=False, allow_infinity=False) | st.text(max_size=6)),
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(st.sampled_from(["space", "objects", "x", "class", "width", "id", "k"]), inner, max_size=4)
    ),
    max_leaves=15,
)


# -- hostile bodies ------------------------------------------------------------------


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(value=json_values)
def test_random_scenes_get_201_or_a_located_422(client, value):
    sid, h, _ = new_session(client)
    r = client.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "training", "scene": value}, headers=h)
    assert r.status_code in (201, 422), (r.status_code, r.text)
    if r.status_code == 422:
        assert error_text(r).startswith("scene"), r.text  # the library's located message, in the one error shape


@pytest.mark.parametrize(
    "body, status, words",
    [
        (b'{"phase": "t", "scene": ' + b"[" * 100_000 + b"]" * 100_000 + b"}", 422, "limits.max_json_depth"),
        (b'{"meta": ' + b'{"a":' * 40 + b"1" + b"}" * 40 + b"}", 422, "limits.max_json_depth"),
        (b'{"phase": "t", "scene": {"space": {"xmin": ' + b"9" * 5000 + b"}}}", 400, ""),
        (b'{"phase": "\xff\xfe"}', 400, ""),
        (b'{"phase": "t", "scene": {"space": {"xmin": NaN, "ymin": 0, "xmax": 1, "ymax": 1}, '
         b'"objects": []}}', 422, "finite"),
        (b'{"phase": "t", "scene": {"space": {"xmin": 1e999, "ymin": 0, "xmax": 1, "ymax": 1}, '
         b'"objects": []}}', 422, "finite"),
        (b'{"phase": "t"', 400, "the body is not JSON: Expecting ',' delimiter at line 1, column 14"),
        (b'{"phase":\n  }', 400, "Expecting value at line 2, column 3"),
    ],
)
def test_hostile_bodies_are_refused_not_crashed_on(client, body, status, words):
    sid, h, _ = new_session(client)
    url = "/api/sessions" if body.startswith(b'{"meta"') else f"/api/sessions/{sid}/demonstrations"
    r = client.post(url, content=body, headers={**h, "Content-Type": "application/json"})
    assert r.status_code == status, r.text
    assert words in r.text
    assert client.get(f"/api/sessions/{sid}/demonstrations", headers=h).json() == []


def test_json_depth_limit_is_configurable(tmp_path):
    from fastapi.testclient import TestClient

    from parcc.studio.app import create_app

    deep = {"k": 1}
    for _ in range(40):
        deep = {"k": deep}
    with TestClient(create_app(tmp_path / "d.db", admin_token=ADMIN, config={"limits": {"max_json_depth": 64}})) as c:
        sid, h, _ = new_session(c)
        assert c.post(f"/api/sessions/{sid}/events", json={"kind": "x", "data": deep}, headers=h).status_code == 201
        # ...and what was stored can be read back (deeper data made every later read a 500).
        assert c.get(f"/api/sessions/{sid}/export", headers=h).status_code == 200
        assert c.get("/api/admin/export", headers=ADMIN_H).status_code == 200


def test_sql_injection_through_names_is_stored_as_text(client):
    sid, h, _ = new_session(client)
    evil = "x'); DROP TABLE sessions; --"
    r = client.post(f"/api/sessions/{sid}/events", json={"kind": "k", "data": {"v": evil}}, headers=h)
    assert r.status_code == 201
    r = client.post(f"/api/sessions/{sid}/answers", json={"key": evil, "value": evil}, headers=h)
    assert r.status_code == 422  # key pattern
    assert client.get(f"/api/sessions/{sid}/demonstrations?phase={evil}", headers=h).json() == []
    assert client.get("/api/sessions/x' OR '1'='1/demonstrations", headers=h).status_code == 404
    assert client.get(f"/api/sessions/{sid}/export", headers=h).json()["events"][0]["data"] == {"v": evil}
    assert len(client.get("/api/admin/export", headers=ADMIN_H).json()["sessions"]) == 1


# -- headers and CORS -------------------------------------------------------------------


def test_security_headers_on_every_kind_of_response(client):
    sid, h, _ = new_session(client)
    responses = {
        "page": client.get("/study"),
        "static": client.get("/static/editor.js"),
        "api": client.get("/api/config"),
        "401": client.get(f"/api/sessions/{sid}"),
        "404": client.get("/no/such/path"),
        "422": client.post(f"/api/sessions/{sid}/demonstrations", json={"phase": "t", "scene": 3}, headers=h),
        "413": client.post("/api/validate", content=b"x" * 2_000_000, headers={"Content-Type": "application/json"}),
    }
    for name, r in responses.items():
        hd = r.headers
        assert hd.get("x-content-type-options") == "nosniff", name
        assert hd.get("x-frame-options") == "DENY", name
        assert hd.get("referrer-policy") == "no-referrer", name
        assert hd.get("cache-control") == "no-store", name
        csp = hd.get("content-security-policy", "")
        assert "frame-ancestors 'none'" in csp and "script-src 'self'" in csp and "unsafe-inline" not in csp, \
            (name, csp)
        assert "server" not in hd or "uvicorn" not in hd["server"].lower()
    assert responses["413"].status_code == 413


def test_cors_is_off(client):
    evil = {"Origin": "http://evil.example"}
    pre = client.options("/api/sessions", headers={**evil, "Access-Control-Request-Method": "POST",
                                                   "Access-Control-Request-Headers": "authorization"})
    assert pre.status_code in (400, 405)  # no CORS middleware answers the preflight
    for r in (pre, client.get("/api/config", headers=evil), client.post("/api/sessions", json={}, headers=evil)):
        assert not any(k.lower().startswith("access-control-") for k in r.headers), dict(r.headers)


# -- source checks ----------------------------------------------------------------------

#: Names that may appear inside an f-string of SQL: each is bound to a constant
#: (a table or column name from ``_RECORD_FIELD``/``_RECORD_TABLES``, or a
#: string of ``?`` placeholders), never to request data.
_SQL_FSTRING_NAMES = {"table", "a", "b", "marks"}


def _sql_calls():
    for path in sorted(STUDIO_SRC.glob("*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr in ("execute", "executemany", "executescript")):
                yield path.name, node


def test_every_sql_statement_is_parameterised():
    calls = list(_sql_calls())
    assert len(calls) >= 15, "the studio's SQL was not found"
    for name, call in calls:
        where = f"{name}:{call.lineno}"
        sql = call.args[0]
        if isinstance(sql, ast.Constant):
            assert isinstance(sql.value, str), where
            text = sql.value
        elif isinstance(sql, ast.JoinedStr):
            for part in sql.values:
                if isinstance(part, ast.FormattedValue):
                    assert isinstance(part.value, ast.Name) and part.value.id in _SQL_FSTRING_NAMES, \
                        f"{where}: {ast.unparse(part.value)} formatted into SQL"
            text = "".join(p.value for p in sql.values if isinstance(p, ast.Constant))
        elif isinstance(sql, ast.Name) and sql.id == "stmt":
            continue  # the migrations: module constants, split on ';'
        else:
            pytest.fail(f"{where}: SQL built by {type(sql).__name__}: {ast.unparse(sql)}")
        if "?" in text:
            assert len(call.args) == 2, f"{where}: placeholders without parameters"
        assert "%s" not in text and "{" not in text, where
    # No SQL anywhere is built with % or .format().
    for path in STUDIO_SRC.glob("*.py"):
        src = path.read_text()
        for bad in ('" % (', "' % (", '".format(', "'.format("):
            for line in src.splitlines():
                if bad in line and any(w in line.upper() for w in ("SELECT", "INSERT", "UPDATE", "DELETE", "WHERE")):
                    pytest.fail(f"{path.name}: {line.strip()}")


def test_formatted_sql_names_are_constants():
    from parcc.studio import db

    # The f-strings' table and column names can only come from these tables.
    assert set(db._RECORD_FIELD) == set(db._RECORD_TABLES)
    for table, cols in db._RECORD_FIELD.items():
        assert all(c.isidentifier() for c in (table, *cols))


def test_tokens_use_secrets_and_constant_time_comparison():
    from parcc.studio import auth

    src = (STUDIO_SRC / "auth.py").read_text()
    assert "secrets.token_urlsafe(32)" in src and "hmac.compare_digest" in src
    tree = ast.parse(src)
    # No token is ever compared with == or !=.
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare) and any(isinstance(op, (ast.Eq, ast.NotEq)) for op in node.ops):
            names = ({n.id for n in ast.walk(node) if isinstance(n, ast.Name)}
                     | {n.attr for n in ast.walk(node) if isinstance(n, ast.Attribute)})
            assert not names & {"token", "admin_token", "token_hash"}, ast.unparse(node)
    for other in STUDIO_SRC.glob("*.py"):
        assert "import random" not in other.read_text(), f"{other.name}: tokens and coins come from secrets"
    tokens = {auth.new_token() for _ in range(200)}
    assert len(tokens) == 200 and min(len(t) for t in tokens) >= 43  # 32 random bytes


# -- a SIGKILL inside a multi-row transaction -------------------------------------------

_CHILD = textwrap.dedent(
    """
    import sys, time
    from parcc.studio.db import Database

    class Slow:
        # Wraps a connection: stops, mid-transaction, after the first row of
        # the step, so that the parent can SIGKILL the process right there.
        def __init__(self, conn):
            self.conn, self.inserts = conn, 0
        def execute(self, sql, *args):
            cur = self.conn.execute(sql, *args)
            if sql.startswith("INSERT INTO results") and STOP:
                self.inserts += 1
                if self.inserts == 1:
                    print("mid-step", flush=True)
                    time.sleep(60)
            return cur
        def __getattr__(self, name):
            return getattr(self.conn, name)

    path, sid, STOP = sys.argv[1], sys.argv[2], sys.argv[3] == "stop"
    db = Database(path)
    connect = db._connect
    db._connect = lambda: Slow(connect())
    db.add_comparison(sid, [("inference", {"spec": "x" * 5000}), ("comparison", {"left": "C_D", "pad": "y" * 50000})])
    print("done", flush=True)
    """
)


def test_sigkill_during_a_multi_row_step_leaves_no_half_step(tmp_path):
    from parcc.studio.db import Database

    path = tmp_path / "step.db"
    db = Database(path)
    db.create_session("s1", "h", "everyday", lambda counts: None)
    db.add_demonstration("s1", "training", scene())

    def run(mode: str) -> str:
        p = subprocess.Popen([sys.executable, "-c", _CHILD, str(path), "s1", mode],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = p.stdout.readline().strip()
        if line == "mid-step":
            os.kill(p.pid, signal.SIGKILL)
        p.wait(30)
        p.stdout.close()
        p.stderr.close()
        return line

    assert run("stop") == "mid-step"
    conn = sqlite3.connect(path)
    try:
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        assert conn.execute("SELECT COUNT(*) FROM results").fetchone()[0] == 0  # neither row, not one of two
        assert conn.execute("SELECT COUNT(*) FROM demonstrations").fetchone()[0] == 1  # earlier commits stand
    finally:
        conn.close()
    # The same step without the kill writes both rows: the check above can fail.
    assert run("go") == "done"
    assert sorted(r["kind"] for r in Database(path).results("s1")) == ["comparison", "inference"]


def test_inference_candidate_budget_is_a_studio_limit(tmp_path):
    from fastapi.testclient import TestClient

    from parcc.studio.app import create_app

    with TestClient(create_app(tmp_path / "b.db", admin_token=ADMIN, config={"limits": {"max_candidates": 1000}})) as c:
        sid, h, _ = new_session(c)
        for k in range(3):
            r = c.post(f"/api/sessions/{sid}/demonstrations",
                       json={"phase": "demonstration", "scene": scene(2, x0=4 + k)}, headers=h)
            assert r.status_code == 201
        ok = c.post(f"/api/sessions/{sid}/infer", json={"max_length": 1}, headers=h)
        assert ok.status_code == 200, ok.text
        r = c.post(f"/api/sessions/{sid}/infer", json={"template": "free", "negation": True, "max_length": 4},
                   headers=h)
        # 409: the same settings pass on demonstrations with fewer classes.
        assert r.status_code == 409 and "limits.max_candidates" in error_text(r) and "1,000" in error_text(r), r.text
        assert r.json()["detail"][0]["type"] == "budget"


def test_admin_csv_has_no_formula_cells(client):
    # A spreadsheet runs a cell that starts with '=', '+', '@' (and tab or CR
    # before them) as a formula: participants' text must never start a cell.
    import csv
    import io

    sid, h, _ = new_session(client, "study")
    evil = '=HYPERLINK("http://evil.example","click")'
    r = client.post(f"/api/sessions/{sid}/answers", json={"key": "description", "value": evil}, headers=h)
    assert r.status_code == 201
    r = client.post(f"/api/sessions/{sid}/events", json={"kind": "k", "data": "+cmd|' /C calc'!A0"}, headers=h)
    assert r.status_code == 201
    assert client.post("/api/sessions", json={"meta": {"=x": "@SUM(1)"}}).status_code == 201
    text = client.get("/api/admin/export?format=csv", headers=ADMIN_H).text
    cells = [c for row in csv.reader(io.StringIO(text)) for c in row]
    assert json.dumps(evil) in cells  # the text is there, quoted as JSON
    assert not [c for c in cells if c[:1] in ("=", "+", "@", "\t", "\r")]
