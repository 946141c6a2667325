#!/bin/sh
# Makes the figures of docs/tutorial.md with the parcc command itself.
# Run from the repository root: sh docs/img/make_figures.sh
set -eu
PARCC=${PARCC:-parcc}
IMG=docs/img
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

# 1. Detector output (COCO) -> scenes; the shelves are fixed; 4 px tolerance for 2 px noise per edge.
$PARCC import --from coco examples/coco/shelves.json --fixed shelf --tolerance 4 -o "$WORK/shelves.json"
$PARCC render "$WORK/shelves.json" -o $IMG/shelves.svg --ids --columns 3

# 2. Inferred specification (the paper's method, 100 random scenes, seed 0).
$PARCC infer "$WORK/shelves.json" --format json \
  | python -c 'import json, sys; print(json.load(sys.stdin)["spec"])' > "$WORK/shelves.spec"

# 3. A shelf stocked against the rules, with the violations drawn.
$PARCC import --from coco examples/coco/messy.json --fixed shelf --tolerance 4 -o "$WORK/messy.json"
$PARCC render "$WORK/messy.json" -o $IMG/messy.svg --explain "$WORK/shelves.spec" --ids --size 360

# 4. Three planned arrangements of a new inventory, as SVG and PNG.
$PARCC plan "$WORK/shelves.spec" --objects examples/coco/inventory.json --count 3 -o "$WORK/planned.json"
$PARCC render "$WORK/planned.json" -o $IMG/planned.svg --ids
$PARCC render "$WORK/planned.json" -o $IMG/planned.png
