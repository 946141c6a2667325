"""Benchmark of issue #16: ``check`` and the paper's counting inference on a large Parquet corpus, local and Dask.

Generates (seeded) a corpus of box-packing scenes of about 40 objects in
Parquet shards (:func:`parcc.scale.generate.generate_corpus`), then measures

* ``check`` of an 18-clause specification, writing one verdict row per scene:
  the local engine (the ``parcc check ... -o verdicts.parquet`` process, which
  loads every scene; on the first ``--local-scenes`` scenes, since it holds
  the corpus in memory), and ``--engine dask`` with 1 and 2 worker processes
  on the whole corpus;
* ``infer --method paper`` (100 random non-specification scenes) on the first
  ``--infer-scenes`` scenes: the local process, and Dask with 1 and 2 workers;

each as scenes per second (wall clock, the best of ``--repeat`` runs, the
cluster's start and the workers' imports excluded and reported apart), with
the peak memory of each worker process (of the local process, for the local
engine), and checks that every engine gives the same result.  To tell Dask's
overhead from the machine's, it also times the tasks in two plain processes
against one, without Dask.  Targets (issue #16): Dask with 2 workers at least
1.6x one worker, and within 20 % of the local engine's per-core throughput.

Run: ``python bench/bench_scale.py [--scenes 1000000] [--shard-size 10000] [--infer-scenes 100000]``
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any


def _subset(corpus: Path, shards: int, into: Path) -> Path:
    """A folder with the first ``shards`` shards of the corpus (symbolic links)."""
    into.mkdir(parents=True, exist_ok=True)
    for f in sorted(corpus.iterdir())[:shards]:
        (into / f.name).symlink_to(f)
    return into


def _child(cmd: list[str]) -> tuple[float, int, str]:
    """Wall seconds, peak memory (bytes) and stdout of a child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()}")
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    # ru_maxrss of children is the largest child so far: only a new maximum is this child's own.
    return dt, peak * 1024 if peak > before else -1, proc.stdout


def _loop(job: str, shards: list[str]) -> float:
    """Seconds for one plain process to run the job's task over these shards, one after another."""
    from parcc.logic.parser import parse
    from parcc.scale.check import check_shard
    from parcc.scale.counts import count_shard
    from parcc.scale.generate import SPEC

    f = parse(SPEC)
    t0 = time.perf_counter()
    for s in shards:
        check_shard(s, f) if job == "check" else count_shard(s)
    return time.perf_counter() - t0


def _ceiling(job: str, shards: list[str]) -> float:
    """How much faster two plain processes run the job's tasks than one, on this machine just now.

    No Dask: one process runs ``shards``, then two processes run ``shards``
    each at once.  The ratio is what the machine itself allows a second worker
    to add (other jobs on it take their share of the two cores).
    """
    from concurrent.futures import ProcessPoolExecutor

    one = _loop(job, shards)
    with ProcessPoolExecutor(2) as pool:
        pool.submit(_loop, job, shards[:1]).result()  # start both processes and import before timing
        pool.submit(_loop, job, shards[:1]).result()
        t0 = time.perf_counter()
        list(pool.map(_loop, [job, job], [shards, shards]))
        two = time.perf_counter() - t0
    return (2 * len(shards) / two) / (len(shards) / one)


def _warm(client: Any) -> None:
    """Import the task's modules on every worker (a fixed cost of the cluster's start, not of the work)."""
    def imports() -> None:
        import parcc.scale.check  # noqa: F401
        import parcc.scale.counts  # noqa: F401
        from parcc.io.parquet import pyarrow_module
        pyarrow_module()

    client.run(imports)


def _mb(n: int) -> str:
    return "n/a (below an earlier child's peak)" if n < 0 else f"{n / 2**20:,.0f} MiB"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--scenes", type=int, default=1_000_000)
    ap.add_argument("--objects", type=int, default=40)
    ap.add_argument("--shard-size", type=int, default=10_000)
    ap.add_argument("--local-scenes", type=int, default=40_000, help="scenes the local engine checks (in memory)")
    ap.add_argument("--infer-scenes", type=int, default=100_000)
    ap.add_argument("--dir", help="where to write the corpus (default: a temporary folder, removed)")
    ap.add_argument("--repeat", type=int, default=2, help="Dask runs of each job; the best is reported")
    args = ap.parse_args(argv)

    from dask import distributed

    from parcc.logic.parser import parse
    from parcc.scale import check_corpus
    from parcc.scale.counts import infer_corpus
    from parcc.scale.generate import SPEC, generate_corpus

    with tempfile.TemporaryDirectory(dir=args.dir) as tmp_:
        tmp = Path(tmp_)
        corpus = tmp / "corpus"
        t0 = time.perf_counter()
        files = generate_corpus(corpus, scenes=args.scenes, objects=args.objects, shard_size=args.shard_size)
        size = sum(os.path.getsize(f) for f in files)
        print(f"corpus: {args.scenes:,} scenes x {args.objects} objects in {len(files)} shards of "
              f"{args.shard_size:,} scenes, {size / 2**20:,.1f} MiB of Parquet, generated in "
              f"{time.perf_counter() - t0:.1f} s", flush=True)
        spec_file = tmp / "bench.spec"
        spec_file.write_text(SPEC)
        spec = parse(SPEC)
        n_local = -(-args.local_scenes // args.shard_size)
        local_dir = _subset(corpus, n_local, tmp / "local")
        local_scenes = min(args.scenes, n_local * args.shard_size)
        n_infer = -(-args.infer_scenes // args.shard_size)
        infer_dir = _subset(corpus, n_infer, tmp / "infer")
        infer_scenes = min(args.scenes, n_infer * args.shard_size)

        rows: list[tuple[str, str, int, float, str]] = []
        # -- check, local engine: the parcc process -----------------------------
        dt, peak, _ = _child([sys.executable, "-m", "parcc", "check", str(spec_file), str(local_dir),
                              "-o", str(tmp / "local.parquet")])
        local_rate = local_scenes / dt
        rows.append(("check", "local (1 process)", local_scenes, dt, _mb(peak)))
        print(f"check, local engine: {local_scenes:,} scenes in {dt:.1f} s = {local_rate:,.0f} scenes/s, "
              f"peak {_mb(peak)}", flush=True)

        # -- infer, local engine ------------------------------------------------
        dt, peak, text = _child([sys.executable, "-m", "parcc", "infer", str(infer_dir), "--method", "paper",
                                 "--format", "json"])
        local_infer = json.loads(text)
        infer_local_rate = infer_scenes / dt
        rows.append(("infer", "local (1 process)", infer_scenes, dt, _mb(peak)))
        print(f"infer, local engine: {infer_scenes:,} scenes in {dt:.1f} s = {infer_local_rate:,.0f} scenes/s, "
              f"peak {_mb(peak)}", flush=True)

        rates: dict[tuple[str, int], float] = {}
        summaries: list[dict[str, Any]] = []
        for workers in (1, 2):
            t0 = time.perf_counter()
            cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                               dashboard_address=":0", silence_logs=50)
            client = distributed.Client(cluster)
            _warm(client)
            started = time.perf_counter() - t0
            name = f"dask, {workers} worker{'s' if workers > 1 else ''}"
            try:
                times, peak = [], 0
                for _ in range(args.repeat):
                    t0 = time.perf_counter()
                    got = check_corpus(spec, corpus, client=client, verdicts=str(tmp / f"dask{workers}.parquet"))
                    times.append(time.perf_counter() - t0)
                    peak = max(peak, max(got.peak_rss))
                summaries.append(got.to_dict())
                dt = min(times)
                rates[("check", workers)] = args.scenes / dt
                rows.append(("check", name, args.scenes, dt, _mb(peak)))
                print(f"check, {name} (cluster up in {started:.1f} s): {args.scenes:,} scenes in "
                      f"{', '.join(f'{t:.1f}' for t in times)} s, best {args.scenes / dt:,.0f} scenes/s, "
                      f"peak per worker {_mb(peak)}", flush=True)

                times, same = [], True
                for _ in range(args.repeat):
                    t0 = time.perf_counter()
                    res = infer_corpus(infer_dir, client=client, progress=False)
                    times.append(time.perf_counter() - t0)
                    d = res.to_dict()
                    d.pop("seconds"), local_infer.pop("seconds", None)
                    same = same and d == local_infer
                dt = min(times)
                rates[("infer", workers)] = infer_scenes / dt
                # Peak memory of the workers so far (they ran check first, so this is the larger of the two).
                peaks = client.run(lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)
                mem = _mb(max(peaks.values()))
                rows.append(("infer", name, infer_scenes, dt, mem))
                print(f"infer, {name}: {infer_scenes:,} scenes in {', '.join(f'{t:.1f}' for t in times)} s, best "
                      f"{infer_scenes / dt:,.0f} scenes/s, peak per worker {mem} (check and infer), "
                      f"result {'equals' if same else 'DIFFERS FROM'} the local engine's", flush=True)
            finally:
                client.close()
                cluster.close()

        shards = [str(f) for f in sorted(corpus.iterdir())]
        ceiling = {"check": _ceiling("check", shards[:6]), "infer": _ceiling("infer", shards[:2])}
        print(f"two plain processes / one, no Dask, on this machine just now: check {ceiling['check']:.2f}x, "
              f"infer {ceiling['infer']:.2f}x", flush=True)

        same_check = summaries[0] == summaries[1]
        print()
        print("| job | engine | scenes | seconds | scenes/s | peak memory per process |")
        print("|---|---|---:|---:|---:|---:|")
        for job, engine, n, dt, mem in rows:
            print(f"| {job} | {engine} | {n:,} | {dt:.1f} | {n / dt:,.0f} | {mem} |")
        print()
        print(f"check summaries of 1 and 2 workers {'equal' if same_check else 'DIFFER'}")
        for job, local in (("check", local_rate), ("infer", infer_local_rate)):
            one, two = rates[(job, 1)], rates[(job, 2)]
            speedup = two / one
            per_core = two / 2 / local
            print(f"{job}: 2 workers / 1 worker = {speedup:.2f}x (two plain processes: {ceiling[job]:.2f}x) "
                  f"(target >= 1.6: {'met' if speedup >= 1.6 else 'NOT met'}); "
                  f"2-worker per-core throughput / local = {per_core:.2f} "
                  f"(target >= 0.8: {'met' if per_core >= 0.8 else 'NOT met'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
