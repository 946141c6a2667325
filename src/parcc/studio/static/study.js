// The study flow (the paper's protocol by default; see /api/config).
// The step a participant is at is worked out from what the server has stored,
// so a reload resumes where they were.
import { Api, ApiError, h, errorText, SpecInput, submissionId } from "./common.js";
import { Editor, drawScene, randomCounts, classLabel, swatch } from "./editor.js";

const KEY = "parcc-study-session";
// The closing page of a finished session, kept for this tab only (sessionStorage): a reload shows the
// completion code again, while a new tab or window (the next person at a shared computer) starts anew.
const FINISHED = "parcc-study-finished";
const main = document.getElementById("app");
let api = new Api();
let cfg = null;
// The participant code of this session (withdraws it), and the step shown:
// {number, of, minutes} for "Step k of N".
let code = null;
let current = null;

const LIKERT = [
  { q: "q1", text: "The left image matches patterns in my demonstrations.", low: "Strongly disagree", high: "Strongly agree" },
  { q: "q2", text: "The right image matches patterns in my demonstrations.", low: "Strongly disagree", high: "Strongly agree" },
  { q: "q3", text: "Which computer generated demonstration do you think better matches patterns in your demonstrations?", low: "Strongly left", high: "Strongly right" },
];

function progressLine() {
  if (!current) return null;
  if (current.finished) return h("p", { class: "progress", id: "progress" }, `All ${current.of} steps done`);
  const m = Math.max(1, Math.round(current.minutes));
  const time = current.number === 1 && !api.session ? `about ${m} minutes in all` : `about ${m} ${m === 1 ? "minute" : "minutes"} left`;
  return h("p", { class: "progress", id: "progress" }, `Step ${current.number} of ${current.of}`, h("span", { class: "time", text: ` · ${time}` }));
}

// On every page of a session: the participant code, and the way out.
function withdrawFooter() {
  if (!api.session || !code) return null;
  return h("footer", { class: "withdraw-footer" },
    h("span", { text: "Your participant code is " }), h("strong", { class: "participant-code", text: code }),
    h("span", { text: ". With it you can withdraw at any time, now or later, and all your answers are deleted. " }),
    h("button", { type: "button", id: "withdraw", class: "small", onclick: (e) => withdrawConfirm(e.target) }, "Withdraw from the study"));
}

function page(title, ...children) {
  // One place for the page's message: a second message replaces the first.
  main.replaceChildren(...[progressLine(), h("h1", { text: title, tabindex: -1 }), ...children, h("div", { id: "message" }),
    withdrawFooter()].filter(Boolean));
  main.querySelector("h1").focus();
}

// The operator's Markdown texts come as a tree of allowed elements (from
// parcc.studio.markdown) and are built node by node: text stays text.
const TAGS = new Set(["p", "br", "em", "strong", "code", "pre", "ul", "ol", "li", "blockquote", "hr", "h2", "h3", "h4", "a"]);
function tree(nodes) {
  return nodes.map((n) => {
    if (typeof n === "string") return document.createTextNode(n);
    const [tag, attrs, ...kids] = n;
    if (!TAGS.has(tag)) return document.createTextNode("");
    const a = {};
    if (tag === "a" && /^(https?:|mailto:)/i.test(attrs.href || "")) Object.assign(a, { href: attrs.href, target: "_blank", rel: "noopener noreferrer" });
    if (tag === "ol" && attrs.start) a.start = attrs.start;
    return h(tag, a, ...tree(kids));
  });
}

function say(text, kind) {
  const slot = document.getElementById("message");
  const msg = h("p", { class: kind, role: kind === "error" ? "alert" : "status", text });
  if (slot) slot.replaceChildren(msg); else main.append(msg);
}

// What the participant should do next: not an error.
function hint(text) { say(text, "hint"); }

function fail(err) {
  // A request still running when the participant withdrew has nothing left to report.
  if (document.body.dataset.step === "withdrawn") return;
  say(`Something went wrong: ${errorText(err)}`, "error");
}

// An answer, once: a retry or a double click sends the same submission id.
function answer(key, value, submission) {
  return api.call("POST", api.s("/answers"), { key, value, submission });
}

// 409: the server's state moved on (another tab finished this step): follow it.
function movedOn(e) { return e instanceof ApiError && e.status === 409; }

function done(step, progress) {
  const p = progress;
  switch (step.kind) {
    case "consent": return p.answers.includes("consent");
    case "training": case "demonstrations": return (p.demonstrations[step.phase] || 0) >= step.count;
    case "examples": return p.answers.includes("examples");
    case "description": return p.answers.includes("description");
    case "specification": return p.answers.includes("specification");
    case "comparison": return p.results.includes("comparison");
    case "likert": return p.answers.includes("likert");
    default: return false; // thanks
  }
}

function forget() {
  localStorage.removeItem(KEY);
  api = new Api();
  code = null;
}

// The server no longer knows this session (withdrawn, deleted, or another study's): start anew.
// Anything else (the network down, the server restarting, a proxy's 502) keeps the session.
function gone(e) { return e instanceof ApiError && [401, 403, 404].includes(e.status); }

async function next() {
  if (!api.session) return showStep(cfg.study.steps[0], null);
  let info;
  try { info = await api.call("GET", api.s("")); } catch (e) {
    if (!gone(e)) return unreachable(e);
    forget();
    return showStep(cfg.study.steps[0], null);
  }
  const step = cfg.study.steps.find((s) => !done(s, info.progress)) || { kind: "thanks" };
  return showStep(step, info);
}

// The session is kept, and so is everything stored in it: the participant tries again.
function unreachable(e) {
  current = null;
  document.body.dataset.step = "unreachable";
  page("The study server cannot be reached",
    h("p", { text: "Nothing you have done so far is lost: it is stored with your session. Please check your connection and try again in a moment." }));
  fail(e);
  document.getElementById("message").append(h("button", { type: "button", id: "retry", onclick: () => next() }, "Try again"));
}

function logEvent(kind, data) {
  // Best effort: an event that fails to send must not stop the participant.
  if (api.session) api.call("POST", api.s("/events"), { kind, data }).catch(() => {});
}

function showStep(step, info) {
  document.body.dataset.step = step.kind;
  const counted = cfg.study.steps.filter((st) => st.kind !== "thanks");
  const k = counted.indexOf(step);
  // The minutes still to go: a demonstration step counts down per demonstration made.
  const made = (st) => (info && st.phase ? info.progress.demonstrations[st.phase] || 0 : 0);
  const left = (st, i) => (i > 0 || !st.count || !["training", "demonstrations"].includes(st.kind) ? st.minutes
    : st.minutes * Math.max(0, st.count - made(st)) / st.count);
  current = k >= 0 ? { number: k + 1, of: counted.length, minutes: counted.slice(k).reduce((t, st, i) => t + left(st, i), 0) }
    : step.kind === "thanks" ? { finished: true, of: counted.length } : null;
  logEvent("step", { step: step.kind, phase: step.phase || null });
  const steps = { consent, training: demos, demonstrations: demos, examples, description, specification, comparison, likert, thanks };
  return steps[step.kind](step, info);
}

// The recruitment id from the study link (?participant=… or the configured name).
function participantId() {
  const v = new URLSearchParams(location.search).get(cfg.study.recruitment.id_parameter);
  return v && v.trim() ? v.trim() : null;
}

function consent() {
  const pid = participantId();
  if (!pid && cfg.study.recruitment.required) {
    current = null;
    page("Please use your study link", h("p", { text: "This study is opened from the link you were given by the recruitment site. Please go back and follow that link." }));
    return;
  }
  const box = h("input", { type: "checkbox", id: "consent-box" });
  const start = h("button", { type: "button", id: "consent-start", disabled: true }, "Start");
  const decline = h("button", { type: "button", id: "consent-decline" }, "I do not want to take part");
  box.addEventListener("change", () => { start.disabled = !box.checked; });
  decline.addEventListener("click", () => {
    current = null;
    document.body.dataset.step = "declined";
    page("You have declined", h("div", { class: "consent-text" }, ...tree(cfg.study.decline)));
  });
  // One consent, however often Start is pressed: a retry after a failed request reuses the session
  // already made (a second one would be refused for a recruitment id, or left behind without one).
  const submission = submissionId();
  start.addEventListener("click", async () => {
    start.disabled = true;
    try {
      if (!api.session) {
        const s = await api.call("POST", "/api/sessions", { mode: "study", ...(pid ? { participant: pid } : {}) });
        api = new Api({ id: s.id, token: s.token });
        code = s.code;
        localStorage.setItem(KEY, JSON.stringify({ id: s.id, token: s.token, code: s.code }));
      }
      await answer("consent", true, submission);
      next();
    } catch (e) {
      if (e instanceof ApiError && e.status === 409 && Array.isArray(e.detail) && e.detail.some((d) => d && d.type === "duplicate_participant")) {
        // One session per recruitment id: not an error of the participant's, and nothing to retry.
        current = null;
        document.body.dataset.step = "duplicate";
        page("You have already started this study",
          h("p", { id: "duplicate", text: "A session of this study was already started with your participant id, and each person takes part once." }),
          h("p", { text: "If you started it in another browser or on another device, please go back there to continue. If you did not start it, or cannot go back to it, please contact the researcher through the recruitment site." }));
        return;
      }
      fail(e); start.disabled = false;
    }
  });
  page("Welcome", h("div", { class: "consent-text" }, ...tree(cfg.study.consent)),
    h("p", {}, box, h("label", { for: "consent-box" }, " I have read this and I agree to take part.")),
    h("p", { class: "consent-buttons" }, start, " ", decline));
}

// Asked in the footer itself, so that "No" leaves the page (and anything
// half done on it) as it was.
function withdrawConfirm(button) {
  const footer = button.closest("footer");
  if (footer.querySelector("#withdraw-yes")) return;
  const yes = h("button", { type: "button", id: "withdraw-yes" }, "Yes, delete my answers");
  const no = h("button", { type: "button", id: "withdraw-no" }, "No, continue the study");
  const box = h("div", { class: "withdraw-confirm", role: "alertdialog", "aria-label": "withdraw from the study" },
    h("p", { text: "Withdraw from the study? Everything you have done in it so far will be deleted. This cannot be undone." }), yes, " ", no);
  yes.addEventListener("click", () => withdraw(code, yes));
  no.addEventListener("click", () => { box.remove(); button.focus(); });
  footer.append(box);
  no.focus();
}

async function withdraw(value, button) {
  button.disabled = true;
  try {
    const r = await new Api().call("POST", "/api/withdraw", { code: value });
    const n = Object.values(r.deleted).reduce((a, b) => a + b, 0);
    forget();
    current = null;
    document.body.dataset.step = "withdrawn";
    page("You have withdrawn", h("p", { id: "withdrawn", text: `Your session and its ${n} records were deleted. Thank you for your time. You may close this page now.` }));
  } catch (e) { fail(e); button.disabled = false; }
}

// /study/withdraw: withdraw later, with the participant code.
function withdrawLater() {
  current = null;
  document.body.dataset.step = "withdraw";
  const input = h("input", { type: "text", id: "withdraw-code", autocomplete: "off", spellcheck: "false" });
  const go = h("button", { type: "button", id: "withdraw-submit" }, "Delete my answers");
  go.addEventListener("click", () => { if (input.value.trim()) withdraw(input.value, go); else fail(new Error("Please type your participant code.")); });
  page("Withdraw from the study",
    h("p", { text: "Type the participant code you were shown during the study. Everything stored with it is deleted." }),
    h("p", {}, h("label", { for: "withdraw-code" }, "Participant code "), input, " ", go));
}

function legend() {
  const env = cfg.environment;
  return h("p", { class: "legend" }, "Objects: ", ...Object.keys(env.classes).map((c) => h("span", { class: "chip" }, swatch(env, c), ` ${classLabel(env, c)}`)));
}

function demos(step, info) {
  const n = (info.progress.demonstrations[step.phase] || 0) + 1;
  const training = step.kind === "training";
  const intro = step.text || (training
    ? "Put every object on the table, arranged however you like. Drag an object with the mouse, or select it with Tab and move it with the arrow keys (Enter puts it on the table). When every object is on the table, press Done."
    : "Make an arrangement that follows all the patterns you saw in the examples. When every object is on the table, press Done.");
  const holder = h("div", { class: "editor-holder" });
  const doneBtn = h("button", { type: "button", id: "done", class: "done", hidden: true }, "Done");
  const ed = new Editor(holder, cfg.environment, { counts: randomCounts(cfg.environment), words: cfg.place, onChange: (e) => { doneBtn.hidden = !e.complete; } });
  const shown = performance.now();
  const submission = submissionId(); // one demonstration, however often it is sent
  doneBtn.addEventListener("click", async () => {
    if (!ed.complete) return;
    doneBtn.disabled = true;
    try {
      const d = await api.call("POST", api.s("/demonstrations"), { phase: step.phase, scene: ed.toScene(), submission });
      logEvent("demonstration_time", { demonstration: d.id, seconds: Math.round((performance.now() - shown) / 100) / 10 });
      next();
    } catch (e) {
      if (movedOn(e)) { next(); return; }
      fail(e); doneBtn.disabled = false;
    }
  });
  const extra = [];
  if (!training && cfg.examples.length) {
    const ex = h("details", { class: "examples-again" }, h("summary", { text: "Show the examples again" }));
    const grid = h("div", { class: "scene-grid" });
    cfg.examples.forEach((s, i) => drawScene(grid, s, cfg.environment, { label: `example ${i + 1}`, width: 160 }));
    ex.append(grid);
    extra.push(ex);
  }
  page(`${training ? "Practice" : "Your arrangements"}: ${n} of ${step.count}`, h("p", { text: intro }), legend(), ...extra, holder, doneBtn);
}

function examples(step) {
  const grid = h("div", { class: "scene-grid", id: "examples" });
  cfg.examples.forEach((s, i) => {
    const fig = h("figure", {});
    drawScene(fig, s, cfg.environment, { label: `example ${i + 1}` });
    fig.append(h("figcaption", { text: `Example ${i + 1}` }));
    grid.append(fig);
  });
  const go = h("button", { type: "button", id: "examples-next" }, "Continue");
  const submission = submissionId();
  go.addEventListener("click", async () => {
    go.disabled = true;
    try { await answer("examples", { seen: true, count: cfg.examples.length }, submission); next(); } catch (e) { fail(e); go.disabled = false; }
  });
  page("Examples", h("p", { text: step.text || "Here are some arrangements that someone made by following a few rules. Look at them carefully: next you will make arrangements that follow the same patterns." }), legend(), grid, go);
}

function description(step) {
  const ta = h("textarea", { id: "description", rows: 8, cols: 70, "aria-label": "your description", maxlength: cfg.limits.max_text_chars });
  const go = h("button", { type: "button", id: "description-next" }, "Continue");
  const submission = submissionId();
  go.addEventListener("click", async () => {
    if (!ta.value.trim()) { hint("Please write a description first."); ta.focus(); return; }
    go.disabled = true;
    try { await answer("description", ta.value, submission); next(); } catch (e) { fail(e); go.disabled = false; }
  });
  page("Describe the patterns", h("p", { text: step.text || "In your own words, describe the patterns you followed in your arrangements." }), ta, go);
}

// Where each direction is on the screen.  The relations' own words come
// from the server (``cfg.phrases``, from parcc.logic.nl).
const ON_SCREEN = { N: "up", S: "down", E: "right", W: "left" };

function relationHelp(p) {
  const [n, ...others] = Object.keys(p.directions);
  const dirs = others.map((d) => `${d} (${p.directions[d]}, ${ON_SCREEN[d]})`);
  return [
    `DR_${n}(A, B): ${p.literals[`DR_${n}(A, B)`]}, ${p.directions[n]} being ${ON_SCREEN[n]}. Likewise ${dirs.slice(0, -1).join(", ")} and ${dirs[dirs.length - 1]}.`,
    `EC_${n}(A, B): ${p.literals[`EC_${n}(A, B)`]} (sharing an edge with it).`,
  ];
}

function specification(step) {
  const env = cfg.environment;
  const classes = Object.keys(env.classes).concat(env.fixed.map((o) => o.class).filter((c, i, a) => a.indexOf(c) === i));
  const go = h("button", { type: "button", id: "spec-next" }, "Continue");
  const holder = h("div", { class: "spec-holder" });
  const submission = submissionId();
  // A specification with no rule, or with a class the environment does not
  // have, is submitted only once the participant confirms it.
  const ask = h("div", { id: "spec-confirm", role: "alertdialog", "aria-live": "assertive" });
  let asked = null; // the text the participant was asked about
  const input = new SpecInput(holder, api, classes, cfg.phrases, { onChange: (s) => {
    go.disabled = !s.valid;
    if (asked !== null && s.value() !== asked) { asked = null; ask.replaceChildren(); }
  } });
  // The server refuses such a specification unless it is confirmed (422
  // "unconfirmed"): the page then asks, in its own words, and sends it again.
  const unconfirmed = (e) => e instanceof ApiError && e.status === 422 && Array.isArray(e.detail) &&
    e.detail.some((d) => d && d.type === "unconfirmed");
  const confirm = async (text, refusal) => {
    let res = null;
    try { res = await api.validate(text, classes); } catch { res = null; }
    const doubts = [];
    if (res && res.ok && res.clauses === 0) doubts.push("Your specification has no rules: it says that any arrangement would do.");
    if (res && res.ok && res.unknown_classes.length) {
      doubts.push(`There is no class ${res.unknown_classes.join(", ")} here. The classes are ${classes.join(", ")}.`);
    }
    if (!doubts.length) doubts.push(errorText(refusal));
    asked = text;
    const yes = h("button", { type: "button", id: "spec-confirm-yes" }, "Yes, submit it as it is");
    yes.addEventListener("click", () => { ask.replaceChildren(); submit(true); });
    ask.replaceChildren(...doubts.map((t) => h("p", { class: "hint", text: t })),
      h("p", { text: "Change your rules above, or submit them as they are:" }), yes);
    go.disabled = !input.valid;
    yes.focus();
  };
  const submit = async (confirmed) => {
    const text = input.value();
    go.disabled = true;
    try {
      const typed = input.typedText(); // kept with the answer: nothing typed is lost
      await answer("specification", { text, mode: input.mode, confirmed, ...(typed !== null ? { typed } : {}) }, submission);
      next();
    } catch (e) {
      if (!confirmed && unconfirmed(e)) { await confirm(text, e); return; }
      fail(e); go.disabled = false;
    }
  };
  go.addEventListener("click", () => { if (input.valid) submit(false); });
  const intro = h("div", { class: "parcc-intro" },
    h("p", { text: step.text || "Now write down the rules of your arrangements in PARCC. Each rule is about every object of one class:" }),
    h("ul", {},
      ...relationHelp(cfg.phrases).map((text) => h("li", { text })),
      h("li", { text: "A rule can offer choices joined by 'or'; all rules must hold together. The walls are WallN, WallS, WallE and WallW." })));
  const mine = h("blockquote", { class: "own-description", id: "own-description" });
  page("Your rules in PARCC", intro, legend(), h("p", { text: "Your description of the patterns:" }), mine, holder, go, ask);
  // The participant's own words, shown back as plain text.
  api.call("GET", api.s("/answers")).then((answers) => {
    const d = answers.filter((a) => a.key === "description").pop();
    mine.textContent = d ? d.value : "";
  }).catch(() => {});
}

// The comparison is the session's one inference run: another tab's run
// (409 "running") is waited for, and the time so far is shown.
const sleep = (ms) => new Promise((ok) => setTimeout(ok, ms));
async function comparison(step, info) {
  const elapsed = h("p", { id: "wait-progress", role: "status" });
  page("Please wait", h("p", { text: "The computer is making two arrangements from your answers. This can take a minute.", class: "wait" }), elapsed);
  const t0 = performance.now();
  const tick = setInterval(() => { elapsed.textContent = `${Math.round((performance.now() - t0) / 1000)} s so far…`; }, 1000);
  try {
    for (;;) {
      try { await api.call("POST", api.s("/comparison")); break; } catch (e) {
        const running = e instanceof ApiError && e.status === 409 && Array.isArray(e.detail) && e.detail.some((d) => d && d.type === "running");
        if (!running) throw e;
        await sleep(1000);
      }
    }
    clearInterval(tick);
    next();
  } catch (e) {
    clearInterval(tick);
    fail(e);
    document.getElementById("message").append(h("button", { type: "button", id: "retry", onclick: () => next() }, "Try again"));
  }
}

async function likert() {
  let pair, mine = [];
  try { pair = await api.call("POST", api.s("/comparison")); } catch (e) { page("Comparison"); fail(e); return; }
  const phase = (cfg.study.steps.find((st) => st.kind === "comparison") || {}).phase || "demonstration";
  try { mine = await api.call("GET", `${api.s("/demonstrations")}?phase=${encodeURIComponent(phase)}`); } catch { mine = []; }
  // Q1 and Q2 ask about "my demonstrations": they are shown with the two arrangements.
  const own = h("section", { class: "own-demos", id: "own-demos" }, h("h2", { text: "Your arrangements" }));
  const grid = h("div", { class: "scene-grid" });
  mine.forEach((d, i) => {
    const fig = h("figure", {});
    drawScene(fig, d.scene, cfg.environment, { label: `your arrangement ${i + 1}`, width: 150 });
    fig.append(h("figcaption", { text: `${i + 1}` }));
    grid.append(fig);
  });
  own.append(grid);
  const sides = h("div", { class: "pair" });
  for (const [name, side] of [["Left", pair.left], ["Right", pair.right]]) {
    const fig = h("figure", { class: `side side-${name.toLowerCase()}` });
    if (side.scene) drawScene(fig, side.scene, cfg.environment, { label: `${name} image`, width: 480 });
    else fig.append(h("p", { class: "error", text: "The computer could not make an arrangement." }));
    fig.append(h("figcaption", { text: `${name} image` }));
    sides.append(fig);
  }
  const form = h("form", { id: "likert" });
  for (const q of LIKERT) {
    const fs = h("fieldset", { class: "likert" }, h("legend", { text: q.text }));
    const row = h("div", { class: "scale" });
    for (let v = 1; v <= 5; v++) {
      const id = `${q.q}-${v}`;
      // The anchors are the end points' own labels: "1 Strongly disagree" … "5 Strongly agree".
      const anchor = v === 1 ? q.low : v === 5 ? q.high : null;
      const label = h("label", { for: id }, h("span", { class: "num", text: String(v) }), anchor ? h("span", { class: "anchor", text: ` ${anchor}` }) : null);
      row.append(h("span", { class: "point" }, h("input", { type: "radio", name: q.q, value: v, id, required: true }), label));
    }
    fs.append(row);
    form.append(fs);
  }
  const go = h("button", { type: "submit", id: "likert-next" }, "Submit");
  const submission = submissionId();
  form.append(go);
  form.addEventListener("submit", async (evt) => {
    evt.preventDefault();
    const value = {};
    for (const q of LIKERT) {
      const c = form.querySelector(`input[name=${q.q}]:checked`);
      if (!c) { hint("Please answer every question."); return; }
      value[q.q] = Number(c.value);
    }
    go.disabled = true;
    try { await answer("likert", value, submission); next(); } catch (e) { fail(e); go.disabled = false; }
  });
  page("Two computer-made arrangements", h("p", { text: "The computer made the two arrangements below from your answers. Compare them with your own arrangements." }),
    own, h("h2", { text: "The computer's arrangements" }), sides, form);
}

async function thanks(step) {
  let done = null;
  try { done = await api.call("POST", api.s("/complete")); } catch (e) { page("Thank you"); fail(e); return; }
  const shown = { text: step.text || null, completion_code: done.completion_code || null, completion_url: done.completion_url || null,
    code, participant: participantId() };
  localStorage.removeItem(KEY);
  sessionStorage.setItem(FINISHED, JSON.stringify(shown));
  api = new Api();
  code = null;
  thanksPage(shown);
  if (shown.completion_url) setTimeout(() => location.assign(shown.completion_url), 4000);
}

// The closing page: the completion code, the participant code for a later withdrawal, the way back.
function thanksPage(shown, again) {
  const parts = [h("p", { text: shown.text || "Thank you for taking part. You may close this page now." })];
  if (shown.completion_code) parts.push(h("p", { class: "completion" }, "Your completion code: ", h("strong", { id: "completion-code", text: shown.completion_code })));
  if (shown.code) parts.push(h("p", { class: "withdraw-later" }, "Your participant code is ", h("strong", { class: "participant-code", text: shown.code }),
    ". If you change your mind, you can withdraw later at ", h("a", { href: "/study/withdraw", text: `${location.origin}/study/withdraw` }), " with this code."));
  if (shown.completion_url) {
    parts.push(h("p", {}, h("a", { href: shown.completion_url, id: "completion-link", text: "Finish and return to the recruitment site" }),
      again ? "." : " (this happens by itself in a few seconds)."));
  }
  if (again) {
    parts.push(h("p", { id: "finished-again", text: "You have finished the study: your answers are stored, and nothing more is needed." }),
      h("button", { type: "button", id: "new-participant", class: "small", onclick: () => { sessionStorage.removeItem(FINISHED); next(); } },
        "Someone else is taking part: start a new session"));
  }
  document.body.dataset.step = "thanks";
  current = { finished: true, of: cfg.study.steps.filter((st) => st.kind !== "thanks").length };
  page("Thank you", ...parts);
}

// The closing page of the session finished in this tab, if the link is the same participant's.
function finishedHere() {
  let shown = null;
  try { shown = JSON.parse(sessionStorage.getItem(FINISHED) || "null"); } catch { shown = null; }
  return shown && shown.participant === participantId() ? shown : null;
}

async function start() {
  try { cfg = await api.config(); } catch (e) { page("The study is not available"); fail(e); return; }
  if (location.pathname.replace(/\/+$/, "").endsWith("/study/withdraw")) { withdrawLater(); return; }
  const saved = localStorage.getItem(KEY);
  if (saved) {
    try { const d = JSON.parse(saved); api = new Api({ id: d.id, token: d.token }); code = d.code || null; } catch { localStorage.removeItem(KEY); }
  }
  const finished = api.session ? null : finishedHere();
  if (finished) { thanksPage(finished, true); return; }
  next();
}

start();
