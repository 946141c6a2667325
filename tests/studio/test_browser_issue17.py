"""Issue 17's bugs in Debian's chromium (Playwright): each test failed before its fix."""

from __future__ import annotations

import json
import time

from . import test_browser as _tb
from .conftest import ADMIN, http, scene
from .test_browser import keyboard_all, shot

# test_browser's chromium, server and page fixtures (and its skip without chromium).
pytestmark = _tb.pytestmark
browser, live, page = _tb.browser, _tb.live, _tb.page

KEY = "parcc-study-session"


def study_session(live, *, training=0, examples=False, demos=0, description=None):
    """A study session made through the API up to a step; (id, token)."""
    status, s = http("POST", f"{live.url}/api/sessions", {"mode": "study"})
    assert status == 201
    sid, token = s["id"], s["token"]

    def post(path, body):
        st, d = http("POST", f"{live.url}/api/sessions/{sid}{path}", body, token=token)
        assert st == 201, d

    post("/answers", {"key": "consent", "value": True})
    for _ in range(training):
        post("/demonstrations", {"phase": "training", "scene": scene()})
    if examples:
        post("/answers", {"key": "examples", "value": {"seen": True}})
    for _ in range(demos):
        post("/demonstrations", {"phase": "demonstration", "scene": scene()})
    if description is not None:
        post("/answers", {"key": "description", "value": description})
    return sid, token


def open_study(pg, live, sid, token):
    pg.goto(live.url + "/study")
    pg.evaluate("([k, v]) => localStorage.setItem(k, v)", [KEY, json.dumps({"id": sid, "token": token})])
    pg.reload()


def answers(live, sid):
    return http("GET", f"{live.url}/api/sessions/{sid}/answers", token=ADMIN)[1]


def at_specification(pg, live):
    sid, token = study_session(live, training=5, examples=True, demos=8, description="reds on top")
    open_study(pg, live, sid, token)
    pg.wait_for_selector("text=Add a rule")
    return sid


# -- bug 1: nothing typed is lost -------------------------------------------------------


def test_typed_rules_survive_a_visit_to_the_menus(page, live):
    at_specification(page, live)
    typed = "DR_N(R, WallS)\nEC_N(G, WallS) | EC_N(G, G)"
    page.click("text=Type the text")
    page.fill(".spec-text", typed)
    page.wait_for_selector(".spec-feedback .english >> nth=1")
    page.click("text=Build with menus")
    # Valid text is loaded into the menus ...
    page.wait_for_selector("select[aria-label='rule 2 part 2: other class']")
    assert page.input_value("select[aria-label='rule 1 part 1: class']") == "R"
    page.click("text=Type the text")
    # ... and coming back leaves the typed text as it was.
    assert page.input_value(".spec-text") == typed
    # Menus changed after typing: the text is kept, and replacing it is asked for.
    page.click("text=Build with menus")
    page.wait_for_selector("select[aria-label='rule 2 part 2: other class']")
    page.select_option("select[aria-label='rule 1 part 1: relation']", "EC")
    page.click("text=Type the text")
    assert page.input_value(".spec-text") == typed
    page.wait_for_selector(".spec-notice .replace-text")
    shot(page, "17-1-typed-text-kept")
    page.click(".spec-notice .replace-text")
    assert page.input_value(".spec-text").startswith("EC_N(R, WallS)")
    # Text with an error cannot go into the menus, and stays.
    page.fill(".spec-text", "DR_N(R,")
    page.wait_for_selector(".spec-feedback .error")
    page.click("text=Build with menus")
    page.wait_for_selector(".spec-notice:has-text('Your text is kept')")
    page.click("text=Type the text")
    assert page.input_value(".spec-text") == "DR_N(R,"
    assert page.errors == []


def _stored_spec(live, sid):
    deadline = time.monotonic() + 20
    while not any(a["key"] == "specification" for a in answers(live, sid)):
        assert time.monotonic() < deadline, "the specification was not stored"
        time.sleep(0.1)
    return next(a["value"] for a in answers(live, sid) if a["key"] == "specification")


def test_typed_text_is_what_is_submitted_from_unchanged_menus(page, live):
    """Typed text shown in the menus and submitted from there is stored as typed (its comment too)."""
    sid = at_specification(page, live)
    typed = "# reds hang from the top\nDR_N(R, WallS)"
    page.click("text=Type the text")
    page.fill(".spec-text", typed)
    page.wait_for_selector(".spec-feedback .english")
    page.click("text=Build with menus")
    page.wait_for_selector("select[aria-label='rule 1 part 1: class']")
    page.click("#spec-next")
    spec = _stored_spec(live, sid)
    assert spec["text"] == typed and spec["canonical"] == "DR_N(R, WallS)" and "typed" not in spec
    assert page.errors == []


def test_typed_text_is_kept_with_an_answer_made_with_changed_menus(page, live):
    """Menus changed after typing and submitted: the menus' rules are the answer, the typed text is kept."""
    sid = at_specification(page, live)
    typed = "DR_N(R, WallS)  # mine"
    page.click("text=Type the text")
    page.fill(".spec-text", typed)
    page.wait_for_selector(".spec-feedback .english")
    page.click("text=Build with menus")
    page.wait_for_selector("select[aria-label='rule 1 part 1: class']")
    page.select_option("select[aria-label='rule 1 part 1: class']", "G")
    page.wait_for_selector(".spec-feedback .english:has-text('Every G')")
    page.click("#spec-next")
    spec = _stored_spec(live, sid)
    assert spec["text"] == "DR_N(G, WallS)" and spec["mode"] == "builder" and spec["typed"] == typed
    assert page.errors == []


# -- bugs 3 and 4: an empty specification, an unknown class ------------------------------


def test_an_empty_specification_is_submitted_only_once_confirmed(page, live):
    sid = at_specification(page, live)
    # The server decides: the unconfirmed answer is refused (422 "unconfirmed"), then the page asks.
    statuses: list[tuple[int, object]] = []
    page.on("response", lambda r: statuses.append((r.status, r.request.post_data_json["value"]["confirmed"]))
            if r.url.endswith("/answers") and r.request.method == "POST" else None)
    page.click("#spec-next")
    page.wait_for_selector("#spec-confirm:has-text('no rules')", timeout=5000)
    assert statuses == [(422, False)]
    assert not any(a["key"] == "specification" for a in answers(live, sid))
    shot(page, "17-3-empty-spec-confirm")
    page.click("#spec-confirm-yes")
    deadline = time.monotonic() + 20
    while not any(a["key"] == "specification" for a in answers(live, sid)):
        assert time.monotonic() < deadline, "the confirmed specification was not stored"
        time.sleep(0.1)
    spec = next(a["value"] for a in answers(live, sid) if a["key"] == "specification")
    assert spec["clauses"] == 0 and spec["confirmed"] is True
    page.wait_for_function("() => document.body.dataset.step !== 'specification'")
    assert statuses == [(422, False), (201, True)]
    assert page.errors == []


def test_an_unknown_class_blocks_until_fixed(page, live):
    sid = at_specification(page, live)
    page.click("text=Type the text")
    page.fill(".spec-text", "DR_N(Apple, WallS)")
    page.wait_for_selector(".spec-feedback .english")
    page.click("#spec-next")
    page.wait_for_selector("#spec-confirm:has-text('There is no class Apple here')", timeout=5000)
    assert "The classes are R, G, B, WallS, WallN, WallW, WallE" in page.text_content("#spec-confirm")
    assert not any(a["key"] == "specification" for a in answers(live, sid))
    # Fixing the rule withdraws the question; Continue then submits it.
    page.fill(".spec-text", "DR_N(R, WallS)")
    page.wait_for_selector("#spec-confirm:empty", state="attached")
    page.wait_for_selector(".spec-feedback .english:has-text('Every R lies north of every WallS')")
    page.click("#spec-next")
    deadline = time.monotonic() + 20
    while not any(a["key"] == "specification" for a in answers(live, sid)):
        assert time.monotonic() < deadline, "the fixed specification was not stored"
        time.sleep(0.1)
    spec = next(a["value"] for a in answers(live, sid) if a["key"] == "specification")
    assert spec["canonical"] == "DR_N(R, WallS)" and spec["unknown_classes"] == [] and spec["confirmed"] is False
    assert page.errors == []


# -- bug 5: a hint, once ------------------------------------------------------------------


def test_an_empty_description_gets_one_hint_not_an_error(page, live):
    sid, token = study_session(live, training=5, examples=True, demos=8)
    open_study(page, live, sid, token)
    page.wait_for_selector("#description")
    page.click("#description-next")
    page.click("#description-next")
    page.wait_for_selector("#message .hint")
    assert page.locator("#message p").count() == 1
    assert page.text_content("#message") == "Please write a description first."
    assert page.locator(".error").count() == 0 and "Something went wrong" not in page.text_content("#app")
    assert not any(a["key"] == "description" for a in answers(live, sid))
    assert page.errors == []


# -- bug 2: two tabs at "8 of 8" ------------------------------------------------------------


def test_two_tabs_at_the_last_demonstration_store_it_once(browser, live):
    sid, token = study_session(live, training=5, examples=True, demos=7)
    ctx = browser.new_context(viewport={"width": 1280, "height": 1000})
    try:
        tabs = [ctx.new_page(), ctx.new_page()]
        for tab in tabs:
            open_study(tab, live, sid, token)
            tab.wait_for_selector("h1:has-text('Your arrangements: 8 of 8')")
            keyboard_all(tab)
        for tab in tabs:
            tab.click("#done")
        for tab in tabs:  # both move on to the next step: the second one by the server's 409
            tab.wait_for_selector("#description", timeout=15_000)
        status, demos = http("GET", f"{live.url}/api/sessions/{sid}/demonstrations?phase=demonstration", token=ADMIN)
        assert status == 200 and len(demos) == 8
    finally:
        ctx.close()


# -- bug 8: no blank /docs page -----------------------------------------------------------------


def test_no_blank_api_page_offline(page, live):
    page.goto(live.url + "/")
    assert page.locator("a[href='/docs']").count() == 0
    page.click("a[href='/openapi.json']")
    assert json.loads(page.text_content("body"))["openapi"].startswith("3.1")
    assert page.goto(live.url + "/docs").status == 404


# -- bugs 6, 7 and 9: the workbench -------------------------------------------------------------


def workbench_with_examples(pg, live, tmp_path, times=1):
    from .test_infer_plan import EXAMPLES

    pg.goto(live.url + "/workbench")
    pg.wait_for_selector(".editor-svg g.obj")
    f = tmp_path / "scenes.json"
    f.write_text(json.dumps({"scenes": EXAMPLES * times}))
    pg.set_input_files("#upload", str(f))
    pg.wait_for_selector(f"#demo-count:has-text('{len(EXAMPLES) * times} demonstrations stored')")


# Every text #infer-progress shows, and when the answer came (ms after the click).
WATCH_JS = """() => {
  window.seen = []; window.answered = null; window.clicked = null;
  const progress = document.querySelector('#infer-progress'), out = document.querySelector('#infer-out');
  new MutationObserver(() => { if (progress.textContent) window.seen.push(progress.textContent); })
    .observe(progress, { childList: true, subtree: true, characterData: true });
  new MutationObserver(() => {
    if (document.querySelector('#spec-out') && window.answered === null)
      window.answered = performance.now() - window.clicked;
  }).observe(out, { childList: true, subtree: true });
  document.querySelector('#infer')
    .addEventListener('click', () => { window.clicked = performance.now(); }, { capture: true });
}"""


def test_the_default_method_is_bayes_and_answers_within_3_s_with_progress(page, live, tmp_path):
    """Issue 14's 'done when': the workbench uses the default method within 3 s per inference."""
    workbench_with_examples(page, live, tmp_path)
    assert page.input_value("#method") == "bayes" and page.input_value("#max-length") == "3"
    assert page.is_checked("#negation")
    assert page.locator("#template option[value='free']").is_disabled()  # bayes cannot judge mixed clauses
    page.evaluate(WATCH_JS)
    with page.expect_response(lambda r: r.url.endswith("/infer") and r.request.method == "POST") as resp:
        page.click("#infer")
    body = resp.value.request.post_data_json
    assert body == {"method": "bayes", "max_length": 3, "template": "paper", "negation": True}
    page.wait_for_selector("#spec-out")
    answered, seen = page.evaluate("() => [window.answered, window.seen]")
    assert answered < 3_000, f"the answer took {answered:.0f} ms"
    assert any(t.startswith("Inferring: ") and "s so far" in t for t in seen), seen
    # its "never touches" hypotheses, on by default: the candidates the library counts with them
    from parcc.infer import infer
    from parcc.infer.model import BayesSettings
    from parcc.scene import scenes_from_json

    from .test_infer_plan import EXAMPLES
    with_never = infer(scenes_from_json(EXAMPLES), method="bayes").candidates
    without = infer(scenes_from_json(EXAMPLES), method="bayes", bayes=BayesSettings(never_touches=False)).candidates
    assert f"kept of {with_never} candidates" in page.text_content("#infer-out") and with_never > without
    assert "no non-specification scenes" in page.text_content("#infer-out")
    assert page.text_content("#infer-progress") == ""
    page.select_option("#method", "paper")
    assert page.input_value("#max-length") == "2" and not page.is_checked("#negation")
    assert page.locator("#template option[value='free']").is_enabled()
    assert page.errors == []


def test_infer_runs_once_shows_progress_and_can_be_cancelled(page, live, tmp_path):
    workbench_with_examples(page, live, tmp_path, times=40)  # 320: a bayes run of a few seconds (96 took 1.2 s)
    posts: list[str] = []
    page.on("request", lambda r: posts.append(r.url) if r.method == "POST" and r.url.endswith("/infer") else None)
    page.evaluate(WATCH_JS)
    page.click("#infer")
    assert page.is_disabled("#infer")
    page.dblclick("#infer", force=True)  # a double click while it runs starts nothing
    # Cancel as soon as the server says the run is under way (its first poll,
    # 150 ms in; the run takes seconds). Waiting for a later stage, or taking a
    # screenshot first, let a quick machine finish the run before the click.
    page.wait_for_selector("#infer-progress:has-text('Inferring: ')", timeout=3_000)
    page.click("#infer-cancel", timeout=2_000)
    page.wait_for_selector("#infer-out:has-text('Inference cancelled')", timeout=5_000)
    shot(page, "17-9-infer-cancelled")
    seen = page.evaluate("() => window.seen")
    assert any(t.startswith("Inferring: ") and "s so far" in t for t in seen), seen  # the run's stage was shown
    assert len(posts) == 1
    assert page.is_enabled("#infer") and not page.is_visible("#infer-cancel")
    assert page.errors == []


def test_the_negation_box_acts_and_an_infeasible_plan_names_its_clauses(page, live, tmp_path):
    workbench_with_examples(page, live, tmp_path)
    assert page.input_value("#method") == "bayes" and page.is_checked("#negation")  # bayes's default
    page.uncheck("#negation")
    with page.expect_response(lambda r: r.url.endswith("/infer") and r.request.method == "POST",
                              timeout=120_000) as resp:
        page.click("#infer")
    assert resp.value.request.post_data_json["negation"] is False
    page.wait_for_selector("#spec-out")
    assert "!" not in page.text_content("#spec-out")
    # no "never touches" hypothesis was even judged: the library's count without them
    from parcc.infer import infer
    from parcc.infer.model import BayesSettings
    from parcc.scene import scenes_from_json

    from .test_infer_plan import EXAMPLES
    without = infer(scenes_from_json(EXAMPLES), method="bayes", bayes=BayesSettings(never_touches=False)).candidates
    assert f"kept of {without} candidates" in page.text_content("#infer-out")
    english = page.locator("#english-out li").all_text_contents()
    assert english and not any(e.startswith("No ") or " not " in e for e in english), english
    # Bug 7: the infeasible plan's core, in the server's English.
    page.fill("#plan-spec", "EC_N(R, WallS)\nEC_S(R, WallN)")
    page.click("#plan")
    page.wait_for_selector("#plan-core li", timeout=60_000)
    core = page.text_content("#plan-core")
    assert "directly north of a WallS, touching it" in core and "directly south of a WallN, touching it" in core
    shot(page, "17-7-plan-core")
    assert page.errors == []


# -- bug 9 in the study: the comparison is the session's one run ----------------------------


def test_two_tabs_at_the_comparison_run_it_once(browser, tmp_path):
    from .conftest import Server
    from .test_infer_plan import EXAMPLES

    cfg = tmp_path / "slow.json"
    cfg.write_text(json.dumps({"inference": {"method": "conditional", "max_length": 3}}))
    srv = Server(tmp_path / "slow.db", cfg).start()
    ctx = browser.new_context(viewport={"width": 1280, "height": 1000})
    try:
        status, s = http("POST", f"{srv.url}/api/sessions", {"mode": "study"})
        sid, token = s["id"], s["token"]
        bodies = [("/answers", {"key": "consent", "value": True})]
        bodies += [("/demonstrations", {"phase": "training", "scene": scene()})] * 5
        bodies += [("/answers", {"key": "examples", "value": {"seen": True}})]
        bodies += [("/demonstrations", {"phase": "demonstration", "scene": d}) for d in EXAMPLES]
        bodies += [("/answers", {"key": "description", "value": "reds up"}),
                   ("/answers", {"key": "specification", "value": "DR_N(R, WallS)"})]
        for path, body in bodies:
            assert http("POST", f"{srv.url}/api/sessions/{sid}{path}", body, token=token)[0] == 201
        tabs = [ctx.new_page(), ctx.new_page()]
        seen: list[int] = []
        for t in tabs:
            t.on("response", lambda r: seen.append(r.status) if r.url.endswith("/comparison") else None)
        tabs[0].goto(srv.url + "/study")
        tabs[0].evaluate("([k, v]) => localStorage.setItem(k, v)", [KEY, json.dumps({"id": sid, "token": token})])
        for t in tabs:
            t.goto(srv.url + "/study")
        for t in tabs:
            t.wait_for_selector("#wait-progress:has-text('s so far')", timeout=10_000)
        shot(tabs[1], "17-9-comparison-wait")
        for t in tabs:
            t.wait_for_selector("#likert", timeout=120_000)
        assert 409 in seen  # the second tab waited for the first one's run
        status, results = http("GET", f"{srv.url}/api/sessions/{sid}/export", token=ADMIN)
        assert [r["kind"] for r in results["results"]] == ["inference", "comparison"]
        assert all(t.locator("p.error").count() == 0 for t in tabs)
    finally:
        ctx.close()
        srv.stop()
