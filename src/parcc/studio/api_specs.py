"""Specifications: live validation, inference from a session's demonstrations, planning."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body

from . import study
from .deps import DB, Config, CurrentSession
from .models import InferIn, PlanIn, PlanOut, ValidateIn, ValidateOut

__all__ = ["router"]

router = APIRouter(prefix="/api")


@router.post("/validate", response_model=ValidateOut, tags=["specifications"], summary="Parse a specification and say it in English")
def validate(body: ValidateIn, cfg: Config) -> dict[str, Any]:
    return study.validate(cfg, body.spec, body.classes)


@router.post("/sessions/{id}/infer", response_model=None, tags=["inference"], summary="Infer a specification from this session's demonstrations")
def post_infer(db: DB, cfg: Config, s: CurrentSession, body: Annotated[InferIn, Body(default_factory=InferIn)]) -> dict[str, Any]:
    return study.infer(db, cfg, s, body)


@router.post("/sessions/{id}/plan", response_model=PlanOut, tags=["planning"], summary="Plan arrangements that satisfy a specification")
def post_plan(body: PlanIn, db: DB, cfg: Config, s: CurrentSession) -> dict[str, Any]:
    return study.plan(db, cfg, s, body)
