"""The studio's ASGI middleware: plain ASGI, so that the body limit also covers chunked uploads."""

from __future__ import annotations

from fastapi.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from ..limits import json_depth
from .problems import problem_body

__all__ = ["BodyLimit", "SecurityHeaders", "CSP"]

#: The pages' Content-Security-Policy: scripts and styles from the studio only.
CSP = (
    "default-src 'self'; img-src 'self' data:; style-src 'self'; script-src 'self'; "
    "object-src 'none'; base-uri 'none'; frame-ancestors 'none'; form-action 'self'"
)


#: Methods whose body no route of the studio reads: passed through unread.
_NO_BODY = frozenset({"GET", "HEAD", "OPTIONS", "DELETE"})


class BodyLimit:
    """413 for a request body over ``limit`` bytes, declared or streamed;
    422 for one nested deeper than ``depth`` levels.

    Only methods that carry a body the studio reads (POST and the like) are
    checked: a GET's body is never read, so it cannot cost anything, and a GET
    answers only the statuses its operation documents.
    """

    def __init__(self, app: ASGIApp, limit: int, depth: int = 32) -> None:
        self.app, self.limit, self.depth = app, limit, depth

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope.get("method") in _NO_BODY:
            return await self.app(scope, receive, send)
        too_big = JSONResponse(
            problem_body(413, f"request body too large: the studio accepts at most {self.limit} bytes "
                         "(limits.max_body_bytes in the studio config)",
                         loc=("body",), type="body_too_large"),
            status_code=413,
        )
        for name, value in scope.get("headers", ()):
            if name == b"content-length":
                try:
                    if int(value) > self.limit:
                        return await too_big(scope, receive, send)
                except ValueError:
                    bad_length = problem_body(400, "bad Content-Length", loc=("header", "content-length"))
                    return await JSONResponse(bad_length, status_code=400)(scope, receive, send)
        # Read the whole body first (it is at most ``limit`` bytes), so that
        # an oversized chunked upload is refused before any handler runs.
        body = bytearray()
        while True:
            message = await receive()
            if message["type"] != "http.request":
                return  # the client went away
            body += message.get("body", b"")
            if len(body) > self.limit:
                return await too_big(scope, receive, send)
            if not message.get("more_body", False):
                break
        # Counted by a scan, not by parsing: a body of 100,000 '[' costs one
        # pass over at most ``limit`` bytes.
        deepest, _ = json_depth(bytes(body), stop=self.depth)
        if deepest > self.depth:
            return await JSONResponse(
                problem_body(422, f"request body nested more than {self.depth} levels deep: "
                             f"the studio accepts at most {self.depth} (limits.max_json_depth in the studio config)",
                             loc=("body",), type="too_deep"),
                status_code=422,
            )(scope, receive, send)
        replayed = False

        async def replay() -> Message:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": bytes(body), "more_body": False}
            return await receive()

        await self.app(scope, replay, send)


class SecurityHeaders:
    """Every response gets nosniff, DENY, no-referrer, no-store and the CSP."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        async def with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                headers += [
                    (b"x-content-type-options", b"nosniff"),
                    (b"x-frame-options", b"DENY"),
                    (b"referrer-policy", b"no-referrer"),
                    (b"cache-control", b"no-store"),
                    (b"content-security-policy", CSP.encode()),
                ]
                message["headers"] = headers
            await send(message)

        await self.app(scope, receive, with_headers)
