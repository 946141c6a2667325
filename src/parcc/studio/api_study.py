"""The study's own steps: answers and the comparison of C_D with C_S."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from . import study
from .deps import DB, Config, CurrentSession, InferenceRuns
from .models import AnswerIn, ComparisonOut, Completion, Created
from .problems import responses

__all__ = ["router"]

router = APIRouter(prefix="/api/sessions/{id}", tags=["study"])


@router.post(
    "/answers",
    status_code=201,
    response_model=Created,
    summary="Store an answer of the study",
    responses=responses(
        400, 401, 403, 404, 409, 413, 422,
        s409="A rating before the comparison, or a second rating, in a study session; "
        "a submission id already used for another key",
        s422="A value the key's rule refuses (consent true, a specification that parses and, when it has no "
        "rule or names a class the environment does not have, carries confirmed: true (type 'unconfirmed'), "
        "ratings 1-5)",
    ),
)
def post_answer(body: AnswerIn, db: DB, cfg: Config, s: CurrentSession) -> dict[str, Any]:
    out = {"id": study.add_answer(db, cfg, s, body.key, body.value, body.submission)}
    study.advance(db, cfg, s)
    return out


@router.get("/answers", response_model=None, summary="This session's answers", responses=responses(401, 403, 404))
def get_answers(db: DB, s: CurrentSession) -> list[dict[str, Any]]:
    return db.answers(s.id)


@router.post(
    "/comparison",
    response_model=ComparisonOut,
    summary="Infer Φ_D, plan C_D and C_S, show them side by side",
    responses=responses(
        401, 403, 404, 409, 413, 422,
        s409="No specification answer yet, no demonstration of the comparison's phase, "
        "or demonstrations that cannot be used for inference (type 'budget': over the candidate budget); "
        "an inference of this session already running (type 'running'), or this one cancelled (type 'cancelled')",
        s422="A body nested deeper than limits.max_json_depth (the comparison reads no body)",
    ),
)
def post_comparison(db: DB, cfg: Config, s: CurrentSession, runs: InferenceRuns) -> dict[str, Any]:
    out = study.comparison(db, cfg, s, runs)
    study.advance(db, cfg, s)
    return out


@router.post(
    "/complete",
    response_model=Completion,
    summary="End a completed study session: the completion code or link",
    responses=responses(
        401, 403, 404, 409, 413, 422,
        s409="A step of the study still to do, or an everyday session",
        s422="A body nested deeper than limits.max_json_depth (the completion reads no body)",
    ),
)
def post_complete(db: DB, cfg: Config, s: CurrentSession) -> dict[str, Any]:
    return study.complete(db, cfg, s)
