"""The ``parcc`` command (SPEC.md §7).

Exit codes: 0 success or "holds"; 1 "does not hold" (or "infeasible", or
problems reported); 2 bad usage or bad input, with one line on stderr and no
traceback.  Each subcommand is a small function over the public API; the
subcommands of later features register themselves in :data:`COMMANDS`.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Callable

from .errors import ParccError, ParseError, UsageError

__all__ = ["main", "build_parser", "COMMANDS"]

#: name -> (add_arguments, run, help); ``run(args) -> exit code``.
COMMANDS: dict[str, tuple[Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int], str]] = {}


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr and exit code 2."""

    def error(self, message: str):  # type: ignore[override]
        raise UsageError(f"{message} (see '{self.prog} --help')")


def _out(text: str) -> None:
    sys.stdout.write(text if text.endswith("\n") or not text else text + "\n")


def _stdin_once(*paths: str) -> None:
    if sum(1 for p in paths if p == "-") > 1:
        raise UsageError("only one input can be read from standard input ('-')")


# ------------------------------------------------------------------------------
# check


def _add_check(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="specification file (SPEC.md §5), '-' for stdin")
    p.add_argument("scenes", help="scenes file (SPEC.md §1), '-' for stdin")
    p.add_argument("--explain", action="store_true", help="name the failing clauses and objects")
    p.add_argument("--format", choices=("text", "json"), default="text")


def _run_check(args) -> int:
    from .check import check
    from .logic.parser import load_spec
    from .logic.printer import to_text
    from .scene import load_scenes

    _stdin_once(args.spec, args.scenes)
    formula = load_spec(args.spec)
    scenes = load_scenes(args.scenes)
    result = check(formula, scenes, explain=args.explain or args.format == "json")
    if args.format == "json":
        _out(json.dumps(result.to_dict(), indent=1))
    else:
        lines = []
        for s in result.scenes:
            if s.holds:
                lines.append(f"scene {s.index}: holds")
                continue
            n = len(s.violations)
            lines.append(f"scene {s.index}: violates {n} clause{'s' if n != 1 else ''}" if args.explain else f"scene {s.index}: does not hold")
            if args.explain:
                for v in s.violations:
                    text = to_text(v.clause).replace("\n", " & ")
                    who = ", ".join(v.objects) if v.objects else "(the scene as a whole)"
                    lines.append(f"  {text}: {who}")
        good = sum(s.holds for s in result.scenes)
        lines.append(f"holds on {good} of {len(result.scenes)} scene{'s' if len(result.scenes) != 1 else ''}")
        _out("\n".join(lines))
    return 0 if result.holds else 1


# ------------------------------------------------------------------------------
# validate


def _add_validate(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenes", help="scenes file, '-' for stdin")
    p.add_argument("--format", choices=("text", "json"), default="text")


def _run_validate(args) -> int:
    from .scene import load_scenes, validate_scene

    scenes = load_scenes(args.scenes)
    reports = [validate_scene(s) for s in scenes]
    if args.format == "json":
        _out(json.dumps({
            "ok": all(r.ok for r in reports),
            "scenes": [
                {"index": i, "ok": r.ok, "overlaps": [list(p) for p in r.overlaps], "outside": list(r.outside), "classes": r.classes}
                for i, r in enumerate(reports)
            ],
        }, indent=1))
    else:
        lines = []
        for i, (s, r) in enumerate(zip(scenes, reports)):
            classes = ", ".join(f"{c} {n}" for c, n in r.classes.items())
            status = "ok" if r.ok else "problems"
            lines.append(f"scene {i}: {status}; {len(s.objects)} objects ({classes})")
            for a, b in r.overlaps:
                lines.append(f"  overlap: {a} and {b}")
            for o in r.outside:
                lines.append(f"  outside the space: {o}")
        bad = sum(not r.ok for r in reports)
        lines.append(f"{bad} of {len(reports)} scene{'s' if len(reports) != 1 else ''} with problems")
        _out("\n".join(lines))
    return 0 if all(r.ok for r in reports) else 1


# ------------------------------------------------------------------------------
# fmt, describe


def _add_spec_only(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="specification file, '-' for stdin")


def _run_fmt(args) -> int:
    from .logic.parser import load_spec
    from .logic.printer import to_text

    _out(to_text(load_spec(args.spec)))
    return 0


def _run_describe(args) -> int:
    from .logic.nl import describe_lines
    from .logic.parser import load_spec

    _out("\n".join(describe_lines(load_spec(args.spec))))
    return 0


COMMANDS["check"] = (_add_check, _run_check, "does every scene satisfy the specification")
COMMANDS["validate"] = (_add_validate, _run_validate, "report overlaps, objects outside the space, classes")
COMMANDS["fmt"] = (_add_spec_only, _run_fmt, "print a specification in canonical form")
COMMANDS["describe"] = (_add_spec_only, _run_describe, "print each clause in plain English")


#: Commands that live in other subpackages: name -> (module, help).  Only the
#: module of the command being run is imported, so ``parcc check`` never pays
#: for the solver or the web stack.  Each module registers its commands in
#: :data:`COMMANDS` when imported, and keeps its heavy imports inside ``run``.
PLUGINS: dict[str, tuple[str, str]] = {
    "infer": ("parcc.infer.cli", "infer a specification from demonstrations"),
    "plan": ("parcc.plan.cli", "place objects so that a specification holds"),
    "place": ("parcc.plan.cli", "place new objects into a scene, keeping the others"),
    "render": ("parcc.io.cli", "draw scenes as SVG or PNG"),
    "import": ("parcc.io.cli", "convert detection data (COCO, YOLO, VOC, CSV) to scenes"),
    "export": ("parcc.io.cli", "convert scenes to COCO, YOLO or CSV"),
    "serve": ("parcc.studio.cli", "run the demonstration studio (web)"),
    "report": ("parcc.report.cli", "statistics and figures of a study database"),
}


def _load_plugin(name: str) -> bool:
    """Import the module of one plugin command; False when it is not installed."""
    import importlib

    mod = PLUGINS[name][0]
    try:
        importlib.import_module(mod)
    except ModuleNotFoundError as e:
        if e.name and (mod == e.name or mod.startswith(e.name + ".")):
            return False
        raise
    return name in COMMANDS


def _chosen(argv: list[str]) -> str | None:
    for a in argv:
        if not a.startswith("-"):
            return a
    return None


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser; with ``argv``, only the chosen command's plugin is loaded."""
    chosen = _chosen(argv) if argv is not None else None
    names = [chosen] if chosen in PLUGINS else [] if argv is not None else list(PLUGINS)
    for name in names:
        _load_plugin(name)
    parser = _Parser(prog="parcc", description="PARCC specifications of object placement, learned from demonstrations.")
    parser.add_argument("--version", action="version", version=f"parcc {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in dict.fromkeys([*COMMANDS, *PLUGINS]):
        if name in COMMANDS:
            add, run, help = COMMANDS[name]
            p = sub.add_parser(name, help=help, description=help)
            add(p)
            p.set_defaults(_run=run)
        elif name in PLUGINS and name != chosen:
            # Listed in --help without importing it.
            sub.add_parser(name, help=PLUGINS[name][1], add_help=False)
    return parser


def _version() -> str:
    from . import __version__

    return __version__


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns (and, as a script, exits with) the exit code."""
    try:
        argv = sys.argv[1:] if argv is None else list(argv)
        parser = build_parser(argv)
        args = parser.parse_args(argv)
        if not getattr(args, "_run", None):
            if getattr(args, "command", None):
                raise UsageError(f"the command '{args.command}' is not available in this installation")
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
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 0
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
