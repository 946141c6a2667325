"""The command line's progress for methods that report stages (the bayes method)."""

from __future__ import annotations

import io

from parcc.infer.progress import StageLine, checkpoint, watching


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_stage_line_shows_stages_after_two_seconds(monkeypatch):
    err = _Tty()
    monkeypatch.setattr("sys.stderr", err)
    line = StageLine()
    with watching(line):
        checkpoint("round 1: scoring rules", 0, 10)          # within the first 2 s: silent
        assert err.getvalue() == ""
        line.started -= 5.0
        checkpoint("round 2: scoring rules", 16, 40)
    line.close()
    out = err.getvalue()
    assert "infer: round 2: scoring rules 16/40" in out and out.endswith("\n")
    assert line.snapshot()["stage"] == "round 2: scoring rules"


def test_a_stage_line_is_silent_when_not_a_terminal(monkeypatch):
    err = io.StringIO()
    monkeypatch.setattr("sys.stderr", err)
    line = StageLine()
    line.started -= 5.0
    with watching(line):
        checkpoint("round 1: scoring rules", 0, 10)
    line.close()
    assert err.getvalue() == ""
