"""Regressions found while testing the foundation (issue 2)."""

from __future__ import annotations

import pytest

from parcc import ParseError, describe, load_scenes, load_spec, loads_scenes, parse


def test_eof_error_points_after_the_last_word_not_at_a_trailing_blank_line():
    # Was 3:1 with an empty source line and a caret under nothing.
    with pytest.raises(ParseError) as info:
        parse("DR_N(A,B)\nDR_N(A,\n\n# trailing comment\n")
    e = info.value
    assert (e.line, e.column, e.source_line) == (2, 8, "DR_N(A,")


def test_nested_english_is_not_capitalised_mid_sentence():
    # Was "It is not the case that (Every A ...)".
    s = describe(parse("!(DR_N(A, B) | EC_S(A, C))"))
    assert s == "It is not the case that (every A lies north of every B, or is directly south of a C, touching it)"


def test_byte_order_mark_is_accepted(tmp_path):
    # Was "invalid JSON at line 1, column 1: Unexpected UTF-8 BOM" and a parse error on U+FEFF.
    p = tmp_path / "s.json"
    p.write_bytes(b"\xef\xbb\xbf" + b'{"space": {"xmin": 0, "ymin": 0, "xmax": 4, "ymax": 4}, "objects": []}')
    assert len(load_scenes(p)) == 1
    q = tmp_path / "s.spec"
    q.write_bytes("\ufeffDR_N(A, B)\n".encode())
    assert load_spec(q) == parse("DR_N(A, B)")
    assert loads_scenes(b"\xef\xbb\xbf[]") == []


def test_disjunction_with_the_empty_spec_is_true():
    # Was Or((clause, Spec(()))), printed as "DR_N(A, B) | " which does not parse.
    from parcc import Spec, disj, holds, to_text
    from parcc.scene import Scene, Space

    f = disj(parse("DR_N(A, B)"), Spec(()))
    assert f == Spec(()) and to_text(f) == ""
    assert holds(f, Scene(Space(0, 0, 1, 1), ()))


@pytest.mark.parametrize("name", ["and", "or", "not", "DR_N", "EC_W"])
def test_reserved_words_are_refused_as_class_names(name):
    # Was accepted by Literal(), printed as e.g. "DR_N(and, B)", which does not parse.
    from parcc import Literal, UsageError

    with pytest.raises(UsageError, match="reserved"):
        Literal("DR", "N", name, "B")
    with pytest.raises(ParseError):
        parse(f"DR_N({name}, B)")
    # near misses are ordinary names
    Literal("DR", "N", name + "x", "B")
    Literal("DR", "N", name.upper() if name.islower() else name.lower(), "B")
