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
export class SpecInput {
  constructor(container, api, classes, phrases, { onChange = () => {}, negation = true } = {}) {
    this.api = api;
    this.classes = classes;
    this.phrases = phrases;
    this.onChange = onChange;
    this.negation = negation;
    this.mode = "builder";
    this.valid = true;
    this.clauses = [];
    const tabs = h("div", { class: "tabs", role: "tablist" },
      this.bBtn = h("button", { type: "button", role: "tab", "aria-selected": "true", onclick: () => this.setMode("builder") }, "Build with menus"),
      this.tBtn = h("button", { type: "button", role: "tab", "aria-selected": "false", onclick: () => this.setMode("text") }, "Type the text"));
    this.builder = h("div", { class: "builder" });
    this.text = h("textarea", { rows: 8, cols: 60, spellcheck: "false", "aria-label": "specification text", class: "spec-text", hidden: true });
    this.text.addEventListener("input", debounce(() => this.check(), 250));
    this.out = h("div", { class: "spec-feedback", "aria-live": "polite" });
    container.append(tabs, this.builder, this.text, this.out);
    this.renderBuilder();
    this.check();
  }

  setMode(mode) {
    if (mode === "text" && this.mode === "builder") this.text.value = this.builderText();
    this.mode = mode;
    this.builder.hidden = mode !== "builder";
    this.text.hidden = mode !== "text";
    this.bBtn.setAttribute("aria-selected", String(mode === "builder"));
    this.tBtn.setAttribute("aria-selected", String(mode === "text"));
    this.check();
  }

  builderText() {
    return this.clauses.map((c) => c.map((l) => `${l.neg ? "!" : ""}${l.rel}_${l.dir}(${l.a}, ${l.b})`).join(" | ")).join("\n");
  }

  value() { return this.mode === "builder" ? this.builderText() : this.text.value; }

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
        const set = (k) => (v) => { lit[k] = v; this.renderBuilder(); this.check(); };
        const box = h("span", { class: "literal" });
        if (li > 0) box.append(h("span", { class: "or", text: " or " }));
        const setRel = (v) => { lit.neg = v.startsWith("!"); lit.rel = v.replace("!", ""); this.renderBuilder(); this.check(); };
        box.append(
          this.select(cls, lit.a, `rule ${ci + 1} part ${li + 1}: class`, set("a")),
          this.select(rels, `${lit.neg ? "!" : ""}${lit.rel}`, `rule ${ci + 1} part ${li + 1}: relation`, setRel),
          this.select(dirs, lit.dir, `rule ${ci + 1} part ${li + 1}: direction`, set("dir")),
          this.select(cls, lit.b, `rule ${ci + 1} part ${li + 1}: other class`, set("b")),
          h("button", { type: "button", class: "small", "aria-label": `remove rule ${ci + 1} part ${li + 1}`, onclick: () => { clause.splice(li, 1); if (!clause.length) this.clauses.splice(ci, 1); this.renderBuilder(); this.check(); } }, "×"));
        row.append(box);
      });
      row.append(h("button", { type: "button", class: "small", onclick: () => { clause.push({ ...clause[clause.length - 1] }); this.renderBuilder(); this.check(); } }, "or …"));
      this.builder.append(row);
    });
    this.builder.append(h("button", { type: "button", class: "add-rule", onclick: () => {
      this.clauses.push([{ neg: false, rel: "DR", dir: "N", a: this.classes[0], b: this.classes[this.classes.length > 1 ? 1 : 0] }]);
      this.renderBuilder(); this.check();
    } }, "Add a rule"));
  }

  async check() {
    const text = this.value();
    let res;
    try { res = await this.api.validate(text, this.classes); } catch (e) { this.show(false, [errorText(e)]); return; }
    if (text !== this.value()) return; // a newer check is on its way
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
