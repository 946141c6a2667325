"""Running one function over the shards of a corpus on Dask (``dask.distributed``).

:func:`dask_client` gives a client of a cluster on this machine (``--workers
N``: N worker processes of one thread each) or of a running scheduler
(``--scheduler ADDRESS``).  :func:`map_shards` runs a function on every
shard, one task per shard, and yields the results in shard order as they
come, so that the caller can write them out without holding them all; a
progress line goes to stderr when it is a terminal.

A task whose worker dies is run again on another worker (Dask reschedules
it); a task that has killed workers several times is given up, and the run
fails with one line that says so.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from ..errors import MissingDependency, ParccError, UsageError

__all__ = ["dask_client", "map_shards", "WorkerLost", "distributed_module"]


class WorkerLost(ParccError):
    """A shard's task was given up after its workers died (out of memory, killed)."""


def distributed_module() -> Any:
    """``dask.distributed``, or a MissingDependency naming the ``[scale]`` extra."""
    try:
        # dask is the [scale] extra and slow to import: only --engine dask needs it.
        from dask import distributed
    except ImportError:
        raise MissingDependency("dask[distributed]", "scale", "--engine dask") from None
    return distributed


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: of a local cluster of ``workers`` processes, or of ``scheduler``."""
    d = distributed_module()
    if workers is not None and scheduler is not None:
        raise UsageError("give --workers (a cluster on this machine) or --scheduler (a running one), not both")
    if workers is not None and workers < 1:
        raise UsageError(f"--workers must be at least 1, got {workers}")
    if scheduler is not None:
        try:
            client = d.Client(scheduler, timeout=10)
        except (OSError, TimeoutError, ValueError) as e:
            raise UsageError(f"cannot reach the Dask scheduler at {scheduler}: {e}") from None
        try:
            yield client
        finally:
            client.close()
        return
    # A random port: the HTTP server starts even without a dashboard, and 8787 may be taken.
    cluster = d.LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                             dashboard_address=":0", silence_logs=logging.CRITICAL)
    try:
        client = d.Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


class _Bar:
    """``check: [#####     ] 12/50 shards 3.1s`` on stderr, when it is a terminal."""

    def __init__(self, label: str, total: int) -> None:
        self.label, self.total, self.done = label, max(total, 1), 0
        self.start = time.monotonic()
        self.enabled = sys.stderr.isatty()
        self.shown = False

    def step(self) -> None:
        self.done += 1
        if not self.enabled:
            return
        frac = min(1.0, self.done / self.total)
        sys.stderr.write(f"\r{self.label}: [{'#' * int(frac * 30):<30}] {self.done}/{self.total} shards "
                         f"{time.monotonic() - self.start:5.1f}s")
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")


def map_shards(client: Any, fn: Callable[..., Any], shards: Sequence[str], *args: Any, label: str = "parcc",
               after: Callable[[int], None] | None = None) -> Iterator[Any]:
    """``fn(shard, *args)`` for every shard on the cluster; the results in shard order.

    ``after(i)`` is called once result ``i`` has been taken (tests use it to
    kill a worker half way through).
    """
    d = distributed_module()
    futures = client.map(fn, list(shards), *[[a] * len(shards) for a in args], pure=False)
    bar = _Bar(label, len(shards))
    ready: dict[int, Any] = {}
    index = {f.key: i for i, f in enumerate(futures)}
    nxt = 0
    try:
        for fut in d.as_completed(futures):
            i = index[fut.key]
            try:
                ready[i] = fut.result()
            except d.KilledWorker:
                raise WorkerLost(
                    f"Dask gave up on shard {shards[i]} after the workers running it died (out of memory? "
                    f"a smaller shard needs less): the run is incomplete and nothing was written"
                ) from None
            fut.release()
            bar.step()
            while nxt in ready:
                yield ready.pop(nxt)
                if after is not None:
                    after(nxt)
                nxt += 1
    finally:
        bar.close()
        client.cancel([f for f in futures if not f.done()])
