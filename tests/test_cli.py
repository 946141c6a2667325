"""The command line (SPEC.md §7): exit codes, stdin, one-line errors, JSON shape, golden output."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import pytest

import parcc
from conftest import GOLDEN
from parcc.cli import main

CLI = GOLDEN / "cli"
SPEC = CLI / "small.spec"
SCENES = CLI / "small.json"
REPO = Path(__file__).resolve().parents[1]


def run(*args, stdin: str | bytes | None = None) -> subprocess.CompletedProcess:
    data = stdin.encode() if isinstance(stdin, str) else stdin
    return subprocess.run(
        [sys.executable, "-m", "parcc", *map(str, args)], input=data, capture_output=True, timeout=60, cwd=REPO
    )


def assert_one_line_error(err: str, *fragments: str) -> None:
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("parcc: error: ") and "Traceback" not in err
    for f in fragments:
        assert f in err, (f, err)


def cli(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


class _Stdin:
    def __init__(self, data: str | bytes):
        self.buffer = io.BytesIO(data.encode() if isinstance(data, str) else data)

    def isatty(self) -> bool:
        return False


# -- through a subprocess ---------------------------------------------------------------------


def test_check_subprocess_exit_codes(tmp_path):
    r = run("check", SPEC, SCENES)
    assert r.returncode == 1 and r.stderr == b""
    assert r.stdout.decode().splitlines()[-1] == "holds on 2 of 3 scenes"
    one = json.loads(SCENES.read_text())["scenes"][0]
    p = tmp_path / "one.json"
    p.write_text(json.dumps(one))
    r = run("check", SPEC, p)
    assert r.returncode == 0 and r.stdout.decode() == "scene 0: holds\nholds on 1 of 1 scene\n"


def test_stdin_dash_subprocess():
    r = run("check", "-", SCENES, stdin=SPEC.read_text())
    assert r.returncode == 1
    r2 = run("check", SPEC, "-", stdin=SCENES.read_bytes())
    assert r2.returncode == 1 and r2.stdout == r.stdout


def test_errors_subprocess():
    for args, stdin, fragments in [
        (("check", "missing.spec", SCENES), None, ("missing.spec", "no such file")),
        (("fmt", "-"), "DR_N(A, B) |\n", ("<stdin>:1:13:", "expected")),
    ]:
        r = run(*args, stdin=stdin)
        assert r.returncode == 2 and r.stdout == b""
        assert_one_line_error(r.stderr.decode(), *fragments)


@pytest.mark.parametrize("cmd", ["fmt", "describe", "validate", "check-spec", "check-scenes"])
def test_stdin_dash(cmd, capsys, monkeypatch):
    if cmd in ("fmt", "describe"):
        args, data, same = [cmd, "-"], SPEC.read_text(), [cmd, SPEC]
    elif cmd == "validate":
        args, data, same = [cmd, "-"], SCENES.read_bytes(), [cmd, SCENES]
    elif cmd == "check-spec":
        args, data, same = ["check", "-", SCENES, "--explain"], SPEC.read_text(), ["check", SPEC, SCENES, "--explain"]
    else:
        args, data, same = ["check", SPEC, "-", "--explain"], SCENES.read_bytes(), ["check", SPEC, SCENES, "--explain"]
    want = cli(capsys, *same)
    monkeypatch.setattr("sys.stdin", _Stdin(data))
    assert cli(capsys, *args) == want


@pytest.mark.parametrize(
    "args, stdin, fragments",
    [
        (("check", "missing.spec", SCENES), None, ("missing.spec", "no such file")),
        (("check", SPEC, "missing.json"), None, ("missing.json", "no such file")),
        (("check", "-", SCENES), "DR_N(A, B) |\n", ("<stdin>:1:13:", "expected")),
        (("check", SPEC, "-"), '{"scenes": [{"space": 3}]}', ("<stdin>, scene 0, field 'space'",)),
        (("check", SPEC, "-"), b'{"x": "\xff"}', ("UTF-8",)),
        (("check", SPEC, "-"), "[1, 2,", ("invalid JSON at line 1",)),
        (("check", "-", "-"), "", ("standard input",)),
        (("check", SPEC), None, ("required",)),
        (("check", SPEC, SCENES, "--format", "xml"), None, ("invalid choice",)),
        (("nope",), None, ("invalid choice",)),
        (("validate", SPEC), None, ("invalid JSON",)),
        (("describe", "-"), "EC_Q(A, B)", ("<stdin>:1:1:", "directions")),
    ],
)
def test_errors_exit_2_with_one_line(args, stdin, fragments, capsys, monkeypatch):
    monkeypatch.setattr("sys.stdin", _Stdin(stdin or ""))
    code, out, err = cli(capsys, *args)
    assert code == 2
    assert out == ""
    assert_one_line_error(err, *fragments)


def test_help_and_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    out = capsys.readouterr().out
    assert info.value.code == 0 and "check" in out and "describe" in out
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out.strip() == f"parcc {parcc.__version__}"
    code, out, err = cli(capsys)
    assert code == 2 and out == "" and "Traceback" not in err


def test_console_script_present():
    exe = Path(sys.executable).with_name("parcc")
    if not exe.exists():
        pytest.skip("no console script beside the interpreter")
    r = subprocess.run([str(exe), "fmt", "-"], input=b"EC_S(O,O) | EC_N(O,O)", capture_output=True, timeout=60)
    assert r.returncode == 0 and r.stdout == b"EC_N(O, O) | EC_S(O, O)\n"


# -- in process -----------------------------------------------------------------------------------


def test_check_json_shape(capsys):
    code, out, err = cli(capsys, "check", SPEC, SCENES, "--format", "json")
    assert code == 1 and err == ""
    d = json.loads(out)
    assert set(d) == {"holds", "scenes"} and d["holds"] is False
    assert [s["index"] for s in d["scenes"]] == [0, 1, 2]
    for s in d["scenes"]:
        assert set(s) == {"index", "holds", "violations"}
        assert isinstance(s["index"], int) and isinstance(s["holds"], bool)
        assert s["holds"] == (s["violations"] == [])
        for v in s["violations"]:
            assert set(v) == {"clause", "objects"}
            assert isinstance(v["clause"], str) and all(isinstance(o, str) for o in v["objects"])
    assert d["scenes"][1]["violations"][0] == {"clause": "EC_N(O, O) | EC_S(O, O)", "objects": ["o1", "o2"]}
    # the JSON is the library's CheckResult.to_dict()
    want = parcc.check(parcc.load_spec(SPEC), parcc.load_scenes(SCENES)).to_dict()
    assert d == want


def test_check_json_general_formula(capsys, tmp_path):
    p = tmp_path / "f.spec"
    p.write_text("DR_E(C, O) & !(EC_N(O, O) | EC_S(O, O))\n")
    code, out, _ = cli(capsys, "check", p, SCENES, "--format", "json")
    d = json.loads(out)
    assert code == 1
    assert d["scenes"][0]["violations"] == [{"clause": "!(EC_N(O, O) | EC_S(O, O))", "objects": []}]
    code, out, _ = cli(capsys, "check", p, SCENES, "--explain")
    assert "  !(EC_N(O, O) | EC_S(O, O)): (the scene as a whole)" in out.splitlines()


def test_check_explain_golden(capsys, golden):
    code, out, err = cli(capsys, "check", SPEC, SCENES, "--explain")
    assert code == 1 and err == ""
    golden.check("cli/check_explain.txt", out)


def test_check_text_golden(capsys, golden):
    code, out, _ = cli(capsys, "check", SPEC, SCENES)
    assert code == 1
    golden.check("cli/check.txt", out)


def test_validate_golden(capsys, golden):
    code, out, err = cli(capsys, "validate", SCENES)
    assert code == 1 and err == ""
    golden.check("cli/validate.txt", out)


def test_validate_json(capsys):
    code, out, _ = cli(capsys, "validate", SCENES, "--format", "json")
    d = json.loads(out)
    assert code == 1 and d["ok"] is False
    assert d["scenes"][1]["overlaps"] == [["o1", "c2"]] and d["scenes"][2]["outside"] == ["c2"]
    assert d["scenes"][0] == {"index": 0, "ok": True, "overlaps": [], "outside": [], "classes": {"O": 2, "C": 1}}


def test_validate_clean_exits_0(capsys, tmp_path):
    one = json.loads(SCENES.read_text())["scenes"][0]
    p = tmp_path / "one.json"
    p.write_text(json.dumps([one]))
    code, out, _ = cli(capsys, "validate", p)
    assert code == 0 and out.endswith("0 of 1 scene with problems\n")


def test_fmt_is_canonical_and_stable(capsys, tmp_path):
    code, out, _ = cli(capsys, "fmt", SPEC)
    assert code == 0
    assert out == "EC_N(O, O) | EC_S(O, O)\nDR_E(C, O)\nDR_E(C, O) | EC_N(O, C)\n!EC_W(C, C)\n"
    p = tmp_path / "again.spec"
    p.write_text(out)
    assert cli(capsys, "fmt", p)[1] == out


def test_describe(capsys):
    code, out, _ = cli(capsys, "describe", SPEC)
    assert code == 0
    assert out.splitlines()[:2] == ["Every O is directly north or south of another O, touching it",
                                    "Every C lies east of every O"]


def test_parse_error_in_process(capsys, tmp_path):
    p = tmp_path / "bad.spec"
    p.write_text("DR_N(A, B)\nDR_N(A B)\n")
    code, out, err = cli(capsys, "fmt", p)
    assert code == 2 and out == ""
    assert_one_line_error(err, f"{p}:2:8:", "expected ','")


def test_scene_error_in_process(capsys, tmp_path):
    d = json.loads(SCENES.read_text())
    d["scenes"][2]["objects"][1]["width"] = 0
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(d))
    code, out, err = cli(capsys, "check", SPEC, p)
    assert code == 2 and out == ""
    assert_one_line_error(err, f"{p}, scene 2, object 'o2', field 'width': must be positive")


def test_internal_errors_have_no_traceback(capsys, monkeypatch):
    check_mod = sys.modules["parcc.cli"]  # the command calls the check it imported

    def boom(*a, **k):
        raise RuntimeError("boom")

    monkeypatch.setattr(check_mod, "check", boom)
    monkeypatch.delenv("PARCC_DEBUG", raising=False)
    code, _, err = cli(capsys, "check", SPEC, SCENES)
    assert code == 2 and "Traceback" not in err and "internal error: RuntimeError: boom" in err
    assert err.count("\n") == 1


def test_a_reader_that_goes_away_is_no_success(capsys, monkeypatch):
    """``parcc check ... | true`` exited 0 whatever the verdict: a closed pipe ended the command before its
    verdict, and under ``set -o pipefail`` a failed check then passed."""
    check_mod = sys.modules["parcc.cli"]

    def closed(*a, **k):
        raise BrokenPipeError

    monkeypatch.setattr(check_mod, "check", closed)
    monkeypatch.setattr(sys, "stdout", io.StringIO())
    code, _, _ = cli(capsys, "check", SPEC, SCENES)
    assert code == 141


def test_check_warns_of_a_class_that_no_scene_has(capsys, tmp_path):
    """``DR_W(can, Orange)`` held on every fruit scene (there is no ``can``, only ``Can``) and nothing said so."""
    spec = tmp_path / "s.spec"
    spec.write_text("DR_W(can, Orange)\n")
    fruit = Path(__file__).resolve().parents[1] / "examples" / "fruit" / "demos.json"
    code, out, err = cli(capsys, "check", spec, fruit)
    assert code == 0 and "holds on 8 of 8 scenes" in out
    assert "warning: the specification names can, of which no scene has an object" in err
    spec.write_text("DR_W(Can, Orange)\n")
    code, _, err = cli(capsys, "check", spec, fruit)
    assert "warning" not in err


def test_check_warns_of_an_empty_specification(capsys, tmp_path):
    spec = tmp_path / "s.spec"
    spec.write_text("# nothing yet\n")
    code, _, err = cli(capsys, "check", spec, SCENES)
    assert code == 0 and "warning: the specification has no clause" in err
