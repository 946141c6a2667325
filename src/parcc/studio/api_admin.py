"""The admin's endpoints (the admin token; disabled without one)."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Query
from fastapi.responses import Response

from . import study
from .deps import DB, Admin

__all__ = ["router"]

router = APIRouter(prefix="/api/admin", tags=["admin"])


@router.get("/export", response_model=None, summary="All data (JSON, or ?format=csv)")
def export(_: Admin, db: DB, format: str = Query(default="json", pattern="^(json|csv)$")) -> dict[str, Any] | Response:
    data = db.export()
    if format == "json":
        return data
    return Response(study.export_csv(data), media_type="text/csv; charset=utf-8", headers={"Content-Disposition": 'attachment; filename="parcc-studio.csv"'})
