"""Parse PARCC text (SPEC.md §5) into the AST, with located errors.

The grammar is ``grammar.lark`` beside this file; a lark ``Transformer`` turns
the parse tree into nodes through the smart constructors, so a parsed formula
is already canonical.

>>> print(parse("EC_S(O,O) or EC_N(O,O)  # stacked\\nDR_E(C, O)"))
EC_N(O, O) | EC_S(O, O)
DR_E(C, O)
>>> parse("DR_N(A, B) |")
Traceback (most recent call last):
...
parcc.errors.ParseError: 1:13: expected a relation such as DR_N or EC_S, '!' or '(', got the end of the text
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import IO, Any, Iterable, Iterator, overload
from typing import Literal as TypingLiteral

from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken

from ..errors import ParseError, UsageError, line_column
from ..limits import check_spec_text
from ..scene import read_text
from .ast import And, Clause, Formula, Literal, Spec, conj, disj, neg

__all__ = ["parse", "parse_spec", "parse_clause", "parse_literal", "literal", "load_spec"]

_DESCRIBE = {
    "RELDIR": "a relation such as DR_N or EC_S",
    "CLASS": "a class name",
    "LPAR": "'('",
    "RPAR": "')'",
    "COMMA": "','",
    "_OR": "'|'",
    "_AND": "'&'",
    "_NOT": "'!'",
    "_NL": "a new line",
    "$END": "the end of the text",
}
_ORDER = ["RELDIR", "_NOT", "LPAR", "CLASS", "COMMA", "RPAR", "_AND", "_OR", "_NL", "$END"]


class _LineJoiner:
    """Post-lexer: a newline separates formulas only at the top level.

    Inside parentheses, after an operator, before the first formula and after
    another newline, it is white space.
    """

    always_accept = ("_NL",)

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        depth = 0
        prev: str | None = None
        pending: Token | None = None
        for tok in stream:
            if tok.type == "_NL":
                if depth > 0 or prev in (None, "_OR", "_AND", "_NOT", "LPAR", "COMMA", "RELDIR", "CLASS"):
                    continue
                pending = tok
                continue
            if pending is not None:
                # An operator at the start of the next line continues the formula.
                if tok.type not in ("_OR", "_AND"):
                    yield pending
                pending = None
            if tok.type == "LPAR":
                depth += 1
            elif tok.type == "RPAR":
                depth -= 1
            prev = tok.type
            yield tok
        if pending is not None:
            yield pending


@lru_cache(maxsize=1)
def _parser() -> Lark:
    grammar = resources.files("parcc.logic").joinpath("grammar.lark").read_text(encoding="utf-8")
    return Lark(grammar, parser="lalr", lexer="basic", postlex=_LineJoiner(), maybe_placeholders=False)


class _ToAst(Transformer[Token, Formula]):
    """Parse tree -> AST nodes, through the smart constructors."""

    def literal(self, c: list[Token]) -> Clause:
        rel = str(c[0])
        return Clause((Literal(rel[:2], rel[3], str(c[2]), str(c[4])),))

    def negation(self, c: list[Formula]) -> Formula:
        return neg(c[0])

    def group(self, c: list[Any]) -> Formula:
        inner: Formula = c[1]  # '(' formula ')'
        return inner

    def or_expr(self, c: list[Formula]) -> Formula:
        return disj(*c)

    def and_expr(self, c: list[Formula]) -> Formula:
        f = conj(*c)
        if isinstance(f, Spec) and len(f.clauses) == 1:
            # "X & X" is X as a scene formula, but not as text: under "!" one relation is the paper's negation,
            # and under "|" one clause joins the per-object reading (SPEC.md §4).  So a conjunction that only
            # repeats itself stays one, and keeps its meaning there; the file's top level drops the repeat.
            return And(tuple(c))
        return f

    def start(self, c: list[Formula]) -> Formula:
        return conj(*c) if c else Spec(())


_TRANSFORMER = _ToAst()


def _expected_text(names: Iterable[str]) -> str:
    given = set(names)
    ordered = [n for n in _ORDER if n in given] + sorted(given - set(_ORDER))
    words = [_DESCRIBE.get(n, repr(n)) for n in ordered]
    if len(words) <= 1:
        return "".join(words) or "something else"
    return ", ".join(words[:-1]) + " or " + words[-1]


def _accepts(prefix: str) -> set[str]:
    """What the grammar accepts after ``prefix`` (which parses without error)."""
    try:
        ip = _parser().parse_interactive(prefix)
        ip.exhaust_lexer()
        return set(ip.accepts())  # type: ignore[no-untyped-call]  # lark leaves accepts() unannotated
    except UnexpectedInput:
        return set()


def _depth(text: str, pos: int) -> int:
    depth = 0
    for line in text[:pos].split("\n"):
        line = line.split("#", 1)[0]
        depth += line.count("(") - line.count(")")
    return depth


def _word_at(text: str, pos: int) -> str:
    if pos >= len(text):
        return "the end of the text"
    ch = text[pos]
    if ch == "\n":
        return "the end of the line"
    if ch.isalnum() or ch == "_":
        end = pos
        while end < len(text) and (text[end].isalnum() or text[end] in "_-"):
            end += 1
        return repr(text[pos:end])
    return repr(ch)


def _strip_tail(text: str) -> str:
    """``text`` without trailing white space, comments and blank lines."""
    lines = text.rstrip().split("\n")
    while len(lines) > 1 and (not lines[-1].strip() or lines[-1].lstrip().startswith("#")):
        lines.pop()
    last = lines[-1]
    if "#" in last:
        last = last[: last.index("#")]
    lines[-1] = last.rstrip()
    return "\n".join(lines)


def _error(text: str, e: UnexpectedInput, filename: str | None) -> ParseError:
    if isinstance(e, UnexpectedToken) and e.token.type != "$END":
        line, col, pos = e.line, e.column, e.token.start_pos
        expected = set(e.expected) - {"_NL"} if e.token.type == "_NL" else set(e.expected)
        if e.token.type == "_NL":
            # A newline here ends the formula too early.
            got = "the end of the line"
        else:
            got = _word_at(text, pos)
    elif isinstance(e, UnexpectedCharacters):
        line, col = e.line, e.column
        pos = len(text) if e.pos_in_stream is None else e.pos_in_stream
        expected = _accepts(text[:pos])
        got = _word_at(text, pos)
    else:  # UnexpectedEOF, or UnexpectedToken at $END
        # Point just past the last word, not at blank or comment lines after it.
        pos = len(_strip_tail(text))
        lines = text[:pos].split("\n")
        line = len(lines)
        col = len(lines[-1]) + 1
        expected = set(getattr(e, "expected", ()) or ())
        got = "the end of the text"
    expected.discard("_NL")
    if "RPAR" in expected and _depth(text, pos) <= 0:
        # LALR look-ahead sets are merged across states; a ')' with nothing open is never right.
        expected.discard("RPAR")
    if not expected:
        expected = {"$END"}
    source_line = text.split("\n")[line - 1] if 0 < line <= text.count("\n") + 1 else ""
    msg = f"expected {_expected_text(expected)}, got {got}"
    if got.startswith("'") and "RELDIR" in expected:
        word = got.strip("'")
        if "_" in word and word.split("_")[0] not in ("DR", "EC"):
            msg += " (the relations are DR and EC)"
        elif word[:3] in ("DR_", "EC_"):
            msg += " (the directions are N, S, E and W)"
    return ParseError(
        msg,
        line=line,
        column=col,
        source_line=source_line.rstrip("\r"),
        expected=tuple(_DESCRIBE.get(n, n) for n in sorted(expected)),
        filename=filename,
    )


def parse(text: str, filename: str | None = None) -> Formula:
    """Parse a specification or a general formula.

    Lines (and ``&``) are joined by conjunction.  Text whose every line is a
    clause gives a :class:`Spec`; other text gives a general formula.
    """
    if not isinstance(text, str):
        raise UsageError(f"parse() takes text, got {type(text).__name__}")
    check_spec_text(text, filename)
    try:
        tree = _parser().parse(text)
        return _TRANSFORMER.transform(tree)
    except UnexpectedInput as e:
        raise _error(text, e, filename) from None
    except RecursionError:  # only when PARCC_MAX_FORMULA_DEPTH was raised too far
        raise ParseError("formula nested too deeply for this Python's stack", line=1, column=1,
                         filename=filename) from None


def parse_spec(text: str, filename: str | None = None) -> Spec:
    """Parse text that must be a CNF specification (one clause per line)."""
    f = parse(text, filename)
    if isinstance(f, Spec):
        return f
    raise ParseError(
        "expected a specification in CNF (one clause of literals joined by '|' per line), "
        "got a general formula",
        line=1,
        column=1,
        source_line=text.split("\n", 1)[0],
        filename=filename,
    )


def parse_clause(text: str) -> Clause:
    """Parse one clause."""
    s = parse_spec(text)
    if len(s.clauses) != 1:
        raise ParseError(f"expected one clause, got {len(s.clauses)}", line=1, column=1, source_line=text)
    return s.clauses[0]


def parse_literal(text: str) -> Literal:
    """Parse one literal, such as ``!EC_N(A, B)``."""
    c = parse_clause(text)
    if len(c.literals) != 1:
        raise ParseError("expected one literal", line=1, column=1, source_line=text)
    return c.literals[0]


def literal(text: str) -> Literal:
    """One literal from its text, e.g. ``literal("!EC_N(A, B)")`` (the same as :func:`parse_literal`)."""
    return parse_literal(text)


def _bad_byte(data: bytes) -> int:
    """The offset of the first byte of ``data`` that is not UTF-8."""
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as e:
        return e.start
    return len(data)


@overload
def load_spec(path: str | Path | IO[str], *, cnf: TypingLiteral[True]) -> Spec: ...


@overload
def load_spec(path: str | Path | IO[str], *, cnf: bool = False) -> Formula: ...


def load_spec(path: str | Path | IO[str], *, cnf: bool = False) -> Formula:
    """Read and parse a specification file (``-`` is standard input); ``cnf``: it must be a CNF (a :class:`Spec`)."""
    try:
        raw, name = read_text(path)
    except Exception as e:  # SceneError from read_text names the file already
        raise ParseError(str(e).split(": ", 1)[-1], line=1, column=1, filename=str(path)) from None
    if isinstance(raw, bytes):
        data = raw
        try:
            # utf-8-sig: files saved by some Windows editors start with a byte-order mark.
            raw = data.decode("utf-8-sig")
        except UnicodeDecodeError as e:
            # where the bad byte is: the lines before it, and the characters of its own line before it
            # (a byte-order mark, which utf-8-sig drops, is no column)
            body = data[3:] if data.startswith(b"\xef\xbb\xbf") else data
            before = body[:_bad_byte(body)].decode("utf-8")
            line, column = line_column(before, len(before))
            raise ParseError(f"not valid UTF-8 (byte {e.start})", line=line, column=column, filename=name) from None
    return parse_spec(raw, name) if cnf else parse(raw, name)
