"""The AST, the parser and the printer (SPEC.md §5): round trips and located errors."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from parcc import And, Clause, Literal, Not, Or, ParseError, Spec, UsageError, clause, conj, disj, neg, parse, spec
from parcc.logic.parser import load_spec, parse_clause, parse_literal, parse_spec
from parcc.logic.printer import to_text
from parcc.testing import clauses, formulas, literals, scenes, specs

DRN = Literal("DR", "N", "A", "B")
ECS = Literal("EC", "S", "A", "A")

# -- round trips -------------------------------------------------------------------------


@given(specs())
def test_spec_round_trip(f):
    assert parse(to_text(f)) == f


@given(clauses())
def test_clause_round_trip(c):
    assert parse(to_text(c)) == spec(c)
    assert parse_clause(to_text(c)) == c


@given(literals())
def test_literal_round_trip(l):
    assert parse_literal(str(l)) == l
    assert parse(to_text(l)) == spec(l)


@given(formulas())
def test_formula_round_trip(f):
    text = to_text(f)
    g = parse(text)
    assert g == (spec(f) if isinstance(f, Clause) else f), text


@given(formulas())
def test_printing_is_idempotent(f):
    once = to_text(parse(to_text(f)))
    assert once == to_text(f)
    assert to_text(parse(once)) == once


@given(formulas())
def test_spellings_are_equivalent(f):
    text = to_text(f)
    words = text.replace("|", " or ").replace("&", " and ").replace("!", " not ")
    symbols = text.replace("|", "∨").replace("&", "∧").replace("!", "¬")
    assert parse(words) == parse(symbols) == parse(text)


# -- canonical forms ---------------------------------------------------------------------


def test_clause_is_a_sorted_set():
    a, b = Literal("EC", "S", "O", "O"), Literal("EC", "N", "O", "O")
    assert clause(a, b) == clause(b, a, b, a)
    assert [str(l) for l in clause(a, b)] == ["EC_N(O, O)", "EC_S(O, O)"]
    # related class, kind (DR before EC), target, direction, positive before negated
    lits = [Literal("EC", "N", "B", "A"), Literal("DR", "W", "A", "C"), ~Literal("DR", "E", "A", "B"),
            Literal("DR", "E", "A", "B"), Literal("EC", "E", "A", "A")]
    assert to_text(clause(lits)) == "DR_E(A, B) | !DR_E(A, B) | DR_W(A, C) | EC_E(A, A) | EC_N(B, A)"


def test_spec_keeps_order_without_repeats():
    c1, c2 = clause(DRN), clause(ECS)
    assert spec(c2, c1, c2).clauses == (c2, c1)


def test_smart_constructors():
    c = clause(DRN)
    assert neg(c) == clause(~DRN)                 # paper negation of one class relation
    assert neg(neg(clause(DRN, ECS))) == clause(DRN, ECS)
    assert isinstance(neg(clause(DRN, ECS)), Not)
    assert conj(c, clause(ECS)) == spec(c, clause(ECS))
    assert disj(c, clause(ECS)) == clause(DRN, ECS)
    n = neg(clause(DRN, ECS))
    assert isinstance(conj(c, n), And) and isinstance(disj(spec(c, clause(ECS)), n), Or)
    with pytest.raises(UsageError):
        Not(clause(DRN))
    with pytest.raises(UsageError):
        Clause(())


@pytest.mark.parametrize("bad", [("XX", "N", "A", "B"), ("DR", "Q", "A", "B"), ("DR", "N", "1A", "B"),
                                 ("DR", "N", "A", "")])
def test_literal_validation(bad):
    with pytest.raises(UsageError):
        Literal(*bad)


def test_printer_examples():
    assert to_text(parse("!( EC_N(A,B) | DR_S(A,C) ) & DR_N(A,B)")) == "!(DR_S(A, C) | EC_N(A, B))\nDR_N(A, B)"
    assert to_text(parse("EC_S(O,O)|EC_N(O,O)")) == "EC_N(O, O) | EC_S(O, O)"
    assert to_text(parse("(DR_N(A,B) & DR_S(A,C)) | !(DR_N(A,B) | EC_N(A,C))")) == \
        "(DR_N(A, B) & DR_S(A, C)) | !(DR_N(A, B) | EC_N(A, C))"


# -- accepted syntax ---------------------------------------------------------------------


def test_comments_blank_lines_and_spellings():
    text = """
# the fruit box

DR_N(Apple, WallS)   # inside the box
EC_N(Orange, Orange) ∨ EC_S(Orange, Orange)

¬DR_E(Can, Orange) ∧ DR_S(Apple, WallN)
(EC_W(Apple, WallE) or EC_W(Apple, Apple)) and not EC_N(Can, Can)
"""
    f = parse(text)
    assert isinstance(f, Spec)
    assert to_text(f).splitlines() == [
        "DR_N(Apple, WallS)",
        "EC_N(Orange, Orange) | EC_S(Orange, Orange)",
        "!DR_E(Can, Orange)",
        "DR_S(Apple, WallN)",
        "EC_W(Apple, Apple) | EC_W(Apple, WallE)",
        "!EC_N(Can, Can)",
    ]


def test_precedence_not_and_or():
    # ! binds tightest, then &, then |.
    f = parse("DR_N(A,B) | DR_S(A,B) & DR_E(A,B)")
    assert f == disj(clause(DRN), conj(clause(Literal("DR", "S", "A", "B")), clause(Literal("DR", "E", "A", "B"))))


def test_newlines_inside_parentheses_and_after_operators():
    one = parse("(DR_N(A, B) |\n   DR_S(A, B))\nEC_N(A, A)")
    two = parse("(\n  DR_N(A, B)\n  | DR_S(A, B)\n)\n\nEC_N(A, A)")
    three = parse("DR_N(A, B)\n  | DR_S(A, B)\nEC_N(A, A)")
    assert one == two == three == parse("DR_N(A,B) | DR_S(A,B)\nEC_N(A,A)")
    assert len(one.clauses) == 2


def test_empty_text_is_the_empty_spec():
    assert parse("") == parse("# nothing\n\n   \n") == Spec(())
    assert to_text(Spec(())) == ""


def test_reserved_words_are_not_class_names():
    with pytest.raises(ParseError):
        parse("DR_N(and, B)")
    assert parse("DR_N(andy, B)") == spec(Literal("DR", "N", "andy", "B"))
    assert parse("DR_N(A-1, b_2)") == spec(Literal("DR", "N", "A-1", "b_2"))


@given(st.text(max_size=12))
def test_formula_name_gives_a_name_a_formula_can_hold(name):
    """Every text becomes a class name that a literal takes, prints and reads back; a name that already is
    one stays as it is (the importers' cleaning, and the name inference suggests)."""
    from parcc.logic.ast import formula_name
    new = formula_name(name)
    lit = Literal("DR", "N", new, "B")
    assert parse(to_text(spec(lit))) == spec(lit)
    assert formula_name(new) == new
    for word in ("and", "or", "not", "DR_N", "EC_W"):
        assert formula_name(word) == word + "_"


def test_parse_spec_rejects_general_formulas():
    with pytest.raises(ParseError, match="CNF"):
        parse_spec("!(DR_N(A,B) | DR_S(A,B))")
    with pytest.raises(ParseError):
        parse_literal("DR_N(A,B) | DR_S(A,B)")
    with pytest.raises(ParseError):
        parse_clause("DR_N(A,B)\nDR_S(A,B)")


# -- errors --------------------------------------------------------------------------------


def _err(text, filename=None) -> ParseError:
    with pytest.raises(ParseError) as info:
        parse(text, filename)
    return info.value


@pytest.mark.parametrize(
    "text, line, column, expected, got",
    [
        ("DR_N(A, B) |", 1, 13, "a relation such as DR_N or EC_S", "the end of the text"),
        ("DR_N(A B)", 1, 8, "','", "'B'"),
        ("DR_N(A,B)\n  & EC_Q(A,B)", 2, 5, "a relation", "'EC_Q'"),
        ("(DR_N(A,B)", 1, 11, "')'", "the end of the text"),
        ("DR_N(A,B))", 1, 10, "the end of the text", "')'"),
        ("DR_N(A,B) DR_S(A,B)", 1, 11, "'&', '|'", "'DR_S'"),
        ("# comment\nDR_N(A,B) @", 2, 11, "'&'", "'@'"),
        ("DR_N(and,B)", 1, 6, "a class name", "'and'"),
        ("XX_N(A,B)", 1, 1, "a relation", "'XX_N'"),
        # at the end of the text the caret sits after the last word, not on trailing comments
        ("(DR_N(A,B) # open\n# more\n\n", 1, 11, "')'", "the end of the text"),
    ],
)
def test_error_location_and_expectation(text, line, column, expected, got):
    e = _err(text)
    assert (e.line, e.column) == (line, column)
    assert "expected " in e.message and expected in e.message
    assert e.message.endswith(f"got {got}") or f"got {got} (" in e.message
    assert e.expected
    assert str(e).startswith(f"{line}:{column}: ")
    src, caret = e.pretty().split("\n")[1:]
    assert src.strip() == text.split("\n")[line - 1].strip()
    assert caret.index("^") - 4 == column - 1


def test_error_hints():
    assert "the directions are N, S, E and W" in str(_err("DR_X(A,B)"))
    assert "the relations are DR and EC" in str(_err("XX_N(A,B)"))


def test_error_names_the_file(tmp_path):
    p = tmp_path / "bad.spec"
    p.write_text("DR_N(A,B)\nDR_N(A,\n")
    with pytest.raises(ParseError) as info:
        load_spec(p)
    assert str(info.value).startswith(f"{p}:2:8: ")
    assert _err("DR_N(", "x.spec").filename == "x.spec"


def test_load_spec_errors(tmp_path):
    with pytest.raises(ParseError, match="no such file"):
        load_spec(tmp_path / "missing.spec")
    p = tmp_path / "latin1.spec"
    p.write_bytes(b"DR_N(A\xe9, B)")
    with pytest.raises(ParseError, match="UTF-8"):
        load_spec(p)
    # the bad byte's own line and column, not 1:1 (after a byte-order mark and a character of two bytes)
    p.write_bytes(b"\xef\xbb\xbfDR_N(A, B)\nDR_S(\xc3\xa9A, B) | EC_N(\xff, B)\n")
    with pytest.raises(ParseError) as info:
        load_spec(p)
    assert (info.value.line, info.value.column) == (2, 20) and "not valid UTF-8" in str(info.value)


def test_parse_rejects_non_text():
    with pytest.raises(UsageError):
        parse(b"DR_N(A,B)")  # type: ignore[arg-type]


# -- the docstring examples of the foundation modules ---------------------------------------

import doctest  # noqa: E402
import importlib  # noqa: E402


@pytest.mark.parametrize("name", [
    "parcc", "parcc.geometry", "parcc.scene", "parcc.check", "parcc.testing",
    "parcc.logic.ast", "parcc.logic.parser", "parcc.logic.printer", "parcc.logic.semantics",
    "parcc.logic.vector", "parcc.logic.nl",
])
def test_docstring_examples(name):
    mod = importlib.import_module(name)
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


def test_windows_line_endings():
    assert parse("DR_N(A,B)\r\nDR_S(A,B)\r\n") == parse("DR_N(A,B)\nDR_S(A,B)\n")
    e = _err("DR_N(A,B)\r\nDR_S(A B)\r\n")
    assert (e.line, e.column, e.source_line) == (2, 8, "DR_S(A B)")


@given(literals())
def test_a_literal_without_a_target_has_the_value_it_says(lit):
    """Literal.without_target is the evaluator's reading for an object whose scene has no other target."""
    from parcc import Box, Scene, Space
    from parcc.logic.semantics import literal_holds

    a = Box("a", lit.related, 5.0, 5.0, 1.0, 1.0)
    alone = Scene(Space(0, 0, 10, 10), (a,))
    assert bool(literal_holds(lit, a, alone)) == lit.without_target


@given(literals(), literals(), scenes(min_objects=0, max_objects=5))
def test_a_conjunction_that_repeats_itself_keeps_its_meaning(x, y, scene):
    """``X & X`` was read as ``X``: under ``!`` that made the paper's negation of X, and under ``|`` it joined
    the per-object clause, so two texts of one formula got different verdicts."""
    from parcc import holds

    both = f"{x} & {x}"
    assert holds(parse(f"!({both})"), scene) == (not holds(parse(str(x)), scene))
    assert holds(parse(f"({both}) | {y}"), scene) == (holds(parse(str(x)), scene) or holds(parse(str(y)), scene))
    assert holds(parse(both), scene) == holds(parse(str(x)), scene)
    for text in (f"!({both})", f"({both}) | {y}"):
        assert parse(to_text(parse(text))) == parse(text)
    assert to_text(parse(both)) == to_text(parse(str(x)))   # at the top level the repeat goes
