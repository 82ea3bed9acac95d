// livesketch sketch editor: the body of a gr.HTML js_on_load function.
// Gradio calls it with (element, trigger, props, server, upload, watch).
//
// The editor owns its strokes as numbers only. Its SVG is written from this file's own template and
// sent to Python as props.value + trigger('change'). Python loads uploads and examples by sending a
// JSON object of numbers (never markup) into props.value; watch('value') picks it up.

const NS = "http://www.w3.org/2000/svg";
const CANVAS = 256;
const FIT_TOLERANCE = 1.5; // max distance (canvas px) between the drawn samples and the fitted curve
const MIN_SAMPLE_GAP = 0.75; // canvas px; closer pointer samples add noise, not shape
const HIT_WIDTH = 12; // canvas px; an easy target for selecting thin strokes
const HANDLES_ALL_MAX = 20; // strokes; edit mode shows every stroke's points up to this many
const ZOOM_STEP = 1.5;
const MAX_ZOOM = 16;
// SVG's keywords for the line styles a stroke keeps; a loaded stroke's must be one of these.
const LINECAPS = ["butt", "round", "square"];
const LINEJOINS = ["miter", "round", "bevel"];
const FILL_RULES = ["nonzero", "evenodd"];
const MAX_DASHES = 64; // values of one stroke-dasharray the loader reads (svg/style.py MAX_DASHES)
// The line style of a drawn stroke, and of a loaded one where Python sent none: what the rasterizer draws.
const LINE_DEFAULTS = { linecap: "round", linejoin: "round", miterLimit: 4, dashes: [], dashOffset: 0, fillRule: "nonzero" };

// ---------------------------------------------------------------- small vector helpers
const sub = (a, b) => [a[0] - b[0], a[1] - b[1]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1]];
const mul = (a, s) => [a[0] * s, a[1] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1];
const len = (a) => Math.hypot(a[0], a[1]);
const dist = (a, b) => len(sub(a, b));
const unit = (a) => {
  const l = len(a);
  return l > 1e-12 ? [a[0] / l, a[1] / l] : [0, 0];
};

function bez(ctrl, t) {
  const s = 1 - t;
  const a = s * s * s, b = 3 * s * s * t, c = 3 * s * t * t, d = t * t * t;
  return [
    a * ctrl[0][0] + b * ctrl[1][0] + c * ctrl[2][0] + d * ctrl[3][0],
    a * ctrl[0][1] + b * ctrl[1][1] + c * ctrl[2][1] + d * ctrl[3][1],
  ];
}
function bezD1(ctrl, t) {
  const s = 1 - t;
  const q = [sub(ctrl[1], ctrl[0]), sub(ctrl[2], ctrl[1]), sub(ctrl[3], ctrl[2])];
  return add(add(mul(q[0], 3 * s * s), mul(q[1], 6 * s * t)), mul(q[2], 3 * t * t));
}
function bezD2(ctrl, t) {
  const a = add(sub(ctrl[2], mul(ctrl[1], 2)), ctrl[0]);
  const b = add(sub(ctrl[3], mul(ctrl[2], 2)), ctrl[1]);
  return add(mul(a, 6 * (1 - t)), mul(b, 6 * t));
}

// ---------------------------------------------------------------- curve fitting
// Least-squares cubic fitting in the manner of Schneider ("An Algorithm for Automatically Fitting
// Digitized Curves", Graphics Gems 1990): fit one cubic with fixed end tangents, refine the
// parameterisation by Newton steps, and split at the worst point when it still does not fit.

function chordParams(pts, first, last) {
  const u = [0];
  for (let i = first + 1; i <= last; i++) u.push(u[u.length - 1] + dist(pts[i], pts[i - 1]));
  const total = u[u.length - 1] || 1;
  return u.map((v) => v / total);
}

function solveBezier(pts, first, last, u, t1, t2) {
  const p0 = pts[first], p3 = pts[last];
  let c00 = 0, c01 = 0, c11 = 0, x0 = 0, x1 = 0;
  for (let i = 0; i < u.length; i++) {
    const t = u[i], s = 1 - t;
    const a1 = mul(t1, 3 * s * s * t);
    const a2 = mul(t2, 3 * s * t * t);
    c00 += dot(a1, a1);
    c01 += dot(a1, a2);
    c11 += dot(a2, a2);
    const base = add(mul(p0, s * s * s + 3 * s * s * t), mul(p3, 3 * s * t * t + t * t * t));
    const tmp = sub(pts[first + i], base);
    x0 += dot(a1, tmp);
    x1 += dot(a2, tmp);
  }
  const det = c00 * c11 - c01 * c01;
  let alpha1 = 0, alpha2 = 0;
  if (Math.abs(det) > 1e-12) {
    alpha1 = (x0 * c11 - c01 * x1) / det;
    alpha2 = (c00 * x1 - x0 * c01) / det;
  }
  const seg = dist(p0, p3);
  const eps = 1e-6 * seg;
  // A degenerate or negative solution means the tangents are a poor guess: fall back to a third
  // of the chord, which always gives a sane curve.
  if (!(alpha1 > eps) || !(alpha2 > eps)) alpha1 = alpha2 = seg / 3;
  return [p0, add(p0, mul(t1, alpha1)), add(p3, mul(t2, alpha2)), p3];
}

function maxError(pts, first, last, ctrl, u) {
  let worst = 0, split = Math.floor((first + last) / 2);
  for (let i = first + 1; i < last; i++) {
    const d = dist(bez(ctrl, u[i - first]), pts[i]);
    if (d > worst) {
      worst = d;
      split = i;
    }
  }
  return [worst, split];
}

function reparameterise(pts, first, ctrl, u) {
  return u.map((t, k) => {
    const p = pts[first + k];
    const diff = sub(bez(ctrl, t), p);
    const d1 = bezD1(ctrl, t), d2 = bezD2(ctrl, t);
    const den = dot(d1, d1) + dot(diff, d2);
    if (Math.abs(den) < 1e-12) return t;
    return Math.min(1, Math.max(0, t - dot(diff, d1) / den));
  });
}

function fitRange(pts, first, last, t1, t2, tol, depth, out) {
  if (last - first === 1) {
    const d = dist(pts[first], pts[last]) / 3;
    out.push([pts[first], add(pts[first], mul(t1, d)), add(pts[last], mul(t2, d)), pts[last]]);
    return;
  }
  let u = chordParams(pts, first, last);
  let ctrl = solveBezier(pts, first, last, u, t1, t2);
  let [err, split] = maxError(pts, first, last, ctrl, u);
  if (err <= tol) {
    out.push(ctrl);
    return;
  }
  if (err <= tol * 4) {
    for (let it = 0; it < 12; it++) {
      u = reparameterise(pts, first, ctrl, u);
      ctrl = solveBezier(pts, first, last, u, t1, t2);
      [err, split] = maxError(pts, first, last, ctrl, u);
      if (err <= tol) {
        out.push(ctrl);
        return;
      }
    }
  }
  if (depth > 24) {
    out.push(ctrl); // a hard limit against pathological input; the curve is still continuous
    return;
  }
  split = Math.min(Math.max(split, first + 1), last - 1);
  const centre = unit(sub(pts[split - 1], pts[split + 1]));
  fitRange(pts, first, split, t1, centre, tol, depth + 1, out);
  fitRange(pts, split, last, mul(centre, -1), t2, tol, depth + 1, out);
}

// Fit samples [[x, y], ...] with cubic segments; returns 3n + 1 control points sharing end points.
function fitStroke(samples, tol) {
  const pts = [];
  for (const p of samples) {
    if (!pts.length || dist(p, pts[pts.length - 1]) >= MIN_SAMPLE_GAP) pts.push(p);
  }
  const lastSample = samples[samples.length - 1];
  if (pts.length > 1 && dist(pts[pts.length - 1], lastSample) > 1e-9) pts[pts.length - 1] = lastSample;
  if (pts.length < 2) {
    const p = samples[0];
    return [p, p, p, p]; // a tap draws a dot: one zero-length cubic, rendered with round caps
  }
  const n = pts.length - 1;
  const t1 = unit(sub(pts[Math.min(1, n)], pts[0]));
  const t2 = unit(sub(pts[Math.max(n - 1, 0)], pts[n]));
  const segs = [];
  fitRange(pts, 0, n, t1, t2, tol, 0, segs);
  const out = [segs[0][0]];
  for (const s of segs) out.push(s[1], s[2], s[3]);
  return out;
}

// ---------------------------------------------------------------- state
const state = {
  strokes: [], // {pts: [[x, y]...], closed, width, color: [r, g, b] 0-255, opacity, fill: [r,g,b]|null, fillOpacity,
  //              linecap, linejoin, miterLimit, dashes: [canvas px...], dashOffset, fillRule} (LINE_DEFAULTS)
  mode: "draw",
  selected: -1,
  width: 3,
  view: { x: 0, y: 0, size: CANVAS }, // the part of the canvas shown (zoom and pan), canvas px
  name: null, // the loaded file's name as a file-name stem (Python made it safe; checked again here)
  document: null, // the loaded file's frame ({size, viewBox, align, map}); null: a CANVAS px square
  undo: [],
  redo: [],
};
// Undo entries keep the strokes and the document they belong to (a load brings its own frame and name).
const snapshot = () => JSON.parse(JSON.stringify({ strokes: state.strokes, document: state.document, name: state.name }));
function restore(snap) {
  state.strokes = snap.strokes;
  state.document = snap.document;
  state.name = snap.name;
}
// Cubic segments of a stroke: shared end points, and a closed stroke's last one wraps to its start.
const segmentCount = (s) => (s.closed ? s.pts.length / 3 : (s.pts.length - 1) / 3);
function commit(before) {
  state.undo.push(before);
  if (state.undo.length > 200) state.undo.shift();
  state.redo = [];
}

// ---------------------------------------------------------------- DOM
const HTML_TAGS = new Set(["div", "button", "input", "label", "span"]); // the toolbar; the rest is SVG
function el(tag, attrs, parent) {
  const node = document.createElementNS(HTML_TAGS.has(tag) ? "http://www.w3.org/1999/xhtml" : NS, tag);
  for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, String(v));
  if (parent) parent.appendChild(node);
  return node;
}

const root = element.querySelector(".ls-editor") || element;
root.replaceChildren();
const bar = el("div", { class: "ls-toolbar", role: "toolbar", "aria-label": "Sketch tools" }, root);
function button(action, label, title) {
  const b = el("button", { type: "button", "data-action": action, title }, bar);
  b.textContent = label;
  return b;
}
const modeButtons = {
  draw: button("draw", "Draw", "Draw freehand strokes (D)"),
  edit: button("edit", "Edit points", "Drag control points (E)"),
  select: button("select", "Select", "Click a stroke to select it (S)"),
};
const delButton = button("delete", "Delete stroke", "Delete the selected stroke (Del)");
button("undo", "Undo", "Undo (Ctrl+Z)");
button("redo", "Redo", "Redo (Ctrl+Shift+Z)");
button("clear", "Clear", "Remove every stroke");
button("zoom-in", "Zoom in", "Zoom in on the selected stroke or the middle (+, or Ctrl + wheel)");
button("zoom-out", "Zoom out", "Zoom out (-)");
button("zoom-fit", "Fit", "Show the whole canvas (0)");
const widthLabel = el("label", { class: "ls-width" }, bar);
widthLabel.append("Width ");
const widthInput = el("input", { type: "range", min: 0.5, max: 12, step: 0.5, value: state.width, "data-control": "width" }, widthLabel);
const widthValue = el("span", {}, widthLabel);
widthValue.textContent = state.width.toFixed(1);

const svg = el("svg", {
  class: "ls-canvas", viewBox: `0 0 ${CANVAS} ${CANVAS}`, tabindex: 0, role: "application",
  "aria-label": "Sketch canvas: draw strokes with a mouse, pen or finger; keys D draw, E edit points, S select, Delete, Ctrl+Z undo, + and - zoom",
}, root);
el("rect", { x: 0, y: 0, width: CANVAS, height: CANVAS, fill: "white" }, svg);
const strokeLayer = el("g", { class: "ls-strokes" }, svg);
const hitLayer = el("g", { class: "ls-hits" }, svg);
const overlay = el("g", { class: "ls-overlay" }, svg);
const live = el("polyline", { class: "ls-live", fill: "none", stroke: "#1f6feb" }, svg);
const hint = el("text", { x: CANVAS / 2, y: CANVAS / 2, class: "ls-hint", "text-anchor": "middle" }, svg);
hint.textContent = "Draw here, or upload an SVG";
const status = el("div", { class: "ls-status", "aria-live": "polite" }, root);

// ---------------------------------------------------------------- SVG of the editor's own
const num = (v) => {
  const s = (Math.round(v * 100) / 100).toFixed(2);
  return s.replace(/\.?0+$/, "") || "0";
};
function pathData(s) {
  const p = s.pts;
  let d = `M ${num(p[0][0])} ${num(p[0][1])}`;
  for (let k = 0; k < segmentCount(s); k++) {
    const a = p[3 * k + 1], b = p[3 * k + 2], c = p[(3 * k + 3) % p.length];
    d += ` C ${num(a[0])} ${num(a[1])} ${num(b[0])} ${num(b[1])} ${num(c[0])} ${num(c[1])}`;
  }
  return s.closed ? d + " Z" : d;
}
const precise = (v) => String(+(+v).toPrecision(12)); // widths and the document's numbers: no visible rounding
const rgb = (c) => `rgb(${c.map((v) => Math.round(v)).join(",")})`;
function styleOf(s) {
  const attrs = {
    d: pathData(s),
    fill: s.fill ? rgb(s.fill) : "none",
    "fill-opacity": num(s.fill ? s.fillOpacity : 0),
    stroke: rgb(s.color),
    "stroke-opacity": num(s.opacity),
    "stroke-width": precise(s.width),
    "stroke-linecap": s.linecap,
    "stroke-linejoin": s.linejoin,
  };
  // Dashes and the offset in canvas px like the width: the document's map scales them back alike.
  if (s.miterLimit !== 4) attrs["stroke-miterlimit"] = precise(s.miterLimit);
  if (s.dashes.length) attrs["stroke-dasharray"] = s.dashes.map(precise).join(" ");
  if (s.dashes.length && s.dashOffset) attrs["stroke-dashoffset"] = precise(s.dashOffset);
  if (s.fillRule !== "nonzero") attrs["fill-rule"] = s.fillRule;
  return attrs;
}
function toSVG() {
  const paths = state.strokes.map((s) => {
    const attrs = Object.entries(styleOf(s)).map(([k, v]) => `${k}="${v}"`).join(" ");
    return `<path ${attrs}/>`;
  });
  const doc = state.document;
  const name = state.name ? ` data-sketch="${state.name}"` : ""; // names the downloads (sketches.editor_stem)
  if (!doc) {
    return `<svg xmlns="${NS}"${name} width="${CANVAS}" height="${CANVAS}" viewBox="0 0 ${CANVAS} ${CANVAS}">` + paths.join("") + "</svg>";
  }
  // The loaded document's own size and viewBox; the strokes stay in canvas pixels under the map
  // back to its user units (widths scale with it), so Python reads the same sketch it sent.
  const [scale, ox, oy] = doc.map.map(precise);
  return (
    `<svg xmlns="${NS}"${name} width="${precise(doc.size[0])}" height="${precise(doc.size[1])}" viewBox="${doc.viewBox.map(precise).join(" ")}" ` +
    `preserveAspectRatio="${doc.align}"><g transform="matrix(${scale} 0 0 ${scale} ${ox} ${oy})">` +
    paths.join("") +
    "</g></svg>"
  );
}
function emit() {
  props.value = state.strokes.length ? toSVG() : "";
  trigger("change");
}

// ---------------------------------------------------------------- drawing the editor
function render() {
  strokeLayer.replaceChildren();
  hitLayer.replaceChildren();
  overlay.replaceChildren();
  state.strokes.forEach((s, i) => {
    const attrs = styleOf(s);
    attrs["data-stroke"] = i;
    if (i === state.selected) attrs.class = "ls-selected";
    el("path", attrs, strokeLayer);
    if (state.mode === "select" || state.mode === "edit") {
      const w = HIT_WIDTH * zoomScale();
      el("path", { d: attrs.d, "data-stroke": i, fill: "none", stroke: "transparent", "stroke-width": w, "stroke-linecap": "round", class: "ls-hit" }, hitLayer);
    }
    if (state.mode === "edit" && showsHandles(i)) overlay.appendChild(handlesOf(s, i));
  });
  hint.style.display = state.strokes.length ? "none" : "";
  for (const [m, b] of Object.entries(modeButtons)) b.setAttribute("aria-pressed", String(state.mode === m));
  delButton.disabled = state.selected < 0;
  const segs = state.strokes.reduce((n, s) => n + segmentCount(s), 0);
  const plural = (n, word) => `${n} ${word}${n === 1 ? "" : "s"}`;
  status.textContent = `${plural(state.strokes.length, "stroke")}, ${plural(segs, "cubic segment")}`;
  if (state.mode === "edit" && state.selected < 0 && state.strokes.length > HANDLES_ALL_MAX) {
    status.textContent += "; click a stroke to edit its points";
  }
  svg.setAttribute("viewBox", `${state.view.x} ${state.view.y} ${state.view.size} ${state.view.size}`);
}
// Edit mode on a dense sketch shows one stroke's points (the selected one): 270 strokes would be
// over a thousand handles, too many to see or hit. Small sketches show every stroke's.
function showsHandles(i) {
  return state.selected >= 0 ? i === state.selected : state.strokes.length <= HANDLES_ALL_MAX;
}
const zoomScale = () => state.view.size / CANVAS; // canvas px per screen-canvas px: keeps handles one size
// Control points of one stroke: square anchors, round handles, and the arms between them.
function handlesOf(s, si) {
  const g = el("g", { "data-stroke": si });
  const p = s.pts;
  for (let k = 0; k < segmentCount(s); k++) {
    const a = p[3 * k], h1 = p[3 * k + 1], h2 = p[3 * k + 2], b = p[(3 * k + 3) % p.length];
    el("line", { x1: a[0], y1: a[1], x2: h1[0], y2: h1[1], class: "ls-arm" }, g);
    el("line", { x1: b[0], y1: b[1], x2: h2[0], y2: h2[1], class: "ls-arm" }, g);
  }
  const r = 2.5 * zoomScale();
  p.forEach((q, pi) => {
    const anchor = pi % 3 === 0;
    el(anchor ? "rect" : "circle", anchor
      ? { x: q[0] - r, y: q[1] - r, width: 2 * r, height: 2 * r, class: "ls-point ls-anchor", "data-stroke": si, "data-point": pi }
      : { cx: q[0], cy: q[1], r, class: "ls-point ls-handle", "data-stroke": si, "data-point": pi }, g);
  });
  return g;
}
// While dragging, redraw only the stroke being edited: big sketches stay responsive.
function renderStroke(si) {
  const s = state.strokes[si];
  const d = pathData(s);
  strokeLayer.children[si].setAttribute("d", d);
  if (hitLayer.children[si]) hitLayer.children[si].setAttribute("d", d);
  const handles = overlay.querySelector(`:scope > g[data-stroke="${si}"]`);
  if (handles) overlay.replaceChild(handlesOf(s, si), handles);
}

// ---------------------------------------------------------------- pointer input
function canvasPoint(ev) {
  const m = svg.getScreenCTM();
  if (!m) return [0, 0];
  const p = new DOMPoint(ev.clientX, ev.clientY).matrixTransform(m.inverse());
  return [p.x, p.y];
}
let gesture = null; // {kind: "draw", pointer, samples} | {kind: "drag", pointer, stroke, point, before, last}

svg.addEventListener("pointerdown", (ev) => {
  if (ev.button > 0 || gesture) return; // one pointer at a time: a second finger does not start a stroke
  ev.preventDefault();
  svg.focus({ preventScroll: true });
  const target = ev.target;
  if (state.mode === "draw") {
    gesture = { kind: "draw", pointer: ev.pointerId, samples: [canvasPoint(ev)] };
  } else if (state.mode === "edit" && target.classList.contains("ls-point")) {
    const p = canvasPoint(ev);
    gesture = { kind: "drag", pointer: ev.pointerId, stroke: +target.dataset.stroke, point: +target.dataset.point, before: snapshot(), last: p };
  } else if (state.mode !== "draw" && target.dataset && target.dataset.stroke !== undefined) {
    state.selected = +target.dataset.stroke; // a stroke or its hit target; in edit mode: its points
    render();
    return;
  } else if (state.view.size < CANVAS) {
    gesture = { kind: "pan", pointer: ev.pointerId, from: [ev.clientX, ev.clientY], view: { ...state.view } };
  } else {
    if (state.selected >= 0) {
      state.selected = -1;
      render();
    }
    return;
  }
  // Capture on the svg itself: handles are re-created while dragging, which would drop a capture
  // held by the handle element. (A pointer the browser no longer tracks cannot be captured.)
  try {
    svg.setPointerCapture(ev.pointerId);
  } catch (e) {
    /* the gesture still works while the pointer stays over the canvas */
  }
});

svg.addEventListener("pointermove", (ev) => {
  if (!gesture || ev.pointerId !== gesture.pointer) return;
  ev.preventDefault();
  const events = ev.getCoalescedEvents ? ev.getCoalescedEvents() : [ev];
  if (gesture.kind === "draw") {
    for (const e of events.length ? events : [ev]) gesture.samples.push(canvasPoint(e));
    live.setAttribute("points", gesture.samples.map((q) => `${q[0]},${q[1]}`).join(" "));
  } else if (gesture.kind === "pan") {
    const k = gesture.view.size / svg.getBoundingClientRect().width;
    setView(gesture.view.x - (ev.clientX - gesture.from[0]) * k, gesture.view.y - (ev.clientY - gesture.from[1]) * k, gesture.view.size);
  } else {
    const p = canvasPoint(ev);
    moveControlPoint(gesture.stroke, gesture.point, sub(p, gesture.last));
    gesture.last = p;
    renderStroke(gesture.stroke);
  }
});

function finishGesture(ev) {
  if (!gesture || ev.pointerId !== gesture.pointer) return;
  const g = gesture;
  gesture = null;
  if (svg.hasPointerCapture(ev.pointerId)) svg.releasePointerCapture(ev.pointerId);
  if (g.kind === "pan") {
    if (Math.hypot(ev.clientX - g.from[0], ev.clientY - g.from[1]) < 3 && state.selected >= 0) {
      state.selected = -1; // a click on the background, not a pan: deselect
      render();
    }
    return;
  }
  if (g.kind === "draw") {
    live.setAttribute("points", "");
    const before = snapshot();
    state.strokes.push({ pts: fitStroke(g.samples, FIT_TOLERANCE), closed: false, width: state.width, color: [0, 0, 0], opacity: 1, fill: null, fillOpacity: 0, ...LINE_DEFAULTS });
    commit(before);
  } else if (JSON.stringify(g.before.strokes) !== JSON.stringify(state.strokes)) {
    commit(g.before);
  } else {
    return;
  }
  render();
  emit();
}
svg.addEventListener("pointerup", finishGesture);
svg.addEventListener("pointercancel", finishGesture);

// An anchor carries its two handles along, so dragging it moves the curve, not just a corner.
function moveControlPoint(si, pi, delta) {
  const p = state.strokes[si].pts;
  const n = p.length;
  const closed = state.strokes[si].closed;
  const move = (i) => {
    if (i < 0 || i >= n) return;
    p[i] = add(p[i], delta);
  };
  move(pi);
  if (pi % 3 === 0) {
    if (pi > 0 || closed) move((pi - 1 + n) % n);
    if (pi < n - 1) move(pi + 1);
  }
}

// ---------------------------------------------------------------- toolbar and keys
function setMode(m) {
  state.mode = m;
  if (m === "draw") state.selected = -1; // edit keeps the selected stroke: its points are shown
  render();
}
// ---------------------------------------------------------------- zoom and pan
// The view is a square of the canvas; the SVG's viewBox shows it, so pointer input (getScreenCTM)
// and the strokes need no change. Panning is a drag on the background while zoomed in.
function setView(x, y, size) {
  size = Math.min(CANVAS, Math.max(CANVAS / MAX_ZOOM, size));
  state.view = { x: Math.min(CANVAS - size, Math.max(0, x)), y: Math.min(CANVAS - size, Math.max(0, y)), size };
  svg.setAttribute("viewBox", `${state.view.x} ${state.view.y} ${size} ${size}`);
}
function zoomAt(centre, factor) {
  const v = state.view;
  const size = Math.min(CANVAS, Math.max(CANVAS / MAX_ZOOM, v.size / factor));
  const k = size / v.size;
  setView(centre[0] - (centre[0] - v.x) * k, centre[1] - (centre[1] - v.y) * k, size);
  render(); // handles and hit targets keep their on-screen size
}
function zoomCentre() {
  const s = state.strokes[state.selected];
  if (!s) return [state.view.x + state.view.size / 2, state.view.y + state.view.size / 2];
  const xs = s.pts.map((q) => q[0]), ys = s.pts.map((q) => q[1]);
  return [(Math.min(...xs) + Math.max(...xs)) / 2, (Math.min(...ys) + Math.max(...ys)) / 2];
}
function zoomIn() {
  const c = zoomCentre();
  const size = state.view.size / ZOOM_STEP;
  setView(c[0] - size / 2, c[1] - size / 2, size); // centred on the selected stroke
  render();
}
const zoomOut = () => zoomAt([state.view.x + state.view.size / 2, state.view.y + state.view.size / 2], 1 / ZOOM_STEP);
function zoomFit() {
  setView(0, 0, CANVAS);
  render();
}
svg.addEventListener("wheel", (ev) => {
  if (!ev.ctrlKey && !ev.metaKey) return; // a plain wheel scrolls the page
  ev.preventDefault();
  zoomAt(canvasPoint(ev), ev.deltaY < 0 ? ZOOM_STEP : 1 / ZOOM_STEP);
}, { passive: false });
function doUndo() {
  if (!state.undo.length) return;
  state.redo.push(snapshot());
  restore(state.undo.pop());
  state.selected = -1;
  render();
  emit();
}
function doRedo() {
  if (!state.redo.length) return;
  state.undo.push(snapshot());
  restore(state.redo.pop());
  state.selected = -1;
  render();
  emit();
}
function doDelete() {
  if (state.selected < 0) return;
  const before = snapshot();
  state.strokes.splice(state.selected, 1);
  state.selected = -1;
  commit(before);
  render();
  emit();
}
function doClear() {
  if (!state.strokes.length) return;
  const before = snapshot();
  state.strokes = [];
  state.selected = -1;
  commit(before);
  render();
  emit();
}
bar.addEventListener("click", (ev) => {
  const b = ev.target.closest("button");
  if (!b) return;
  const a = b.dataset.action;
  if (a in modeButtons) setMode(a);
  else if (a === "undo") doUndo();
  else if (a === "redo") doRedo();
  else if (a === "delete") doDelete();
  else if (a === "clear") doClear();
  else if (a === "zoom-in") zoomIn();
  else if (a === "zoom-out") zoomOut();
  else if (a === "zoom-fit") zoomFit();
});
widthInput.addEventListener("input", () => {
  state.width = +widthInput.value;
  widthValue.textContent = state.width.toFixed(1);
});
widthInput.addEventListener("change", () => {
  if (state.selected < 0 || state.strokes[state.selected].width === state.width) return;
  const before = snapshot();
  state.strokes[state.selected].width = state.width;
  commit(before);
  render();
  emit();
});
svg.addEventListener("keydown", (ev) => {
  const k = ev.key.toLowerCase();
  if ((ev.ctrlKey || ev.metaKey) && k === "z") (ev.shiftKey ? doRedo : doUndo)();
  else if ((ev.ctrlKey || ev.metaKey) && k === "y") doRedo();
  else if (k === "delete" || k === "backspace") doDelete();
  else if (k === "d") setMode("draw");
  else if (k === "e") setMode("edit");
  else if (k === "s") setMode("select");
  else if (k === "+" || k === "=") zoomIn();
  else if (k === "-") zoomOut();
  else if (k === "0") zoomFit();
  else if (k === "escape" && state.selected >= 0) {
    state.selected = -1;
    render();
  }
  else return;
  ev.preventDefault();
});

// ---------------------------------------------------------------- loading from Python (numbers only)
const finite = (v, lo, hi, dflt) => (typeof v === "number" && Number.isFinite(v) ? Math.min(hi, Math.max(lo, v)) : dflt);
const colour = (c) => (Array.isArray(c) && c.length === 3 ? c.map((v) => finite(v, 0, 255, 0)) : [0, 0, 0]);
const keyword = (v, allowed, dflt) => (allowed.includes(v) ? v : dflt); // the set's own strings only
// A dash list as the loader reads it back: 1 to MAX_DASHES finite lengths >= 0, not all zero; else solid.
function dashList(d) {
  if (!Array.isArray(d) || !d.length || d.length > MAX_DASHES) return [];
  if (!d.every((v) => typeof v === "number" && Number.isFinite(v) && v >= 0)) return [];
  return d.some((v) => v > 0) ? d.map((v) => Math.min(v, 1e6)) : [];
}
function parseStroke(s) {
  if (!s || !Array.isArray(s.points)) return null;
  const pts = s.points.filter((q) => Array.isArray(q) && q.length === 2).map((q) => [finite(q[0], -1e4, 1e4, 0), finite(q[1], -1e4, 1e4, 0)]);
  const closed = s.closed === true;
  if (pts.length < (closed ? 3 : 4) || pts.length % 3 !== (closed ? 0 : 1)) return null;
  return {
    pts,
    closed,
    width: finite(s.width, 0, 100, 3),
    color: colour(s.color),
    opacity: finite(s.opacity, 0, 1, 1),
    fill: Array.isArray(s.fill) ? colour(s.fill) : null,
    fillOpacity: finite(s.fill_opacity, 0, 1, 0),
    linecap: keyword(s.linecap, LINECAPS, LINE_DEFAULTS.linecap),
    linejoin: keyword(s.linejoin, LINEJOINS, LINE_DEFAULTS.linejoin),
    miterLimit: finite(s.miter_limit, 1, 1e6, LINE_DEFAULTS.miterLimit),
    dashes: dashList(s.dashes),
    dashOffset: finite(s.dash_offset, -1e6, 1e6, LINE_DEFAULTS.dashOffset),
    fillRule: keyword(s.fill_rule, FILL_RULES, LINE_DEFAULTS.fillRule),
  };
}
const ALIGN = /^(none|x(Min|Mid|Max)Y(Min|Mid|Max) (meet|slice))$/;
function parseDocument(d) {
  const nums = (a, n) => Array.isArray(a) && a.length === n && a.every((v) => typeof v === "number" && Number.isFinite(v));
  if (!d || !nums(d.size, 2) || !nums(d.viewBox, 4) || !nums(d.map, 3) || typeof d.align !== "string" || !ALIGN.test(d.align)) return null;
  if (!(d.size[0] > 0 && d.size[1] > 0 && d.viewBox[2] > 0 && d.viewBox[3] > 0 && d.map[0] > 0)) return null;
  return { size: d.size, viewBox: d.viewBox, align: d.align, map: d.map };
}
function loadFromPython() {
  const v = props.value;
  if (typeof v !== "string" || !v.startsWith("{")) return;
  let data;
  try {
    data = JSON.parse(v);
  } catch (e) {
    return;
  }
  const strokes = (Array.isArray(data.strokes) ? data.strokes : []).map(parseStroke).filter(Boolean);
  const before = snapshot();
  state.strokes = strokes;
  state.document = parseDocument(data.document);
  state.name = typeof data.name === "string" && /^[a-z0-9]+(-[a-z0-9]+)*$/.test(data.name) && data.name.length <= 40 ? data.name : null;
  state.selected = -1;
  commit(before);
  render();
  emit();
}
watch("value", loadFromPython);

render();
loadFromPython();
