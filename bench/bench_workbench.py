"""Benchmark: how long the studio's workbench takes to answer "Infer the specification", in a real browser.

Starts ``parcc serve`` on 127.0.0.1 (a free port, a temporary database), opens
``/workbench`` in Debian's chromium driven by Playwright, uploads the studio's
eight example demonstrations (``static/default_examples.json``), and clicks
the button ``--runs`` times with the default method (bayes), each time from
the click until the learned specification is on the page (issue 14's target:
within 3 s per inference).  Each run's server-side inference time (the
progress poll's ``seconds``, as the page shows it) is not separated out: the
number is what the person waits.

    python bench/bench_workbench.py [--runs 5] [--chromium /usr/bin/chromium]

Prints what it measured.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from importlib import resources
from pathlib import Path

from parcc.studio.process import ServerProcess

ADMIN = "bench-admin-token-0123456789abcdef"


def measure(url: str, examples: Path, runs: int, chromium: str) -> tuple[list[float], str]:
    """(seconds from each click to the specification on the page, the last specification shown)."""
    from playwright.sync_api import sync_playwright

    times: list[float] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium)
        page = browser.new_page()
        page.goto(url + "/workbench")
        page.wait_for_selector(".editor-svg g.obj")
        page.set_input_files("#upload", str(examples))
        page.wait_for_selector("#demo-count:has-text('8 demonstrations stored')")
        if page.input_value("#method") != "bayes":
            raise SystemExit("the workbench's method is not bayes: the benchmark measures the default")
        spec = ""
        for _ in range(runs):
            page.evaluate("document.getElementById('infer-out').replaceChildren()")
            t = time.perf_counter()
            page.click("#infer")
            page.wait_for_selector("#spec-out", timeout=120_000)
            times.append(time.perf_counter() - t)
            spec = page.inner_text("#spec-out")
            page.wait_for_selector("#infer:not([disabled])")
        browser.close()
    return times, spec


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    args = ap.parse_args()
    if not Path(args.chromium).exists():
        print(f"no chromium at {args.chromium} (apt-get install chromium)", file=sys.stderr)
        return 2
    examples = resources.files("parcc.studio") / "static" / "default_examples.json"
    with tempfile.TemporaryDirectory() as tmp:
        srv = ServerProcess(Path(tmp) / "bench.db", ADMIN)
        startup = srv.start().startup_seconds
        try:
            with resources.as_file(examples) as path:
                times, spec = measure(srv.url, path, args.runs, args.chromium)
        finally:
            srv.stop()
    print(f"workbench, bayes (the default), the 8 example demonstrations, {args.runs} clicks "
          f"(server start-up {startup:.2f} s):")
    print(f"  click to specification: median {statistics.median(times):.2f} s, "
          f"min {min(times):.2f} s, max {max(times):.2f} s (target: 3 s)")
    print("  each: " + ", ".join(f"{t:.2f}" for t in times))
    print(f"  {len(spec.splitlines())} clauses shown")
    return 0


if __name__ == "__main__":
    sys.exit(main())
