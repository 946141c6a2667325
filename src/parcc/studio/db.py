"""The studio's storage: one SQLite file in WAL mode.

Every write runs in its own ``BEGIN IMMEDIATE`` transaction and is committed
(with ``synchronous=FULL``) before the call returns, so a request that got its
answer survives a ``kill -9`` of the server.  A study step that writes several
rows writes them in one transaction: after a crash either all are there or none.

Each call opens its own connection: requests run on a thread pool, and SQLite
connections are cheap next to an fsync.  All SQL is parameterised.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

__all__ = ["Database", "Session", "GroupCounts", "DuplicateParticipant", "SessionGone", "Added", "SCHEMA_VERSION",
           "MIGRATIONS", "EXPORT_FORMAT", "iso"]

#: Migration n (1-based) takes the schema from version n-1 to n.  Never edit
#: a released migration: append a new one.
MIGRATIONS: tuple[str, ...] = (
    # 1: sessions, demonstrations, answers, events, results
    """
    CREATE TABLE sessions (
        id TEXT PRIMARY KEY,
        token_hash TEXT NOT NULL,
        mode TEXT NOT NULL CHECK (mode IN ('study', 'everyday')),
        grp TEXT,
        created REAL NOT NULL,
        meta TEXT NOT NULL DEFAULT '{}'
    );
    CREATE TABLE demonstrations (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        session_id TEXT NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
        phase TEXT NOT NULL,
        scene TEXT NOT NULL,
        created REAL NOT NULL
    );
    CREATE INDEX demonstrations_session ON demonstrations(session_id, phase);
    CREATE TABLE answers (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        session_id TEXT NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
        key TEXT NOT NULL,
        value TEXT NOT NULL,
        created REAL NOT NULL
    );
    CREATE INDEX answers_session ON answers(session_id, key);
    CREATE TABLE events (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        session_id TEXT NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
        kind TEXT NOT NULL,
        data TEXT NOT NULL,
        created REAL NOT NULL
    );
    CREATE INDEX events_session ON events(session_id);
    CREATE TABLE results (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        session_id TEXT NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
        kind TEXT NOT NULL,
        data TEXT NOT NULL,
        created REAL NOT NULL
    );
    CREATE INDEX results_session ON results(session_id, kind);
    """,
    # 2: the study operator's columns: a recruitment id (one session each), a
    # withdrawal code's hash, the step reached and when the study was
    # completed; the log of withdrawals (what was deleted, not who).
    """
    ALTER TABLE sessions ADD COLUMN participant TEXT;
    CREATE UNIQUE INDEX sessions_participant ON sessions(participant) WHERE participant IS NOT NULL;
    ALTER TABLE sessions ADD COLUMN withdraw_hash TEXT;
    CREATE UNIQUE INDEX sessions_withdraw ON sessions(withdraw_hash) WHERE withdraw_hash IS NOT NULL;
    ALTER TABLE sessions ADD COLUMN step INTEGER;
    ALTER TABLE sessions ADD COLUMN step_kind TEXT;
    ALTER TABLE sessions ADD COLUMN completed REAL;
    CREATE TABLE withdrawals (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        session_id TEXT NOT NULL,
        mode TEXT NOT NULL,
        grp TEXT,
        session_created REAL NOT NULL,
        step INTEGER,
        step_kind TEXT,
        deleted TEXT NOT NULL,
        created REAL NOT NULL
    );
    """,
    # 3: a client-generated submission id per demonstration and answer, so that
    # a retry, a double click or a second tab stores nothing twice (issue 17)
    """
    ALTER TABLE demonstrations ADD COLUMN submission TEXT;
    CREATE UNIQUE INDEX demonstrations_submission ON demonstrations(session_id, submission);
    ALTER TABLE answers ADD COLUMN submission TEXT;
    CREATE UNIQUE INDEX answers_submission ON answers(session_id, submission);
    """,
)
SCHEMA_VERSION = len(MIGRATIONS)
#: The ``format`` of :meth:`Database.export`'s document (the admin's JSON export).
EXPORT_FORMAT = "parcc-studio-export/1"

_RECORD_TABLES = ("demonstrations", "answers", "events", "results")
_RECORD_FIELD = {
    "demonstrations": ("phase", "scene"),
    "answers": ("key", "value"),
    "events": ("kind", "data"),
    "results": ("kind", "data"),
}


def iso(ts: float | None) -> str | None:
    """A stored time (seconds since the epoch) in ISO 8601, UTC, to the millisecond."""
    if ts is None:
        return None
    return datetime.fromtimestamp(ts, timezone.utc).isoformat(timespec="milliseconds")


@dataclass(frozen=True, slots=True)
class GroupCounts:
    """Study sessions per group when a new one starts: ``completed`` ones, and
    all ``started`` ones (completed, in progress or abandoned)."""

    completed: dict[str | None, int]
    started: dict[str | None, int]


class SessionGone(Exception):
    """The session was deleted (withdrawn) while a request of it was running."""


class DuplicateParticipant(Exception):
    """A study session for this recruitment id exists already."""

    def __init__(self, participant: str, created: float) -> None:
        super().__init__(participant)
        self.participant, self.created = participant, created


@dataclass(frozen=True, slots=True)
class Session:
    """One row of ``sessions``: who the session is, not what it stored.

    ``group`` is the column ``grp`` (``GROUP`` is an SQL keyword); it is
    ``None`` for everyday sessions.
    """

    id: str
    token_hash: str
    mode: str
    group: str | None
    created: float
    meta: dict[str, Any] = field(default_factory=dict)
    participant: str | None = None
    completed: float | None = None


@dataclass(frozen=True, slots=True)
class Added:
    """What :meth:`Database.add_submission` did.

    ``outcome`` is ``"new"`` (stored as ``id``), ``"repeat"`` (the submission
    id was stored before, as ``id``, with the same name and payload),
    ``"different"`` (stored before as ``id``, with another name or payload:
    nothing written) or ``"full"`` (``count`` rows of the name already, the
    limit: nothing written, ``id`` is ``None``).
    """

    id: int | None
    outcome: str
    count: int = 0


def _rowid(cur: sqlite3.Cursor) -> int:
    # Set by every INSERT; None only on a cursor that never inserted.
    assert cur.lastrowid is not None
    return cur.lastrowid


def _dumps(value: Any) -> str:
    return json.dumps(value, ensure_ascii=False, separators=(",", ":"), allow_nan=False)


class Database:
    """The studio's SQLite file; created and migrated on first use."""

    def __init__(self, path: str | Path, *, readonly: bool = False) -> None:
        self.path = str(path)
        self.readonly = readonly
        self._writer = threading.Lock()
        if readonly:
            # For analysis: never create, migrate or write the file.
            v = self.version()
            if v != SCHEMA_VERSION:
                raise RuntimeError(f"{self.path}: schema version {v}, but this parcc reads version {SCHEMA_VERSION}")
            return
        conn = self._connect()
        try:
            conn.execute("PRAGMA journal_mode=WAL")
        finally:
            conn.close()
        self.migrate()

    # -- connections -----------------------------------------------------------
    def _connect(self) -> sqlite3.Connection:
        if self.readonly:
            uri = Path(self.path).resolve().as_uri() + "?mode=ro"
            conn = sqlite3.connect(uri, uri=True, timeout=30.0, isolation_level=None, check_same_thread=False)
            conn.row_factory = sqlite3.Row
            return conn
        conn = sqlite3.connect(self.path, timeout=30.0, isolation_level=None, check_same_thread=False)
        conn.row_factory = sqlite3.Row
        conn.execute("PRAGMA foreign_keys=ON")
        conn.execute("PRAGMA synchronous=FULL")
        conn.execute("PRAGMA busy_timeout=30000")
        return conn

    @contextmanager
    def write(self) -> Iterator[sqlite3.Connection]:
        """A write transaction, committed when the block ends without error."""
        conn = self._connect()
        try:
            # One writer at a time in this process, queued on a lock: SQLite's
            # own busy handler polls with sleeps of up to 100 ms, which under
            # 50 concurrent writers made the slowest writes wait seconds.
            with self._writer:
                conn.execute("BEGIN IMMEDIATE")
                try:
                    yield conn
                except BaseException:
                    conn.execute("ROLLBACK")
                    raise
                conn.execute("COMMIT")
        finally:
            conn.close()

    @contextmanager
    def read(self) -> Iterator[sqlite3.Connection]:
        conn = self._connect()
        try:
            conn.execute("BEGIN")  # one consistent snapshot for the whole read
            yield conn
            conn.execute("COMMIT")
        finally:
            conn.close()

    # -- schema ----------------------------------------------------------------
    def version(self) -> int:
        with self.read() as conn:
            row = conn.execute("SELECT name FROM sqlite_master WHERE type='table' AND name='schema_version'").fetchone()
            if row is None:
                return 0
            return int(conn.execute("SELECT version FROM schema_version").fetchone()[0])

    def migrate(self) -> int:
        """Bring the schema up to :data:`SCHEMA_VERSION`; returns the version."""
        with self.write() as conn:
            conn.execute("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL)")
            row = conn.execute("SELECT version FROM schema_version").fetchone()
            if row is None:
                conn.execute("INSERT INTO schema_version (version) VALUES (0)")
                current = 0
            else:
                current = int(row[0])
            if current > SCHEMA_VERSION:
                raise RuntimeError(f"{self.path}: schema version {current} is newer than this parcc ({SCHEMA_VERSION})")
            for n in range(current, SCHEMA_VERSION):
                # executescript() would commit; run the statements one by one
                # so that a migration is all-or-nothing with its version bump.
                for stmt in MIGRATIONS[n].split(";"):
                    if stmt.strip():
                        conn.execute(stmt)
                conn.execute("UPDATE schema_version SET version = ?", (n + 1,))
        return SCHEMA_VERSION

    # -- sessions --------------------------------------------------------------
    def create_session(
        self,
        id: str,
        token_hash: str,
        mode: str,
        group_chooser: Callable[[GroupCounts], str | None],
        meta: dict[str, Any] | None = None,
        *,
        participant: str | None = None,
        withdraw_hash: str | None = None,
    ) -> str | None:
        """Insert a session; ``group_chooser(counts)`` picks its group inside the
        same transaction, so that balanced assignment holds under concurrency.

        A second session for the same ``participant`` (a recruitment id)
        raises :class:`DuplicateParticipant`.
        """
        with self.write() as conn:
            if participant is not None:
                row = conn.execute("SELECT created FROM sessions WHERE participant = ?", (participant,)).fetchone()
                if row is not None:
                    raise DuplicateParticipant(participant, row[0])
            grp = None
            if mode == "study":
                started = dict(
                    conn.execute("SELECT grp, COUNT(*) FROM sessions WHERE mode = 'study' GROUP BY grp").fetchall()
                )
                completed = dict(conn.execute(
                    "SELECT grp, COUNT(*) FROM sessions WHERE mode = 'study' AND completed IS NOT NULL GROUP BY grp"
                ).fetchall())
                grp = group_chooser(GroupCounts(completed, started))
            conn.execute(
                "INSERT INTO sessions (id, token_hash, mode, grp, created, meta, participant, withdraw_hash) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                (id, token_hash, mode, grp, time.time(), _dumps(meta or {}), participant, withdraw_hash),
            )
        return grp

    def session(self, id: str) -> Session | None:
        """The session ``id``, or ``None`` when there is none."""
        with self.read() as conn:
            row = conn.execute(
                "SELECT id, token_hash, mode, grp, created, meta, participant, completed FROM sessions WHERE id = ?",
                (id,),
            ).fetchone()
        if row is None:
            return None
        return Session(row["id"], row["token_hash"], row["mode"], row["grp"], row["created"], json.loads(row["meta"]),
                       row["participant"], row["completed"])

    def set_step(self, session_id: str, step: int, kind: str, complete: bool) -> float | None:
        """Record the step a session is at (0-based) and, the first time it is
        ``complete``, when; returns the completion time (``None``: not complete)."""
        with self.write() as conn:
            conn.execute(
                "UPDATE sessions SET step = ?, step_kind = ?, "
                "completed = CASE WHEN ? AND completed IS NULL THEN ? ELSE completed END WHERE id = ?",
                (step, kind, complete, time.time(), session_id),
            )
            row = conn.execute("SELECT completed FROM sessions WHERE id = ?", (session_id,)).fetchone()
        return row[0] if row else None

    def withdraw(self, withdraw_hash: str) -> dict[str, Any] | None:
        """Delete the session with this withdrawal code's hash and all its
        records, and log the withdrawal; ``None`` when no session has it."""
        with self.write() as conn:
            row = conn.execute(
                "SELECT id, mode, grp, created, step, step_kind FROM sessions WHERE withdraw_hash = ?",
                (withdraw_hash,),
            ).fetchone()
            if row is None:
                return None
            sid = row["id"]
            deleted = {table: int(conn.execute(f"SELECT COUNT(*) FROM {table} WHERE session_id = ?",
                                               (sid,)).fetchone()[0])
                       for table in _RECORD_TABLES}  # table: a constant of _RECORD_TABLES
            conn.execute("DELETE FROM sessions WHERE id = ?", (sid,))  # the records go by ON DELETE CASCADE
            now = time.time()
            conn.execute(
                "INSERT INTO withdrawals (session_id, mode, grp, session_created, step, step_kind, deleted, created) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                (sid, row["mode"], row["grp"], row["created"], row["step"], row["step_kind"], _dumps(deleted), now),
            )
        return {"session": sid, "deleted": deleted, "withdrawn": iso(now)}

    # -- records ---------------------------------------------------------------
    def _add(self, table: str, session_id: str, name: str, payload: Any) -> int:
        a, b = _RECORD_FIELD[table]
        with self.write() as conn:
            cur = conn.execute(
                # table/columns are constants
                f"INSERT INTO {table} (session_id, {a}, {b}, created) VALUES (?, ?, ?, ?)",
                (session_id, name, _dumps(payload), time.time()),
            )
            return _rowid(cur)

    def add_submission(
        self, table: str, session_id: str, name: str, payload: Any, *,
        submission: str | None = None, limit: int | None = None, same_payload: bool = True,
    ) -> Added:
        """Store a demonstration or an answer at most once per ``submission`` id,
        and at most ``limit`` rows of ``name`` per session, in one transaction
        (so that two tabs or two retries cannot both pass the checks).

        A repeat is a stored row with the same name, and with the same payload
        unless ``same_payload`` is false."""
        if table not in ("demonstrations", "answers"):
            raise ValueError(f"no submission ids in table {table!r}")
        a, b = _RECORD_FIELD[table]
        data = _dumps(payload)
        with self.write() as conn:
            if submission is not None:
                row = conn.execute(
                    f"SELECT id, {a}, {b} FROM {table} WHERE session_id = ? AND submission = ?",
                    (session_id, submission),
                ).fetchone()
                if row is not None:
                    same = row[a] == name and (row[b] == data or not same_payload)
                    return Added(row["id"], "repeat" if same else "different")
            if limit is not None:
                n = conn.execute(
                    f"SELECT COUNT(*) FROM {table} WHERE session_id = ? AND {a} = ?", (session_id, name)
                ).fetchone()[0]
                if n >= limit:
                    return Added(None, "full", n)
            cur = conn.execute(
                f"INSERT INTO {table} (session_id, {a}, {b}, created, submission) VALUES (?, ?, ?, ?, ?)",
                (session_id, name, data, time.time(), submission),
            )
            return Added(_rowid(cur), "new")

    def submitted(self, table: str, session_id: str, submission: str) -> dict[str, Any] | None:
        """The row stored under a submission id (``id``, name, payload), or ``None``."""
        if table not in ("demonstrations", "answers"):
            raise ValueError(f"no submission ids in table {table!r}")
        a, b = _RECORD_FIELD[table]
        with self.read() as conn:
            row = conn.execute(
                f"SELECT id, {a}, {b} FROM {table} WHERE session_id = ? AND submission = ?", (session_id, submission)
            ).fetchone()
        return None if row is None else {"id": row["id"], a: row[a], b: json.loads(row[b])}

    def add_demonstration(self, session_id: str, phase: str, scene: dict[str, Any]) -> int:
        return self._add("demonstrations", session_id, phase, scene)

    def add_answer(self, session_id: str, key: str, value: Any) -> int:
        return self._add("answers", session_id, key, value)

    def add_event(self, session_id: str, kind: str, data: Any) -> int:
        return self._add("events", session_id, kind, data)

    @staticmethod
    def _still_there(conn: sqlite3.Connection, session_id: str) -> None:
        # A session withdrawn while its inference ran: nothing may be written for it.
        if conn.execute("SELECT 1 FROM sessions WHERE id = ?", (session_id,)).fetchone() is None:
            raise SessionGone(session_id)

    def add_results(self, session_id: str, items: Sequence[tuple[str, Any]]) -> list[int]:
        """Several results of one step, in one transaction; :class:`SessionGone` when
        the session was deleted (withdrawn) meanwhile."""
        with self.write() as conn:
            self._still_there(conn, session_id)
            now = time.time()
            return [
                _rowid(conn.execute(
                    "INSERT INTO results (session_id, kind, data, created) VALUES (?, ?, ?, ?)",
                    (session_id, k, _dumps(v), now),
                ))
                for k, v in items
            ]

    def add_comparison(self, session_id: str, items: Sequence[tuple[str, Any]]) -> Any:
        """Write the comparison step (its inference and its comparison) unless
        one was written meanwhile; returns the comparison that stands
        (:class:`SessionGone` when the session was withdrawn meanwhile)."""
        with self.write() as conn:
            self._still_there(conn, session_id)
            row = conn.execute(
                "SELECT data FROM results WHERE session_id = ? AND kind = 'comparison' ORDER BY id LIMIT 1",
                (session_id,),
            ).fetchone()
            if row is not None:
                return json.loads(row[0])
            now = time.time()
            for k, v in items:
                conn.execute(
                    "INSERT INTO results (session_id, kind, data, created) VALUES (?, ?, ?, ?)",
                    (session_id, k, _dumps(v), now),
                )
        return dict(items)["comparison"]

    def _list(
        self, conn: sqlite3.Connection, table: str, session_id: str, name: str | None = None
    ) -> list[dict[str, Any]]:
        a, b = _RECORD_FIELD[table]
        if name is None:
            rows = conn.execute(
                f"SELECT id, {a}, {b}, created FROM {table} WHERE session_id = ? ORDER BY id",
                (session_id,),
            )
        else:
            rows = conn.execute(
                f"SELECT id, {a}, {b}, created FROM {table} WHERE session_id = ? AND {a} = ? ORDER BY id",
                (session_id, name),
            )
        return [{"id": r["id"], a: r[a], b: json.loads(r[b]), "created": r["created"]} for r in rows]

    def demonstrations(self, session_id: str, phase: str | None = None) -> list[dict[str, Any]]:
        with self.read() as conn:
            return self._list(conn, "demonstrations", session_id, phase)

    def answers(self, session_id: str, key: str | None = None) -> list[dict[str, Any]]:
        with self.read() as conn:
            return self._list(conn, "answers", session_id, key)

    def events(self, session_id: str) -> list[dict[str, Any]]:
        with self.read() as conn:
            return self._list(conn, "events", session_id)

    def results(self, session_id: str, kind: str | None = None) -> list[dict[str, Any]]:
        with self.read() as conn:
            return self._list(conn, "results", session_id, kind)

    def latest(self, table: str, session_id: str, name: str) -> dict[str, Any] | None:
        with self.read() as conn:
            rows = self._list(conn, table, session_id, name)
        return rows[-1] if rows else None

    def progress(self, session_id: str) -> dict[str, Any]:
        """Counts per phase and the answer keys and result kinds present."""
        with self.read() as conn:
            phases = dict(conn.execute(
                "SELECT phase, COUNT(*) FROM demonstrations WHERE session_id = ? GROUP BY phase", (session_id,)
            ).fetchall())
            keys = [r[0] for r in conn.execute(
                "SELECT DISTINCT key FROM answers WHERE session_id = ? ORDER BY key", (session_id,)
            )]
            kinds = [r[0] for r in conn.execute(
                "SELECT DISTINCT kind FROM results WHERE session_id = ? ORDER BY kind", (session_id,)
            )]
        return {"demonstrations": phases, "answers": keys, "results": kinds}

    def other_training_scenes(
        self, session_id: str, groups: Sequence[str], phase: str, limit: int
    ) -> list[dict[str, Any]]:
        """Training scenes of *earlier* study sessions in ``groups`` (the paper's
        Group B uses Group A's unprompted scenes as non-specification data)."""
        marks = ",".join("?" for _ in groups) or "''"
        with self.read() as conn:
            me = conn.execute("SELECT created FROM sessions WHERE id = ?", (session_id,)).fetchone()
            before = me["created"] if me else time.time()
            rows = conn.execute(
                f"SELECT d.scene FROM demonstrations d JOIN sessions s ON s.id = d.session_id "
                f"WHERE s.mode = 'study' AND s.id != ? AND s.created <= ? AND d.phase = ? AND s.grp IN ({marks}) "
                f"ORDER BY d.id LIMIT ?",
                (session_id, before, phase, *groups, limit),
            ).fetchall()
        return [json.loads(r[0]) for r in rows]

    # -- export ----------------------------------------------------------------
    def export(self) -> dict[str, Any]:
        """Every session with all its records, and the withdrawals, read in one
        snapshot; times in ISO 8601 (UTC).  ``parcc report`` reads this
        document from the database or from a file (``format``)."""
        with self.read() as conn:
            sessions = []
            rows = conn.execute(
                "SELECT id, mode, grp, created, meta, participant, step, step_kind, completed FROM sessions "
                "ORDER BY created, id"
            ).fetchall()
            for row in rows:
                s = {"id": row["id"], "mode": row["mode"], "group": row["grp"], "created": iso(row["created"]),
                     "participant": row["participant"], "completed": iso(row["completed"]),
                     "step": None if row["step"] is None else {"index": row["step"], "kind": row["step_kind"]},
                     "meta": json.loads(row["meta"])}
                for table in _RECORD_TABLES:
                    s[table] = [{**r, "created": iso(r["created"])} for r in self._list(conn, table, row["id"])]
                sessions.append(s)
            withdrawals = [
                {"id": r["id"], "session": r["session_id"], "mode": r["mode"], "group": r["grp"],
                 "session_created": iso(r["session_created"]),
                 "step": None if r["step"] is None else {"index": r["step"], "kind": r["step_kind"]},
                 "deleted": json.loads(r["deleted"]), "created": iso(r["created"])}
                for r in conn.execute("SELECT * FROM withdrawals ORDER BY id")
            ]
            version = int(conn.execute("SELECT version FROM schema_version").fetchone()[0])
        return {"format": EXPORT_FORMAT, "schema_version": version, "exported": iso(time.time()),
                "sessions": sessions, "withdrawals": withdrawals}
