"""The command line on hostile files: exit code 2, one line on stderr, no traceback."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from .targets import base_scene

GOOD_SPEC = "DR_N(A, Wall)\n"

SCENE_FILES = {
    "deep.json": b"[" * 100_000,
    "deep_objects.json": b'{"a":' * 50_000,
    "bad_utf8.json": json.dumps(base_scene()).encode().replace(b'"AB"', b'"\xff\xfe"').replace(b'"A"', b'"\xc3("', 1),
    "nan.json": json.dumps(base_scene()).replace('"x": 2,', '"x": NaN,', 1).encode(),
    "infinity.json": json.dumps(base_scene()).replace('"width": 10', '"width": 1e999', 1).encode(),
    "confused.json": json.dumps(base_scene()).replace('"y": 2,', '"y": [2],', 1).encode(),
    "truncated.json": json.dumps(base_scene()).encode()[:57],
    "empty.json": b"",
}
SPEC_FILES = {
    "bad.spec": b"DR_N(A, |\n",
    "bad_utf8.spec": b"DR_N(\xff, B)\n",
    "nul.spec": b"DR_N(A\x00, B)\n",
}


def _run(*args: str, cwd) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PARCC_DEBUG"}
    return subprocess.run([sys.executable, "-m", "parcc", *args], cwd=cwd, env=env, capture_output=True, timeout=60)


def _assert_refused(p: subprocess.CompletedProcess, name: str) -> None:
    err = p.stderr.decode("utf-8", "replace")
    assert p.returncode == 2, (p.returncode, err)
    assert "Traceback" not in err, err
    lines = err.strip("\n").split("\n")
    assert len(lines) == 1, err
    assert lines[0].startswith("parcc: error: "), err  # not "internal error"
    assert name in lines[0], err  # located: the file is named


def test_check_refuses_hostile_scene_files(tmp_path):
    (tmp_path / "ok.spec").write_text(GOOD_SPEC)
    for name, data in SCENE_FILES.items():
        (tmp_path / name).write_bytes(data)
    # One process for all files would hide which one broke: one each, but the
    # files are small and the command line starts in well under a second.
    for name in SCENE_FILES:
        _assert_refused(_run("check", "ok.spec", name, cwd=tmp_path), name)


def test_check_refuses_hostile_spec_files(tmp_path):
    (tmp_path / "ok.json").write_text(json.dumps(base_scene()))
    for name, data in SPEC_FILES.items():
        (tmp_path / name).write_bytes(data)
        _assert_refused(_run("check", name, "ok.json", cwd=tmp_path), name)


def test_stdin_is_refused_the_same_way(tmp_path):
    (tmp_path / "ok.spec").write_text(GOOD_SPEC)
    p = subprocess.run([sys.executable, "-m", "parcc", "check", "ok.spec", "-"], cwd=tmp_path, input=b"[" * 100_000,
                       capture_output=True, timeout=60)
    _assert_refused(p, "<stdin>")


def test_deep_formula_file_is_a_located_parse_error(tmp_path):
    (tmp_path / "ok.json").write_text(json.dumps(base_scene()))
    (tmp_path / "deep.spec").write_text("!(" * 5000 + "DR_N(A, B)" + ")" * 5000 + "\n")
    _assert_refused(_run("check", "deep.spec", "ok.json", cwd=tmp_path), "deep.spec")


def test_huge_integer_file_is_a_located_scene_error(tmp_path):
    (tmp_path / "ok.spec").write_text(GOOD_SPEC)
    (tmp_path / "bigint.json").write_text(json.dumps(base_scene()).replace('"x": 2,', '"x": ' + "9" * 5000 + ",", 1))
    _assert_refused(_run("check", "ok.spec", "bigint.json", cwd=tmp_path), "bigint.json")
