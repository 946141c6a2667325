"""``parcc report`` as a researcher uses it after a study (session 21's review): what each statistic rests
on is said, the flags describe what was rated, and bad input or a failed write is one located error.

Each test failed on the code before it: H4 gave p = 0.0003 for one participant with no note; H3 needed
groups named A and B; the report never said which non-specification scenes Φ_D came from; flags came from
the latest specification answer; a write that failed was an internal error; free text got a ``'``."""

from __future__ import annotations

import csv
import json

import pytest

from parcc.cli import main
from parcc.report import analyse, load_participants
from parcc.studio.db import Database

from .test_report import _participant

TRUTH = "DR_N(R, WallS)\nEC_N(G, WallS) | EC_N(G, G)\nDR_W(B, R)\n"


def _report(tmp_path, db, *extra, truth=None) -> tuple[int, dict, str]:
    out = tmp_path / "out"
    args = ["report", "--db", str(db), "-o", str(out), *extra]
    if truth is not None:
        (tmp_path / "t.spec").write_text(truth)
        args += ["--truth", str(tmp_path / "t.spec")]
    code = main(args)
    res = json.loads((out / "results.json").read_text()) if code == 0 else {}
    md = (out / "summary.md").read_text() if code == 0 else ""
    return code, res, md


def test_h4_with_too_few_participants_is_a_note(tmp_path):
    db = Database(tmp_path / "one.db")
    _participant(db, 0, "A", 4, 2, 1, "C_D", "DR_N(R, WallS)", "EC_N(G, WallS)\nDR_W(B, R)")
    code, res, md = _report(tmp_path, tmp_path / "one.db", truth=TRUTH)
    assert code == 0 and res["h4"]["participants"] == 1 and res["h4"]["n"] == 3
    assert "only 1 participant with both" in res["h4"]["note"]
    assert "3 clauses (1 participant)" in md and "Share of the 1 participant with" in md


def _groups_db(tmp_path, names=("random", "human")) -> Database:
    db = Database(tmp_path / "g.db")
    for i in range(8):
        g = names[i % 2]
        sid = _participant(db, i, g, [5, 3][i % 2] if i < 6 else 4, 2, 1, "C_D", "DR_N(R, WallS)", "DR_N(R, WallS)")
        src = {"kind": "random", "count": 100} if g == names[0] else {"kind": "training", "groups": [names[0]],
                                                                      "count": 2 + i}
        db.add_results(sid, [("inference", {"spec": "DR_N(R, WallS)", "nonspec_source": src})])
    return db


def test_h3_compares_the_study_s_own_groups(tmp_path):
    from scipy import stats

    _groups_db(tmp_path)
    code, res, md = _report(tmp_path, tmp_path / "g.db")
    # a database file holds no configuration: the groups of its sessions, the random one first
    assert code == 0 and res["groups"] == ["random", "human"] and res["h3"]["n"] == [4, 4]
    people = load_participants(tmp_path / "g.db")
    a = [p.q_cd for p in people if p.group == "random"]
    b = [p.q_cd for p in people if p.group == "human"]
    assert res["h3"]["p"] == pytest.approx(stats.mannwhitneyu(a, b, alternative="two-sided").pvalue)
    assert "H3: Q1, random = human" in md
    # named on the command line, in the other order
    code, res, _ = _report(tmp_path, tmp_path / "g.db", "--groups", "human,random")
    assert res["h3"]["groups"] == ["human", "random"]
    assert main(["report", "--db", str(tmp_path / "g.db"), "-o", str(tmp_path / "o"), "--groups", "human"]) == 2


def test_h3_takes_the_groups_of_the_export_s_configuration(tmp_path):
    _groups_db(tmp_path, names=("x", "y"))
    data = {**Database(tmp_path / "g.db").export(), "config": {"study": {"groups": ["y", "x"], "nonspec_count": 5}}}
    (tmp_path / "e.json").write_text(json.dumps(data))
    code, res, md = _report(tmp_path, tmp_path / "e.json")
    assert code == 0 and res["h3"]["groups"] == ["y", "x"]
    # the second group's sessions were inferred with random scenes: said, by id
    assert any("4 sessions of group x had Φ_D inferred without earlier training scenes" in n for n in res["notes"])
    # and fewer scenes than the study's nonspec_count (5): the x sessions with 2, 3 and 4... are y's here
    assert any("fewer than the study's 5 non-specification scenes" in n for n in res["notes"])
    three = {"study": {"groups": ["a", "b", "c"]}}
    (tmp_path / "e3.json").write_text(json.dumps({**data, "config": three}))
    code, res, _ = _report(tmp_path, tmp_path / "e3.json")
    assert res["h3"]["p"] is None and "this study has 3" in res["h3"]["note"]


def test_the_non_specification_scenes_of_each_session_are_reported(tmp_path):
    _groups_db(tmp_path)
    code, res, md = _report(tmp_path, tmp_path / "g.db")
    assert res["nonspec_by_group"] == {"human": {"training": {"sessions": 4, "scenes": [3, 9]}},
                                       "random": {"random": {"sessions": 4, "scenes": [100, 100]}}}
    assert "group human: training (3-9 scenes) in 4 sessions; group random: random (100 scenes)" in md
    rows = list(csv.DictReader(open(tmp_path / "out" / "participants.csv", encoding="utf-8")))
    assert {(r["group"], r["nonspec"]) for r in rows} == {("random", "random"), ("human", "training")}


def test_flags_describe_the_rated_specification_and_the_plans(tmp_path):
    db = Database(tmp_path / "f.db")
    sid = "p000"
    db.create_session(sid, "h", "study", lambda counts: "A")
    first = db.add_answer(sid, "specification", {"text": "", "canonical": "", "mode": "text", "clauses": 0,
                                                 "confirmed": True})
    db.add_comparison(sid, [("comparison", {"left": "C_D", "right": "C_S", "phi_d": "", "phi_s": "",
                                            "specification_answer": first,
                                            "C_D": {"status": "feasible", "soft": False},
                                            "C_S": {"status": "optimal", "soft": True,
                                                    "message": "4 of 8 satisfied"}})])
    db.add_answer(sid, "specification", {"text": "DR_N(R, WallS)", "canonical": "DR_N(R, WallS)", "mode": "text",
                                         "clauses": 1})
    db.add_answer(sid, "likert", {"q1": 4, "q2": 2, "q3": 1, "left": "C_D"})
    code, res, md = _report(tmp_path, tmp_path / "f.db")
    (p,) = load_participants(tmp_path / "f.db")
    assert p.flags == ["empty specification (confirmed)", "empty Φ_D", "C_S planned with soft constraints",
                       "specification changed after the comparison"]
    assert p.cs_plan == "soft (optimal): 4 of 8 satisfied" and p.cd_plan == "feasible" and p.phi_s_text == ""
    assert res["flagged"]["empty Φ_D"] == [sid]
    assert "rated a C_S that breaks part of Φ_S" in md


def test_free_text_is_written_exactly_and_never_as_a_formula(tmp_path):
    db = Database(tmp_path / "t.db")
    texts = ["- reds at the top", "=SUM(A1) reds", "\t=HYPERLINK(\"x\")", "'quoted", "plain, with \"quotes\""]
    for i, t in enumerate(texts):
        _participant(db, i, "A", 4, 2, 1, "C_D", "DR_N(R, WallS)", "DR_N(R, WallS)", description=t)
    assert _report(tmp_path, tmp_path / "t.db")[0] == 0
    rows = list(csv.DictReader(open(tmp_path / "out" / "participants.csv", encoding="utf-8", newline="")))
    assert [json.loads(r["description"]) for r in rows] == texts
    for r in rows:
        assert all(not v.startswith(("=", "+", "-", "@", "\t", "\r")) for v in r.values()), r


@pytest.mark.parametrize("edit, where", [
    (lambda s: s["demonstrations"][0].pop("phase"), "sessions[0] (p000): demonstrations[0]: field 'phase'"),
    (lambda s: s["answers"][0].pop("key"), "sessions[0] (p000): answers[0]: field 'key'"),
    (lambda s: s["results"][0].__setitem__("data", "x"), "sessions[0] (p000): results[0]: field 'data'"),
    (lambda s: s.__setitem__("group", 3), "sessions[0] (p000): field 'group'"),
    (lambda s: s.__setitem__("step", {"index": "2", "kind": "x"}), "sessions[0] (p000): field 'step'"),
    (lambda s: s["answers"][-1]["value"].__setitem__("q1", 9), "the likert answer: field 'q1' must be a whole"),
    (lambda s: s["answers"][-1]["value"].__setitem__("q1", "5"), "got '5'"),
    (lambda s: s["results"][0]["data"].__setitem__("phi_s", "DR_N(R,"), "the comparison's phi_s cannot be read"),
])
def test_a_bad_field_of_a_json_export_is_refused_with_its_place(tmp_path, capsys, edit, where):
    db = Database(tmp_path / "x.db")
    _participant(db, 0, "A", 4, 2, 1, "C_D", "DR_N(R, WallS)", "DR_N(R, WallS)")
    data = db.export()
    edit(data["sessions"][0])
    (tmp_path / "x.json").write_text(json.dumps(data))
    assert main(["report", "--db", str(tmp_path / "x.json"), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"parcc: error: {tmp_path / 'x.json'}: ") and where in err and "Traceback" not in err


def test_bad_database_and_output_paths_say_what_they_are(tmp_path, capsys):
    Database(tmp_path / "ok.db")
    cases = [
        (["--db", str(tmp_path), "-o", str(tmp_path / "o")], "a folder, not a database file"),
        (["--db", str(tmp_path / "empty.db"), "-o", str(tmp_path / "o")], "the file is empty"),
        (["--db", str(tmp_path / "e.csv"), "-o", str(tmp_path / "o")], "looks like the CSV export"),
        (["--db", str(tmp_path / "ok.db"), "-o", str(tmp_path / "afile")], "a file, not a folder"),
        (["--db", str(tmp_path / "ok.db"), "--truth", str(tmp_path / "empty.spec"), "-o", str(tmp_path / "o")],
         "the truth has no clause"),
    ]
    (tmp_path / "empty.db").write_bytes(b"")
    (tmp_path / "e.csv").write_text("session,mode,group\n")
    (tmp_path / "afile").write_text("")
    (tmp_path / "empty.spec").write_text("# nothing\n")
    for args, said in cases:
        assert main(["report", *args]) == 2, args
        err = capsys.readouterr().err
        assert said in err and err.count("\n") == 1, (args, err)
    # an export with a byte-order mark is an export
    (tmp_path / "bom.json").write_bytes(b"\xef\xbb\xbf" + json.dumps(Database(tmp_path / "ok.db").export()).encode())
    assert main(["report", "--db", str(tmp_path / "bom.json"), "-o", str(tmp_path / "o")]) == 0


def test_a_failed_write_leaves_the_earlier_report_as_it_was(tmp_path, capsys):
    db = Database(tmp_path / "w.db")
    _participant(db, 0, "A", 4, 2, 1, "C_D", "DR_N(R, WallS)", "DR_N(R, WallS)")
    out = tmp_path / "out"
    assert main(["report", "--db", str(tmp_path / "w.db"), "-o", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    (out / "likert.svg").unlink()
    (out / "likert.svg").mkdir()          # a folder in the way of one file
    assert main(["report", "--db", str(tmp_path / "w.db"), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{out / 'likert.svg'}: a folder is in the way" in err and "internal error" not in err
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == \
        {k: v for k, v in before.items() if k != "likert.svg"}
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == []   # no temporary folder left


def test_the_same_data_give_the_same_figures(tmp_path):
    db = Database(tmp_path / "s.db")
    for i in range(3):
        _participant(db, i, "AB"[i % 2], 4, 2, 1, "C_D", "DR_N(R, WallS)", "DR_N(R, WallS)")
    for out in ("o1", "o2"):
        assert main(["report", "--db", str(tmp_path / "s.db"), "-o", str(tmp_path / out)]) == 0
    for name in ("likert.svg", "q1_by_group.svg", "results.json"):
        assert (tmp_path / "o1" / name).read_bytes() == (tmp_path / "o2" / name).read_bytes(), name


def test_analyse_keeps_its_defaults_for_library_callers(tmp_path):
    db = Database(tmp_path / "d.db")
    _participant(db, 0, "A", 4, 2, 1, "C_D", "DR_N(R, WallS)", "DR_N(R, WallS)")
    res = analyse(load_participants(tmp_path / "d.db"))
    assert res["groups"] == ["A", "B"] and res["h3"]["groups"] == ["A", "B"]
