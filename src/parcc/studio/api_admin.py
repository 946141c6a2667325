"""The admin's endpoints (the admin token; disabled without one)."""

from __future__ import annotations

from typing import Any, Literal

from fastapi import APIRouter, Query
from fastapi.responses import Response

from . import study
from .deps import DB, Admin
from .problems import responses

__all__ = ["router"]

router = APIRouter(prefix="/api/admin", tags=["admin"])


_CSV = {"text/csv": {"schema": {"type": "string"}, "example": ",".join(study.CSV_COLUMNS) + "\n"}}


@router.get(
    "/export",
    response_model=None,
    summary="All data (JSON, or ?format=csv)",
    responses={
        200: {
            "description": "All data: JSON, or the long CSV (one row per stored record) with ?format=csv",
            "content": _CSV,
        },
        **responses(401, 403, 422),
    },
)
def admin_export(_: Admin, db: DB, format: Literal["json", "csv"] = Query(default="json")) -> dict[str, Any] | Response:
    data = db.export()
    if format == "json":
        return data
    return Response(study.export_csv(data), media_type="text/csv; charset=utf-8",
                    headers={"Content-Disposition": 'attachment; filename="parcc-studio.csv"'})
