"""The study report: a folder of tables, statistics and figures from a studio database."""

from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Sequence

from ..errors import UsageError
from ..logic.ast import Spec
from ..logic.parser import load_spec
from .analysis import analyse, load_export, participants_from_export, participants_table, study_groups
from .figures import likert_boxplots

__all__ = ["write_report"]


def _p(x: float | None) -> str:
    return "-" if x is None else f"{x:.2g}" if x < 0.001 else f"{x:.3f}"


def _num(x: Any) -> str:
    return "-" if x is None else f"{x:g}" if isinstance(x, (int, float)) else str(x)


def _count(n: int, word: str) -> str:
    """``1 answer``, ``2 answers``."""
    return f"{n} {word}{'' if n == 1 else 's'}"


def _scenes(span: list[int]) -> str:
    """``100 scenes``, ``5-20 scenes``."""
    if not span:
        return "count not recorded"
    lo, hi = span
    return _count(lo, "scene") if lo == hi else f"{lo}-{hi} scenes"


def _row(*cells: Any) -> str:
    """One row of a Markdown table."""
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _abandoned_line(ab: dict[str, Any]) -> str:
    if not ab["count"]:
        return "No session was abandoned."
    where = ", ".join(
        f"{b['sessions']} at " + ("an unrecorded step" if b["step"] is None else f"step {b['step']} ({b['kind']})")
        for b in ab["by_step"]
    )
    verb = "session was" if ab["count"] == 1 else "sessions were"
    return f"{ab['count']} {verb} abandoned (not completed; any still in progress count too): {where}."


def _markdown(res: dict[str, Any], truth_name: str | None, figures: list[Path]) -> str:
    L = ["# Study report", ""]
    n = res["participants"]
    L.append(f"{n} study {'participant' if n == 1 else 'participants'}, {res['complete']} with Likert answers "
             f"({', '.join(f'group {g}: {n}' for g, n in res['by_group'].items()) or 'none'}). "
             f"C_D was shown on the left to {res['left_is_cd']} of them.")
    L += ["", _abandoned_line(res["abandoned"])]
    if res["withdrawn"]:
        n = res["withdrawn"]
        L.append(f"{n} {'participant' if n == 1 else 'participants'} withdrew: "
                 "their data were deleted and are not in this report.")
    L += ["", "Q1 is the rating of C_D (planned from the inferred Φ_D) and Q2 that of C_S (planned from the "
          "participant's Φ_S), whichever side they were shown on; 1 = strongly disagree, 5 = strongly agree.", ""]
    L += [_row("hypothesis", "test", "n", "median", "statistic", "p (one-sided)", "p (two-sided)", "note"),
          "|---|---|---|---|---|---|---|---|"]
    q1, q2, h3 = res["q1"], res["q2"], res["h3"]
    for name, q in (("H1: Q1 > 3", q1), ("H2: Q2 < 3", q2)):
        n = q["n"] if q.get("n_used", q["n"]) == q["n"] else f"{q['n']} ({q['n_used']} not 3, tested)"
        L.append(_row(name, q["test"], n, _num(q["median"]), _num(q["statistic"]), _p(q["p"]),
                      _p(q["p_two_sided"]), q["note"] or ""))
    medians = " / ".join(_num(m) for m in h3["median"])
    names = " = ".join(h3["groups"]) if len(h3["groups"]) == 2 else "the groups"
    L.append(_row(f"H3: Q1, {names}", h3["test"], " + ".join(map(str, h3["n"])) or "-", medians or "-",
                  _num(h3["statistic"]), "", _p(h3["p"]), h3["note"] or ""))
    if "h4" in res:
        h4 = res["h4"]
        L.append(_row("H4: Φ_D ≠ Φ_S", h4["test"], f"{_count(h4['n'], 'clause')} "
                      f"({_count(res['table1']['n'], 'participant')})", "",
                      _num(h4.get("statistic")), "", _p(h4.get("p")), h4.get("note") or ""))
    methods = sorted({q["method"] for q in (q1, q2) if q.get("method")})
    L += [""] + [f"p of H1 and H2: {m}." for m in methods]
    if res.get("nonspec_by_group"):
        L += ["", "Φ_D was inferred with these non-specification scenes: " + "; ".join(
            f"group {g}: " + ", ".join(f"{k} ({_scenes(row['scenes'])}) in {_count(row['sessions'], 'session')}"
                                       for k, row in kinds.items())
            for g, kinds in sorted(res["nonspec_by_group"].items())) + "."]
    L += ["", f"Q3 (1 = strongly C_D, 5 = strongly C_S): median {_num(res['q3']['median'])} "
          f"over {_count(res['q3']['n'], 'answer')}."]
    if "table1" in res:
        t = res["table1"]
        L += ["", f"## Inclusion of the true clauses ({truth_name})", "",
              f"Share of the {_count(t['n'], 'participant')} with both specifications (whether or not they "
              f"rated; H1 and H2 count the {res['complete']} who did) whose Φ_D and whose Φ_S include each "
              "clause (a clause of theirs implies it; see `parcc.report.analysis`).", ""]
        L.append("| | " + " | ".join(f"φ{i + 1}" for i in range(len(t["clauses"]))) + " |")
        L.append("|---|" + "---|" * len(t["clauses"]))
        for key, name in (("phi_d", "Φ_D (demonstrations)"), ("phi_s", "Φ_S (specification)")):
            L.append(f"| {name} | " + " | ".join("-" if v is None else f"{v:.2f}" for v in t[key]) + " |")
        L += [""] + [f"- φ{i + 1}: `{c}`" for i, c in enumerate(t["clauses"])]
    L += ["", "## Figures", ""] + [f"- [{p.name}]({p.name})" for p in figures]
    if res["notes"]:
        L += ["", "## Notes", ""] + [f"- {n}" for n in res["notes"]]
    return "\n".join(L) + "\n"


_COLUMNS = ["id", "group", "created", "completed", "step", "step_kind", "left", "q_cd", "q_cs", "q3_cs",
            "phi_d", "phi_s", "phi_s_text", "description", "demonstrations", "nonspec", "nonspec_count",
            "cd_plan", "cs_plan", "flags"]
#: What people typed, written as JSON strings (``"- reds on top"``): exact, and never read as a spreadsheet
#: formula (a cell starting with =, +, -, @, a tab or a return).
_FREE_TEXT = ("phi_s_text", "description")


def _truth(truth: str | Path | None) -> Spec | None:
    if truth is None:
        return None
    formula = load_spec(truth)
    if not isinstance(formula, Spec):
        raise UsageError(f"{truth}: the truth must be a specification in CNF (one clause per line)")
    if not formula.clauses:
        raise UsageError(f"{truth}: the truth has no clause (Table 1 and H4 need the rules D_I was made from)")
    return formula


def write_report(db: str | Path, out_dir: str | Path, truth: str | Path | None = None,
                 groups: Sequence[str] | None = None) -> dict[str, Any]:
    """Write ``summary.md``, ``results.json``, ``participants.csv`` and the box plots.

    The files are made in a temporary folder inside ``out_dir`` and moved into place together, ``summary.md``
    last: a failed write leaves an earlier report as it was.  ``groups``: the study's groups, H3's two
    (:func:`~parcc.report.analysis.study_groups` by default)."""
    truth_spec = _truth(truth)
    data = load_export(db)
    people = participants_from_export(data, str(db))
    study = (data.get("config") or {}).get("study") or {}
    want = study.get("nonspec_count") if isinstance(study.get("nonspec_count"), int) else None
    res = analyse(people, truth_spec, groups=tuple(groups) if groups else study_groups(data, people),
                  withdrawn=len(data.get("withdrawals", [])), nonspec_count=want)
    # How the data were read (an older database through a migrated copy).
    res["read_notes"] = [str(n) for n in data.get("notes", []) if isinstance(n, str)]
    res["notes"] = res["read_notes"] + res["notes"]
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise UsageError(f"{out_dir}: a file, not a folder (-o names the folder the report is written to)")
    try:
        out.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".parcc-report-", dir=out))
    except OSError as e:
        raise UsageError(f"{out_dir}: cannot create the output folder ({e.strerror})") from None
    try:
        names = _write_files(tmp, people, res, truth)
        taken = [out / n for n in names if (out / n).is_dir()]
        if taken:
            raise UsageError(f"{taken[0]}: a folder is in the way of the report's file of that name")
        for name in names:
            os.replace(tmp / name, out / name)
    except OSError as e:
        # the file meant, not the temporary one it was written as
        where = out / Path(e.filename2 or e.filename).name if (e.filename2 or e.filename) else out
        raise UsageError(f"{where}: cannot write the report ({e.strerror})") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return res


def _write_files(tmp: Path, people: list, res: dict[str, Any], truth: str | Path | None) -> list[str]:
    """Every file of the report, written in ``tmp``; their names, ``summary.md`` last."""
    done = [p for p in people if p.complete]
    # ``complete`` means both ratings are there; the filters say so to the type checker too.
    q_cd = [p.q_cd for p in done if p.q_cd is not None]
    q_cs = [p.q_cs for p in done if p.q_cs is not None]
    groups: dict[str, Sequence[int]] = {
        g: [p.q_cd for p in done if p.group == g and p.q_cd is not None]
        for g in sorted({str(p.group) for p in done if p.group})
    }
    figures = likert_boxplots(q_cd, q_cs, groups, tmp)
    (tmp / "results.json").write_text(json.dumps(res, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    with open(tmp / "participants.csv", "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=_COLUMNS)
        w.writeheader()
        w.writerows({k: json.dumps(v, ensure_ascii=False) if k in _FREE_TEXT and v is not None else v
                     for k, v in row.items()} for row in participants_table(people))
    (tmp / "summary.md").write_text(_markdown(res, str(truth) if truth else None, figures), encoding="utf-8")
    return [p.name for p in figures] + ["results.json", "participants.csv", "summary.md"]
