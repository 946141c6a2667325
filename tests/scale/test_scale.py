"""``--engine dask`` (issue #16, items 2-5): on a real LocalCluster, the same results as the local engine.

One cluster of two worker processes serves the module; the worker-killing
test runs last.
"""

from __future__ import annotations

import json
import os
import signal
import sys
from pathlib import Path
from typing import Any, Iterator

import pytest

from parcc import parse
from parcc.check import check
from parcc.cli import main
from parcc.errors import MissingDependency, SceneError
from parcc.infer import infer
from parcc.infer.paper import sample_rand_demos
from parcc.io.corpus import read_corpus
from parcc.io.parquet import read_shard
from parcc.scale import WorkerLost, check_corpus, dask_client, summarise, write_verdicts
from parcc.scale.counts import infer_corpus
from parcc.scale.generate import SPEC, generate_corpus

distributed = pytest.importorskip("dask.distributed")
pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")

FRUIT = Path(__file__).resolve().parents[2] / "examples" / "fruit"


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                       silence_logs=50)
    c = distributed.Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


@pytest.fixture(scope="module")
def corpus(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """3,000 scenes of 12 objects in 30 shards; a fifth have an object outside the box."""
    d = tmp_path_factory.mktemp("corpus") / "scenes"
    generate_corpus(d, scenes=3000, objects=12, shard_size=100, seed=7, stray=0.2)
    return d


@pytest.fixture(scope="module")
def local(corpus: Path) -> tuple[list[Any], list[int]]:
    return read_corpus(corpus)


def _rows(path: Path) -> list[dict[str, Any]]:
    return pq.read_table(str(path)).to_pylist()


def test_check_equals_the_local_engine(client: Any, corpus: Path, local: tuple[list[Any], list[int]],
                                       tmp_path: Path) -> None:
    spec = parse(SPEC)
    scenes, numbers = local
    result = check(spec, scenes)
    got = check_corpus(spec, corpus, client=client, verdicts=str(tmp_path / "dask.parquet"))
    want = summarise(spec, result, numbers)
    assert got.to_dict() == want.to_dict()
    assert 0 < got.holding < got.scenes == 3000 and len(got.examples) == 20
    write_verdicts(result, numbers, str(tmp_path / "local.parquet"))
    assert _rows(tmp_path / "dask.parquet") == _rows(tmp_path / "local.parquet")
    assert len(got.peak_rss) == 30 and all(m > 0 for m in got.peak_rss)


def test_cli_check_on_a_scheduler(client: Any, corpus: Path, local: tuple[list[Any], list[int]], tmp_path: Path,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    spec_file = tmp_path / "s.spec"
    spec_file.write_text(SPEC)
    out = tmp_path / "v.parquet"
    code = main(["check", str(spec_file), str(corpus), "--engine", "dask", "--scheduler", client.scheduler.address,
                 "-o", str(out), "--format", "json"])
    printed = json.loads(capsys.readouterr().out)
    scenes, numbers = local
    assert code == 1 and printed == summarise(parse(SPEC), check(parse(SPEC), scenes), numbers).to_dict()
    assert len(_rows(out)) == 3000
    assert main(["check", str(spec_file), str(corpus), "--engine", "dask", "--scheduler",
                 client.scheduler.address]) == 1
    assert capsys.readouterr().out.startswith(f"holds on {printed['holding']} of 3000 scenes")


@pytest.mark.parametrize("settings", [
    {"nonspec": "fruit"},
    {"random": 40, "seed": 5},
    {"random": 25, "negation": True, "template": "strict"},
    {"random": 30, "template": "loose", "max_length": 3},
])
def test_counting_inference_equals_the_local_engine(client: Any, corpus: Path, local: tuple[list[Any], list[int]],
                                                    settings: dict[str, Any]) -> None:
    scenes = local[0]
    kw = dict(settings)
    if kw.get("nonspec") == "fruit":
        # Non-specification scenes with the corpus's classes: its first scenes, objects moved at random.
        kw["nonspec"] = sample_rand_demos(scenes[:60], 60, seed=11)
    want = infer(scenes, method="paper", progress=False, **kw).to_dict()
    got = infer_corpus(corpus, client=client, progress=False, **kw).to_dict()
    want.pop("seconds"), got.pop("seconds")
    assert got == want
    assert got["candidates"] > 0


def test_refusals_are_one_line(corpus: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec_file = tmp_path / "s.spec"
    spec_file.write_text(SPEC)
    cases = [
        (["infer", str(corpus), "--engine", "dask"], "--method paper"),
        (["infer", str(corpus), "--method", "paper", "--engine", "dask", "--template", "free"], "mixes related"),
        (["infer", str(corpus), "--method", "paper", "--engine", "dask", "--minimal"], "--engine local"),
        (["check", str(spec_file), str(FRUIT / "demos.json"), "--engine", "dask"], "--to parquet"),
        (["check", str(spec_file), str(corpus), "--workers", "2"], "for --engine dask"),
        (["check", str(spec_file), str(corpus), "--engine", "dask", "-o", str(tmp_path / "no" / "v.parquet")],
         "no such directory"),
    ]
    for args, fragment in cases:
        assert main(args) == 2, args
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and fragment in err and "Traceback" not in err, (args, err)


def test_bad_rows_are_named_and_no_verdicts_written(client: Any, corpus: Path, tmp_path: Path) -> None:
    bad = tmp_path / "bad"
    bad.mkdir()
    for f in sorted(corpus.iterdir()):
        table = pq.read_table(str(f))
        if f.name == "part-00004.parquet":
            cols = table.to_pydict()
            cols["width"][30] = -1.0
            table = pa.table(cols)
        pq.write_table(table, str(bad / f.name))
    out = tmp_path / "v.parquet"
    with pytest.raises(SceneError) as e:
        check_corpus(parse(SPEC), bad, client=client, verdicts=str(out))
    assert str(e.value).startswith(f"{bad / 'part-00004.parquet'}, scene 402, object 'o2', field 'width'")
    assert not out.exists() and not any(p.name.startswith(".v.parquet") for p in tmp_path.iterdir())


def test_missing_extras_are_a_missing_dependency(monkeypatch: pytest.MonkeyPatch, corpus: Path,
                                                 tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec_file = tmp_path / "s.spec"
    spec_file.write_text(SPEC)
    # Without pyarrow, no Parquet (the local engine reads it here); without dask, no --engine dask.
    for package, args in (("pyarrow", []), ("dask", ["--engine", "dask", "--workers", "1"])):
        with monkeypatch.context() as m:
            for name in [k for k in sys.modules if k == package or k.startswith(package + ".")] or [package]:
                m.setitem(sys.modules, name, None)
            with pytest.raises(MissingDependency, match=r"parcc\[scale\]"):
                read_shard(corpus / "part-00000.parquet") if package == "pyarrow" else dask_client(1).__enter__()
            assert main(["check", str(spec_file), str(corpus), *args]) == 2
            err = capsys.readouterr().err
            assert "pip install 'parcc[scale]'" in err and err.count("\n") == 1, err


def test_the_readme_example(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                            monkeypatch: pytest.MonkeyPatch) -> None:
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    line = next(x for x in readme.splitlines() if x.startswith("parcc check examples/corpus/"))
    args = [a.replace("verdicts.parquet", str(tmp_path / "v.parquet")) for a in line.split()[1:]]
    monkeypatch.chdir(Path(__file__).resolve().parents[2])
    assert main(args) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["scenes"] == 400 and summary["holding"] == 358 and len(_rows(tmp_path / "v.parquet")) == 400


def test_a_worker_killed_mid_run(client: Any, corpus: Path, local: tuple[list[Any], list[int]],
                                 tmp_path: Path) -> None:
    spec = parse(SPEC)
    pids = client.run(os.getpid)
    killed: list[int] = []

    def kill_one(i: int) -> None:
        if not killed:
            victim = sorted(pids.values())[0]
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    out = tmp_path / "v.parquet"
    try:
        got = check_corpus(spec, corpus, client=client, verdicts=str(out), after=kill_one)
    except WorkerLost as e:
        assert "nothing was written" in str(e)
        assert not out.exists()
    else:
        scenes, numbers = local
        result = check(spec, scenes)
        assert got.to_dict() == summarise(spec, result, numbers).to_dict()
        write_verdicts(result, numbers, str(tmp_path / "local.parquet"))
        assert _rows(out) == _rows(tmp_path / "local.parquet")
    # The cluster is not used after this test: no need to wait for the nanny to restart the worker.
    assert killed
