"""The error hierarchy: every error that ``parcc`` raises for bad input or misuse.

All of them derive from :class:`ParccError`, so a caller (and the CLI) can catch
one class.  Each message names the place: the file, the scene, the object and
the field for scenes; the line and the column for specification text.
"""

from __future__ import annotations

__all__ = [
    "ParccError",
    "ParseError",
    "SceneError",
    "InferenceError",
    "BudgetExceeded",
    "PlanError",
    "UsageError",
    "MissingDependency",
    "line_column",
]


def line_column(text: str, offset: int) -> tuple[int, int]:
    r"""The 1-based line and column (in characters) of the character at ``offset`` of ``text``, as every located
    message gives them.

    >>> line_column("ab\ncd", 4)
    (2, 2)
    """
    head = text[:offset]
    return head.count("\n") + 1, offset - (head.rfind("\n") + 1) + 1


class ParccError(Exception):
    """Base class of every error raised by ``parcc`` for bad input or misuse."""


class UsageError(ParccError):
    """A call that makes no sense, such as an option out of its range."""


class MissingDependency(UsageError):
    """An optional package that one part of ``parcc`` needs is not installed.

    The message names the extra that installs it (``pip install 'parcc[png]'``);
    the command line reports it as bad usage (exit 2), without a traceback.
    """

    def __init__(self, package: str, extra: str, what: str) -> None:
        self.package = package
        self.extra = extra
        super().__init__(f"{what} needs {package}, which is not installed: pip install 'parcc[{extra}]'")


class ParseError(ParccError):
    """Specification text that does not follow the grammar (SPEC.md §5).

    ``str(err)`` is one located line; :meth:`pretty` adds the source line with
    a caret under the offending column.
    """

    def __init__(
        self,
        message: str,
        *,
        line: int,
        column: int,
        source_line: str = "",
        expected: tuple[str, ...] = (),
        filename: str | None = None,
    ) -> None:
        self.message = message
        self.line = line
        self.column = column
        self.source_line = source_line
        self.expected = expected
        self.filename = filename
        super().__init__(self._located())

    def _located(self) -> str:
        where = f"{self.filename}:" if self.filename else ""
        return f"{where}{self.line}:{self.column}: {self.message}"

    def with_filename(self, filename: str) -> "ParseError":
        """The same error, naming the file it came from."""
        return ParseError(
            self.message,
            line=self.line,
            column=self.column,
            source_line=self.source_line,
            expected=self.expected,
            filename=filename,
        )

    def pretty(self) -> str:
        """The located message, the source line, and a caret under the column."""
        caret = " " * (max(self.column, 1) - 1) + "^"
        return f"{self._located()}\n    {self.source_line}\n    {caret}"


class SceneError(ParccError):
    """A scene file or scene value that is not valid (SPEC.md §1).

    The attributes say where: ``filename``, ``scene`` (index), ``obj`` (the
    object's id, or its index), ``field``.
    """

    def __init__(
        self,
        message: str,
        *,
        filename: str | None = None,
        scene: int | None = None,
        obj: str | int | None = None,
        field: str | None = None,
    ) -> None:
        self.message = message
        self.filename = filename
        self.scene = scene
        self.obj = obj
        self.field = field
        super().__init__(self._located())

    def _located(self) -> str:
        parts = []
        if self.filename:
            parts.append(self.filename)
        if self.scene is not None:
            parts.append(f"scene {self.scene}")
        if self.obj is not None:
            parts.append(f"object {self.obj!r}" if isinstance(self.obj, str) else f"object #{self.obj}")
        if self.field is not None:
            parts.append(f"field {self.field!r}")
        where = ", ".join(parts)
        return f"{where}: {self.message}" if where else self.message

    def with_filename(self, filename: str) -> "SceneError":
        """The same error, naming the file it came from."""
        return SceneError(self.message, filename=filename, scene=self.scene, obj=self.obj, field=self.field)


class InferenceError(ParccError):
    """Inference inputs that cannot be used (no demonstrations, mismatched spaces, …).

    ``source``: which input the error is about, when it is one of them (``"demos"`` or ``"nonspec"``), so
    that a caller that read it from a file can name the file (the library reads scenes, not files).
    """

    def __init__(self, message: str = "", *, source: str | None = None) -> None:
        super().__init__(message)
        self.source = source


class BudgetExceeded(InferenceError):
    """A template that allows more candidate clauses than the search may consider.

    ``total`` is the number of candidate clauses the template allows, ``budget``
    the most that may be considered; ``template`` and ``max_length`` say which
    search it was, so a caller can name its own setting without reading the text.
    """

    def __init__(self, *, total: int, budget: int, template: str, max_length: int) -> None:
        self.total = total
        self.budget = budget
        self.template = template
        self.max_length = max_length
        super().__init__(
            f"the template '{template}' allows {total:,} candidate clauses of length up to {max_length}, "
            f"over the budget of {budget:,}: use a narrower template (--template paper or strict), "
            f"a smaller --max-length, or raise --budget"
        )


class PlanError(ParccError):
    """Planner inputs that cannot be used (an unknown class, a bad inventory, …).

    An infeasible plan is *not* an error: it is a result with status
    ``infeasible``.  ``reason`` is what is wrong; ``advice``, when there is
    any, what a command-line user can do about it (``--resolution``), which a
    caller without that option leaves out.
    """

    def __init__(self, reason: str = "", advice: str | None = None) -> None:
        super().__init__(f"{reason}; {advice}" if advice else reason)
        self.reason, self.advice = reason, advice
