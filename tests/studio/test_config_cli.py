"""The studio's config files and ``parcc serve``'s command line."""

from __future__ import annotations

import json

import pytest

from parcc.cli import main
from parcc.errors import UsageError
from parcc.studio.config import load_config

from .conftest import ADMIN, new_session


def test_defaults_follow_the_paper():
    cfg = load_config(None)
    steps = {s.kind: s for s in cfg.study.steps}
    assert steps["training"].count == 5 and steps["demonstrations"].count == 8
    assert len(cfg.examples) == 8
    assert cfg.study.assignment == "balanced" and cfg.study.groups == ["A", "B"]
    assert {c: (v.min, v.max) for c, v in cfg.environment.classes.items()} == {"R": (2, 4), "G": (2, 4), "B": (2, 4)}


def test_example_config_file_loads(tmp_path):
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "studio" / "config.json"
    cfg = load_config(path)
    assert [s.kind for s in cfg.study.steps][0] == "consent"


def test_overrides_merge_and_inline_examples(tmp_path):
    scene = {"space": {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10},
             "objects": [{"class": "A", "x": 2, "y": 2, "width": 1, "height": 1}]}
    f = tmp_path / "c.json"
    f.write_text(json.dumps({
        "environment": {"space": {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10}, "fixed": [],
                        "classes": {"A": {"label": "apple", "width": 1, "height": 1, "min": 1, "max": 2,
                                          "colour": "#f00", "pattern": "dots"}}},
        "study": {"steps": [{"kind": "consent"}, {"kind": "examples", "scenes": [scene]},
                            {"kind": "training", "phase": "warmup", "count": 2}, {"kind": "thanks"}]},
    }))
    cfg = load_config(f)
    assert list(cfg.environment.classes) == ["A"] and cfg.environment.grid == 1.0  # merged with the defaults
    assert cfg.examples[0]["objects"][0]["class"] == "A"
    assert cfg.inference["template"] == "paper"


@pytest.mark.parametrize("over, where", [
    ({"study": {"assignment": "coin"}}, "study.assignment"),
    ({"environment": {"classes": {"R": {"label": "red", "width": -1, "height": 1}}}}, "environment.classes.R.width"),
    ({"environment": {"classes": {"R": {"label": "red", "width": 1, "height": 1, "min": 3, "max": 2}}}},
     "max (2) is smaller than min (3)"),
    ({"environment": {"fixed": [{"id": "w", "class": "W", "x": 1, "y": 1, "width": 0, "height": 1}]}}, "field 'width'"),
    ({"study": {"steps": [{"kind": "examples", "scenes": "missing.json"}]}}, "missing.json"),
    ({"limits": {"max_objects": 0}}, "limits.max_objects"),
    ({"colour": "red"}, "colour"),
])
def test_bad_config_is_located(over, where):
    with pytest.raises(UsageError) as e:
        load_config(over)
    assert where in str(e.value)


def test_custom_environment_runs(tmp_path):
    from fastapi.testclient import TestClient

    from parcc.studio.app import create_app

    over = {"environment": {"classes": {"A": {"label": "apple", "width": 1, "height": 1}}},
            "study": {"assignment": "alternate"}}
    with TestClient(create_app(tmp_path / "c.db", admin_token=ADMIN, config=over)) as c:
        assert list(c.get("/api/config").json()["environment"]["classes"]) == ["A"]
        assert [new_session(c, "study")[2]["group"] for _ in range(4)] == ["A", "B", "A", "B"]


def test_serve_cli_errors(tmp_path, capsys):
    assert main(["serve", "--port", "0", "--db", str(tmp_path / "x.db")]) == 2
    assert "--port" in capsys.readouterr().err
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["serve", "--config", str(bad), "--db", str(tmp_path / "x.db")]) == 2
    err = capsys.readouterr().err
    assert "bad.json: not valid JSON" in err and "Traceback" not in err
    assert main(["serve", "--config", str(tmp_path / "nope.json"), "--db", str(tmp_path / "x.db")]) == 2
    assert "cannot read the config" in capsys.readouterr().err


def test_serve_refuses_a_short_admin_token(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PARCC_ADMIN_TOKEN", "abc")
    assert main(["serve", "--db", str(tmp_path / "x.db")]) == 2
    assert "PARCC_ADMIN_TOKEN is too short" in capsys.readouterr().err


def test_a_failed_step_writes_nothing(tmp_path, monkeypatch):
    """A study step that writes several rows writes all of them or none."""
    import parcc.studio.db as dbmod

    db = dbmod.Database(tmp_path / "t.db")
    db.create_session("s", "h", "study", lambda c: "A")
    real = dbmod._dumps
    calls = []

    def failing(value):
        calls.append(value)
        if len(calls) == 2:
            raise OSError("disk gone")  # fails after the first row is written
        return real(value)

    monkeypatch.setattr(dbmod, "_dumps", failing)
    with pytest.raises(OSError):
        db.add_comparison("s", [("inference", {"spec": ""}), ("comparison", {"left": "C_D"})])
    monkeypatch.setattr(dbmod, "_dumps", real)
    assert db.results("s") == []
    assert db.add_comparison("s", [("inference", {"spec": ""}), ("comparison", {"left": "C_S"})]) == {"left": "C_S"}
    assert [r["kind"] for r in db.results("s")] == ["inference", "comparison"]
    # a second comparison does not replace the first
    assert db.add_comparison("s", [("inference", {}), ("comparison", {"left": "C_D"})]) == {"left": "C_S"}
