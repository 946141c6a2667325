"""The studio's configuration: the environment and the study flow, as JSON.

Everything has a default, so ``parcc serve`` runs the paper's protocol with no
file at all; a config file (``--config FILE``) only needs the keys it changes,
and is merged into the defaults key by key (lists are replaced whole).

>>> cfg = load_config(None)
>>> [s.kind for s in cfg.study.steps][:3]
['consent', 'training', 'examples']
>>> cfg.environment.classes["R"].pattern
'horizontal'
"""

from __future__ import annotations

import copy
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..errors import SceneError, UsageError
from ..scene import Scene, scenes_from_json, scenes_to_json
from .markdown import markdown_tree

__all__ = [
    "StudioConfig", "Environment", "ClassConfig", "Step", "Study", "Recruitment", "Limits", "load_config",
    "default_config_dict", "STEP_MINUTES",
]

_STATIC = Path(__file__).parent / "static"

#: The paper's box-packing table: a 24 x 24 table with an open box whose
#: inside runs from 4 to 16 on both axes (the same domain as the benchmarks).
DEFAULT_CONFIG: dict[str, Any] = {
    "environment": {
        "name": "box packing",
        "space": {"xmin": 0, "ymin": 0, "xmax": 24, "ymax": 24},
        "grid": 1.0,
        "tolerance": 0.001,
        "fixed": [
            {"id": "wallS", "class": "WallS", "x": 10, "y": 3.5, "width": 14, "height": 1, "fixed": True},
            {"id": "wallN", "class": "WallN", "x": 10, "y": 16.5, "width": 14, "height": 1, "fixed": True},
            {"id": "wallW", "class": "WallW", "x": 3.5, "y": 10, "width": 1, "height": 12, "fixed": True},
            {"id": "wallE", "class": "WallE", "x": 16.5, "y": 10, "width": 1, "height": 12, "fixed": True},
        ],
        "classes": {
            "R": {"label": "red", "width": 2, "height": 2, "min": 2, "max": 4,
                  "colour": "#d62728", "pattern": "horizontal"},
            "G": {"label": "green", "width": 3, "height": 2, "min": 2, "max": 4,
                  "colour": "#2ca02c", "pattern": "vertical"},
            "B": {"label": "blue", "width": 2, "height": 3, "min": 2, "max": 4,
                  "colour": "#1f77b4", "pattern": "diagonal"},
        },
        "appearance": {"table": "#a0522d", "fixed": "#5a5a5a", "background": "#f4f1ea"},
        # The words of an object's accessible label ("red 1, on the table, in
        # the box, touching the south wall"): the fixed classes' names, and
        # the name of the area the fixed objects enclose (null: none).
        "fixed_labels": {"WallS": "the south wall", "WallN": "the north wall",
                         "WallW": "the west wall", "WallE": "the east wall"},
        "enclosure": "the box",
    },
    "study": {
        "steps": [
            {"kind": "consent"},
            {"kind": "training", "phase": "training", "count": 5},
            {"kind": "examples", "scenes": "default_examples.json"},
            {"kind": "demonstrations", "phase": "demonstration", "count": 8},
            {"kind": "description"},
            {"kind": "specification"},
            {"kind": "comparison", "phase": "demonstration"},
            {"kind": "likert"},
            {"kind": "thanks"},
        ],
        "consent_text": (
            "This study asks you to arrange objects on a table, describe the patterns you "
            "followed and rate arrangements made by a computer. It takes about 30 minutes.\n\n"
            "Your answers are stored without your name. You may stop at any time, and you may "
            "withdraw: with the participant code that you will be shown, all your answers are deleted."
        ),
        "decline_text": "You have declined to take part. Nothing about you was stored. You may close this page now.",
        "recruitment": {"id_parameter": "participant", "required": False,
                        "completion_code": None, "completion_url": None},
        "groups": ["A", "B"],
        "assignment": "balanced",
        "group_b_nonspec": "training",
        "nonspec_count": 100,
        "randomise_sides": True,
    },
    "inference": {"method": "paper", "template": "paper", "max_length": 2, "negation": False,
                  "random": 100, "seed": 0, "p_cutoff": 0.05, "epsilon": 0.01},
    "planning": {"time_limit": 10.0, "seed": 0},
    "limits": {"max_body_bytes": 1_000_000, "max_objects": 200, "max_text_chars": 20_000,
               "max_plan_count": 10, "max_time_limit": 30.0},
}


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ClassConfig(_Strict):
    """One movable class: its box size, how many wait beside the table, its look."""

    label: str
    width: float = Field(gt=0)
    height: float = Field(gt=0)
    min: int = Field(ge=0, default=2)
    max: int = Field(ge=0, default=4)
    colour: str = "#888888"
    pattern: Literal["horizontal", "vertical", "diagonal", "dots", "cross", "none"] = "none"

    @model_validator(mode="after")
    def _range(self) -> ClassConfig:
        if self.max < self.min:
            raise ValueError(f"max ({self.max}) is smaller than min ({self.min})")
        return self


class Environment(_Strict):
    name: str = "environment"
    space: dict[str, float]
    grid: float = Field(gt=0, default=1.0)
    tolerance: float = Field(ge=0, default=0.001)
    fixed: list[dict[str, Any]] = []
    classes: dict[str, ClassConfig]
    appearance: dict[str, str] = {}
    #: Names of the fixed objects' classes in the objects' accessible labels.
    fixed_labels: dict[str, str] = {}
    #: The area the fixed objects enclose, in the labels ("in the box"); null for none.
    enclosure: str | None = None

    @model_validator(mode="after")
    def _scene(self) -> Environment:
        # The fixed objects must form a valid scene on their own: the same
        # rules (and messages) as any demonstration.
        Scene.from_dict({"space": self.space, "objects": [dict(o, fixed=True) for o in self.fixed]})
        if not self.classes:
            raise ValueError("at least one movable class is needed")
        return self


class Step(_Strict):
    kind: Literal[
        "consent", "training", "examples", "demonstrations", "description",
        "specification", "comparison", "likert", "thanks",
    ]
    phase: str | None = None
    count: int | None = Field(default=None, ge=1, le=100)
    #: For ``examples``: a scenes file (relative to the config file or the
    #: package's static folder) or an inline list of scenes.
    scenes: str | list[dict[str, Any]] | None = None
    text: str | None = None
    #: The expected time of the step, for "about N minutes left"; by default
    #: from :data:`STEP_MINUTES` (per demonstration for the demonstration steps).
    minutes: float | None = Field(default=None, ge=0, le=600)

    def expected_minutes(self) -> float:
        if self.minutes is not None:
            return self.minutes
        return STEP_MINUTES[self.kind] * (self.count or 1 if self.kind in ("training", "demonstrations") else 1)


#: Default minutes per step (per demonstration for training and demonstrations).
STEP_MINUTES: dict[str, float] = {
    "consent": 1, "training": 0.75, "examples": 2, "demonstrations": 0.75, "description": 4,
    "specification": 10, "comparison": 1, "likert": 2, "thanks": 0,
}


class Recruitment(_Strict):
    """Participants from a recruitment platform: their id in the study link's
    query (``?participant=…``), one session per id, and what ends the study."""

    #: The name of the URL parameter that holds the participant id (e.g. PROLIFIC_PID).
    id_parameter: str = Field(default="participant", min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.-]+$")
    #: Refuse to start without a participant id.
    required: bool = False
    #: Shown on the last page once every step is done (never before: not in /api/config).
    completion_code: str | None = Field(default=None, min_length=1, max_length=200)
    #: Where the last page sends the participant (e.g. the platform's completion link).
    completion_url: str | None = Field(default=None, pattern=r"^https?://[^\s]+$", max_length=2000)


class Study(_Strict):
    steps: list[Step]
    #: Markdown (paragraphs, emphasis, lists, links; raw HTML is shown as text).
    consent_text: str = ""
    decline_text: str = ""
    recruitment: Recruitment = Recruitment()
    groups: list[str] = ["A", "B"]
    #: ``balanced``, ``alternate``, ``random``, or the name of one group.
    assignment: str = "balanced"
    group_b_nonspec: Literal["training", "random"] = "training"
    nonspec_count: int = Field(default=100, ge=1)
    randomise_sides: bool = True


class Limits(_Strict):
    max_body_bytes: int = Field(default=1_000_000, ge=1024)
    # Deeper JSON passes the parser but breaks response validation on the way
    # out (a 500 on every later read of the session): refuse it on the way in.
    max_json_depth: int = Field(default=32, ge=8, le=200)
    max_objects: int = Field(default=200, ge=1)
    max_text_chars: int = Field(default=20_000, ge=100)
    max_plan_count: int = Field(default=10, ge=1)
    max_time_limit: float = Field(default=30.0, gt=0)
    # Candidate clauses an inference request may enumerate (parcc.infer's
    # budget): a participant's scene with many classes and max_length 4
    # would otherwise keep a worker busy for minutes.
    max_candidates: int = Field(default=1_000_000, ge=1000)


class StudioConfig(_Strict):
    environment: Environment
    study: Study
    inference: dict[str, Any]
    planning: dict[str, Any]
    limits: Limits
    #: The D_I scenes of the ``examples`` step, loaded (not part of the JSON).
    examples: list[dict[str, Any]] = []

    def public(self) -> dict[str, Any]:
        """What the browser needs: everything but the limits' internals and the
        completion code and link (given only to a completed session)."""
        d = self.model_dump(mode="json")
        d["limits"] = {"max_objects": self.limits.max_objects, "max_text_chars": self.limits.max_text_chars,
                       "max_plan_count": self.limits.max_plan_count}
        rec = d["study"]["recruitment"]
        rec.pop("completion_code")
        rec.pop("completion_url")
        for st, step in zip(d["study"]["steps"], self.study.steps, strict=True):
            st["minutes"] = step.expected_minutes()
        # The operator's texts as safe Markdown trees (parcc.studio.markdown).
        d["study"]["consent"] = markdown_tree(self.study.consent_text)
        d["study"]["decline"] = markdown_tree(self.study.decline_text)
        return d


def default_config_dict() -> dict[str, Any]:
    return copy.deepcopy(DEFAULT_CONFIG)


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) and k != "classes" else v
    return out


def _where(err: Mapping[str, Any]) -> str:
    return ".".join(str(p) for p in err.get("loc", ())) or "(top level)"


def _load_examples(step: Step, base: Path | None, name: str) -> list[dict[str, Any]]:
    if step.scenes is None:
        return []
    if isinstance(step.scenes, list):
        data: Any = step.scenes
        fname = f"{name}: study.steps (examples)"
    else:
        candidates = [base / step.scenes] if base else []
        candidates.append(_STATIC / step.scenes)
        path = next((p for p in candidates if p.is_file()), None)
        if path is None:
            raise UsageError(f"{name}: study.steps: the examples file {step.scenes!r} was not found")
        fname = str(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise UsageError(f"{fname}: not readable JSON: {e}") from None
    try:
        return scenes_to_json(scenes_from_json(data, filename=fname))["scenes"]
    except SceneError as e:
        raise UsageError(str(e)) from None


def load_config(source: str | Path | dict[str, Any] | None) -> StudioConfig:
    """The defaults, merged with a JSON file (or dict) of overrides.

    Raises :class:`~parcc.errors.UsageError` naming the file and the key.
    """
    base: Path | None = None
    name = "config"
    over: dict[str, Any] = {}
    if isinstance(source, dict):
        over = source
    elif source is not None:
        path = Path(source)
        name, base = str(path), path.parent
        try:
            over = json.loads(path.read_text(encoding="utf-8"))
        except OSError as e:
            raise UsageError(f"{name}: cannot read the config: {e.strerror}") from None
        except ValueError as e:
            raise UsageError(f"{name}: not valid JSON: {e}") from None
        if not isinstance(over, dict):
            raise UsageError(f"{name}: the config must be a JSON object")
    merged = _merge(DEFAULT_CONFIG, over)
    try:
        cfg = StudioConfig.model_validate(merged)
    except ValidationError as e:
        first = e.errors()[0]
        raise UsageError(f"{name}: {_where(first)}: {first['msg']}") from None
    except SceneError as e:
        raise UsageError(f"{name}: environment: {e}") from None
    examples: list[dict[str, Any]] = []
    for step in cfg.study.steps:
        if step.kind == "examples":
            examples = _load_examples(step, base, name)
    if not cfg.study.groups:
        raise UsageError(f"{name}: study.groups: at least one group is needed")
    if cfg.study.assignment not in ("balanced", "alternate", "random", *cfg.study.groups):
        raise UsageError(f"{name}: study.assignment: {cfg.study.assignment!r} is not 'balanced', 'alternate', 'random' "
                         f"or a group ({', '.join(cfg.study.groups)})")
    return cfg.model_copy(update={"examples": examples})
