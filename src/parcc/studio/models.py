"""Request and response bodies of the studio's API (they make ``/docs``).

Scenes are taken as plain JSON here and validated by
:meth:`parcc.scene.Scene.from_dict`, so that an invalid scene gets the same
located message as on the command line.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = [
    "SessionCreate", "SessionCreated", "SessionInfo", "DemonstrationIn", "Created", "Demonstration",
    "AnswerIn", "EventIn", "InferIn", "PlanIn", "PlanOut", "ValidateIn", "ValidateOut", "ComparisonOut",
]

_PHASE = Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.:-]+$")


class SessionCreate(BaseModel):
    """``mode`` ``study`` (a participant: gets a group) or ``everyday``."""

    model_config = ConfigDict(extra="forbid")
    mode: Literal["study", "everyday"] = "everyday"
    meta: dict[str, Any] = Field(default_factory=dict, description="free-form data about the session (e.g. a recruitment code)")


class SessionCreated(BaseModel):
    id: str
    token: str = Field(description="bearer token for every request about this session; shown once")
    mode: str
    group: str | None = None


class SessionInfo(BaseModel):
    id: str
    mode: str
    group: str | None
    created: float
    progress: dict[str, Any]


class DemonstrationIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    phase: str = _PHASE
    scene: Any = Field(description="a scene as in SPEC.md §1")


class Created(BaseModel):
    id: int


class Demonstration(BaseModel):
    id: int
    phase: str
    scene: dict[str, Any]
    created: float


class AnswerIn(BaseModel):
    """``key`` ``consent`` (true), ``description`` (text), ``specification``
    (PARCC text; must parse), ``likert`` (``{"q1", "q2", "q3"}`` each 1-5),
    ``examples`` (the D_I step was seen), or any other key with any JSON value."""

    model_config = ConfigDict(extra="forbid")
    key: str = _PHASE
    value: Any


class EventIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    kind: str = _PHASE
    data: Any = None


class InferIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    phase: str = Field(default="demonstration", min_length=1, max_length=64)
    method: str | None = None
    template: str | None = None
    max_length: int | None = Field(default=None, ge=1, le=4)
    negation: bool | None = None
    seed: int | None = None
    nonspec: Literal["auto", "random", "training"] = Field(
        default="auto", description="non-specification scenes: 'auto' follows the session's group (Group B: earlier participants' training scenes)"
    )


class PlanIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    spec: str = Field(description="PARCC specification text (SPEC.md §5)")
    objects: Any = Field(description="the inventory: a scene whose movable objects may omit x and y")
    count: int = Field(default=1, ge=1)
    seed: int = 0
    soft: bool = False
    time_limit: float | None = Field(default=None, gt=0)


class PlanOut(BaseModel):
    model_config = ConfigDict(extra="allow")
    scenes: list[dict[str, Any]]
    status: str


class ValidateIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    spec: str
    classes: list[str] | None = Field(default=None, description="known class names: others are reported as warnings")


class ValidateOut(BaseModel):
    ok: bool
    spec: str | None = None
    english: list[str] = []
    clauses: int = 0
    warnings: list[str] = []
    error: dict[str, Any] | None = None


class ComparisonOut(BaseModel):
    """The two planned arrangements; which one came from Φ_D is recorded, not shown."""

    left: dict[str, Any]
    right: dict[str, Any]
