"""Scenes as Parquet: one row per object, read and validated one shard at a time (SPEC.md §8).

A corpus is a ``.parquet`` file or a folder of them (shards, read in name
order).  The columns:

=====================  ========  ===================================================
column                 type      meaning
=====================  ========  ===================================================
``scene``              integer   the scene's number; a scene's rows are consecutive,
                                 in one shard, and no number is used twice
``id``                 string    optional column; null or absent: ``o<index>``
``class``              string    the object's class
``x y width height``   number    the centre and the extent, as in JSON
``fixed``              bool      optional column; null or absent: false
``space_xmin`` …       number    the scene's space (``space_xmin``, ``space_ymin``,
                                 ``space_xmax``, ``space_ymax``), on each of its rows
``tolerance``          number    optional column; null or absent: 1e-9
=====================  ========  ===================================================

A scene without objects is one row whose ``class``, ``id``, ``x``, ``y``,
``width`` and ``height`` are null.  ``meta`` (free data in JSON) has no
column and is not written.  Every row is validated as SPEC.md §1 says, with
the shard, the scene number, the object and the field named; a shard is read
whole, so memory is bounded by the shard, never by the corpus.

pyarrow is the ``[scale]`` extra; without it reading or writing Parquet is a
:class:`~parcc.errors.MissingDependency`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast, overload

import numpy as np

from .. import limits
from ..errors import MissingDependency, SceneError, UsageError
from ..geometry import Boxes
from ..logic.vector import ClassBlock, SceneBatch
from ..scene import DEFAULT_TOLERANCE, Box, Scene, Space
from .common import fresh_folder

__all__ = [
    "Shard", "read_shard", "iter_shards", "write_parquet", "shard_paths", "is_parquet", "pyarrow_module", "COLUMNS",
    "SPACE_COLUMNS",
]

SPACE_COLUMNS = ("space_xmin", "space_ymin", "space_xmax", "space_ymax")
COLUMNS = ("scene", "id", "class", "x", "y", "width", "height", "fixed", *SPACE_COLUMNS, "tolerance")
_REQUIRED = ("scene", "class", "x", "y", "width", "height", *SPACE_COLUMNS)
_NUMBERS = ("x", "y", "width", "height", *SPACE_COLUMNS, "tolerance")


def pyarrow_module() -> Any:
    try:
        # pyarrow is the [scale] extra and slow to import: only Parquet needs it.
        import pyarrow
        import pyarrow.compute  # (the same)
        import pyarrow.parquet  # (the same)
    except ImportError:
        raise MissingDependency("pyarrow", "scale", "reading and writing Parquet") from None
    return pyarrow


def is_parquet(path: str | Path) -> bool:
    """Does ``path`` name a Parquet corpus (a ``.parquet`` file, or a folder)?"""
    if str(path) == "-" or hasattr(path, "read"):
        return False
    p = Path(path)
    return p.suffix.lower() == ".parquet" or p.is_dir()


def shard_paths(path: str | Path) -> list[str]:
    """The shards of a corpus: the file itself, or a folder's ``*.parquet`` files in name order."""
    p = Path(path)
    if p.is_dir():
        shards = sorted(str(q) for q in p.iterdir() if q.suffix.lower() == ".parquet" and q.is_file())
        if not shards:
            raise SceneError("a folder of scenes must hold .parquet files, and this one has none", filename=str(path))
        return shards
    if not p.exists():
        raise SceneError("no such file", filename=str(path))
    return [str(p)]


# ------------------------------------------------------------------------------
# A shard in memory: columns, validated


class _ShardScenes(Sequence[Scene]):
    """A shard's scenes as :class:`Scene` objects, each made when first asked for.

    Checking evaluates a shard on its columns; only the scenes that break a
    clause are made into objects, to name the objects in the explanation.
    """

    def __init__(self, shard: "Shard") -> None:
        self.shard = shard
        self._made: dict[int, Scene] = {}

    def __len__(self) -> int:
        return len(self.shard)

    @overload
    def __getitem__(self, i: int) -> Scene: ...

    @overload
    def __getitem__(self, i: slice) -> Sequence[Scene]: ...

    def __getitem__(self, i: int | slice) -> Scene | Sequence[Scene]:
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        i = int(i)
        s = self._made.get(i)
        if s is None:
            s = self._made[i] = self.shard.scene(i)
        return s


@dataclass(eq=False)
class Shard:
    """The validated rows of one Parquet file: ``S`` scenes, ``n`` objects in scene order."""

    path: str
    numbers: np.ndarray        # (S,) int64: each scene's number
    start: np.ndarray          # (S+1,) int64: scene s is rows start[s]:start[s+1]
    classes: list[str]         # class names; codes index them
    codes: np.ndarray          # (n,) the class of each object
    id_names: list[str]        # id strings; id_codes index them
    id_codes: np.ndarray       # (n,)
    x: np.ndarray
    y: np.ndarray
    width: np.ndarray
    height: np.ndarray
    fixed: np.ndarray          # (n,) bool
    space: np.ndarray          # (S, 4): xmin, ymin, xmax, ymax
    tolerance: np.ndarray      # (S,)
    _scenes: list[Scene] | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return int(self.numbers.size)

    @property
    def n_objects(self) -> int:
        return int(self.codes.size)

    def scene(self, s: int) -> Scene:
        """Scene ``s`` (its position in the shard) as a :class:`Scene`."""
        a, b = int(self.start[s]), int(self.start[s + 1])
        sp = self.space[s].tolist()
        cls, ids = self.classes, self.id_names
        objs = tuple(
            Box(ids[i], cls[c], x, y, w, h, f)
            for i, c, x, y, w, h, f in zip(
                self.id_codes[a:b].tolist(), self.codes[a:b].tolist(), self.x[a:b].tolist(), self.y[a:b].tolist(),
                self.width[a:b].tolist(), self.height[a:b].tolist(), self.fixed[a:b].tolist(), strict=True)
        )
        return Scene(Space(*sp), objs, float(self.tolerance[s]))

    def scenes(self) -> list[Scene]:
        """Every scene of the shard as :class:`Scene` objects, in order."""
        if self._scenes is None:
            self._scenes = [self.scene(s) for s in range(len(self))]
        return self._scenes

    def class_counts(self) -> np.ndarray:
        """(S, len(classes)) int: objects of each class in each scene."""
        pos = np.repeat(np.arange(len(self)), np.diff(self.start))
        out = np.zeros((len(self), len(self.classes)), dtype=np.int64)
        np.add.at(out, (pos, self.codes), 1)
        return out

    def batch(self) -> SceneBatch:
        """The shard as a :class:`SceneBatch`, laid out from the columns without making scene objects.

        The layout is the one ``SceneBatch(self.scenes())`` makes: per class,
        ``(S, m)`` blocks of the objects in scene order, edges computed as
        :class:`Box` computes them.  Its ``scenes`` are made on demand.
        """
        S = len(self)
        pos = np.repeat(np.arange(S), np.diff(self.start))
        index_in_scene = np.arange(self.n_objects) - self.start[pos]
        batch = SceneBatch.__new__(SceneBatch)
        # Only the scenes that an explanation names are ever made (see _ShardScenes).
        batch.scenes = cast(list[Scene], _ShardScenes(self))
        batch.tolerance = self.tolerance.astype(float)
        batch.blocks = {}
        batch._cache = {}
        order = np.argsort(self.codes, kind="stable")
        bounds = np.searchsorted(self.codes[order], np.arange(len(self.classes) + 1))
        for c, name in enumerate(self.classes):
            rows = order[bounds[c]:bounds[c + 1]]
            if rows.size == 0:
                continue
            sp = pos[rows]
            k = np.arange(rows.size) - np.searchsorted(sp, sp, side="left")
            m = int(k.max()) + 1
            index = np.full((S, m), -1, dtype=np.int64)
            index[sp, k] = index_in_scene[rows]
            edges = np.zeros((4, S, m), dtype=float)
            hw, hh = self.width[rows] / 2, self.height[rows] / 2
            edges[0][sp, k] = self.x[rows] - hw
            edges[1][sp, k] = self.y[rows] - hh
            edges[2][sp, k] = self.x[rows] + hw
            edges[3][sp, k] = self.y[rows] + hh
            batch.blocks[name] = ClassBlock(Boxes(*edges), index >= 0, index)
        return batch

    def take(self, positions: Sequence[int]) -> list[Scene]:
        """The scenes at these positions of the shard."""
        return [self.scene(int(s)) for s in positions]


def _show(v: Any) -> str:
    if isinstance(v, float) and v.is_integer() and math.isfinite(v):
        v = int(v)
    return json.dumps(v, allow_nan=True)


def _column_error(path: str, name: str, msg: str) -> SceneError:
    return SceneError(msg, filename=path, field=name)


def read_shard(path: str | Path, *, require_positions: bool = True) -> Shard:
    """Read and validate one Parquet file of scenes (SPEC.md §1 for every row)."""
    pa = pyarrow_module()
    pq, pc = pa.parquet, pa.compute
    name = str(path)
    try:
        schema = pq.read_schema(name)
    except FileNotFoundError:
        raise SceneError("no such file", filename=name) from None
    except (OSError, pa.ArrowException) as e:
        raise SceneError(f"not a readable Parquet file ({str(e).splitlines()[0][:120]})", filename=name) from None
    names = list(schema.names)
    for col in names:
        if col not in COLUMNS:
            raise _column_error(name, col, f"unknown column (expected some of {list(COLUMNS)})")
    for col in _REQUIRED:
        if col not in names:
            raise _column_error(name, col, "missing column")
    for col in names:
        t = schema.field(col).type
        if col == "scene" and not pa.types.is_integer(t):
            raise _column_error(name, col, f"must be whole numbers, got a column of {t}")
        if col in _NUMBERS and not (pa.types.is_integer(t) or pa.types.is_floating(t) or pa.types.is_null(t)):
            raise _column_error(name, col, f"must be numbers, got a column of {t}")
        if col in ("id", "class") and not (pa.types.is_string(t) or pa.types.is_large_string(t)
                                           or pa.types.is_dictionary(t) or pa.types.is_null(t)):
            raise _column_error(name, col, f"must be strings, got a column of {t}")
        if col == "fixed" and not (pa.types.is_boolean(t) or pa.types.is_null(t)):
            raise _column_error(name, col, f"must be true or false, got a column of {t}")
    try:
        table = pq.read_table(name, read_dictionary=[c for c in ("id", "class") if c in names])
    except (OSError, pa.ArrowException) as e:
        raise SceneError(f"not a readable Parquet file ({str(e).splitlines()[0][:120]})", filename=name) from None
    n = table.num_rows

    def nulls(col: str) -> np.ndarray:
        if col not in names:
            return np.ones(n, dtype=bool)
        return np.asarray(pc.is_null(table[col]).to_numpy(zero_copy_only=False), dtype=bool)

    def numbers(col: str, default: float = 0.0) -> np.ndarray:
        if col not in names or pa.types.is_null(table.schema.field(col).type):
            return np.full(n, default)
        arr = pc.fill_null(table[col], 0).cast(pa.float64(), safe=False)
        return np.asarray(arr.to_numpy(zero_copy_only=False), dtype=float)

    def codes(col: str) -> tuple[np.ndarray, list[str]]:
        if col not in names or pa.types.is_null(table.schema.field(col).type):
            return np.full(n, -1, dtype=np.int64), []
        arr = table[col]
        if not pa.types.is_dictionary(arr.type):
            arr = pc.dictionary_encode(arr)
        arr = arr.combine_chunks() if hasattr(arr, "combine_chunks") else arr
        idx = pc.fill_null(arr.indices, -1).to_numpy(zero_copy_only=False).astype(np.int64)
        return idx, [str(v) for v in arr.dictionary.to_pylist()]

    # -- scenes: consecutive runs of one number --------------------------------
    if "scene" in names and table["scene"].null_count:
        row = int(np.flatnonzero(nulls("scene"))[0])
        raise SceneError(f"row {row} has no scene number", filename=name, field="scene")
    sc = np.asarray(table["scene"].to_numpy(), dtype=np.int64) if n else np.zeros(0, np.int64)
    if n:
        brk = np.flatnonzero(sc[1:] != sc[:-1]) + 1
        first = np.concatenate([[0], brk]).astype(np.int64)
    else:
        first = np.zeros(0, dtype=np.int64)
    numbers_ = sc[first]
    S = int(numbers_.size)
    if np.unique(numbers_).size != S:
        seen: set[int] = set()
        for r, v in zip(first.tolist(), numbers_.tolist(), strict=True):
            if v in seen:
                raise SceneError(f"the rows of this scene are not consecutive (again at row {r})", filename=name,
                                 scene=int(v))
            seen.add(v)
    limits.check_scene_count(S, name)
    counts = np.diff(np.concatenate([first, [n]]))
    pos = np.repeat(np.arange(S), counts)
    index_in_scene = np.arange(n) - first[pos] if n else np.zeros(0, np.int64)

    # -- columns --------------------------------------------------------------
    id_codes, id_names = codes("id")
    cls_codes, classes = codes("class")
    id_null = id_codes < 0
    cls_null = cls_codes < 0
    fixed = np.zeros(n, dtype=bool)
    if "fixed" in names and not pa.types.is_null(table.schema.field("fixed").type):
        fixed = np.asarray(pc.fill_null(table["fixed"], False).to_numpy(zero_copy_only=False), dtype=bool)
    vals = {c: numbers(c) for c in ("x", "y", "width", "height", *SPACE_COLUMNS)}
    null = {c: nulls(c) for c in ("x", "y", "width", "height", *SPACE_COLUMNS)}
    tol_null = nulls("tolerance")
    tol = np.where(tol_null, DEFAULT_TOLERANCE, numbers("tolerance", DEFAULT_TOLERANCE))
    marker = cls_null & id_null & null["x"] & null["y"] & null["width"] & null["height"]
    marker &= counts[pos] == 1
    obj = ~marker

    # -- per-row problems, in the order JSON validation meets them ------------
    problems: list[tuple[np.ndarray, str, Any]] = []
    bad_id = np.zeros(n, dtype=bool)
    empty_ids = [i for i, v in enumerate(id_names) if v == ""]
    if empty_ids:
        bad_id = np.isin(id_codes, empty_ids)
    problems.append((bad_id, "id", lambda r: 'must be a non-empty string, got ""'))
    problems.append((obj & cls_null, "class", lambda r: "missing field"))
    blank = [i for i, v in enumerate(classes) if not v.strip()]
    problems.append((np.isin(cls_codes, blank) if blank else np.zeros(n, bool), "class",
                     lambda r: "must not be empty"))
    for c in ("x", "y", "width", "height"):
        miss = obj & null[c]
        if c in ("x", "y") and not require_positions:
            miss &= fixed
        problems.append((miss, c, lambda r: "missing field"))
        problems.append((obj & ~null[c] & ~np.isfinite(vals[c]), c,
                         lambda r, c=c: f"must be a finite number, got {_show(float(vals[c][r]))}"))
    for c in ("width", "height"):
        problems.append((obj & ~null[c] & (vals[c] <= 0), c,
                         lambda r, c=c: f"must be positive, got {_show(float(vals[c][r]))}"))
    # Duplicate ids: an explicit id, or the default o<index> of a row without one.
    key_names = list(id_names)
    ids = id_codes.copy()
    if id_null.any():
        extra = {v: i for i, v in enumerate(key_names)}
        for r in np.flatnonzero(id_null & obj):
            d = f"o{index_in_scene[r]}"
            if d not in extra:
                extra[d] = len(key_names)
                key_names.append(d)
            ids[r] = extra[d]
    dup = np.zeros(n, dtype=bool)
    first_of: dict[int, int] = {}
    if n:
        key = pos.astype(np.int64) * (len(key_names) + 1) + ids
        _, inv, cnt = np.unique(key, return_inverse=True, return_counts=True)
        dup_rows = np.flatnonzero(obj & (cnt[inv] > 1))
        if dup_rows.size:
            # The later row of a pair is the duplicate, as in JSON.
            seen_key: dict[int, int] = {}
            for r in dup_rows:
                k = int(key[r])
                if k in seen_key:
                    dup[r] = True
                    first_of.setdefault(int(r), seen_key[k])
                else:
                    seen_key[k] = int(index_in_scene[r])
    problems.append((dup, "id", lambda r: f"duplicate id (also object #{first_of[r]})"))
    # Scene-level problems, named at the scene's rows (space and tolerance are on every row).
    for c in SPACE_COLUMNS:
        label = "space." + c[len("space_"):]
        problems.append((null[c], label, lambda r: "missing field"))
        problems.append((~null[c] & ~np.isfinite(vals[c]), label,
                         lambda r, c=c: f"must be a finite number, got {_show(float(vals[c][r]))}"))
    problems.append((~tol_null & ~np.isfinite(tol), "tolerance",
                     lambda r: f"must be a finite number, got {_show(float(tol[r]))}"))
    problems.append((~tol_null & (tol < 0), "tolerance", lambda r: f"must not be negative, got {_show(float(tol[r]))}"))
    sx0, sy0, sx1, sy1 = (vals[c] for c in SPACE_COLUMNS)
    problems.append(((sx0 >= sx1) & np.isfinite(sx0) & np.isfinite(sx1), "space",
                     lambda r: f"xmin must be less than xmax, got {float(sx0[r])} and {float(sx1[r])}"))
    problems.append(((sy0 >= sy1) & np.isfinite(sy0) & np.isfinite(sy1), "space",
                     lambda r: f"ymin must be less than ymax, got {float(sy0[r])} and {float(sy1[r])}"))
    scene_cols = {**{c: vals[c] for c in SPACE_COLUMNS}, "tolerance": tol}
    if n:
        for c, v in scene_cols.items():
            differs = v != v[first[pos]]
            label = c if c == "tolerance" else "space." + c[len("space_"):]
            problems.append((differs & np.isfinite(v), label,
                             lambda r: "differs between the rows of one scene (give the scene's value on each row)"))
    best: tuple[int, int] | None = None
    for order, (mask, _, _) in enumerate(problems):
        if mask.any():
            r = int(np.argmax(mask))
            if best is None or (r, order) < best:
                best = (r, order)
    if best is not None:
        r, order = best
        _, fld, msg = problems[order]
        scene_level = fld.startswith("space") or fld == "tolerance"
        who: str | int | None = None
        if not scene_level:
            who = id_names[id_codes[r]] if not id_null[r] and id_names[id_codes[r]] != "" else int(index_in_scene[r])
        raise SceneError(msg(r), filename=name, scene=int(sc[r]), obj=who, field=fld)

    # -- the shard, without the empty-scene markers ----------------------------
    keep = np.flatnonzero(obj)
    per_scene = np.bincount(pos[keep], minlength=S) if S else np.zeros(0, np.int64)
    if S and per_scene.max(initial=0) > limits.limit("objects"):
        s = int(np.argmax(per_scene))
        limits.check_object_count(int(per_scene[s]), name, int(numbers_[s]))
    start = np.concatenate([[0], np.cumsum(per_scene)]).astype(np.int64)
    space = np.stack([vals[c][first] for c in SPACE_COLUMNS], axis=1) if S else np.zeros((0, 4))
    return Shard(
        path=name, numbers=numbers_, start=start, classes=classes, codes=cls_codes[keep],
        id_names=key_names, id_codes=ids[keep], x=np.where(null["x"], math.nan, vals["x"])[keep],
        y=np.where(null["y"], math.nan, vals["y"])[keep], width=vals["width"][keep], height=vals["height"][keep],
        fixed=fixed[keep], space=space, tolerance=tol[first] if S else np.zeros(0),
    )


def iter_shards(path: str | Path, *, require_positions: bool = True) -> Iterator[Shard]:
    """The validated shards of a corpus, one at a time."""
    for p in shard_paths(path):
        yield read_shard(p, require_positions=require_positions)


# ------------------------------------------------------------------------------
# Writing


def _table(scenes: Sequence[Scene], numbers: Sequence[int]) -> Any:
    pa = pyarrow_module()
    cols: dict[str, list[Any]] = {c: [] for c in COLUMNS}
    for num, s in zip(numbers, scenes, strict=True):
        sp = (s.space.xmin, s.space.ymin, s.space.xmax, s.space.ymax)
        rows: Sequence[Box | None] = s.objects or (None,)
        for o in rows:
            cols["scene"].append(num)
            cols["id"].append(None if o is None else o.id)
            cols["class"].append(None if o is None else o.cls)
            for c in ("x", "y", "width", "height"):
                v = None if o is None else getattr(o, c)
                cols[c].append(None if v is None or math.isnan(v) else v)
            cols["fixed"].append(False if o is None else o.fixed)
            for c, v in zip(SPACE_COLUMNS, sp, strict=True):
                cols[c].append(v)
            cols["tolerance"].append(s.tolerance)
    types = {"scene": pa.int64(), "id": pa.string(), "class": pa.string(), "fixed": pa.bool_()}
    return pa.table({c: pa.array(v, type=types.get(c, pa.float64())) for c, v in cols.items()})


def write_parquet(scenes: Sequence[Scene], path: str | Path, *, shard_size: int | None = None) -> list[str]:
    """Write scenes as Parquet: one file, or with ``shard_size`` a folder of shards of that many scenes.

    Scene numbers are the scenes' positions (0, 1, …).  Returns the files written.
    """
    pa = pyarrow_module()
    out = Path(path)
    numbers = list(range(len(scenes)))
    if shard_size is None:
        pa.parquet.write_table(_table(scenes, numbers), str(out))
        return [str(out)]
    if shard_size < 1:
        raise UsageError(f"the shard size must be at least 1 scene, got {shard_size}")
    out = fresh_folder(out, "*.parquet", "Parquet files")
    written = []
    for k, a in enumerate(range(0, max(len(scenes), 1), shard_size)):
        p = out / f"part-{k:05d}.parquet"
        pa.parquet.write_table(_table(scenes[a:a + shard_size], numbers[a:a + shard_size]), str(p))
        written.append(str(p))
    return written
