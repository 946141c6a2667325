"""A real server on loopback: concurrent participants, SIGKILL and restart, escaping."""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

from .conftest import ADMIN, Server, http, scene

#: The training step's count: a study session stores no more (issue 17).
PER_PARTICIPANT = 5


def _participant(url: str, i: int, acked: list, lock: threading.Lock, stop: threading.Event | None = None) -> None:
    status, s = http("POST", url + "/api/sessions", {"mode": "study", "meta": {"n": i}})
    assert status == 201, s
    sid, tok = s["id"], s["token"]
    with lock:
        acked.append(("session", sid, None))
    for k in range(PER_PARTICIPANT):
        if stop is not None and stop.is_set():
            return
        status, d = http("POST", f"{url}/api/sessions/{sid}/demonstrations",
                         {"phase": "training", "scene": scene(1 + k % 3, x0=4 + i % 5)}, tok)
        if status != 201:
            return
        with lock:
            acked.append(("demonstration", sid, (d["id"], 1 + k % 3)))
    status, a = http("POST", f"{url}/api/sessions/{sid}/answers", {"key": "description", "value": f"participant {i}"},
                     tok)
    if status == 201:
        with lock:
            acked.append(("answer", sid, a["id"]))


def _check(url: str, acked: list) -> dict:
    status, data = http("GET", url + "/api/admin/export", token=ADMIN)
    assert status == 200
    by_id = {s["id"]: s for s in data["sessions"]}
    for kind, sid, extra in acked:
        assert sid in by_id, f"acknowledged session {sid} lost"
        s = by_id[sid]
        if kind == "demonstration":
            did, n_red = extra
            demo = next((d for d in s["demonstrations"] if d["id"] == did), None)
            assert demo is not None, f"acknowledged demonstration {did} lost"
            assert sum(o["class"] == "R" for o in demo["scene"]["objects"]) == n_red  # intact, not just present
        elif kind == "answer":
            assert any(a["id"] == extra for a in s["answers"])
    return by_id


def test_twenty_concurrent_participants_lose_nothing(server):
    acked: list = []
    lock = threading.Lock()
    with ThreadPoolExecutor(20) as pool:
        for f in [pool.submit(_participant, server.url, i, acked, lock) for i in range(20)]:
            f.result()
    by_id = _check(server.url, acked)
    assert len(by_id) == 20
    assert sum(len(s["demonstrations"]) for s in by_id.values()) == 20 * PER_PARTICIPANT
    groups = [s["group"] for s in by_id.values()]
    assert groups.count("A") == groups.count("B") == 10  # balanced under concurrency


def test_sigkill_and_restart_loses_nothing_acknowledged(tmp_path):
    srv = Server(tmp_path / "crash.db").start()
    acked: list = []
    lock = threading.Lock()
    stop = threading.Event()
    try:
        pool = ThreadPoolExecutor(8)
        futures = [pool.submit(_participant, srv.url, i, acked, lock, stop) for i in range(8)]
        # Kill in the middle of the load, once some writes are acknowledged.
        deadline = threading.Event()
        for _ in range(200):
            with lock:
                if sum(k == "demonstration" for k, _, _ in acked) >= 12:
                    break
            deadline.wait(0.02)
        srv.kill()
        stop.set()
        for f in futures:
            try:
                f.result(timeout=30)
            except Exception:
                pass  # requests in flight when the server died
        pool.shutdown()
        with lock:
            snapshot = list(acked)
        assert sum(k == "demonstration" for k, _, _ in snapshot) >= 12
        srv.start()
        _check(srv.url, snapshot)
        # And the restarted server keeps working.
        status, s = http("POST", srv.url + "/api/sessions", {})
        assert status == 201
    finally:
        srv.stop()


def test_free_text_is_stored_verbatim(server):
    evil = '<script>alert("x")</script><img src=x onerror=alert(1)> & "quotes"'
    status, s = http("POST", server.url + "/api/sessions", {"mode": "study"})
    status, _ = http("POST", f"{server.url}/api/sessions/{s['id']}/answers", {"key": "description", "value": evil},
                     s["token"])
    assert status == 201
    status, data = http("GET", f"{server.url}/api/sessions/{s['id']}/export", token=s["token"])
    assert data["answers"][0]["value"] == evil  # stored as typed; the pages escape it on display
