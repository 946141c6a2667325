"""The ``render``, ``import`` and ``export`` commands."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

from ..cliutil import add_command, add_tolerance_arguments, not_an_input, warn_vacuous
from ..errors import UsageError
from ..logic.parser import load_spec
from ..scene import dump_scenes
from .coco import load_coco, scenes_to_coco
from .common import ImportOptions, parse_class_list, parse_image_size, parse_rename, parse_space
from .contact import prepare_scenes
from .corpus import load_corpus
from .csvio import load_csv, scenes_to_csv
from .palette import load_palette
from .parquet import write_parquet
from .render import render, scenes_svg
from .voc import load_voc
from .yolo import export_yolo, load_yolo

FORMATS_IN = ("coco", "yolo", "voc", "csv", "parquet")
FORMATS_OUT = ("coco", "csv", "yolo", "parquet")


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {v}")
    return v


# ------------------------------------------------------------------------------
# render


def _add_render(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenes", help="scenes file (SPEC.md §1), '-' for stdin")
    p.add_argument("-o", "--output", required=True,
                   help="picture to write: a name ending in .svg or .png ('-': SVG to stdout)")
    p.add_argument("--explain", metavar="SPEC",
                   help="outline the objects that break a clause of this specification and name the clauses")
    p.add_argument("--ids", action="store_true", help="write each object's id in its box")
    p.add_argument("--no-legend", dest="legend", action="store_false", help="leave out the legend")
    p.add_argument("--columns", type=_positive_int, metavar="N", help="scenes per row (default: up to 4)")
    p.add_argument("--size", type=_positive_int, default=240, metavar="PX",
                   help="pixels for the longer side of each scene, 16 to 4000 (default 240)")
    p.add_argument("--palette", metavar="FILE",
                   help="JSON file of class colours and hatches, overriding the defaults (docs/tutorial.md)")


def _run_render(args) -> int:
    if args.explain == "-" and args.scenes == "-":
        raise UsageError("only one input can be read from standard input ('-')")
    not_an_input(args.output, scenes=args.scenes, specification=args.explain, palette=args.palette)
    # an inventory (objects without positions) can be drawn, not judged: --explain reads scenes as check does
    scenes = load_corpus(args.scenes, require_positions=args.explain is not None)
    formula = load_spec(args.explain) if args.explain else None
    if formula is not None:
        warn_vacuous(formula, scenes)
    unplaced = sum(1 for s in scenes for o in s.objects if not o.placed)
    if unplaced:
        print(f"parcc: note: {unplaced} object{'s' if unplaced != 1 else ''} without a position "
              f"{'are' if unplaced != 1 else 'is'} not drawn (an inventory's objects wait to be placed)",
              file=sys.stderr)
    palette = load_palette(args.palette) if args.palette else None
    opts = dict(ids=args.ids, legend=args.legend, explain=formula, columns=args.columns, size=args.size,
                palette=palette)
    if args.output == "-":
        sys.stdout.write(scenes_svg(scenes, **opts))
        return 0
    if Path(args.output).suffix.lower() not in (".svg", ".png"):
        raise UsageError(f"cannot tell the picture format of {args.output!r}: use a name ending in .svg or .png")
    try:
        render(scenes, args.output, **opts)
    except OSError as e:
        raise UsageError(f"cannot write {args.output!r}: {e.strerror}") from None
    return 0


# ------------------------------------------------------------------------------
# import


def _add_import(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", help="annotation file or folder ('-' for stdin with coco and csv)")
    p.add_argument("--from", dest="fmt", required=True, choices=FORMATS_IN, help="annotation format")
    p.add_argument("-o", "--output", default="-", help="scenes file to write (default: stdout)")
    p.add_argument("--classes", metavar="NAMES", help="yolo: class names, one per line (line k names class k)")
    p.add_argument("--image-size", metavar="WxH",
                   help="yolo: the image size; coco/voc: the size of images that lack one")
    p.add_argument("--space", metavar="XMIN,YMIN,XMAX,YMAX",
                   help="csv: the space of every scene (default: the objects' bounding box)")
    p.add_argument("--fixed", action="append", metavar="CLASS[,CLASS]",
                   help="mark the objects of these classes as fixed (walls, trays)")
    p.add_argument("--rename", action="append", metavar="OLD=NEW",
                   help="rename a class; renaming two classes to one name merges them")
    p.add_argument("--only", action="append", metavar="CLASS[,CLASS]",
                   help="keep only the objects of these classes (names after renaming)")
    add_tolerance_arguments(p, "scene units (pixels for images; default: what covers the format's rounding)")


def _run_import(args) -> int:
    if args.classes and args.fmt != "yolo":
        raise UsageError("--classes is for --from yolo (use --only to keep some classes)")
    if args.space and args.fmt != "csv":
        raise UsageError("--space is for --from csv (image formats take the space from the image)")
    if args.image_size and args.fmt == "csv":
        raise UsageError("--image-size is for image annotations, not --from csv (use --space)")
    if args.input == "-" and args.fmt in ("yolo", "voc", "parquet"):
        raise UsageError(f"--from {args.fmt} reads files or a folder, not standard input")
    if args.fmt == "parquet" and (args.image_size or args.fixed or args.rename or args.only
                                  or args.tolerance is not None or args.normalize):
        raise UsageError("--from parquet reads scenes as they are (docs/scale.md): --image-size, --fixed, "
                         "--rename, --only, --tolerance and --normalize are for annotations")
    opts = ImportOptions(
        fixed=parse_class_list(args.fixed),
        rename=parse_rename(args.rename),
        only=parse_class_list(args.only) if args.only else None,
        tolerance=args.tolerance if isinstance(args.tolerance, float) else None,
    )
    size = parse_image_size(args.image_size)

    def load(opts: ImportOptions):
        if args.fmt == "coco":
            return load_coco(args.input, opts, image_size=size)
        if args.fmt == "yolo":
            return load_yolo(args.input, opts, classes=args.classes, image_size_=size)
        if args.fmt == "voc":
            return load_voc(args.input, opts, image_size=size)
        if args.fmt == "parquet":
            return load_corpus(args.input)
        return load_csv(args.input, opts, space=parse_space(args.space))
    not_an_input(args.output, annotations=args.input, class_names=args.classes)
    scenes = load(opts)
    _named_classes_exist(opts, scenes, lambda: load(replace(opts, only=None)))
    # A number is already in opts (set while reading); 'auto' and --normalize act on what was read.
    scenes, est = prepare_scenes(scenes, tolerance="auto" if args.tolerance == "auto" else None,
                                 normalize=args.normalize)
    if est is not None:
        print(f"parcc: {est.describe()}", file=sys.stderr)
    _write_scenes(scenes, args.output, dump_scenes)
    if args.output != "-":
        n = sum(len(s.objects) for s in scenes)
        classes = sorted({o.cls for s in scenes for o in s.objects})
        print(f"parcc: wrote {len(scenes)} scene{'s' if len(scenes) != 1 else ''}, {n} objects, "
              f"classes {', '.join(classes) or '(none)'} to {args.output}", file=sys.stderr)
    return 0


def _named_classes_exist(opts: ImportOptions, scenes, unfiltered) -> None:
    """Refuse a class named in --only or --fixed that no object read has: a misspelt name would otherwise
    drop every object (--only) or leave the fixed ones movable (--fixed), and say nothing.  ``unfiltered``:
    the scenes read without --only (read again only to name the classes there are)."""
    have = {o.cls for s in scenes for o in s.objects}
    for option, named in (("--only", opts.only or frozenset()), ("--fixed", opts.fixed)):
        missing = sorted(named - have)
        if missing:
            every = {o.cls for s in unfiltered() for o in s.objects}
            raise UsageError(f"{option}: no object read has the class{'es' if len(missing) > 1 else ''} "
                             f"{', '.join(map(repr, missing))} (names after --rename; the classes read are "
                             f"{', '.join(sorted(every)) or '(none)'})")


def _write_scenes(scenes, output: str, dump) -> None:
    if output == "-":
        dump(scenes, sys.stdout)
        return
    try:
        dump(scenes, output)
    except OSError as e:
        raise UsageError(f"cannot write {output!r}: {e.strerror}") from None


# ------------------------------------------------------------------------------
# export


def _add_export(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenes", help="scenes file, '-' for stdin")
    p.add_argument("--to", dest="fmt", required=True, choices=FORMATS_OUT, help="annotation format")
    p.add_argument("-o", "--output", default="-",
                   help="coco/csv: file to write (default stdout); yolo: folder to write; parquet: file to write, "
                        "or with --shard-size a folder of shards")
    p.add_argument("--shard-size", type=_positive_int, metavar="N",
                   help="parquet: write a folder of shards of N scenes each (part-00000.parquet, ...)")


def _run_export(args) -> int:
    if args.shard_size is not None and args.fmt != "parquet":
        raise UsageError("--shard-size is for --to parquet")
    not_an_input(args.output, scenes=args.scenes)
    scenes = load_corpus(args.scenes)
    if args.fmt == "parquet":
        if args.output == "-":
            raise UsageError("--to parquet writes a file (or with --shard-size a folder): give one with -o")
        try:
            files = write_parquet(scenes, args.output, shard_size=args.shard_size)
        except OSError as e:
            raise UsageError(f"cannot write {args.output!r}: {e.strerror}") from None
        print(f"parcc: wrote {len(scenes)} scene{'s' if len(scenes) != 1 else ''} to {len(files)} Parquet "
              f"file{'s' if len(files) != 1 else ''} at {args.output}", file=sys.stderr)
        return 0
    if args.fmt == "yolo":
        if args.output == "-":
            raise UsageError("--to yolo writes a folder: give one with -o")
        try:
            w, h = export_yolo(scenes, args.output)
        except OSError as e:
            raise UsageError(f"cannot write {args.output!r}: {e.strerror}") from None
        print(f"parcc: wrote {len(scenes)} label file{'s' if len(scenes) != 1 else ''} and classes.txt to "
              f"{args.output}; import them with {_yolo_options(scenes, Path(args.output) / 'classes.txt', w, h)}",
              file=sys.stderr)
        return 0
    text = json.dumps(scenes_to_coco(scenes), indent=1) + "\n" if args.fmt == "coco" else scenes_to_csv(scenes)
    if args.output == "-":
        sys.stdout.write(text)
    else:
        try:
            Path(args.output).write_text(text, encoding="utf-8")
        except OSError as e:
            raise UsageError(f"cannot write {args.output!r}: {e.strerror}") from None
    return 0


def _yolo_options(scenes, classes: Path, w: float, h: float) -> str:
    """The options of ``parcc import --from yolo`` that read the exported scenes back as they were: YOLO labels
    carry neither which objects are fixed nor the scenes' tolerance."""
    parts = [f"--classes {classes}", f"--image-size {w:g}x{h:g}"]
    fixed = sorted({o.cls for s in scenes for o in s.objects if o.fixed})
    if fixed:
        parts.append(f"--fixed {','.join(fixed)}")
    tolerances = sorted({s.tolerance for s in scenes})
    parts.append(f"--tolerance {tolerances[-1]!r}")
    note = "" if len(tolerances) == 1 else " (the scenes' tolerances differ: this is the largest)"
    return " ".join(parts) + note


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """``parcc render``, ``parcc import`` and ``parcc export``."""
    add_command(sub, "render", "draw scenes as SVG or PNG", _add_render, _run_render)
    add_command(sub, "import", "scenes from COCO, YOLO, Pascal VOC or CSV annotations, or Parquet", _add_import,
                _run_import)
    add_command(sub, "export", "scenes to COCO, CSV or YOLO annotations, or Parquet", _add_export, _run_export)
