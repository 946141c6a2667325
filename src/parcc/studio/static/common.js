// Shared by the study and the workbench: API calls, DOM helpers, the
// specification builder.  All text from people or the server is put in the
// page with textContent (never as markup), so it shows as typed.

// Every 4xx of the API has one shape: {"detail": [{"loc", "msg", "type"}]},
// where each msg names its own place, so the messages are shown as they are.
function messages(detail) {
  if (Array.isArray(detail)) return detail.map((d) => (d && d.msg !== undefined ? String(d.msg) : JSON.stringify(d))).join("; ");
  return typeof detail === "string" ? detail : JSON.stringify(detail);
}

export class ApiError extends Error {
  constructor(status, detail) {
    super(messages(detail));
    this.status = status;
    this.detail = detail;
  }
}

export class Api {
  constructor(session = null) {
    this.session = session; // {id, token}
  }

  async call(method, path, body = undefined) {
    const headers = { Accept: "application/json" };
    if (body !== undefined) headers["Content-Type"] = "application/json";
    if (this.session) headers.Authorization = `Bearer ${this.session.token}`;
    const res = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
    const text = await res.text();
    let data = null;
    try { data = text ? JSON.parse(text) : null; } catch { data = text; }
    if (!res.ok) throw new ApiError(res.status, data && data.detail !== undefined ? data.detail : data);
    return data;
  }

  s(path) { return `/api/sessions/${encodeURIComponent(this.session.id)}${path}`; }
  config() { return this.call("GET", "/api/config"); }
  validate(spec, classes) { return this.call("POST", "/api/validate", { spec, classes }); }
}

export function h(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === null || v === undefined || v === false) continue;
    if (k === "text") e.textContent = v;
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? "" : String(v));
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return e;
}

export function errorText(err) {
  if (err instanceof ApiError) {
    return String(err.message);
  }
  return String(err && err.message ? err.message : err);
}

// A client-generated id of one submission: sent again (a retry, a double
// click), the server answers as the first time and stores nothing.
export function submissionId() {
  const bytes = new Uint8Array(16);
  crypto.getRandomValues(bytes);
  return Array.from(bytes, (x) => x.toString(16).padStart(2, "0")).join("");
}

export function debounce(fn, ms) {
  let t = null;
  return (...args) => { clearTimeout(t); t = setTimeout(() => fn(...args), ms); };
}

export function download(name, data, type = "application/json") {
  const blob = new Blob([typeof data === "string" ? data : JSON.stringify(data, null, 1)], { type });
  const a = h("a", { href: URL.createObjectURL(blob), download: name });
  document.body.append(a);
  a.click();
  setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
}

// A specification editor: a clause builder (menus with live English) and a
// text box with live validation.  ``value()`` is the text of the active mode.
// ``phrases`` is the server's table (``/api/config``, from parcc.logic.nl):
// the menus word the relations as the live English does.
// Nothing typed is lost: switching to the menus loads them from valid typed
// text; switching back puts the menus' rules in the text box only when the
// box holds nothing of the participant's own, and otherwise asks.
const LITERAL = /^(!?)(DR|EC)_([NSEW])\(([^,()\s]+), ([^,()\s]+)\)$/;
export class SpecInput {
  constructor(container, api, classes, phrases, { onChange = () => {}, negation = true } = {}) {
    this.api = api;
    this.classes = classes;
    this.phrases = phrases;
    this.onChange = onChange;
    this.negation = negation;
    this.mode = "builder";
    this.valid = true;
    this.result = null; // the last answer of /api/validate for the active mode
    this.clauses = [];
    this.typed = false; // the text box holds the participant's own typing
    this.edited = false; // the menus changed since they were last shown
    const tabs = h("div", { class: "tabs", role: "tablist" },
      this.bBtn = h("button", { type: "button", role: "tab", "aria-selected": "true", onclick: () => this.setMode("builder") }, "Build with menus"),
      this.tBtn = h("button", { type: "button", role: "tab", "aria-selected": "false", onclick: () => this.setMode("text") }, "Type the text"));
    this.builder = h("div", { class: "builder" });
    this.text = h("textarea", { rows: 8, cols: 60, spellcheck: "false", "aria-label": "specification text", class: "spec-text", hidden: true });
    this.text.addEventListener("input", () => { this.typed = true; this.notice.replaceChildren(); });
    this.text.addEventListener("input", debounce(() => this.check(), 250));
    this.notice = h("div", { class: "spec-notice", role: "status" });
    this.out = h("div", { class: "spec-feedback", "aria-live": "polite" });
    container.append(tabs, this.notice, this.builder, this.text, this.out);
    this.renderBuilder();
    this.check();
  }

  setMode(mode) {
    if (mode === this.mode) return;
    this.notice.replaceChildren();
    this.mode = mode;
    if (mode === "text") this.toText(); else this.toBuilder();
    this.builder.hidden = mode !== "builder";
    this.text.hidden = mode !== "text";
    this.bBtn.setAttribute("aria-selected", String(mode === "builder"));
    this.tBtn.setAttribute("aria-selected", String(mode === "text"));
    this.check();
  }

  // From the menus to the text box.
  toText() {
    const rules = this.builderText();
    if (!this.typed || !this.text.value.trim()) { this.text.value = rules; this.typed = false; return; }
    if (!this.edited || rules === this.loaded) return; // the text is what the menus were loaded from
    // The participant's own text and changed menus: keep the text, and ask.
    this.notice.replaceChildren(h("p", { class: "hint", text: "Your typed text is kept. The menus now hold different rules:" }),
      h("pre", { class: "menu-rules", text: rules || "(no rules)" }),
      h("button", { type: "button", class: "replace-text", onclick: () => {
        this.text.value = rules; this.typed = false; this.notice.replaceChildren(); this.check();
      } }, "Replace my text with the menus' rules"));
  }

  // From the text box to the menus: valid typed text is loaded into them.
  async toBuilder() {
    this.edited = false;
    const typed = this.text.value;
    if (!this.typed || !typed.trim()) return;
    let res = this.result && this.result.text === typed ? this.result : null;
    if (!res) { try { res = await this.api.validate(typed, this.classes); } catch { res = null; } }
    if (this.mode !== "builder" || this.edited || this.text.value !== typed) return; // moved on meanwhile
    const text = res && res.ok ? res.spec : null;
    const clauses = text === null ? null : this.parse(text);
    if (clauses) { this.clauses = clauses; this.loaded = this.builderText(); this.renderBuilder(); this.check(); return; }
    this.loaded = null;
    this.notice.replaceChildren(h("p", { class: "hint", text: text === null
      ? "The menus cannot show your typed text until it is a valid specification. Your text is kept under \"Type the text\"."
      : "The menus cannot show every rule of your typed text (a class they do not list). Your text is kept under \"Type the text\"." }));
  }

  // Canonical text (the server's) as the menus' clauses, or null.
  parse(text) {
    const clauses = [];
    for (const line of text.split("\n")) {
      if (!line.trim()) continue;
      const clause = [];
      for (const part of line.split(" | ")) {
        const m = LITERAL.exec(part.trim());
        if (!m || !this.classes.includes(m[4]) || !this.classes.includes(m[5])) return null;
        if (m[1] && !this.negation) return null;
        clause.push({ neg: m[1] === "!", rel: m[2], dir: m[3], a: m[4], b: m[5] });
      }
      clauses.push(clause);
    }
    return clauses;
  }

  // A change made with the menus.
  change() { this.edited = true; this.renderBuilder(); this.check(); }

  builderText() {
    return this.clauses.map((c) => c.map((l) => `${l.neg ? "!" : ""}${l.rel}_${l.dir}(${l.a}, ${l.b})`).join(" | ")).join("\n");
  }

  // The menus loaded from typed text and not changed since say what the
  // text says: the participant's own text (comments, layout) is the value.
  value() {
    if (this.mode !== "builder") return this.text.value;
    const rules = this.builderText();
    return this.typed && !this.edited && this.loaded === rules && this.text.value.trim() ? this.text.value : rules;
  }

  // The participant's typed text when it is not the value (the menus were
  // changed after it), so that an answer can keep it; otherwise null.
  typedText() {
    return this.typed && this.text.value.trim() && this.text.value !== this.value() ? this.text.value : null;
  }

  select(options, value, label, onchange) {
    const s = h("select", { "aria-label": label, onchange: (e) => onchange(e.target.value) });
    for (const [v, t] of options) s.append(h("option", { value: v, selected: v === value }, t));
    return s;
  }

  renderBuilder() {
    this.builder.replaceChildren();
    const cls = this.classes.map((c) => [c, c]);
    // A negated relation is a menu entry of its own ("!DR"), worded by the server.
    const rels = Object.entries(this.phrases.relations).filter(([r]) => this.negation || !r.startsWith("!"));
    const dirs = Object.entries(this.phrases.directions);
    this.clauses.forEach((clause, ci) => {
      const row = h("div", { class: "clause" }, h("span", { class: "clause-no", text: `Rule ${ci + 1}:` }));
      clause.forEach((lit, li) => {
        const set = (k) => (v) => { lit[k] = v; this.change(); };
        const box = h("span", { class: "literal" });
        if (li > 0) box.append(h("span", { class: "or", text: " or " }));
        const setRel = (v) => { lit.neg = v.startsWith("!"); lit.rel = v.replace("!", ""); this.change(); };
        box.append(
          this.select(cls, lit.a, `rule ${ci + 1} part ${li + 1}: class`, set("a")),
          this.select(rels, `${lit.neg ? "!" : ""}${lit.rel}`, `rule ${ci + 1} part ${li + 1}: relation`, setRel),
          this.select(dirs, lit.dir, `rule ${ci + 1} part ${li + 1}: direction`, set("dir")),
          this.select(cls, lit.b, `rule ${ci + 1} part ${li + 1}: other class`, set("b")),
          h("button", { type: "button", class: "small", "aria-label": `remove rule ${ci + 1} part ${li + 1}`, onclick: () => { clause.splice(li, 1); if (!clause.length) this.clauses.splice(ci, 1); this.change(); } }, "×"));
        row.append(box);
      });
      row.append(h("button", { type: "button", class: "small", onclick: () => { clause.push({ ...clause[clause.length - 1] }); this.change(); } }, "or …"));
      this.builder.append(row);
    });
    this.builder.append(h("button", { type: "button", class: "add-rule", onclick: () => {
      this.clauses.push([{ neg: false, rel: "DR", dir: "N", a: this.classes[0], b: this.classes[this.classes.length > 1 ? 1 : 0] }]);
      this.change();
    } }, "Add a rule"));
  }

  async check() {
    const text = this.value();
    let res;
    try { res = await this.api.validate(text, this.classes); } catch (e) { this.show(false, [errorText(e)]); return; }
    if (text !== this.value()) return; // a newer check is on its way
    this.result = { ...res, text };
    if (res.ok) {
      const lines = res.english.length ? res.english.map((t, i) => `${i + 1}. ${t}.`) : ["(no rules yet: any arrangement would do)"];
      this.show(true, lines.concat(res.warnings.map((w) => `Warning: ${w}`)));
    } else {
      const e = res.error;
      this.show(false, [`Line ${e.line}, column ${e.column}: ${e.message}`]);
    }
  }

  show(ok, lines) {
    this.valid = ok;
    this.out.replaceChildren(...lines.map((t) => h("p", { class: ok ? "english" : "error", text: t })));
    this.onChange(this);
  }
}
