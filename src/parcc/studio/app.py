"""The studio's web app: a thin FastAPI layer over :mod:`parcc`'s public API.

``create_app(db_path)`` builds the app; ``parcc serve`` runs it on uvicorn.
The endpoints under ``/api/sessions/{id}`` need the session's bearer token
(or the admin token); ``/api/admin/*`` needs the admin token and is disabled
when none is configured.  The OpenAPI description is at ``/docs``.

The routes live in ``api_*.py`` (one router each), the study's logic in
:mod:`parcc.studio.study`; this module only wires them together.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles

from ..errors import ParccError
from . import api_admin, api_pages, api_sessions, api_specs, api_study, auth
from .config import StudioConfig, load_config
from .db import Database
from .middleware import BodyLimit, SecurityHeaders
from .study import OutOfOrder
from ..version import __version__

__all__ = ["create_app"]

ROUTERS = (api_pages.router, api_sessions.router, api_study.router, api_specs.router, api_admin.router)


def _answer(status: int) -> Callable[[Request, Exception], Awaitable[JSONResponse]]:
    async def handler(request: Request, exc: Exception) -> JSONResponse:
        return JSONResponse({"detail": str(exc)}, status_code=status)

    return handler


def create_app(db_path: str | Path, admin_token: str | None = None, config: StudioConfig | dict[str, Any] | str | Path | None = None) -> FastAPI:
    """The studio app over the SQLite file ``db_path``.

    ``admin_token`` defaults to ``$PARCC_ADMIN_TOKEN``; pass ``""`` to disable
    the admin endpoints whatever the environment says.
    """
    cfg = config if isinstance(config, StudioConfig) else load_config(config)
    if admin_token is None:
        admin_token = auth.admin_token_from_env()
    app = FastAPI(
        title="parcc studio",
        version=_version(),
        description=(
            "Demonstrations, study answers, inference and planning for PARCC specifications. "
            "Session endpoints need `Authorization: Bearer <token>` with the token from `POST /api/sessions` "
            "(or the admin token); `/api/admin/*` needs the admin token (`PARCC_ADMIN_TOKEN`)."
        ),
    )
    app.state.admin_token = auth.check_admin_token(admin_token or None)
    app.state.config = cfg
    app.state.db = Database(db_path)
    app.add_middleware(BodyLimit, limit=cfg.limits.max_body_bytes, depth=cfg.limits.max_json_depth)
    # Added last, so outermost: the body limit's own 413 and 422 carry the headers too.
    app.add_middleware(SecurityHeaders)
    # Bad input from people is a 422 with the library's located message; a
    # step asked for too early is a 409.
    app.add_exception_handler(ParccError, _answer(422))
    app.add_exception_handler(OutOfOrder, _answer(409))
    for router in ROUTERS:
        app.include_router(router)
    app.mount("/static", StaticFiles(directory=api_pages.STATIC), name="static")
    return app


def _version() -> str:
    return __version__
