"""The study report: a folder of tables, statistics and figures from a studio database."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any, Sequence

from ..errors import UsageError
from ..logic.ast import Spec
from ..logic.parser import load_spec
from .analysis import analyse, load_export, participants_from_export, participants_table
from .figures import likert_boxplots

__all__ = ["write_report"]


def _p(x: float | None) -> str:
    return "-" if x is None else f"{x:.2g}" if x < 0.001 else f"{x:.3f}"


def _num(x: Any) -> str:
    return "-" if x is None else f"{x:g}" if isinstance(x, (int, float)) else str(x)


def _count(n: int, word: str) -> str:
    """``1 answer``, ``2 answers``."""
    return f"{n} {word}{'' if n == 1 else 's'}"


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
        L.append(_row(name, q["test"], q["n"], _num(q["median"]), _num(q["statistic"]), _p(q["p"]),
                      _p(q["p_two_sided"]), q["note"] or ""))
    medians = " / ".join(_num(m) for m in h3["median"])
    L.append(_row("H3: Q1, A = B", h3["test"], f"{h3['n'][0]} + {h3['n'][1]}", medians, _num(h3["statistic"]), "",
                  _p(h3["p"]), h3["note"] or ""))
    if "h4" in res:
        h4 = res["h4"]
        L.append(_row("H4: Φ_D ≠ Φ_S", h4["test"], _count(res['table1']['n'], "participant"), "",
                      _num(h4.get("statistic")), "", _p(h4.get("p")), h4.get("note") or ""))
    L += ["", f"Q3 (1 = strongly C_D, 5 = strongly C_S): median {_num(res['q3']['median'])} "
          f"over {_count(res['q3']['n'], 'answer')}."]
    if "table1" in res:
        t = res["table1"]
        L += ["", f"## Inclusion of the true clauses ({truth_name})", "",
              f"Share of the {t['n']} participants with both specifications whose Φ_D and whose Φ_S include each "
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


def write_report(db: str | Path, out_dir: str | Path, truth: str | Path | None = None) -> dict[str, Any]:
    """Write ``summary.md``, ``results.json``, ``participants.csv`` and the box plots."""
    truth_spec: Spec | None = None
    if truth is not None:
        formula = load_spec(truth)
        if not isinstance(formula, Spec):
            raise UsageError(f"{truth}: the truth must be a specification in CNF (one clause per line)")
        truth_spec = formula
    data = load_export(db)
    people = participants_from_export(data)
    res = analyse(people, truth_spec, withdrawn=len(data.get("withdrawals", [])))
    # How the data were read (an older database through a migrated copy).
    res["read_notes"] = [str(n) for n in data.get("notes", []) if isinstance(n, str)]
    res["notes"] = res["read_notes"] + res["notes"]
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"{out_dir}: cannot create the output folder ({e.strerror})") from None
    done = [p for p in people if p.complete]
    # ``complete`` means both ratings are there; the filters say so to the type checker too.
    q_cd = [p.q_cd for p in done if p.q_cd is not None]
    q_cs = [p.q_cs for p in done if p.q_cs is not None]
    groups: dict[str, Sequence[int]] = {
        g: [p.q_cd for p in done if p.group == g and p.q_cd is not None]
        for g in sorted({p.group for p in done if p.group})
    }
    figures = likert_boxplots(q_cd, q_cs, groups, out)
    (out / "results.json").write_text(json.dumps(res, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    rows = participants_table(people)
    with open(out / "participants.csv", "w", newline="", encoding="utf-8") as f:
        cols = ["id", "group", "created", "completed", "step", "step_kind", "left", "q_cd", "q_cs", "q3_cs",
                "phi_d", "phi_s", "description", "demonstrations", "flags"]
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        # A cell that starts like a formula would run in a spreadsheet: quote it.
        w.writerows({k: ("'" + v if isinstance(v, str) and v[:1] in ("=", "+", "-", "@") else v)
                     for k, v in row.items()} for row in rows)
    (out / "summary.md").write_text(_markdown(res, str(truth) if truth else None, figures), encoding="utf-8")
    return res
