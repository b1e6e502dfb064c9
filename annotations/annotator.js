// The rliac annotator: paints a per-pixel label map (0 not salient, 1 salient,
// 2 ignore) over a frame with superpixel fill and a brush, draws boxes, and
// saves through the server's JSON API (masks as column-major COCO RLE counts).
"use strict";

(() => {
  const TOKEN = new URLSearchParams(location.search).get("token") || "";
  const NOT_SALIENT = 0, SALIENT = 1, IGNORE = 2;
  const KEY_LABELS = { "1": SALIENT, "2": NOT_SALIENT, "3": IGNORE };
  // Opaque colours: the overlay canvas is made translucent by CSS, so its
  // pixels keep exact values (what the page shows can be read back).
  const COLOURS = [[0, 0, 0, 0], [255, 0, 0, 255], [0, 120, 255, 255]];
  const BORDER = [255, 255, 0, 255];
  const UNDO_DEPTH = 100;
  const AUTOSAVE_MS = 15000;

  const $ = (id) => document.getElementById(id);
  const canvases = { image: $("image"), overlay: $("overlay"), borders: $("borders"), boxes: $("boxes") };
  const S = {
    state: null, index: 0, frame: null, W: 0, H: 0,
    labels: null, superpixels: [null, null], members: [null, null], scale: 0,
    tool: "fill", label: SALIENT, radius: 8, overlay: true,
    boxes: null, selected: -1, undo: [], redo: [], dirty: false, saving: null,
    since: performance.now(), stroke: null,
  };

  // -- server ---------------------------------------------------------------------

  async function api(path, body) {
    const options = { headers: { "X-Rliac-Token": TOKEN }, cache: "no-store" };
    if (body !== undefined) {
      options.method = "POST";
      options.headers["Content-Type"] = "application/json";
      options.body = JSON.stringify(body);
    }
    const answer = await fetch(path, options);
    if (!answer.ok) {
      let text = answer.statusText;
      try { text = (await answer.json()).error || text; } catch (_) { /* not JSON */ }
      throw new Error(`${answer.status}: ${text}`);
    }
    return answer;
  }

  function say(text, state) {
    $("message").textContent = text;
    if (state) document.body.dataset.state = state;
  }

  // -- RLE (column-major, zeros first, as COCO) -----------------------------------

  function encode(value) {
    const { W, H, labels } = S;
    const counts = [];
    let current = false, run = 0;
    for (let x = 0; x < W; x++) {
      for (let y = 0, p = x; y < H; y++, p += W) {
        const on = labels[p] === value;
        if (on !== current) { counts.push(run); run = 0; current = on; }
        run++;
      }
    }
    counts.push(run);
    return { size: [H, W], counts };
  }

  function decodeInto(rle, value, labels) {
    const { W, H } = S;
    let k = 0, on = false;
    for (const count of rle.counts) {
      if (on) {
        for (let i = k; i < k + count; i++) {
          const x = Math.floor(i / H), y = i - x * H;
          labels[y * W + x] = value;
        }
      }
      k += count;
      on = !on;
    }
  }

  // -- drawing --------------------------------------------------------------------

  function sizeCanvases() {
    for (const c of Object.values(canvases)) { c.width = S.W; c.height = S.H; }
  }

  function drawOverlay() {
    const ctx = canvases.overlay.getContext("2d");
    const img = ctx.createImageData(S.W, S.H);
    const d = img.data, labels = S.labels;
    for (let p = 0, q = 0; p < labels.length; p++, q += 4) {
      const c = COLOURS[labels[p]];
      d[q] = c[0]; d[q + 1] = c[1]; d[q + 2] = c[2]; d[q + 3] = c[3];
    }
    ctx.putImageData(img, 0, 0);
    canvases.overlay.hidden = !S.overlay;
  }

  function drawBorders() {
    const ctx = canvases.borders.getContext("2d");
    const img = ctx.createImageData(S.W, S.H);
    const sp = S.superpixels[S.scale], d = img.data, W = S.W, H = S.H;
    for (let y = 0; y < H; y++) {
      for (let x = 0; x < W; x++) {
        const p = y * W + x;
        if ((x + 1 < W && sp[p] !== sp[p + 1]) || (y + 1 < H && sp[p] !== sp[p + W])) {
          d.set(BORDER, p * 4);
        }
      }
    }
    ctx.putImageData(img, 0, 0);
  }

  function drawBoxes() {
    const ctx = canvases.boxes.getContext("2d");
    ctx.clearRect(0, 0, S.W, S.H);
    const all = (S.boxes || []).slice();
    if (S.stroke && S.stroke.box) all.push(S.stroke.box);
    all.forEach((b, i) => {
      ctx.lineWidth = Math.max(1, Math.round(S.W / 320));
      ctx.strokeStyle = i === S.selected ? "#ff9800" : "#00e676";
      ctx.strokeRect(b.x_min + 0.5, b.y_min + 0.5, b.x_max - b.x_min - 1, b.y_max - b.y_min - 1);
    });
    const list = $("box-list");
    list.replaceChildren();
    (S.boxes || []).forEach((b, i) => {
      const li = document.createElement("li");
      li.textContent = `${b.label} ${Math.round(b.x_max - b.x_min)}x${Math.round(b.y_max - b.y_min)}`;
      li.className = i === S.selected ? "selected" : "";
      li.addEventListener("click", () => { S.selected = i; drawBoxes(); });
      const del = document.createElement("button");
      del.type = "button";
      del.textContent = "\u00d7";
      del.title = "delete this box";
      del.addEventListener("click", (ev) => {
        ev.stopPropagation();
        snapshot();
        S.boxes.splice(i, 1);
        S.selected = -1;
        changed();
      });
      li.appendChild(del);
      list.appendChild(li);
    });
  }

  function redraw() { drawOverlay(); drawBoxes(); }

  function showProgress() {
    const counts = S.state.counts;
    const done = counts.done + counts.reviewed;
    $("progress").textContent = `${done} / ${S.state.frames.length} done`;
    const f = S.state.frames[S.index];
    $("frame-name").textContent = `${S.index + 1}/${S.state.frames.length} ${f.name}`;
    $("frame-status").textContent = f.status + (S.dirty ? " (unsaved)" : "");
  }

  function showTools() {
    document.querySelectorAll("[data-tool]").forEach((b) => b.classList.toggle("active", b.dataset.tool === S.tool));
    document.querySelectorAll("[data-label]").forEach((b) => b.classList.toggle("active", Number(b.dataset.label) === S.label));
    $("brush-size").value = String(S.radius);
    $("brush-value").textContent = String(S.radius);
    $("scale").firstChild.textContent = `Superpixels: ${S.scale ? "fine" : "coarse"} `;
    $("overlay-toggle").firstChild.textContent = `Labels ${S.overlay ? "shown" : "hidden"} `;
  }

  // -- edits ----------------------------------------------------------------------

  function snapshot() {
    S.undo.push({ labels: S.labels.slice(), boxes: S.boxes && S.boxes.map((b) => ({ ...b })) });
    if (S.undo.length > UNDO_DEPTH) S.undo.shift();
    S.redo = [];
  }

  function changed() { S.dirty = true; redraw(); showProgress(); }

  function restore(from, to) {
    const step = from.pop();
    if (!step) return;
    to.push({ labels: S.labels, boxes: S.boxes });
    S.labels = step.labels;
    S.boxes = step.boxes;
    S.selected = -1;
    changed();
  }

  function members(scale) {
    // Pixels of every superpixel, as one sorted index array (counting sort).
    if (S.members[scale]) return S.members[scale];
    const sp = S.superpixels[scale];
    let n = 0;
    for (let p = 0; p < sp.length; p++) if (sp[p] >= n) n = sp[p] + 1;
    const start = new Int32Array(n + 1);
    for (let p = 0; p < sp.length; p++) start[sp[p] + 1]++;
    for (let i = 0; i < n; i++) start[i + 1] += start[i];
    const fill = start.slice(0, n), pixels = new Int32Array(sp.length);
    for (let p = 0; p < sp.length; p++) pixels[fill[sp[p]]++] = p;
    S.members[scale] = { start, pixels };
    return S.members[scale];
  }

  function fillAt(x, y) {
    const sp = S.superpixels[S.scale][y * S.W + x];
    const { start, pixels } = members(S.scale);
    for (let i = start[sp]; i < start[sp + 1]; i++) S.labels[pixels[i]] = S.label;
  }

  function paintDisk(cx, cy) {
    const r = S.radius, r2 = r * r;
    for (let y = Math.max(0, cy - r); y <= Math.min(S.H - 1, cy + r); y++) {
      for (let x = Math.max(0, cx - r); x <= Math.min(S.W - 1, cx + r); x++) {
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r2) S.labels[y * S.W + x] = S.label;
      }
    }
  }

  function paintLine(x0, y0, x1, y1) {
    const steps = Math.ceil(Math.hypot(x1 - x0, y1 - y0) / Math.max(1, S.radius / 2));
    for (let i = 1; i <= steps; i++) {
      paintDisk(Math.round(x0 + (x1 - x0) * i / steps), Math.round(y0 + (y1 - y0) * i / steps));
    }
  }

  function pixelOf(ev) {
    const r = canvases.boxes.getBoundingClientRect();
    const x = Math.floor((ev.clientX - r.left) * S.W / r.width);
    const y = Math.floor((ev.clientY - r.top) * S.H / r.height);
    return [Math.min(S.W - 1, Math.max(0, x)), Math.min(S.H - 1, Math.max(0, y))];
  }

  function onDown(ev) {
    if (!S.labels || ev.button !== 0) return;
    ev.preventDefault();
    canvases.boxes.setPointerCapture(ev.pointerId);
    const [x, y] = pixelOf(ev);
    S.stroke = { x, y, x0: x, y0: y };
    if (S.tool === "box") { S.stroke.box = { x_min: x, y_min: y, x_max: x + 1, y_max: y + 1 }; drawBoxes(); return; }
    snapshot();
    if (S.tool === "fill") fillAt(x, y); else paintDisk(x, y);
    changed();
  }

  function onMove(ev) {
    if (!S.stroke) return;
    const [x, y] = pixelOf(ev);
    if (x === S.stroke.x && y === S.stroke.y) return;
    if (S.tool === "box") {
      const s = S.stroke;
      s.box = { x_min: Math.min(s.x0, x), y_min: Math.min(s.y0, y), x_max: Math.max(s.x0, x) + 1, y_max: Math.max(s.y0, y) + 1 };
      drawBoxes();
    } else {
      if (S.tool === "fill") fillAt(x, y); else paintLine(S.stroke.x, S.stroke.y, x, y);
      drawOverlay();
    }
    S.stroke.x = x; S.stroke.y = y;
  }

  function onUp() {
    const stroke = S.stroke;
    S.stroke = null;
    if (!stroke || S.tool !== "box") return;
    const b = stroke.box;
    if (b.x_max - b.x_min >= 2 && b.y_max - b.y_min >= 2) {
      snapshot();
      S.boxes = S.boxes || [];
      S.boxes.push({ ...b, label: $("box-label").value.trim() || "object", instance: "" });
      S.selected = S.boxes.length - 1;
      changed();
    } else {
      drawBoxes();
    }
  }

  async function grabcut() {
    const b = S.boxes && S.boxes[S.selected];
    if (!b) { say("select or draw a box first"); return; }
    say("GrabCut...");
    const answer = await (await api(`/api/frames/${S.index}/grabcut`, { box: [b.x_min, b.y_min, b.x_max, b.y_max] })).json();
    snapshot();
    const found = new Uint8Array(S.labels.length);
    decodeInto(answer.salient, 1, found);
    for (let y = Math.floor(b.y_min); y < Math.ceil(b.y_max); y++) {
      for (let x = Math.floor(b.x_min); x < Math.ceil(b.x_max); x++) {
        const p = y * S.W + x;
        if (S.labels[p] === IGNORE) continue;
        S.labels[p] = found[p] ? SALIENT : NOT_SALIENT;
      }
    }
    say("");
    changed();
  }

  async function boxesFromMask() {
    const answer = await (await api(`/api/frames/${S.index}/boxes`, { salient: encode(SALIENT) })).json();
    snapshot();
    const label = $("box-label").value.trim() || "object";
    S.boxes = answer.boxes.map((b) => ({ ...b, label }));
    S.selected = -1;
    changed();
  }

  // -- frames ---------------------------------------------------------------------

  async function save(status) {
    if (S.saving) await S.saving;
    const body = {
      salient: encode(SALIENT), ignore: encode(IGNORE), boxes: S.boxes,
      area: $("area").value.trim() || null, status,
      seconds: (performance.now() - S.since) / 1000,
    };
    const index = S.index;
    S.saving = (async () => {
      say("saving...", "saving");
      const answer = await (await api(`/api/frames/${index}`, body)).json();
      S.state.counts = answer.counts;
      S.state.frames[index].status = answer.status;
      if (index === S.index) { S.dirty = false; S.since = performance.now(); }
      say(`saved ${S.state.frames[index].name}`, "ready");
      showProgress();
    })();
    try { await S.saving; } finally { S.saving = null; }
  }

  async function load(index) {
    say("loading...", "loading");
    const [frame, image, sp] = await Promise.all([
      api(`/api/frames/${index}`).then((a) => a.json()),
      api(`/api/frames/${index}/image`).then((a) => a.blob()).then((b) => createImageBitmap(b)),
      api(`/api/frames/${index}/superpixels`).then((a) => a.arrayBuffer()),
    ]);
    Object.assign(S, { index, frame, W: frame.width, H: frame.height, undo: [], redo: [], selected: -1 });
    const n = frame.width * frame.height;
    S.superpixels = [new Uint16Array(sp, 0, n), new Uint16Array(sp, 2 * n, n)];
    S.members = [null, null];
    S.labels = new Uint8Array(n);
    decodeInto(frame.salient, SALIENT, S.labels);
    decodeInto(frame.ignore, IGNORE, S.labels);
    S.boxes = frame.boxes;
    S.dirty = false;
    S.since = performance.now();
    $("area").value = frame.area || "";
    sizeCanvases();
    canvases.image.getContext("2d").drawImage(image, 0, 0);
    drawBorders();
    redraw();
    showProgress();
    members(S.scale);
    say("", "ready");
  }

  async function go(step) {
    const next = S.index + step;
    if (next < 0 || next >= S.state.frames.length) return;
    if (S.dirty) await save(null);
    await load(next);
  }

  // -- input ----------------------------------------------------------------------

  const ACTIONS = {
    f: () => { S.tool = "fill"; showTools(); },
    b: () => { S.tool = "brush"; showTools(); },
    x: () => { S.tool = "box"; showTools(); },
    v: () => { S.scale = 1 - S.scale; drawBorders(); showTools(); },
    o: () => { S.overlay = !S.overlay; drawOverlay(); showTools(); },
    z: () => restore(S.undo, S.redo),
    y: () => restore(S.redo, S.undo),
    "[": () => { S.radius = Math.max(1, S.radius - 1); showTools(); },
    "]": () => { S.radius = Math.min(60, S.radius + 1); showTools(); },
    g: () => grabcut(),
    c: () => boxesFromMask(),
    s: () => save("done"),
    r: () => save("reviewed"),
    n: () => go(1),
    p: () => go(-1),
    arrowright: () => go(1),
    arrowleft: () => go(-1),
    delete: () => {
      if (S.selected < 0 || !S.boxes) return;
      snapshot(); S.boxes.splice(S.selected, 1); S.selected = -1; changed();
    },
  };

  function run(action) {
    Promise.resolve().then(action).catch((err) => say(`error: ${err.message}`, "error"));
  }

  function onKey(ev) {
    if (ev.target instanceof HTMLInputElement && ev.target.type === "text") return;
    let key = ev.key.toLowerCase();
    if ((ev.ctrlKey || ev.metaKey) && key === "z") key = ev.shiftKey ? "y" : "z";
    else if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
    if (key in KEY_LABELS) { S.label = KEY_LABELS[key]; showTools(); ev.preventDefault(); return; }
    if (key === "backspace") key = "delete";
    const action = ACTIONS[key];
    if (action && S.labels) { ev.preventDefault(); run(action); }
  }

  function wire() {
    canvases.boxes.addEventListener("pointerdown", onDown);
    canvases.boxes.addEventListener("pointermove", onMove);
    canvases.boxes.addEventListener("pointerup", onUp);
    canvases.boxes.addEventListener("pointercancel", onUp);
    document.addEventListener("keydown", onKey);
    document.querySelectorAll("[data-tool]").forEach((b) => b.addEventListener("click", () => { S.tool = b.dataset.tool; showTools(); }));
    document.querySelectorAll("[data-label]").forEach((b) => b.addEventListener("click", () => { S.label = Number(b.dataset.label); showTools(); }));
    $("brush-size").addEventListener("input", (ev) => { S.radius = Number(ev.target.value); showTools(); });
    const buttons = { scale: "v", "overlay-toggle": "o", undo: "z", redo: "y", grabcut: "g", components: "c", prev: "p", next: "n", save: "s", review: "r" };
    for (const [id, key] of Object.entries(buttons)) $(id).addEventListener("click", () => run(ACTIONS[key]));
    $("area").addEventListener("input", () => { S.dirty = true; showProgress(); });
    window.addEventListener("beforeunload", (ev) => {
      if (!S.dirty) return;
      ev.preventDefault();
      ev.returnValue = "";
    });
    setInterval(() => { if (S.dirty && !S.saving && !S.stroke) run(() => save(null)); }, AUTOSAVE_MS);
  }

  async function start() {
    wire();
    showTools();
    S.state = await (await api("/api/state")).json();
    $("dataset").textContent = `${S.state.dataset} \u2014 ${S.state.file}`;
    const list = $("areas");
    for (const area of S.state.areas) {
      const option = document.createElement("option");
      option.value = area;
      list.appendChild(option);
    }
    if (!S.state.frames.length) { say("no frames in this file", "error"); return; }
    await load(S.state.start);
  }

  run(start);
})();
