"""What the routers depend on: the app's state (database, config) and who is asking.

``create_app`` puts the database, the config and the admin token in
``app.state``; these dependencies read them from the request, so a router
module holds no state of its own.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Path, Request, Security
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from . import auth
from .config import StudioConfig
from .db import Database, Session
from .study import Runs

__all__ = ["database", "config", "runs", "current_session", "admin", "DB", "Config", "InferenceRuns", "CurrentSession",
           "Admin", "BEARER"]

#: The security scheme in the OpenAPI document.  It only documents the header:
#: the checks are auth.py's (auto_error off), so that every refusal has the
#: studio's error shape.
BEARER = HTTPBearer(
    auto_error=False,
    scheme_name="bearer",
    description="A session's token (from POST /api/sessions) or the admin token (PARCC_ADMIN_TOKEN)",
)
Bearer = Annotated[HTTPAuthorizationCredentials | None, Security(BEARER)]


def database(request: Request) -> Database:
    """The app's database."""
    return request.app.state.db


def config(request: Request) -> StudioConfig:
    """The app's config."""
    return request.app.state.config


def runs(request: Request) -> Runs:
    """The app's inference runs in progress."""
    return request.app.state.runs


def current_session(
    id: Annotated[str, Path(description="the session's id, from POST /api/sessions")], request: Request, _: Bearer
) -> Session:
    """The session ``id`` of the path, if the bearer token is its own or the admin's (401/403/404)."""
    token = auth.bearer(request)
    session = database(request).session(id)
    auth.authorise_session(token, session, request.app.state.admin_token)
    assert session is not None  # authorise_session answered 404 otherwise
    return session


def admin(request: Request, _: Bearer) -> None:
    """Nothing, if the bearer token is the admin's (403 otherwise)."""
    admin_token = request.app.state.admin_token
    # Disabled beats unauthenticated: with no admin token, every request gets
    # the same 403, with or without a bearer token.
    auth.authorise_admin(auth.bearer(request) if admin_token is not None else "", admin_token)


DB = Annotated[Database, Depends(database)]
Config = Annotated[StudioConfig, Depends(config)]
InferenceRuns = Annotated[Runs, Depends(runs)]
CurrentSession = Annotated[Session, Depends(current_session)]
Admin = Annotated[None, Depends(admin)]
