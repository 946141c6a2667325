"""Large corpora on Dask: checking and the paper's counting inference, shard by shard.

Optional: needs the ``[scale]`` extra (dask[distributed], pyarrow), imported
only when a function here runs.  See docs/scale.md.
"""

from .check import CorpusCheck, check_corpus, summarise, write_verdicts
from .engine import WorkerLost, dask_client, map_shards

__all__ = ["CorpusCheck", "WorkerLost", "check_corpus", "dask_client", "map_shards", "summarise", "write_verdicts"]
