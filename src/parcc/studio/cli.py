"""``parcc serve``: run the studio on uvicorn."""

from __future__ import annotations

import argparse

from ..cliutil import add_command
from ..errors import MissingDependency, UsageError

try:  # the web stack is the [studio] extra: `parcc --help` lists serve without it
    import uvicorn

    from .app import create_app
except ModuleNotFoundError as e:
    _MISSING: str | None = e.name or "fastapi"
else:
    _MISSING = None


def _add(p: argparse.ArgumentParser) -> None:
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    p.add_argument("--db", default="parcc.db", help="SQLite file (created if missing; default parcc.db)")
    p.add_argument("--config", default=None, help="studio config JSON (environment and study flow); see docs/studio.md")
    p.add_argument("--log-level", default="warning", choices=("critical", "error", "warning", "info", "debug"))


def _run(args: argparse.Namespace) -> int:
    if _MISSING is not None:
        raise MissingDependency(_MISSING, "studio", "the studio")
    if not 0 < args.port < 65536:
        raise UsageError(f"--port: {args.port} is not a port number (1-65535)")
    app = create_app(args.db, config=args.config)
    print(f"parcc studio on http://{args.host}:{args.port}/ "
          f"(database {args.db}; the API's description at /openapi.json)", flush=True)
    uvicorn.run(app, host=args.host, port=args.port, log_level=args.log_level, server_header=False)
    return 0


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """``parcc serve``."""
    add_command(sub, "serve", "run the demonstration studio (web)", _add, _run)
