"""Optional parts: without their extra, a clear "pip install 'parcc[...]'" error (exit 2), no traceback."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from parcc import Scene, load_scenes
from parcc.cli import main
from parcc.errors import MissingDependency, UsageError
from parcc.io import scenes_png
from parcc.plan import mean_displacement
from parcc.report.analysis import mann_whitney, wilcoxon_vs
from parcc.report.figures import likert_boxplots

FRUIT = Path(__file__).resolve().parents[1] / "examples" / "fruit"


def block(monkeypatch: pytest.MonkeyPatch, package: str) -> None:
    """Make ``import package`` (and of its submodules, even ones loaded already) fail, as if it were not installed."""
    for name in [m for m in sys.modules if m == package or m.startswith(package + ".")] or [package]:
        monkeypatch.setitem(sys.modules, name, None)


def test_png_needs_the_png_extra(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    block(monkeypatch, "matplotlib")
    scenes = load_scenes(FRUIT / "demos.json")
    with pytest.raises(MissingDependency, match=r"pip install 'parcc\[png\]'") as e:
        scenes_png(scenes[:1])
    assert isinstance(e.value, UsageError) and e.value.package == "matplotlib"
    assert main(["render", str(FRUIT / "demos.json"), "-o", str(tmp_path / "d.png")]) == 2
    err = capsys.readouterr().err
    assert "parcc[png]" in err and err.count("\n") == 1 and "Traceback" not in err
    # SVG needs nothing optional.
    assert main(["render", str(FRUIT / "demos.json"), "-o", str(tmp_path / "d.svg")]) == 0


def test_statistics_need_the_report_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("scipy.optimize")  # loaded before it goes missing: the harder case
    block(monkeypatch, "scipy")
    with pytest.raises(MissingDependency, match=r"parcc\[report\]"):
        wilcoxon_vs([4, 5, 4, 5, 4], 3, "greater")
    with pytest.raises(MissingDependency, match=r"parcc\[report\]"):
        mann_whitney([4, 5], [3, 2], ("A", "B"))
    s = Scene.from_dict({"space": {"xmin": 0, "ymin": 0, "xmax": 4, "ymax": 4},
                         "objects": [{"class": "R", "x": 1, "y": 1, "width": 1, "height": 1}]})
    with pytest.raises(MissingDependency, match=r"parcc\[report\]"):
        mean_displacement([s, s.with_objects([s.objects[0].moved(2, 2)])])


def test_report_figures_need_the_report_extra(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    block(monkeypatch, "matplotlib")
    with pytest.raises(MissingDependency, match=r"parcc\[report\]"):
        likert_boxplots([4], [2], {}, tmp_path)
