"""Withdrawal: a participant's code deletes their session and all its data."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from . import study
from .deps import DB, InferenceRuns
from .models import WithdrawIn, Withdrawn
from .problems import responses

__all__ = ["router"]

router = APIRouter(prefix="/api", tags=["study"])


@router.post(
    "/withdraw",
    response_model=Withdrawn,
    summary="Withdraw from the study: delete the session of a participant code",
    responses=responses(400, 404, 413, 422, s404="No session has this participant code (type 'not_found')"),
)
def post_withdraw(body: WithdrawIn, db: DB, runs: InferenceRuns) -> dict[str, Any]:
    # The code is the credential: whoever holds it may delete that session's
    # data, and nothing else.  The deletion is logged (table withdrawals).
    return study.withdraw(db, body.code, runs)
