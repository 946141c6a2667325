"""One error shape for every 4xx answer of the studio's API.

Every refusal, whether FastAPI's own request validation, the library's located
errors (:class:`~parcc.errors.SceneError`, :class:`~parcc.errors.ParseError`),
the study's rules or the access checks, answers with the same body::

    {"detail": [{"loc": ["body", "scene", "objects", 1, "width"],
                 "msg": "scene: object 'r1', field 'width': must be positive, got -2",
                 "type": "invalid_scene"}]}

This is the shape FastAPI uses for its validation errors, so clients written
for FastAPI's ``HTTPValidationError`` keep working; here it is used for every
status.  ``loc`` is where (``body``, ``path``, ``query`` or ``header`` and then
the field path), ``msg`` is a sentence that names the place itself (it can be
shown as it is), ``type`` is a machine-readable code.  Errors in
specification text add ``line`` and ``column``.

>>> body = problem_body(404, "no such session", loc=("path", "id"))
>>> body["detail"][0]["type"], body["detail"][0]["loc"]
('not_found', ['path', 'id'])
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from fastapi import HTTPException
from pydantic import BaseModel, ConfigDict, Field

from ..errors import BudgetExceeded, ParccError, ParseError, SceneError, line_column

__all__ = [
    "ErrorItem", "Error", "CODES", "problem", "problem_body", "validation_items",
    "not_json", "parcc_error_items", "responses",
]

#: The codes of ``type`` that the studio itself sets; FastAPI's request
#: validation adds pydantic's own (``missing``, ``string_too_short``, ``json_invalid``, …).
CODES: dict[str, str] = {
    "bad_request": "the request could not be read (400): a body that is not UTF-8 JSON, a bad Content-Length",
    "unauthorized": "no bearer token (401)",
    "forbidden": "a token that does not give access (403), or the admin endpoints disabled",
    "not_found": "no such session (404), no such path, or no session with this participant code",
    "method_not_allowed": "the path does not take this method (405); the Allow header lists those it takes",
    "conflict": "a step asked for before the step it needs (409): "
    "inference or a comparison before enough demonstrations, a rating before the comparison",
    "duplicate_participant": "a second study session for the same participant id (409)",
    "body_too_large": "the body is over limits.max_body_bytes (413)",
    "too_deep": "the body is nested deeper than limits.max_json_depth (422)",
    "limit": "a value over a limit of the studio's config (422); the message names the key",
    "invalid_scene": "a scene the library refuses (422), located as parcc.scene locates it",
    "invalid_spec": "specification text that does not parse (422), with line and column",
    "running": "an inference of this session is already running (409): one at a time per session",
    "cancelled": "the inference was cancelled by POST .../infer/cancel (409); nothing was stored",
    "budget": "inference settings that allow more candidate clauses than the studio's budget (409: for the "
    "session's stored demonstrations)",
    "unconfirmed": "a specification answer with no rule, or naming a class the environment does not have, "
    "without confirmed: true (422)",
    "invalid_value": "a value the study or the library refuses (422)",
}

_STATUS_CODE = {400: "bad_request", 401: "unauthorized", 403: "forbidden", 404: "not_found", 405: "method_not_allowed",
                409: "conflict", 413: "body_too_large", 422: "invalid_value"}


class ErrorItem(BaseModel):
    """One located error."""

    model_config = ConfigDict(extra="forbid")
    loc: list[str | int] = Field(
        description="where: 'body', 'path', 'query' or 'header', then the field path (may be empty)"
    )
    msg: str = Field(description="what is wrong, as a sentence that names the place")
    type: str = Field(description="a machine-readable code: " + "; ".join(f"'{k}': {v}" for k, v in CODES.items())
                      + "; FastAPI's request validation adds pydantic's codes")
    line: int | None = Field(default=None, description="for specification text: the line of the error (1-based)")
    column: int | None = Field(default=None, description="for specification text: the column of the error (1-based)")


class Error(BaseModel):
    """The body of every 4xx answer: one or more located errors."""

    model_config = ConfigDict(extra="forbid")
    detail: list[ErrorItem] = Field(min_length=1)


def _item(
    loc: Iterable[str | int], msg: str, type: str, line: int | None = None, column: int | None = None
) -> dict[str, Any]:
    d: dict[str, Any] = {"loc": list(loc), "msg": msg, "type": type}
    if line is not None:
        d["line"], d["column"] = line, column
    return d


def problem_body(status: int, msg: str, *, loc: Sequence[str | int] = (), type: str | None = None) -> dict[str, Any]:
    """The body for one error."""
    return {"detail": [_item(loc, msg, type or _STATUS_CODE.get(status, "invalid_value"))]}


def problem(status: int, msg: str, *, loc: Sequence[str | int] = (), type: str | None = None,
            headers: dict[str, str] | None = None) -> HTTPException:
    """An HTTPException whose answer is in the error shape."""
    return HTTPException(status, problem_body(status, msg, loc=loc, type=type)["detail"], headers=headers)


def validation_items(errors: Sequence[Any]) -> list[dict[str, Any]]:
    """FastAPI's request validation errors in the error shape: ``msg`` names the place."""
    out = []
    for e in errors:
        loc = [p if isinstance(p, int) else str(p) for p in e.get("loc", ())]
        where = ".".join(str(p) for p in loc[1:]) or (loc[0] if loc else "")
        msg = str(e.get("msg", "invalid"))
        out.append(_item(loc, f"{where}: {msg}" if where else msg, str(e.get("type", "invalid_value"))))
    return out or [_item(["body"], "invalid request", "invalid_value")]


def not_json(error: Any, body: bytes) -> dict[str, Any]:
    """pydantic's ``json_invalid`` error as a located ``bad_request``: what is wrong, at which line and column.

    >>> e = not_json({"loc": ("body", 10), "ctx": {"error": "Expecting value"}}, b'{"phase": ')
    >>> e["msg"], e["type"], e["line"], e["column"]
    ('the body is not JSON: Expecting value at line 1, column 11', 'bad_request', 1, 11)
    """
    loc = error.get("loc", ())
    at = loc[1] if len(loc) > 1 and isinstance(loc[1], int) else None
    why = str((error.get("ctx") or {}).get("error") or "not valid JSON")
    if at is None:
        return _item(["body"], f"the body is not JSON: {why}", "bad_request")
    # FastAPI parses the decoded text: the position is a character's
    line, column = line_column(body.decode("utf-8", errors="replace"), at)
    return _item(["body"], f"the body is not JSON: {why} at line {line}, column {column}", "bad_request", line, column)


def parcc_error_items(e: ParccError) -> list[dict[str, Any]]:
    """A library or study error in the error shape, located where the error says."""
    # The study's errors (parcc.studio.study.StudyError) carry loc, code, line
    # and column; the library's own carry what they know.
    loc = list(getattr(e, "loc", None) or ())
    code = getattr(e, "code", None)
    line, column = getattr(e, "line", None), getattr(e, "column", None)
    if code is None:
        code = ("invalid_spec" if isinstance(e, ParseError) else "invalid_scene" if isinstance(e, SceneError)
                else "budget" if isinstance(e, BudgetExceeded) else "invalid_value")
    return [_item(loc, str(e), code, line, column)]


_DESCRIPTIONS = {
    400: "The request could not be read (a body that is not UTF-8 JSON)",
    401: "No bearer token",
    403: "The token does not give access to this",
    404: "No such session",
    409: "A step asked for before the step it needs",
    413: "The body is over limits.max_body_bytes",
    422: "A value that is refused, located",
}


def responses(*statuses: int, **descriptions: str) -> dict[int | str, dict[str, Any]]:
    """The ``responses=`` of a route: each status with the error shape.

    ``descriptions`` (keyed ``s422`` and so on) say what a status means for
    this operation.
    """
    return {s: {"model": Error, "description": descriptions.get(f"s{s}", _DESCRIPTIONS[s])} for s in statuses}
