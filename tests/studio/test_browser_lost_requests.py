"""A request that fails on its way (the network, a restart, a proxy's 502) loses nothing a person entered.

In Debian's chromium (Playwright): each failure is made by the page's own
network, for the one request it names, and the tests check what the server
stored afterwards.  Each of them failed before its fix: the study page forgot
its session on any failed request (the participant was sent back to the
consent page, and a recruitment id was then locked out), and the workbench's
Save stored a double click twice.
"""

from __future__ import annotations

import json
import uuid

from . import test_browser as _tb
from .conftest import ADMIN, http
from .test_browser import keyboard_all, shot
from .test_browser_issue17 import KEY, open_study, study_session

pytestmark = _tb.pytestmark
browser, live, page = _tb.browser, _tb.live, _tb.page


def fail_once(pg, pattern: str, method: str = "GET") -> list[str]:
    """Make the next ``method`` request to a URL matching ``pattern`` fail as a dropped network does; the
    URLs failed (one at most)."""
    failed: list[str] = []

    def handle(route):
        if route.request.method == method and not failed:
            failed.append(route.request.url)
            route.abort("connectionfailed")
        else:
            route.continue_()
    pg.route(pattern, handle)
    return failed


def sessions_of(live, participant: str) -> list[dict]:
    status, data = http("GET", f"{live.url}/api/admin/export", token=ADMIN)
    assert status == 200
    return [s for s in data["sessions"] if s["participant"] == participant]


def test_a_failed_request_keeps_the_session_and_the_step(page, live):
    sid, token = study_session(live, training=5, examples=True, demos=3)
    page.goto(live.url + "/study")
    page.evaluate("([k, v]) => localStorage.setItem(k, v)", [KEY, json.dumps({"id": sid, "token": token})])
    failed = fail_once(page, f"**/api/sessions/{sid}")
    page.reload()
    page.wait_for_selector("h1:has-text('cannot be reached')")
    assert failed and "Nothing you have done so far is lost" in page.inner_text("main")
    assert json.loads(page.evaluate("(k) => localStorage.getItem(k)", KEY))["id"] == sid
    shot(page, "12-server-unreachable")
    page.click("#retry")
    page.wait_for_selector("h1:has-text('Your arrangements: 4 of 8')")
    # and a reload resumes there too
    page.reload()
    page.wait_for_selector("h1:has-text('Your arrangements: 4 of 8')")
    assert page.errors == []


def test_a_withdrawn_session_is_forgotten(page, live):
    status, s = http("POST", f"{live.url}/api/sessions", {"mode": "study"})
    assert status == 201
    assert http("POST", f"{live.url}/api/sessions/{s['id']}/answers", {"key": "consent", "value": True},
                token=s["token"])[0] == 201
    open_study(page, live, s["id"], s["token"])
    page.wait_for_selector(".editor-svg g.obj")
    assert http("POST", f"{live.url}/api/withdraw", {"code": s["code"]})[0] == 200
    page.reload()          # the server no longer knows it (404): the page starts anew
    page.wait_for_selector("#consent-start")
    assert page.evaluate("(k) => localStorage.getItem(k)", KEY) is None


def test_consent_retried_after_a_failed_request_reuses_its_session(page, live):
    pid = f"P-{uuid.uuid4().hex[:8]}"
    page.goto(f"{live.url}/study?participant={pid}")
    failed = fail_once(page, "**/answers", method="POST")
    page.click("#consent-box")
    page.click("#consent-start")
    page.wait_for_selector("p.error:has-text('Something went wrong')")
    assert failed
    page.click("#consent-start")          # a second session for this id would be refused
    page.wait_for_selector(".editor-svg g.obj")
    mine = sessions_of(live, pid)
    assert len(mine) == 1 and [a["key"] for a in mine[0]["answers"]] == ["consent"]
    assert page.errors == []


def test_a_double_click_on_save_stores_one_demonstration(page, live):
    page.goto(live.url + "/workbench")
    page.wait_for_selector(".editor-svg g.obj")
    keyboard_all(page)
    sid = json.loads(page.evaluate("() => localStorage.getItem('parcc-workbench-session')"))["id"]
    page.dblclick("#save")
    page.wait_for_selector("#demo-count:has-text('1 demonstration stored')")
    page.wait_for_timeout(500)           # a second store, if any, would have landed by now
    status, demos = http("GET", f"{live.url}/api/sessions/{sid}/demonstrations", token=ADMIN)
    assert status == 200 and len(demos) == 1
    # the next arrangement is a new one
    keyboard_all(page)
    page.click("#save")
    page.wait_for_selector("#demo-count:has-text('2 demonstrations stored')")
    assert page.errors == []


def test_the_workbench_keeps_its_session_when_a_request_fails(page, live):
    page.goto(live.url + "/workbench")
    page.wait_for_selector(".editor-svg g.obj")
    keyboard_all(page)
    page.click("#save")
    page.wait_for_selector("#demo-count:has-text('1 demonstration stored')")
    saved = page.evaluate("() => localStorage.getItem('parcc-workbench-session')")
    sid = json.loads(saved)["id"]
    failed = fail_once(page, f"**/api/sessions/{sid}")
    page.reload()
    page.wait_for_selector("p.error:has-text('cannot be reached')")
    assert failed and page.evaluate("() => localStorage.getItem('parcc-workbench-session')") == saved
    page.reload()
    page.wait_for_selector("#demo-count:has-text('1 demonstration stored')")
    assert page.errors == []
