"""The paper's statistics over a studio database (Cuellar et al. 2025, §5).

* H1/H2: Wilcoxon one-sample signed-rank tests of the ratings of C_D (Q1) and
  of C_S (Q2) against the neutral 3 (``scipy.stats.wilcoxon(x - 3)``).
* H3: Mann-Whitney U between groups A and B on the ratings of C_D.
* H4: given the truth specification of D_I, the share of participants whose
  Φ_D and whose Φ_S include each true clause (the paper's Table 1), with a
  Wilcoxon signed-rank test between the two rows, paired by clause.

The studio randomises which side C_D is shown on, so the raw answers are
mapped back: "Q1" here is always the rating of C_D and "Q2" that of C_S, as in
the paper (where C_D was always on the left); Q3 is turned so that 1 means
"strongly C_D" and 5 "strongly C_S".

A clause φ of the truth is *included* in a specification Φ when some clause of
Φ implies φ syntactically: its literals are a subset of φ's, where a one-literal
``DR_d(A, B)`` clause also counts as its converse ``DR_d'(B, A)`` (the same
class relation, SPEC.md §2).  This is sound but not complete: a Φ may imply φ
through several clauses together, which is not counted.
"""

from __future__ import annotations

import json
import math
import sqlite3
import tempfile
from contextlib import closing
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Sequence

from ..errors import MissingDependency, UsageError
from ..geometry import OPPOSITE
from ..logic.ast import Clause, Literal, Spec
from ..logic.parser import parse_spec
from ..logic.printer import to_text
from ..studio.db import EXPORT_FORMAT, SCHEMA_VERSION, Database

__all__ = ["Participant", "load_export", "load_participants", "participants_from_export", "analyse", "includes",
           "clause_implies", "abandoned"]

MIN_N = 5  # below this, a signed-rank test cannot reach p < 0.05 (two-sided, n = 5 gives 0.0625)


@dataclass
class Participant:
    id: str
    group: str | None
    created: str | None  # ISO 8601
    left: str | None = None
    q_cd: int | None = None
    q_cs: int | None = None
    q3_cs: int | None = None  # 1 strongly C_D ... 5 strongly C_S
    phi_d: str | None = None
    phi_s: str | None = None
    description: str | None = None
    demonstrations: dict[str, int] = field(default_factory=dict)
    completed: str | None = None  # ISO 8601: when the last step was done
    step: int | None = None  # the 0-based step the session is at (None: not recorded)
    step_kind: str | None = None
    #: What the analyst should look at: "empty specification", "unknown classes: Apple" (issue 17).
    flags: list[str] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        return self.q_cd is not None and self.q_cs is not None


_SQLITE = b"SQLite format 3\x00"
_LISTS = ("demonstrations", "answers", "results")


def _check_export(data: Any, name: str) -> dict[str, Any]:
    """The admin's JSON export, checked enough that the analysis cannot trip on it."""
    if not isinstance(data, dict):
        raise UsageError(f"{name}: not a parcc studio export (the top level must be a JSON object)")
    if data.get("format") != EXPORT_FORMAT:
        raise UsageError(f"{name}: not a parcc studio export (field 'format' is {data.get('format')!r}, "
                         f"expected {EXPORT_FORMAT!r}: GET /api/admin/export)")
    sessions = data.get("sessions")
    if not isinstance(sessions, list):
        raise UsageError(f"{name}: field 'sessions' must be a list")
    for i, s in enumerate(sessions):
        if not isinstance(s, dict):
            raise UsageError(f"{name}: sessions[{i}]: must be an object")
        for key in ("id", "mode"):
            if not isinstance(s.get(key), str):
                raise UsageError(f"{name}: sessions[{i}]: field {key!r} must be text")
        for key in _LISTS:
            rows = s.get(key)
            if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
                raise UsageError(f"{name}: sessions[{i}] ({s['id']}): field {key!r} must be a list of objects")
    if not isinstance(data.get("withdrawals", []), list):
        raise UsageError(f"{name}: field 'withdrawals' must be a list")
    return data


def load_export(path: str | Path) -> dict[str, Any]:
    """The study's export document (:meth:`parcc.studio.db.Database.export`), from the
    studio's SQLite file (opened read-only) or from the admin's JSON export of it."""
    path = Path(path)
    if not path.is_file():
        raise UsageError(f"{path}: no such database file")
    with open(path, "rb") as f:
        head = f.read(len(_SQLITE))
    if head != _SQLITE and head.lstrip()[:1] == b"{":
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, ValueError) as e:
            raise UsageError(f"{path}: not readable JSON ({e})") from None
        return _check_export(data, str(path))
    try:
        version = _schema_version(path)
        if version == SCHEMA_VERSION:
            return Database(path, readonly=True).export()
    except sqlite3.Error as e:
        raise UsageError(f"{path}: not a parcc studio database or JSON export ({e})") from None
    if version is None:
        raise UsageError(f"{path}: an SQLite file, but not a parcc studio database (it has no schema_version table)")
    if version > SCHEMA_VERSION:
        raise UsageError(f"{path}: schema version {version} was written by a newer parcc; this parcc reads versions "
                         f"up to {SCHEMA_VERSION}: upgrade parcc, or report from the server's JSON export "
                         f"(GET /api/admin/export)")
    # An older schema (a database the server of this parcc has not opened
    # yet): migrate a copy, never the file itself.
    with tempfile.TemporaryDirectory(prefix="parcc-report-") as tmp:
        copy = Path(tmp) / "copy.db"
        try:
            with closing(_open_readonly(path)) as src, closing(sqlite3.connect(copy)) as dst:
                src.backup(dst)
            data = Database(copy).export()
        except (sqlite3.Error, RuntimeError) as e:
            raise UsageError(f"{path}: schema version {version} could not be brought up to version "
                             f"{SCHEMA_VERSION} ({e})") from None
    data["notes"] = [f"{path} has schema version {version}: it was read through a copy migrated to version "
                     f"{SCHEMA_VERSION} (the file itself is unchanged)"]
    return data


def _open_readonly(path: Path) -> sqlite3.Connection:
    return sqlite3.connect(path.resolve().as_uri() + "?mode=ro", uri=True, timeout=30.0)


def _schema_version(path: Path) -> int | None:
    """The studio schema version of an SQLite file, read-only; ``None`` for an SQLite file of something else."""
    with closing(_open_readonly(path)) as conn:
        row = conn.execute("SELECT name FROM sqlite_master WHERE type='table' AND name='schema_version'").fetchone()
        if row is None:
            return None
        v = conn.execute("SELECT version FROM schema_version").fetchone()
        return None if v is None else int(v[0])


def load_participants(db_path: str | Path) -> list[Participant]:
    """The study sessions of a studio database or JSON export."""
    return participants_from_export(load_export(db_path))


def participants_from_export(data: dict[str, Any]) -> list[Participant]:
    """The study sessions of an export document."""
    out = []
    for s in data["sessions"]:
        if s["mode"] != "study":
            continue
        p = Participant(s["id"], s.get("group"), s.get("created"), completed=s.get("completed"))
        step = s.get("step")
        if isinstance(step, dict):
            p.step, p.step_kind = step.get("index"), step.get("kind")
        for d in s["demonstrations"]:
            p.demonstrations[d["phase"]] = p.demonstrations.get(d["phase"], 0) + 1
        answers: dict[str, Any] = {}
        for a in s["answers"]:
            answers[a["key"]] = a["value"]  # the latest answer of each key
        comp = next((r["data"] for r in s["results"] if r["kind"] == "comparison"), None)
        if comp is not None:
            p.phi_d, p.phi_s, p.left = comp.get("phi_d"), comp.get("phi_s"), comp.get("left")
        elif isinstance(answers.get("specification"), dict):
            p.phi_s = answers["specification"].get("canonical")
        p.flags = _flags(answers.get("specification"), p.phi_s)
        if isinstance(answers.get("description"), str):
            p.description = answers["description"]
        lik = answers.get("likert")
        if isinstance(lik, dict) and all(isinstance(lik.get(q), int) for q in ("q1", "q2", "q3")):
            left = lik.get("left", p.left) or "C_D"
            if left == "C_D":
                p.q_cd, p.q_cs, p.q3_cs = lik["q1"], lik["q2"], lik["q3"]
            else:
                p.q_cd, p.q_cs, p.q3_cs = lik["q2"], lik["q1"], 6 - lik["q3"]
            p.left = left
        out.append(p)
    return out


def _flags(answer: Any, phi_s: str | None) -> list[str]:
    """The flags of a participant's specification answer (older answers lack the studio's own counts)."""
    if not isinstance(answer, dict):
        return []
    confirmed = " (confirmed)" if answer.get("confirmed") else ""
    out = []
    canonical = answer.get("canonical", phi_s)
    if answer.get("clauses") == 0 or (isinstance(canonical, str) and not canonical.strip()):
        out.append("empty specification" + confirmed)
    unknown = answer.get("unknown_classes") or []
    if unknown:
        out.append("unknown classes: " + ", ".join(map(str, unknown)) + confirmed)
    return out


# ------------------------------------------------------------------------------
# Inclusion of true clauses


def _converse(lit: Literal) -> Literal:
    return Literal(lit.kind, OPPOSITE[lit.direction], lit.target, lit.related, lit.negated)


def clause_implies(c: Clause, phi: Clause) -> bool:
    """Clause ``c`` implies clause ``phi`` (syntactically; see the module doc)."""
    lits = set(phi.literals)
    if set(c.literals) <= lits:
        return True
    if len(c.literals) == 1:
        (lit,) = c.literals
        if lit.kind == "DR" and not lit.negated and _converse(lit) in lits:
            return True
    return False


def includes(spec: Spec, phi: Clause) -> bool:
    return any(clause_implies(c, phi) for c in spec.clauses)


# ------------------------------------------------------------------------------
# Tests


def _clean(p: float) -> float | None:
    return None if p is None or (isinstance(p, float) and math.isnan(p)) else float(p)


def _scipy_stats() -> Any:
    try:
        # scipy only for the statistics: the [report] extra, and slow to import.
        from scipy import stats
    except ImportError:
        raise MissingDependency("scipy", "report", "the study statistics") from None
    return stats


def wilcoxon_vs(values: Sequence[int], mu: float, alternative: str) -> dict[str, Any]:
    """One-sample signed-rank test of ``values`` against ``mu``."""
    stats = _scipy_stats()
    x = [float(v) for v in values]
    res: dict[str, Any] = {"test": f"Wilcoxon signed-rank vs {mu:g}", "n": len(x), "alternative": alternative,
                           "median": _median(x), "statistic": None, "p": None, "p_two_sided": None, "note": None}
    diffs = [v - mu for v in x]
    nonzero = [d for d in diffs if d != 0]
    if not x:
        res["note"] = "no answers"
        return res
    if not nonzero:
        res["note"] = f"every answer equals {mu:g}: the test is undefined"
        return res
    two = stats.wilcoxon(diffs, alternative="two-sided")
    one = stats.wilcoxon(diffs, alternative=alternative)
    res.update(statistic=float(one.statistic), p=_clean(one.pvalue), p_two_sided=_clean(two.pvalue))
    if len(nonzero) < MIN_N:
        k = len(nonzero)
        differ = "answer differs" if k == 1 else "answers differ"
        res["note"] = f"only {k} {differ} from {mu:g}: too few for a meaningful test"
    return res


def mann_whitney(a: Sequence[int], b: Sequence[int], names: tuple[str, str]) -> dict[str, Any]:
    stats = _scipy_stats()
    res: dict[str, Any] = {"test": "Mann-Whitney U (two-sided)", "groups": list(names), "n": [len(a), len(b)],
                           "median": [_median(a), _median(b)], "statistic": None, "p": None, "note": None}
    if not a or not b:
        res["note"] = f"needs answers in both groups (have {len(a)} in {names[0]}, {len(b)} in {names[1]})"
        return res
    r = stats.mannwhitneyu(a, b, alternative="two-sided")
    res.update(statistic=float(r.statistic), p=_clean(r.pvalue))
    if min(len(a), len(b)) < 3:
        res["note"] = "fewer than 3 answers in a group: too few for a meaningful test"
    return res


def paired_wilcoxon(x: Sequence[float], y: Sequence[float]) -> dict[str, Any]:
    stats = _scipy_stats()
    res: dict[str, Any] = {"test": "Wilcoxon signed-rank, paired by clause (Φ_D vs Φ_S)", "n": len(x),
                           "statistic": None, "p": None, "note": None}
    diffs = [a - b for a, b in zip(x, y, strict=True)]
    if not diffs:
        res["note"] = "no clauses to compare"
        return res
    if all(d == 0 for d in diffs):
        res["note"] = "Φ_D and Φ_S include every clause equally often: the test is undefined"
        return res
    r = stats.wilcoxon(x, y)
    res.update(statistic=float(r.statistic), p=_clean(r.pvalue))
    if sum(d != 0 for d in diffs) < MIN_N:
        res["note"] = "fewer than 5 clauses differ: too few for a meaningful test"
    return res


def _median(x: Sequence[float]) -> float | None:
    if not x:
        return None
    s = sorted(x)
    n = len(s)
    return float(s[n // 2]) if n % 2 else (s[n // 2 - 1] + s[n // 2]) / 2


def abandoned(participants: list[Participant]) -> dict[str, Any]:
    """The study sessions that did not complete the study, and the step where each stopped.

    A session counts as completed when the server recorded its last step as
    done, or (for a database written before that was recorded) when it has
    both ratings.  Sessions still in progress count here too: the report
    cannot tell a participant who left from one who is still at work.
    """
    left = [p for p in participants if p.completed is None and not p.complete]
    by_step: dict[tuple[int, str], int] = {}
    for p in left:
        key = (-1, "unknown") if p.step is None else (p.step, p.step_kind or "unknown")
        by_step[key] = by_step.get(key, 0) + 1
    return {"count": len(left),
            "by_step": [{"step": i + 1 if i >= 0 else None, "kind": k, "sessions": n}
                        for (i, k), n in sorted(by_step.items())]}


def analyse(
    participants: list[Participant], truth: Spec | None = None, groups: tuple[str, str] = ("A", "B"),
    withdrawn: int = 0,
) -> dict[str, Any]:
    """Every statistic of the report, as plain JSON-able data."""
    done = [p for p in participants if p.complete]
    # ``complete`` means both ratings are there; the filters say so to the type checker too.
    q1 = [p.q_cd for p in done if p.q_cd is not None]
    q2 = [p.q_cs for p in done if p.q_cs is not None]
    q3 = [p.q3_cs for p in done if p.q3_cs is not None]
    out: dict[str, Any] = {
        "participants": len(participants),
        "complete": len(done),
        "by_group": {g: sum(p.group == g for p in done) for g in sorted({str(p.group) for p in participants})},
        "q1": wilcoxon_vs(q1, 3, "greater"),
        "q2": wilcoxon_vs(q2, 3, "less"),
        "q3": {"n": len(q3), "median": _median(q3)},
        "h3": mann_whitney([p.q_cd for p in done if p.group == groups[0] and p.q_cd is not None],
                           [p.q_cd for p in done if p.group == groups[1] and p.q_cd is not None], groups),
        "left_is_cd": sum(p.left == "C_D" for p in done),
        "abandoned": abandoned(participants),
        "withdrawn": withdrawn,
        "notes": [],
    }
    if not done:
        out["notes"].append("no participant has answered the Likert questions yet")
    for flag, what in (("empty specification", "gave an empty specification Φ_S (no rule)"),
                       ("unknown classes", "used classes the environment does not have in Φ_S")):
        ids = [p.id for p in participants if any(f.startswith(flag) for f in p.flags)]
        out.setdefault("flagged", {})[flag] = ids
        if ids:
            out["notes"].append(f"{len(ids)} participant{'' if len(ids) == 1 else 's'} {what}, counted in every "
                                f"statistic and flagged in participants.csv: {', '.join(ids)}")
    if truth is not None:
        pairs = [(p.phi_d, p.phi_s) for p in participants if p.phi_d is not None and p.phi_s is not None]
        clauses = list(truth.clauses)
        parsed = [(parse_spec(d), parse_spec(s)) for d, s in pairs]
        # The share of participants whose Φ_D (Φ_S) includes each true clause.
        rows = {key: [sum(includes(pair[idx], phi) for pair in parsed) / len(parsed) for phi in clauses]
                if parsed else [] for key, idx in (("phi_d", 0), ("phi_s", 1))}
        out["table1"] = {"clauses": [to_text(c) for c in clauses], "n": len(pairs),
                         **{key: row or [None] * len(clauses) for key, row in rows.items()}}
        if parsed:
            out["h4"] = paired_wilcoxon(rows["phi_d"], rows["phi_s"])
        else:
            out["h4"] = {"test": "Wilcoxon signed-rank, paired by clause (Φ_D vs Φ_S)", "p": None,
                         "note": "no participant has both Φ_D and Φ_S yet"}
    return out


def participants_table(participants: list[Participant]) -> list[dict[str, Any]]:
    """A row per participant (``participants.csv``); ``step`` counted from 1, as the pages and the summary's
    abandoned steps count them ("Step 2 of 8"), not the database's index from 0."""
    return [{k: v for k, v in asdict(p).items() if k not in ("demonstrations", "flags")}
            | {"step": None if p.step is None else p.step + 1,
               "demonstrations": sum(p.demonstrations.values()), "flags": "; ".join(p.flags)} for p in participants]
