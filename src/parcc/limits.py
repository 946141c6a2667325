"""Limits on input size, so that absurd inputs are refused, not crashed on.

Each limit has a default and an environment variable that overrides it; a
refusal names the limit, the value seen and how to raise it.  The checks are
small functions that the loaders call:

- :func:`check_text` before a scenes file is parsed (size and JSON nesting);
- :func:`check_scene_count` and :func:`check_object_count` while it is read;
- :func:`check_spec_text` before specification text is parsed (size and
  formula nesting, which the parser's tree transformer walks recursively).

Nesting is measured by scanning the text, without recursion, so that a file of
100,000 ``[`` is refused in linear time instead of exhausting the stack.

>>> check_object_count(10, "f.json", 0)
>>> import os; os.environ["PARCC_MAX_OBJECTS"] = "5"
>>> check_object_count(10, "f.json", 0)
Traceback (most recent call last):
...
parcc.errors.SceneError: f.json, scene 0: 10 objects is over the limit of 5 objects per scene (set PARCC_MAX_...)
>>> del os.environ["PARCC_MAX_OBJECTS"]
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

from .errors import ParseError, SceneError, UsageError, line_column

__all__ = [
    "Limit",
    "LIMITS",
    "limit",
    "check_text",
    "check_size",
    "check_json_depth",
    "json_depth",
    "check_scene_count",
    "check_object_count",
    "check_spec_text",
]


@dataclass(frozen=True, slots=True)
class Limit:
    """A named limit: its default, the variable that overrides it, its unit."""

    name: str
    default: int
    env: str
    unit: str

    def value(self) -> int:
        """The limit in force: ``$env`` if set, else the default."""
        raw = os.environ.get(self.env)
        if raw is None or raw.strip() == "":
            return self.default
        try:
            v = int(raw.strip().replace("_", ""))
        except ValueError:
            raise UsageError(f"{self.env}={raw!r}: must be a whole number ({self.unit})") from None
        if v < 1:
            raise UsageError(f"{self.env}={raw!r}: must be at least 1 ({self.unit})")
        return v

    def refusal(self, what: str) -> str:
        """``<what> is over the limit of N <unit> (set ENV to raise it)``."""
        return f"{what} is over the limit of {self.value():,} {self.unit} (set {self.env} to raise it)"


#: Every limit, by name.  The defaults are far above any real study or
#: benchmark (the largest benchmark scene has tens of objects; 10,000-object
#: scenes load and check in seconds) and far below what exhausts memory.
LIMITS: dict[str, Limit] = {
    lim.name: lim
    for lim in (
        Limit("file_bytes", 64 * 1024 * 1024, "PARCC_MAX_FILE_BYTES", "bytes per input file"),
        Limit("json_depth", 64, "PARCC_MAX_JSON_DEPTH", "levels of JSON nesting"),
        Limit("scenes", 100_000, "PARCC_MAX_SCENES", "scenes per file"),
        Limit("objects", 100_000, "PARCC_MAX_OBJECTS", "objects per scene"),
        Limit("spec_bytes", 1024 * 1024, "PARCC_MAX_SPEC_BYTES", "bytes of specification text"),
        # lark's Transformer recurses once per level; Python's default stack
        # gives out near 300 levels of '!(' — stay well below.
        Limit("formula_depth", 100, "PARCC_MAX_FORMULA_DEPTH", "levels of '(' and '!' in a formula"),
    )
}


def limit(name: str) -> int:
    """The value in force of the limit ``name`` (a key of :data:`LIMITS`)."""
    return LIMITS[name].value()


# ------------------------------------------------------------------------------
# Scenes files


def check_size(n_bytes: int, filename: str | None = None) -> None:
    """Refuse an input file over ``PARCC_MAX_FILE_BYTES``."""
    lim = LIMITS["file_bytes"]
    if n_bytes > lim.value():
        raise SceneError(lim.refusal(f"{n_bytes:,} bytes"), filename=filename)


_TOKENS = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"?|[\[\]{}]', re.DOTALL)


def json_depth(text: str | bytes, stop: int | None = None) -> tuple[int, int]:
    """The deepest nesting of ``[``/``{`` outside JSON strings, and the offset
    where it was first reached.  With ``stop``, the scan ends as soon as the
    depth exceeds it.

    >>> json_depth('{"a": [1, "[[[", {"b": []}]}')
    (4, 23)
    """
    data = text.encode("utf-8", "surrogatepass") if isinstance(text, str) else text
    depth = deepest = where = 0
    # Only strings and brackets are visited (the regex skips everything else
    # in C).  A byte scan is exact: '"', '\\', '[', ']', '{', '}' never occur
    # inside a multi-byte UTF-8 sequence.  An unterminated string runs to the
    # end, as it would for a JSON parser.
    for m in _TOKENS.finditer(data):
        c = data[m.start()]
        if c == 0x5B or c == 0x7B:  # [ {
            depth += 1
            if depth > deepest:
                deepest, where = depth, m.start()
                if stop is not None and deepest > stop:
                    break
        elif c == 0x5D or c == 0x7D:  # ] }
            depth -= 1
    return deepest, where


def _line_col(data: bytes, offset: int) -> tuple[int, int]:
    """1-based line and column (in characters) of a byte offset."""
    head = data[:offset].decode("utf-8", "replace")
    return line_column(head, len(head))


def check_json_depth(text: str | bytes, filename: str | None = None) -> None:
    """Refuse JSON nested deeper than ``PARCC_MAX_JSON_DEPTH``."""
    lim = LIMITS["json_depth"]
    cap = lim.value()
    data = text.encode("utf-8", "surrogatepass") if isinstance(text, str) else text
    deepest, where = json_depth(data, stop=cap)
    if deepest > cap:
        line, col = _line_col(data, where)
        raise SceneError(
            lim.refusal(f"JSON nesting at line {line}, column {col}"),
            filename=filename,
        )


def check_text(text: str | bytes, filename: str | None = None) -> None:
    """Size and nesting checks for scenes JSON text, before it is parsed."""
    size = len(text) if isinstance(text, bytes) else len(text.encode("utf-8", "surrogatepass"))
    check_size(size, filename)
    check_json_depth(text, filename)


def check_scene_count(n: int, filename: str | None = None) -> None:
    """Refuse a file of more than ``PARCC_MAX_SCENES`` scenes."""
    lim = LIMITS["scenes"]
    if n > lim.value():
        raise SceneError(lim.refusal(f"{n:,} scenes"), filename=filename)


def check_object_count(n: int, filename: str | None = None, scene: int | None = None) -> None:
    """Refuse a scene of more than ``PARCC_MAX_OBJECTS`` objects."""
    lim = LIMITS["objects"]
    if n > lim.value():
        raise SceneError(lim.refusal(f"{n:,} objects"), filename=filename, scene=scene, field=None)


# ------------------------------------------------------------------------------
# Specification text


def check_spec_text(text: str, filename: str | None = None) -> None:
    """Size and nesting checks for specification text, before it is parsed.

    Nesting counts open ``(`` (outside comments) plus the ``!`` in front of
    them; a literal's own parentheses are one level.
    """
    size = len(text.encode("utf-8", "surrogatepass"))
    lim = LIMITS["spec_bytes"]
    if size > lim.value():
        raise ParseError(lim.refusal(f"{size:,} bytes"), line=1, column=1, filename=filename)
    dlim = LIMITS["formula_depth"]
    cap = dlim.value()
    depth = 0
    nots = 0  # '!' since the last '(' : each is a level of the tree too
    stack: list[int] = []
    line, col = 1, 0
    in_comment = False
    for ch in text:
        col += 1
        if ch == "\n":
            line, col, in_comment = line + 1, 0, False
            continue
        if in_comment:
            continue
        if ch == "#":
            in_comment = True
        elif ch == "!":
            nots += 1
        elif ch == "(":
            stack.append(nots)
            depth += 1 + nots
            nots = 0
        elif ch == ")":
            if stack:
                depth -= 1 + stack.pop()
            nots = 0
        elif ch in "|&,":
            nots = 0
        if depth + nots > cap:
            raise ParseError(
                dlim.refusal("the nesting here"),
                line=line,
                column=max(col, 1),
                source_line=text.split("\n")[line - 1][:200],
                filename=filename,
            )
