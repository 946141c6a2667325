"""``parcc serve`` in a child process on loopback: for the studio's tests and load benchmark.

A child process (rather than a thread) so that it can be killed with SIGKILL,
as a crash would, and restarted on the same database file.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

__all__ = ["free_port", "ServerProcess"]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class ServerProcess:
    """``parcc serve --db DB`` on a free loopback port, with ``PARCC_ADMIN_TOKEN`` set."""

    def __init__(self, db: Path, admin_token: str, config: Path | None = None) -> None:
        self.db, self.config, self.admin_token = db, config, admin_token
        self.port = free_port()
        self.proc: subprocess.Popen | None = None
        self.startup_seconds = 0.0

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def start(self, timeout: float = 30) -> ServerProcess:
        """Start, and wait until it answers (``startup_seconds`` records how long that took)."""
        cmd = [sys.executable, "-m", "parcc", "serve", "--port", str(self.port), "--db", str(self.db)]
        if self.config:
            cmd += ["--config", str(self.config)]
        env = dict(os.environ, PARCC_ADMIN_TOKEN=self.admin_token)
        t0 = time.perf_counter()
        self.proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        while time.perf_counter() - t0 < timeout:
            if self.proc.poll() is not None:
                raise RuntimeError(f"server exited: {self.proc.stderr.read().decode() if self.proc.stderr else ''}")
            try:
                with urllib.request.urlopen(self.url + "/api/config", timeout=1) as r:
                    if r.status == 200:
                        self.startup_seconds = time.perf_counter() - t0
                        return self
            except OSError:
                time.sleep(0.05)
        raise RuntimeError(f"server did not start in {timeout:g} s")

    def kill(self) -> None:
        """SIGKILL: no shutdown handlers run, as in a crash."""
        if self.proc and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)
        if self.proc and self.proc.stderr and not self.proc.stderr.closed:
            self.proc.stderr.close()

    def stop(self) -> None:
        if self.proc and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(10)
        if self.proc and self.proc.stderr and not self.proc.stderr.closed:
            self.proc.stderr.close()
