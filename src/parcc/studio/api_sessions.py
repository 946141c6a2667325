"""Sessions and what they store: demonstrations, interface events, the export."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, Query

from . import auth, study
from .deps import DB, Config, CurrentSession
from .models import (
    Created,
    Demonstration,
    DemonstrationIn,
    EventIn,
    SessionCreate,
    SessionCreated,
    SessionInfo,
)
from .problems import responses

__all__ = ["router"]

router = APIRouter(prefix="/api/sessions")


@router.post("", status_code=201, response_model=SessionCreated, tags=["sessions"], summary="Start a session",
             responses=responses(400, 409, 413, 422,
                                 s409="A second session for the same participant id (type 'duplicate_participant')",
                                 s422="A body that does not fit SessionCreate, or a study session without a "
                                 "participant id when study.recruitment.required"))
def create_session(
    db: DB, cfg: Config, body: Annotated[SessionCreate, Body(default_factory=SessionCreate)]
) -> dict[str, Any]:
    token = auth.new_token()
    out = study.create_session(db, cfg, auth.hash_token(token), auth.new_session_id(), body.mode, body.meta,
                               body.participant)
    return {**out, "token": token}


@router.get(
    "/{id}",
    response_model=SessionInfo,
    tags=["sessions"],
    summary="A session and its progress",
    responses=responses(401, 403, 404),
)
def get_session(db: DB, cfg: Config, s: CurrentSession) -> dict[str, Any]:
    return study.session_info(db, s, cfg)


@router.post(
    "/{id}/demonstrations",
    status_code=201,
    response_model=Created,
    tags=["sessions"],
    summary="Store a demonstration",
    responses=responses(
        400, 401, 403, 404, 409, 413, 422,
        s409="In a study session, a demonstration beyond its step's count; "
        "or a submission id already used for another demonstration",
        s422="A scene the library refuses, located as parcc.scene locates it "
        "(also: xmin < xmax, ymin < ymax, unique ids)",
    ),
)
def post_demonstration(body: DemonstrationIn, db: DB, cfg: Config, s: CurrentSession) -> dict[str, Any]:
    out = {"id": study.add_demonstration(db, cfg, s, body.phase, body.scene, body.submission)}
    study.advance(db, cfg, s)
    return out


@router.get(
    "/{id}/demonstrations",
    response_model=list[Demonstration],
    tags=["sessions"],
    summary="This session's demonstrations",
    responses=responses(401, 403, 404),
)
def get_demonstrations(db: DB, s: CurrentSession, phase: str | None = Query(default=None)) -> list[dict[str, Any]]:
    return db.demonstrations(s.id, phase)


@router.post("/{id}/events", status_code=201, response_model=Created, tags=["study"], summary="Log an interface event",
             responses=responses(400, 401, 403, 404, 413, 422))
def post_event(body: EventIn, db: DB, s: CurrentSession) -> dict[str, Any]:
    return {"id": db.add_event(s.id, body.kind, body.data)}


@router.get("/{id}/export", response_model=None, tags=["sessions"], summary="Everything stored about this session",
            responses=responses(401, 403, 404))
def export_session(db: DB, s: CurrentSession) -> dict[str, Any]:
    return study.export_session(db, s)
