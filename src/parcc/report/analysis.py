"""The paper's statistics over a studio database (Cuellar et al. 2025, §5).

* H1/H2: Wilcoxon one-sample signed-rank tests of the ratings of C_D (Q1) and
  of C_S (Q2) against the neutral 3 (``scipy.stats.wilcoxon(x - 3)``).
* H3: Mann-Whitney U between the study's two groups (A and B by default) on the ratings of C_D.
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
import shutil
import sqlite3
import tempfile
from contextlib import closing, contextmanager
from dataclasses import asdict, dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any, Iterator, Sequence

from ..errors import MissingDependency, ParseError, UsageError
from ..geometry import OPPOSITE
from ..logic.ast import Clause, Literal, Spec
from ..logic.parser import parse_spec
from ..logic.printer import to_text
from ..studio.db import EXPORT_FORMAT, SCHEMA_VERSION, Database

__all__ = ["Participant", "load_export", "load_participants", "participants_from_export", "analyse", "includes",
           "clause_implies", "abandoned", "study_groups"]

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
    #: What the analyst should look at: "empty specification", "unknown classes: Apple" (issue 17), "empty Φ_D",
    #: "C_S planned with soft constraints", "specification changed after the comparison".
    flags: list[str] = field(default_factory=list)
    phi_s_text: str | None = None  # Φ_S as the participant wrote it (``phi_s`` is its canonical form)
    #: The non-specification scenes Φ_D was inferred with: "random", "training", "none" (the studio's
    #: ``nonspec_source``), and how many.
    nonspec: str | None = None
    nonspec_count: int | None = None
    cd_plan: str | None = None  # how C_D was planned: "feasible", "soft: 4 of 8 … satisfied", …
    cs_plan: str | None = None

    @property
    def complete(self) -> bool:
        return self.q_cd is not None and self.q_cs is not None


_SQLITE = b"SQLite format 3\x00"
_LISTS = ("demonstrations", "answers", "results")


def _check_export(data: Any, name: str) -> dict[str, Any]:
    """The admin's JSON export, checked enough that the analysis cannot trip on it: every field it reads,
    located (``export.json: sessions[3] (id 40f1…): answers[2]: field 'key' must be text``)."""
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
        _check_session(s, f"{name}: sessions[{i}] ({s['id']})")
    if not isinstance(data.get("withdrawals", []), list):
        raise UsageError(f"{name}: field 'withdrawals' must be a list")
    if not isinstance(data.get("config", {}), dict):
        raise UsageError(f"{name}: field 'config' must be an object")
    return data


# The fields of a session's records that the analysis reads, and what each must be.
_FIELDS = {"demonstrations": (("phase", str),), "answers": (("key", str),),
           "results": (("kind", str), ("data", dict))}


def _check_session(s: dict[str, Any], where: str) -> None:
    for key, kinds in (("group", (str, type(None))), ("step", (dict, type(None))),
                       ("completed", (str, type(None)))):
        if not isinstance(s.get(key), kinds):
            raise UsageError(f"{where}: field {key!r} must be {'text' if str in kinds else 'an object'} or null")
    step = s.get("step") or {}
    if not (isinstance(step.get("index", 0), int) and isinstance(step.get("kind", ""), (str, type(None)))):
        raise UsageError(f"{where}: field 'step' must have a whole number 'index' and a text 'kind'")
    for key, fields in _FIELDS.items():
        rows = s.get(key)
        if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
            raise UsageError(f"{where}: field {key!r} must be a list of objects")
        for j, r in enumerate(rows):
            for f, kind in fields:
                if not isinstance(r.get(f), kind):
                    what = "text" if kind is str else "an object"
                    raise UsageError(f"{where}: {key}[{j}]: field {f!r} must be {what}")


def load_export(path: str | Path) -> dict[str, Any]:
    """The study's export document (:meth:`parcc.studio.db.Database.export`), from the
    studio's SQLite file (opened read-only) or from the admin's JSON export of it."""
    path = Path(path)
    if path.is_dir():
        raise UsageError(f"{path}: a folder, not a database file (--db takes the studio's SQLite file, "
                         "or its JSON export)")
    if not path.is_file():
        raise UsageError(f"{path}: no such database file")
    with open(path, "rb") as f:
        head = f.read(len(_SQLITE))
    if not head:
        raise UsageError(f"{path}: the file is empty (--db takes the studio's SQLite file, or its JSON export)")
    text = head.removeprefix(b"\xef\xbb\xbf").lstrip()[:1]
    if head != _SQLITE and text in (b"{", b"["):
        try:
            data = json.loads(path.read_text(encoding="utf-8-sig"))
        except (UnicodeDecodeError, ValueError) as e:
            raise UsageError(f"{path}: not readable JSON ({e})") from None
        return _check_export(data, str(path))
    if head != _SQLITE:
        hint = (" (this looks like the CSV export: report from the JSON one, GET /api/admin/export?format=json)"
                if head.startswith(b"session") else "")
        raise UsageError(f"{path}: not a parcc studio database or JSON export{hint}")
    with _readable(path) as where:
        try:
            version = _schema_version(where)
            if version == SCHEMA_VERSION:
                return Database(where, readonly=True).export()
        except sqlite3.Error as e:
            raise UsageError(f"{path}: an SQLite file that cannot be read ({e})") from None
        return _older(path, where, version)


def _older(path: Path, where: Path, version: int | None) -> dict[str, Any]:
    """The export of the studio database ``path`` (read at ``where``) of schema ``version``, not this parcc's."""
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
            with closing(_open_readonly(where)) as src, closing(sqlite3.connect(copy)) as dst:
                src.backup(dst)
            data = Database(copy).export()
        except (sqlite3.Error, RuntimeError) as e:
            raise UsageError(f"{path}: schema version {version} could not be brought up to version "
                             f"{SCHEMA_VERSION} ({e})") from None
    data["notes"] = [f"{path} has schema version {version}: it was read through a copy migrated to version "
                     f"{SCHEMA_VERSION} (the file itself is unchanged)"]
    return data


@contextmanager
def _readable(path: Path) -> Iterator[Path]:
    """``path``, or a copy of it that SQLite can open.  A database in WAL mode on read-only storage (an
    archived copy) cannot be opened in place, since SQLite must make its ``-shm`` file beside it: it is
    then read through a copy, with its ``-wal`` file, in a temporary folder (never written to)."""
    try:
        _schema_version(path)
    except sqlite3.OperationalError:
        with tempfile.TemporaryDirectory(prefix="parcc-report-") as tmp:
            copy = Path(tmp) / "copy.db"
            try:
                shutil.copyfile(path, copy)
                wal = path.with_name(path.name + "-wal")
                if wal.is_file():
                    shutil.copyfile(wal, copy.with_name(copy.name + "-wal"))
            except OSError as e:
                raise UsageError(f"{path}: cannot be read ({e.strerror})") from None
            yield copy
        return
    except sqlite3.Error:
        pass   # named by the caller's own reading
    yield path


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
    return participants_from_export(load_export(db_path), str(db_path))


def participants_from_export(data: dict[str, Any], name: str = "the export") -> list[Participant]:
    """The study sessions of an export document (read from ``name``, which its errors name)."""
    out = []
    for i, s in enumerate(data["sessions"]):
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
        rated = _rated_specification(s["answers"], comp, answers.get("specification"))
        if comp is not None:
            p.phi_d, p.phi_s, p.left = comp.get("phi_d"), comp.get("phi_s"), comp.get("left")
            p.cd_plan, p.cs_plan = _plan(comp.get("C_D")), _plan(comp.get("C_S"))
        elif isinstance(rated, dict):
            p.phi_s = rated.get("canonical")
        if isinstance(rated, dict) and isinstance(rated.get("text"), str):
            p.phi_s_text = rated["text"]
        p.nonspec, p.nonspec_count = _nonspec_source(s["results"], p.phi_d)
        p.flags = _flags(rated, p, changed=rated is not answers.get("specification"))
        if isinstance(answers.get("description"), str):
            p.description = answers["description"]
        where = f"{name}: sessions[{i}] ({s['id']})"
        _read_likert(p, answers.get("likert"), where)
        for what, text in (("phi_d", p.phi_d), ("phi_s", p.phi_s)):
            if text is not None:
                _spec_of(p, f"{where}: the comparison's {what}", text)
        out.append(p)
    return out


def _rated_specification(rows: list[dict[str, Any]], comp: dict[str, Any] | None, latest: Any) -> Any:
    """The specification answer that the comparison planned C_S from (its ``specification_answer``, the
    answer's id), else the latest one."""
    want = comp.get("specification_answer") if comp is not None else None
    return next((a["value"] for a in rows if a["key"] == "specification" and a.get("id") == want), latest) \
        if want is not None else latest


def _plan(side: Any) -> str | None:
    """How one side of the comparison was planned, in words: "feasible", or "soft: <the planner's message>"."""
    if not isinstance(side, dict):
        return None
    status = str(side.get("status", "unknown"))
    return f"soft ({status}): {side.get('message', '')}".rstrip(": ") if side.get("soft") else status


def _nonspec_source(results: list[dict[str, Any]], phi_d: str | None) -> tuple[str | None, int | None]:
    """The non-specification scenes of the inference that gave Φ_D: its kind and count (the studio's
    ``nonspec_source``); the latest inference when none gave exactly Φ_D."""
    runs = [r["data"] for r in results if r["kind"] == "inference"]
    run = next((d for d in reversed(runs) if d.get("spec") == phi_d), runs[-1] if runs else None)
    src = run.get("nonspec_source") if run is not None else None
    if not isinstance(src, dict):
        return None, None
    count = src.get("count")
    return str(src.get("kind")), count if isinstance(count, int) else None


def _read_likert(p: Participant, lik: Any, where: str) -> None:
    """The ratings, mapped back to C_D and C_S; a rating that is not a whole number from 1 to 5 is refused."""
    if not isinstance(lik, dict):
        return
    for q in ("q1", "q2", "q3"):
        v = lik.get(q)
        if not (isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 5):
            raise UsageError(f"{where}: the likert answer: field {q!r} must be a whole number from 1 to 5, "
                             f"got {v!r}")
    left = lik.get("left", p.left) or "C_D"
    if left == "C_D":
        p.q_cd, p.q_cs, p.q3_cs = lik["q1"], lik["q2"], lik["q3"]
    else:
        p.q_cd, p.q_cs, p.q3_cs = lik["q2"], lik["q1"], 6 - lik["q3"]
    p.left = left


def _flags(answer: Any, p: Participant, changed: bool = False) -> list[str]:
    """What the analyst should look at in a participant's specifications and comparison (older answers lack
    the studio's own counts)."""
    out = []
    if isinstance(answer, dict):
        confirmed = " (confirmed)" if answer.get("confirmed") else ""
        canonical = answer.get("canonical", p.phi_s)
        if answer.get("clauses") == 0 or (isinstance(canonical, str) and not canonical.strip()):
            out.append("empty specification" + confirmed)
        unknown = answer.get("unknown_classes") or []
        if unknown:
            out.append("unknown classes: " + ", ".join(map(str, unknown)) + confirmed)
    if isinstance(p.phi_d, str) and not p.phi_d.strip():
        out.append("empty Φ_D")
    for side, plan in (("C_D", p.cd_plan), ("C_S", p.cs_plan)):
        if plan is not None and plan.startswith("soft"):
            out.append(f"{side} planned with soft constraints")
    if changed:
        out.append("specification changed after the comparison")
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
                           "median": _median(x), "statistic": None, "p": None, "p_two_sided": None, "note": None,
                           "n_used": 0, "method": None}
    diffs = [v - mu for v in x]
    nonzero = [d for d in diffs if d != 0]
    if not x:
        res["note"] = "no answers"
        return res
    if not nonzero:
        res["note"] = f"every answer equals {mu:g}: the test is undefined"
        return res
    two = stats.wilcoxon(diffs, alternative="two-sided", zero_method="wilcox", method="auto")
    one = stats.wilcoxon(diffs, alternative=alternative, zero_method="wilcox", method="auto")
    res.update(statistic=float(one.statistic), p=_clean(one.pvalue), p_two_sided=_clean(two.pvalue),
               n_used=len(nonzero), method=_method())
    if len(nonzero) < MIN_N:
        k = len(nonzero)
        differ = "answer differs" if k == 1 else "answers differ"
        res["note"] = f"only {k} {differ} from {mu:g}: too few for a meaningful test"
    return res


def _method() -> str:
    """The call that gave p, with scipy's version: ``method="auto"`` picks the exact distribution, a
    permutation or the normal approximation by the number of differences and their ties, and the rule
    has changed between scipy's versions."""
    return (f"scipy {metadata.version('scipy')}: stats.wilcoxon(d, zero_method='wilcox', method='auto'); the answers "
            "equal to the neutral value are left out of the test")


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


def paired_wilcoxon(x: Sequence[float], y: Sequence[float], participants: int | None = None) -> dict[str, Any]:
    """H4: the shares of participants whose Φ_D and Φ_S include each true clause, paired by clause (``n`` counts
    clauses; ``participants``, those with both specifications, is what the shares are made of)."""
    stats = _scipy_stats()
    res: dict[str, Any] = {"test": "Wilcoxon signed-rank, paired by clause (Φ_D vs Φ_S)", "n": len(x),
                           "participants": participants, "statistic": None, "p": None, "note": None}
    diffs = [a - b for a, b in zip(x, y, strict=True)]
    if not diffs:
        res["note"] = "no clauses to compare"
        return res
    if all(d == 0 for d in diffs):
        res["note"] = "Φ_D and Φ_S include every clause equally often: the test is undefined"
        return res
    r = stats.wilcoxon(x, y)
    res.update(statistic=float(r.statistic), p=_clean(r.pvalue))
    if participants is not None and participants < MIN_N:
        res["note"] = (f"only {participants} participant{'' if participants == 1 else 's'} with both Φ_D and Φ_S: "
                       f"too few for a meaningful test (n counts clauses, whose shares {participants} "
                       f"{'person makes' if participants == 1 else 'people make'})")
    elif sum(d != 0 for d in diffs) < MIN_N:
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


def study_groups(data: dict[str, Any], participants: Sequence[Participant] = ()) -> tuple[str, ...]:
    """The study's groups, the first the one whose Φ_D is inferred with random non-specification scenes:
    as the configuration names them (the admin's JSON export carries it); else, from a database file,
    the groups its study sessions are in, those inferred with random scenes first; else the paper's A and B."""
    groups = ((data.get("config") or {}).get("study") or {}).get("groups")
    if isinstance(groups, list) and groups and all(isinstance(g, str) for g in groups):
        return tuple(groups)
    seen = sorted({p.group for p in participants if p.group is not None})
    if not seen or set(seen) <= {"A", "B"}:
        return ("A", "B")
    return tuple(sorted(seen, key=lambda g: not any(p.group == g and p.nonspec == "random" for p in participants)))


_FLAG_NOTES = (("empty specification", "gave an empty specification Φ_S (no rule)"),
               ("unknown classes", "used classes the environment does not have in Φ_S"),
               ("empty Φ_D", "have an empty Φ_D: C_D was planned from no rule"),
               ("C_D planned with soft constraints", "rated a C_D that breaks part of Φ_D (planned soft)"),
               ("C_S planned with soft constraints", "rated a C_S that breaks part of Φ_S (planned soft)"),
               ("specification changed after the comparison",
                "changed Φ_S after the comparison; the rated one (the comparison's) is analysed"))


def analyse(
    participants: list[Participant], truth: Spec | None = None, groups: Sequence[str] = ("A", "B"),
    withdrawn: int = 0, nonspec_count: int | None = None,
) -> dict[str, Any]:
    """Every statistic of the report, as plain JSON-able data.  ``groups``: the study's (H3 compares two);
    ``nonspec_count``: how many non-specification scenes the study asks for (a note names the sessions
    inferred with fewer, or with random ones outside the first group)."""
    done = [p for p in participants if p.complete]
    # ``complete`` means both ratings are there; the filters say so to the type checker too.
    q1 = [p.q_cd for p in done if p.q_cd is not None]
    q2 = [p.q_cs for p in done if p.q_cs is not None]
    q3 = [p.q3_cs for p in done if p.q3_cs is not None]
    out: dict[str, Any] = {
        "participants": len(participants),
        "complete": len(done),
        "groups": list(groups),
        "by_group": {g: sum(p.group == g for p in done) for g in sorted({str(p.group) for p in participants})},
        "q1": wilcoxon_vs(q1, 3, "greater"),
        "q2": wilcoxon_vs(q2, 3, "less"),
        "q3": {"n": len(q3), "median": _median(q3)},
        "h3": _h3(done, groups),
        "left_is_cd": sum(p.left == "C_D" for p in done),
        "abandoned": abandoned(participants),
        "withdrawn": withdrawn,
        "notes": [],
    }
    if not done:
        out["notes"].append("no participant has answered the Likert questions yet")
    for flag, what in _FLAG_NOTES:
        ids = [p.id for p in participants if any(f.startswith(flag) for f in p.flags)]
        out.setdefault("flagged", {})[flag] = ids
        if ids:
            out["notes"].append(f"{len(ids)} participant{'' if len(ids) == 1 else 's'} {what}, counted in every "
                                f"statistic and flagged in participants.csv: {', '.join(ids)}")
    out["nonspec_by_group"] = _nonspec_by_group(participants)
    out["notes"] += _nonspec_notes(participants, groups, nonspec_count)
    if truth is not None:
        out.update(_inclusion(participants, truth))
    return out


def _h3(done: list[Participant], groups: Sequence[str]) -> dict[str, Any]:
    """H3: the ratings of C_D in the study's two groups."""
    if len(groups) != 2:
        return {"test": "Mann-Whitney U (two-sided)", "groups": list(groups), "n": [], "median": [],
                "statistic": None, "p": None,
                "note": f"H3 compares two groups; this study has {len(groups)} ({', '.join(groups)})"}
    a, b = ([p.q_cd for p in done if p.group == g and p.q_cd is not None] for g in groups)
    return mann_whitney(a, b, (groups[0], groups[1]))


def _nonspec_by_group(participants: list[Participant]) -> dict[str, dict[str, Any]]:
    """For each group, the non-specification scenes its sessions' Φ_D were inferred with: per kind, the
    sessions and the fewest and most scenes."""
    out: dict[str, dict[str, Any]] = {}
    for p in participants:
        if p.nonspec is None:
            continue
        row = out.setdefault(str(p.group), {}).setdefault(p.nonspec, {"sessions": 0, "scenes": []})
        row["sessions"] += 1
        if p.nonspec_count is not None:
            row["scenes"] = sorted({*row["scenes"], p.nonspec_count})
    for kinds in out.values():
        for row in kinds.values():
            row["scenes"] = [row["scenes"][0], row["scenes"][-1]] if row["scenes"] else []
    return out


def _nonspec_notes(participants: list[Participant], groups: Sequence[str], want: int | None) -> list[str]:
    """Sessions whose Φ_D was not inferred with the non-specification scenes their group stands for: random
    ones (or none) outside the first group, or fewer scenes than the study asks for."""
    odd = [p for p in participants if p.nonspec is not None and p.group in groups[1:]
           and p.nonspec != "training"]
    few = [p for p in participants if p.nonspec is not None and want is not None and p.nonspec_count is not None
           and p.nonspec_count < want]
    notes = []
    if odd:
        notes.append(f"{len(odd)} session{'' if len(odd) == 1 else 's'} of group {'/'.join(groups[1:])} had Φ_D "
                     f"inferred without earlier training scenes ({', '.join(f'{p.id}: {p.nonspec}' for p in odd)}); "
                     "H3 then compares such sessions with group " + groups[0])
    if few:
        notes.append(f"{len(few)} session{'' if len(few) == 1 else 's'} had Φ_D inferred with fewer than the "
                     f"study's {want} non-specification scenes: "
                     + ", ".join(f"{p.id} ({p.nonspec_count}, {p.nonspec})" for p in few))
    return notes


def _inclusion(participants: list[Participant], truth: Spec) -> dict[str, Any]:
    """Table 1 and H4: the share of participants with both specifications whose Φ_D (Φ_S) includes each
    true clause."""
    both = [p for p in participants if p.phi_d is not None and p.phi_s is not None]
    parsed = [(_spec_of(p, f"session {p.id}: Φ_D", p.phi_d), _spec_of(p, f"session {p.id}: Φ_S", p.phi_s))
              for p in both]
    clauses = list(truth.clauses)
    rows = {key: [sum(includes(pair[idx], phi) for pair in parsed) / len(parsed) for phi in clauses]
            if parsed else [] for key, idx in (("phi_d", 0), ("phi_s", 1))}
    out: dict[str, Any] = {"table1": {"clauses": [to_text(c) for c in clauses], "n": len(both),
                                      **{key: row or [None] * len(clauses) for key, row in rows.items()}}}
    if parsed:
        out["h4"] = paired_wilcoxon(rows["phi_d"], rows["phi_s"], participants=len(both))
    else:
        out["h4"] = {"test": "Wilcoxon signed-rank, paired by clause (Φ_D vs Φ_S)", "p": None, "n": len(clauses),
                     "participants": 0, "note": "no participant has both Φ_D and Φ_S yet"}
    return out


def _spec_of(p: Participant, name: str, text: str | None) -> Spec:
    """Φ_D or Φ_S of ``p``, read; ``name`` says which, and where."""
    try:
        return parse_spec(text or "")
    except ParseError as e:
        raise UsageError(f"{name} cannot be read ({e})") from None


def participants_table(participants: list[Participant]) -> list[dict[str, Any]]:
    """A row per participant (``participants.csv``); ``step`` counted from 1, as the pages and the summary's
    abandoned steps count them ("Step 2 of 8"), not the database's index from 0."""
    return [{k: v for k, v in asdict(p).items() if k not in ("demonstrations", "flags")}
            | {"step": None if p.step is None else p.step + 1,
               "demonstrations": sum(p.demonstrations.values()), "flags": "; ".join(p.flags)} for p in participants]
