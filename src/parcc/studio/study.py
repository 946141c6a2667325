"""The study's logic: what the studio does for a session, over the database and the config.

Plain functions, with no HTTP in them: the routers (``api_*.py``) read the
request, call one of these and send back what it returns.  A request the
study refuses raises :class:`StudyError` (a :class:`~parcc.errors.ParccError`,
so 422 over HTTP) with a message that names the field or the limit and its
place in the request body (``loc``), or :class:`Conflict` (409) for a request
the session's state does not allow: :class:`OutOfOrder`, a step asked for
before the step it needs (or again), and inference that the stored
demonstrations cannot support.  Errors of the library (a bad scene or
specification) come back located, or pass through as they are.

>>> from parcc.studio.config import load_config
>>> cfg = load_config({"study": {"assignment": "alternate"}})
>>> choose_group(cfg, {"A": 1})
'B'
>>> balanced = load_config(None)
>>> choose_group(balanced, GroupCounts(completed={"A": 1}, started={"A": 1, "B": 4}))
'B'
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import secrets
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import replace
from functools import partial
from typing import Any

from ..errors import BudgetExceeded, InferenceError, ParccError, ParseError, PlanError, SceneError
from ..infer import METHODS, Cancelled, Watch, watching
from ..infer import infer as infer_spec
from ..infer.conditional import ConditionalSettings
from ..infer.model import BayesSettings
from ..infer.progress import checkpoint
from ..logic.ast import Spec
from ..logic.nl import describe, describe_lines
from ..logic.parser import parse_spec
from ..logic.printer import to_text
from ..plan import plan as plan_scenes
from ..scene import Scene
from .config import Step, StudioConfig
from .db import Added, Database, DuplicateParticipant, GroupCounts, Session, SessionGone, iso
from .models import LARGEST, InferIn, PlanIn

__all__ = [
    "StudyError", "Conflict", "OutOfOrder", "NotFound", "Runs",
    "choose_group", "create_session", "session_info", "export_session", "step_count", "add_demonstration",
    "add_answer", "current_step", "advance", "complete", "withdraw", "normalise_code",
    "validate", "environment_classes", "infer", "plan", "comparison", "export_csv", "CSV_COLUMNS",
]


class StudyError(ParccError):
    """A request the study refuses: a bad value, or one over a limit of the config.

    ``loc`` is the place in the request body (``("body", "scene", "objects", 1,
    "width")``), ``code`` a machine-readable kind (see
    :data:`parcc.studio.problems.CODES`); ``line`` and ``column`` locate an
    error in specification text.
    """

    def __init__(self, message: str, *, loc: tuple[str | int, ...] = (), code: str = "invalid_value",
                 line: int | None = None, column: int | None = None) -> None:
        super().__init__(message)
        self.loc, self.code, self.line, self.column = loc, code, line, column


class Conflict(StudyError):
    """A request that the session's state does not allow (409): asking again
    would work once the state is different."""

    def __init__(self, message: str, *, loc: tuple[str | int, ...] = (), code: str = "conflict") -> None:
        super().__init__(message, loc=loc, code=code)


class NotFound(StudyError):
    """Nothing is stored under the key of the request (404): a participant code of no session."""

    def __init__(self, message: str, *, loc: tuple[str | int, ...] = ()) -> None:
        super().__init__(message, loc=loc, code="not_found")


class OutOfOrder(Conflict):
    """A step asked for before the step it needs, or again once it is complete (409).

    A rating before the comparison, a comparison before the specification,
    inference before any demonstration.
    """


# ------------------------------------------------------------------------------
# Sessions


def choose_group(cfg: StudioConfig, counts: GroupCounts | Mapping[str | None, int]) -> str:
    """The group of a new study session, given the study sessions per group so far.

    ``balanced`` counts *completed* sessions only (an abandoned session does
    not fill its group); among groups with as many completed sessions, the
    one with fewer started sessions comes first, so that participants who
    start at the same time are spread too.  ``alternate`` goes by the
    sessions started.  A plain mapping counts as both.
    """
    done, started = (counts.completed, counts.started) if isinstance(counts, GroupCounts) else (counts, counts)
    groups = cfg.study.groups
    rule = cfg.study.assignment
    if rule in groups:
        return rule
    if rule == "random":
        return groups[secrets.randbelow(len(groups))]
    if rule == "alternate":
        return groups[sum(started.values()) % len(groups)]
    return min(groups, key=lambda g: (done.get(g, 0), started.get(g, 0), groups.index(g)))  # balanced


#: The letters of a participant (withdrawal) code: no 0/O, 1/I/L.
_CODE_ALPHABET = "ABCDEFGHJKMNPQRSTUVWXYZ23456789"


def _new_code() -> str:
    raw = "".join(secrets.choice(_CODE_ALPHABET) for _ in range(12))
    return "-".join(raw[i:i + 4] for i in range(0, 12, 4))


def normalise_code(code: str) -> str:
    """A participant code as typed (any case, spaces or dashes) in its stored form."""
    return "".join(ch for ch in code.upper() if ch.isalnum())


def _code_hash(code: str) -> str:
    return hashlib.sha256(normalise_code(code).encode()).hexdigest()


def create_session(
    db: Database, cfg: StudioConfig, token_hash: str, session_id: str, mode: str, meta: dict[str, Any],
    participant: str | None,
) -> dict[str, Any]:
    """Start a session: its group, and for a study session a participant code
    (shown once: it withdraws the session) and its recruitment id.

    A study that requires a recruitment id refuses a study session without
    one (422); a second session (of either mode) for the same id is a
    :class:`Conflict`.
    """
    rec = cfg.study.recruitment
    if mode == "study" and participant is None and rec.required:
        raise StudyError(f"participant: this study needs a participant id: open it from the link you were given "
                         f"(?{rec.id_parameter}=…)", loc=("body", "participant"), code="missing")
    code = _new_code() if mode == "study" else None
    try:
        group = db.create_session(session_id, token_hash, mode, partial(choose_group, cfg), meta,
                                  participant=participant, withdraw_hash=_code_hash(code) if code else None)
    except DuplicateParticipant as e:
        raise Conflict(f"participant: the participant id {e.participant!r} has a session already "
                       f"(started {iso(e.created)}); one session per participant", loc=("body", "participant"),
                       code="duplicate_participant") from None
    return {"id": session_id, "mode": mode, "group": group, "code": code}


# ------------------------------------------------------------------------------
# Progress through the study's steps


def step_done(step: Step, progress: Mapping[str, Any]) -> bool:
    """Whether the session's stored records complete ``step`` (as the page decides it)."""
    k = step.kind
    if k in ("training", "demonstrations"):
        return int(progress["demonstrations"].get(step.phase, 0)) >= (step.count or 1)
    if k in ("consent", "examples", "description", "specification", "likert"):
        return k in progress["answers"]
    if k == "comparison":
        return "comparison" in progress["results"]
    return False  # thanks


def _counted(cfg: StudioConfig) -> list[Step]:
    """The steps that "step k of N" counts: all but the closing page."""
    return [st for st in cfg.study.steps if st.kind != "thanks"]


def current_step(cfg: StudioConfig, progress: Mapping[str, Any]) -> int:
    """The 0-based index (among :func:`_counted` steps) of the first step not done; N when all are."""
    steps = _counted(cfg)
    return next((i for i, st in enumerate(steps) if not step_done(st, progress)), len(steps))


def _step_left(step: Step, progress: Mapping[str, Any] | None) -> float:
    """The expected minutes still to go in ``step``: a demonstration step counts down per demonstration."""
    m = step.expected_minutes()
    if progress is None or step.kind not in ("training", "demonstrations") or not step.count:
        return m
    made = int(progress["demonstrations"].get(step.phase, 0))
    return m * max(0, step.count - made) / step.count


def _step_info(cfg: StudioConfig, index: int, progress: Mapping[str, Any] | None = None) -> dict[str, Any]:
    steps = _counted(cfg)
    left = sum(_step_left(st, progress) if i == index else st.expected_minutes()
               for i, st in enumerate(steps[index:], start=index))
    # Rounded half up, as the page rounds it.
    return {"index": index, "number": min(index + 1, len(steps)), "of": len(steps),
            "kind": steps[index].kind if index < len(steps) else "thanks", "minutes_left": int(left + 0.5)}


def advance(db: Database, cfg: StudioConfig, session: Session) -> None:
    """Record the step a study session is at, and when it completes the last one.

    Called after every write of a study step, so that group balancing can
    count completed sessions and the report can say where others stopped.
    """
    if session.mode != "study":
        return
    index = current_step(cfg, db.progress(session.id))
    info = _step_info(cfg, index)
    db.set_step(session.id, index, info["kind"], index >= len(_counted(cfg)))


def complete(db: Database, cfg: StudioConfig, session: Session) -> dict[str, Any]:
    """The end of a completed study session: when, and the configured completion code or link.

    A session with a step still to do is a :class:`OutOfOrder` (409): the
    code is given only for a finished study.
    """
    if session.mode != "study":
        raise OutOfOrder("complete: only a study session is completed")
    index = current_step(cfg, db.progress(session.id))
    steps = _counted(cfg)
    if index < len(steps):
        raise OutOfOrder(f"complete: the study is not finished: step {index + 1} of {len(steps)} "
                         f"({steps[index].kind}) is still to do")
    done = db.set_step(session.id, index, "thanks", True)
    rec = cfg.study.recruitment
    return {"completed": iso(done), "completion_code": rec.completion_code, "completion_url": rec.completion_url}


def withdraw(db: Database, code: str, runs: Runs | None = None) -> dict[str, Any]:
    """Delete the session of a participant code with all its data; the withdrawal is logged.

    With ``runs``, the session's running inference (a comparison being made) is
    cancelled too: it would store nothing anyway."""
    done = db.withdraw(_code_hash(code)) if normalise_code(code) else None
    if done is None:
        raise NotFound("code: no session has this participant code (check it, or it was withdrawn already)",
                       loc=("body", "code"))
    if runs is not None:
        runs.stop(done["session"])
    return {"withdrawn": done["withdrawn"], "deleted": done["deleted"]}


def session_info(db: Database, session: Session, cfg: StudioConfig | None = None) -> dict[str, Any]:
    """The session and its progress (demonstrations per phase, answer keys, result kinds); with
    ``cfg``, for a study session, the step it is at (``{"number", "of", "kind", "minutes_left"}``)."""
    progress = db.progress(session.id)
    out = {"id": session.id, "mode": session.mode, "group": session.group, "created": session.created,
           "progress": progress}
    if cfg is not None and session.mode == "study":
        out["step"] = _step_info(cfg, current_step(cfg, progress), progress)
        out["completed"] = iso(session.completed)
    return out


def export_session(db: Database, session: Session) -> dict[str, Any]:
    """Everything stored about the session; times in ISO 8601 (UTC)."""
    sid = session.id

    def dated(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [{**r, "created": iso(r["created"])} for r in rows]

    return {
        "id": sid, "mode": session.mode, "group": session.group, "created": iso(session.created),
        "participant": session.participant, "completed": iso(session.completed),
        "demonstrations": dated(db.demonstrations(sid)), "answers": dated(db.answers(sid)),
        "events": dated(db.events(sid)), "results": dated(db.results(sid)),
    }


# ------------------------------------------------------------------------------
# Scenes and specifications from people, checked against the limits


def _scene_loc(e: SceneError, data: Any, base: Sequence[str | int]) -> list[str | int]:
    """The JSON path of a scene error inside the request body.

    ``SceneError.obj`` is an object's id or its index; the path uses the index.
    A duplicate id is reported at its later object.
    """
    loc: list[str | int] = list(base)
    if e.obj is not None:
        loc.append("objects")
        index: str | int = e.obj
        objs = data.get("objects") if isinstance(data, dict) else None
        if isinstance(e.obj, str) and isinstance(objs, list):
            hits = [i for i, o in enumerate(objs) if isinstance(o, dict) and o.get("id") == e.obj]
            if hits:
                index = hits[-1] if e.message.startswith("duplicate id") else hits[0]
        loc.append(index)
    if e.field is not None:
        loc.extend(e.field.split("."))
    return loc


def _not_too_large(data: Any, what: str) -> None:
    """Refuse an integer past the largest double, compared exactly.

    parcc.scene converts numbers to floats, and an integer a little past the
    largest double rounds down to it, so it would pass there while the
    published schema (``maximum``) refuses it.
    """
    def check(v: Any, loc: tuple[str | int, ...]) -> None:
        if isinstance(v, int) and not isinstance(v, bool) and abs(v) > LARGEST:
            field = ".".join(map(str, loc[2:]))
            raise StudyError(f"{what}: field {field!r}: number is too large (beyond the largest double)",
                             loc=loc, code="invalid_scene")

    if not isinstance(data, dict):
        return
    space = data.get("space")
    if isinstance(space, dict):
        for k, v in space.items():
            check(v, ("body", what, "space", k))
    check(data.get("tolerance"), ("body", what, "tolerance"))
    objs = data.get("objects")
    if isinstance(objs, list):
        for i, o in enumerate(objs):
            if isinstance(o, dict):
                for k in ("x", "y", "width", "height"):
                    check(o.get(k), ("body", what, "objects", i, k))


def _scene(data: Any, cfg: StudioConfig, *, require_positions: bool = True, what: str = "scene") -> Scene:
    objs = data.get("objects") if isinstance(data, dict) else None
    if isinstance(objs, list) and len(objs) > cfg.limits.max_objects:
        raise StudyError(
            f"{what}: {len(objs)} objects; the studio accepts at most {cfg.limits.max_objects} per scene "
            f"(limits.max_objects in the studio config)", loc=("body", what, "objects"), code="limit"
        )
    _not_too_large(data, what)
    space = data.get("space") if isinstance(data, dict) else None
    if isinstance(space, dict):
        # parcc.scene ignores unknown fields of the space (it refuses them in a
        # scene and in an object); the studio's schema promises to refuse them.
        unknown = sorted(set(space) - {"xmin", "ymin", "xmax", "ymax"})
        if unknown:
            raise StudyError(f"{what}: field 'space.{unknown[0]}': unknown field (expected xmin, ymin, xmax, ymax)",
                             loc=("body", what, "space", unknown[0]), code="invalid_scene")
    try:
        return Scene.from_dict(data, require_positions=require_positions)
    except SceneError as e:
        raise StudyError(f"{what}: {e}", loc=tuple(_scene_loc(e, data, ("body", what))), code="invalid_scene") from None


def _text(text: str, cfg: StudioConfig, what: str, loc: tuple[str | int, ...] = ()) -> str:
    if len(text) > cfg.limits.max_text_chars:
        raise StudyError(f"{what}: {len(text)} characters; "
                         f"at most {cfg.limits.max_text_chars} are accepted (limits.max_text_chars)",
                         loc=loc or ("body", what), code="limit")
    return text


def _spec(text: Any, cfg: StudioConfig, what: str = "spec", loc: tuple[str | int, ...] = ()) -> Spec:
    loc = loc or ("body", what)
    if not isinstance(text, str):
        got = {type(None): "nothing (null)", bool: "true or false", int: "a number", float: "a number",
               list: "a list", dict: "an object"}.get(type(text), "another kind of value")
        raise StudyError(f"{what}: must be text, got {got}", loc=loc)
    try:
        return parse_spec(_text(text, cfg, what, loc))
    except ParseError as e:
        raise StudyError(f"{what}: {e}", loc=loc, code="invalid_spec", line=e.line, column=e.column) from None


def step_count(cfg: StudioConfig, session: Session, phase: str) -> int | None:
    """How many demonstrations of ``phase`` a study session makes (its steps' counts), or ``None``: no limit."""
    if session.mode != "study":
        return None
    counts = [st.count for st in cfg.study.steps
              if st.kind in ("training", "demonstrations") and st.phase == phase and st.count]
    return sum(counts) if counts else None


def _stored(added: Added, what: str, submission: str | None) -> int:
    """The id of a submission that was stored (now or before), or the 409 of one that was not."""
    if added.outcome == "different":
        raise Conflict(f"submission: {submission!r} was already used for a different {what} in this session "
                       f"(a submission id names one submission; make a new one for new data)",
                       loc=("body", "submission"))
    assert added.id is not None
    return added.id


def add_demonstration(db: Database, cfg: StudioConfig, session: Session, phase: str, scene: Any,
                      submission: str | None = None) -> int:
    """Store a demonstration (a scene as in SPEC.md §1, validated); returns its id.

    A ``submission`` id stored before returns the id stored then and writes
    nothing (a retry, a double click).  In a study session, a demonstration
    beyond its step's count (a second tab, an old page) is a :class:`Conflict`.
    """
    limit = step_count(cfg, session, phase)
    added = db.add_submission("demonstrations", session.id, phase, _scene(scene, cfg).to_dict(),
                              submission=submission, limit=limit)
    if added.outcome == "full":
        raise Conflict(f"phase {phase!r}: this session already has its {limit} demonstration"
                       f"{'' if limit == 1 else 's'} (the study's step count); nothing was stored",
                       loc=("body", "phase"))
    return _stored(added, "demonstration", submission)


def validate(cfg: StudioConfig, text: str, classes: list[str] | None = None) -> dict[str, Any]:
    """Parse a specification and say it in English; a parse error is a result, not an error.

    Classes used by the specification that are not in ``classes`` (when given)
    are reported as warnings.
    """
    _text(text, cfg, "spec", ("body", "spec"))
    try:
        spec = parse_spec(text)
    except ParseError as e:
        error = {"message": e.message, "line": e.line, "column": e.column, "text": str(e), "source_line": e.source_line}
        return {"ok": False, "error": error}
    unknown = _unknown_classes(spec, classes) if classes is not None else []
    warnings = [f"unknown class {c!r} (the classes are {', '.join(classes or [])})" for c in unknown]
    return {"ok": True, "spec": to_text(spec), "english": describe_lines(spec), "clauses": len(spec.clauses),
            "warnings": warnings, "unknown_classes": unknown}


def _unknown_classes(spec: Spec, classes: Sequence[str]) -> list[str]:
    known = set(classes)
    used = sorted({c for cl in spec.clauses for lit in cl.literals for c in (lit.related, lit.target)})
    return [c for c in used if c not in known]


def environment_classes(cfg: StudioConfig) -> list[str]:
    """The classes of the study's environment: the movable ones, then the fixed objects' (the walls)."""
    out = list(cfg.environment.classes)
    for o in cfg.environment.fixed:
        c = o.get("class") if isinstance(o, dict) else None
        if isinstance(c, str) and c not in out:
            out.append(c)
    return out


# ------------------------------------------------------------------------------
# Answers


def _likert(db: Database, session: Session, value: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise StudyError("likert: must be an object {\"q1\": 1-5, \"q2\": 1-5, \"q3\": 1-5}", loc=("body", "value"))
    out: dict[str, Any] = {}
    for q in ("q1", "q2", "q3"):
        v = value.get(q)
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 5:
            raise StudyError(f"likert: field {q!r}: must be an integer from 1 to 5, got {v!r}",
                             loc=("body", "value", q))
        out[q] = v
    comp = db.results(session.id, "comparison")
    if comp:
        # Which side was C_D is recorded with the ratings, so the ratings can
        # be read without a join on timestamps.
        out["left"] = comp[0]["data"]["left"]
        out["comparison"] = comp[0]["id"]
    elif session.mode == "study":
        raise OutOfOrder("likert: there is no comparison to rate yet (POST /api/sessions/{id}/comparison first)",
                         loc=("body", "key"))
    if session.mode == "study" and db.latest("answers", session.id, "likert") is not None:
        # The first rating stands, as the first comparison does.
        raise OutOfOrder("likert: this session has already rated its comparison (the first rating stands)",
                         loc=("body", "key"))
    return out


def _answer_value(db: Database, cfg: StudioConfig, session: Session, key: str, value: Any) -> Any:
    """The value to store for an answer: checked, and for some keys completed."""
    if key == "consent":
        if value is not True:
            raise StudyError("consent: the value must be true (consent given)", loc=("body", "value"))
    elif key == "description":
        if not isinstance(value, str):
            raise StudyError("description: must be text", loc=("body", "value"))
        _text(value, cfg, "description", ("body", "value"))
    elif key == "specification":
        text = value.get("text") if isinstance(value, dict) else value
        loc = ("body", "value", "text") if isinstance(value, dict) else ("body", "value")
        spec = _spec(text, cfg, "specification", loc)
        mode = value.get("mode") if isinstance(value, dict) else None
        confirmed = value.get("confirmed") if isinstance(value, dict) else None
        if confirmed is not None and not isinstance(confirmed, bool):
            raise StudyError("specification: field 'confirmed' must be true or false",
                             loc=("body", "value", "confirmed"))
        # No rule at all, or classes the environment does not have: refused
        # until the participant confirms it (the page asks), and flagged in
        # the report either way.
        classes = environment_classes(cfg)
        unknown = _unknown_classes(spec, classes)
        if (not spec.clauses or unknown) and confirmed is not True:
            what = ("has no rule: it says that any arrangement would do" if not spec.clauses else
                    f"names {'a class' if len(unknown) == 1 else 'classes'} the environment does not have: "
                    f"{', '.join(unknown)} (the classes are {', '.join(classes)})")
            raise StudyError(f"specification: the specification {what}; fix it, or send it as "
                             f"{{\"text\": …, \"confirmed\": true}} once the participant has confirmed it",
                             loc=("body", "value", "confirmed"), code="unconfirmed")
        value = {"text": text, "canonical": to_text(spec), "mode": mode, "clauses": len(spec.clauses),
                 "unknown_classes": unknown, "confirmed": bool(confirmed),
                 **_typed(value, cfg)}
    elif key == "likert":
        value = _likert(db, session, value)
    return value


def _typed(value: Any, cfg: StudioConfig) -> dict[str, str]:
    """A specification answer's ``typed``: the participant's own text when the
    menus' rules were submitted instead (stored as typed, not parsed)."""
    typed = value.get("typed") if isinstance(value, dict) else None
    if typed is None:
        return {}
    if not isinstance(typed, str):
        raise StudyError("specification: field 'typed' must be text", loc=("body", "value", "typed"))
    _text(typed, cfg, "typed", ("body", "value", "typed"))
    return {"typed": typed}


def add_answer(db: Database, cfg: StudioConfig, session: Session, key: str, value: Any,
               submission: str | None = None) -> int:
    """Store an answer of the study (see docs/studio.md for the keys with rules); returns its id.

    A ``submission`` id stored before for the same key returns the id stored
    then and writes nothing, before the key's rules are checked again (the
    repeat of a rating is not a second rating).
    """
    if submission is not None:
        before = db.submitted("answers", session.id, submission)
        if before is not None:
            if before["key"] != key:
                raise Conflict(f"submission: {submission!r} was already used for the answer {before['key']!r} "
                               f"in this session (make a new submission id for new data)",
                               loc=("body", "submission"))
            return int(before["id"])
    # Checked again inside the write, for two requests with one id at once: the first stands.
    added = db.add_submission("answers", session.id, key, _answer_value(db, cfg, session, key, value),
                              submission=submission, same_payload=False)
    return _stored(added, "answer", submission)


# ------------------------------------------------------------------------------
# Inference and planning


def _step_phase(cfg: StudioConfig, kind: str, default: str) -> str:
    return next((st.phase for st in cfg.study.steps if st.kind == kind and st.phase), default)


def _over_budget(e: BudgetExceeded, cfg: StudioConfig) -> str:
    key = "limits.max_candidates" if e.budget >= cfg.limits.max_candidates else "inference.budget"
    return (
        f"the template '{e.template}' allows {e.total:,} candidate clauses of length up to {e.max_length}, "
        f"over the studio's budget of {e.budget:,} ({key} in the studio config): "
        f"choose a narrower template (paper or strict) or a smaller max_length"
    )


def _nonspec(
    db: Database, cfg: StudioConfig, session: Session, want: str, random_count: int
) -> tuple[list[Scene] | None, dict[str, Any]]:
    """The non-specification scenes ℛ (``None``: random ones) and where they came from."""
    if want == "mine":
        return _own_unprompted(db, session)
    if want == "auto":
        later_group = session.group is not None and session.group != cfg.study.groups[0]
        want = "training" if later_group and cfg.study.group_b_nonspec == "training" else "random"
    source: dict[str, Any] = {"kind": "random", "count": random_count}
    if want == "training":
        others = [g for g in cfg.study.groups if g != session.group] or cfg.study.groups
        found = db.other_training_scenes(session.id, others, _step_phase(cfg, "training", "training"),
                                         cfg.study.nonspec_count)
        if found:
            return [Scene.from_dict(d) for d in found], {"kind": "training", "groups": others, "count": len(found)}
        source["note"] = "no earlier training scenes: random non-specification scenes were used"
    return None, source


#: The phase of a session's own arrangements made with no rules to keep (``nonspec: 'mine'``).
UNPROMPTED = "unprompted"


def _own_unprompted(db: Database, session: Session) -> tuple[list[Scene], dict[str, Any]]:
    """``nonspec: 'mine'``: this session's demonstrations of phase ``unprompted`` (409 when it has none)."""
    rows = db.demonstrations(session.id, UNPROMPTED)
    if not rows:
        raise OutOfOrder(f"nonspec 'mine': this session has no arrangements of phase {UNPROMPTED!r} yet (store "
                         f"the ones made with no rules to keep under that phase, or choose another nonspec)",
                         loc=("body", "nonspec"))
    return [Scene.from_dict(r["scene"]) for r in rows], {"kind": "mine", "phase": UNPROMPTED, "count": len(rows)}


def _bayes_settings(kw: dict[str, Any], cfg: StudioConfig, options: InferIn | None,
                    want: str) -> tuple[None, dict[str, Any]]:
    """Turn ``kw`` into the bayes method's settings, in place; it draws no random scenes (the training
    arrangements it may read are :func:`_bayes_unprompted`'s).

    The scene settings of the other methods go (the library refuses them).
    The config's ``max_length`` and ``negation`` are its method's (the paper's
    protocol by default), so unless that method is bayes, a request that
    leaves them unset gets the bayes method's own (3, and its "never touches"
    rules on); ``negation`` becomes ``BayesSettings.never_touches``.
    """
    if want == "random":
        raise StudyError("nonspec: 'random'; the bayes method draws no random scenes: leave nonspec 'auto', or "
                         "choose 'training' (people's training arrangements, made with no rules, tell habits from "
                         "rules), or method 'conditional' or 'paper' for random ones", loc=("body", "nonspec"))
    for key in ("random", "epsilon", "p_cutoff"):
        kw.pop(key, None)
    if cfg.inference.get("method") != "bayes":
        for key in ("max_length", "negation"):
            if options is None or getattr(options, key) is None:
                kw.pop(key, None)
    negation = kw.pop("negation", None)
    if negation is not None:
        kw["bayes"] = BayesSettings(never_touches=bool(negation))
    return None, {"kind": "none", "note": "the bayes method draws no non-specification scenes"}


def _bayes_unprompted(db: Database, cfg: StudioConfig, session: Session, want: str,
                      source: dict[str, Any]) -> tuple[list[Scene] | None, dict[str, Any]]:
    """``nonspec: 'training'`` with bayes: people's training arrangements as their unprompted ones (q₀, habits);
    ``'mine'``: the session's own (:func:`_own_unprompted`)."""
    if want == "mine":
        return _own_unprompted(db, session)
    if want != "training":
        return None, source
    scenes, found = _nonspec(db, cfg, session, "training", 0)
    if scenes is None:
        return None, {"kind": "none", "note": "no earlier training scenes: the bayes method ran without them"}
    return scenes, found


def _run_inference(
    db: Database, cfg: StudioConfig, session: Session, phase: str, options: InferIn | None = None
) -> dict[str, Any]:
    rows = db.demonstrations(session.id, phase)
    if not rows:
        raise OutOfOrder(f"no demonstrations in phase {phase!r} in this session yet",
                         loc=("body", "phase") if options is not None else ())
    demos = [Scene.from_dict(r["scene"]) for r in rows]
    kw = dict(cfg.inference)
    if options is not None:
        kw.update(options.model_dump(include={"method", "template", "max_length", "negation", "seed"},
                                     exclude_none=True))
    kw.setdefault("method", METHODS[0])
    want = options.nonspec if options is not None else "auto"
    if kw["method"] == "bayes":
        nonspec, source = _bayes_settings(kw, cfg, options, want)
        nonspec, source = _bayes_unprompted(db, cfg, session, want, source)
    else:
        nonspec, source = _nonspec(db, cfg, session, want, int(kw.get("random", 100)))
    if kw["method"] != "paper":
        kw.pop("p_cutoff", None)  # the paper's cut-off; other methods refuse it
    if kw["method"] == "conditional" and "negation" in kw:
        # The conditional method's own switch for its "never touches" rules
        # (on by default): infer's negation= alone only ever turns them on.
        kw["conditional"] = replace(kw.get("conditional") or ConditionalSettings(), negation=bool(kw["negation"]))
    cap = cfg.limits.max_candidates
    kw["budget"] = min(int(kw.get("budget", cap)), cap)
    started = time.perf_counter()
    # Whether inference can run depends on the demonstrations stored so far
    # (their classes, their spaces) as much as on the request: a conflict with
    # the session's state, which more or other demonstrations can resolve.
    try:
        result = infer_spec(demos, nonspec=nonspec, **kw)
    except Cancelled:
        raise
    except BudgetExceeded as e:
        raise Conflict(_over_budget(e, cfg), code="budget") from None
    except InferenceError as e:
        raise Conflict(f"this session's demonstrations of phase {phase!r} cannot be used for inference: {e}") from None
    out = dict(result.to_dict())
    out["english"] = describe_lines(result.spec)
    out["nonspec_source"] = source
    out["demonstrations"] = [r["id"] for r in rows]
    out["phase"] = phase
    out["seconds"] = round(time.perf_counter() - started, 4)
    return out


class Runs:
    """The inference runs in progress in this process: at most one per session.

    A second request while one runs is a :class:`Conflict` (a double click
    must not start two runs of many seconds); :meth:`progress` reads how far
    a run is, and :meth:`cancel` stops it at its next checkpoint
    (:mod:`parcc.infer.progress`).
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._runs: dict[str, Watch] = {}

    @contextmanager
    def run(self, session_id: str) -> Iterator[Watch]:
        with self._lock:
            if session_id in self._runs:
                raise Conflict("an inference of this session is already running: wait for it, or cancel it "
                               "(POST /api/sessions/{id}/infer/cancel)", code="running")
            w = self._runs[session_id] = Watch()
        try:
            with watching(w):
                yield w
        finally:
            with self._lock:
                self._runs.pop(session_id, None)

    def progress(self, session_id: str) -> dict[str, Any]:
        """``{"running": false}``, or the running inference's stage, steps and seconds so far."""
        with self._lock:
            w = self._runs.get(session_id)
        return {"running": False} if w is None else {"running": True, **w.snapshot()}

    def stop(self, session_id: str) -> None:
        """Cancel the session's running inference, if one runs."""
        with self._lock:
            w = self._runs.get(session_id)
        if w is not None:
            w.cancel()

    def cancel(self, session_id: str) -> dict[str, Any]:
        """Stop the session's running inference; a :class:`Conflict` when none runs."""
        with self._lock:
            w = self._runs.get(session_id)
        if w is None:
            raise Conflict("no inference of this session is running (it may have just finished)")
        w.cancel()
        return {"cancelled": True, **w.snapshot()}


def infer(db: Database, cfg: StudioConfig, session: Session, options: InferIn,
          runs: Runs | None = None) -> dict[str, Any]:
    """Infer a specification from the session's demonstrations of ``options.phase``, and store it.

    The config's ``inference`` settings, overridden by the options that are
    set; the candidate budget is at most ``limits.max_candidates``.  With
    ``runs``, one run per session at a time, which can be cancelled (409
    ``cancelled``).
    """
    with runs.run(session.id) if runs is not None else _no_watch():
        try:
            out = _run_inference(db, cfg, session, options.phase, options)
        except Cancelled as e:
            raise Conflict(f"{e}: nothing was stored", code="cancelled") from None
    with _gone("inference"):
        db.add_results(session.id, [("inference", out)])
    return out


@contextmanager
def _gone(what: str) -> Iterator[None]:
    """A session withdrawn while its request ran: 404, and nothing was written."""
    try:
        yield
    except SessionGone:
        raise NotFound(f"this session was withdrawn while its {what} ran: nothing was stored") from None


@contextmanager
def _no_watch() -> Iterator[None]:
    yield None


def _run_plan(cfg: StudioConfig, spec: Spec, inventory: Scene, *, count: int = 1, seed: int | None = None,
              soft: bool = False, time_limit: float | None = None) -> dict[str, Any]:
    lim = cfg.limits
    tl = min(float(time_limit or cfg.planning.get("time_limit", 10.0)), lim.max_time_limit)
    result = plan_scenes(spec, inventory, count=min(count, lim.max_plan_count),
                         seed=cfg.planning.get("seed", 0) if seed is None else seed,
                         time_limit=tl, soft=soft)
    out = dict(result.to_dict())
    out["status"] = result.status
    out["scenes"] = [sc.to_dict() for sc in result.scenes]
    if result.status == "infeasible":
        # The conflicting clauses in the words of parcc.logic.nl, so that no page words them itself.
        out["core_english"] = [describe(c) for c in result.core]
    return out


def _fits(inventory: Scene) -> None:
    """Refuse a movable object larger than the space: it can never be placed.

    The planner would hand CP-SAT a size of more grid cells than an int64
    holds (a RuntimeError, so a 500) for an object far larger than the space.
    """
    sp = inventory.space
    for i, o in enumerate(inventory.objects):
        if o.fixed:
            continue
        for fld, size, room in (("width", o.width, sp.width), ("height", o.height, sp.height)):
            if size > room:
                raise StudyError(f"objects: object {o.id!r}, field {fld!r}: "
                                 f"{size:g} is larger than the space ({room:g}); it can never be placed",
                                 loc=("body", "objects", "objects", i, fld))


def plan(db: Database, cfg: StudioConfig, session: Session, request: PlanIn) -> dict[str, Any]:
    """Plan arrangements of ``request.objects`` that satisfy ``request.spec``, and store them.

    An infeasible plan is a result (status ``infeasible``), not an error.
    """
    spec = _spec(request.spec, cfg)
    inventory = _scene(request.objects, cfg, require_positions=False, what="objects")
    _fits(inventory)
    if request.count > cfg.limits.max_plan_count:
        raise StudyError(f"count: {request.count}; "
                         f"at most {cfg.limits.max_plan_count} arrangements per request (limits.max_plan_count)",
                         loc=("body", "count"), code="limit")
    try:
        out = _run_plan(cfg, spec, inventory, count=request.count, seed=request.seed, soft=request.soft,
                        time_limit=request.time_limit)
    except PlanError as e:
        # The planner's own advice names its --resolution, which the API has not: say what is wrong instead.
        raise StudyError(f"objects: the planner cannot lay them out: {e.reason}",
                         loc=("body", "objects")) from None
    with _gone("planning"):
        db.add_results(session.id, [("plan", {"spec": request.spec, "status": out["status"], "scenes": out["scenes"]})])
    return out


# ------------------------------------------------------------------------------
# The comparison step


def _strip_positions(scene: dict[str, Any]) -> dict[str, Any]:
    """The inventory of a scene: fixed objects stay, movable ones lose x and y."""
    objs = []
    for o in scene["objects"]:
        o = dict(o)
        if not o.get("fixed"):
            o.pop("x", None)
            o.pop("y", None)
        objs.append(o)
    return {**{k: v for k, v in scene.items() if k != "objects"}, "objects": objs}


def _optimised_plan(cfg: StudioConfig, spec: Spec, inventory: Scene, seed: int) -> dict[str, Any]:
    try:
        _fits(inventory)
        p = _run_plan(cfg, spec, inventory, seed=seed)
        if not p["scenes"]:
            # The paper's C_D and C_S *optimise* satisfaction: when not every
            # clause can hold, satisfy as many as possible.
            p = _run_plan(cfg, spec, inventory, seed=seed, soft=True)
            p["soft"] = True
    except ParccError as e:
        # A spec the planner refuses is a result of the study too: the
        # participant sees that no arrangement could be made.
        p = {"status": "error", "message": str(e), "scenes": []}
    return p


def _sides(c: Mapping[str, Any]) -> dict[str, Any]:
    def side(name: str) -> dict[str, Any]:
        return {"scene": c[name]["scene"], "status": c[name]["status"]}

    return {"left": side(c["left"]), "right": side(c["right"])}


def comparison(db: Database, cfg: StudioConfig, session: Session, runs: Runs | None = None) -> dict[str, Any]:
    """Study step 7: infer Φ_D, plan C_D from it and C_S from Φ_S; ``{"left", "right"}``.

    Idempotent: the first comparison of a session stands, and is what later
    calls return.  Its inference and its comparison are written in one
    transaction.  With ``runs``, its inference and planning are the
    session's one run at a time, as :func:`infer`'s are: a second request
    while it runs is a 409 ``running`` (a second tab, a double click), its
    progress is read and it is cancelled at ``/infer/progress`` and
    ``/infer/cancel`` (409 ``cancelled``, nothing stored).
    """
    sid = session.id
    existing = db.results(sid, "comparison")
    if existing:
        return _sides(existing[0]["data"])
    phase = _step_phase(cfg, "comparison", "demonstration")
    spec_answer = db.latest("answers", sid, "specification")
    if spec_answer is None:
        raise OutOfOrder("comparison: the participant's specification (answer 'specification') is missing")
    with runs.run(sid) if runs is not None else _no_watch():
        # The run that held the guard before this one may have written it.
        existing = db.results(sid, "comparison")
        if existing:
            return _sides(existing[0]["data"])
        try:
            record = _compare(db, cfg, session, phase, spec_answer)
        except Cancelled as e:
            raise Conflict(f"{e}: nothing was stored", code="cancelled") from None
    with _gone("comparison"):
        stored = db.add_comparison(sid, [("inference", record.pop("_inference")), ("comparison", record)])
    return _sides(stored)


def _compare(db: Database, cfg: StudioConfig, session: Session, phase: str,
             spec_answer: dict[str, Any]) -> dict[str, Any]:
    inference = _run_inference(db, cfg, session, phase)
    rows = db.demonstrations(session.id, phase)
    inventory = Scene.from_dict(_strip_positions(rows[-1]["scene"]), require_positions=False)
    seed = int(cfg.planning.get("seed", 0))
    plans = {}
    for name, text in (("C_D", inference["spec"]), ("C_S", spec_answer["value"]["text"])):
        checkpoint(f"planning {name}")
        plans[name] = _optimised_plan(cfg, parse_spec(text), inventory, seed)
    checkpoint()
    left = ("C_D", "C_S")[secrets.randbelow(2)] if cfg.study.randomise_sides else "C_D"
    return {
        "left": left,
        "right": "C_S" if left == "C_D" else "C_D",
        "phi_d": inference["spec"],
        "phi_s": spec_answer["value"]["canonical"],
        "specification_answer": spec_answer["id"],
        **{
            k: {"status": p["status"], "scene": (p["scenes"] or [None])[0], "soft": p.get("soft", False),
                "message": p.get("message")}
            for k, p in plans.items()
        },
        "_inference": inference,
    }


# ------------------------------------------------------------------------------
# The admin's export

CSV_COLUMNS = ("session", "mode", "group", "session_created", "record", "record_id", "name", "created", "data")

_NAME = {"demonstrations": "phase", "answers": "key", "events": "kind", "results": "kind"}
_VALUE = {"demonstrations": "scene", "answers": "value", "events": "data", "results": "data"}


def export_csv(data: Mapping[str, Any]) -> str:
    """:meth:`Database.export` in long format, one row per stored record; ``data`` is the record's JSON."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for s in data["sessions"]:
        head = (s["id"], s["mode"], s["group"] or "", s["created"])
        w.writerow((*head, "session", "", "", s["created"], json.dumps(s["meta"], ensure_ascii=False)))
        for table in ("demonstrations", "answers", "events", "results"):
            for r in s[table]:
                payload = json.dumps(r[_VALUE[table]], ensure_ascii=False)
                w.writerow((*head, table[:-1], r["id"], r[_NAME[table]], r["created"], payload))
    return buf.getvalue()
