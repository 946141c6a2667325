"""``parcc report --db FILE [--truth SPEC] -o DIR``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..cliutil import add_command
from .study import write_report


def _add(p: argparse.ArgumentParser) -> None:
    p.add_argument("--db", required=True,
                   help="the studio's SQLite file, or its JSON export (GET /api/admin/export)")
    p.add_argument("--truth", default=None,
                   help="the specification that D_I was made from (for the Table 1 inclusion analysis)")
    p.add_argument("-o", "--output", required=True,
                   help="folder for summary.md, results.json, participants.csv and the figures")


def _run(args: argparse.Namespace) -> int:
    res = write_report(args.db, args.output, args.truth)
    for note in res["read_notes"]:
        print(f"parcc report: note: {note}", file=sys.stderr)
    n = res["participants"]
    print(f"{n} {'participant' if n == 1 else 'participants'} ({res['complete']} complete, "
          f"{res['abandoned']['count']} abandoned); wrote {Path(args.output) / 'summary.md'}")
    return 0


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """``parcc report``."""
    add_command(sub, "report", "statistics and figures of a studio study", _add, _run)
