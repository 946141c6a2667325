"""Reading scenes from any corpus: a JSON scenes file, a Parquet file, or a folder of Parquet shards.

Every command that reads scenes reads them through :func:`load_corpus`, so
``parcc check SPEC scenes.parquet`` and ``parcc check SPEC shards/`` work as
``parcc check SPEC scenes.json`` does.  These load the whole corpus into
memory, shard by shard (each validated as it is read); the ``--engine dask``
paths (:mod:`parcc.scale`) never do.
"""

from __future__ import annotations

from pathlib import Path
from typing import IO

from ..errors import SceneError
from ..scene import Scene, load_scenes
from .parquet import is_parquet, iter_shards

__all__ = ["load_corpus", "read_corpus"]


def read_corpus(path: str | Path | IO[str], *, require_positions: bool = True) -> tuple[list[Scene], list[int]]:
    """The scenes of a corpus and their numbers (a JSON file's scenes are numbered by position)."""
    if isinstance(path, (str, Path)) and is_parquet(path):
        scenes: list[Scene] = []
        numbers: list[int] = []
        where: dict[int, str] = {}
        for shard in iter_shards(path, require_positions=require_positions):
            for num in shard.numbers.tolist():
                other = where.setdefault(num, shard.path)
                if other != shard.path:
                    raise SceneError(f"this scene number is also used in {other}", filename=shard.path, scene=num)
            scenes.extend(shard.scenes())
            numbers.extend(shard.numbers.tolist())
        return scenes, numbers
    scenes = load_scenes(path, require_positions=require_positions)
    return scenes, list(range(len(scenes)))


def load_corpus(path: str | Path | IO[str], *, require_positions: bool = True) -> list[Scene]:
    """The scenes of a JSON file, a Parquet file or a folder of Parquet shards (``-`` reads JSON from stdin)."""
    return read_corpus(path, require_positions=require_positions)[0]
