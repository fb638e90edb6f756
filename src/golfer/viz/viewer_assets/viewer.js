// golfer web viewer: draws the scenario data embedded in this page on one canvas.
// World coordinates are metres relative to each scenario's origin, y up. Map layers are built
// once per scenario as Path2D objects in world units; each frame sets the view transform and
// strokes them, so a frame costs a few draw calls however many map points there are.
"use strict";
(function () {
  const DATA = JSON.parse(document.getElementById("golfer-data").textContent);
  const K = DATA.constants;
  const FUTURE = K.future_steps;
  const TIMES = K.time_names;
  const TYPE_COLOR = { 1: "#1f77b4", 2: "#2ca02c", 3: "#9467bd" };
  const OTHER_COLOR = "#7f7f7f";
  const SDC_COLOR = "#ff7f0e";
  const TARGET_EDGE = "#d62728";
  const SIGNAL_COLOR = {
    0: "#aaaaaa", 1: "#d62728", 2: "#ffbf00", 3: "#2ca02c", 4: "#d62728",
    5: "#ffbf00", 6: "#2ca02c", 7: "#ff7f7f", 8: "#ffe080",
  };
  // One hue family per target (as in the PNGs and GIFs): likelier modes are darker.
  const HUES = K.target_hues;
  const DASHES = [[], [7, 4], [2, 3], [10, 3, 2, 3]];
  const STYLE = {
    lane: { stroke: "#c8c8c8", width: 0.8 },
    lane_junction: { stroke: "#c8c8c8", width: 0.8, dash: [1, 2] },
    line_white: { stroke: "#9a9a9a", width: 1 },
    line_white_broken: { stroke: "#9a9a9a", width: 1, dash: [4, 3] },
    line_yellow: { stroke: "#e0b000", width: 1 },
    line_yellow_broken: { stroke: "#e0b000", width: 1, dash: [4, 3] },
    road_edge: { stroke: "#303030", width: 1.2 },
    median: { stroke: "#303030", width: 1.2, dash: [6, 2] },
    crosswalk: { fill: "rgba(176,176,255,0.5)" },
    speed_bump: { fill: "rgba(255,176,176,0.5)" },
    driveway: { fill: "rgba(216,232,208,0.5)" },
    stop_sign: { point: "#d62728" },
  };
  const LAYERS = [
    ["map", "map"], ["signals", "traffic signals"], ["history", "history (1.1 s)"],
    ["truth", "ground truth"], ["predictions", "predicted modes"], ["markers", "mode positions at t"],
  ];

  function bytes(b64) {
    const s = atob(b64);
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  }
  const f32 = (b) => (b ? new Float32Array(bytes(b).buffer) : new Float32Array(0));
  const i32 = (b) => (b ? new Int32Array(bytes(b).buffer) : new Int32Array(0));
  const i8 = (b) => (b ? new Int8Array(bytes(b).buffer) : new Int8Array(0));
  const u8 = (b) => (b ? bytes(b) : new Uint8Array(0));

  const $ = (id) => document.getElementById(id);
  const canvas = $("canvas");
  const ctx = canvas.getContext("2d");
  const state = {
    index: -1, scene: null, step: 0, playing: false, lastTick: 0,
    view: { cx: 0, cy: 0, scale: 4 }, layers: {}, files: DATA.files.map(() => true),
    hidden: new Set(), focus: null, hover: null, frameMs: [], drawn: { agents: 0, modes: 0 },
    mapCache: { canvas: document.createElement("canvas"), key: "" },
  };
  for (const [key] of LAYERS) state.layers[key] = true;

  // --- decoding -------------------------------------------------------------------------------
  function decode(sc) {
    if (sc._d) return sc._d;
    const pts = f32(sc.map.points);
    const feats = i32(sc.map.features);
    const paths = {};
    const stops = [];
    for (const name of K.map_styles) paths[name] = new Path2D();
    for (let f = 0; f < sc.map.num_features; f++) {
      const name = K.map_styles[feats[3 * f]];
      const start = feats[3 * f + 1], n = feats[3 * f + 2];
      if (n === 0) continue;
      if (name === "stop_sign") { stops.push([pts[2 * start], pts[2 * start + 1]]); continue; }
      const p = paths[name];
      p.moveTo(pts[2 * start], pts[2 * start + 1]);
      for (let i = 1; i < n; i++) p.lineTo(pts[2 * (start + i)], pts[2 * (start + i) + 1]);
      if (STYLE[name].fill) p.closePath();
    }
    const a = sc.agents;
    const d = {
      paths, stops, numPoints: pts.length / 2,
      x: f32(a.x), y: f32(a.y), h: f32(a.heading), v: f32(a.speed), valid: u8(a.valid),
      sigXY: f32(sc.signals.xy), sigState: i8(sc.signals.states),
      targets: new Set(sc.targets),
      preds: sc.predictions.map((file) => file.map((t) => ({ ...t, traj: f32(t.xy) }))),
      hue: {},
    };
    sc.targets.forEach((agent, i) => { d.hue[a.ids[agent]] = HUES[i % HUES.length]; });
    for (const file of sc.predictions) {
      for (const t of file) {
        if (!(t.track in d.hue)) d.hue[t.track] = HUES[Object.keys(d.hue).length % HUES.length];
      }
    }
    sc._d = d;
    return d;
  }

  // --- view -------------------------------------------------------------------------------------
  function size() {
    const r = canvas.getBoundingClientRect();
    return { w: Math.max(1, r.width), h: Math.max(1, r.height) };
  }
  function resize() {
    const dpr = window.devicePixelRatio || 1;
    const { w, h } = size();
    canvas.width = Math.round(w * dpr);
    canvas.height = Math.round(h * dpr);
    draw();
  }
  function toScreen(x, y) {
    const { w, h } = size();
    const v = state.view;
    return [w / 2 + (x - v.cx) * v.scale, h / 2 - (y - v.cy) * v.scale];
  }
  function toWorld(sx, sy) {
    const { w, h } = size();
    const v = state.view;
    return [v.cx + (sx - w / 2) / v.scale, v.cy - (sy - h / 2) / v.scale];
  }
  function fit(track) {
    const sc = state.scene;
    if (!sc) return;
    const d = decode(sc), T = sc.steps;
    let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    const add = (x, y) => {
      lo = [Math.min(lo[0], x), Math.min(lo[1], y)];
      hi = [Math.max(hi[0], x), Math.max(hi[1], y)];
    };
    const agents = track == null
      ? (sc.targets.length ? sc.targets : [sc.sdc])
      : [sc.agents.ids.indexOf(track)];
    for (const a of agents) {
      for (let t = 0; t < T; t++) if (d.valid[a * T + t]) add(d.x[a * T + t], d.y[a * T + t]);
    }
    // Likely modes only: one stray low-probability mode must not zoom the scene out.
    d.preds.forEach((file) => file.forEach((p) => {
      if (track != null && p.track !== track) return;
      for (let k = 0; k < p.modes; k++) {
        if (k > 0 && p.prob[k] < 0.1) continue;
        for (let i = 0; i < FUTURE; i += 4) add(p.traj[(k * FUTURE + i) * 2], p.traj[(k * FUTURE + i) * 2 + 1]);
      }
    }));
    if (!isFinite(lo[0])) { lo = [-30, -30]; hi = [30, 30]; }
    const margin = 12;
    const ext = Math.max(hi[0] - lo[0] + 2 * margin, hi[1] - lo[1] + 2 * margin, 50);
    const { w, h } = size();
    state.view = { cx: (lo[0] + hi[0]) / 2, cy: (lo[1] + hi[1]) / 2, scale: Math.min(w, h) / ext };
  }

  // --- drawing ----------------------------------------------------------------------------------
  function typeColor(t) { return TYPE_COLOR[t] || OTHER_COLOR; }
  function modeColor(hue, prob, alphaScale) {
    const light = 72 - 40 * Math.min(1, prob * 1.6);
    const alpha = (0.35 + 0.65 * Math.min(1, prob * 2)) * alphaScale;
    return `hsla(${hue},85%,${light}%,${alpha})`;
  }
  function drawMapOn(g, d, px) {
    for (const name of K.map_styles) {
      const st = STYLE[name];
      if (st.fill) { g.fillStyle = st.fill; g.fill(d.paths[name]); }
    }
    for (const name of K.map_styles) {
      const st = STYLE[name];
      if (!st.stroke) continue;
      g.strokeStyle = st.stroke;
      g.lineWidth = st.width * px;
      g.setLineDash(st.dash ? st.dash.map((v) => v * px) : []);
      g.stroke(d.paths[name]);
    }
    g.setLineDash([]);
    g.fillStyle = STYLE.stop_sign.point;
    for (const [x, y] of d.stops) {
      g.beginPath(); g.arc(x, y, Math.max(1.0, 4 * px), 0, 2 * Math.PI); g.fill();
    }
  }
  function drawSignals(sc, d, px) {
    const S = sc.signals.slots;
    if (!S) return;
    const row = Math.min(state.step, sc.steps - 1);
    ctx.lineWidth = px;
    ctx.strokeStyle = "#000";
    for (let s = 0; s < S; s++) {
      const st = d.sigState[row * S + s];
      if (st < 0) continue;
      const i = (row * S + s) * 2;
      ctx.fillStyle = SIGNAL_COLOR[st] || "#aaa";
      ctx.beginPath(); ctx.arc(d.sigXY[i], d.sigXY[i + 1], Math.max(1.2, 5 * px), 0, 2 * Math.PI);
      ctx.fill(); ctx.stroke();
    }
  }
  function drawHistory(sc, d, px) {
    const T = sc.steps, step = state.step;
    const p = new Path2D();
    for (let a = 0; a < sc.agents.count; a++) {
      if (!d.valid[a * T + step]) continue;
      let open = false;
      for (let t = Math.max(0, step - 10); t <= step; t++) {
        const i = a * T + t;
        if (!d.valid[i]) { open = false; continue; }
        if (open) p.lineTo(d.x[i], d.y[i]); else p.moveTo(d.x[i], d.y[i]);
        open = true;
      }
    }
    ctx.strokeStyle = "rgba(64,64,64,0.8)";
    ctx.lineWidth = 1.5 * px;
    ctx.stroke(p);
  }
  function drawTruth(sc, d, px) {
    const T = sc.steps, cur = sc.current;
    ctx.strokeStyle = "#000";
    ctx.lineWidth = 1.6 * px;
    ctx.setLineDash([4 * px, 3 * px]);
    for (const a of sc.targets) {
      if (state.hidden.has(sc.agents.ids[a])) continue;
      ctx.beginPath();
      let open = false;
      for (let t = cur; t < T; t++) {
        const i = a * T + t;
        if (!d.valid[i]) { open = false; continue; }
        if (open) ctx.lineTo(d.x[i], d.y[i]); else ctx.moveTo(d.x[i], d.y[i]);
        open = true;
      }
      ctx.stroke();
    }
    ctx.setLineDash([]);
  }
  function drawPredictions(sc, d, px) {
    let count = 0;
    const k = state.step - sc.current - 1; // future index of the current frame
    d.preds.forEach((file, f) => {
      if (!state.files[f]) return;
      const dash = DASHES[f % DASHES.length].map((v) => v * px);
      for (const p of file) {
        if (state.hidden.has(p.track)) continue;
        const hue = d.hue[p.track];
        const focus = state.focus == null || state.focus === p.track ? 1 : 0.25;
        for (let m = p.modes - 1; m >= 0; m--) { // least likely first, likeliest on top
          const prob = p.prob[m], o = m * FUTURE * 2;
          ctx.strokeStyle = modeColor(hue, prob, focus);
          ctx.fillStyle = ctx.strokeStyle;
          ctx.lineWidth = (1.2 + 3 * Math.min(1, prob * 1.5)) * px;
          ctx.setLineDash(dash);
          ctx.beginPath();
          ctx.moveTo(p.traj[o], p.traj[o + 1]);
          for (let i = 1; i < FUTURE; i++) ctx.lineTo(p.traj[o + 2 * i], p.traj[o + 2 * i + 1]);
          ctx.stroke();
          ctx.setLineDash([]);
          const e = o + 2 * (FUTURE - 1);
          ctx.beginPath(); ctx.arc(p.traj[e], p.traj[e + 1], (2 + 3 * prob) * px, 0, 2 * Math.PI); ctx.fill();
          if (state.layers.markers && k >= 0 && k < FUTURE) {
            ctx.beginPath();
            ctx.arc(p.traj[o + 2 * k], p.traj[o + 2 * k + 1], (3 + 3 * prob) * px, 0, 2 * Math.PI);
            ctx.fill(); ctx.strokeStyle = "#fff"; ctx.lineWidth = px; ctx.stroke();
          }
          count++;
        }
      }
    });
    return count;
  }
  function boxPath(path, x, y, h, l, w) {
    const c = Math.cos(h), s = Math.sin(h), hl = l / 2, hw = w / 2;
    path.moveTo(x + c * hl - s * hw, y + s * hl + c * hw);
    path.lineTo(x + c * hl + s * hw, y + s * hl - c * hw);
    path.lineTo(x - c * hl + s * hw, y - s * hl - c * hw);
    path.lineTo(x - c * hl - s * hw, y - s * hl + c * hw);
    path.closePath();
  }
  function drawAgents(sc, d, px) {
    const T = sc.steps, step = state.step, A = sc.agents;
    const groups = {};
    const targetsPath = new Path2D(), heads = new Path2D();
    let count = 0;
    for (let a = 0; a < A.count; a++) {
      const i = a * T + step;
      if (!d.valid[i]) continue;
      const color = a === sc.sdc ? SDC_COLOR : typeColor(A.types[a]);
      const g = groups[color] || (groups[color] = new Path2D());
      const l = Math.max(A.length[a], 0.5), w = Math.max(A.width[a], 0.5);
      boxPath(g, d.x[i], d.y[i], d.h[i], l, w);
      if (d.targets.has(a)) boxPath(targetsPath, d.x[i], d.y[i], d.h[i], l, w);
      heads.moveTo(d.x[i], d.y[i]);
      heads.lineTo(d.x[i] + Math.cos(d.h[i]) * l / 2, d.y[i] + Math.sin(d.h[i]) * l / 2);
      count++;
    }
    ctx.globalAlpha = 0.85;
    for (const color in groups) { ctx.fillStyle = color; ctx.fill(groups[color]); }
    ctx.globalAlpha = 1;
    ctx.strokeStyle = "#000"; ctx.lineWidth = 0.6 * px;
    for (const color in groups) ctx.stroke(groups[color]);
    ctx.strokeStyle = "#fff"; ctx.lineWidth = 1.2 * px; ctx.stroke(heads);
    ctx.strokeStyle = TARGET_EDGE; ctx.lineWidth = 2.2 * px; ctx.stroke(targetsPath);
    if (state.hover && state.hover.agent != null) {
      const a = state.hover.agent, i = a * T + step;
      if (d.valid[i]) {
        const p = new Path2D();
        boxPath(p, d.x[i], d.y[i], d.h[i], A.length[a] + 1, A.width[a] + 1);
        ctx.strokeStyle = "#000"; ctx.lineWidth = 2 * px; ctx.stroke(p);
      }
    }
    return count;
  }
  function worldTransform(g) {
    const dpr = window.devicePixelRatio || 1;
    const { w, h } = size();
    const v = state.view, s = v.scale * dpr;
    g.setTransform(s, 0, 0, -s, dpr * w / 2 - v.cx * s, dpr * h / 2 + v.cy * s);
    g.lineJoin = "round"; g.lineCap = "round";
  }
  // The map is static: it is rasterised once per view (zoom, pan, resize) into an offscreen
  // canvas, and each frame of playback copies that bitmap before drawing what moves.
  function drawMapCached(d, px) {
    const cache = state.mapCache;
    const key = [state.index, state.view.cx, state.view.cy, state.view.scale, canvas.width, canvas.height].join();
    if (cache.key !== key) {
      cache.canvas.width = canvas.width; cache.canvas.height = canvas.height;
      const g = cache.canvas.getContext("2d");
      g.setTransform(1, 0, 0, 1, 0, 0);
      g.clearRect(0, 0, canvas.width, canvas.height);
      worldTransform(g);
      drawMapOn(g, d, px);
      cache.key = key;
    }
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.drawImage(cache.canvas, 0, 0);
    worldTransform(ctx);
  }
  function draw() {
    const t0 = performance.now();
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    const sc = state.scene;
    if (!sc) return 0;
    const d = decode(sc);
    worldTransform(ctx);
    const px = 1 / state.view.scale;
    const L = state.layers;
    if (L.map) drawMapCached(d, px);
    if (L.signals) drawSignals(sc, d, px);
    if (L.history) drawHistory(sc, d, px);
    if (L.truth) drawTruth(sc, d, px);
    const modes = L.predictions ? drawPredictions(sc, d, px) : 0;
    const agents = drawAgents(sc, d, px);
    state.drawn = { agents, modes };
    const ms = performance.now() - t0;
    state.frameMs.push(ms);
    if (state.frameMs.length > 60) state.frameMs.shift();
    const mean = state.frameMs.reduce((a, b) => a + b, 0) / state.frameMs.length;
    $("status").textContent = `${agents} agents · ${modes} modes · ${mean.toFixed(1)} ms/frame`;
    return ms;
  }

  // --- panels -----------------------------------------------------------------------------------
  function checkbox(parent, label, checked, onChange, extra) {
    const el = document.createElement("label");
    const box = document.createElement("input");
    box.type = "checkbox"; box.checked = checked;
    box.addEventListener("change", () => { onChange(box.checked); draw(); });
    el.appendChild(box);
    if (extra) el.appendChild(extra);
    el.appendChild(document.createTextNode(label));
    parent.appendChild(el);
    return box;
  }
  function swatch(color, dash) {
    const c = document.createElement("canvas");
    c.width = 24; c.height = 8; c.className = "swatch";
    c.style.height = "8px";
    const g = c.getContext("2d");
    g.strokeStyle = color; g.lineWidth = 3; g.setLineDash(dash || []);
    g.beginPath(); g.moveTo(0, 4); g.lineTo(24, 4); g.stroke();
    return c;
  }
  function fmt(v) { return v == null ? "–" : v.toFixed(2); }
  function lastMeasured(arr) {
    if (!arr) return null;
    for (let i = arr.length - 1; i >= 0; i--) if (arr[i] != null) return [TIMES[i], arr[i]];
    return null;
  }
  function buildStatic() {
    const layers = $("layers");
    for (const [key, label] of LAYERS) {
      const box = checkbox(layers, label, true, (on) => { state.layers[key] = on; });
      box.dataset.layer = key;
    }
    const files = $("files");
    if (!DATA.files.length) files.textContent = "none";
    DATA.files.forEach((name, f) => {
      const box = checkbox(files, name, true, (on) => { state.files[f] = on; },
        swatch("#555", DASHES[f % DASHES.length]));
      box.dataset.file = String(f);
    });
    const legend = $("legend");
    const item = (html) => { const div = document.createElement("div"); div.innerHTML = html; legend.appendChild(div); };
    for (const [t, name] of [[1, "vehicle"], [2, "pedestrian"], [3, "cyclist"], [4, "other"]]) {
      item(`<span class="box" style="background:${typeColor(t)}"></span>${name}`);
    }
    item(`<span class="box" style="background:${SDC_COLOR}"></span>self-driving car`);
    item(`<span class="box" style="border:2px solid ${TARGET_EDGE}"></span>target`);
    item("<span class=\"swatch\" style=\"border-top:2px dashed #000;height:0\"></span>ground truth");
    item("modes: one hue per target, darker and thicker = likelier; line style = predictions file");
    item(`signals: <span style="color:#d62728">●</span> stop <span style="color:#ffbf00">●</span> caution <span style="color:#2ca02c">●</span> go`);
    const list = $("scenarios");
    DATA.scenarios.forEach((sc, i) => {
      const li = document.createElement("li");
      li.textContent = sc.id; li.dataset.index = String(i);
      li.addEventListener("click", () => select(i));
      list.appendChild(li);
    });
    $("search").addEventListener("input", () => {
      const q = $("search").value.trim().toLowerCase();
      for (const li of list.children) li.hidden = q !== "" && !li.textContent.toLowerCase().includes(q);
    });
  }
  function buildTargets() {
    const sc = state.scene, d = decode(sc), box = $("targets");
    box.textContent = "";
    if (!sc.targets.length) { box.textContent = "none"; return; }
    for (const a of sc.targets) {
      const id = sc.agents.ids[a];
      const type = K.object_types[sc.agents.types[a]] || "?";
      let label = ` ${id} ${type}`;
      const p = d.preds.length ? d.preds[0].find((e) => e.track === id) : null;
      const m = p ? lastMeasured(p.min_fde) : null;
      if (m) label += ` · minFDE@${m[0]} ${m[1].toFixed(2)} m`;
      const el = checkbox(box, label, !state.hidden.has(id), (on) => {
        if (on) state.hidden.delete(id); else state.hidden.add(id);
      }, swatch(`hsl(${d.hue[id]},85%,40%)`));
      el.dataset.track = String(id);
    }
  }

  // --- selection and time -------------------------------------------------------------------------
  function select(i, track) {
    if (i < 0 || i >= DATA.scenarios.length) return;
    state.index = i;
    state.scene = DATA.scenarios[i];
    state.hidden.clear();
    state.focus = track == null ? null : track;
    state.hover = null;
    for (const li of $("scenarios").children) li.classList.toggle("active", li.dataset.index === String(i));
    const slider = $("slider");
    slider.max = String(state.scene.steps - 1);
    buildTargets();
    fit(track);
    setStep(state.scene.current);
  }
  function setStep(step) {
    const sc = state.scene;
    if (!sc) return;
    state.step = Math.max(0, Math.min(sc.steps - 1, step | 0));
    $("slider").value = String(state.step);
    const t = sc.times[state.step] - sc.times[sc.current];
    $("time").textContent = `t = ${t >= 0 ? "+" : ""}${t.toFixed(1)} s (step ${state.step})`;
    draw();
  }
  function tick(now) {
    if (!state.playing) return;
    if (now - state.lastTick >= 100) { // 10 Hz, the data's rate
      state.lastTick = now;
      setStep(state.step + 1 >= state.scene.steps ? 0 : state.step + 1);
    }
    requestAnimationFrame(tick);
  }
  function play(on) {
    state.playing = on;
    $("play").innerHTML = on ? "&#10074;&#10074;" : "&#9654;";
    if (on) { state.lastTick = 0; requestAnimationFrame(tick); }
  }

  // --- hover --------------------------------------------------------------------------------------
  function pick(sx, sy) {
    const sc = state.scene;
    if (!sc) return null;
    const d = decode(sc), T = sc.steps, A = sc.agents;
    const [wx, wy] = toWorld(sx, sy);
    const tol = 3 / state.view.scale;
    for (let a = A.count - 1; a >= 0; a--) {
      const i = a * T + state.step;
      if (!d.valid[i]) continue;
      const dx = wx - d.x[i], dy = wy - d.y[i], c = Math.cos(d.h[i]), s = Math.sin(d.h[i]);
      if (Math.abs(dx * c + dy * s) <= A.length[a] / 2 + tol && Math.abs(-dx * s + dy * c) <= A.width[a] / 2 + tol) {
        return { agent: a };
      }
    }
    if (!state.layers.predictions) return null;
    let best = null, bestD = (8 / state.view.scale) ** 2;
    d.preds.forEach((file, f) => {
      if (!state.files[f]) return;
      for (const p of file) {
        if (state.hidden.has(p.track)) continue;
        for (let m = 0; m < p.modes; m++) {
          for (let i = 0; i < FUTURE; i++) {
            const o = (m * FUTURE + i) * 2;
            const dd = (p.traj[o] - wx) ** 2 + (p.traj[o + 1] - wy) ** 2;
            if (dd < bestD) { bestD = dd; best = { file: f, pred: p, mode: m, index: i }; }
          }
        }
      }
    });
    return best;
  }
  function metricsText(p) {
    if (!p || !p.min_ade) return "";
    const parts = TIMES.map((t, i) => `${t}: ${fmt(p.min_ade[i])} / ${fmt(p.min_fde[i])}`);
    return `\nminADE / minFDE (m)  ${parts.join("  ")}`;
  }
  function tipText(hit) {
    const sc = state.scene, d = decode(sc), A = sc.agents, T = sc.steps;
    if (hit.agent != null) {
      const a = hit.agent, i = a * T + state.step, id = A.ids[a];
      let text = `track ${id} · ${K.object_types[A.types[a]] || "?"}${a === sc.sdc ? " · self-driving car" : ""}`;
      text += `\nspeed ${d.v[i].toFixed(1)} m/s · ${A.length[a].toFixed(1)} × ${A.width[a].toFixed(1)} m`;
      if (d.targets.has(a)) {
        text += "\ntarget";
        d.preds.forEach((file, f) => {
          const p = file.find((e) => e.track === id);
          if (p) text += `\n[${DATA.files[f]}] top mode p=${p.prob[0].toFixed(2)}${metricsText(p)}`;
        });
      }
      return text;
    }
    const p = hit.pred;
    const t = ((hit.index + 1) / 10).toFixed(1);
    return `[${DATA.files[hit.file]}] track ${p.track} · mode ${hit.mode + 1}/${p.modes}` +
      `\nprobability ${p.prob[hit.mode].toFixed(3)} · +${t} s${metricsText(p)}`;
  }
  function hover(ev) {
    const r = canvas.getBoundingClientRect();
    const sx = ev.clientX - r.left, sy = ev.clientY - r.top;
    const hit = pick(sx, sy);
    const tip = $("tip");
    state.hover = hit;
    if (!hit) { tip.hidden = true; draw(); return; }
    tip.textContent = tipText(hit);
    tip.hidden = false;
    tip.style.left = `${Math.min(sx + 14, r.width - 260)}px`;
    tip.style.top = `${sy + 14}px`;
    draw();
  }

  // --- input --------------------------------------------------------------------------------------
  function bindInput() {
    let drag = null;
    canvas.addEventListener("mousedown", (ev) => { drag = [ev.clientX, ev.clientY]; canvas.style.cursor = "grabbing"; });
    window.addEventListener("mouseup", () => { drag = null; canvas.style.cursor = "grab"; });
    canvas.addEventListener("mousemove", (ev) => {
      if (drag) {
        state.view.cx -= (ev.clientX - drag[0]) / state.view.scale;
        state.view.cy += (ev.clientY - drag[1]) / state.view.scale;
        drag = [ev.clientX, ev.clientY];
        draw();
      } else hover(ev);
    });
    canvas.addEventListener("mouseleave", () => { $("tip").hidden = true; });
    canvas.addEventListener("wheel", (ev) => {
      ev.preventDefault();
      const r = canvas.getBoundingClientRect();
      const sx = ev.clientX - r.left, sy = ev.clientY - r.top;
      const [wx, wy] = toWorld(sx, sy);
      const f = Math.exp(-ev.deltaY * 0.0015);
      state.view.scale = Math.min(200, Math.max(0.02, state.view.scale * f));
      const [nx, ny] = toWorld(sx, sy);
      state.view.cx += wx - nx; state.view.cy += wy - ny;
      draw();
    }, { passive: false });
    canvas.addEventListener("dblclick", () => { fit(state.focus); draw(); });
    $("slider").addEventListener("input", () => setStep(Number($("slider").value)));
    $("play").addEventListener("click", () => play(!state.playing));
    $("fit").addEventListener("click", () => { fit(state.focus); draw(); });
    window.addEventListener("keydown", (ev) => {
      if (ev.target && ev.target.tagName === "INPUT" && ev.target.type === "search") return;
      if (ev.key === " ") { ev.preventDefault(); play(!state.playing); }
      else if (ev.key === "ArrowRight") setStep(state.step + 1);
      else if (ev.key === "ArrowLeft") setStep(state.step - 1);
      else if (ev.key === "f") { fit(state.focus); draw(); }
    });
    window.addEventListener("resize", resize);
    window.addEventListener("hashchange", fromHash);
  }
  function fromHash() {
    const q = new URLSearchParams(location.hash.slice(1));
    const id = q.get("scenario");
    const i = id == null ? -1 : DATA.scenarios.findIndex((s) => s.id === id);
    const track = q.get("track");
    if (i >= 0) { select(i, track == null ? null : Number(track)); return true; }
    return false;
  }

  // --- test and benchmark hooks ---------------------------------------------------------------------
  window.golferViewer = {
    select: (id, track) => select(DATA.scenarios.findIndex((s) => s.id === id), track),
    setStep,
    get step() { return state.step; },
    get drawn() { return { ...state.drawn }; },
    info() {
      const sc = state.scene, d = decode(sc);
      return { id: sc.id, agents: sc.agents.count, mapPoints: d.numPoints, steps: sc.steps };
    },
    // CSS-pixel position of agent a (index) at the current step, and of mode m's end point.
    agentScreen(a) {
      const sc = state.scene, d = decode(sc), i = a * sc.steps + state.step;
      return d.valid[i] ? toScreen(d.x[i], d.y[i]) : null;
    },
    modePointScreen(file, track, mode, index) {
      const p = decode(state.scene).preds[file].find((e) => e.track === track);
      const o = (mode * FUTURE + index) * 2;
      return toScreen(p.traj[o], p.traj[o + 1]);
    },
    targetHue(track) { return decode(state.scene).hue[track]; },
    pixel(x, y) {
      const dpr = window.devicePixelRatio || 1;
      return Array.from(ctx.getImageData(Math.round(x * dpr), Math.round(y * dpr), 1, 1).data);
    },
    // Mean, 95th percentile and max of the synchronous draw time over `frames` frames, each at
    // the next step (as when playing). The GPU is disabled in the tests: software rasterising.
    // With pan = true the view moves every frame, so the map is rasterised anew each time.
    benchmark(frames, pan) {
      const times = [];
      for (let f = 0; f < frames; f++) {
        state.step = f % state.scene.steps;
        if (pan) state.view.cx += (f % 2 ? -1 : 1) / state.view.scale;
        const t0 = performance.now();
        draw();
        ctx.getImageData(0, 0, 1, 1); // forces the canvas to finish rasterising the frame
        times.push(performance.now() - t0);
      }
      times.sort((a, b) => a - b);
      const mean = times.reduce((a, b) => a + b, 0) / frames;
      return { frames, mean_ms: mean, p95_ms: times[Math.floor(0.95 * (frames - 1))], max_ms: times[frames - 1] };
    },
  };

  buildStatic();
  bindInput();
  resize();
  if (!fromHash() && DATA.scenarios.length) select(0);
  window.golferViewer.ready = true;
})();
