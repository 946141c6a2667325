"""``parcc report --db FILE [--truth SPEC] -o DIR``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..cliutil import add_command
from ..errors import UsageError
from .study import write_report


def _add(p: argparse.ArgumentParser) -> None:
    p.add_argument("--db", required=True,
                   help="the studio's SQLite file, or its JSON export (GET /api/admin/export)")
    p.add_argument("--truth", default=None,
                   help="the specification that D_I was made from (for the Table 1 inclusion analysis)")
    p.add_argument("--groups", default=None, metavar="X,Y",
                   help="the study's two groups for H3, the one inferred with random non-specification scenes "
                        "first (default: the configuration's, in a JSON export; else the sessions' own)")
    p.add_argument("-o", "--output", required=True,
                   help="folder for summary.md, results.json, participants.csv and the figures")


def _run(args: argparse.Namespace) -> int:
    groups = None
    if args.groups is not None:
        groups = [g.strip() for g in args.groups.split(",") if g.strip()]
        if len(groups) != 2 or groups[0] == groups[1]:
            raise UsageError(f"--groups wants two different group names, X,Y; got {args.groups!r}")
    res = write_report(args.db, args.output, args.truth, groups)
    for note in res["read_notes"]:
        print(f"parcc report: note: {note}", file=sys.stderr)
    n = res["participants"]
    print(f"{n} {'participant' if n == 1 else 'participants'} ({res['complete']} complete, "
          f"{res['abandoned']['count']} abandoned); wrote {Path(args.output) / 'summary.md'}")
    return 0


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """``parcc report``."""
    add_command(sub, "report", "statistics and figures of a studio study", _add, _run)
