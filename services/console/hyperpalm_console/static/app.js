// HyperPalm console front-end: no libraries, no network beyond this page's own WebSocket.
"use strict";

const $ = (id) => document.getElementById(id);
const HAND_EDGES = [[0,1],[1,2],[2,3],[3,4],[0,5],[5,6],[6,7],[7,8],[5,9],[9,10],[10,11],[11,12],
  [9,13],[13,14],[14,15],[15,16],[13,17],[0,17],[17,18],[18,19],[19,20]];
const LEG_COLOURS = { fl: "#4c9aff", fr: "#ff7b72", rl: "#7ee787", rr: "#e3b341" };

// This page's own token (the server puts a fresh one in every page it serves). The first
// message on each connection shows it; without it the server takes nothing but an e-stop.
const TOKEN = document.querySelector('meta[name="hp-token"]').content;
let ws = null;
let state = null;
let overlay = null;  // landmarks of the hand frame on screen
let nextId = 1;
let view = { yaw: -0.7, pitch: 0.45 };  // legs camera, rad
let resetLatch = "";  // the latch shown when the reset dialog opened: the one the operator clears

const fmt = (v, d = 2) => (v === null || v === undefined || Number.isNaN(v)) ? "–" : Number(v).toFixed(d);
const deg = (rad) => rad * 180 / Math.PI;

function setText(id, text) { const el = $(id); if (el.textContent !== String(text)) el.textContent = text; }
// Markup only when it changed: an unchanged table then costs Chromium no style, layout or paint.
const shownHtml = new Map();
function setHtml(id, html) { if (shownHtml.get(id) !== html) { $(id).innerHTML = html; shownHtml.set(id, html); } }
// Values are text from the bus, never markup: a script injected there would hold the token.
function kvTable(id, rows) {
  setHtml(id, rows.map(([k, v]) => `<tr><th>${k}</th><td>${escapeHtml(v)}</td></tr>`).join(""));
}

// --- connection -------------------------------------------------------------------------
function connect() {
  const proto = location.protocol === "https:" ? "wss:" : "ws:";
  ws = new WebSocket(`${proto}//${location.host}/ws`);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => { ws.send(JSON.stringify({ type: "hello", token: TOKEN })); setConn("live", "ok"); };
  ws.onclose = () => { setConn("disconnected: e-stop from this page is unavailable", "bad"); setTimeout(connect, 1000); };
  ws.onmessage = (ev) => {
    if (typeof ev.data === "string") {
      const msg = JSON.parse(ev.data);
      if (msg.type === "state") { state = msg; scheduleRender(); }
      else if (msg.type === "ack") onAck(msg);
    } else {
      showFrame(ev.data);
    }
  };
}

function setConn(text, cls) {
  const el = $("conn");
  el.textContent = text;
  el.className = `badge ${cls}`;
  el.dataset.state = cls === "ok" ? "live" : "down";
}

function send(cmd) {
  if (!ws || ws.readyState !== WebSocket.OPEN) {
    setText("command-status", `NOT SENT (${cmd.type}): no connection to the console`);
    return false;
  }
  cmd.id = nextId++;
  window.hpLastSentMs = Date.now();  // wall clock, for the e-stop latency test
  ws.send(JSON.stringify(cmd));
  setText("command-status", `${cmd.type} sent…`);
  return true;
}

function onAck(msg) {
  if (msg.command === "hello") {
    // A page from before a console restart: its token is unknown; E-STOP still works.
    if (!msg.ok) setText("command-status", "RESET unavailable: reload the page (E-STOP works)");
    document.body.dataset.token = msg.ok ? "ok" : "refused";
    return;
  }
  const t = new Date().toLocaleTimeString();
  setText("command-status", msg.ok ? `${msg.command} delivered ${t}` : `${msg.command} failed: ${msg.error}`);
}

// --- cameras ----------------------------------------------------------------------------
// A frame message: tag byte ("H" hand, "R" robot), u32 LE JSON length, JSON metadata, JPEG.
const shown = { hand: { latest: 0, swapped: 0 }, robot: { latest: 0, swapped: 0 } };
// Per camera: the newest frame received, and the newest put on screen (decodes can finish out
// of order; an older frame never replaces a newer one).

function showFrame(buf) {
  const tag = String.fromCharCode(new Uint8Array(buf, 0, 1)[0]);
  const cam = tag === "H" ? "hand" : tag === "R" ? "robot" : null;
  if (!cam) return;
  const len = new DataView(buf).getUint32(1, true);
  const meta = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 5, len)));
  const img = $(`${cam}-img`);
  const url = URL.createObjectURL(new Blob([buf.slice(5 + len)], { type: "image/jpeg" }));
  const mine = (shown[cam].latest += 1);
  // Decoded off-screen first: Chromium blanks an <img> (naturalWidth 0) for a moment when its
  // src moves to a new blob URL, ~3 % of the time at 30 fps, so the view flickered.
  const next = new Image();
  next.src = url;
  next.decode().then(() => {
    if (mine <= shown[cam].swapped) { URL.revokeObjectURL(url); return; }  // a newer one is up
    shown[cam].swapped = mine;
    const old = img.dataset.url;
    img.dataset.url = url;
    img.src = url;
    if (old) URL.revokeObjectURL(old);
    const lmInfo = meta.overlay ? ` · landmarks #${meta.overlay.frame_seq}` : "";
    setText(`${cam}-cam-info`, `${meta.width}×${meta.height} #${meta.seq}${lmInfo}`);
    if (cam === "hand") { overlay = meta.overlay; drawLandmarks(); }  // with its own picture
  }, () => URL.revokeObjectURL(url));
  img.dataset.frames = String(Number(img.dataset.frames || 0) + 1);
  $(`${cam}-nodata`).hidden = true;
}

// The landmarks found in the hand frame on screen (the server pairs them), drawn on a canvas
// over the <img>, which letterboxes the frame (object-fit: contain). Green when they are that
// frame's own, amber when the nearest frame's had to do.
function drawLandmarks() {
  const canvas = $("hand-overlay"), img = $("hand-img");
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, w, h);
  const lm = overlay;
  canvas.dataset.points = "0";
  canvas.dataset.exact = lm ? String(lm.exact) : "";
  if (!lm || !lm.detected || !lm.points_px || !img.naturalWidth) return;
  const scale = Math.min(w / lm.image_width, h / lm.image_height);
  const ox = (w - lm.image_width * scale) / 2, oy = (h - lm.image_height * scale) / 2;
  const pts = lm.points_px.map(([x, y]) => [ox + x * scale, oy + y * scale]);
  ctx.lineWidth = 2; ctx.strokeStyle = lm.exact ? "#7ee787" : "#e3b341";
  ctx.beginPath();
  for (const [a, b] of HAND_EDGES) { ctx.moveTo(...pts[a]); ctx.lineTo(...pts[b]); }
  ctx.stroke();
  ctx.fillStyle = "#ff7b72";
  for (const [x, y] of pts) { ctx.beginPath(); ctx.arc(x, y, 3.5, 0, 2 * Math.PI); ctx.fill(); }
  canvas.dataset.points = String(pts.length);
}

// --- panels -----------------------------------------------------------------------------
function staleClass(id, field) {
  const age = state.ages_ms[field];
  $(id).classList.toggle("stale", age === undefined || age > state.stale_s * 1000);
}

// One render per animation frame however many states arrive, none while the tab is hidden (the
// browser then runs no frames; it renders when shown again). The tables of figures for reading
// (latency, services, live settings) refresh at most twice a second: at the state rate they were
// most of the page's layout work, on the operator's CPU that the pipeline shares.
let renderQueued = false, lastSlow = 0;
const SLOW_MS = 500;
function scheduleRender() {
  if (renderQueued) return;
  renderQueued = true;
  requestAnimationFrame(() => { renderQueued = false; if (state) render(); });
}
document.addEventListener("visibilitychange", () => { if (!document.hidden && state) scheduleRender(); });

function render() {
  const v = state.values;
  setText("robot", state.robot);

  const g = v.gesture;
  setText("gesture-label", g ? g.label : "–");
  setText("gesture-conf", g ? `${(g.confidence * 100).toFixed(0)} %` : "–");
  setText("gesture-raw", g ? g.raw_label : "–");
  setText("gesture-hand", g ? (g.hand_present ? "present" : "absent") : "–");
  $("gesture-conf-bar").style.width = g ? `${g.confidence * 100}%` : "0";
  setHtml("gesture-probs", g ? Object.entries(g.probabilities).map(([k, p]) =>
    `<tr><td>${escapeHtml(k)}</td><td>${fmt(p)}</td><td><div class="bar"><div style="width:${p * 100}%"></div></div></td></tr>`).join("") : "");
  staleClass("gesture-label", "gesture");

  // hyperpalm enrol's prompt: shown while it runs, and for 10 s after it ends
  const e = v.enrol;
  const enrolAge = state.ages_ms.enrol;
  const enrolOn = e && (enrolAge < 10000 || !["done", "failed"].includes(e.state));
  $("enrol").hidden = !enrolOn;
  if (enrolOn) {
    setText("enrol-profile", e.profile);
    setText("enrol-step", `${Math.min(e.step + 1, e.steps)}/${e.steps}`);
    setText("enrol-state", e.state.replace("_", " "));
    setText("enrol-text", e.instruction);
    setText("enrol-samples", String(e.samples));
    $("enrol-bar").style.width = `${e.progress * 100}%`;
  }

  const m = v.mode;
  setText("mode", m ? m.mode : "–");
  const phase = $("phase");
  phase.textContent = m ? m.phase : "–";
  phase.className = `phase ${m ? m.phase : ""}`;
  setText("mode-active", m ? String(m.active) : "–");
  setText("mode-last", m ? m.last_gesture : "–");
  setText("mode-transitions", m ? m.transitions : "–");
  setText("mode-reason", m ? (m.reason || "–") : "–");
  setText("mode-blocked", m ? (m.blocked || "–") : "–");
  renderControl(m, state.services);

  const p = v.hand_pose;
  setText("hand-pose-valid", p ? (p.valid ? `valid · ${p.method}${p.has_depth ? " · depth" : ""}` : "no pose") : "");
  kvTable("hand-pose", p ? [
    ["position (m)", p.position_m.map((c) => fmt(c, 3)).join(", ")],
    ["roll, pitch, yaw (°)", p.euler_deg.map((c) => fmt(c, 1)).join(", ")],
    ["quality", fmt(p.quality)],
  ] : []);
  staleClass("hand-pose", "hand_pose");

  const c = v.body_command;
  setText("body-cmd-stop", c ? (c.stop ? "stop" : `ttl ${c.ttl_ms} ms`) : "");
  kvTable("body-cmd", c ? [
    ["vx, vy (m/s)", `${fmt(c.vx_mps, 3)}, ${fmt(c.vy_mps, 3)}`],
    ["yaw rate (rad/s)", fmt(c.yaw_rate_rps, 3)],
    ["x, y, z (m)", `${fmt(c.x_m, 3)}, ${fmt(c.y_m, 3)}, ${fmt(c.z_m, 3)}`],
    ["roll, pitch, yaw (°)", [c.roll_rad, c.pitch_rad, c.yaw_rad].map((a) => fmt(deg(a), 1)).join(", ")],
  ] : []);
  staleClass("body-cmd", "body_command");

  renderSafety(v.safety);
  renderPreview(state.preview, state.params);
  drawLegs();
  renderJoints(v.joint_states);
  const now = performance.now();
  if (now - lastSlow >= SLOW_MS) {
    lastSlow = now;
    renderLatency(state.latency);
    renderServices(state.services);
    renderParams(state.params);
  }
}

// Red when the operator cannot (or should not) drive: the modes service says why an Open
// would not engage, or its own health is not ok.
function renderControl(m, services) {
  const modes = services.find((s) => s.service === "modes");
  const why = [];
  if (m && m.blocked) why.push(`cannot drive: ${m.blocked}`);
  if (modes && modes.status !== "ok") why.push(`modes ${modes.status}${modes.detail ? `: ${modes.detail}` : ""}`);
  const badge = $("control-badge");
  badge.hidden = why.length === 0;
  badge.dataset.blocked = String(why.length > 0);
  setText("control-badge", why.join(" · "));
  $("mode-panel").classList.toggle("unsafe", why.length > 0);
}

// The command preview: what the command in hand would do, and whether the robot waits for it.
function renderPreview(pv, params) {
  const modes = params && params.services && params.services.modes;
  const toggle = $("preview-toggle");
  const on = modes ? (modes.preview === true || modes.preview === "true") : null;
  toggle.disabled = on === null;
  if (on !== null && document.activeElement !== toggle) toggle.checked = on;
  const status = $("preview-status");
  const holding = !!(pv && pv.holding);
  status.dataset.holding = String(holding);
  status.className = `big ${holding ? "holding" : ""}`;
  setText("preview-status", !pv ? (on ? "on: the next engagement waits" : "–")
    : holding ? `HELD: engagement ${pv.engagement} waits for a confirm` : `live: ${fmt(pv.horizon_s, 1)} s ahead`);
  setText("preview-age", pv ? `${fmt(pv.age_ms, 0)} ms old` : "");
  $("preview-still-bar").style.width = holding ? `${Math.min(1, pv.still_s / pv.confirm_still_s) * 100}%` : "0";
  const button = $("preview-confirm");
  button.disabled = !holding;
  button.dataset.engagement = holding ? String(pv.engagement) : "";
  const c = pv && pv.command;
  kvTable("preview-cmd", c ? [
    ["vx, vy (m/s)", `${fmt(c.vx_mps, 3)}, ${fmt(c.vy_mps, 3)}`],
    ["yaw rate (rad/s)", fmt(c.yaw_rate_rps, 3)],
    ["z (m), roll, pitch, yaw (°)", `${fmt(c.pose[2], 3)}, ${c.pose.slice(3).map((a) => fmt(deg(a), 1)).join(", ")}`],
    ["ends at (m)", pv.path[pv.path.length - 1].map((a) => fmt(a, 2)).join(", ")],
  ] : []);
}

function confirmPreview() {
  const engagement = $("preview-confirm").dataset.engagement;
  if (engagement === "" || engagement === undefined) return;
  send({ type: "preview_confirm", engagement: Number(engagement) });
}

function renderSafety(s) {
  const badge = $("safety-badge");
  const stale = state.ages_ms.safety === undefined || state.ages_ms.safety > state.stale_s * 1000;
  if (!s) { badge.textContent = "safety: no data"; badge.className = "badge unknown"; }
  else if (s.estopped) { badge.textContent = "E-STOPPED"; badge.className = "badge bad"; }
  else if (!s.torque_enabled) { badge.textContent = `torque off (${s.layer})`; badge.className = "badge warn"; }
  else { badge.textContent = `safety ok (${s.layer})`; badge.className = "badge ok"; }
  badge.dataset.estopped = s ? String(s.estopped) : "unknown";
  if (s && stale) badge.textContent += " · stale";
  kvTable("safety", s ? [
    ["e-stopped", String(s.estopped)], ["torque", s.torque_enabled ? "on" : "off"],
    ["layer", s.layer], ["reason", s.reason || "–"], ["latch", s.latch_id || "–"],
    ["lease", s.lease_holder || "–"],
    ["rejected / clamped", `${s.rejected} / ${s.clamped}`],
  ] : []);
}

function renderJoints(j) {
  const b = state.values.body_state;
  setText("body-state", b ? `body z ${fmt(b.position_m[2], 3)} m · roll, pitch, yaw ${b.euler_deg.map((a) => fmt(a, 1)).join(", ")}°` +
    ` · ${fmt(Math.hypot(b.velocity_mps[0], b.velocity_mps[1]), 2)} m/s${b.fallen ? " · FALLEN" : ""}` : "");
  if (!j) { setHtml("joints", ""); return; }
  const legs = ["fl", "fr", "rl", "rr"];
  const rows = legs.map((leg, i) => `<tr><th style="color:${LEG_COLOURS[leg]}">${leg}</th>` +
    [0, 1, 2].map((k) => `<td>${fmt(deg(j.positions_rad[3 * i + k]), 1)}°</td>`).join("") + "</tr>");
  setHtml("joints", `<tr><th></th><th>hip</th><th>upper</th><th>lower</th></tr>${rows.join("")}` +
    `<tr><th>torque</th><td colspan="3">${j.torque_enabled ? "on" : "off"}</td></tr>`);
}

// Body-frame point to a level frame, by the measured roll and pitch (yaw is left out: the
// view turns with the robot), so a tilted or fallen robot looks tilted or fallen.
let tilt = null;
function level(p) {
  if (!tilt) return p;
  const [x, y, z] = p, [cr, sr, cp, sp] = tilt;
  const y1 = cr * y - sr * z, z1 = sr * y + cr * z;  // roll about x
  return [cp * x + sp * z1, y1, -sp * x + cp * z1];   // then pitch about y
}

// A small orthographic 3D view: points (x fwd, y left, z up) turned by view.yaw/pitch.
function project(p, w, h, scale, isLevel = false) {
  const [x, y, z] = isLevel ? p : level(p);
  const cy = Math.cos(view.yaw), sy = Math.sin(view.yaw), cp = Math.cos(view.pitch), sp = Math.sin(view.pitch);
  const xr = cy * x - sy * y, yr = sy * x + cy * y;
  return [w / 2 - yr * scale, h * 0.38 - (z * cp + xr * sp) * scale];
}

function drawLegs() {
  const canvas = $("legs"), ctx = canvas.getContext("2d");
  const w = canvas.width, h = canvas.height;
  ctx.clearRect(0, 0, w, h);
  const legs = state && state.legs;
  if (!legs) { ctx.fillStyle = "#8a94a3"; ctx.fillText("no joint states", 10, 20); return; }
  const b = state.values.body_state;
  tilt = b ? [Math.cos(b.euler_deg[0] * Math.PI / 180), Math.sin(b.euler_deg[0] * Math.PI / 180),
    Math.cos(b.euler_deg[1] * Math.PI / 180), Math.sin(b.euler_deg[1] * Math.PI / 180)] : null;
  const pv = state.preview;
  // Zoom out to keep the predicted path in view (about 0.3 m a second at full speed).
  const reach = pv ? Math.max(...pv.path.map((p) => Math.hypot(p[0], p[1]))) : 0;
  const scale = Math.min(w, h) / Math.max(0.45, 2 * reach + 0.35);
  const [bx, by, bz] = legs.body_size_m.map((d) => d / 2);
  const corners = [];
  for (const sx of [-1, 1]) for (const sy of [-1, 1]) for (const sz of [-1, 1]) corners.push([sx * bx, sy * by, sz * bz]);
  const boxEdges = [[0,1],[2,3],[4,5],[6,7],[0,2],[1,3],[4,6],[5,7],[0,4],[1,5],[2,6],[3,7]];
  const feet = Object.values(legs.chains).map((c) => level(c[3])[2]);
  const floor = Math.min(...feet);
  ctx.strokeStyle = "#2a313b"; ctx.lineWidth = 1;  // floor grid under the lowest foot
  for (let i = -3; i <= 3; i++) {
    const a = project([i * 0.05, -0.15, floor], w, h, scale, true), b = project([i * 0.05, 0.15, floor], w, h, scale, true);
    const c = project([-0.15, i * 0.05, floor], w, h, scale, true), d = project([0.15, i * 0.05, floor], w, h, scale, true);
    ctx.beginPath(); ctx.moveTo(...a); ctx.lineTo(...b); ctx.moveTo(...c); ctx.lineTo(...d); ctx.stroke();
  }
  ctx.strokeStyle = "#b8c2d0"; ctx.lineWidth = 1.5;
  ctx.beginPath();
  for (const [a, b] of boxEdges) { ctx.moveTo(...project(corners[a], w, h, scale)); ctx.lineTo(...project(corners[b], w, h, scale)); }
  ctx.stroke();
  const nose = project([bx + 0.03, 0, 0], w, h, scale);  // shows which way is forward
  ctx.fillStyle = "#b8c2d0"; ctx.beginPath(); ctx.arc(...nose, 4, 0, 2 * Math.PI); ctx.fill();
  ctx.setLineDash([4, 4]); ctx.lineWidth = 1.5;  // targets, where the gait wants the legs
  for (const [leg, chain] of Object.entries(legs.target_chains || {})) {
    const pts = chain.map((p) => project(p, w, h, scale));
    ctx.strokeStyle = LEG_COLOURS[leg] || "#fff";
    ctx.beginPath(); ctx.moveTo(...pts[0]); for (const q of pts.slice(1)) ctx.lineTo(...q); ctx.stroke();
  }
  ctx.setLineDash([]);
  for (const [leg, chain] of Object.entries(legs.chains)) {
    const pts = chain.map((p) => project(p, w, h, scale));
    ctx.strokeStyle = LEG_COLOURS[leg] || "#fff"; ctx.lineWidth = 4;
    ctx.beginPath(); ctx.moveTo(...pts[0]); for (const q of pts.slice(1)) ctx.lineTo(...q); ctx.stroke();
    ctx.fillStyle = "#fff";
    for (const q of pts) { ctx.beginPath(); ctx.arc(...q, 2.5, 0, 2 * Math.PI); ctx.fill(); }
  }
  canvas.dataset.legs = String(Object.keys(legs.chains).length);
  drawPreview(ctx, pv, w, h, scale, floor);
}

// The predicted body path (level, from the body now) and a ghost robot at its end.
function drawPreview(ctx, pv, w, h, scale, floor) {
  const canvas = $("legs");
  canvas.dataset.previewPoints = "0";
  canvas.dataset.ghost = "0";
  if (!pv) return;
  const colour = pv.holding ? "#f0883e" : "#39c5cf";
  const at = (p) => project(p, w, h, scale, true);
  ctx.strokeStyle = colour; ctx.lineWidth = 2.5; ctx.setLineDash(pv.holding ? [6, 4] : []);
  ctx.beginPath(); ctx.moveTo(...at(pv.path[0]));
  for (const p of pv.path.slice(1)) ctx.lineTo(...at(p));
  ctx.stroke(); ctx.setLineDash([]);
  // Its track on the floor, with a dot every half second, for depth.
  ctx.globalAlpha = 0.35; ctx.lineWidth = 4;
  ctx.beginPath(); ctx.moveTo(...at([pv.path[0][0], pv.path[0][1], floor]));
  for (const p of pv.path.slice(1)) ctx.lineTo(...at([p[0], p[1], floor]));
  ctx.stroke();
  ctx.fillStyle = colour; ctx.globalAlpha = 0.9;
  const every = Math.max(1, Math.round(0.5 / (pv.horizon_s / (pv.path.length - 1))));
  for (let i = every; i < pv.path.length; i += every) {
    ctx.beginPath(); ctx.arc(...at([pv.path[i][0], pv.path[i][1], floor]), 3, 0, 2 * Math.PI); ctx.fill();
  }
  ctx.globalAlpha = 0.55; ctx.lineWidth = 1.5;
  const edges = [[0,1],[2,3],[4,5],[6,7],[0,2],[1,3],[4,6],[5,7],[0,4],[1,5],[2,6],[3,7]];
  ctx.beginPath();
  for (const [a, b] of edges) { ctx.moveTo(...at(pv.ghost_box[a])); ctx.lineTo(...at(pv.ghost_box[b])); }
  ctx.stroke();
  ctx.lineWidth = 3;
  for (const chain of Object.values(pv.ghost_chains)) {
    ctx.beginPath(); ctx.moveTo(...at(chain[0])); for (const q of chain.slice(1)) ctx.lineTo(...at(q)); ctx.stroke();
  }
  ctx.globalAlpha = 1;
  canvas.dataset.previewPoints = String(pv.path.length);
  canvas.dataset.ghost = String(Object.keys(pv.ghost_chains).length);
  canvas.dataset.holding = String(pv.holding);
}

function renderLatency(lat) {
  const cell = (s, k) => s ? fmt(s[k], 1) : "–";
  const rates = state.rates_hz || {};
  const rows = lat.stages.map((r) => `<tr class="${r.stale ? "stale" : ""}"><td>${r.stage}</td><td class="muted">${r.topic}</td>` +
    `<td>${cell(r.latency, "last_ms")}</td><td>${cell(r.latency, "mean_ms")}</td><td>${cell(r.latency, "p95_ms")}</td>` +
    `<td>${r.added_ms === undefined || r.added_ms === null ? "–" : fmt(r.added_ms, 1)}</td><td>${fmt(r.age_ms, 0)}</td><td>${fmt(rates[r.topic], 1)}</td></tr>`);
  if (lat.robot_camera) {
    const s = lat.robot_camera;
    rows.push(`<tr><td>robot camera</td><td class="muted">robot/camera/color</td><td>${fmt(s.last_ms, 1)}</td><td>${fmt(s.mean_ms, 1)}</td><td>${fmt(s.p95_ms, 1)}</td><td>–</td><td></td><td>${fmt(rates["robot/camera/color"], 1)}</td></tr>`);
  }
  setHtml("latency", "<tr><th>stage</th><th>key</th><th>last ms</th><th>mean ms</th><th>p95 ms</th><th>added ms</th><th>age ms</th><th>Hz</th></tr>" + rows.join(""));
  const e = lat.end_to_end;
  setText("e2e", e ? `${fmt(e.mean_ms, 1)} ms mean (p95 ${fmt(e.p95_ms, 1)}) to ${e.stage}` : "–");
}

function renderServices(rows) {
  setHtml("services", "<tr><th>service</th><th>status</th><th>loop Hz</th><th>CPU s</th><th>RSS MB</th><th>malformed</th><th>detail</th></tr>" +
    rows.map((s) => `<tr data-service="${escapeHtml(s.service)}" data-status="${s.status}"><td><span class="dot ${s.status}"></span>${escapeHtml(s.service)}</td><td>${s.status}</td>` +
      `<td>${fmt(s.tick_hz, 1)}</td><td>${fmt(s.cpu_s, 1)}</td><td>${fmt(s.rss_mb, 0)}</td><td>${s.malformed}</td><td class="muted">${escapeHtml(s.detail)}</td></tr>`).join(""));
}

// --- live settings ----------------------------------------------------------------------
// One table per service, built once per setting; a field being edited is never overwritten.
function paramInput(service, name) {
  const id = `param-${service}-${name}`;
  let input = $(id);
  if (input) return input;
  let table = $(`params-${service}`);
  if (!table) {
    const box = document.createElement("div");
    box.className = "param-service";
    const title = document.createElement("h3");
    title.textContent = service;
    table = document.createElement("table");
    table.id = `params-${service}`;
    table.className = "kv";
    box.append(title, table);
    $("params").append(box);
  }
  const row = table.insertRow();
  const th = document.createElement("th");
  th.textContent = name;
  row.append(th);
  input = document.createElement("input");
  input.id = id;
  input.dataset.service = service;
  input.dataset.name = name;
  input.size = 8;
  input.addEventListener("keydown", (ev) => { if (ev.key === "Enter") input.blur(); });
  input.addEventListener("change", () => {
    const text = input.value.trim();
    const value = text !== "" && !Number.isNaN(Number(text)) ? Number(text) : text;
    send({ type: "param_set", service, name, value });
    setText("param-status", `${service}.${name} → ${text}…`);
  });
  row.insertCell().append(input);
  return input;
}

function renderParams(p) {
  if (!p) return;
  const services = Object.entries(p.services);
  $("params-none").hidden = services.length > 0;
  for (const [service, values] of services) {
    for (const [name, value] of Object.entries(values)) {
      const input = paramInput(service, name);
      if (document.activeElement !== input && input.value !== String(value)) input.value = String(value);
    }
  }
  for (const box of document.querySelectorAll(".param-service")) {
    box.hidden = !(box.querySelector("h3").textContent in p.services);
  }
  if (p.last) {
    const l = p.last;
    const text = l.ok ? `${l.what} ${l.detail}` : `${l.what} refused: ${l.detail}`;
    const el = $("param-status");
    setText("param-status", text);
    el.className = l.ok ? "muted" : "error";
  }
  setText("param-file", `(${p.config})`);
}
$("param-save").addEventListener("click", () => send({ type: "param_save" }));

function escapeHtml(s) {
  return String(s).replace(/[&<>"']/g, (ch) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[ch]);
}

// --- buttons ----------------------------------------------------------------------------
function estop() { send({ type: "estop", reason: "operator console button" }); }
$("estop").addEventListener("click", estop);
$("reset").addEventListener("click", () => {
  // The reset names this latch even if another e-stop latches before "Yes": the bridge then
  // refuses it, since the operator confirmed clearing the one on screen, not the new one.
  resetLatch = (state && state.values.safety && state.values.safety.latch_id) || "";
  setText("reset-latch", resetLatch || "none shown");
  $("reset-dialog").hidden = false;
  $("reset-cancel").focus();
});
$("reset-cancel").addEventListener("click", () => { $("reset-dialog").hidden = true; });
$("reset-confirm").addEventListener("click", () => {
  $("reset-dialog").hidden = true;
  send({ type: "reset", confirm: true, latch_id: resetLatch, reason: "operator confirmed reset on the console" });
});
$("preview-confirm").addEventListener("click", confirmPreview);
$("preview-toggle").addEventListener("change", () => {
  send({ type: "preview_set", on: $("preview-toggle").checked });
});
document.addEventListener("keydown", (ev) => {
  if (ev.code === "Space" && $("reset-dialog").hidden) { ev.preventDefault(); estop(); }
  if (ev.code === "Enter" && !$("preview-confirm").disabled && document.activeElement.tagName !== "INPUT") confirmPreview();
  if (ev.code === "Escape") $("reset-dialog").hidden = true;
});

// Legs view: drag to turn.
let drag = null;
$("legs").addEventListener("pointerdown", (ev) => { drag = [ev.clientX, ev.clientY, view.yaw, view.pitch]; });
window.addEventListener("pointerup", () => { drag = null; });
window.addEventListener("resize", drawLandmarks);
window.addEventListener("pointermove", (ev) => {
  if (!drag) return;
  view.yaw = drag[2] + (ev.clientX - drag[0]) * 0.01;
  view.pitch = Math.max(-1.4, Math.min(1.4, drag[3] + (ev.clientY - drag[1]) * 0.01));
  if (state) drawLegs();
});

connect();
