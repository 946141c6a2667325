"""Bearer tokens: one per session, and an optional admin token.

Session tokens come from :func:`secrets.token_urlsafe` and only their SHA-256
is stored, so a copy of the database does not hand out live tokens.  Every
comparison is constant-time (:func:`hmac.compare_digest`).  With no admin token
configured, the admin endpoints are disabled: they answer 403 whatever is sent.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
from dataclasses import dataclass

from fastapi import Request

from ..errors import UsageError
from .db import Session
from .problems import problem

__all__ = [
    "new_token", "new_session_id", "hash_token", "admin_token_from_env", "check_admin_token",
    "bearer", "Principal", "is_admin", "authorise_session", "authorise_admin",
]

_MIN_ADMIN_TOKEN = 16


def new_token() -> str:
    return secrets.token_urlsafe(32)


def new_session_id() -> str:
    return secrets.token_hex(8)


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def admin_token_from_env() -> str | None:
    tok = os.environ.get("PARCC_ADMIN_TOKEN") or None
    return tok


def check_admin_token(token: str | None) -> str | None:
    """The admin token, or an error for one too short to be safe."""
    if token is not None and len(token) < _MIN_ADMIN_TOKEN:
        raise UsageError(f"PARCC_ADMIN_TOKEN is too short ({len(token)} characters; use at least {_MIN_ADMIN_TOKEN}, "
                         "e.g. from 'python -c \"import secrets; print(secrets.token_urlsafe())\"')")
    return token


def bearer(request: Request) -> str:
    """The bearer token of the request, or 401."""
    header = request.headers.get("authorization", "")
    scheme, _, token = header.partition(" ")
    if scheme.lower() != "bearer" or not token.strip():
        raise problem(401, "missing bearer token: send 'Authorization: Bearer <token>'",
                      loc=("header", "authorization"), headers={"WWW-Authenticate": "Bearer"})
    return token.strip()


@dataclass(frozen=True)
class Principal:
    admin: bool
    session_id: str | None


def is_admin(token: str, admin_token: str | None) -> bool:
    return admin_token is not None and hmac.compare_digest(token.encode("utf-8"), admin_token.encode("utf-8"))


def authorise_session(token: str, session: Session | None, admin_token: str | None) -> Principal:
    """403/404 unless the token is this session's or the admin's."""
    if is_admin(token, admin_token):
        if session is None:
            raise problem(404, "no such session", loc=("path", "id"))
        return Principal(True, session.id)
    if session is None:
        raise problem(404, "no such session", loc=("path", "id"))
    if not hmac.compare_digest(hash_token(token), session.token_hash):
        raise problem(403, "this token does not belong to this session", loc=("header", "authorization"))
    return Principal(False, session.id)


def authorise_admin(token: str, admin_token: str | None) -> Principal:
    if admin_token is None:
        raise problem(403, "admin endpoints are disabled: start the server with PARCC_ADMIN_TOKEN set",
                      loc=("header", "authorization"))
    if not is_admin(token, admin_token):
        raise problem(403, "not the admin token", loc=("header", "authorization"))
    return Principal(True, None)
