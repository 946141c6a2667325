"""The studio's web app: a thin FastAPI layer over :mod:`parcc`'s public API.

``create_app(db_path)`` builds the app; ``parcc serve`` runs it on uvicorn.
The endpoints under ``/api/sessions/{id}`` need the session's bearer token
(or the admin token); ``/api/admin/*`` needs the admin token and is disabled
when none is configured.  The OpenAPI description is ``/openapi.json``; there
is no ``/docs`` page (FastAPI's loads Swagger UI from a CDN, blank offline,
and no pip package ships its assets: docs/studio.md).

The routes live in ``api_*.py`` (one router each), the study's logic in
:mod:`parcc.studio.study`; this module only wires them together.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match

from ..errors import ParccError
from ..version import __version__
from . import api_admin, api_pages, api_sessions, api_specs, api_study, api_withdraw, auth
from .config import StudioConfig, load_config
from .db import Database
from .middleware import BodyLimit, SecurityHeaders
from .openapi import install_openapi
from .problems import not_json, parcc_error_items, problem_body, validation_items
from .study import Conflict, NotFound, Runs

__all__ = ["create_app"]

ROUTERS = (api_pages.router, api_sessions.router, api_study.router, api_specs.router, api_admin.router,
           api_withdraw.router)


# ------------------------------------------------------------------------------
# Every 4xx in one shape (parcc.studio.problems)


async def _validation_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    errors = exc.errors()
    bad = next((e for e in errors if e.get("type") == "json_invalid"), None)
    if bad is not None:
        # A body that is not JSON could not be read at all: 400, with where it stops being JSON.
        return JSONResponse({"detail": [not_json(bad, await request.body())]}, status_code=400)
    return JSONResponse({"detail": validation_items(errors)}, status_code=422)


async def _parcc_error(request: Request, exc: Exception) -> JSONResponse:
    # Bad input from people is a 422 with the library's located message; a
    # step asked for too early (or again), or one the stored data do not
    # allow, is a 409.
    assert isinstance(exc, ParccError)
    status = 409 if isinstance(exc, Conflict) else 404 if isinstance(exc, NotFound) else 422
    return JSONResponse({"detail": parcc_error_items(exc)}, status_code=status)


_METHODS = ("GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS")


def _allowed_methods(request: Request) -> list[str]:
    """Every method that some route of the path takes.

    Starlette's own 405 names only the methods of the first route whose path
    matched, so a path with a GET and a POST route answered ``Allow: POST``.
    Each method is tried against the routes as the router would (included
    routers are matched lazily, so their routes cannot simply be listed).
    """
    allowed = []
    for method in _METHODS:
        scope = {**request.scope, "method": method}
        if any(route.matches(scope)[0] == Match.FULL for route in request.app.router.routes):
            allowed.append(method)
    return allowed


async def _http_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, StarletteHTTPException)
    headers = dict(exc.headers or {})
    if exc.status_code == 405:
        allow = _allowed_methods(request)
        headers["Allow"] = ", ".join(allow)
        body = problem_body(405, f"{request.method} is not allowed here; this path takes {', '.join(allow)}",
                            loc=("method",))
    elif isinstance(exc.detail, list):  # already in the error shape (problems.problem)
        body = {"detail": exc.detail}
    else:
        # FastAPI's and Starlette's own: 400 "There was an error parsing the body", 404 "Not Found".
        body = problem_body(exc.status_code, str(exc.detail), loc=("body",) if exc.status_code == 400 else ())
    return JSONResponse(body, status_code=exc.status_code, headers=headers)


def create_app(
    db_path: str | Path,
    admin_token: str | None = None,
    config: StudioConfig | dict[str, Any] | str | Path | None = None,
) -> FastAPI:
    """The studio app over the SQLite file ``db_path``.

    ``admin_token`` defaults to ``$PARCC_ADMIN_TOKEN``; pass ``""`` to disable
    the admin endpoints whatever the environment says.
    """
    cfg = config if isinstance(config, StudioConfig) else load_config(config)
    if admin_token is None:
        admin_token = auth.admin_token_from_env()
    app = FastAPI(
        title="parcc studio",
        # No /docs or /redoc: their pages load their scripts from a CDN.
        docs_url=None,
        redoc_url=None,
        # Operation ids are the route functions' names (create_session,
        # post_plan, …), which generated clients use as method names.
        generate_unique_id_function=lambda route: route.name,
        version=_version(),
        description=(
            "Demonstrations, study answers, inference and planning for PARCC specifications. "
            "Session endpoints need `Authorization: Bearer <token>` with the token from `POST /api/sessions` "
            "(or the admin token); `/api/admin/*` needs the admin token (`PARCC_ADMIN_TOKEN`). "
            "Every 4xx answer has the body `Error`: `{\"detail\": [{\"loc\", \"msg\", \"type\"}]}`."
        ),
    )
    app.state.admin_token = auth.check_admin_token(admin_token or None)
    app.state.config = cfg
    app.state.db = Database(db_path)
    app.state.runs = Runs()
    app.add_middleware(BodyLimit, limit=cfg.limits.max_body_bytes, depth=cfg.limits.max_json_depth)
    # Added last, so outermost: the body limit's own 413 and 422 carry the headers too.
    app.add_middleware(SecurityHeaders)
    app.add_exception_handler(ParccError, _parcc_error)
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(StarletteHTTPException, _http_error)
    for router in ROUTERS:
        app.include_router(router)
    app.mount("/static", StaticFiles(directory=api_pages.STATIC), name="static")
    install_openapi(app, cfg.limits)
    return app


def _version() -> str:
    return __version__
