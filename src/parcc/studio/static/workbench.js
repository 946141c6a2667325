// Everyday mode: make or upload demonstrations, infer a specification, read it
// as text and in English, plan arrangements, download everything.
import { Api, ApiError, h, errorText, download, submissionId } from "./common.js";
import { Editor, drawScene, randomCounts, classLabel, swatch } from "./editor.js";

const KEY = "parcc-workbench-session";
const main = document.getElementById("app");
let api = new Api();
let cfg = null;
let editor = null;

function sourceText(src) {
  if (src.kind === "none") return "no non-specification scenes";
  if (src.kind === "mine") return `your ${src.count} unprompted arrangement${src.count === 1 ? "" : "s"} read as your habits`;
  return `non-specification scenes: ${src.kind}`;
}

// The clauses kept out of the specification as preferences: habits the person also keeps unprompted
// (bayes), or rules most demonstrations follow but not all (conditional).
function habits(prefs) {
  if (!prefs.length) return [];
  const habit = prefs.some((p) => p.unprompted !== undefined);
  return [h("h3", { text: habit ? "Habits, not rules" : "Preferences, not rules" }),
    h("p", { text: habit
      ? "You keep these in your unprompted arrangements as often as in the demonstrations: they are not in the specification."
      : "Most demonstrations follow these, but not all: they are not in the specification." }),
    h("ul", { id: "habits-out" }, ...prefs.map((p) => h("li", {}, h("code", { text: p.clause }),
      ` ${p.english}: ${p.demos} of ${p.of} demonstrations`
      + (p.unprompted !== undefined ? `; ${Math.round(100 * p.unprompted)}% of the objects of your unprompted arrangements` : "") + ".")))];
}

function msg(where, text, cls = "") {
  where.replaceChildren(h("p", { class: cls, text }));
}

async function ensureSession() {
  const saved = localStorage.getItem(KEY);
  if (saved) {
    try {
      api = new Api(JSON.parse(saved));
      await api.call("GET", api.s(""));
      return;
    } catch (e) {
      // Only a session the server no longer knows is dropped; a failed request (the network, a restart)
      // keeps it and its demonstrations for the next reload.
      if (!(e instanceof SyntaxError) && !(e instanceof ApiError && [401, 403, 404].includes(e.status))) {
        throw new Error(`the studio server cannot be reached (${errorText(e)}); your stored demonstrations are kept: reload the page to try again`);
      }
      localStorage.removeItem(KEY);
    }
  }
  const s = await api.call("POST", "/api/sessions", { mode: "everyday" });
  api = new Api({ id: s.id, token: s.token });
  localStorage.setItem(KEY, JSON.stringify({ id: s.id, token: s.token }));
}

function inventoryScene() {
  // The editor's objects without positions: the planner places them anew.
  const scene = editor.toScene();
  scene.objects = scene.objects.map((o) => (o.fixed ? o : { id: o.id, class: o.class, width: o.width, height: o.height }));
  return scene;
}

// Arrangements made with no rules to keep: the person's habits (the study's training step), which
// inference can read beside the demonstrations (nonspec "mine").
const UNPROMPTED = "unprompted";
let unpromptedCount = 0;
let onUnprompted = () => {};

async function refreshDemos(list, count) {
  const demos = await api.call("GET", api.s("/demonstrations"));
  list.replaceChildren();
  const n = demos.filter((d) => d.phase !== UNPROMPTED).length;
  unpromptedCount = demos.length - n;
  count.textContent = `${n} demonstration${n === 1 ? "" : "s"} stored`
    + (unpromptedCount ? `, ${unpromptedCount} unprompted arrangement${unpromptedCount === 1 ? "" : "s"}` : "");
  onUnprompted();
  // Classes of uploaded scenes that the editor does not have: drawn in colours of their own, named here.
  const env = cfg.environment;
  const others = [...new Set(demos.flatMap((d) => d.scene.objects.filter((o) => !o.fixed && !env.classes[o.class]).map((o) => o.class)))].sort();
  if (others.length) {
    count.append(h("span", { class: "legend", id: "demo-legend" }, "; classes the editor does not have: ",
      ...others.map((c) => h("span", { class: "chip" }, swatch(env, c), ` ${c}`))));
  }
  for (const d of demos) {
    const fig = h("figure", {});
    drawScene(fig, d.scene, cfg.environment, { label: `demonstration ${d.id}`, width: 140 });
    fig.append(h("figcaption", { text: `#${d.id} (${d.phase === UNPROMPTED ? "unprompted: no rules" : d.phase})` }));
    list.append(fig);
  }
  return demos;
}

async function start() {
  try {
    cfg = await api.config();
    await ensureSession();
  } catch (e) { main.replaceChildren(h("p", { class: "error", text: errorText(e) })); return; }
  const env = cfg.environment;

  // -- demonstrations ------------------------------------------------------------
  const counts = randomCounts(env);
  const countInputs = Object.keys(env.classes).map((c) => {
    const inp = h("input", { type: "number", min: 0, max: 20, value: counts[c], id: `count-${c}`, "aria-label": `number of ${classLabel(env, c)} objects` });
    return [c, inp];
  });
  const newBtn = h("button", { type: "button", id: "new-arrangement" }, "New arrangement");
  const saveBtn = h("button", { type: "button", id: "save", class: "done", hidden: true }, "Save");
  // What the next saved or uploaded arrangement is: a demonstration of the rules, or how the person
  // arranges the objects with no rules to keep.
  const savePhase = h("select", { id: "save-phase", "aria-label": "save arrangements as" },
    h("option", { value: "demonstration", selected: true }, "demonstrations (they keep the rules)"),
    h("option", { value: UNPROMPTED }, "unprompted arrangements (no rules to keep: my habits)"));
  const holder = h("div", { class: "editor-holder" });
  const demoMsg = h("div", { "aria-live": "polite" });
  const list = h("div", { class: "scene-grid", id: "demo-list" });
  const count = h("p", { id: "demo-count" });
  editor = new Editor(holder, env, { counts, words: cfg.place, onChange: (e) => { saveBtn.hidden = !e.complete; } });
  newBtn.addEventListener("click", () => {
    const c = {};
    for (const [cls, inp] of countInputs) c[cls] = Math.max(0, Math.min(20, Number(inp.value) || 0));
    editor.setInventory(c);
    submission = submissionId();
  });
  // One arrangement is stored once, however often Save is pressed (a double click, a retry).
  let submission = submissionId();
  saveBtn.addEventListener("click", async () => {
    saveBtn.disabled = true;
    try {
      await api.call("POST", api.s("/demonstrations"), { phase: savePhase.value, scene: editor.toScene(), submission });
      submission = submissionId();
      msg(demoMsg, "Saved.");
      await refreshDemos(list, count);
      editor.setInventory(editor.counts);
    } catch (e) { msg(demoMsg, errorText(e), "error"); } finally { saveBtn.disabled = false; }
  });
  const file = h("input", { type: "file", accept: ".json,application/json", id: "upload", "aria-label": "upload a scenes file" });
  file.addEventListener("change", async () => {
    const f = file.files[0];
    if (!f) return;
    let data;
    try { data = JSON.parse(await f.text()); } catch (e) { msg(demoMsg, `${f.name}: not valid JSON (${e.message})`, "error"); return; }
    const scenes = Array.isArray(data) ? data : data && Array.isArray(data.scenes) ? data.scenes : [data];
    let ok = 0;
    for (let i = 0; i < scenes.length; i++) {
      try { await api.call("POST", api.s("/demonstrations"), { phase: savePhase.value, scene: scenes[i] }); ok++; } catch (e) {
        msg(demoMsg, `${f.name}, scene ${i}: ${errorText(e)} (${ok} stored before it)`, "error");
        await refreshDemos(list, count);
        return;
      }
    }
    msg(demoMsg, `${f.name}: ${ok} scene${ok === 1 ? "" : "s"} stored.`);
    await refreshDemos(list, count);
  });

  // -- inference ---------------------------------------------------------------------
  // Everyday inference uses the library's default method (bayes: what people meant); the
  // study flow keeps the configured protocol (cfg.inference, the paper's by default).
  const method = h("select", { id: "method", "aria-label": "inference method" },
    h("option", { value: "bayes", selected: true }, "bayes (default)"),
    h("option", { value: "conditional" }, "conditional"),
    h("option", { value: "paper" }, "paper"));
  const lengthFor = (m) => (m === "paper" ? (cfg.inference.max_length || 2) : 3);
  // Each method's own default for negated rules: the bayes and conditional
  // methods' "never touches" rules are on unless unticked, the paper's are off.
  const negationFor = (m) => (m === "paper" ? Boolean(cfg.inference.negation) : true);
  const maxLen = h("select", { id: "max-length", "aria-label": "maximum clause length" }, ...[1, 2, 3].map((n) => h("option", { value: n, selected: n === lengthFor(method.value) }, String(n))));
  const template = h("select", { id: "template", "aria-label": "template" }, ...["paper", "strict", "loose", "free"].map((t) => h("option", { value: t, selected: t === (cfg.inference.template || "paper") }, t)));
  // "free" mixes related classes in one clause, which only the paper's method can judge: hidden for the others.
  const onlyPaper = (m) => {
    const free = template.querySelector("option[value='free']");
    free.hidden = free.disabled = m !== "paper";
    if (free.disabled && template.value === "free") template.value = "paper";
  };
  onlyPaper(method.value);
  method.addEventListener("change", () => { maxLen.value = String(lengthFor(method.value)); negation.checked = negationFor(method.value); onlyPaper(method.value); });
  const negation = h("input", { type: "checkbox", id: "negation", checked: negationFor(method.value) });
  const useUnprompted = h("input", { type: "checkbox", id: "use-unprompted", disabled: true });
  const unpromptedLabel = h("label", { for: "use-unprompted", text: " read my unprompted arrangements (none stored) " });
  onUnprompted = () => {
    useUnprompted.disabled = unpromptedCount === 0;
    if (useUnprompted.disabled) useUnprompted.checked = false;
    unpromptedLabel.textContent = ` read my unprompted arrangements (${unpromptedCount || "none"} stored: habits, not rules) `;
  };
  const inferBtn = h("button", { type: "button", id: "infer" }, "Infer the specification");
  const inferOut = h("div", { id: "infer-out", "aria-live": "polite" });
  const specText = h("textarea", { id: "plan-spec", rows: 6, cols: 60, spellcheck: "false", "aria-label": "specification to plan from" });
  const cancelBtn = h("button", { type: "button", id: "infer-cancel", hidden: true }, "Cancel");
  const inferProgress = h("p", { id: "infer-progress", role: "status" });
  // One run at a time (the server refuses a second one too): the button is
  // off while it runs, the progress is polled, and Cancel stops the run.
  // The first poll comes soon (a bayes run of the examples takes under a second).
  let poll = null;
  let first = null;
  let live = false;
  const tick = async () => {
    try {
      const p = await api.call("GET", api.s("/infer/progress"));
      if (live && p.running) inferProgress.textContent = `Inferring: ${p.stage}${p.total ? ` (${p.done} of ${p.total})` : ""}, ${p.seconds} s so far…`;
    } catch { /* the answer of the run itself says what went wrong */ }
  };
  const running = (on) => {
    live = on;
    inferBtn.disabled = on;
    cancelBtn.hidden = !on;
    cancelBtn.disabled = false;
    clearInterval(poll);
    clearTimeout(first);
    if (!on) { inferProgress.textContent = ""; return; }
    first = setTimeout(tick, 150);
    poll = setInterval(tick, 500);
  };
  cancelBtn.addEventListener("click", async () => {
    cancelBtn.disabled = true;
    try { await api.call("POST", api.s("/infer/cancel")); } catch { /* it had just finished */ }
  });
  inferBtn.addEventListener("click", async () => {
    if (inferBtn.disabled) return;
    running(true);
    msg(inferOut, "Inferring…");
    try {
      const r = await api.call("POST", api.s("/infer"), { method: method.value, max_length: Number(maxLen.value), template: template.value, negation: negation.checked, ...(useUnprompted.checked ? { nonspec: "mine" } : {}) });
      const scored = r.clauses.some((c) => c.confidence !== undefined);
      const table = h("table", { class: "clauses" }, h("tr", {}, h("th", { text: "clause" }), h("th", { text: scored ? "confidence" : "p" }), h("th", { text: "f" })));
      for (const c of r.clauses) table.append(h("tr", {}, h("td", { text: c.clause }), h("td", { text: scored ? Number(c.confidence).toFixed(3) : Number(c.p).toPrecision(3) }), h("td", { text: c.f === null ? "-" : Number(c.f).toFixed(3) })));
      const notes = (r.settings && r.settings.notes) || [];
      inferOut.replaceChildren(
        h("p", { text: `${r.clauses.length} clauses kept of ${r.candidates} candidates (${sourceText(r.nonspec_source)}).` }),
        // what the method says about its own result (rules it could not check on whole arrangements, say)
        ...(notes.length ? [h("ul", { id: "infer-notes" }, ...notes.map((n) => h("li", { text: n })))] : []),
        h("pre", { id: "spec-out", text: r.spec || "(empty: no rule was found)" }),
        h("ol", { id: "english-out" }, ...r.english.map((t) => h("li", { text: t }))),
        ...(r.clauses.length ? [table] : []), ...habits(r.preferences || []));
      specText.value = r.spec;
    } catch (e) {
      const cancelled = e instanceof ApiError && e.detail && e.detail[0] && e.detail[0].type === "cancelled";
      msg(inferOut, cancelled ? "Inference cancelled: nothing was stored." : errorText(e), cancelled ? "" : "error");
    } finally { running(false); }
  });

  // -- planning ------------------------------------------------------------------------
  const planCount = h("input", { type: "number", min: 1, max: cfg.limits.max_plan_count || 10, value: 3, id: "plan-count", "aria-label": "number of arrangements" });
  const planBtn = h("button", { type: "button", id: "plan" }, "Plan arrangements");
  const planOut = h("div", { id: "plan-out", "aria-live": "polite" });
  planBtn.addEventListener("click", async () => {
    msg(planOut, "Planning…");
    try {
      const r = await api.call("POST", api.s("/plan"), { spec: specText.value, objects: inventoryScene(), count: Number(planCount.value) || 1 });
      const grid = h("div", { class: "scene-grid" });
      r.scenes.forEach((s, i) => drawScene(grid, s, env, { label: `planned arrangement ${i + 1}`, width: 200 }));
      const why = [];
      if (r.status === "infeasible") {
        // The conflicting clauses (the planner's core), in the server's English.
        why.push(r.core.length
          ? h("p", { text: `These ${r.core.length === 1 ? "rule cannot hold" : `${r.core.length} rules cannot all hold together`} with these objects:` })
          : h("p", { text: "The objects do not fit on the table, whatever the rules." }));
        if (r.core.length) {
          why.push(h("ul", { id: "plan-core" }, ...r.core.map((c, i) => h("li", {}, h("code", { text: c }), ` ${r.core_english[i]}.`))));
        }
        if (r.core_minimal === false) why.push(h("p", { text: "(Some of these may not be needed for the conflict: the planner ran out of time making the list shorter.)" }));
      }
      // Classes the rules name and the editor's objects lack (an uploaded file's, say): the plan shows nothing of those rules.
      const absent = r.absent_classes || [];
      if (absent.length) {
        why.push(h("p", { class: "error", id: "plan-absent", text: `The specification names ${absent.join(", ")}, of which the editor has no object: these arrangements show nothing of its rules about ${absent.length === 1 ? "that class" : "those classes"}.` }));
      }
      planOut.replaceChildren(h("p", { text: `status: ${r.status}; ${r.scenes.length} arrangement${r.scenes.length === 1 ? "" : "s"} (objects as in the editor)` }), ...why, grid);
    } catch (e) { msg(planOut, errorText(e), "error"); }
  });

  // -- download ------------------------------------------------------------------------
  const dlAll = h("button", { type: "button", id: "download" }, "Download everything (JSON)");
  dlAll.addEventListener("click", async () => { download(`parcc-session-${api.session.id}.json`, await api.call("GET", api.s("/export"))); });
  const dlScenes = h("button", { type: "button", id: "download-scenes" }, "Download the demonstrations as a scenes file");
  dlScenes.addEventListener("click", async () => {
    const demos = await api.call("GET", api.s("/demonstrations"));
    download(`parcc-demonstrations-${api.session.id}.json`, { scenes: demos.filter((d) => d.phase !== UNPROMPTED).map((d) => d.scene) });
  });

  main.replaceChildren(
    h("h1", { text: "parcc workbench" }),
    h("section", { class: "panel" }, h("h2", { text: "Demonstrations" }),
      h("p", {}, ...countInputs.flatMap(([c, inp]) => [h("label", { for: inp.id, text: ` ${classLabel(env, c)} ` }), inp]), " ", newBtn),
      holder, h("p", {}, h("label", { for: "save-phase", text: "Save or upload as " }), savePhase, " ", saveBtn),
      h("p", {}, h("label", { for: "upload", text: "Or upload a scenes file: " }), file), demoMsg, count, list),
    h("section", { class: "panel" }, h("h2", { text: "Inference" }),
      h("p", {}, h("label", { for: "method", text: "method " }), method, h("label", { for: "max-length", text: " max clause length " }), maxLen, h("label", { for: "template", text: " template " }), template,
        " ", negation, h("label", { for: "negation", text: " negated rules (\"never …\") " }),
        " ", useUnprompted, unpromptedLabel, inferBtn, " ", cancelBtn), inferProgress, inferOut),
    h("section", { class: "panel" }, h("h2", { text: "Planning" }), h("p", { text: "The specification to follow (edit it freely):" }), specText,
      h("p", {}, h("label", { for: "plan-count", text: "arrangements " }), planCount, " ", planBtn), planOut),
    h("section", { class: "panel" }, h("h2", { text: "Download" }), dlAll, " ", dlScenes));
  await refreshDemos(list, count);
}

start();
