"""English (issue 2 item 5): required sentences, golden files and coverage."""

from __future__ import annotations

import pytest
from hypothesis import given

from conftest import GOLDEN, bench_cases
from parcc import describe, describe_lines, parse
from parcc.cli import main
from parcc.geometry import DIRECTIONS, KINDS
from parcc.logic import nl
from parcc.testing import formulas, specs


@pytest.mark.parametrize(
    "text, sentence",
    [
        ("EC_N(O, O) | EC_S(O, O)", "Every O is directly north or south of another O, touching it"),
        ("DR_E(C, O)", "Every C lies east of every O"),
        ("!DR_E(C, O)", "No C lies east of every O"),
        ("!EC_W(Can, WallE)", "No Can is directly west of a WallE, touching it"),
        ("EC_N(Nut, Bolt)", "Every Nut is directly north of a Bolt, touching it"),
        # EC_S(R, WallN) puts R below the wall: the phrase says where R is, not a side of R (issue 17).
        ("EC_S(R, WallN)", "Every R is directly south of a WallN, touching it"),
        ("DR_N(R, G) | !EC_S(R, WallN)",
         "Every R lies north of every G, or is not directly south of any WallN, touching it"),
        ("EC_W(Apple, Apple) | EC_W(Apple, WallE)",
         "Every Apple is directly west of another Apple, touching it, or is directly west of a WallE, touching it"),
        ("EC_N(Apple, Orange)", "Every Apple is directly north of an Orange, touching it"),
        ("DR_N(O, O)", "Every O lies north of every other O"),
        ("DR_E(C, O) | EC_N(O, C)",
         "Either every C lies east of every O, or every O is directly north of a C, touching it"),
    ],
)
def test_sentences(text, sentence):
    assert describe(parse(text)) == sentence
    f = parse(text)
    assert describe(f.clauses[0]) == sentence
    if len(f.clauses[0].literals) == 1:
        assert describe(f.clauses[0].literals[0]) == sentence


def test_tables_cover_every_relation():
    assert set(nl.DIRECTION_WORDS) == set(DIRECTIONS)
    assert set(nl.RELATION_PHRASES) == {(k, n) for k in KINDS for n in (False, True)}


def test_nested_parts_are_not_capitalised():
    s = describe(parse("!(DR_N(A,B) | DR_S(A,C)) & DR_N(A,B)"))
    assert s == ("All of: (it is not the case that (every A lies north of every B or lies south of every C)); "
                 "(every A lies north of every B)")


@given(specs(("A", "Orange")))
def test_one_sentence_per_clause(f):
    lines = describe_lines(f)
    assert len(lines) == len(f.clauses)
    for line, c in zip(lines, f.clauses, strict=True):
        assert line[0].isupper() and "\n" not in line and "{" not in line
        for cls in c.related_classes:
            assert cls in line


@given(formulas())
def test_any_formula_has_a_sentence(f):
    s = describe(f)
    assert s and s[0].isupper() and "\n" not in s


def _describe_cli(path, capsys) -> str:
    assert main(["describe", str(path)]) == 0
    out = capsys.readouterr()
    assert out.err == ""
    return out.out


@pytest.mark.parametrize("case", bench_cases() or ["(no data)"])
def test_describe_bench_golden(case, bench_dir, capsys, golden):
    out = _describe_cli(bench_dir / case / "gt.spec", capsys)
    spec = parse((bench_dir / case / "gt.spec").read_text())
    assert len(out.splitlines()) == len(spec.clauses)
    golden.check(f"describe/{case}.txt", out)


@pytest.mark.parametrize("name", ["own", "formulas"])
def test_describe_own_golden(name, capsys, golden):
    path = GOLDEN / "describe" / f"{name}.spec"
    out = _describe_cli(path, capsys)
    assert len(out.splitlines()) == len(describe_lines(parse(path.read_text())))
    golden.check(f"describe/{name}.txt", out)
