"""The ``parcc`` command (SPEC.md §7).

Exit codes: 0 success or "holds"; 1 "does not hold" (or "infeasible", or
problems reported); 2 bad usage or bad input, with one line on stderr and no
traceback.  Each subcommand is a small function over the public API; each
subpackage's ``cli.py`` adds its commands in ``register(subparsers)``
(:data:`COMMANDS` says which module has which command), with the helpers of
:mod:`parcc.cliutil`.
"""

from __future__ import annotations

import argparse
import importlib
import io
import json
import os
import sys

from .check import check
from .cliutil import Parser, add_command, add_engine_arguments, not_an_input, out, shown, stdin_once, warn_vacuous
from .errors import ParccError, ParseError, UsageError
from .io.corpus import read_corpus
from .logic.nl import describe_lines
from .logic.parser import load_spec
from .logic.printer import to_line, to_text
from .scale.check import check_corpus, check_output, corpus_shards, write_verdicts
from .scale.engine import dask_client
from .scene import validate_scene
from .version import __version__

__all__ = ["main", "build_parser", "register", "COMMANDS"]

#: command -> the module whose ``register(subparsers)`` adds it.  Only the module
#: of the command being run is imported, so ``parcc check`` never pays for the
#: solver or the web stack; ``parcc --help`` imports them all.
COMMANDS: dict[str, str] = {
    "check": "parcc.cli",
    "validate": "parcc.cli",
    "fmt": "parcc.cli",
    "describe": "parcc.cli",
    "infer": "parcc.infer.cli",
    "plan": "parcc.plan.cli",
    "place": "parcc.plan.cli",
    "render": "parcc.io.cli",
    "import": "parcc.io.cli",
    "export": "parcc.io.cli",
    "serve": "parcc.studio.cli",
    "report": "parcc.report.cli",
}


# ------------------------------------------------------------------------------
# check


def _add_check(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="specification file (SPEC.md §5), '-' for stdin")
    p.add_argument("scenes", help="scenes: a JSON file (SPEC.md §1, '-' for stdin), a .parquet file or a folder of "
                                  "Parquet shards")
    p.add_argument("--explain", action="store_true", help="name the failing clauses and objects")
    p.add_argument("--format", choices=("text", "json"), default="text")
    add_engine_arguments(p, "one process, every scene in memory", "one task per Parquet shard, printing a summary")
    p.add_argument("-o", "--output", metavar="VERDICTS.parquet", help="write one verdict row per scene (Parquet)")


def _run_check(args: argparse.Namespace) -> int:
    stdin_once(args.spec, args.scenes)
    not_an_input(args.output, specification=args.spec, scenes=args.scenes)
    if args.engine != "dask" and (args.workers is not None or args.scheduler is not None):
        raise UsageError("--workers and --scheduler are for --engine dask")
    formula = load_spec(args.spec)
    check_output(args.output)
    if args.engine == "dask":
        corpus_shards(args.scenes)
        with dask_client(args.workers, args.scheduler) as client:
            summary = check_corpus(formula, args.scenes, client=client, verdicts=args.output)
        out(json.dumps(summary.to_dict(), indent=1) if args.format == "json" else summary.to_text())
        return 0 if summary.holds else 1
    scenes, numbers = read_corpus(args.scenes)
    result = check(formula, scenes, explain=args.explain or args.format == "json" or args.output is not None)
    if args.output is not None:
        write_verdicts(result, numbers, args.output)
    if args.format == "json":
        out(json.dumps(result.to_dict(), indent=1))
    else:
        lines = []
        for s in result.scenes:
            if s.holds:
                lines.append(f"scene {s.index}: holds")
                continue
            n = len(s.violations)
            if not args.explain:
                lines.append(f"scene {s.index}: does not hold")
            else:
                lines.append(f"scene {s.index}: violates {n} clause{'s' if n != 1 else ''}")
                for v in s.violations:
                    text = to_line(v.clause)
                    who = ", ".join(v.objects) if v.objects else "(the scene as a whole)"
                    lines.append(f"  {text}: {who}")
        good = sum(s.holds for s in result.scenes)
        lines.append(f"holds on {good} of {len(result.scenes)} scene{'s' if len(result.scenes) != 1 else ''}")
        out("\n".join(lines))
    warn_vacuous(formula, scenes)
    return 0 if result.holds else 1


# ------------------------------------------------------------------------------
# validate


def _add_validate(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenes", help="scenes file, '-' for stdin")
    p.add_argument("--format", choices=("text", "json"), default="text")


def _run_validate(args: argparse.Namespace) -> int:
    scenes = read_corpus(args.scenes)[0]
    reports = [validate_scene(s) for s in scenes]
    if args.format == "json":
        out(json.dumps({
            "ok": all(r.ok for r in reports),
            "scenes": [
                {"index": i, "ok": r.ok, "overlaps": [list(p) for p in r.overlaps], "outside": list(r.outside),
                 "classes": r.classes}
                for i, r in enumerate(reports)
            ],
        }, indent=1))
    else:
        lines = []
        for i, (s, r) in enumerate(zip(scenes, reports, strict=True)):
            classes = ", ".join(f"{shown(c)} {n}" for c, n in r.classes.items())
            status = "ok" if r.ok else "problems"
            lines.append(f"scene {i}: {status}; {len(s.objects)} objects ({classes})")
            for a, b in r.overlaps:
                lines.append(f"  overlap: {shown(a)} and {shown(b)}")
            for o in r.outside:
                lines.append(f"  outside the space: {shown(o)}")
        bad = sum(not r.ok for r in reports)
        lines.append(f"{bad} of {len(reports)} scene{'s' if len(reports) != 1 else ''} with problems")
        out("\n".join(lines))
    return 0 if all(r.ok for r in reports) else 1


# ------------------------------------------------------------------------------
# fmt, describe


def _add_spec_only(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="specification file, '-' for stdin")


def _run_fmt(args: argparse.Namespace) -> int:
    out(to_text(load_spec(args.spec)))
    return 0


def _run_describe(args: argparse.Namespace) -> int:
    out("\n".join(describe_lines(load_spec(args.spec))))
    return 0


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """The core commands: check, validate, fmt, describe."""
    add_command(sub, "check", "does every scene satisfy the specification", _add_check, _run_check)
    v = add_command(sub, "validate", "report overlaps, objects outside the space, classes", _add_validate,
                    _run_validate)
    v.epilog = ("Overlaps and objects outside the space (wholly or in part) count beyond each scene's tolerance. "
                "Exit codes: 0 when every scene is sound, 1 when one has a problem, 2 for bad input.")
    add_command(sub, "fmt", "print a specification in canonical form", _add_spec_only, _run_fmt)
    add_command(sub, "describe", "print each clause in plain English", _add_spec_only, _run_describe)


def _chosen(argv: list[str]) -> str | None:
    for a in argv:
        if not a.startswith("-"):
            return a
    return None


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser; with ``argv`` naming a command, only that command's module is loaded."""
    chosen = _chosen(argv) if argv is not None else None
    modules = [COMMANDS[chosen]] if chosen in COMMANDS else list(dict.fromkeys(COMMANDS.values()))
    parser = Parser(prog="parcc", description="PARCC specifications of object placement, learned from demonstrations.")
    parser.add_argument("--version", action="version", version=f"parcc {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for mod in modules:
        importlib.import_module(mod).register(sub)
    return parser


def _version() -> str:
    return __version__


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns (and, as a script, exits with) the exit code."""
    for stream in (sys.stdout, sys.stderr):
        # a terminal or pipe that cannot show every character gets escapes (\xe9), not a crash mid-output
        if isinstance(stream, io.TextIOWrapper) and stream.errors == "strict":
            stream.reconfigure(errors="backslashreplace")
    try:
        argv = sys.argv[1:] if argv is None else list(argv)
        parser = build_parser(argv)
        args = parser.parse_args(argv)
        if not getattr(args, "_run", None):
            parser.print_help(sys.stderr)
            return 2
        return args._run(args)
    except ParseError as e:
        print(f"parcc: error: {e}", file=sys.stderr)
        if sys.stderr.isatty() and e.source_line:
            print(e.pretty().split("\n", 1)[1], file=sys.stderr)
        return 2
    except ParccError as e:
        print(f"parcc: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("parcc: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (``| head``): the command did not finish, so its verdict is unknown. 141 is
        # what a shell reports for a command ended by SIGPIPE; 0 would pass a failed check in a pipeline.
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 141
    except MemoryError:
        print("parcc: error: out of memory (the input is too large for this machine)", file=sys.stderr)
        return 2
    except Exception as e:  # a bug: still no traceback unless asked for
        if os.environ.get("PARCC_DEBUG"):
            raise
        print(f"parcc: internal error: {type(e).__name__}: {e} (set PARCC_DEBUG=1 for a traceback)", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
