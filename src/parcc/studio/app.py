"""The studio's web app: a thin FastAPI layer over :mod:`parcc`'s public API.

``create_app(db_path)`` builds the app; ``parcc serve`` runs it on uvicorn.
The endpoints under ``/api/sessions/{id}`` need the session's bearer token
(or the admin token); ``/api/admin/*`` needs the admin token and is disabled
when none is configured.  The OpenAPI description is at ``/docs``.
"""

from __future__ import annotations

import csv
import io
import json
import secrets
import time
from pathlib import Path
from typing import Any

from fastapi import Body, Depends, FastAPI, HTTPException, Query, Request
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles

from ..errors import ParccError, ParseError, SceneError
from ..limits import json_depth
from . import auth
from .config import StudioConfig, load_config
from .db import Database, Session
from .models import (
    AnswerIn,
    ComparisonOut,
    Created,
    Demonstration,
    DemonstrationIn,
    EventIn,
    InferIn,
    PlanIn,
    PlanOut,
    SessionCreate,
    SessionCreated,
    SessionInfo,
    ValidateIn,
    ValidateOut,
)

__all__ = ["create_app"]

STATIC = Path(__file__).parent / "static"

_CSP = (
    "default-src 'self'; img-src 'self' data:; style-src 'self'; script-src 'self'; "
    "object-src 'none'; base-uri 'none'; frame-ancestors 'none'; form-action 'self'"
)


# ------------------------------------------------------------------------------
# Middleware (plain ASGI, so that the body limit also covers chunked uploads)


class _BodyLimit:
    """413 for a request body over ``limit`` bytes, declared or streamed;
    422 for one nested deeper than ``depth`` levels."""

    def __init__(self, app, limit: int, depth: int = 32) -> None:
        self.app, self.limit, self.depth = app, limit, depth

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        too_big = JSONResponse(
            {"detail": f"request body too large: the studio accepts at most {self.limit} bytes (limits.max_body_bytes in the studio config)"},
            status_code=413,
        )
        for name, value in scope.get("headers", ()):
            if name == b"content-length":
                try:
                    if int(value) > self.limit:
                        return await too_big(scope, receive, send)
                except ValueError:
                    return await JSONResponse({"detail": "bad Content-Length"}, status_code=400)(scope, receive, send)
        # Read the whole body first (it is at most ``limit`` bytes), so that
        # an oversized chunked upload is refused before any handler runs.
        body = bytearray()
        while True:
            message = await receive()
            if message["type"] != "http.request":
                return  # the client went away
            body += message.get("body", b"")
            if len(body) > self.limit:
                return await too_big(scope, receive, send)
            if not message.get("more_body", False):
                break
        # Counted by a scan, not by parsing: a body of 100,000 '[' costs one
        # pass over at most ``limit`` bytes.
        deepest, _ = json_depth(bytes(body), stop=self.depth)
        if deepest > self.depth:
            return await JSONResponse(
                {"detail": f"request body nested more than {self.depth} levels deep: the studio accepts at most {self.depth} (limits.max_json_depth in the studio config)"},
                status_code=422,
            )(scope, receive, send)
        replayed = False

        async def replay():
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": bytes(body), "more_body": False}
            return await receive()

        await self.app(scope, replay, send)




class _SecurityHeaders:
    def __init__(self, app) -> None:
        self.app = app

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        docs = scope.get("path", "").startswith(("/docs", "/redoc"))

        async def with_headers(message):
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                headers += [
                    (b"x-content-type-options", b"nosniff"),
                    (b"x-frame-options", b"DENY"),
                    (b"referrer-policy", b"no-referrer"),
                    (b"cache-control", b"no-store"),
                ]
                if not docs:  # Swagger UI loads its scripts from a CDN
                    headers.append((b"content-security-policy", _CSP.encode()))
                message["headers"] = headers
            await send(message)

        await self.app(scope, receive, with_headers)


# ------------------------------------------------------------------------------
# Helpers


def _scene(data: Any, cfg: StudioConfig, *, require_positions: bool = True, what: str = "scene"):
    from ..scene import Scene

    objs = data.get("objects") if isinstance(data, dict) else None
    if isinstance(objs, list) and len(objs) > cfg.limits.max_objects:
        raise HTTPException(
            422,
            f"{what}: {len(objs)} objects; the studio accepts at most {cfg.limits.max_objects} per scene "
            f"(limits.max_objects in the studio config)",
        )
    try:
        return Scene.from_dict(data, require_positions=require_positions)
    except SceneError as e:
        raise HTTPException(422, f"{what}: {e}") from None


def _spec(text: Any, cfg: StudioConfig, what: str = "spec"):
    from ..logic.parser import parse_spec

    if not isinstance(text, str):
        raise HTTPException(422, f"{what}: must be text, got {type(text).__name__}")
    if len(text) > cfg.limits.max_text_chars:
        raise HTTPException(422, f"{what}: {len(text)} characters; at most {cfg.limits.max_text_chars} are accepted (limits.max_text_chars)")
    try:
        return parse_spec(text)
    except ParseError as e:
        raise HTTPException(422, f"{what}: {e}") from None


def _needs(module: str, name: str):
    import importlib

    try:
        mod = importlib.import_module(module)
        return getattr(mod, name)
    except (ImportError, AttributeError):
        raise HTTPException(503, f"{module}.{name} is not available in this installation") from None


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


# ------------------------------------------------------------------------------
# The app


def create_app(db_path: str | Path, admin_token: str | None = None, config: StudioConfig | dict | str | Path | None = None) -> FastAPI:
    """The studio app over the SQLite file ``db_path``.

    ``admin_token`` defaults to ``$PARCC_ADMIN_TOKEN``; pass ``""`` to disable
    the admin endpoints whatever the environment says.
    """
    cfg = config if isinstance(config, StudioConfig) else load_config(config)
    if admin_token is None:
        admin_token = auth.admin_token_from_env()
    admin_token = auth.check_admin_token(admin_token or None)
    db = Database(db_path)

    app = FastAPI(
        title="parcc studio",
        version=_version(),
        description=(
            "Demonstrations, study answers, inference and planning for PARCC specifications. "
            "Session endpoints need `Authorization: Bearer <token>` with the token from `POST /api/sessions` "
            "(or the admin token); `/api/admin/*` needs the admin token (`PARCC_ADMIN_TOKEN`)."
        ),
    )
    app.state.db = db
    app.state.config = cfg
    app.add_middleware(_BodyLimit, limit=cfg.limits.max_body_bytes, depth=cfg.limits.max_json_depth)
    # Added last, so outermost: the body limit's own 413 and 422 carry the headers too.
    app.add_middleware(_SecurityHeaders)

    @app.exception_handler(ParccError)
    async def _parcc_error(request: Request, exc: ParccError):
        return JSONResponse({"detail": str(exc)}, status_code=422)

    # -- access ------------------------------------------------------------------
    def session_of(id: str, request: Request) -> Session:
        token = auth.bearer(request)
        s = db.session(id)
        auth.authorise_session(token, s, admin_token)
        return s  # type: ignore[return-value]  # authorise_session refused None

    def admin(request: Request) -> None:
        if admin_token is None:
            raise HTTPException(403, "admin endpoints are disabled: start the server with PARCC_ADMIN_TOKEN set")
        auth.authorise_admin(auth.bearer(request), admin_token)

    # -- pages -------------------------------------------------------------------
    def page(name: str):
        return FileResponse(STATIC / name, media_type="text/html")

    @app.get("/", include_in_schema=False)
    def index():
        return page("index.html")

    @app.get("/study", include_in_schema=False)
    def study_page():
        return page("study.html")

    @app.get("/workbench", include_in_schema=False)
    def workbench_page():
        return page("workbench.html")

    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.get("/api/config", tags=["studio"], summary="The environment and the study flow")
    def get_config() -> dict[str, Any]:
        return cfg.public()

    # -- sessions ------------------------------------------------------------------
    def choose_group(counts: dict[str | None, int]) -> str:
        groups = cfg.study.groups
        rule = cfg.study.assignment
        if rule in groups:
            return rule
        if rule == "random":
            return groups[secrets.randbelow(len(groups))]
        if rule == "alternate":
            return groups[sum(counts.values()) % len(groups)]
        return min(groups, key=lambda g: (counts.get(g, 0), groups.index(g)))  # balanced

    @app.post("/api/sessions", status_code=201, response_model=SessionCreated, tags=["sessions"], summary="Start a session")
    def create_session(body: SessionCreate = Body(default_factory=SessionCreate)):
        token = auth.new_token()
        sid = auth.new_session_id()
        group = db.create_session(sid, auth.hash_token(token), body.mode, choose_group, body.meta)
        return {"id": sid, "token": token, "mode": body.mode, "group": group}

    @app.get("/api/sessions/{id}", response_model=SessionInfo, tags=["sessions"], summary="A session and its progress")
    def get_session(s: Session = Depends(session_of)):
        return {"id": s.id, "mode": s.mode, "group": s.group, "created": s.created, "progress": db.progress(s.id)}

    @app.post("/api/sessions/{id}/demonstrations", status_code=201, response_model=Created, tags=["sessions"], summary="Store a demonstration")
    def post_demonstration(body: DemonstrationIn, s: Session = Depends(session_of)):
        scene = _scene(body.scene, cfg)
        return {"id": db.add_demonstration(s.id, body.phase, scene.to_dict())}

    @app.get("/api/sessions/{id}/demonstrations", response_model=list[Demonstration], tags=["sessions"], summary="This session's demonstrations")
    def get_demonstrations(s: Session = Depends(session_of), phase: str | None = Query(default=None)):
        return db.demonstrations(s.id, phase)

    @app.post("/api/sessions/{id}/answers", status_code=201, response_model=Created, tags=["study"], summary="Store an answer of the study")
    def post_answer(body: AnswerIn, s: Session = Depends(session_of)):
        return {"id": db.add_answer(s.id, body.key, _answer_value(body.key, body.value, s))}

    @app.get("/api/sessions/{id}/answers", tags=["study"], summary="This session's answers")
    def get_answers(s: Session = Depends(session_of)):
        return db.answers(s.id)

    @app.post("/api/sessions/{id}/events", status_code=201, response_model=Created, tags=["study"], summary="Log an interface event")
    def post_event(body: EventIn, s: Session = Depends(session_of)):
        return {"id": db.add_event(s.id, body.kind, body.data)}

    @app.get("/api/sessions/{id}/export", tags=["sessions"], summary="Everything stored about this session")
    def export_session(s: Session = Depends(session_of)):
        sid = s.id
        return {
            "id": sid, "mode": s.mode, "group": s.group, "created": s.created,
            "demonstrations": db.demonstrations(sid), "answers": db.answers(sid), "events": db.events(sid), "results": db.results(sid),
        }

    def _answer_value(key: str, value: Any, s: Session) -> Any:
        lim = cfg.limits.max_text_chars
        if key == "consent":
            if value is not True:
                raise HTTPException(422, "consent: the value must be true (consent given)")
        elif key == "description":
            if not isinstance(value, str):
                raise HTTPException(422, "description: must be text")
            if len(value) > lim:
                raise HTTPException(422, f"description: {len(value)} characters; at most {lim} are accepted (limits.max_text_chars)")
        elif key == "specification":
            text = value.get("text") if isinstance(value, dict) else value
            spec = _spec(text, cfg, "specification")
            from ..logic.printer import to_text

            value = {"text": text, "canonical": to_text(spec), "mode": value.get("mode") if isinstance(value, dict) else None}
        elif key == "likert":
            if not isinstance(value, dict):
                raise HTTPException(422, "likert: must be an object {\"q1\": 1-5, \"q2\": 1-5, \"q3\": 1-5}")
            out: dict[str, Any] = {}
            for q in ("q1", "q2", "q3"):
                v = value.get(q)
                if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 5:
                    raise HTTPException(422, f"likert: field {q!r}: must be an integer from 1 to 5, got {v!r}")
                out[q] = v
            comp = db.results(s.id, "comparison")
            if comp:
                # Which side was C_D is recorded with the ratings, so the
                # ratings can be read without a join on timestamps.
                out["left"] = comp[0]["data"]["left"]
                out["comparison"] = comp[0]["id"]
            elif s.mode == "study":
                raise HTTPException(409, "likert: there is no comparison to rate yet (POST /api/sessions/{id}/comparison first)")
            value = out
        return value

    # -- validation ---------------------------------------------------------------
    @app.post("/api/validate", response_model=ValidateOut, tags=["specifications"], summary="Parse a specification and say it in English")
    def validate(body: ValidateIn):
        from ..logic.nl import describe_lines
        from ..logic.parser import parse_spec
        from ..logic.printer import to_text

        if len(body.spec) > cfg.limits.max_text_chars:
            raise HTTPException(422, f"spec: {len(body.spec)} characters; at most {cfg.limits.max_text_chars} are accepted (limits.max_text_chars)")
        try:
            spec = parse_spec(body.spec)
        except ParseError as e:
            return {"ok": False, "error": {"message": e.message, "line": e.line, "column": e.column, "text": str(e), "source_line": e.source_line}}
        warnings = []
        if body.classes is not None:
            known = set(body.classes)
            used = sorted({c for cl in spec.clauses for lit in cl.literals for c in (lit.related, lit.target)})
            warnings = [f"unknown class {c!r} (the classes are {', '.join(body.classes)})" for c in used if c not in known]
        return {"ok": True, "spec": to_text(spec), "english": describe_lines(spec), "clauses": len(spec.clauses), "warnings": warnings}

    # -- inference and planning ------------------------------------------------------
    def run_inference(s: Session, phase: str, opts: InferIn | None = None) -> dict[str, Any]:
        infer = _needs("parcc.infer", "infer")
        from ..logic.nl import describe_lines
        from ..scene import Scene

        rows = db.demonstrations(s.id, phase)
        if not rows:
            raise HTTPException(422, f"no demonstrations in phase {phase!r} in this session yet")
        demos = [Scene.from_dict(r["scene"]) for r in rows]
        kw = dict(cfg.inference)
        if opts is not None:
            for k in ("method", "template", "max_length", "negation", "seed"):
                if getattr(opts, k) is not None:
                    kw[k] = getattr(opts, k)
        want = opts.nonspec if opts is not None else "auto"
        if want == "auto":
            want = "training" if (s.group is not None and s.group != cfg.study.groups[0] and cfg.study.group_b_nonspec == "training") else "random"
        source = {"kind": "random", "count": int(kw.get("random", 100))}
        nonspec = None
        if want == "training":
            others = [g for g in cfg.study.groups if g != s.group] or cfg.study.groups
            found = db.other_training_scenes(s.id, others, _training_phase(cfg), cfg.study.nonspec_count)
            if found:
                nonspec = [Scene.from_dict(d) for d in found]
                source = {"kind": "training", "groups": others, "count": len(nonspec)}
            else:
                source["note"] = "no earlier training scenes: random non-specification scenes were used"
        cap = cfg.limits.max_candidates
        kw["budget"] = min(int(kw.get("budget", cap)), cap)
        started = time.perf_counter()
        try:
            result = infer(demos, nonspec=nonspec, **kw)
        except ParccError as e:
            msg = str(e)
            if "budget" in msg:
                msg += f" (the studio's budget is limits.max_candidates in the studio config: {kw['budget']:,})"
            raise HTTPException(422, msg) from None
        out = dict(result.to_dict())
        out["english"] = describe_lines(result.spec)
        out["nonspec_source"] = source
        out["demonstrations"] = [r["id"] for r in rows]
        out["phase"] = phase
        out["seconds"] = round(time.perf_counter() - started, 4)
        return out

    def run_plan(spec, inventory, *, count: int = 1, seed: int | None = None, soft: bool = False, time_limit: float | None = None) -> dict[str, Any]:
        plan = _needs("parcc.plan", "plan")
        lim = cfg.limits
        tl = min(float(time_limit or cfg.planning.get("time_limit", 10.0)), lim.max_time_limit)
        try:
            result = plan(spec, inventory, count=min(count, lim.max_plan_count), seed=cfg.planning.get("seed", 0) if seed is None else seed, time_limit=tl, soft=soft)
        except ParccError as e:
            raise HTTPException(422, str(e)) from None
        out = dict(result.to_dict()) if hasattr(result, "to_dict") else {}
        out["status"] = result.status
        out["scenes"] = [sc.to_dict() for sc in result.scenes]
        return out

    @app.post("/api/sessions/{id}/infer", tags=["inference"], summary="Infer a specification from this session's demonstrations")
    def post_infer(body: InferIn = Body(default_factory=InferIn), s: Session = Depends(session_of)):
        out = run_inference(s, body.phase, body)
        db.add_results(s.id, [("inference", out)])
        return out

    @app.post("/api/sessions/{id}/plan", response_model=PlanOut, tags=["planning"], summary="Plan arrangements that satisfy a specification")
    def post_plan(body: PlanIn, s: Session = Depends(session_of)):
        spec = _spec(body.spec, cfg)
        inventory = _scene(body.objects, cfg, require_positions=False, what="objects")
        if body.count > cfg.limits.max_plan_count:
            raise HTTPException(422, f"count: {body.count}; at most {cfg.limits.max_plan_count} arrangements per request (limits.max_plan_count)")
        out = run_plan(spec, inventory, count=body.count, seed=body.seed, soft=body.soft, time_limit=body.time_limit)
        db.add_results(s.id, [("plan", {"spec": body.spec, "status": out["status"], "scenes": out["scenes"]})])
        return out

    @app.post("/api/sessions/{id}/comparison", response_model=ComparisonOut, tags=["study"], summary="Infer Φ_D, plan C_D and C_S, show them side by side")
    def post_comparison(s: Session = Depends(session_of)):
        from ..scene import Scene

        sid = s.id
        existing = db.results(sid, "comparison")
        if existing:
            return _sides(existing[0]["data"])
        phase = next((st.phase for st in cfg.study.steps if st.kind == "comparison" and st.phase), "demonstration")
        spec_answer = db.latest("answers", sid, "specification")
        if spec_answer is None:
            raise HTTPException(409, "comparison: the participant's specification (answer 'specification') is missing")
        inference = run_inference(s, phase)
        rows = db.demonstrations(sid, phase)
        inventory = Scene.from_dict(_strip_positions(rows[-1]["scene"]), require_positions=False)
        from ..logic.parser import parse_spec

        phi_d = parse_spec(inference["spec"])
        phi_s = parse_spec(spec_answer["value"]["text"])
        seed = int(cfg.planning.get("seed", 0))
        plans = {}
        for name, phi in (("C_D", phi_d), ("C_S", phi_s)):
            try:
                p = run_plan(phi, inventory, seed=seed)
                if not p["scenes"]:
                    # The paper's C_D and C_S *optimise* satisfaction: when
                    # not every clause can hold, satisfy as many as possible.
                    p = run_plan(phi, inventory, seed=seed, soft=True)
                    p["soft"] = True
            except HTTPException as e:
                if e.status_code != 422:
                    raise
                # A spec the planner refuses is a result of the study too:
                # the participant sees that no arrangement could be made.
                p = {"status": "error", "message": e.detail, "scenes": []}
            plans[name] = p
        left = ("C_D", "C_S")[secrets.randbelow(2)] if cfg.study.randomise_sides else "C_D"
        comparison = {
            "left": left,
            "right": "C_S" if left == "C_D" else "C_D",
            "phi_d": inference["spec"],
            "phi_s": spec_answer["value"]["canonical"],
            "specification_answer": spec_answer["id"],
            **{
                k: {"status": plans[k]["status"], "scene": (plans[k]["scenes"] or [None])[0], "soft": plans[k].get("soft", False), "message": plans[k].get("message")}
                for k in ("C_D", "C_S")
            },
        }
        data = db.add_comparison(sid, [("inference", inference), ("comparison", comparison)])
        return _sides(data)

    def _sides(c: dict[str, Any]) -> dict[str, Any]:
        def side(name):
            return {"scene": c[name]["scene"], "status": c[name]["status"]}

        return {"left": side(c["left"]), "right": side(c["right"])}

    # -- admin ---------------------------------------------------------------------------
    @app.get("/api/admin/export", tags=["admin"], summary="All data (JSON, or ?format=csv)")
    def export(_: None = Depends(admin), format: str = Query(default="json", pattern="^(json|csv)$")):
        data = db.export()
        if format == "json":
            return data
        return Response(_csv(data), media_type="text/csv; charset=utf-8", headers={"Content-Disposition": 'attachment; filename="parcc-studio.csv"'})

    return app


def _training_phase(cfg: StudioConfig) -> str:
    return next((st.phase for st in cfg.study.steps if st.kind == "training" and st.phase), "training")


CSV_COLUMNS = ("session", "mode", "group", "session_created", "record", "record_id", "name", "created", "data")


def _csv(data: dict[str, Any]) -> str:
    """One row per stored record (long format); ``data`` is the record's JSON."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    names = {"demonstrations": "phase", "answers": "key", "events": "kind", "results": "kind"}
    values = {"demonstrations": "scene", "answers": "value", "events": "data", "results": "data"}
    for s in data["sessions"]:
        w.writerow((s["id"], s["mode"], s["group"] or "", s["created"], "session", "", "", s["created"], json.dumps(s["meta"], ensure_ascii=False)))
        for table in ("demonstrations", "answers", "events", "results"):
            for r in s[table]:
                w.writerow((s["id"], s["mode"], s["group"] or "", s["created"], table[:-1], r["id"], r[names[table]], r["created"],
                            json.dumps(r[values[table]], ensure_ascii=False)))
    return buf.getvalue()


def _version() -> str:
    from .. import __version__

    return __version__
