"""Load and crash test of the studio on loopback.

Starts ``parcc serve`` on 127.0.0.1 (a free port, a temporary database), runs
``--clients`` concurrent clients that each create a session and post
``--demos`` demonstrations, and checks through the admin export that every
acknowledged write is there.  Then the crash run: the same load, ``kill -9``
of the server once ``--crash-at`` of the writes are acknowledged, a restart on
the same file, and a check that every acknowledged demonstration is present
and byte-equal to what the server stored for it (the canonical scene JSON).

    python bench/bench_load.py [--clients 50] [--demos 20] [--crash-at 0.4]

Prints what it measured; exits 1 if any acknowledged write is missing.
"""

from __future__ import annotations

import argparse
import json
import sqlite3
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx

from parcc.scene import Scene
from parcc.studio.process import ServerProcess

ADMIN = "bench-admin-token-0123456789abcdef"


def demo_scene(client: int, k: int) -> dict:
    """A distinct valid scene per (client, k), with a float and a unicode id."""
    objs = [
        {"id": "wallS", "class": "WallS", "x": 10, "y": 0.5, "width": 20, "height": 1, "fixed": True},
        {"id": f"r\u00e9d{k}", "class": "R", "x": 1.5 + (k % 9) * 2, "y": 2.5, "width": 2, "height": 2},
        {"id": "g", "class": "G", "x": 3 + (client % 7) * 2.125, "y": 6.25, "width": 1.5, "height": 2.5},
    ]
    return {"space": {"xmin": 0, "ymin": 0, "xmax": 20, "ymax": 20}, "tolerance": 0.001, "objects": objs,
            "meta": {"client": client, "k": k}}


def canonical(scene: dict) -> str:
    """The exact text the studio stores for a scene (see ``parcc.studio.db``)."""
    return json.dumps(Scene.from_dict(scene).to_dict(), ensure_ascii=False, separators=(",", ":"), allow_nan=False)


class Load:
    """``clients`` threads, each a session and ``demos`` posts; records acks."""

    def __init__(self, url: str, clients: int, demos: int) -> None:
        self.url, self.clients, self.demos = url, clients, demos
        self.lock = threading.Lock()
        self.acked: dict[int, tuple[str, int, int]] = {}  # demo id -> (session, client, k)
        self.sessions: dict[int, str] = {}
        self.latencies: list[float] = []
        self.errors = 0
        self.stop = threading.Event()

    def client(self, i: int) -> None:
        with httpx.Client(base_url=self.url, timeout=30) as c:
            try:
                r = c.post("/api/sessions", json={"mode": "study", "meta": {"client": i}})
            except httpx.HTTPError:
                with self.lock:
                    self.errors += 1
                return
            if r.status_code != 201:
                with self.lock:
                    self.errors += 1
                return
            sid, tok = r.json()["id"], r.json()["token"]
            with self.lock:
                self.sessions[i] = sid
            h = {"Authorization": f"Bearer {tok}"}
            for k in range(self.demos):
                if self.stop.is_set():
                    return
                t0 = time.perf_counter()
                try:
                    r = c.post(f"/api/sessions/{sid}/demonstrations",
                               json={"phase": "training", "scene": demo_scene(i, k)}, headers=h)
                except httpx.HTTPError:
                    with self.lock:
                        self.errors += 1
                    return  # the server is gone (the crash run)
                dt = time.perf_counter() - t0
                with self.lock:
                    if r.status_code == 201:
                        self.acked[r.json()["id"]] = (sid, i, k)
                        self.latencies.append(dt)
                    else:
                        self.errors += 1

    def run(self, kill_after: int | None = None, on_kill=None, deadline: float = 300) -> float:
        threads = [threading.Thread(target=self.client, args=(i,), daemon=True) for i in range(self.clients)]
        t0 = time.perf_counter()
        for t in threads:
            t.start()
        if kill_after is not None:
            while time.perf_counter() - t0 < deadline:
                with self.lock:
                    if len(self.acked) >= kill_after:
                        break
                time.sleep(0.002)
            on_kill()
            self.stop.set()
        for t in threads:
            t.join(max(1.0, deadline - (time.perf_counter() - t0)))
        return time.perf_counter() - t0


def verify(url: str, db: Path, load: Load) -> dict:
    """Every acknowledged demonstration in the export, intact, and byte-equal in the file."""
    r = httpx.get(url + "/api/admin/export", headers={"Authorization": f"Bearer {ADMIN}"}, timeout=60)
    r.raise_for_status()
    stored = {d["id"]: (s["id"], d) for s in r.json()["sessions"] for d in s["demonstrations"]}
    session_ids = {s["id"] for s in r.json()["sessions"]}
    conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    try:
        raw = dict(conn.execute("SELECT id, scene FROM demonstrations"))
        integrity = conn.execute("PRAGMA integrity_check").fetchone()[0]
    finally:
        conn.close()
    missing = wrong_session = not_equal = 0
    for did, (sid, i, k) in load.acked.items():
        if did not in stored:
            missing += 1
            continue
        got_sid, d = stored[did]
        expected = canonical(demo_scene(i, k))
        if got_sid != sid:
            wrong_session += 1
        if raw.get(did) != expected or json.dumps(d["scene"], ensure_ascii=False, separators=(",", ":")) != expected:
            not_equal += 1
    return {"acked": len(load.acked), "stored": len(stored), "missing": missing, "wrong_session": wrong_session,
            "not_byte_equal": not_equal, "integrity": integrity,
            "sessions_missing": sum(1 for sid in load.sessions.values() if sid not in session_ids)}


def pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(q * (len(xs) - 1))))] if xs else float("nan")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clients", type=int, default=50)
    ap.add_argument("--demos", type=int, default=20)
    ap.add_argument("--crash-at", type=float, default=0.4, help="kill -9 once this share of the writes is acknowledged")
    ap.add_argument("--deadline", type=float, default=300, help="seconds per run at most")
    args = ap.parse_args()
    total = args.clients * args.demos
    failed = False
    with tempfile.TemporaryDirectory() as tmp:
        # -- load --------------------------------------------------------------------
        db = Path(tmp) / "load.db"
        srv = ServerProcess(db, ADMIN)
        startup = srv.start().startup_seconds
        try:
            load = Load(srv.url, args.clients, args.demos)
            wall = load.run(deadline=args.deadline)
            v = verify(srv.url, db, load)
        finally:
            srv.stop()
        lat = load.latencies
        print(f"load: {args.clients} clients x {args.demos} demonstrations on 127.0.0.1 "
              f"(server start-up {startup:.2f} s)")
        print(f"  acknowledged {v['acked']} of {total} in {wall:.2f} s: {v['acked'] / wall:.1f} writes/s; "
              f"errors {load.errors}")
        print(f"  latency p50 {1000 * statistics.median(lat):.1f} ms, p95 {1000 * pct(lat, 0.95):.1f} ms, "
              f"p99 {1000 * pct(lat, 0.99):.1f} ms, max {1000 * max(lat):.1f} ms")
        print(f"  afterwards: stored {v['stored']}, acknowledged but missing {v['missing']}, "
              f"not byte-equal {v['not_byte_equal']}, in the wrong session {v['wrong_session']}, "
              f"sessions missing {v['sessions_missing']}, integrity {v['integrity']}")
        failed |= bool(v["missing"] or v["not_byte_equal"] or v["wrong_session"] or v["sessions_missing"]
                       or v["acked"] != total or v["integrity"] != "ok")

        # -- crash ---------------------------------------------------------------------
        db = Path(tmp) / "crash.db"
        srv = ServerProcess(db, ADMIN)
        srv.start()
        try:
            load = Load(srv.url, args.clients, args.demos)
            kill_after = max(1, int(args.crash_at * total))
            killed_at: list[float] = []
            wall = load.run(kill_after=kill_after, on_kill=lambda: (srv.kill(), killed_at.append(len(load.acked))),
                            deadline=args.deadline)
            acked_at_kill = len(load.acked)
            restart = srv.start().startup_seconds
            v = verify(srv.url, db, load)
            # The restarted server takes writes again.
            ok_after = httpx.post(srv.url + "/api/sessions", json={}, timeout=10).status_code == 201
        finally:
            srv.stop()
        print(f"crash: kill -9 after {killed_at[0]} acknowledged writes ({wall:.2f} s of load), "
              f"restart in {restart:.2f} s")
        print(f"  acknowledged {acked_at_kill}; stored after restart {v['stored']} "
              f"(unacknowledged but committed {v['stored'] - acked_at_kill + v['missing']}); "
              f"requests cut off {load.errors}")
        print(f"  acknowledged but missing {v['missing']}, not byte-equal {v['not_byte_equal']}, "
              f"in the wrong session {v['wrong_session']}, sessions missing {v['sessions_missing']}, "
              f"integrity {v['integrity']}, writes after restart {'ok' if ok_after else 'FAILED'}")
        failed |= bool(v["missing"] or v["not_byte_equal"] or v["wrong_session"] or v["sessions_missing"]
                       or v["integrity"] != "ok" or not ok_after)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
