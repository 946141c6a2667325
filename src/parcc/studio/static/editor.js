// The arrangement editor: a table (the scene's space), fixed objects (the box's
// walls) and movable objects waiting beside the table.  Objects move by drag
// and drop (pointer events) or with the keyboard, and snap to the grid.
// Coordinates are the scene's own (y-up): the SVG group is flipped, so that
// the geometry written to the server is exactly what is drawn.
// Participant text never reaches this file; labels come from the config and
// are set with textContent / setAttribute only.

const SVG = "http://www.w3.org/2000/svg";
const EPS = 1e-6;

function el(name, attrs = {}, parent = null) {
  const e = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
  if (parent) parent.appendChild(e);
  return e;
}

const PATTERNS = {
  horizontal: [[0, 0.3, 0.6, 0.3]],
  vertical: [[0.3, 0, 0.3, 0.6]],
  diagonal: [[0, 0, 0.6, 0.6], [-0.3, 0.3, 0.3, 0.9], [0.3, -0.3, 0.9, 0.3]],
  cross: [[0, 0.3, 0.6, 0.3], [0.3, 0, 0.3, 0.6]],
};

let uid = 0;

// Classes the config does not have (an uploaded file's): a colour and a pattern of their own, the same
// for a class in every picture (read from its name), so that they are told apart from each other and
// from the walls.
const OTHER_COLOURS = ["#e69f00", "#56b4e9", "#009e73", "#f0e442", "#0072b2", "#d55e00", "#cc79a7", "#999933"];
const OTHER_PATTERNS = ["diagonal", "horizontal", "vertical", "cross", "dots", "none"];
function otherStyle(cls) {
  let n = 0;
  for (const ch of cls) n = (n * 31 + ch.codePointAt(0)) >>> 0;
  return { colour: OTHER_COLOURS[n % OTHER_COLOURS.length],
    pattern: OTHER_PATTERNS[Math.floor(n / OTHER_COLOURS.length) % OTHER_PATTERNS.length] };
}

// <defs> with one <pattern> per class: colour plus a line pattern, so that
// classes can be told apart without colour vision.  ``others``: classes not in
// the config, each [pattern id, class].
function addDefs(svg, env, prefix, others = []) {
  const defs = el("defs", {}, svg);
  const styles = [...Object.entries(env.classes).map(([cls, c]) => [`${prefix}-${cls}`, c]),
    ...others.map(([id, cls]) => [id, otherStyle(cls)])];
  for (const [id, c] of styles) {
    const p = el("pattern", { id, width: 0.6, height: 0.6, patternUnits: "userSpaceOnUse" }, defs);
    el("rect", { x: 0, y: 0, width: 0.6, height: 0.6, fill: c.colour }, p);
    for (const [x1, y1, x2, y2] of PATTERNS[c.pattern] || []) {
      el("line", { x1, y1, x2, y2, stroke: "rgba(255,255,255,0.75)", "stroke-width": 0.14 }, p);
    }
    if (c.pattern === "dots") el("circle", { cx: 0.3, cy: 0.3, r: 0.1, fill: "rgba(255,255,255,0.8)" }, p);
  }
  return defs;
}

// A small sample of a class's colour and pattern, for legends.
export function swatch(env, cls) {
  const prefix = `sw${++uid}`;
  const svg = el("svg", { viewBox: "0 0 2 1.2", width: 30, height: 18, class: "swatch", "aria-hidden": "true" });
  const id = env.classes[cls] ? `${prefix}-${cls}` : `${prefix}-other`;
  addDefs(svg, env, prefix, env.classes[cls] ? [] : [[id, cls]]);
  el("rect", { x: 0.05, y: 0.05, width: 1.9, height: 1.1, fill: `url(#${id})`, stroke: "#222", "stroke-width": 0.06 }, svg);
  return svg;
}

export function classLabel(env, cls) {
  const c = env.classes[cls];
  return c ? `${c.label} (${cls})` : cls;
}

function fixedFill(env) {
  return (env.appearance && env.appearance.fixed) || "#5a5a5a";
}

// A static drawing of one scene (D_I, planned arrangements, thumbnails).
export function drawScene(container, scene, env, { label = "arrangement", width = 260 } = {}) {
  const prefix = `pv${++uid}`;
  const sp = scene.space;
  const svg = el("svg", { viewBox: `${sp.xmin} ${-sp.ymax} ${sp.xmax - sp.xmin} ${sp.ymax - sp.ymin}`, width, role: "img", class: "scene" });
  const title = el("title", {}, svg);
  title.textContent = label;
  const others = [...new Set(scene.objects.filter((o) => !o.fixed && !env.classes[o.class]).map((o) => o.class))]
    .map((cls, i) => [`${prefix}-other${i}`, cls]);
  addDefs(svg, env, prefix, others);
  const otherId = new Map(others.map(([id, cls]) => [cls, id]));
  const g = el("g", { transform: "scale(1,-1)" }, svg);
  el("rect", { x: sp.xmin, y: sp.ymin, width: sp.xmax - sp.xmin, height: sp.ymax - sp.ymin, fill: (env.appearance && env.appearance.table) || "#a0522d" }, g);
  for (const o of scene.objects) {
    const fill = o.fixed ? fixedFill(env) : `url(#${env.classes[o.class] ? `${prefix}-${o.class}` : otherId.get(o.class)})`;
    const r = el("rect", { x: o.x - o.width / 2, y: o.y - o.height / 2, width: o.width, height: o.height, fill, stroke: "#222", "stroke-width": 0.08 }, g);
    // the class on hover, whatever its colour
    el("title", {}, r).textContent = classLabel(env, o.class);
  }
  container.appendChild(svg);
  return svg;
}

export function randomCounts(env) {
  const counts = {};
  for (const [cls, c] of Object.entries(env.classes)) counts[cls] = c.min + Math.floor(Math.random() * (c.max - c.min + 1));
  return counts;
}

// An object's place in words, as parcc.logic.nl.describe_place says it (with
// the served PLACE_WORDS): in or outside the area the fixed objects enclose,
// and the objects in contact with it (EC in any direction, within the tolerance).
function placeWords(o, all, env, words, names) {
  const t = env.tolerance || 0;
  const parts = [];
  const fixed = all.filter((b) => b.fixed);
  if (env.enclosure && fixed.length && !o.fixed) {
    const x0 = Math.min(...fixed.map((f) => f.x)), x1 = Math.max(...fixed.map((f) => f.x + f.w));
    const y0 = Math.min(...fixed.map((f) => f.y)), y1 = Math.max(...fixed.map((f) => f.y + f.h));
    const inside = o.x >= x0 - t && o.x + o.w <= x1 + t && o.y >= y0 - t && o.y + o.h <= y1 + t;
    parts.push(words[inside ? "inside" : "outside"].replace("{enclosure}", env.enclosure));
  }
  const ox = (a, b) => Math.min(a.x + a.w, b.x + b.w) - Math.max(a.x, b.x);
  const oy = (a, b) => Math.min(a.y + a.h, b.y + b.h) - Math.max(a.y, b.y);
  const contacts = all.filter((b) => b !== o && (
    ((Math.abs(o.y - (b.y + b.h)) <= t || Math.abs(o.y + o.h - b.y) <= t) && ox(o, b) > t) ||
    ((Math.abs(o.x - (b.x + b.w)) <= t || Math.abs(o.x + o.w - b.x) <= t) && oy(o, b) > t))).map(names);
  if (contacts.length) {
    const list = contacts.length === 1 ? contacts[0] : `${contacts.slice(0, -1).join(", ")} ${words.and} ${contacts[contacts.length - 1]}`;
    parts.push(words.contacts.replace("{things}", list));
  }
  return parts.join(", ");
}

export class Editor {
  constructor(container, env, { counts = null, onChange = () => {}, words = null } = {}) {
    this.env = env;
    this.onChange = onChange;
    this.words = words; // PLACE_WORDS from /api/config (none: no place in the labels)
    this.container = container;
    this.grid = env.grid || 1;
    this.root = document.createElement("div");
    this.root.className = "editor";
    container.appendChild(this.root);
    this.live = document.createElement("p");
    this.live.className = "sr-only";
    this.live.setAttribute("aria-live", "polite");
    this.status = document.createElement("p");
    this.status.className = "editor-status";
    // Shown, not only spoken: why a drop or a move was refused.
    this.message = document.createElement("p");
    this.message.className = "editor-message";
    this.message.setAttribute("role", "status");
    this.setInventory(counts || randomCounts(env));
  }

  // New objects, all waiting beside the table.
  setInventory(counts) {
    this.counts = { ...counts };
    const env = this.env, sp = env.space;
    this.objects = [];
    let trayX = sp.xmax + 1;
    let tallest = sp.ymax - sp.ymin;
    for (const [cls, c] of Object.entries(env.classes)) {
      const n = counts[cls] || 0;
      for (let i = 0; i < n; i++) {
        const home = { x: trayX, y: sp.ymax - (i + 1) * (c.height + 1) };
        this.objects.push({ id: `${cls}${i}`, cls, w: c.width, h: c.height, x: home.x, y: home.y, home, onTable: false });
        tallest = Math.max(tallest, (i + 1) * (c.height + 1) + 1);
      }
      if (n) trayX += c.width + 1;
    }
    this.fixed = env.fixed.map((o) => ({ id: o.id, cls: o.class, w: o.width, h: o.height, x: o.x - o.width / 2, y: o.y - o.height / 2, fixed: true }));
    this.view = { x0: sp.xmin - 0.5, x1: Math.max(trayX, sp.xmax + 1) + 0.5, y0: sp.ymax - tallest - 0.5, y1: sp.ymax + 0.5 };
    this.render();
  }

  // Show a stored scene (everyday mode): its movable objects on the table.
  loadScene(scene) {
    const counts = {};
    for (const o of scene.objects) if (!o.fixed) counts[o.class] = (counts[o.class] || 0) + 1;
    this.setInventory(counts);
    const seen = {};
    for (const o of scene.objects) {
      if (o.fixed) continue;
      const k = seen[o.class] = (seen[o.class] || 0);
      seen[o.class]++;
      const obj = this.objects.find((b) => b.id === `${o.class}${k}`);
      if (obj) { obj.x = o.x - o.width / 2; obj.y = o.y - o.height / 2; obj.onTable = this.inside(obj); }
    }
    this.render();
  }

  get complete() {
    return this.objects.length > 0 && this.objects.every((o) => o.onTable);
  }

  toScene() {
    const env = this.env;
    return {
      space: env.space,
      tolerance: env.tolerance,
      objects: env.fixed.map((o) => ({ ...o, fixed: true })).concat(
        this.objects.map((o) => ({ id: o.id, class: o.cls, x: o.x + o.w / 2, y: o.y + o.h / 2, width: o.w, height: o.h }))),
    };
  }

  inside(o, x = o.x, y = o.y) {
    const sp = this.env.space;
    return x >= sp.xmin - EPS && y >= sp.ymin - EPS && x + o.w <= sp.xmax + EPS && y + o.h <= sp.ymax + EPS;
  }

  collides(o, x, y) {
    const others = this.fixed.concat(this.objects.filter((b) => b !== o && b.onTable));
    return others.some((b) => Math.min(x + o.w, b.x + b.w) - Math.max(x, b.x) > EPS && Math.min(y + o.h, b.y + b.h) - Math.max(y, b.y) > EPS);
  }

  snap(v, origin) {
    return origin + Math.round((v - origin) / this.grid) * this.grid;
  }

  clampToTable(o, x, y) {
    const sp = this.env.space;
    return [Math.min(Math.max(x, sp.xmin), sp.xmax - o.w), Math.min(Math.max(y, sp.ymin), sp.ymax - o.h)];
  }

  // The first free grid place on the table, scanning from the north-west.
  freeSpot(o) {
    const sp = this.env.space;
    for (let y = sp.ymax - o.h; y >= sp.ymin - EPS; y -= this.grid) {
      for (let x = sp.xmin; x + o.w <= sp.xmax + EPS; x += this.grid) {
        if (!this.collides(o, x, y)) return [x, y];
      }
    }
    return null;
  }

  // "red 1" (movable, by class label and number) or "the south wall" (fixed, environment.fixed_labels).
  nameOf(o) {
    if (o.fixed) return (this.env.fixed_labels || {})[o.cls] || o.cls;
    return `${this.env.classes[o.cls].label} ${Number(o.id.slice(o.cls.length)) + 1}`;
  }

  // The words of the object's place alone (parcc.logic.nl.PLACE_WORDS), or "".
  whereIs(o) {
    if (!this.words || !o.onTable) return "";
    const all = this.fixed.concat(this.objects.filter((b) => b.onTable));
    return placeWords(o, all, this.env, this.words, (b) => this.nameOf(b));
  }

  describe(o) {
    const name = this.nameOf(o);
    if (!o.onTable) return `${name}, beside the table. Press Enter to put it on the table.`;
    const where = this.whereIs(o);
    return `${name}, on the table${where ? `, ${where}` : ""}. Arrow keys move it; Escape puts it back beside the table.`;
  }

  say(text, { shown = false } = {}) {
    this.live.textContent = text;
    this.message.textContent = shown ? text : "";
  }

  place(o, x, y) {
    o.x = x; o.y = y;
    o.onTable = this.inside(o);
    this.relabel();
    this.changed();
  }

  toHome(o) {
    o.x = o.home.x; o.y = o.home.y; o.onTable = false;
    this.relabel();
    this.changed();
  }

  // A move changes what the others touch too: every label is said again.
  relabel() {
    for (const b of this.objects) this.update(b);
  }

  changed() {
    const on = this.objects.filter((o) => o.onTable).length;
    this.status.textContent = `${on} of ${this.objects.length} objects on the table`;
    this.onChange(this);
  }

  render() {
    const env = this.env, sp = env.space, v = this.view;
    this.root.replaceChildren();
    const prefix = `ed${++uid}`;
    this.prefix = prefix;
    const svg = el("svg", { viewBox: `${v.x0} ${-v.y1} ${v.x1 - v.x0} ${v.y1 - v.y0}`, class: "editor-svg", role: "application", "aria-label": "the table and the objects to arrange" });
    this.svg = svg;
    addDefs(svg, env, prefix);
    const g = el("g", { transform: "scale(1,-1)" }, svg);
    this.g = g;
    el("rect", { x: v.x0, y: v.y0, width: v.x1 - v.x0, height: v.y1 - v.y0, fill: (env.appearance && env.appearance.background) || "#f4f1ea" }, g);
    el("rect", { x: sp.xmin, y: sp.ymin, width: sp.xmax - sp.xmin, height: sp.ymax - sp.ymin, fill: (env.appearance && env.appearance.table) || "#a0522d", class: "table" }, g);
    const gridG = el("g", { class: "grid" }, g);
    for (let x = sp.xmin + this.grid; x < sp.xmax - EPS; x += this.grid) el("line", { x1: x, y1: sp.ymin, x2: x, y2: sp.ymax }, gridG);
    for (let y = sp.ymin + this.grid; y < sp.ymax - EPS; y += this.grid) el("line", { x1: sp.xmin, y1: y, x2: sp.xmax, y2: y }, gridG);
    for (const f of this.fixed) el("rect", { x: f.x, y: f.y, width: f.w, height: f.h, fill: fixedFill(env), class: "fixed" }, g);
    for (const o of this.objects) {
      const node = el("g", { class: "obj", tabindex: 0, role: "button", "data-id": o.id, "data-class": o.cls }, g);
      o.rect = el("rect", { width: o.w, height: o.h, fill: `url(#${prefix}-${o.cls})`, stroke: "#222", "stroke-width": 0.1 }, node);
      o.node = node;
      this.update(o);
      this.bind(o);
    }
    this.root.append(svg, this.status, this.message, this.live);
    this.changed();
  }

  update(o) {
    o.rect.setAttribute("x", o.x);
    o.rect.setAttribute("y", o.y);
    o.node.setAttribute("aria-label", this.describe(o));
    o.node.classList.toggle("on-table", o.onTable);
  }

  worldPoint(evt) {
    const pt = this.svg.createSVGPoint();
    pt.x = evt.clientX; pt.y = evt.clientY;
    return pt.matrixTransform(this.g.getScreenCTM().inverse());
  }

  bind(o) {
    const node = o.node;
    let drag = null;
    node.addEventListener("pointerdown", (evt) => {
      evt.preventDefault();
      // On top while dragging; moved in the DOM *before* capturing the
      // pointer, because moving a node releases its capture.  Its place is
      // given back on the drop, so that the tab order never changes.
      const after = node.nextSibling;
      this.g.appendChild(node);
      node.setPointerCapture(evt.pointerId);
      const p = this.worldPoint(evt);
      drag = { dx: p.x - o.x, dy: p.y - o.y, from: [o.x, o.y, o.onTable], after };
      node.classList.add("dragging");
      node.focus({ preventScroll: true });
    });
    node.addEventListener("pointermove", (evt) => {
      if (!drag) return;
      const p = this.worldPoint(evt);
      o.x = p.x - drag.dx; o.y = p.y - drag.dy;
      o.rect.setAttribute("x", o.x);
      o.rect.setAttribute("y", o.y);
    });
    const end = (evt) => {
      if (!drag) return;
      const from = drag.from;
      if (drag.after && drag.after.parentNode === this.g) this.g.insertBefore(node, drag.after);
      drag = null;
      node.classList.remove("dragging");
      node.focus({ preventScroll: true });
      const sp = this.env.space;
      const cx = o.x + o.w / 2, cy = o.y + o.h / 2;
      if (cx < sp.xmin || cx > sp.xmax || cy < sp.ymin || cy > sp.ymax) {
        this.toHome(o);
        this.say(`${this.nameOf(o)} is back beside the table.`);
        return;
      }
      let [x, y] = this.clampToTable(o, this.snap(o.x, sp.xmin), this.snap(o.y, sp.ymin));
      if (this.collides(o, x, y)) {
        // Objects are solid: a drop onto another object is undone.
        if (from[2]) this.place(o, from[0], from[1]); else this.toHome(o);
        this.say(`That place is taken: objects cannot overlap. ${this.nameOf(o)} went back ${from[2] ? "to where it was" : "beside the table"}.`, { shown: true });
        return;
      }
      this.place(o, x, y);
      this.say(this.describe(o));
    };
    node.addEventListener("pointerup", end);
    node.addEventListener("pointercancel", end);
    node.addEventListener("keydown", (evt) => this.key(o, evt));
  }

  key(o, evt) {
    const steps = { ArrowUp: [0, 1], ArrowDown: [0, -1], ArrowLeft: [-1, 0], ArrowRight: [1, 0] };
    if (evt.key === "Escape" && o.onTable) { evt.preventDefault(); this.toHome(o); this.say(this.describe(o)); return; }
    if (!o.onTable && (evt.key === "Enter" || evt.key === " " || steps[evt.key])) {
      evt.preventDefault();
      const spot = this.freeSpot(o);
      if (!spot) { this.say("There is no free place on the table.", { shown: true }); return; }
      this.place(o, spot[0], spot[1]);
      this.say(this.describe(o));
      return;
    }
    if (!steps[evt.key]) return;
    evt.preventDefault();
    const [dx, dy] = steps[evt.key];
    const n = evt.shiftKey ? 4 : 1;
    let [x, y] = this.clampToTable(o, o.x + dx * n * this.grid, o.y + dy * n * this.grid);
    if (this.collides(o, x, y)) { this.say("Blocked by another object: objects cannot overlap.", { shown: true }); return; }
    this.place(o, x, y);
    this.say(this.describe(o));
  }
}
