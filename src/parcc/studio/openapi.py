"""The studio's OpenAPI document (``/openapi.json``), shaped from FastAPI's.

FastAPI writes the document from the routes and the models; three things are
changed afterwards:

- the ``x-limit`` markers of :mod:`parcc.studio.models` become the limits of
  the config in force (``maxItems``, ``maxLength``, ``maximum``);
- FastAPI's default 422 (``HTTPValidationError``) is dropped: every route
  documents its own error statuses with the studio's ``Error``
  (:mod:`parcc.studio.problems`);
- models that pydantic inlined are ``$ref`` again, so that a generated client
  has one ``Scene`` class.
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI

from .config import Limits

__all__ = ["install_openapi"]


def _apply_limits(node: Any, limits: Limits) -> None:
    """Replace each ``x-limit`` marker of the models by the limit in force."""
    if isinstance(node, dict):
        name = node.pop("x-limit", None)
        if name is not None:
            value = getattr(limits, name)
            kind = node.get("type")
            key = "maximum"
            if isinstance(kind, str):
                key = {"array": "maxItems", "string": "maxLength"}.get(kind, "maximum")
            node[key] = value
        for v in node.values():
            _apply_limits(v, limits)
    elif isinstance(node, list):
        for v in node:
            _apply_limits(v, limits)


def _refer_to_components(components: dict[str, Any]) -> None:
    """Put back the ``$ref`` of a model that pydantic inlined.

    A field typed ``SkipValidation[SceneIn]`` gets SceneIn's schema inlined
    (with the field's description), so a client generator would make a second
    Scene class per field; a ``$ref`` (with the description beside it, as
    OpenAPI 3.1 allows) keeps one.
    """
    def bare(s: dict[str, Any]) -> dict[str, Any]:
        return {k: v for k, v in s.items() if k not in ("description", "title")}

    by_title = {c.get("title"): (name, bare(c)) for name, c in components.items() if isinstance(c, dict)}
    for c in components.values():
        for key, prop in list(c.get("properties", {}).items()):
            hit = by_title.get(prop.get("title")) if isinstance(prop, dict) else None
            if hit is not None and bare(prop) == hit[1]:
                c["properties"][key] = {"$ref": f"#/components/schemas/{hit[0]}",
                                        **({"description": prop["description"]} if "description" in prop else {})}


def install_openapi(app: FastAPI, limits: Limits) -> None:
    """Make ``app.openapi()`` shape FastAPI's document as described above (once, then cached)."""
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            schema = generate()
            _apply_limits(schema, limits)
            # FastAPI adds a 422 with its HTTPValidationError to every
            # operation with parameters that does not declare one.  The routes
            # declare a 422 (with the studio's Error) where one can happen, so
            # the others are dropped: a GET whose path id is any string cannot
            # fail validation.  An undocumented 422 would fail the API's
            # Schemathesis test (tests/studio/test_openapi.py).
            for ops in schema.get("paths", {}).values():
                for op in ops.values():
                    default = op.get("responses", {}).get("422", {})
                    if "HTTPValidationError" in str(default.get("content", {})):
                        del op["responses"]["422"]
            components = schema.get("components", {}).get("schemas", {})
            for name in ("HTTPValidationError", "ValidationError"):
                components.pop(name, None)
            _refer_to_components(components)
            app.openapi_schema = schema
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
