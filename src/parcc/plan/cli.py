"""The ``parcc plan`` and ``parcc place`` commands (SPEC.md §7).

Both write a scenes file (``{"scenes": [...], "meta": {"status": ...}}``) to standard
output or ``-o FILE``, and a one-line summary on standard error; with
``--format json`` they write the whole result object instead.  Exit codes: 0
when arrangements were found, 1 when infeasible or nothing was found in
time, 2 for bad usage or input.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..cliutil import add_command, not_an_input, stdin_once
from ..errors import SceneError, UsageError
from ..io.corpus import load_corpus
from ..logic.parser import load_spec
from ..logic.printer import to_line
from .inventory import load_inventory
from .place import place
from .solve import plan

__all__ = ["add_plan_arguments", "run_plan", "add_place_arguments", "run_place", "register"]


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--count", type=int, default=1, metavar="K", help="number of diverse arrangements (default 1)")
    p.add_argument("--seed", type=int, default=0, help="random seed; the same seed gives the same arrangements")
    p.add_argument("--time-limit", type=float, default=10.0, metavar="T",
                   help="seconds for the whole search (default 10)")
    p.add_argument("--resolution", type=float, default=None, metavar="R",
                   help="grid step in scene units (default: derived from the sizes and fixed coordinates)")
    p.add_argument("--workers", type=int, default=1, help="CP-SAT search threads (default 1, reproducible)")
    p.add_argument("-o", "--output", default=None, metavar="FILE",
                   help="write to FILE instead of standard output ('-': standard output); never one of the inputs")
    p.add_argument("--format", choices=("scenes", "json"), default="scenes",
                   help="scenes: a scenes file (default); json: the whole result with status and messages")


def add_plan_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="specification file (SPEC.md §5), '-' for stdin")
    p.add_argument("--objects", required=True, metavar="SCENE",
                   help="inventory: a scenes file whose first scene gives the space, fixed and movable objects")
    p.add_argument("--soft", action="store_true",
                   help="satisfy as many (clause, object) instances as possible instead of all")
    _common(p)


def add_place_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="specification file (SPEC.md §5), '-' for stdin")
    p.add_argument("--scene", required=True, help="the scene the objects go into; its objects stay where they are")
    p.add_argument("--object", action="append", required=True, dest="objects", metavar="CLASS:WxH",
                   help="a new object, e.g. Apple:2x2 (repeat for several)")
    p.add_argument("--inventory", default=None, metavar="FILE",
                   help="the objects still to come (their movable objects); the spec must stay completable with them")
    _common(p)


def _write(args, payload: dict) -> None:
    text = json.dumps(payload, indent=1) + "\n"
    if args.output and args.output != "-":
        try:
            Path(args.output).write_text(text)
        except OSError as e:
            raise UsageError(f"{args.output}: cannot write: {e.strerror}") from None
    else:
        sys.stdout.write(text)


def _report(args, res) -> int:
    if args.format == "json":
        _write(args, res.to_dict())
    elif res.ok:
        # The status goes under "meta": a scenes file takes no other top-level field.
        _write(args, {"scenes": [s.to_dict() for s in res.scenes], "meta": {"status": res.status}})
    print(f"parcc: {res.status}: {res.message}", file=sys.stderr)
    if res.status == "infeasible":
        for c in res.core:
            print(f"  {to_line(c)}", file=sys.stderr)
    if res.violated:
        for c, ids in res.violated:
            who = ", ".join(ids) if ids else "(the scene as a whole)"
            print(f"  violated: {to_line(c)}: {who}", file=sys.stderr)
    if res.absent:
        # a rule about every object of a class holds when there is none, and one that needs one to touch fails
        print(f"parcc: warning: the specification names {', '.join(res.absent)}, of which the inventory has no "
              f"object (a misspelt class, or another inventory's?)", file=sys.stderr)
    return 0 if res.ok else 1


def run_plan(args: argparse.Namespace) -> int:
    stdin_once(args.spec, args.objects)
    not_an_input(args.output, specification=args.spec, inventory=args.objects)
    formula = load_spec(args.spec)
    inventory = load_inventory(args.objects)
    res = plan(formula, inventory, count=args.count, seed=args.seed, time_limit=args.time_limit,
               soft=args.soft, resolution=args.resolution, workers=args.workers)
    return _report(args, res)


def run_place(args: argparse.Namespace) -> int:
    paths = [args.spec, args.scene] + ([args.inventory] if args.inventory else [])
    stdin_once(*paths)
    not_an_input(args.output, specification=args.spec, scene=args.scene, inventory=args.inventory)
    formula = load_spec(args.spec)
    scenes = load_corpus(args.scene)
    if len(scenes) != 1:
        raise SceneError(f"holds {len(scenes)} scenes; place needs exactly one", filename=args.scene)
    remaining = load_inventory(args.inventory) if args.inventory else None
    res = place(formula, scenes[0], args.objects, remaining, count=args.count, seed=args.seed,
                time_limit=args.time_limit, resolution=args.resolution, workers=args.workers)
    return _report(args, res)


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """``parcc plan`` and ``parcc place``."""
    add_command(sub, "plan", "arrange the movable objects of an inventory so that a spec holds",
                add_plan_arguments, run_plan)
    add_command(sub, "place", "add objects to a scene, keeping the others, so that a spec holds",
                add_place_arguments, run_place)
