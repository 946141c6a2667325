"""The README's main job runs on the core dependencies alone (no extra installed)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import parcc

REPO = Path(__file__).resolve().parents[1]

# Blocks the packages of the extras, as if only `pip install .` had run, then runs the README's first command.
SCRIPT = """
import sys
for name in ("scipy", "matplotlib", "fastapi", "starlette", "uvicorn", "pydantic", "hypothesis"):
    sys.modules[name] = None
from parcc.cli import main
out, demos = sys.argv[1], sys.argv[2]
steps = [
    ["infer", demos, "-o", out + "/learned.spec"],
    ["check", out + "/learned.spec", demos, "--explain"],
    ["describe", out + "/learned.spec"],
    ["plan", out + "/learned.spec", "--objects", demos, "-o", out + "/planned.json"],
    ["render", out + "/planned.json", "-o", out + "/planned.svg"],
]
for argv in steps:
    code = main(argv)
    if code != 0:
        raise SystemExit(f"{argv[0]} exited {code}")
"""


@pytest.mark.slow
def test_the_main_job_needs_no_extra(tmp_path: Path) -> None:
    src = str(Path(parcc.__file__).resolve().parents[1])
    run = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path), str(REPO / "examples" / "fruit" / "demos.json")],
                         capture_output=True, text=True, env={"PYTHONPATH": src, "PATH": ""}, timeout=300)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "planned.svg").read_text(encoding="utf-8").startswith("<svg")
