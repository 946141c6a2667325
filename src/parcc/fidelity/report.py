"""Aggregation of benchmark rows: mean, 10th percentile and worst, per group; and calibration.

A *row* is one case and one method, a mapping with at least ``method``,
``intent``, ``acceptance``, ``sparse_intent`` and ``seconds`` (the JSON of
``bench/bench_fidelity.py --generated --format json``).  :func:`summarise`
groups rows by some of their keys (a key whose value is a list, such as
``families``, puts the row in one group per element) and :func:`table`
prints the result.

Calibration: each method reports a confidence for every clause it scored
(the conditional method its ``confidence``; the paper's method ``1 - p``).
A clause *holds in the truth* when every arrangement planned from the truth
for the case's evaluation inventories satisfies it (the arrangements that
acceptance is measured on).  :func:`calibration` bins the clauses by
confidence and gives, per bin, the share that hold in the truth.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["METRICS", "Summary", "calibration", "calibration_table", "summarise", "table"]

METRICS = ("intent", "acceptance", "sparse_intent")


@dataclass(frozen=True)
class Summary:
    """One group's numbers: per metric (mean, 10th percentile, worst), and inference seconds (mean, max)."""

    key: tuple
    n: int
    stats: dict[str, tuple[float, float, float]]
    seconds: tuple[float, float]


def _values(row: Mapping, k: str) -> list:
    v = row.get(k)
    return list(v) if isinstance(v, (list, tuple)) else [v]


def summarise(rows: Iterable[Mapping], by: Sequence[str]) -> list[Summary]:
    """Rows grouped by the keys ``by``, each group summarised; groups in sorted order."""
    groups: dict[tuple, list[Mapping]] = {}
    for r in rows:
        keys: list[tuple] = [()]
        for k in by:
            keys = [kk + (v,) for kk in keys for v in dict.fromkeys(_values(r, k))]
        for kk in keys:
            groups.setdefault(kk, []).append(r)
    out = []
    for key in sorted(groups, key=lambda k: tuple((0, x, "") if isinstance(x, (int, float)) else (1, 0, str(x))
                                                  for x in k)):
        g = groups[key]
        stats = {}
        for m in METRICS:
            v = np.array([r[m] for r in g if r.get(m) is not None], dtype=float)
            stats[m] = (float(v.mean()), float(np.percentile(v, 10)), float(v.min())) if len(v) else (
                float("nan"),) * 3
        s = np.array([r["seconds"] for r in g], dtype=float)
        out.append(Summary(key, len(g), stats, (float(s.mean()), float(s.max()))))
    return out


def table(summaries: Sequence[Summary], by: Sequence[str]) -> str:
    """A fixed-width text table: one line per group."""
    head = " ".join(f"{k:>12s}" if k in ("demos",) else f"{k:<14s}" for k in by)
    cols = " ".join(f"{m[:6] + ' ' + s:>11s}" for m in ("intent", "accept", "sparse") for s in ("mean", "p10", "min"))
    lines = [f"{head} {'n':>4s} {cols} {'s mean':>7s} {'s max':>7s}"]
    for sm in summaries:
        key = " ".join(f"{v!s:>12s}" if k in ("demos",) else f"{v!s:<14s}" for k, v in zip(by, sm.key, strict=False))
        nums = " ".join(f"{x:11.2f}" for m in METRICS for x in sm.stats[m])
        lines.append(f"{key} {sm.n:4d} {nums} {sm.seconds[0]:7.2f} {sm.seconds[1]:7.2f}")
    return "\n".join(lines)


def calibration(
    pairs: Iterable[tuple[str, float, bool]], bins: int = 10
) -> dict[str, list[tuple[float, float, int, float]]]:
    """Per method, per confidence bin: (low edge, high edge, clauses, share that hold in the truth).

    ``pairs`` are (method, confidence, holds in the truth).  A bin with no
    clause is left out.
    """
    per: dict[str, list[tuple[float, bool]]] = {}
    for m, c, h in pairs:
        per.setdefault(m, []).append((c, h))
    out = {}
    edges = np.linspace(0, 1, bins + 1)
    for m, items in sorted(per.items()):
        rows = []
        conf = np.array([x for x, _ in items], dtype=float)
        held = np.array([y for _, y in items], dtype=bool)
        idx = np.clip(np.searchsorted(edges, conf, side="right") - 1, 0, bins - 1)
        for b in range(bins):
            sel = idx == b
            if sel.any():
                rows.append((float(edges[b]), float(edges[b + 1]), int(sel.sum()), float(held[sel].mean())))
        out[m] = rows
    return out


def calibration_table(cal: Mapping[str, list[tuple[float, float, int, float]]]) -> str:
    """The calibration bins as text: method, confidence bin, clauses, share that hold in the truth."""
    lines = [f"{'method':<16s} {'confidence':>11s} {'clauses':>8s} {'hold':>6s}"]
    for m, rows in cal.items():
        for lo, hi, n, share in rows:
            lines.append(f"{m:<16s} {lo:5.1f}-{hi:<5.1f} {n:8d} {share:6.2f}")
    return "\n".join(lines)
