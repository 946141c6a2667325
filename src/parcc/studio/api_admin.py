"""The admin's endpoints (the admin token; disabled without one)."""

from __future__ import annotations

from typing import Any, Literal

from fastapi import APIRouter, Query
from fastapi.responses import Response

from . import study
from .deps import DB, Admin, Config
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
def admin_export(
    _: Admin, db: DB, cfg: Config, format: Literal["json", "csv"] = Query(default="json")
) -> dict[str, Any] | Response:
    data = db.export()
    if format == "json":
        # The whole study in one file, which `parcc report --db FILE` reads as
        # it reads the database: the records, and the study's config.
        return {**data, "config": {"environment": cfg.environment.model_dump(mode="json"),
                                   "study": cfg.study.model_dump(mode="json")}}
    return Response(study.export_csv(data), media_type="text/csv; charset=utf-8",
                    headers={"Content-Disposition": 'attachment; filename="parcc-studio.csv"'})
