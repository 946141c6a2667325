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

each as scenes per second (wall clock, the cluster's start excluded and
reported apart), with the peak memory of each worker process (of the local
process, for the local engine), and checks that every engine gives the same
result.  Targets (issue #16): Dask with 2 workers at least 1.6x one worker,
and within 20 % of the local engine's per-core throughput.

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
                                               dashboard_address=None, silence_logs=50)
            client = distributed.Client(cluster)
            started = time.perf_counter() - t0
            try:
                t0 = time.perf_counter()
                got = check_corpus(spec, corpus, client=client, verdicts=str(tmp / f"dask{workers}.parquet"))
                dt = time.perf_counter() - t0
                summaries.append(got.to_dict())
                rates[("check", workers)] = args.scenes / dt
                mem = _mb(max(got.peak_rss))
                rows.append(("check", f"dask, {workers} worker{'s' if workers > 1 else ''}", args.scenes, dt, mem))
                print(f"check, dask {workers} worker(s) (cluster up in {started:.1f} s): {args.scenes:,} scenes in "
                      f"{dt:.1f} s = {args.scenes / dt:,.0f} scenes/s, peak per worker {mem}", flush=True)

                t0 = time.perf_counter()
                res = infer_corpus(infer_dir, client=client, progress=False)
                dt = time.perf_counter() - t0
                d = res.to_dict()
                d.pop("seconds"), local_infer.pop("seconds", None)
                same = d == local_infer
                rates[("infer", workers)] = infer_scenes / dt
                # Peak memory of the workers so far (they ran check first, so this is the larger of the two).
                peaks = client.run(lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)
                mem = _mb(max(peaks.values()))
                rows.append(("infer", f"dask, {workers} worker{'s' if workers > 1 else ''}", infer_scenes, dt, mem))
                print(f"infer, dask {workers} worker(s): {infer_scenes:,} scenes in {dt:.1f} s = "
                      f"{infer_scenes / dt:,.0f} scenes/s, peak per worker {mem} (check and infer), "
                      f"result {'equals' if same else 'DIFFERS FROM'} the local engine's", flush=True)
            finally:
                client.close()
                cluster.close()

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
            print(f"{job}: 2 workers / 1 worker = {speedup:.2f}x "
                  f"(target >= 1.6: {'met' if speedup >= 1.6 else 'NOT met'}); "
                  f"2-worker per-core throughput / local = {per_core:.2f} "
                  f"(target >= 0.8: {'met' if per_core >= 0.8 else 'NOT met'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
