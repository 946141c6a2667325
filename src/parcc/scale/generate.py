"""Generated corpora of box-packing scenes, written straight to Parquet shards (tests, benchmarks, examples).

Every scene is the box of the paper's packing study: a 24 × 24 table, four
fixed walls (``WallS``, ``WallN``, ``WallW``, ``WallE``) and movable 2 × 2
objects of four classes on a half grid inside the box, so that contacts
occur.  In a share ``stray`` of the scenes one object lies east of the box,
breaking :data:`SPEC`'s containment clauses.  Columns are made with NumPy, so
a million scenes take seconds, not a Python loop per object.

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> files = generate_corpus(d / "c", scenes=10, objects=8, shard_size=4)
>>> len(files)
3
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import UsageError
from ..io.parquet import pyarrow_module

__all__ = ["generate_corpus", "SPEC", "MOVABLE", "WALLS"]

MOVABLE = ("Apple", "Orange", "Can", "Pear")
#: (id, class, x, y, width, height) of the fixed walls.
WALLS = (
    ("wallS", "WallS", 10.0, 3.5, 14.0, 1.0),
    ("wallN", "WallN", 10.0, 16.5, 14.0, 1.0),
    ("wallW", "WallW", 3.5, 10.0, 1.0, 12.0),
    ("wallE", "WallE", 16.5, 10.0, 1.0, 12.0),
)

#: A specification that the scenes without a stray object satisfy (18 clauses: containment in the box, and
#: two that read per object).
SPEC = "\n".join(
    [f"DR_N({c}, WallS)\nDR_S({c}, WallN)\nDR_E({c}, WallW)\nDR_W({c}, WallE)" for c in MOVABLE]
    + ["EC_N(Orange, Orange) | EC_S(Orange, Orange) | DR_N(Orange, WallS)",
       "!EC_W(Pear, WallW) | DR_E(Pear, WallW)"]
) + "\n"


def _shard(pa: Any, first: int, n: int, objects: int, rng: np.random.Generator, stray: float) -> Any:
    m = objects - len(WALLS)
    classes = [w[1] for w in WALLS] + list(MOVABLE)
    ids = [w[0] for w in WALLS] + [f"o{i}" for i in range(m)]
    # Movable centres on a half grid inside the box (5 .. 15), 2 x 2 boxes.
    cls = np.concatenate([np.tile(np.arange(len(WALLS)), (n, 1)), len(WALLS) + rng.integers(0, len(MOVABLE), (n, m))],
                         axis=1)
    x = np.concatenate([np.tile([w[2] for w in WALLS], (n, 1)), rng.integers(10, 31, (n, m)) / 2], axis=1)
    y = np.concatenate([np.tile([w[3] for w in WALLS], (n, 1)), rng.integers(10, 31, (n, m)) / 2], axis=1)
    w = np.concatenate([np.tile([w[4] for w in WALLS], (n, 1)), np.full((n, m), 2.0)], axis=1)
    h = np.concatenate([np.tile([w[5] for w in WALLS], (n, 1)), np.full((n, m), 2.0)], axis=1)
    if m:
        out = np.flatnonzero(rng.random(n) < stray)
        x[out, len(WALLS)] = 20.0
    fixed = np.zeros((n, objects), dtype=bool)
    fixed[:, : len(WALLS)] = True
    ones = np.ones(n * objects)
    return pa.table({
        "scene": pa.array(np.repeat(np.arange(first, first + n, dtype=np.int64), objects)),
        "id": pa.DictionaryArray.from_arrays(np.tile(np.arange(objects, dtype=np.int32), n), pa.array(ids)),
        "class": pa.DictionaryArray.from_arrays(cls.ravel().astype(np.int32), pa.array(classes)),
        "x": x.ravel(), "y": y.ravel(), "width": w.ravel(), "height": h.ravel(), "fixed": fixed.ravel(),
        "space_xmin": 0 * ones, "space_ymin": 0 * ones, "space_xmax": 24 * ones, "space_ymax": 24 * ones,
    })


def generate_corpus(path: str | Path, *, scenes: int, objects: int = 40, shard_size: int = 10_000, seed: int = 0,
                    stray: float = 0.1) -> list[str]:
    """Write ``scenes`` generated scenes of ``objects`` objects each as a folder of shards; the files written."""
    if objects < len(WALLS):
        raise UsageError(f"a generated scene has the {len(WALLS)} walls, so at least {len(WALLS)} objects")
    pa = pyarrow_module()
    out = Path(path)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    files = []
    for k, first in enumerate(range(0, scenes, shard_size)):
        n = min(shard_size, scenes - first)
        f = out / f"part-{k:05d}.parquet"
        pa.parquet.write_table(_shard(pa, first, n, objects, rng, stray), str(f))
        files.append(str(f))
    return files
