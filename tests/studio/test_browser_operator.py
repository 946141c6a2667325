"""What a study operator needs (issue #17), in Debian's chromium: the consent
page, recruitment ids, progress, withdrawal, the comparison page, accessibility
and the completion code.  A short study (1 practice, 2 demonstrations) keeps it fast."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import parcc.studio

from . import test_browser as _tb
from .conftest import ADMIN, Server, http
from .test_browser import POSITIONS_JS, TARGETS_JS, browser, keyboard_all, shot  # noqa: F401  (fixtures)

# test_browser's skip without chromium
pytestmark = _tb.pytestmark

CONSENT = ("You are invited to a study about **arranging objects**.\n\n"
           "Read [the information sheet](https://example.org/sheet) first. <script>window.__pwned = 1</script>\n\n"
           "- you may stop at any time\n- your answers are anonymous")
CONFIG = {
    "study": {
        "steps": [{"kind": "consent"}, {"kind": "training", "phase": "training", "count": 1},
                  {"kind": "examples", "scenes": "default_examples.json"},
                  {"kind": "demonstrations", "phase": "demonstration", "count": 2}, {"kind": "description"},
                  {"kind": "specification"}, {"kind": "comparison", "phase": "demonstration"}, {"kind": "likert"},
                  {"kind": "thanks"}],
        "consent_text": CONSENT,
        "recruitment": {"id_parameter": "PROLIFIC_PID", "completion_code": "CX42QZ",
                        "completion_url": "https://example.org/complete?cc=CX42QZ"},
    },
}


@pytest.fixture(scope="module")
def ops(tmp_path_factory):
    d = tmp_path_factory.mktemp("ops")
    (d / "config.json").write_text(json.dumps(CONFIG))
    s = Server(d / "ops.db", d / "config.json").start()
    yield s
    s.stop()


@pytest.fixture
def pg(browser):  # noqa: F811
    ctx = browser.new_context(viewport={"width": 1280, "height": 1000})
    p = ctx.new_page()
    p.errors = []
    p.on("pageerror", lambda e: p.errors.append(str(e)))
    yield p
    ctx.close()


def _sessions(ops) -> list[dict]:
    status, data = http("GET", ops.url + "/api/admin/export", token=ADMIN)
    assert status == 200
    return data["sessions"]


def _progress(pg) -> str:
    return pg.text_content("#progress")


def _start(pg, ops, pid: str) -> str:
    pg.goto(f"{ops.url}/study?PROLIFIC_PID={pid}")
    pg.click("#consent-box")
    pg.click("#consent-start")
    pg.wait_for_selector(".editor-svg g.obj")
    return pg.evaluate("JSON.parse(localStorage.getItem('parcc-study-session')).id")


def test_consent_page_markdown_and_decline(pg, ops):
    before = len(_sessions(ops))
    pg.goto(ops.url + "/study?PROLIFIC_PID=decliner")
    pg.wait_for_selector(".consent-text")
    assert pg.locator(".consent-text > p").count() == 2
    assert pg.text_content(".consent-text strong") == "arranging objects"
    link = pg.locator(".consent-text a")
    assert link.get_attribute("href") == "https://example.org/sheet"
    assert link.get_attribute("rel") == "noopener noreferrer"
    assert pg.locator(".consent-text li").count() == 2
    assert "<script>window.__pwned = 1</script>" in pg.text_content(".consent-text")  # shown, not run
    assert pg.evaluate("window.__pwned") is None
    assert re.fullmatch(r"Step 1 of 8 · about \d+ minutes in all", _progress(pg))
    shot(pg, "ops-01-consent")
    pg.click("#consent-decline")
    pg.wait_for_selector("h1:has-text('You have declined')")
    assert "Nothing about you was stored" in pg.text_content("main")
    assert len(_sessions(ops)) == before  # no session, no record
    assert pg.errors == []


def test_a_whole_study_as_an_operator_sees_it(pg, ops):
    from parcc.logic.nl import describe_place
    from parcc.scene import Scene
    from parcc.studio.config import load_config

    pg.route("https://example.org/**", lambda route: route.fulfill(body="<h1>back at the platform</h1>",
                                                                   content_type="text/html"))
    sid = _start(pg, ops, "pid-777")
    (mine,) = [s for s in _sessions(ops) if s["id"] == sid]
    assert mine["participant"] == "pid-777"
    code = pg.text_content("footer .participant-code")
    assert re.fullmatch(r"[A-Z0-9]{4}-[A-Z0-9]{4}-[A-Z0-9]{4}", code)
    assert re.fullmatch(r"Step 2 of 8 · about \d+ minutes left", _progress(pg))

    # Accessibility in the editor: a refused drop says so on the screen, the
    # tab order survives a drag, and each label says where the object is.
    ids = pg.eval_on_selector_all(".editor-svg g.obj", "els => els.map(e => e.dataset.id)")
    pg.focus(f'.editor-svg g.obj[data-id="{ids[0]}"]')
    pg.keyboard.press("Enter")  # onto the first free place
    first = next(p for p in pg.evaluate(POSITIONS_JS) if p["id"] == ids[0])
    assert ", on the table, outside the box" in first["label"]
    t = next(t for t in pg.evaluate(TARGETS_JS) if t["id"] == ids[1])
    to = pg.evaluate("""([x, y]) => {
      const svg = document.querySelector('.editor-svg'), g = svg.querySelector('g');
      const p = svg.createSVGPoint(); p.x = x; p.y = y; const q = p.matrixTransform(g.getScreenCTM());
      return { x: q.x, y: q.y }; }""",
                     [first["x"] + 0.5, first["y"] + 0.5])
    assert pg.text_content(".editor-message") == ""
    pg.mouse.move(t["fx"], t["fy"])
    pg.mouse.down()
    pg.mouse.move(to["x"], to["y"], steps=4)
    pg.mouse.up()
    assert "That place is taken" in pg.text_content(".editor-message")
    assert pg.is_visible(".editor-message")
    shot(pg, "ops-02-refused-drop")
    assert pg.eval_on_selector_all(".editor-svg g.obj", "els => els.map(e => e.dataset.id)") == ids
    pg.focus(f'.editor-svg g.obj[data-id="{ids[0]}"]')
    pg.keyboard.press("Tab")
    assert pg.evaluate("document.activeElement.dataset.id") == ids[1]
    keyboard_all(pg)
    labels = {p["id"]: p["label"] for p in pg.evaluate(POSITIONS_JS)}
    assert pg.text_content(".editor-message") == ""  # a successful move clears the message
    pg.click("#done")
    pg.wait_for_selector("#examples svg.scene")
    assert re.fullmatch(r"Step 3 of 8 · about \d+ minutes left", _progress(pg))
    status, demos = http("GET", f"{ops.url}/api/sessions/{sid}/demonstrations", token=ADMIN)
    stored = Scene.from_dict(demos[0]["scene"])
    env = load_config(CONFIG).environment
    counts: dict[str, int] = {}
    names = {}
    for o in stored.objects:
        if o.fixed:
            names[o.id] = env.fixed_labels[o.cls]
        else:
            counts[o.cls] = counts.get(o.cls, 0) + 1
            names[o.id] = f"{env.classes[o.cls].label} {int(o.id[len(o.cls):]) + 1}"
    assert any("in the box" in lab for lab in labels.values()) or any("touching" in lab for lab in labels.values())
    for i, o in enumerate(stored.objects):
        if o.fixed:
            continue
        where = describe_place(stored, i, names, env.enclosure)
        assert labels[o.id] == f"{names[o.id]}, on the table, {where}. " \
            "Arrow keys move it; Escape puts it back beside the table.", (o.id, where)

    pg.click("#examples-next")
    minutes = []
    for i in range(2):
        pg.wait_for_selector(f"h1:has-text('Your arrangements: {i + 1} of 2')")
        assert _progress(pg).startswith("Step 4 of 8")
        minutes.append(pg.text_content("#progress .time"))
        keyboard_all(pg)
        pg.click("#done")
    assert minutes == [" · about 19 minutes left", " · about 18 minutes left"]  # counts down per demonstration
    pg.wait_for_selector("#description")
    assert _progress(pg).startswith("Step 5 of 8") and pg.is_visible("footer #withdraw")
    pg.fill("#description", "reds along the top")
    pg.click("#description-next")
    pg.wait_for_selector("text=Type the text")
    assert _progress(pg).startswith("Step 6 of 8")
    pg.click("text=Type the text")
    pg.fill(".spec-text", "DR_N(R, WallS)")
    pg.wait_for_selector(".spec-feedback .english")
    pg.click("#spec-next")

    # The comparison: my demonstrations beside the two larger arrangements.
    pg.wait_for_selector("#likert", timeout=60_000)
    assert _progress(pg).startswith("Step 8 of 8")
    assert pg.locator("#own-demos svg.scene").count() == 2
    widths = pg.eval_on_selector_all(".pair svg.scene", "els => els.map(e => e.getBoundingClientRect().width)")
    assert len(widths) == 2 and min(widths) >= 400
    shot(pg, "ops-03-comparison")
    for q, low, high in (("q1", "Strongly disagree", "Strongly agree"), ("q3", "Strongly left", "Strongly right")):
        group = pg.locator("fieldset.likert").nth(int(q[1]) - 1)
        assert group.get_by_role("radio", name=f"1 {low}").get_attribute("id") == f"{q}-1"
        assert group.get_by_role("radio", name=f"5 {high}").get_attribute("id") == f"{q}-5"
    pg.locator("fieldset.likert").nth(0).get_by_role("radio", name="5 Strongly agree").check()
    pg.locator("fieldset.likert").nth(1).get_by_role("radio", name="1 Strongly disagree").check()
    pg.locator("fieldset.likert").nth(2).get_by_role("radio", name="3").check()
    pg.click("#likert-next")

    # The end: the completion code, the participant code for later, the redirect.
    pg.wait_for_selector("#completion-code")
    assert pg.text_content("#completion-code") == "CX42QZ"
    assert _progress(pg) == "All 8 steps done"  # the closing page says where the participant is too
    assert code in pg.text_content(".withdraw-later")
    assert pg.get_attribute("#completion-link", "href") == "https://example.org/complete?cc=CX42QZ"
    shot(pg, "ops-04-thanks")
    pg.wait_for_url("https://example.org/complete?cc=CX42QZ", timeout=15_000)
    (mine,) = [s for s in _sessions(ops) if s["id"] == sid]
    assert mine["completed"] and mine["step"]["kind"] == "thanks"
    answers = {a["key"]: a["value"] for a in mine["answers"]}
    assert {k: answers["likert"][k] for k in ("q1", "q2", "q3")} == {"q1": 5, "q2": 1, "q3": 3}
    assert pg.errors == []


def _at_thanks(ops, pid: str) -> tuple[str, str, str]:
    """A session of the short study made through the API up to its closing page; (id, token, code).  Its
    scenes are the default examples, whose classes every other session's have (a group-B session infers with
    the other sessions' training scenes as its non-specification scenes, which must hold no other class)."""
    examples = json.loads((Path(parcc.studio.__file__).parent / "static" / "default_examples.json").read_text())
    one = examples["scenes"][0]
    status, s = http("POST", ops.url + "/api/sessions", {"mode": "study", "participant": pid})
    assert status == 201, s

    def post(path, body=None):
        st, d = http("POST", f"{ops.url}/api/sessions/{s['id']}{path}", body, token=s["token"])
        assert st in (200, 201), d

    post("/answers", {"key": "consent", "value": True})
    post("/demonstrations", {"phase": "training", "scene": one})
    post("/answers", {"key": "examples", "value": {"seen": True}})
    for _ in range(2):
        post("/demonstrations", {"phase": "demonstration", "scene": one})
    post("/answers", {"key": "description", "value": "reds on top"})
    post("/answers", {"key": "specification", "value": {"text": "DR_N(R, WallS)"}})
    post("/comparison")
    post("/answers", {"key": "likert", "value": {"q1": 4, "q2": 2, "q3": 1}})
    return s["id"], s["token"], s["code"]


def test_a_reload_of_the_closing_page_shows_the_completion_code_again(pg, ops):
    """Reloaded before the redirect (or come back to with Back), the closing page keeps the completion code
    a participant must still copy; it had shown the consent page, and the same recruitment id was then
    refused.  A new tab, as the next person at a shared computer opens, starts anew."""
    sid, token, code = _at_thanks(ops, "pid-reload")
    pg.route("https://example.org/**", lambda route: route.fulfill(body="the recruitment site"))
    pg.goto(f"{ops.url}/study?PROLIFIC_PID=pid-reload")
    pg.evaluate("([k, v]) => localStorage.setItem(k, v)",
                ["parcc-study-session", json.dumps({"id": sid, "token": token, "code": code})])
    pg.reload()
    pg.wait_for_selector("#completion-code")
    pg.reload()   # before the redirect
    pg.wait_for_selector("#finished-again")
    assert pg.text_content("#completion-code") == "CX42QZ"
    assert code in pg.text_content(".withdraw-later")
    assert _progress(pg) == "All 8 steps done"
    assert pg.get_attribute("#completion-link", "href") == "https://example.org/complete?cc=CX42QZ"
    assert pg.evaluate("localStorage.getItem('parcc-study-session')") is None
    (mine,) = [x for x in _sessions(ops) if x["id"] == sid]
    assert mine["completed"]
    shot(pg, "ops-06-thanks-again")

    other = pg.context.new_page()      # a new tab of the same browser: not this tab's closing page
    other.goto(f"{ops.url}/study?PROLIFIC_PID=someone-else")
    other.wait_for_selector("#consent-start")
    other.close()
    pg.goto(f"{ops.url}/study?PROLIFIC_PID=someone-else")   # another participant's link in this tab
    pg.wait_for_selector("#consent-start")
    pg.goto(f"{ops.url}/study?PROLIFIC_PID=pid-reload")
    pg.wait_for_selector("#finished-again")
    pg.click("#new-participant")       # the next person, in this tab
    pg.wait_for_selector("#consent-start")
    pg.reload()
    pg.wait_for_selector("#consent-start")
    assert pg.errors == []


def test_the_same_participant_id_cannot_start_again(pg, ops):
    _start(pg, ops, "pid-twice")
    pg.context.clear_cookies()
    pg.evaluate("localStorage.clear()")  # another browser, as it were
    pg.goto(f"{ops.url}/study?PROLIFIC_PID=pid-twice")
    pg.click("#consent-box")
    pg.click("#consent-start")
    pg.wait_for_selector("#duplicate")
    assert pg.text_content("h1") == "You have already started this study"
    assert "contact the researcher" in pg.text_content("#app") and pg.locator("p.error").count() == 0
    assert pg.locator("#consent-start").count() == 0  # nothing to press again
    shot(pg, "ops-05-second-session")
    assert [s["participant"] for s in _sessions(ops)].count("pid-twice") == 1


def test_withdraw_during_the_study_and_later(pg, ops):
    sid = _start(pg, ops, "pid-withdraw")
    # "No" keeps the page as it was, objects placed so far included.
    ids = pg.eval_on_selector_all(".editor-svg g.obj", "els => els.map(e => e.dataset.id)")
    pg.focus(f'.editor-svg g.obj[data-id="{ids[0]}"]')
    pg.keyboard.press("Enter")
    pg.click("#withdraw")
    pg.click("#withdraw-no")
    assert next(p for p in pg.evaluate(POSITIONS_JS) if p["id"] == ids[0])["on"]
    pg.click("#withdraw")
    pg.click("#withdraw-yes")
    pg.wait_for_selector("#withdrawn")
    assert "records were deleted" in pg.text_content("#withdrawn")
    assert pg.evaluate("localStorage.getItem('parcc-study-session')") is None
    assert sid not in [s["id"] for s in _sessions(ops)]

    # Later, on the withdrawal page, with the code that was shown.
    sid2 = _start(pg, ops, "pid-later")
    code = pg.text_content("footer .participant-code")
    pg.goto(ops.url + "/study/withdraw")
    pg.fill("#withdraw-code", "nope-nope")
    pg.click("#withdraw-submit")
    pg.wait_for_selector("p.error:has-text('no session has this participant code')")
    pg.fill("#withdraw-code", code.lower())
    pg.click("#withdraw-submit")
    pg.wait_for_selector("#withdrawn")
    assert sid2 not in [s["id"] for s in _sessions(ops)]
    status, data = http("GET", ops.url + "/api/admin/export", token=ADMIN)
    assert {w["session"] for w in data["withdrawals"]} >= {sid, sid2}
    assert pg.errors == []
