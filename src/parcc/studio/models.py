"""Request and response bodies of the studio's API (they make ``/openapi.json``).

A request model says what the server accepts, so that a body that fits the
published schema is accepted unless it breaks one of the few rules that JSON
Schema cannot state (they are listed in each field's description).  Scenes
are described here field by field (SPEC.md §1) but validated by
:meth:`parcc.scene.Scene.from_dict`, so that an invalid scene gets the same
located message as on the command line (``SkipValidation``: the model gives
the schema, the library the checks).

Limits of the studio's config appear in the schema through ``x-limit``
markers, which :func:`parcc.studio.openapi.install_openapi` replaces with the values in
force (``maxItems``, ``maxLength``, ``maximum``).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, SkipValidation

__all__ = [
    "SpaceIn", "ObjectIn", "SceneIn", "InventoryObjectIn", "InventoryIn",
    "SessionCreate", "SessionCreated", "SessionInfo",
    "StepInfo", "Completion", "WithdrawIn", "Withdrawn", "DemonstrationIn", "Created", "Demonstration",
    "AnswerIn", "EventIn", "InferIn", "InferProgress", "PlanIn", "PlanOut", "ValidateIn", "ValidateOut",
    "ComparisonOut",
    "SEED_MAX", "LARGEST",
]

# Request bodies are strict: JSON's types as the schema states them (0 is not
# false, "5" is not 5; an integer is a number), and no unknown fields.
_REQUEST = ConfigDict(extra="forbid", strict=True)

_PHASE = Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.:-]+$")

#: A client-generated id of one submission (a UUID, say): sent again, it gets
#: the first response and stores nothing.
_SUBMISSION = Field(
    default=None, min_length=8, max_length=64, pattern=r"^[A-Za-z0-9_-]+$",
    description="a client-generated id of this submission (8-64 letters, digits, '-' or '_'): a repeat with the "
    "same id (a retry, a double click) gets the first response and stores nothing; the same id with another "
    "body is a 409",
)

#: The largest finite double: JSON numbers past it overflow, and parcc.scene refuses them.
LARGEST = 1.7976931348623157e308
_FINITE = LARGEST
#: Seeds are 31-bit: CP-SAT's random seed is a 32-bit signed integer.
SEED_MAX = 2**31 - 1



def _whole(v: Any) -> Any:
    # JSON Schema's integer is any number with no fractional part, 3.0 too;
    # strict mode would refuse it, and it would still refuse 3.5, true and "3".
    return int(v) if isinstance(v, float) and v.is_integer() else v


#: An integer as JSON Schema means it.  (Constraints go before the validator
#: in an Annotated: after it, pydantic leaves them out of the JSON schema as
#: raw "ge"/"le" keys.)
Whole = Annotated[int, BeforeValidator(_whole)]

Number = Annotated[float, Field(ge=-_FINITE, le=_FINITE)]
Size = Annotated[float, Field(gt=0, le=_FINITE)]
# A class name needs a character that str.strip() keeps (parcc.scene refuses a blank one).
ClassName = Annotated[str, Field(min_length=1, pattern=r"[^\s\x1c-\x1f]", description="the object's class, not blank")]


class SpaceIn(BaseModel):
    """The rectangle where objects may be placed; ``xmin < xmax`` and ``ymin < ymax``
    (a rule JSON Schema cannot state: the server answers 422 ``invalid_scene``)."""

    model_config = ConfigDict(extra="forbid", title="Space")
    xmin: Number
    ymin: Number
    xmax: Number
    ymax: Number


class ObjectIn(BaseModel):
    """An object of a scene: its box's centre ``x``, ``y`` and its size (SPEC.md §1)."""

    model_config = ConfigDict(extra="forbid", title="Object")
    # Optional but not nullable (parcc.scene refuses "id": null): a default of
    # None that the schema does not show.
    id: str = Field(  # type: ignore[assignment]
        default=None,
        min_length=1,
        description="unique within the scene (a rule JSON Schema cannot state); default o<index>",
    )
    class_: ClassName = Field(alias="class")
    x: Number
    y: Number
    width: Size
    height: Size
    fixed: bool = Field(default=False, description="part of the environment: never moved")
    meta: dict[str, Any] | None = None


class InventoryObjectIn(ObjectIn):
    """An object of an inventory: a movable one may leave out ``x`` and ``y``
    (a fixed one needs them, a rule JSON Schema cannot state here)."""

    model_config = ConfigDict(extra="forbid", title="InventoryObject")
    x: Number | None = None  # type: ignore[assignment]
    y: Number | None = None  # type: ignore[assignment]


_OBJECTS = "at most limits.max_objects of them"


class SceneIn(BaseModel):
    """A scene as in SPEC.md §1: a space, objects with unique ids, a tolerance."""

    model_config = ConfigDict(extra="forbid", title="Scene")
    space: SpaceIn
    tolerance: float = Field(default=1e-9, ge=0, le=_FINITE, description="slack of every comparison, in scene units")
    objects: list[ObjectIn] = Field(description=_OBJECTS, json_schema_extra={"x-limit": "max_objects"})
    meta: dict[str, Any] | None = None


class InventoryIn(SceneIn):
    """The objects to arrange: a scene whose movable objects may leave out ``x`` and ``y``."""

    model_config = ConfigDict(extra="forbid", title="Inventory")
    objects: list[InventoryObjectIn] = Field(description=_OBJECTS, json_schema_extra={"x-limit": "max_objects"})  # type: ignore[assignment]


class SessionCreate(BaseModel):
    """``mode`` ``study`` (a participant: gets a group) or ``everyday``."""

    model_config = _REQUEST
    mode: Literal["study", "everyday"] = "everyday"
    meta: dict[str, Any] = Field(
        default_factory=dict, description="free-form data about the session (e.g. a recruitment code)"
    )
    participant: str | None = Field(
        default=None, min_length=1, max_length=128, pattern=r"^[\x21-\x7e]+$",
        description="a recruitment id (from the study link's URL parameter "
        "study.recruitment.id_parameter): one session per id, a second one is 409; "
        "required when study.recruitment.required",
    )


class SessionCreated(BaseModel):
    id: str
    token: str = Field(description="bearer token for every request about this session; shown once")
    mode: str
    group: str | None = None
    code: str | None = Field(
        default=None,
        description="a study session's participant code, shown once: POST /api/withdraw with it deletes the "
        "session and all its data",
    )


class StepInfo(BaseModel):
    index: int = Field(description="0-based index among the counted steps (all but 'thanks'); N when all are done")
    number: int = Field(description="the step's number, 1 to N, for 'step k of N'")
    of: int = Field(description="N, the number of counted steps")
    kind: str
    minutes_left: int = Field(description="the expected minutes of this step and the ones after it")


class SessionInfo(BaseModel):
    id: str
    mode: str
    group: str | None
    created: float
    progress: dict[str, Any]
    step: StepInfo | None = Field(default=None, description="a study session's step")
    completed: str | None = Field(default=None, description="when a study session completed its last step (ISO 8601)")


class Completion(BaseModel):
    completed: str = Field(description="when the session completed its last step (ISO 8601)")
    completion_code: str | None = Field(description="study.recruitment.completion_code")
    completion_url: str | None = Field(description="study.recruitment.completion_url")


class WithdrawIn(BaseModel):
    model_config = _REQUEST
    code: str = Field(min_length=1, max_length=64, description="the participant code shown when the session started")


class Withdrawn(BaseModel):
    withdrawn: str = Field(description="when (ISO 8601)")
    deleted: dict[str, int] = Field(description="the records deleted, per table")


class DemonstrationIn(BaseModel):
    model_config = _REQUEST
    phase: str = _PHASE
    scene: SkipValidation[SceneIn] = Field(description="a scene as in SPEC.md §1, checked by parcc.scene")
    submission: str | None = _SUBMISSION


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

    model_config = _REQUEST
    key: str = _PHASE
    value: Any
    submission: str | None = _SUBMISSION


class EventIn(BaseModel):
    model_config = _REQUEST
    kind: str = _PHASE
    data: Any = None


class InferIn(BaseModel):
    model_config = _REQUEST
    phase: str = Field(default="demonstration", min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.:-]+$")
    method: Literal["bayes", "conditional", "paper"] | None = Field(
        default=None, description="the inference method; unset: the config's (the study's protocol)")
    template: Literal["paper", "strict", "loose", "free"] | None = None
    max_length: Annotated[int, Field(ge=1, le=4), BeforeValidator(_whole)] | None = None
    negation: bool | None = None
    seed: Annotated[int, Field(ge=0, le=SEED_MAX), BeforeValidator(_whole)] | None = None
    nonspec: Literal["auto", "random", "training", "mine"] = Field(
        default="auto",
        description="non-specification scenes: 'auto' follows the session's group "
        "(Group B: earlier participants' training scenes); 'mine': this session's own arrangements made with "
        "no rules to keep (demonstrations of phase 'unprompted'), read by bayes as the person's habits",
    )


class InferProgress(BaseModel):
    """A running inference: its stage, its steps (when known) and its seconds so far."""

    running: bool = Field(default=True, description="false: no inference of this session is running")
    stage: str | None = None
    done: int | None = None
    total: int | None = None
    seconds: float | None = None
    cancelled: bool | None = None


class PlanIn(BaseModel):
    model_config = _REQUEST
    spec: str = Field(
        description="PARCC specification text (SPEC.md §5); it must parse",
        json_schema_extra={"x-limit": "max_text_chars"},
    )
    objects: SkipValidation[InventoryIn] = Field(
        description="the inventory: a scene whose movable objects may omit x and y, checked by parcc.scene"
    )
    count: Whole = Field(default=1, ge=1, json_schema_extra={"x-limit": "max_plan_count"})
    seed: Whole = Field(default=0, ge=0, le=SEED_MAX)
    soft: bool = False
    # Bounded at a day (an exact double, unlike the largest one, which an
    # integer just past it rounds to): at most limits.max_time_limit is used anyway.
    time_limit: float | None = Field(
        default=None, gt=0, le=86_400, description="seconds; at most limits.max_time_limit are used"
    )


class PlanOut(BaseModel):
    model_config = ConfigDict(extra="allow")
    scenes: list[dict[str, Any]]
    status: str
    core: list[str] | None = Field(default=None, description="infeasible: the clauses that cannot hold together")
    core_english: list[str] | None = Field(default=None, description="infeasible: the core's clauses in English")
    absent_classes: list[str] = Field(default=[], description="classes the specification names that no object of "
                                      "the inventory has (a misspelt class, or another inventory's)")


class ValidateIn(BaseModel):
    model_config = _REQUEST
    spec: str = Field(description="PARCC specification text; a parse error is a result (ok false), not an error",
                      json_schema_extra={"x-limit": "max_text_chars"})
    classes: list[str] | None = Field(default=None, description="known class names: others are reported as warnings")


class ValidateOut(BaseModel):
    ok: bool
    spec: str | None = None
    english: list[str] = []
    clauses: int = 0
    warnings: list[str] = []
    unknown_classes: list[str] = Field(default=[], description="classes the spec uses that are not in 'classes'")
    error: dict[str, Any] | None = None


class ComparisonOut(BaseModel):
    """The two planned arrangements; which one came from Φ_D is recorded, not shown."""

    left: dict[str, Any]
    right: dict[str, Any]
