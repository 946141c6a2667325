"""``parcc report``: the paper's statistics over a real studio database."""

from __future__ import annotations

import json
import random

import pytest
from scipy import stats

from parcc.cli import main
from parcc.report import analyse, includes, load_participants
from parcc.report.analysis import clause_implies
from parcc.studio.db import Database

TRUTH = "DR_N(R, WallS)\nEC_N(G, WallS) | EC_N(G, G)\nDR_W(B, R)\nEC_S(R, WallN) | EC_S(R, R)\n"


def _participant(db, i, group, cd, cs, q3, left, phi_d, phi_s, description="reds first"):
    sid = f"p{i:03d}"
    db.create_session(sid, "h", "study", lambda counts: group)
    db.add_demonstration(sid, "demonstration", {"space": {"xmin": 0, "ymin": 0, "xmax": 1, "ymax": 1}, "objects": []})
    db.add_answer(sid, "description", description)
    db.add_answer(sid, "specification", {"text": phi_s, "canonical": phi_s, "mode": "text"})
    right = "C_S" if left == "C_D" else "C_D"
    db.add_comparison(sid, [("comparison", {"left": left, "right": right, "phi_d": phi_d, "phi_s": phi_s})])
    # The raw answers are about the left and the right image.
    q1, q2, q3raw = (cd, cs, q3) if left == "C_D" else (cs, cd, 6 - q3)
    db.add_answer(sid, "likert", {"q1": q1, "q2": q2, "q3": q3raw, "left": left})
    return sid


@pytest.fixture
def study_db(tmp_path):
    rng = random.Random(7)
    db = Database(tmp_path / "study.db")
    want = []
    for i in range(16):
        group = "AB"[i % 2]
        cd, cs, q3 = rng.choice([4, 5, 5, 4, 3]), rng.choice([1, 2, 2, 3]), rng.choice([1, 2])
        phi_d = "DR_N(R, WallS)\nEC_N(G, G) | EC_N(G, WallS)\nDR_E(R, B)" if i % 4 else "DR_N(R, WallS)"
        phi_s = "DR_N(R, WallS)" if i % 3 else "EC_N(G, WallS)"
        _participant(db, i, group, cd, cs, q3, "C_D" if rng.random() < 0.5 else "C_S", phi_d, phi_s)
        want.append((group, cd, cs, q3, phi_d, phi_s))
    db.create_session("everyday", "h", "everyday", lambda c: None)  # not a participant
    db.create_session("halfway", "h", "study", lambda c: "A")  # started, never rated
    return tmp_path / "study.db", want


def test_sides_are_mapped_back(study_db):
    path, want = study_db
    people = {p.id: p for p in load_participants(path)}
    assert len(people) == 17 and not people["halfway"].complete
    for i, (group, cd, cs, q3, phi_d, phi_s) in enumerate(want):
        p = people[f"p{i:03d}"]
        assert (p.group, p.q_cd, p.q_cs, p.q3_cs, p.phi_d, p.phi_s) == (group, cd, cs, q3, phi_d, phi_s)


def test_statistics_match_scipy(study_db):
    import parcc

    path, want = study_db
    res = analyse(load_participants(path), parcc.parse_spec(TRUTH))
    cd = [w[1] for w in want]
    cs = [w[2] for w in want]
    assert res["complete"] == 16 and res["participants"] == 17
    assert res["q1"]["p"] == pytest.approx(stats.wilcoxon([x - 3 for x in cd], alternative="greater").pvalue)
    assert res["q1"]["p_two_sided"] == pytest.approx(stats.wilcoxon([x - 3 for x in cd]).pvalue)
    assert res["q2"]["p"] == pytest.approx(stats.wilcoxon([x - 3 for x in cs], alternative="less").pvalue)
    assert res["q1"]["p"] < 0.05 and res["q2"]["p"] < 0.05
    a = [w[1] for w in want if w[0] == "A"]
    b = [w[1] for w in want if w[0] == "B"]
    assert res["h3"]["p"] == pytest.approx(stats.mannwhitneyu(a, b, alternative="two-sided").pvalue)
    t = res["table1"]
    assert t["n"] == 16 and len(t["clauses"]) == 4
    # φ1 = DR_N(R, WallS): in every Φ_D; in Φ_S unless i % 3 == 0
    assert t["phi_d"][0] == 1.0 and t["phi_s"][0] == pytest.approx(sum(1 for i in range(16) if i % 3) / 16)
    # EC_N(G, G) | EC_N(G, WallS) is implied by Φ_S = EC_N(G, WallS) (a subset)
    assert t["phi_s"][1] == pytest.approx(sum(1 for i in range(16) if i % 3 == 0) / 16)
    # DR_W(B, R) is the converse of DR_E(R, B)
    assert t["phi_d"][2] == pytest.approx(12 / 16) and t["phi_s"][2] == 0
    assert t["phi_d"][3] == 0 and t["phi_s"][3] == 0
    assert "h4" in res and res["h4"]["note"]  # only 3 of 4 clauses differ: flagged


def test_inclusion_rules():
    import parcc

    def c(t):
        return parcc.parse_spec(t).clauses[0]

    assert clause_implies(c("EC_N(G, G)"), c("EC_N(G, G) | EC_N(G, WallS)"))
    assert not clause_implies(c("EC_N(G, G) | EC_N(G, WallS)"), c("EC_N(G, G)"))
    assert clause_implies(c("DR_S(WallN, R)"), c("DR_N(R, WallN)"))
    assert not clause_implies(c("EC_S(WallN, R)"), c("EC_N(R, WallN)"))  # ∀∃ has no converse
    assert not clause_implies(c("!DR_S(WallN, R)"), c("!DR_N(R, WallN)"))
    assert includes(parcc.parse_spec("DR_N(A, B)\nEC_N(C, C)"), c("EC_N(C, C) | EC_S(C, C)"))


def test_cli_writes_everything(study_db, tmp_path, capsys):
    path, _ = study_db
    truth = tmp_path / "truth.spec"
    truth.write_text(TRUTH)
    out = tmp_path / "out"
    assert main(["report", "--db", str(path), "--truth", str(truth), "-o", str(out)]) == 0
    for name in ("summary.md", "results.json", "participants.csv", "likert.png", "likert.svg",
                 "q1_by_group.png", "q1_by_group.svg"):
        assert (out / name).stat().st_size > 0, name
    assert (out / "likert.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (out / "likert.svg").read_bytes()[:500]
    md = (out / "summary.md").read_text()
    assert "H1: Q1 > 3" in md and "φ4" in md and "`DR_W(B, R)`" in md
    res = json.loads((out / "results.json").read_text())
    assert res["complete"] == 16
    assert "16 complete" in capsys.readouterr().out


def test_too_few_data_is_a_note_not_a_crash(tmp_path):
    db = Database(tmp_path / "few.db")
    _participant(db, 0, "A", 3, 3, 3, "C_D", "DR_N(R, WallS)", "DR_N(R, WallS)")
    _participant(db, 1, "A", 4, 3, 3, "C_S", "DR_N(R, WallS)", "DR_N(R, WallS)")
    out = tmp_path / "out"
    truth = tmp_path / "t.spec"
    truth.write_text("DR_N(R, WallS)\n")
    assert main(["report", "--db", str(tmp_path / "few.db"), "--truth", str(truth), "-o", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["q2"]["p"] is None and "every answer equals 3" in res["q2"]["note"]
    assert "too few" in res["q1"]["note"]
    assert res["h3"]["p"] is None and "both groups" in res["h3"]["note"]
    assert "undefined" in res["h4"]["note"]
    empty = tmp_path / "empty.db"
    Database(empty)
    assert main(["report", "--db", str(empty), "-o", str(tmp_path / "o2")]) == 0
    assert "no participant" in (tmp_path / "o2" / "summary.md").read_text()


def test_cli_errors_exit_2(tmp_path, capsys):
    assert main(["report", "--db", str(tmp_path / "missing.db"), "-o", str(tmp_path / "o")]) == 2
    assert "no such database" in capsys.readouterr().err
    junk = tmp_path / "junk.db"
    junk.write_bytes(b"not sqlite at all" * 100)
    assert main(["report", "--db", str(junk), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "not a parcc studio database" in err and "Traceback" not in err
    Database(tmp_path / "ok.db")
    bad = tmp_path / "bad.spec"
    bad.write_text("DR_N(R, |")
    assert main(["report", "--db", str(tmp_path / "ok.db"), "--truth", str(bad), "-o", str(tmp_path / "o")]) == 2
    assert "bad.spec:1:" in capsys.readouterr().err


def test_report_does_not_write_to_the_database(study_db, tmp_path):
    path, _ = study_db
    before = path.read_bytes()
    main(["report", "--db", str(path), "-o", str(tmp_path / "o")])
    assert path.read_bytes() == before


def _export_file(db_path, tmp_path):
    """The admin's JSON export of a database, as the admin endpoint writes it."""
    f = tmp_path / "study-export.json"
    f.write_text(json.dumps({**Database(db_path).export(), "config": {}}), encoding="utf-8")
    return f


def test_the_json_export_reports_as_the_database_does(study_db, tmp_path):
    path, _ = study_db
    export = _export_file(path, tmp_path)
    from_db = analyse(load_participants(path))
    from_json = analyse(load_participants(export))
    assert from_json == from_db and from_json["complete"] == 16
    assert main(["report", "--db", str(export), "-o", str(tmp_path / "j")]) == 0
    assert main(["report", "--db", str(path), "-o", str(tmp_path / "d")]) == 0
    for name in ("summary.md", "participants.csv"):
        assert (tmp_path / "j" / name).read_text() == (tmp_path / "d" / name).read_text(), name
    # Times are ISO 8601 in both.
    import csv
    from datetime import datetime

    with open(tmp_path / "j" / "participants.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 17 and all(datetime.fromisoformat(r["created"]).tzinfo is not None for r in rows)


def test_a_bad_json_export_is_a_located_error(tmp_path, capsys):
    f = tmp_path / "x.json"
    f.write_text(json.dumps({"format": "parcc-studio-export/1", "sessions": [{"id": "s", "mode": "study",
                                                                               "demonstrations": [], "answers": 3}]}))
    assert main(["report", "--db", str(f), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "x.json: sessions[0] (s): field 'answers' must be a list" in err and "Traceback" not in err
    f.write_text(json.dumps({"sessions": []}))
    assert main(["report", "--db", str(f), "-o", str(tmp_path / "o")]) == 2
    assert "field 'format'" in capsys.readouterr().err
    f.write_text("{ not json")
    assert main(["report", "--db", str(f), "-o", str(tmp_path / "o")]) == 2
    assert "not readable JSON" in capsys.readouterr().err


def test_abandoned_sessions_and_withdrawals_are_reported_by_step(tmp_path):
    from parcc.studio import study
    from parcc.studio.config import load_config

    cfg = load_config(None)
    db = Database(tmp_path / "a.db")
    codes = []
    for i, answers in enumerate([["consent"], ["consent"], ["consent", "examples"], []]):
        out = study.create_session(db, cfg, "h", f"s{i}", "study", {}, None)
        codes.append(out["code"])
        s = db.session(f"s{i}")
        for key in answers:
            db.add_answer(s.id, key, True)
        study.advance(db, cfg, s)
    # s2 has consent and examples but no training: it stands at step 2 (training).
    _participant(db, 9, "A", 4, 2, 1, "C_D", "DR_N(R, WallS)", "DR_N(R, WallS)")  # complete (rated)
    study.withdraw(db, codes[3])
    res = analyse(load_participants(tmp_path / "a.db"), withdrawn=1)
    assert res["abandoned"] == {"count": 3, "by_step": [{"step": 2, "kind": "training", "sessions": 3}]}
    out = tmp_path / "out"
    assert main(["report", "--db", str(tmp_path / "a.db"), "-o", str(out)]) == 0
    md = (out / "summary.md").read_text()
    assert "3 sessions were abandoned (not completed; any still in progress count too): 3 at step 2 (training)." in md
    # the table counts steps as the summary and the pages do (it gave the database's 1 for step 2)
    import csv
    rows = list(csv.DictReader(open(out / "participants.csv", encoding="utf-8")))
    assert [(r["step"], r["step_kind"]) for r in rows if r["step_kind"]] == [("2", "training")] * 3
    assert "1 participant withdrew" in md
    assert json.loads((out / "results.json").read_text())["withdrawn"] == 1


def test_an_empty_specification_and_unknown_classes_are_flagged(tmp_path):
    """Issue 17, bug 3 and 4: such a Φ_S is counted, and the report says so."""
    import csv

    db = Database(tmp_path / "flags.db")
    _participant(db, 0, "A", 4, 2, 1, "C_D", "DR_N(R, WallS)", "DR_N(R, WallS)")
    _participant(db, 1, "B", 4, 2, 1, "C_D", "DR_N(R, WallS)", "")
    sid = _participant(db, 2, "A", 4, 2, 1, "C_D", "DR_N(R, WallS)", "DR_N(Apple, WallS)")
    db.add_answer(sid, "specification", {"text": "DR_N(Apple, WallS)", "canonical": "DR_N(Apple, WallS)",
                                         "mode": "text", "clauses": 1, "unknown_classes": ["Apple"],
                                         "confirmed": True})
    out = tmp_path / "out"
    assert main(["report", "--db", str(tmp_path / "flags.db"), "-o", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["flagged"] == {"empty specification": ["p001"], "unknown classes": ["p002"], "empty Φ_D": [],
                              "C_D planned with soft constraints": [], "C_S planned with soft constraints": [],
                              "specification changed after the comparison": []}
    assert res["complete"] == 3  # counted, not dropped
    md = (out / "summary.md").read_text()
    assert "1 participant gave an empty specification" in md and "p001" in md
    rows = {r["id"]: r["flags"] for r in csv.DictReader(open(out / "participants.csv", encoding="utf-8"))}
    assert rows == {"p000": "", "p001": "empty specification", "p002": "unknown classes: Apple (confirmed)"}


def test_a_database_of_an_older_schema_is_read_through_a_migrated_copy(tmp_path, capsys):
    """A database the server of this parcc has not opened yet (schema 1): reported, the file untouched."""
    import hashlib
    import sqlite3

    from parcc.studio.db import MIGRATIONS, SCHEMA_VERSION

    path = tmp_path / "old.db"
    with sqlite3.connect(path) as conn:
        conn.executescript(MIGRATIONS[0])
        conn.execute("CREATE TABLE schema_version (version INTEGER NOT NULL)")
        conn.execute("INSERT INTO schema_version VALUES (1)")
        conn.execute("INSERT INTO sessions (id, token_hash, mode, grp, created) VALUES ('old', 'h', 'study', 'A', 1)")
        conn.execute("INSERT INTO answers (session_id, key, value, created) VALUES "
                     "('old', 'specification', '{\"text\": \"DR_N(R, WallS)\", \"canonical\": \"DR_N(R, WallS)\"}', 2)")
    conn.close()
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    assert main(["report", "--db", str(path), "-o", str(tmp_path / "rep")]) == 0
    err = capsys.readouterr().err
    assert f"schema version 1: it was read through a copy migrated to version {SCHEMA_VERSION}" in err
    assert "Traceback" not in err
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before
    (p,) = load_participants(path)
    assert (p.id, p.group, p.phi_s) == ("old", "A", "DR_N(R, WallS)")
    assert "read through a copy migrated" in (tmp_path / "rep" / "summary.md").read_text()

    # A newer schema, and an SQLite file of something else: one clear line each, exit 2.
    newer, other = tmp_path / "newer.db", tmp_path / "other.db"
    for f, sql in ((newer, f"CREATE TABLE schema_version (version INTEGER); INSERT INTO schema_version VALUES "
                           f"({SCHEMA_VERSION + 1})"), (other, "CREATE TABLE t (x)")):
        c = sqlite3.connect(f)
        c.executescript(sql)
        c.close()
    assert main(["report", "--db", str(newer), "-o", str(tmp_path / "r2")]) == 2
    assert "written by a newer parcc" in capsys.readouterr().err
    assert main(["report", "--db", str(other), "-o", str(tmp_path / "r3")]) == 2
    assert "not a parcc studio database" in capsys.readouterr().err
