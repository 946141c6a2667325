"""Box plots of the Likert answers (the paper's Figure: Q1 and Q2; Q1 by group)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from ..errors import MissingDependency

__all__ = ["likert_boxplots"]


def _box(ax, data: Sequence[Sequence[int]], labels: Sequence[str], title: str) -> None:
    ax.set_title(title, fontsize=10)
    ax.set_ylim(0.5, 5.5)
    ax.set_yticks([1, 2, 3, 4, 5])
    ax.axhline(3, color="#999", lw=0.8, ls="--")
    ax.set_ylabel("Likert answer")
    if any(len(d) for d in data):
        ax.boxplot([list(d) if len(d) else [float("nan")] for d in data], tick_labels=list(labels))
        for i, d in enumerate(data, 1):
            ax.text(i, 0.65, f"n = {len(d)}", ha="center", fontsize=8)
    else:
        ax.set_xlim(0.5, len(labels) + 0.5)
        ax.set_xticks(range(1, len(labels) + 1), list(labels))
        ax.text(0.5, 0.75, "no answers yet", ha="center", va="center", transform=ax.transAxes)


def likert_boxplots(
    q_cd: Sequence[int], q_cs: Sequence[int], by_group: dict[str, Sequence[int]], out_dir: Path
) -> list[Path]:
    """Write ``likert.png``/``.svg`` (Q1 vs Q2) and ``q1_by_group.png``/``.svg``."""
    try:
        # matplotlib only when figures are written: the [report] extra, and slow to import.
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # the [report] extra, as above
    except ImportError:
        raise MissingDependency("matplotlib", "report", "the report's figures") from None

    written = []

    def figure(name: str, series, labels, title: str) -> None:
        fig, ax = plt.subplots(figsize=(4.2, 3.6))
        _box(ax, series, labels, title)
        fig.tight_layout()
        for ext in ("png", "svg"):
            p = out_dir / f"{name}.{ext}"
            # no date, and the SVG's ids from a fixed salt: the same data give the same files
            with matplotlib.rc_context({"svg.hashsalt": "parcc-report"}):
                fig.savefig(p, dpi=150, metadata={"Date": None} if ext == "svg" else {})
            written.append(p)
        plt.close(fig)

    figure("likert", [q_cd, q_cs], ["Q1: C_D (from Φ_D)", "Q2: C_S (from Φ_S)"], "C_D and C_S match my demonstrations")
    groups = sorted(by_group)
    figure("q1_by_group", [by_group[g] for g in groups] or [[]], [f"group {g}" for g in groups] or ["(none)"],
           "Q1 (C_D) by group")
    return written
