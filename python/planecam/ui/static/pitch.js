// planecam ui: the pitch mode. The template's diagram (an SVG top view drawn from the template's
// data), the element the next clicks belong to, the request of POST /api/pitch and the drawing
// of its answer: the whole template as the solved camera sees it (projected by the server,
// distortion included; nothing here knows the camera model).
"use strict";
window.PlanecamPitch = (app) => {
  const { $, state } = app;
  const MIN = { line: 2, circle: 3, keypoint: 1 };
  const ps = {
    name: "soccer", // a built-in template's name, or "file"
    data: null, // the template as Template.to_dict writes it
    kinds: {}, // element name -> line | circle | keypoint
    order: [], // the element names, in the diagram's order (for "next element")
    current: null, // the element the next clicks go to
    loading: null,
  };
  const svg = $("pitch-diagram");
  const NS = svg.namespaceURI;

  function active() {
    return $("plane-kind").value === "pitch";
  }
  function templateValue() {
    return ps.name === "file" ? ps.data : ps.name;
  }
  function onPlane(name) {
    const seg = ps.data && ps.data.segments[name];
    if (seg) return seg.every((p) => !p[2]);
    const kp = ps.data && ps.data.keypoints[name];
    if (kp) return !kp[2];
    return true;
  }

  // --- the template and its diagram ------------------------------------------------------------
  async function post(path, body) {
    try {
      const r = await fetch(path, {
        method: "POST",
        headers: { "Content-Type": "application/json" },
        body: JSON.stringify(body),
      });
      return await r.json();
    } catch (e) {
      return { ok: false, error: { type: "", message: "the planecam server does not answer: is `planecam ui` still running?" } };
    }
  }
  async function loadTemplate(value, name) {
    const answer = await post("/api/pitch/template", { template: value });
    if (!answer.ok) {
      app.showError(answer.error);
      $("pitch-template").value = ps.name;
      return;
    }
    app.showError(null);
    if (state.points.length && ps.data) app.snapshot();
    if (ps.data) state.points = [];
    ps.name = name;
    ps.data = answer.template;
    ps.kinds = answer.kinds;
    ps.order = [...Object.keys(ps.data.segments), ...Object.keys(ps.data.arcs), ...Object.keys(ps.data.keypoints)];
    ps.current = ps.order[0] || null;
    $("pitch-template-name").textContent = ps.data.name;
    drawDiagram();
    app.changed();
  }
  $("pitch-template").onchange = () => {
    const v = $("pitch-template").value;
    if (v === "file") {
      $("pitch-template").value = ps.name; // until a file is read
      $("pitch-template-file").click();
    } else loadTemplate(v, v);
  };
  $("pitch-template-file").onchange = async (ev) => {
    const file = ev.target.files[0];
    ev.target.value = "";
    if (!file) return;
    let data;
    try {
      data = JSON.parse(await file.text());
    } catch (e) {
      app.showError({ type: "", message: `${file.name}: not JSON (${e.message})` });
      $("pitch-template").value = ps.name;
      return;
    }
    await loadTemplate(data, "file");
    $("pitch-template").value = ps.name;
  };

  // Off the plane (goal posts, backboards, the net): folded out onto the diagram, away from
  // the centre by their height, so that they can be picked.
  function diagramPoint(p, dir) {
    const h = Math.abs(p[2] || 0);
    return [p[0] + dir[0] * h, p[1] + dir[1] * h];
  }
  function extent() {
    const xs = [];
    const ys = [];
    for (const seg of Object.values(ps.data.segments)) for (const p of seg) { xs.push(p[0]); ys.push(p[1]); }
    for (const a of Object.values(ps.data.arcs)) {
      xs.push(a.centre[0] - a.radius, a.centre[0] + a.radius);
      ys.push(a.centre[1] - a.radius, a.centre[1] + a.radius);
    }
    for (const p of Object.values(ps.data.keypoints)) { xs.push(p[0]); ys.push(p[1]); }
    return [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  }
  function outward(points, ext) {
    const mx = points.reduce((s, p) => s + p[0], 0) / points.length;
    const my = points.reduce((s, p) => s + p[1], 0) / points.length;
    const hx = Math.max(Math.abs(ext[0]), Math.abs(ext[1])) || 1;
    const hy = Math.max(Math.abs(ext[2]), Math.abs(ext[3])) || 1;
    return Math.abs(mx) / hx >= Math.abs(my) / hy ? [Math.sign(mx) || 1, 0] : [0, Math.sign(my) || 1];
  }
  function node(tag, attrs, parent) {
    const el = document.createElementNS(NS, tag);
    for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, String(v));
    if (parent) parent.appendChild(el);
    return el;
  }
  function drawDiagram() {
    svg.replaceChildren();
    if (!ps.data) return;
    const ext = extent();
    const pad = 0.06 * Math.max(ext[1] - ext[0], ext[3] - ext[2]) + 3;
    svg.setAttribute("viewBox", `${ext[0] - pad} ${ext[2] - pad} ${ext[1] - ext[0] + 2 * pad} ${ext[3] - ext[2] + 2 * pad}`);
    const unit = (ext[1] - ext[0] + 2 * pad) / 400; // metres per diagram pixel
    node("rect", { x: ext[0] - pad, y: ext[2] - pad, width: ext[1] - ext[0] + 2 * pad, height: ext[3] - ext[2] + 2 * pad, class: "ground" }, svg);
    const add = (name, kind, build) => {
      const g = node("g", { class: `el ${kind}`, "data-name": name, "data-kind": kind }, svg);
      const title = node("title", {}, g);
      title.textContent = `${name} (${kind})`;
      build(g);
      g.addEventListener("click", () => select(name));
    };
    for (const [name, seg] of Object.entries(ps.data.segments)) {
      const dir = outward(seg, ext);
      const [a, b] = seg.map((p) => diagramPoint(p, dir));
      add(name, "line", (g) => {
        for (const cls of ["hit", "mark"]) {
          node("line", { x1: a[0], y1: a[1], x2: b[0], y2: b[1], class: cls, "stroke-width": (cls === "hit" ? 7 : 1.6) * unit }, g);
        }
      });
    }
    for (const [name, arc] of Object.entries(ps.data.arcs)) {
      const a0 = arc.start === undefined ? 0 : arc.start;
      const a1 = arc.end === undefined ? 2 * Math.PI : arc.end;
      const n = 72;
      const pts = [];
      for (let i = 0; i <= n; i++) {
        const a = a0 + ((a1 - a0) * i) / n;
        pts.push(`${arc.centre[0] + arc.radius * Math.cos(a)},${arc.centre[1] + arc.radius * Math.sin(a)}`);
      }
      add(name, "circle", (g) => {
        for (const cls of ["hit", "mark"]) {
          node("polyline", { points: pts.join(" "), class: cls, "stroke-width": (cls === "hit" ? 7 : 1.6) * unit }, g);
        }
      });
    }
    for (const [name, p] of Object.entries(ps.data.keypoints)) {
      const q = diagramPoint(p, outward([p], ext));
      add(name, "keypoint", (g) => {
        node("circle", { cx: q[0], cy: q[1], r: 6 * unit, class: "hit" }, g);
        node("circle", { cx: q[0], cy: q[1], r: 2.2 * unit, class: "mark" }, g);
      });
    }
    updateDiagram();
  }
  function updateDiagram() {
    const clicked = counts();
    const flagged = new Set(((state.result && state.result.element_residuals) || []).filter((r) => r.flagged).map((r) => r.name));
    for (const g of svg.querySelectorAll("g.el")) {
      const name = g.dataset.name;
      g.classList.toggle("current", name === ps.current);
      g.classList.toggle("clicked", (clicked[name] || 0) > 0);
      g.classList.toggle("flagged", flagged.has(name));
    }
    const kind = ps.kinds[ps.current];
    const n = clicked[ps.current] || 0;
    $("pitch-current").textContent = ps.current
      ? `${ps.current} (${kind}${onPlane(ps.current) ? "" : ", off the plane"}): ${n} click${n === 1 ? "" : "s"}` +
        (n < MIN[kind] ? `, ${MIN[kind] - n} more needed` : "")
      : "pick an element on the diagram";
    $("pitch-current").dataset.name = ps.current || "";
  }
  function select(name) {
    if (!(name in ps.kinds)) return;
    ps.current = name;
    updateDiagram();
    app.draw();
  }
  function nextElement(step = 1) {
    if (!ps.order.length) return;
    const i = ps.order.indexOf(ps.current);
    select(ps.order[(i + step + ps.order.length) % ps.order.length]);
  }
  $("pitch-next").onclick = () => nextElement(1);

  // --- clicks ----------------------------------------------------------------------------------
  function counts() {
    const out = {};
    for (const p of state.points) if (p.el) out[p.el] = (out[p.el] || 0) + 1;
    return out;
  }
  // A click on the photo (not on a point): one more point of the current element; a keypoint's
  // one click moves. False when there is no element to add it to.
  function addPoint(u, v) {
    if (!ps.current) {
      app.showError({ type: "", message: "pick an element on the diagram first (a line, a circle, a goal post or a keypoint)" });
      return false;
    }
    app.snapshot();
    if (ps.kinds[ps.current] === "keypoint") {
      const i = state.points.findIndex((p) => p.el === ps.current);
      if (i >= 0) {
        state.points[i].u = u;
        state.points[i].v = v;
        state.selected = i;
        return true;
      }
    }
    state.points.push({ u, v, x: null, y: null, el: ps.current });
    state.selected = state.points.length - 1;
    return true;
  }
  function complete() {
    const by = {};
    for (const p of state.points) {
      if (!p.el) continue;
      (by[p.el] = by[p.el] || []).push([p.u, p.v]);
    }
    const done = [];
    const missing = [];
    for (const name of ps.order) {
      const pts = by[name];
      if (!pts) continue;
      if (pts.length >= MIN[ps.kinds[name]]) done.push({ name, points: pts });
      else missing.push(`${name}: ${MIN[ps.kinds[name]] - pts.length} more`);
    }
    return { done, missing };
  }
  // Enough for the library's start: 4 lines or keypoints on the field plane.
  function waiting() {
    const { done, missing } = complete();
    const starts = done.filter((e) => ps.kinds[e.name] !== "circle" && onPlane(e.name)).length;
    if (starts >= 4) return null;
    return `${starts} of at least 4 lines or keypoints on the field plane complete` +
      (missing.length ? ` (incomplete: ${missing.join("; ")})` : "") +
      "; circles and goal posts join the fit once there are 4.";
  }
  function request(options) {
    return {
      template: templateValue(),
      image_size: [state.image.naturalWidth, state.image.naturalHeight],
      elements: complete().done,
      options,
      photo: state.name,
    };
  }

  // --- the answer: the template drawn back, the residuals --------------------------------------
  function residual(name) {
    const r = ((state.result && state.result.element_residuals) || []).find((x) => x.name === name);
    return r || null;
  }
  function drawOverlay(c, map) {
    const res = state.result;
    if (!res || !res.drawing || !$("show-grid").checked) return;
    for (const el of res.drawing) {
      const r = residual(el.name);
      const colour = r && r.flagged ? "#ff3b30" : el.name === ps.current ? "#ffd60a" : r ? "#30d5ff" : "rgba(255, 255, 255, 0.75)";
      c.strokeStyle = colour;
      c.fillStyle = colour;
      c.lineWidth = el.name === ps.current || (r && r.flagged) ? 2.5 : 1.5;
      if (el.kind === "keypoint") {
        if (!el.point) continue;
        const [x, y] = map(el.point[0], el.point[1]);
        c.beginPath();
        c.arc(x, y, 3, 0, 2 * Math.PI);
        c.fill();
        continue;
      }
      for (const line of el.polylines) app.polyline(c, line, map);
    }
  }
  function resultRows(rows, q, pm) {
    const at = rows.findIndex((r) => r[0] === "kappa");
    if (at >= 0) rows.splice(at, 1);
    const h = rows.find((r) => r[0] === "height");
    if (h) h[1] = "height above the field";
    const t = rows.findIndex((r) => r[0] === "tilt");
    rows.splice(t + 1, 0, ["pan", "pan (SoccerNet's)", ...pm(q.pan, 2, "°")], ["roll", "roll", ...pm(q.roll, 3, "°")]);
    const tilt = rows[t];
    tilt[1] = "tilt (0° = looking straight down)";
  }
  function setResult(res) {
    for (const id of ["export-sn-camera", "export-sn-annotation"]) $(id).disabled = !res;
    updateDiagram();
    const box = $("pitch-residuals").tBodies[0];
    box.replaceChildren();
    if (!res) return;
    for (const r of res.element_residuals) {
      const tr = box.insertRow();
      tr.dataset.name = r.name;
      tr.className = r.flagged ? "flagged" : "";
      tr.insertCell().textContent = r.name;
      tr.insertCell().textContent = String(r.count);
      tr.insertCell().textContent = r.rms === null ? "—" : `${r.rms.toFixed(2)} px`;
      tr.onclick = () => select(r.name);
    }
  }
  function clicksLabel(p) {
    return p.el || "";
  }

  // --- exports and loading an annotation -------------------------------------------------------
  $("export-sn-camera").onclick = () => app.download(`${app.stem()}.soccernet_camera.json`, JSON.stringify(state.result.exports.soccernet_camera, null, 2) + "\n", "application/json");
  $("export-sn-annotation").onclick = () => app.download(`${app.stem()}.json`, JSON.stringify(state.result.exports.annotation, null, 1) + "\n", "application/json");
  $("pitch-annotation").onchange = async (ev) => {
    const file = ev.target.files[0];
    ev.target.value = "";
    if (!file) return;
    if (!state.image) {
      app.showError({ type: "", message: "open the photo first: the annotation's coordinates are fractions of its size" });
      return;
    }
    let data;
    try {
      data = JSON.parse(await file.text());
    } catch (e) {
      app.showError({ type: "", message: `${file.name}: not JSON (${e.message})` });
      return;
    }
    const answer = await post("/api/pitch/annotation", { annotation: data, template: templateValue(), image_size: [state.image.naturalWidth, state.image.naturalHeight] });
    if (!answer.ok) {
      app.showError(answer.error);
      return;
    }
    app.showError(null);
    app.snapshot();
    state.points = [];
    for (const el of answer.elements) for (const [u, v] of el.points) state.points.push({ u, v, x: null, y: null, el: el.name });
    state.selected = -1;
    $("pitch-skipped").textContent = answer.skipped.length ? `not in the template, skipped: ${answer.skipped.join(", ")}` : "";
    if (answer.elements.length) ps.current = answer.elements[0].name;
    app.changed();
  };

  return {
    active,
    addPoint,
    waiting,
    request,
    drawOverlay,
    resultRows,
    setResult,
    clicksLabel,
    residual,
    nextElement,
    updateDiagram,
    start: () => loadTemplate("soccer", "soccer"),
  };
};
