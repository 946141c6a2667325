"""The pages, and the config the pages start from."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fastapi import APIRouter
from fastapi.responses import FileResponse

from ..logic.nl import PLACE_WORDS, relation_phrases
from .deps import Config

__all__ = ["router", "STATIC"]

STATIC = Path(__file__).parent / "static"

router = APIRouter()


def _page(name: str) -> FileResponse:
    return FileResponse(STATIC / name, media_type="text/html")


@router.get("/", include_in_schema=False)
def index() -> FileResponse:
    return _page("index.html")


@router.get("/study", include_in_schema=False)
def study_page() -> FileResponse:
    return _page("study.html")


@router.get("/study/withdraw", include_in_schema=False)
def withdraw_page() -> FileResponse:
    # The study page, which shows its withdrawal form at this address.
    return _page("study.html")


@router.get("/workbench", include_in_schema=False)
def workbench_page() -> FileResponse:
    return _page("workbench.html")


@router.get(
    "/api/config",
    tags=["studio"],
    summary="The environment, the study flow, the English phrases of the relations and of an object's place",
)
def get_config(cfg: Config) -> dict[str, Any]:
    # The pages word the relations, and where an object is, as parcc.logic.nl
    # does: served, not copied.
    return {**cfg.public(), "phrases": relation_phrases(), "place": PLACE_WORDS}
