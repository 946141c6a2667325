"""The demonstration studio: a web app for studies and everyday use.

``parcc serve`` runs it; :func:`create_app` builds the FastAPI app for tests
or for mounting elsewhere.  See ``docs/studio.md``.
"""

from __future__ import annotations

from typing import Any

__all__ = ["create_app"]


def __getattr__(name: str) -> Any:
    # FastAPI is imported only when the app is wanted, not for parcc.studio.db
    # (which ``parcc report`` reads).
    if name == "create_app":
        from .app import create_app

        return create_app
    raise AttributeError(name)
