"""Specifications: live validation, inference from a session's demonstrations, planning."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body

from . import study
from .deps import DB, Config, CurrentSession, InferenceRuns
from .models import InferIn, InferProgress, PlanIn, PlanOut, ValidateIn, ValidateOut
from .problems import responses

__all__ = ["router"]

router = APIRouter(prefix="/api")


@router.post(
    "/validate",
    response_model=ValidateOut,
    tags=["specifications"],
    summary="Parse a specification and say it in English",
    responses=responses(400, 413, 422),
)
def validate(body: ValidateIn, cfg: Config) -> dict[str, Any]:
    return study.validate(cfg, body.spec, body.classes)


@router.post(
    "/sessions/{id}/infer",
    response_model=None,
    tags=["inference"],
    summary="Infer a specification from this session's demonstrations",
    responses=responses(
        400, 401, 403, 404, 409, 413, 422,
        s409="No demonstration of the phase in this session yet, or demonstrations that cannot be used with these "
        "settings: over the candidate budget (type 'budget'), different spaces; an inference of this session "
        "already running (type 'running'), or this one cancelled (type 'cancelled')",
        s422="A body that does not fit InferIn",
    ),
)
def post_infer(
    db: DB, cfg: Config, s: CurrentSession, runs: InferenceRuns,
    body: Annotated[InferIn, Body(default_factory=InferIn)],
) -> dict[str, Any]:
    return study.infer(db, cfg, s, body, runs)


@router.get(
    "/sessions/{id}/infer/progress",
    response_model=InferProgress,
    response_model_exclude_none=True,
    tags=["inference"],
    summary="How far this session's running inference is",
    responses=responses(401, 403, 404),
)
def get_infer_progress(s: CurrentSession, runs: InferenceRuns) -> dict[str, Any]:
    return runs.progress(s.id)


@router.post(
    "/sessions/{id}/infer/cancel",
    response_model=InferProgress,
    response_model_exclude_none=True,
    tags=["inference"],
    summary="Stop this session's running inference",
    responses=responses(
        401, 403, 404, 409, 413, 422,
        s409="No inference of this session is running",
        s422="A body nested deeper than limits.max_json_depth (cancelling reads no body)",
    ),
)
def post_infer_cancel(s: CurrentSession, runs: InferenceRuns) -> dict[str, Any]:
    return runs.cancel(s.id)


@router.post(
    "/sessions/{id}/plan",
    response_model=PlanOut,
    tags=["planning"],
    summary="Plan arrangements that satisfy a specification",
    responses=responses(
        400, 401, 403, 404, 413, 422,
        s422="A specification that does not parse, an inventory the library or the planner refuses, "
        "a count over limits.max_plan_count",
    ),
)
def post_plan(body: PlanIn, db: DB, cfg: Config, s: CurrentSession) -> dict[str, Any]:
    return study.plan(db, cfg, s, body)
