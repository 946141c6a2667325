"""Shared fixtures: the benchmark data, golden files, Hypothesis profiles."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

REPO = Path(__file__).resolve().parents[1]
GOLDEN = Path(__file__).resolve().parent / "golden"

# Modest example counts: the whole suite shares two cores with other work.
settings.register_profile(
    "parcc",
    max_examples=int(os.environ.get("PARCC_HYPOTHESIS_EXAMPLES", "60")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("parcc")


def find_bench_dir() -> Path | None:
    """``shared/data/bench`` beside the repository or beside one of its parents.

    The working tree sits at ``<root>/main`` with ``<root>/shared`` beside it;
    CI clones the repository elsewhere with ``shared/`` next to the clone.
    ``PARCC_BENCH_DIR`` overrides the search.
    """
    env = os.environ.get("PARCC_BENCH_DIR")
    if env:
        p = Path(env)
        return p if p.is_dir() else None
    for base in (REPO, *REPO.parents):
        p = base / "shared" / "data" / "bench"
        if p.is_dir():
            return p
    return None


@pytest.fixture(scope="session")
def bench_dir() -> Path:
    """The public benchmark cases; the test is skipped when they are absent."""
    p = find_bench_dir()
    if p is None:
        pytest.skip(f"benchmark data not found: no shared/data/bench beside {REPO} or its parents "
                    "(set PARCC_BENCH_DIR)")
    return p


def bench_cases() -> list[str]:
    """Names of the benchmark cases, for parametrisation (empty when absent)."""
    p = find_bench_dir()
    return sorted(d.name for d in p.iterdir() if (d / "gt.spec").is_file()) if p else []


class Golden:
    """Compare text with a file under ``tests/golden``; ``PARCC_UPDATE_GOLDEN=1`` rewrites it."""

    update = os.environ.get("PARCC_UPDATE_GOLDEN") == "1"

    def check(self, name: str, text: str) -> None:
        path = GOLDEN / name
        if self.update:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            return
        if not path.is_file():
            pytest.fail(f"no golden file {path}; run with PARCC_UPDATE_GOLDEN=1 to create it")
        expected = path.read_text(encoding="utf-8")
        assert text == expected, f"output differs from {path} (PARCC_UPDATE_GOLDEN=1 regenerates it)"


@pytest.fixture
def golden() -> Golden:
    return Golden()
