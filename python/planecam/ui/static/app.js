// planecam ui: the page. Pixels follow OpenCV: (0, 0) is the centre of the top-left pixel, so a
// pixel (u, v) covers [u - 0.5, u + 0.5) x [v - 0.5, v + 0.5) of the photo.
"use strict";
(() => {
  const $ = (id) => document.getElementById(id);
  const canvas = $("canvas");
  const ctx = canvas.getContext("2d");
  const loupe = $("loupe");
  const lctx = loupe.getContext("2d");
  const LOUPE_ZOOM = 8;
  const HIT = 9; // CSS px

  const state = {
    image: null, // HTMLImageElement
    name: "",
    points: [], // {u, v, x, y} (x, y: plane coordinates for the "points" kind)
    selected: -1,
    undo: [],
    result: null, // the last successful /api/solve answer
    view: { s: 1, ox: 0, oy: 0, fit: 1 }, // canvas px = (u + 0.5) * s + ox
    drag: null,
    pan: null,
    hover: null,
  };

  // --- view ------------------------------------------------------------------------------------
  function toCanvas(u, v) {
    const { s, ox, oy } = state.view;
    return [(u + 0.5) * s + ox, (v + 0.5) * s + oy];
  }
  function toImage(ev) {
    const r = canvas.getBoundingClientRect();
    const { s, ox, oy } = state.view;
    return [(ev.clientX - r.left - ox) / s - 0.5, (ev.clientY - r.top - oy) / s - 0.5];
  }
  function fit() {
    const img = state.image;
    const stage = $("stage");
    const W = img ? img.naturalWidth : 640;
    const H = img ? img.naturalHeight : 480;
    const s = Math.min((stage.clientWidth - 16) / W, (stage.clientHeight - 16) / H);
    const dpr = window.devicePixelRatio || 1;
    canvas.style.width = `${W * s}px`;
    canvas.style.height = `${H * s}px`;
    canvas.width = Math.round(W * s * dpr);
    canvas.height = Math.round(H * s * dpr);
    state.view = { s, ox: 0, oy: 0, fit: s };
    draw();
  }

  // --- drawing ---------------------------------------------------------------------------------
  function polyline(c, pts, map) {
    c.beginPath();
    pts.forEach((p, i) => {
      const [x, y] = map(p[0], p[1]);
      if (i === 0) c.moveTo(x, y);
      else c.lineTo(x, y);
    });
    c.stroke();
  }

  function drawOverlay(c, map, scale) {
    const res = state.result;
    if (P && P.active()) P.drawOverlay(c, map);
    else if (res && $("show-grid").checked) {
      c.lineWidth = 1;
      c.strokeStyle = "rgba(0, 230, 255, 0.55)";
      for (const line of res.lines) polyline(c, line, map);
      const a = res.axes;
      const colours = { x: "#ff3b30", y: "#34c759", z: "#2f7bff" };
      if (a.origin) {
        c.lineWidth = 3;
        for (const k of ["x", "y", "z"]) {
          if (!a[k]) continue;
          c.strokeStyle = colours[k];
          polyline(c, [a.origin, a[k]], map);
          const [x, y] = map(a[k][0], a[k][1]);
          c.fillStyle = colours[k];
          c.font = "bold 13px sans-serif";
          c.fillText(k, x + 4, y - 4);
        }
      }
    }
    const pts = state.points;
    if (pts.length > 1 && $("plane-kind").value === "rectangle") {
      c.lineWidth = 1;
      c.strokeStyle = "rgba(255, 214, 10, 0.8)";
      c.setLineDash([5, 4]);
      polyline(c, pts.concat(pts.length === 4 ? [pts[0]] : []).map((p) => [p.u, p.v]), map);
      c.setLineDash([]);
    }
    pts.forEach((p, i) => {
      const [x, y] = map(p.u, p.v);
      c.lineWidth = 2;
      c.strokeStyle = i === state.selected ? "#ff2d55" : "#ffd60a";
      c.beginPath();
      c.arc(x, y, 6 * scale, 0, 2 * Math.PI);
      c.moveTo(x - 10 * scale, y);
      c.lineTo(x - 3 * scale, y);
      c.moveTo(x + 3 * scale, y);
      c.lineTo(x + 10 * scale, y);
      c.moveTo(x, y - 10 * scale);
      c.lineTo(x, y - 3 * scale);
      c.moveTo(x, y + 3 * scale);
      c.lineTo(x, y + 10 * scale);
      c.stroke();
      c.font = "bold 13px sans-serif";
      c.fillStyle = "#000";
      c.fillText(String(i + 1), x + 8 + 1, y + 16 + 1);
      c.fillStyle = c.strokeStyle;
      c.fillText(String(i + 1), x + 8, y + 16);
    });
    if (res && res.reprojected && $("show-reproj").checked) {
      c.lineWidth = 2;
      c.strokeStyle = "#ff00ff";
      for (const [u, v] of res.reprojected) {
        const [x, y] = map(u, v);
        c.beginPath();
        c.moveTo(x - 4, y - 4);
        c.lineTo(x + 4, y + 4);
        c.moveTo(x + 4, y - 4);
        c.lineTo(x - 4, y + 4);
        c.stroke();
      }
    }
  }

  function draw() {
    const dpr = window.devicePixelRatio || 1;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    const img = state.image;
    if (!img) return;
    const { s, ox, oy } = state.view;
    ctx.imageSmoothingEnabled = s < 2;
    ctx.drawImage(img, ox, oy, img.naturalWidth * s, img.naturalHeight * s);
    drawOverlay(ctx, toCanvas, 1);
    drawLoupe();
  }

  function drawLoupe() {
    const h = state.hover;
    if (!state.image || !h) {
      loupe.hidden = true;
      return;
    }
    loupe.hidden = false;
    const n = loupe.width;
    const z = LOUPE_ZOOM;
    const map = (u, v) => [(u - h.u) * z + n / 2, (v - h.v) * z + n / 2];
    lctx.setTransform(1, 0, 0, 1, 0, 0);
    lctx.fillStyle = "#222";
    lctx.fillRect(0, 0, n, n);
    lctx.imageSmoothingEnabled = false;
    const [x0, y0] = map(-0.5, -0.5);
    lctx.drawImage(state.image, x0, y0, state.image.naturalWidth * z, state.image.naturalHeight * z);
    drawOverlay(lctx, map, 1);
    lctx.strokeStyle = "rgba(255,255,255,0.9)";
    lctx.lineWidth = 1;
    lctx.beginPath();
    lctx.moveTo(n / 2, 0);
    lctx.lineTo(n / 2, n / 2 - 6);
    lctx.moveTo(n / 2, n / 2 + 6);
    lctx.lineTo(n / 2, n);
    lctx.moveTo(0, n / 2);
    lctx.lineTo(n / 2 - 6, n / 2);
    lctx.moveTo(n / 2 + 6, n / 2);
    lctx.lineTo(n, n / 2);
    lctx.stroke();
    lctx.fillStyle = "rgba(0,0,0,0.6)";
    lctx.fillRect(0, n - 18, n, 18);
    lctx.fillStyle = "#fff";
    lctx.font = "12px monospace";
    lctx.fillText(`${h.u.toFixed(2)}, ${h.v.toFixed(2)}`, 6, n - 5);
    // Beside the cursor, away from the edges of the stage.
    const stage = $("stage").getBoundingClientRect();
    let left = h.clientX - stage.left + 24;
    let top = h.clientY - stage.top + 24;
    if (left + n > stage.width) left -= n + 48;
    if (top + n > stage.height) top -= n + 48;
    loupe.style.left = `${left}px`;
    loupe.style.top = `${top}px`;
  }

  // --- points ----------------------------------------------------------------------------------
  function maxPoints() {
    const kind = $("plane-kind").value;
    if (kind === "rectangle") return 4;
    if (kind === "grid") return Math.max(0, +$("grid-cols").value * +$("grid-rows").value);
    return Infinity; // points, pitch
  }
  function snapshot() {
    state.undo.push(JSON.stringify(state.points));
    if (state.undo.length > 200) state.undo.shift();
  }
  function changed(structure = true) {
    if (structure) renderTable();
    else updateTableCoords();
    draw();
    requestSolve();
  }
  function hit(ev) {
    const r = canvas.getBoundingClientRect();
    let best = -1;
    let bestD = HIT;
    state.points.forEach((p, i) => {
      const [x, y] = toCanvas(p.u, p.v);
      const d = Math.hypot(ev.clientX - r.left - x, ev.clientY - r.top - y);
      if (d <= bestD) {
        best = i;
        bestD = d;
      }
    });
    return best;
  }
  function deletePoint(i) {
    if (i < 0 || i >= state.points.length) return;
    snapshot();
    state.points.splice(i, 1);
    state.selected = Math.min(i, state.points.length - 1);
    changed();
  }

  canvas.addEventListener("contextmenu", (ev) => ev.preventDefault());
  canvas.addEventListener("pointerdown", (ev) => {
    if (!state.image) return;
    canvas.focus();
    canvas.setPointerCapture(ev.pointerId);
    if (ev.button === 2 || ev.button === 1) {
      state.pan = { x: ev.clientX, y: ev.clientY, ox: state.view.ox, oy: state.view.oy };
      return;
    }
    if (ev.button !== 0) return;
    const i = hit(ev);
    const [u, v] = toImage(ev);
    if (i >= 0) {
      snapshot();
      state.selected = i;
      state.drag = { i, du: state.points[i].u - u, dv: state.points[i].v - v };
      changed();
      return;
    }
    if (P && P.active()) {
      if (!P.addPoint(u, v)) return;
    } else {
      if (state.points.length >= maxPoints()) {
        showError({ type: "", message: `all ${maxPoints()} points are placed: drag one to move it, or delete it first` });
        return;
      }
      snapshot();
      state.points.push({ u, v, x: null, y: null });
      state.selected = state.points.length - 1;
    }
    state.drag = { i: state.selected, du: 0, dv: 0 };
    changed();
  });
  canvas.addEventListener("pointermove", (ev) => {
    if (!state.image) return;
    if (state.pan) {
      state.view.ox = state.pan.ox + ev.clientX - state.pan.x;
      state.view.oy = state.pan.oy + ev.clientY - state.pan.y;
    }
    const [u, v] = toImage(ev);
    if (state.drag) {
      const p = state.points[state.drag.i];
      p.u = u + state.drag.du;
      p.v = v + state.drag.dv;
      state.hover = { u: p.u, v: p.v, clientX: ev.clientX, clientY: ev.clientY };
      changed(false);
      return;
    }
    state.hover = { u, v, clientX: ev.clientX, clientY: ev.clientY };
    draw();
  });
  const endDrag = () => {
    state.drag = null;
    state.pan = null;
  };
  canvas.addEventListener("pointerup", endDrag);
  canvas.addEventListener("pointercancel", endDrag);
  canvas.addEventListener("pointerleave", () => {
    if (!state.drag) {
      state.hover = null;
      draw();
    }
  });
  canvas.addEventListener("wheel", (ev) => {
    if (!state.image) return;
    ev.preventDefault();
    const r = canvas.getBoundingClientRect();
    const mx = ev.clientX - r.left;
    const my = ev.clientY - r.top;
    const v = state.view;
    const k = Math.exp(-ev.deltaY * 0.0015);
    const s = Math.min(Math.max(v.s * k, v.fit), v.fit * 64);
    v.ox = mx - ((mx - v.ox) * s) / v.s;
    v.oy = my - ((my - v.oy) * s) / v.s;
    v.s = s;
    const [u, w] = toImage(ev);
    if (!state.drag) state.hover = { u, v: w, clientX: ev.clientX, clientY: ev.clientY };
    draw();
  }, { passive: false });

  document.addEventListener("keydown", (ev) => {
    const tag = (ev.target.tagName || "").toLowerCase();
    if (tag === "input" || tag === "select") return;
    if ((ev.ctrlKey || ev.metaKey) && ev.key.toLowerCase() === "z") {
      ev.preventDefault();
      undo();
    } else if (ev.key === "Delete" || ev.key === "Backspace") {
      ev.preventDefault();
      deletePoint(state.selected);
    } else if (ev.key.startsWith("Arrow") && state.selected >= 0) {
      // Nudge the selected point: 1 px, or 0.1 px with Shift.
      ev.preventDefault();
      const d = ev.shiftKey ? 0.1 : 1;
      const p = state.points[state.selected];
      snapshot();
      if (ev.key === "ArrowLeft") p.u -= d;
      if (ev.key === "ArrowRight") p.u += d;
      if (ev.key === "ArrowUp") p.v -= d;
      if (ev.key === "ArrowDown") p.v += d;
      changed(false);
    } else if (P && P.active() && (ev.key === "n" || ev.key === "N") && !ev.ctrlKey && !ev.metaKey) {
      ev.preventDefault(); // the next element (Shift: the previous)
      P.nextElement(ev.key === "N" ? -1 : 1);
    }
  });
  function undo() {
    if (!state.undo.length) return;
    state.points = JSON.parse(state.undo.pop());
    state.selected = Math.min(state.selected, state.points.length - 1);
    changed();
  }
  $("undo").onclick = undo;
  $("delete").onclick = () => deletePoint(state.selected);
  $("clear").onclick = () => {
    if (!state.points.length) return;
    snapshot();
    state.points = [];
    state.selected = -1;
    changed();
  };
  $("fit").onclick = fit;
  $("show-grid").onchange = draw;
  $("show-reproj").onchange = draw;

  // --- the points table ------------------------------------------------------------------------
  function planeCoords() {
    const kind = $("plane-kind").value;
    const n = state.points.length;
    if (kind === "rectangle") {
      const w = +$("rect-w").value;
      const h = +$("rect-h").value;
      return [[0, 0], [w, 0], [w, h], [0, h]].slice(0, n);
    }
    if (kind === "grid") {
      const c = Math.max(1, +$("grid-cols").value);
      const s = +$("grid-s").value;
      return state.points.map((_, k) => [(k % c) * s, Math.floor(k / c) * s]);
    }
    return state.points.map((p) => [p.x, p.y]);
  }
  function numberInput(value, onchange, step = "any") {
    const el = document.createElement("input");
    el.type = "number";
    el.step = step;
    el.value = value === null || value === undefined ? "" : String(value);
    el.addEventListener("change", () => onchange(el.value === "" ? null : +el.value));
    return el;
  }
  function renderTable() {
    const body = $("points").tBodies[0];
    body.replaceChildren();
    const editable = $("plane-kind").value === "points";
    const pitch = P && P.active();
    const xy = pitch ? [] : planeCoords();
    state.points.forEach((p, i) => {
      const tr = body.insertRow();
      if (i === state.selected) tr.className = "selected";
      tr.insertCell().textContent = String(i + 1);
      for (const key of ["u", "v"]) {
        const td = tr.insertCell();
        td.className = key;
        td.appendChild(numberInput(p[key].toFixed(2), (val) => {
          if (val === null) return;
          snapshot();
          p[key] = val;
          changed(false);
        }));
      }
      if (pitch) {
        const td = tr.insertCell();
        td.colSpan = 2;
        td.className = "el";
        td.textContent = p.el || "";
      }
      for (const k of pitch ? [] : [0, 1]) {
        const td = tr.insertCell();
        if (editable) {
          td.appendChild(numberInput(p[k ? "y" : "x"], (val) => {
            p[k ? "y" : "x"] = val;
            changed(false);
          }));
        } else {
          td.textContent = xy[i] ? fmtNum(xy[i][k]) : "";
        }
      }
      const err = tr.insertCell();
      err.className = "err";
      const del = tr.insertCell().appendChild(document.createElement("button"));
      del.textContent = "×";
      del.title = "delete this point";
      del.onclick = () => deletePoint(i);
      tr.addEventListener("pointerdown", () => {
        state.selected = i;
        for (const row of body.rows) row.classList.toggle("selected", row === tr);
        draw();
      });
    });
    updateTableCoords();
  }
  function updateTableCoords() {
    const rows = $("points").tBodies[0].rows;
    const res = state.result;
    state.points.forEach((p, i) => {
      const tr = rows[i];
      if (!tr) return;
      tr.dataset.u = String(p.u); // full precision, for scripts and tests
      tr.dataset.v = String(p.v);
      if (p.el) tr.dataset.el = p.el;
      for (const key of ["u", "v"]) {
        const el = tr.querySelector(`td.${key} input`);
        if (el && document.activeElement !== el) el.value = p[key].toFixed(2);
      }
      let e = res && res.residuals && res.residuals[i] !== undefined ? res.residuals[i].toFixed(2) : "";
      if (P && P.active()) {
        const r = P.residual(p.el);
        e = r && r.rms !== null ? r.rms.toFixed(2) : "";
        tr.classList.toggle("flagged", Boolean(r && r.flagged));
      }
      tr.querySelector("td.err").textContent = e;
    });
  }
  function fmtNum(x) {
    return Number.isInteger(x) ? String(x) : x.toPrecision(6).replace(/\.?0+$/, "");
  }

  // --- the plane and the options ---------------------------------------------------------------
  const HELP = {
    rectangle: "Click the 4 corners in order around the rectangle: (0, 0), then (W, 0) along " +
      "the side of length W, then (W, H), then (0, H).",
    grid: "Click grid points row by row: (0, 0), (S, 0), … along the first row of COLS " +
      "points, then the next row. Any 4 or more, in that order.",
    points: "Click any 4 or more points on the plane and type their plane coordinates x, y " +
      "in the table (same unit on both axes).",
    pitch: "Pick an element on the diagram, then click on the photo: 2 or more points " +
      "anywhere along a line, 3 or more on a circle or arc, 1 on a keypoint. N: next element " +
      "(Shift+N: previous); the err column is the element's residual RMS.",
  };
  let pitchMode = false;
  const saved = { points: [], undo: [] }; // the other mode's clicks
  function planeChanged() {
    const kind = $("plane-kind").value;
    for (const el of document.querySelectorAll("[data-plane]")) el.hidden = el.dataset.plane !== kind;
    $("plane-help").textContent = HELP[kind];
    const pitch = kind === "pitch";
    if (pitch !== pitchMode) { // the pitch's clicks and the plane's are kept apart
      [saved.points, state.points] = [state.points, saved.points];
      [saved.undo, state.undo] = [state.undo, saved.undo];
      state.selected = -1;
      state.result = null;
      pitchMode = pitch;
    }
    $("export-input").hidden = pitch;
    $("units").parentElement.hidden = pitch; // a pitch is in metres
    const head = $("points").tHead.rows[0].cells;
    head[3].textContent = pitch ? "element" : "x";
    head[3].colSpan = pitch ? 2 : 1;
    head[4].hidden = pitch;
    renderTable();
    draw();
    requestSolve();
  }
  $("plane-kind").onchange = planeChanged;
  for (const id of ["rect-w", "rect-h", "grid-cols", "grid-rows", "grid-s", "units"]) {
    $(id).addEventListener("input", () => {
      renderTable();
      requestSolve();
    });
  }
  function optionsChanged() {
    const mode = $("pp-mode").value;
    $("pp-known").hidden = mode !== "known";
    $("pp-prior").hidden = mode === "centre";
    $("pp-sigma").placeholder = mode === "known" ? "fixed" : "0.03 × diagonal";
    if (mode === "known" && $("cx").value === "" && state.image) {
      $("cx").value = String((state.image.naturalWidth - 1) / 2);
      $("cy").value = String((state.image.naturalHeight - 1) / 2);
    }
    requestSolve();
  }
  for (const id of ["solver", "pp-mode", "alpha-mode", "distortion"]) $(id).onchange = optionsChanged;
  for (const id of ["cx", "cy", "pp-sigma", "sigma"]) $(id).addEventListener("input", optionsChanged);

  function options() {
    const num = (id) => ($(id).value === "" ? null : +$(id).value);
    const mode = $("pp-mode").value;
    return {
      solver: $("solver").value,
      principal_point: mode,
      cx: num("cx"),
      cy: num("cy"),
      principal_point_sigma: mode === "centre" ? null : num("pp-sigma"),
      alpha: $("alpha-mode").value,
      distortion: $("distortion").value,
      sigma: num("sigma"),
    };
  }
  function request() {
    const kind = $("plane-kind").value;
    const plane = { kind };
    if (kind === "rectangle") {
      plane.width = +$("rect-w").value;
      plane.height = +$("rect-h").value;
    } else if (kind === "grid") {
      plane.cols = +$("grid-cols").value;
      plane.rows = +$("grid-rows").value;
      plane.spacing = +$("grid-s").value;
    } else {
      plane.object_points = state.points.map((p) => [p.x, p.y]);
    }
    return {
      image_points: state.points.map((p) => [p.u, p.v]),
      image_size: [state.image.naturalWidth, state.image.naturalHeight],
      plane,
      units: $("units").value.trim(),
      photo: state.name,
      options: options(),
    };
  }

  // --- solving: on every change; one request in flight, the latest state wins ------------------
  let inFlight = false;
  let dirty = false;
  function requestSolve() {
    dirty = true;
    if (!inFlight) send();
  }
  async function send() {
    dirty = false;
    if (!state.image) return;
    const pitch = P && P.active();
    const wait = pitch ? P.waiting() : state.points.length < 4 ? `${state.points.length} of at least 4 points placed.` : null;
    if (wait) {
      setResult(null);
      showError(null);
      $("values").tBodies[0].replaceChildren();
      $("method").textContent = wait;
      document.body.dataset.solved = "none";
      return;
    }
    inFlight = true;
    document.body.dataset.solved = "pending";
    let answer;
    try {
      const r = await fetch(pitch ? "/api/pitch" : "/api/solve", {
        method: "POST",
        headers: { "Content-Type": "application/json" },
        body: JSON.stringify(pitch ? P.request(options()) : request()),
      });
      answer = await r.json();
    } catch (e) {
      answer = { ok: false, error: { type: "", message: "the planecam server does not answer: is `planecam ui` still running?" } };
    }
    inFlight = false;
    if (dirty || pitch !== Boolean(P && P.active())) {
      send();
      return;
    }
    if (answer.ok) {
      showError(null);
      setResult(answer);
    } else {
      setResult(null);
      showError(answer.error);
    }
    document.body.dataset.solved = answer.ok ? "ok" : "error";
  }

  const ERROR_TITLES = {
    DegenerateError: "Degenerate configuration",
    NoRealSolutionError: "No real solution",
    InvalidInputError: "Cannot solve",
  };
  function showError(err) {
    const box = $("error");
    box.hidden = !err;
    if (!err) return;
    const title = ERROR_TITLES[err.type] || (err.type ? "Error" : "");
    box.replaceChildren();
    if (title) box.appendChild(document.createElement("strong")).textContent = `${title}: `;
    box.appendChild(document.createTextNode(err.message));
  }

  // A value and its std as two cells: "974.24 px" and "± 81" ("fixed" for a fixed one).
  function pm(q, digits, unit = "") {
    if (!q || q.value === null || q.value === undefined) return ["—", ""];
    return [q.value.toFixed(digits) + unit, sd(q.std)];
  }
  function sd(std) {
    if (std === null || std === undefined) return "";
    return std === 0 ? "fixed" : `± ${Number(std.toPrecision(2))}`;
  }
  function setResult(res) {
    state.result = res;
    for (const id of ["export-input", "export-result", "export-blender"]) $(id).disabled = !res;
    if (P) P.setResult(P.active() ? res : null);
    updateTableCoords();
    draw();
    const body = $("values").tBodies[0];
    body.replaceChildren();
    $("warnings").replaceChildren();
    if (!res) return;
    const q = res.summary;
    const units = res.result.units ? ` ${res.result.units}` : "";
    const [cx, cy] = res.principal_point;
    const std = res.result.std || {};
    const rows = [
      ["f", "f", ...pm(q.f, 2, " px")],
      ["f35", "35 mm equivalent", ...pm(q.f35, 1, " mm")],
      ["fov-h", "field of view, horizontal", ...pm(q.fov_horizontal, 2, "°")],
      ["fov-v", "field of view, vertical", ...pm(q.fov_vertical, 2, "°")],
      ["fov-d", "field of view, diagonal", ...pm(q.fov_diagonal, 2, "°")],
      ["alpha", "alpha = fy / fx", ...pm(q.alpha, 5)],
      ["pp", "principal point", `(${cx.toFixed(2)}, ${cy.toFixed(2)}) px`,
        !std.cx ? sd(std.cx === undefined ? 0 : std.cx)
          : `± (${Number(std.cx.toPrecision(2))}, ${Number(std.cy.toPrecision(2))})`],
      ...["k1", "k2"].filter((k, i) => res.result.dist && (res.result.dist[i] || std[k]))
        .map((k) => [k, `distortion ${k}`,
          res.result.dist[k === "k1" ? 0 : 1].toFixed(5), sd(std[k])]),
      ["x", "camera x (plane frame)", ...pm(q.x, 3, units)],
      ["y", "camera y", ...pm(q.y, 3, units)],
      ["z", "camera z (z = x × y)", ...pm(q.z, 3, units)],
      ["distance", "distance to the origin", ...pm(q.distance, 3, units)],
      ["height", "distance to the plane", ...pm(q.height, 3, units)],
      ["tilt", "tilt (0° = facing the plane)", ...pm(q.tilt, 2, "°")],
      ["rms", "reprojection RMS", ...pm(q.reprojection_error, 3, " px")],
      ["kappa", "conditioning κ (eq. 11)",
        res.conditioning === null || res.conditioning === undefined ? "—" : res.conditioning.toFixed(3), ""],
    ];
    if (P && P.active()) P.resultRows(rows, q, pm);
    for (const [id, label, value, spread] of rows) {
      const tr = body.insertRow();
      tr.id = `res-${id}`;
      tr.insertCell().textContent = label;
      const v = tr.insertCell();
      v.className = "v";
      v.textContent = value;
      const s = tr.insertCell();
      s.className = "s";
      s.textContent = spread;
    }
    for (const w of res.warnings) $("warnings").appendChild(document.createElement("li")).textContent = w;
    const r = res.result;
    $("method").textContent = `${r.method}, ${r.n_points} points` +
      (r.iterations !== undefined
        ? `, ${r.iterations} iteration${r.iterations === 1 ? "" : "s"} from the ${r.start} start`
        : "") +
      (res.spacing === undefined ? `, ${res.element_residuals.length} elements.` : `; grid step ${fmtNum(res.spacing)}${units}.`);
  }

  // --- exports ---------------------------------------------------------------------------------
  function download(name, text, type) {
    const a = document.createElement("a");
    a.href = URL.createObjectURL(new Blob([text], { type }));
    a.download = name;
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  }
  const stem = () => (state.name || "photo").replace(/\.[^.]*$/, "");
  $("export-input").onclick = () => download(`${stem()}.planecam.json`, JSON.stringify(state.result.exports.solve_input, null, 1) + "\n", "application/json");
  $("export-result").onclick = () => download(`${stem()}.result.json`, JSON.stringify(state.result.result, null, 2) + "\n", "application/json");
  $("export-blender").onclick = () => download(`${stem()}_blender_camera.py`, state.result.exports.blender, "text/x-python");

  // --- loading a photo -------------------------------------------------------------------------
  function loadPhoto(url, name) {
    const img = new Image();
    img.onload = () => {
      state.image = img;
      state.name = name;
      if (state.points.length) snapshot();
      state.points = [];
      state.selected = -1;
      state.result = null;
      $("hint").hidden = true;
      $("photo-info").textContent = `${name}, ${img.naturalWidth} × ${img.naturalHeight} px`;
      $("cx").value = "";
      $("cy").value = "";
      fit();
      changed();
    };
    img.onerror = () => showError({ type: "", message: `${name}: not a JPEG or PNG image the browser can read` });
    img.src = url;
  }
  function loadFile(file) {
    if (!file) return;
    if (!/^image\/(jpeg|png)$/.test(file.type)) {
      showError({ type: "", message: `${file.name}: open a JPEG or PNG photo` });
      return;
    }
    loadPhoto(URL.createObjectURL(file), file.name);
  }
  $("file").onchange = (ev) => loadFile(ev.target.files[0]);
  document.addEventListener("dragover", (ev) => ev.preventDefault());
  document.addEventListener("drop", (ev) => {
    ev.preventDefault();
    loadFile(ev.dataTransfer.files[0]);
  });
  window.addEventListener("resize", fit);

  // The pitch mode (pitch.js) reaches the page through these.
  const P = window.PlanecamPitch
    ? window.PlanecamPitch({ $, state, draw, changed, snapshot, showError, polyline, download, stem })
    : null;
  planeChanged();
  optionsChanged();
  fit();
  if (P) P.start();
  fetch("/api/config").then((r) => r.json()).then((cfg) => {
    $("version").textContent = `planecam ${cfg.version}`;
    if (cfg.photo) loadPhoto(cfg.photo.url, cfg.photo.name);
  }).catch(() => {});
})();
