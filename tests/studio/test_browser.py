"""End-to-end tests in Debian's chromium, driven by Playwright (never a
Playwright-downloaded browser).  Screenshots go to tests/studio/artifacts/."""

from __future__ import annotations

import os

import pytest

from .conftest import ADMIN, ARTIFACTS, CHROMIUM, Server, http

pytestmark = pytest.mark.skipif(not os.path.exists(CHROMIUM),
                                reason=f"{CHROMIUM} is not installed (apt-get install chromium)")

ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
        "--disable-component-update", "--disable-sync"]

# For each movable object: its centre on screen and the screen point of a free
# slot on the table outside the box (3 x 3 slots along the north edge).
TARGETS_JS = """
() => {
  const svg = document.querySelector('.editor-svg');
  const g = svg.querySelector('g');
  const m = g.getScreenCTM();
  const toScreen = (x, y) => { const p = svg.createSVGPoint(); p.x = x; p.y = y; return p.matrixTransform(m); };
  return [...svg.querySelectorAll('g.obj')].map((o, k) => {
    const r = o.querySelector('rect');
    const w = +r.getAttribute('width'), h = +r.getAttribute('height');
    const x = +r.getAttribute('x'), y = +r.getAttribute('y');
    const from = toScreen(x + w / 2, y + h / 2);
    const to = toScreen((k % 8) * 3 + w / 2 + 0.2, 18 + Math.floor(k / 8) * 3 + h / 2 + 0.2);
    return { id: o.dataset.id, fx: from.x, fy: from.y, tx: to.x, ty: to.y, w, h };
  });
}
"""

POSITIONS_JS = """
() => [...document.querySelectorAll('.editor-svg g.obj')].map((o) => {
  const r = o.querySelector('rect');
  return { id: o.dataset.id, x: +r.getAttribute('x'), y: +r.getAttribute('y'),
           on: o.classList.contains('on-table'), label: o.getAttribute('aria-label') };
})
"""


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    s = Server(tmp_path_factory.mktemp("browser") / "browser.db").start()
    yield s
    s.stop()


@pytest.fixture
def page(browser):
    ctx = browser.new_context(viewport={"width": 1280, "height": 1000})
    pg = ctx.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.on("dialog", lambda d: (errors.append(f"dialog: {d.message}"), d.dismiss()))
    pg.errors = errors
    yield pg
    ctx.close()


def shot(pg, name: str) -> None:
    ARTIFACTS.mkdir(exist_ok=True)
    pg.screenshot(path=str(ARTIFACTS / f"{name}.png"), full_page=True)


def start_study(pg, live):
    pg.goto(live.url + "/study")
    pg.click("#consent-box")
    pg.click("#consent-start")
    pg.wait_for_selector(".editor-svg g.obj")


def drag_all(pg) -> None:
    for t in pg.evaluate(TARGETS_JS):
        pg.mouse.move(t["fx"], t["fy"])
        pg.mouse.down()
        pg.mouse.move((t["fx"] + t["tx"]) / 2, (t["fy"] + t["ty"]) / 2, steps=3)
        pg.mouse.move(t["tx"], t["ty"], steps=3)
        pg.mouse.up()


def keyboard_all(pg) -> None:
    for oid in pg.eval_on_selector_all(".editor-svg g.obj", "els => els.map(e => e.dataset.id)"):
        pg.focus(f'.editor-svg g.obj[data-id="{oid}"]')
        pg.keyboard.press("Enter")


def test_drag_every_object_onto_the_table_and_finish(page, live):
    start_study(page, live)
    shot(page, "01-training-start")
    assert not page.is_visible("#done")
    targets = page.evaluate(TARGETS_JS)
    assert len(targets) >= 6  # 2-4 of each of three classes
    drag_all(page)
    pos = page.evaluate(POSITIONS_JS)
    assert all(p["on"] for p in pos), pos
    for p, _ in zip(pos, targets, strict=False):
        assert p["x"] == int(p["x"]) and p["y"] == int(p["y"])  # snapped to the grid
        assert "on the table" in p["label"]
    shot(page, "02-training-all-on-table")
    assert page.is_visible("#done")
    page.click("#done")
    page.wait_for_selector("h1:has-text('2 of 5')")
    sid = page.evaluate("JSON.parse(localStorage.getItem('parcc-study-session')).id")
    status, data = http("GET", f"{live.url}/api/sessions/{sid}/demonstrations", token=ADMIN)
    assert status == 200 and len(data) == 1 and data[0]["phase"] == "training"
    placed = [o for o in data[0]["scene"]["objects"] if not o.get("fixed")]
    assert len(placed) == len(targets)
    for o in placed:  # inside the table, and where it was dropped
        assert 0 <= o["x"] - o["width"] / 2 and o["x"] + o["width"] / 2 <= 24 and o["y"] - o["height"] / 2 >= 18 - 1e-9
    assert page.errors == []


def test_keyboard_moves_objects(page, live):
    start_study(page, live)
    first = page.eval_on_selector(".editor-svg g.obj", "e => e.dataset.id")
    sel = f'.editor-svg g.obj[data-id="{first}"]'
    page.focus(sel)
    page.keyboard.press("Enter")
    before = next(p for p in page.evaluate(POSITIONS_JS) if p["id"] == first)
    assert before["on"] and "on the table" in before["label"]
    page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowDown")
    after = next(p for p in page.evaluate(POSITIONS_JS) if p["id"] == first)
    assert (after["x"], after["y"]) == (before["x"] + 1, before["y"] - 1)
    page.keyboard.press("ArrowLeft")
    page.keyboard.press("ArrowLeft")  # clamped at the table's west edge
    again = next(p for p in page.evaluate(POSITIONS_JS) if p["id"] == first)
    assert again["x"] == 0
    page.keyboard.press("Escape")
    assert not next(p for p in page.evaluate(POSITIONS_JS) if p["id"] == first)["on"]


def test_whole_study_flow_for_one_participant(page, live):
    evil = '<script>window.__pwned = 1</script><img src=x onerror="window.__pwned = 2"> reds by the north wall'
    start_study(page, live)
    sid = page.evaluate("JSON.parse(localStorage.getItem('parcc-study-session')).id")
    for i in range(5):
        page.wait_for_selector(f"h1:has-text('Practice: {i + 1} of 5')")
        drag_all(page) if i == 0 else keyboard_all(page)
        page.click("#done")
    page.wait_for_selector("#examples svg.scene")
    assert page.locator("#examples svg.scene").count() == 8
    shot(page, "03-examples")
    page.click("#examples-next")
    for i in range(8):
        page.wait_for_selector(f"h1:has-text('Your arrangements: {i + 1} of 8')")
        keyboard_all(page)
        page.click("#done")
    page.wait_for_selector("#description")
    page.fill("#description", evil)
    page.click("#description-next")

    # The specification: the builder with live English, then typed text.
    page.wait_for_selector("text=Add a rule")
    page.wait_for_selector("#own-description:not(:empty)")
    assert page.text_content("#own-description") == evil  # shown as typed, not run
    page.click("text=Add a rule")
    # The menus are worded by the server's phrase table (parcc.logic.nl).
    from parcc.logic.nl import relation_phrases

    phrases = relation_phrases()
    relations = page.locator("select[aria-label='rule 1 part 1: relation'] option").all_text_contents()
    assert relations == list(phrases["relations"].values())
    directions = page.locator("select[aria-label='rule 1 part 1: direction'] option").all_text_contents()
    assert directions == list(phrases["directions"].values())
    assert phrases["literals"]["DR_N(A, B)"] in page.text_content(".parcc-intro")
    page.select_option("select[aria-label='rule 1 part 1: class']", "R")
    page.select_option("select[aria-label='rule 1 part 1: relation']", "!EC")
    page.select_option("select[aria-label='rule 1 part 1: other class']", "WallS")
    page.wait_for_selector(".spec-feedback .english:has-text('No R is directly north of a WallS, touching it')")
    page.select_option("select[aria-label='rule 1 part 1: relation']", "DR")
    page.select_option("select[aria-label='rule 1 part 1: direction']", "N")
    page.select_option("select[aria-label='rule 1 part 1: other class']", "WallS")
    page.wait_for_selector(".spec-feedback .english:has-text('Every R lies north of every WallS')")
    shot(page, "04-spec-builder")
    page.click("text=Type the text")
    assert page.input_value(".spec-text") == "DR_N(R, WallS)"
    page.fill(".spec-text", "DR_N(R, WallS)\nEC_N(G, WallS) |")
    page.wait_for_selector(".spec-feedback .error:has-text('Line 2, column')")
    assert page.is_disabled("#spec-next")
    page.fill(".spec-text", "DR_N(R, WallS)\nEC_N(G, WallS) | EC_N(G, G)")
    page.wait_for_selector(".spec-feedback .english >> nth=1")
    assert page.is_enabled("#spec-next")
    page.click("#spec-next")

    # The comparison and the Likert questions.
    page.wait_for_selector("#likert", timeout=60_000)
    assert page.locator(".pair svg.scene").count() == 2
    for q in ("The left image matches patterns in my demonstrations.",
              "The right image matches patterns in my demonstrations.",
              "Which computer generated demonstration do you think better matches patterns in your demonstrations?"):
        assert page.locator(f"legend:has-text('{q}')").count() == 1
    shot(page, "05-comparison")
    page.check("#q1-4")
    page.check("#q2-2")
    page.check("#q3-1")
    page.click("#likert-next")
    page.wait_for_selector("h1:has-text('Thank you')")
    shot(page, "06-thanks")
    assert page.evaluate("window.__pwned") is None
    assert page.errors == []

    status, data = http("GET", f"{live.url}/api/sessions/{sid}/export", token=ADMIN)
    demos = data["demonstrations"]
    assert [d["phase"] for d in demos] == ["training"] * 5 + ["demonstration"] * 8
    answers = {a["key"]: a["value"] for a in data["answers"]}
    assert answers["consent"] is True and answers["examples"]["seen"] is True
    assert answers["description"] == evil
    assert answers["specification"]["canonical"] == "DR_N(R, WallS)\nEC_N(G, G) | EC_N(G, WallS)"
    assert answers["specification"]["mode"] == "text"
    steps = [e["data"]["step"] for e in data["events"] if e["kind"] == "step"]
    # "thanks" may still be in flight
    assert {"training", "examples", "demonstrations", "description", "specification", "likert"} <= set(steps)
    assert sum(e["kind"] == "demonstration_time" for e in data["events"]) >= 12
    comp = next(r["data"] for r in data["results"] if r["kind"] == "comparison")
    assert answers["likert"] == {"q1": 4, "q2": 2, "q3": 1, "left": comp["left"],
                                 "comparison": answers["likert"]["comparison"]}


def test_workbench_infer_and_plan(page, live, tmp_path):
    import json

    from .test_infer_plan import EXAMPLES  # noqa: F401  (skips without infer/plan)

    page.goto(live.url + "/workbench")
    page.wait_for_selector(".editor-svg g.obj")
    keyboard_all(page)
    page.click("#save")
    page.wait_for_selector("#demo-count:has-text('1 demonstration stored')")
    f = tmp_path / "scenes.json"
    f.write_text(json.dumps({"scenes": EXAMPLES[:4]}))
    page.set_input_files("#upload", str(f))
    page.wait_for_selector("#demo-count:has-text('5 demonstrations stored')")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps([{"space": {"xmin": 0, "ymin": 0, "xmax": 1, "ymax": 1},
                                "objects": [{"class": "<b>x</b>", "x": 0, "y": 0, "width": -1, "height": 1}]}]))
    page.set_input_files("#upload", str(bad))
    page.wait_for_selector("p.error:has-text('must be positive')")
    assert page.input_value("#method") == "bayes" and page.input_value("#max-length") == "3"
    with page.expect_response(lambda r: r.url.endswith("/infer")) as resp:
        page.click("#infer")
    assert resp.value.request.post_data_json["method"] == "bayes"
    page.wait_for_selector("#spec-out")
    assert page.locator("#english-out li").count() >= 1
    assert page.locator("table.clauses th:has-text('confidence')").count() == 1
    page.click("#plan")
    page.wait_for_selector("#plan-out svg.scene")
    shot(page, "07-workbench")
    assert page.errors == []


def test_workbench_lists_what_the_method_says_of_its_result(page, live):
    """The bundled fruit example: "every can is east of every orange" could not be judged on whole arrangements
    (the oranges rest in pairs, which the draws hardly ever make). The workbench lists the method's notes
    beside its result, as the command line prints them."""
    from pathlib import Path

    from parcc import load_scenes
    from parcc.infer import infer

    from .test_infer_plan import EXAMPLES  # noqa: F401  (skips without infer/plan)

    fruit = Path(__file__).resolve().parents[2] / "examples" / "fruit" / "demos.json"
    page.goto(live.url + "/workbench")
    page.wait_for_selector(".editor-svg g.obj")
    page.set_input_files("#upload", str(fruit))
    page.wait_for_selector("#demo-count:has-text('8 demonstrations stored')")
    page.click("#infer")
    page.wait_for_selector("#spec-out")
    want = infer(load_scenes(fruit), progress=False)
    assert page.inner_text("#spec-out").strip() == str(want.spec).strip()
    notes = page.locator("#infer-notes li")
    assert want.settings.notes and notes.count() == len(want.settings.notes)
    assert "DR_E(Can, Orange)" in notes.first.inner_text() and "could not be judged" in notes.first.inner_text()
    shot(page, "09-workbench-notes")
    # The fruit's classes are not the editor's: each is drawn in a fill of its own, not the walls' grey,
    # and named beside the count.
    assert page.inner_text("#demo-legend").endswith("Apple Can Orange")
    # each object's colour: its fill, or the first rect of the pattern its fill names
    fills = page.eval_on_selector("#demo-list svg.scene", """svg => [...svg.querySelectorAll('g rect')].slice(1)
        .map((r) => { const f = r.getAttribute('fill'); const m = /^url\\(#(.+)\\)$/.exec(f);
          return [r.querySelector('title').textContent, m ? svg.getElementById(m[1]).querySelector('rect')
            .getAttribute('fill') : f]; })""")
    colour = {}
    for cls, fill in fills:
        colour.setdefault(cls, set()).add(fill)
    assert all(len(v) == 1 for v in colour.values())
    movable = [next(iter(colour[c])) for c in ("Apple", "Can", "Orange")]
    walls = {next(iter(v)) for c, v in colour.items() if c.startswith("Wall")}
    assert len(set(movable)) == 3 and not set(movable) & walls
    # Planning the editor's objects (other classes) with the fruit's rules says that those rules hold vacuously.
    page.click("#plan")
    page.wait_for_selector("#plan-absent")
    assert "Apple, Can, Orange" in page.inner_text("#plan-absent")
    shot(page, "10-workbench-other-classes")
    assert page.errors == []


def test_workbench_reads_the_persons_unprompted_arrangements_as_habits(page, live, tmp_path):
    import json

    from parcc.infer import infer
    from parcc.scene import scenes_from_json

    from .test_infer_plan import EXAMPLES  # (skips without infer/plan)

    page.goto(live.url + "/workbench")
    page.wait_for_selector(".editor-svg g.obj")
    assert page.is_disabled("#use-unprompted")          # nothing to read yet
    free = tmp_path / "free.json"
    free.write_text(json.dumps({"scenes": EXAMPLES[:4]}))
    page.select_option("#save-phase", "unprompted")
    page.set_input_files("#upload", str(free))
    page.wait_for_selector("#demo-count:has-text('0 demonstrations stored, 4 unprompted arrangements')")
    assert page.locator("figcaption:has-text('unprompted: no rules')").count() == 4
    demos = tmp_path / "demos.json"
    demos.write_text(json.dumps({"scenes": EXAMPLES}))
    page.select_option("#save-phase", "demonstration")
    page.set_input_files("#upload", str(demos))
    page.wait_for_selector("#demo-count:has-text('8 demonstrations stored, 4 unprompted arrangements')")
    page.check("#use-unprompted")
    with page.expect_response(lambda r: r.url.endswith("/infer")) as resp:
        page.click("#infer")
    assert resp.value.request.post_data_json["nonspec"] == "mine"
    page.wait_for_selector("#spec-out")
    assert page.locator("#infer-out:has-text('your 4 unprompted arrangements read as your habits')").count() == 1
    want = infer(scenes_from_json(EXAMPLES), nonspec=scenes_from_json(EXAMPLES[:4]), progress=False)
    assert page.inner_text("#spec-out").strip() == (str(want.spec).strip() or "(empty: no rule was found)")
    items = page.locator("#habits-out li")
    assert want.preferences and items.count() == len(want.preferences)
    assert "of the objects of your unprompted arrangements" in items.first.inner_text()
    shot(page, "08-workbench-habits")
    # unticked, the same demonstrations give rules where the habits were
    page.uncheck("#use-unprompted")
    with page.expect_response(lambda r: r.url.endswith("/infer")) as resp:
        page.click("#infer")
    assert "nonspec" not in resp.value.request.post_data_json
    page.wait_for_selector("#infer-out:has-text('no non-specification scenes')")
    assert page.locator("#habits-out").count() == 0
    assert page.errors == []
