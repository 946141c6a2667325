"""What every ``parcc`` subcommand shares: the parser class, output, and registration.

Each subpackage's ``cli.py`` has ``register(subparsers)``, which adds its
commands with :func:`add_command`; its help text is written there once.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

from .errors import UsageError
from .logic.ast import Spec

__all__ = ["Parser", "Run", "add_command", "add_engine_arguments", "add_tolerance_arguments", "tolerance_value", "out",
           "not_an_input", "shown", "stdin_once", "warn_vacuous", "write_text"]

#: A command's body: parsed arguments in, exit code out.
Run = Callable[[argparse.Namespace], int]


class Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr and exit code 2."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see '{self.prog} --help')")


def add_command(sub: "argparse._SubParsersAction[Any]", name: str, help: str,
                arguments: Callable[[argparse.ArgumentParser], None], run: Run) -> argparse.ArgumentParser:
    """Add one subcommand: its help (also its description), its arguments, and what it runs."""
    p = sub.add_parser(name, help=help, description=help)
    arguments(p)
    p.set_defaults(_run=run)
    return p


def add_engine_arguments(p: argparse.ArgumentParser, local: str, dask: str) -> None:
    """``--engine local|dask`` and where the Dask cluster is (``--workers N`` or ``--scheduler ADDRESS``)."""
    p.add_argument("--engine", choices=("local", "dask"), default="local",
                   help=f"local (default): {local}; dask: {dask} (docs/scale.md)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, metavar="N", help="dask: a cluster of N worker processes on this machine")
    g.add_argument("--scheduler", metavar="ADDRESS", help="dask: the address of a running scheduler")


def tolerance_value(text: str) -> float | str:
    """``--tolerance``: a finite number >= 0, or ``auto`` (estimated from the scenes' facing gaps)."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number or 'auto', got {text!r}") from None
    if not (v >= 0 and v != float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0 or 'auto', got {text!r}")
    return v


def add_tolerance_arguments(p: argparse.ArgumentParser, units: str) -> None:
    """``--tolerance T|auto`` and ``--normalize``, the same for every command that reads scenes to learn from."""
    p.add_argument("--tolerance", type=tolerance_value, metavar="T|auto",
                   help=f"the scenes' tolerance, in {units}; 'auto' estimates the contact gap from the gaps between "
                        "facing edges and prints it and why (docs/importers.md)")
    p.add_argument("--normalize", action="store_true",
                   help="map every scene onto the unit square (positions relative to its space; the tolerance "
                        "scales with it)")


def out(text: str) -> None:
    """Write ``text`` to standard output, ending with one newline."""
    sys.stdout.write(text if text.endswith("\n") or not text else text + "\n")


def shown(name: str) -> str:
    """A class or id as a line of text shows it: as it is, or quoted with escapes when it holds a newline
    or another character that would not print (which could fake a line of output)."""
    return name if name.isprintable() else repr(name)


def stdin_once(*paths: str) -> None:
    """Refuse reading more than one input from standard input ('-')."""
    if sum(1 for p in paths if p == "-") > 1:
        raise UsageError("only one input can be read from standard input ('-')")


def not_an_input(output: str | None, **inputs: str | None) -> None:
    """Refuse an output (``-o``) that names one of the command's own inputs: writing it would lose what was
    read from it (``inputs``: each input's role, e.g. ``spec=args.spec``, and its path; '-' and None skipped)."""
    if not output or output == "-" or not Path(output).exists():
        return
    for role, path in inputs.items():
        if path and path != "-" and Path(path).exists() and os.path.samefile(output, path):
            raise UsageError(f"{output}: -o names the {role.replace('_', ' ')} this command reads; write the "
                             "result to another file (nothing was written)")


def write_text(path: str, text: str, what: str) -> None:
    """Write ``text`` to ``path``, or a located UsageError naming ``what`` was to be written."""
    try:
        Path(path).write_text(text, encoding="utf-8")
    except OSError as e:
        raise UsageError(f"cannot write {what} to {path}: {e.strerror}") from None


def warn_vacuous(formula, scenes) -> None:
    """A class the specification names and no scene has is often a misspelt one: a rule about every object
    of it holds with none, so the check would pass and say nothing."""
    if isinstance(formula, Spec) and not formula.clauses:
        print("parcc: warning: the specification has no clause (an empty or comment-only file): every scene "
              "holds", file=sys.stderr)
        return
    have = {o.cls for s in scenes for o in s.objects}
    absent = sorted(formula.classes - have)
    if absent:
        print(f"parcc: warning: the specification names {', '.join(absent)}, of which no scene has an object "
              f"(a misspelt class?)", file=sys.stderr)
