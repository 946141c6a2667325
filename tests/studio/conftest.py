"""Fixtures for the studio: an app over a real SQLite file, and a real server."""

from __future__ import annotations

import json
import urllib.request
import warnings
from pathlib import Path

import pytest

from parcc.studio.process import ServerProcess

with warnings.catch_warnings():
    # Starlette's TestClient warns about httpx on import; it works, and the
    # warning says nothing about this package.
    warnings.simplefilter("ignore")
    import fastapi.testclient  # noqa: F401

ADMIN = "admin-token-for-tests-0123456789"
ARTIFACTS = Path(__file__).parent / "artifacts"
CHROMIUM = "/usr/bin/chromium"


def scene(n_red: int = 2, *, x0: float = 5, tolerance: float | None = None) -> dict:
    """A small valid scene: the box's walls and ``n_red`` red objects in a row."""
    objs = [
        {"id": "wallS", "class": "WallS", "x": 10, "y": 3.5, "width": 14, "height": 1, "fixed": True},
        {"id": "wallN", "class": "WallN", "x": 10, "y": 16.5, "width": 14, "height": 1, "fixed": True},
    ]
    objs += [{"id": f"R{i}", "class": "R", "x": x0 + 2 * i, "y": 5, "width": 2, "height": 2} for i in range(n_red)]
    d = {"space": {"xmin": 0, "ymin": 0, "xmax": 24, "ymax": 24}, "objects": objs}
    if tolerance is not None:
        d["tolerance"] = tolerance
    return d


@pytest.fixture
def app(tmp_path):
    from parcc.studio.app import create_app

    return create_app(tmp_path / "studio.db", admin_token=ADMIN)


@pytest.fixture
def client(app):
    from fastapi.testclient import TestClient

    with TestClient(app) as c:
        yield c


def new_session(client, mode: str = "everyday"):
    r = client.post("/api/sessions", json={"mode": mode})
    assert r.status_code == 201, r.text
    d = r.json()
    return d["id"], {"Authorization": f"Bearer {d['token']}"}, d


class Server(ServerProcess):
    """``parcc serve`` in a child process (so that it can be SIGKILLed), with the tests' admin token."""

    def __init__(self, db: Path, config: Path | None = None) -> None:
        super().__init__(db, ADMIN, config)


@pytest.fixture
def server(tmp_path):
    s = Server(tmp_path / "served.db").start()
    try:
        yield s
    finally:
        s.stop()


def http(method: str, url: str, body=None, token: str | None = None, timeout: float = 30):
    """(status, parsed JSON) without raising on 4xx."""
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, method=method)
    req.add_header("Content-Type", "application/json")
    if token:
        req.add_header("Authorization", f"Bearer {token}")
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return r.status, json.loads(r.read() or b"null")
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"null")


def error_text(r) -> str:
    """The messages of an error answer, after checking that it has the studio's one error shape."""
    from parcc.studio.problems import Error

    body = Error.model_validate(r.json())
    return "; ".join(item.msg for item in body.detail)
