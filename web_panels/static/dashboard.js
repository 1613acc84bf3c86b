// The Koraidon dashboard: virtual joystick, rider lean, wireless-controller emulator, status and live plots.
// Talks to the FastAPI server only: REST for commands (streamed at 20 Hz while a control is held,
// so that the twin's 0.5 s watchdog brakes the robot if this page dies), a WebSocket for the state.
"use strict";

const STREAM_HZ = 20;
const PLOT_SECONDS = 20;
// Limits come from the service (GET /api/limits, and the state's outrigger_limit_rad): one
// source of truth, no copies here. Until they arrive the lean and P1yd ranges are zero.
let OUTRIGGER_RAD = null;   // the state's outrigger_limit_rad (Table I, from the compiled model)
let LEAN_MAX = 0, P1YD_MAX = 0, V_TH = null, REMOTE_SPEED_MAX = null;
const $ = (id) => document.getElementById(id);
// ?view=0 leaves the 3D view out of this page (a link instead): for machines without a GPU, where
// software WebGL in the same tab can starve the 20 Hz command stream.
const EMBED_VIEW = new URLSearchParams(location.search).get("view") !== "0";

// ---- the access token (a service started with --token / $KORAIDON_TOKEN) ---------------------
// Taken once, from #token=... or ?token=... or the form, kept in sessionStorage (this tab only) and
// removed from the address bar and the history entry at once.
const TOKEN_KEY = "koraidon-token";
(function takeToken() {
  const url = new URL(location.href);
  const fromHash = new URLSearchParams(url.hash.slice(1)).get("token");
  const t = fromHash || url.searchParams.get("token");
  if (!t) return;
  sessionStorage.setItem(TOKEN_KEY, t);
  url.searchParams.delete("token");
  history.replaceState(null, "", url.pathname + url.search);
})();
const token = () => sessionStorage.getItem(TOKEN_KEY);
// This tab's driver id (server/lease.py): one dashboard drives at a time, the others watch.
const DRIVER_KEY = "koraidon-driver";
// (getRandomValues, not randomUUID: a service on a LAN address over http is not a secure context)
if (!sessionStorage.getItem(DRIVER_KEY)) sessionStorage.setItem(DRIVER_KEY, Array.from(crypto.getRandomValues(new Uint8Array(16)), (b) => b.toString(16).padStart(2, "0")).join(""));
const DRIVER = sessionStorage.getItem(DRIVER_KEY);
const authHeaders = () => ({ "x-koraidon-driver": DRIVER, ...(token() ? { authorization: `Bearer ${token()}` } : {}) });
const WATCHING = "watching:";  // the start of the 409's detail when another browser holds the controls
function askForToken(why) {
  const form = $("token-form");
  if (!form.hidden) return;
  form.hidden = false;
  if (why) showError(why);
  $("token-input").focus();
}

const ui = {
  latest: null, lastMessage: 0, online: false, riderPresent: true, paused: false, support: false,
  viewerUrl: null, riderWasActive: false, remoteWasEnabled: false, frozen: false,
};

// ---- errors: shown in words, never swallowed ----------------------------------------------
const recentErrors = new Map();
function showError(text) {
  const now = Date.now();
  if (recentErrors.has(text) && now - recentErrors.get(text) < 3000) return; // no flood while streaming
  recentErrors.set(text, now);
  const box = document.createElement("div");
  box.className = "error";
  box.dataset.testid = "error";
  box.innerHTML = "<span></span><button aria-label='dismiss'>×</button>";
  box.firstChild.textContent = text;
  box.lastChild.onclick = () => box.remove();
  $("errors").appendChild(box);
  while ($("errors").children.length > 4) $("errors").firstChild.remove();
  setTimeout(() => box.remove(), 12000);
}
function describe(status) {
  return { 401: "Not authorised (401)", 409: "Not possible now (409)", 422: "Rejected (422)", 503: "Twin offline (503)" }[status]
    || `Server error (${status})`;
}
async function post(path, body) {
  try {
    const r = await fetch(path, { method: "POST", headers: { "content-type": "application/json", ...authHeaders() }, body: JSON.stringify(body ?? {}) });
    if (r.status === 401) askForToken();
    if (!r.ok) {
      let detail = r.statusText;
      try { detail = (await r.json()).detail; } catch (_) { /* not JSON */ }
      if (r.status === 409 && String(detail).startsWith(WATCHING)) { pollControls(); return false; }  // the banner says it
      showError(`${describe(r.status)}: ${detail}`);
      return false;
    }
    return true;
  } catch (e) {
    showError(`Network error on ${path}: ${e.message}. Is the server running?`);
    return false;
  }
}

// ---- a 2D pad (joystick or P1yd pad), by mouse, touch and pen ----------------------------
function makePad(canvas, { round, onChange }) {
  const ctx = canvas.getContext("2d");
  const pad = { x: 0, y: 0, held: false };
  function draw() {
    const w = canvas.width, h = canvas.height, r = w / 2 - 6;
    ctx.clearRect(0, 0, w, h);
    ctx.strokeStyle = "#b7c0cc"; ctx.lineWidth = 2;
    ctx.beginPath();
    if (round) ctx.arc(w / 2, h / 2, r, 0, 2 * Math.PI); else ctx.rect(6, 6, w - 12, h - 12);
    ctx.stroke();
    ctx.beginPath(); ctx.moveTo(w / 2, 8); ctx.lineTo(w / 2, h - 8); ctx.moveTo(8, h / 2); ctx.lineTo(w - 8, h / 2); ctx.stroke();
    ctx.fillStyle = "#889"; ctx.font = "11px sans-serif"; ctx.textAlign = "center";
    ctx.fillText(round ? "drive" : "throttle", w / 2, 20); ctx.fillText(round ? "brake" : "", w / 2, h - 12);
    const kx = w / 2 + pad.x * r * 0.8, ky = h / 2 - pad.y * r * 0.8;
    ctx.fillStyle = pad.held ? "#2d6cdf" : "#5b6b85";
    ctx.beginPath(); ctx.arc(kx, ky, 18, 0, 2 * Math.PI); ctx.fill();
  }
  function set(x, y, held) {
    const n = Math.hypot(x, y);
    if (round && n > 1) { x /= n; y /= n; }
    pad.x = Math.max(-1, Math.min(1, x)); pad.y = Math.max(-1, Math.min(1, y)); pad.held = held;
    draw(); onChange(pad);
  }
  function fromEvent(e) {
    const rect = canvas.getBoundingClientRect();
    const r = rect.width / 2 * 0.8;
    return [(e.clientX - rect.left - rect.width / 2) / r, -(e.clientY - rect.top - rect.height / 2) / r];
  }
  canvas.addEventListener("pointerdown", (e) => { canvas.setPointerCapture(e.pointerId); set(...fromEvent(e), true); e.preventDefault(); });
  canvas.addEventListener("pointermove", (e) => { if (pad.held) set(...fromEvent(e), true); });
  const release = () => { if (pad.held || round) set(round ? 0 : pad.x, round ? 0 : pad.y, false); };
  canvas.addEventListener("pointerup", release);
  canvas.addEventListener("pointercancel", release);
  canvas.addEventListener("lostpointercapture", release);
  pad.set = set;
  draw();
  return pad;
}

// ---- rider inputs: joystick, keyboard, gamepad, lean --------------------------------------
const rider = { throttle: 0, steer: 0, lean: 0 };
const joystick = makePad($("joystick"), { round: true, onChange: () => {} });
const keys = new Set();
const KEYMAP = { ArrowUp: "up", w: "up", W: "up", ArrowDown: "down", s: "down", S: "down",
  ArrowLeft: "left", a: "left", A: "left", ArrowRight: "right", d: "right", D: "right", q: "leanL", Q: "leanL", e: "leanR", E: "leanR" };
document.addEventListener("keydown", (e) => {
  if (e.target.tagName === "INPUT" && e.target.type !== "range") return;
  if (e.target.tagName === "SELECT") return;  // the course picker takes its own arrow keys
  const k = KEYMAP[e.key];
  if (k) { keys.add(k); e.preventDefault(); }
});
document.addEventListener("keyup", (e) => { const k = KEYMAP[e.key]; if (k) keys.delete(k); });
window.addEventListener("blur", () => keys.clear());
$("lean").addEventListener("input", () => { rider.lean = parseFloat($("lean").value); });
$("lean-zero").onclick = () => { rider.lean = 0; $("lean").value = 0; };
async function loadLimits() {
  try {
    const r = await fetch("/api/limits", { headers: authHeaders() });
    if (r.status === 401) { askForToken(); setTimeout(loadLimits, 1000); return; }
    const l = await r.json();
    LEAN_MAX = l.lean_rad[1]; P1YD_MAX = l.p1yd_m[1]; V_TH = l.gait_threshold_mps; REMOTE_SPEED_MAX = l.remote_speed_max_mps;
    $("lean-range").textContent = `±${LEAN_MAX.toFixed(2)}`;
    $("p1yd-max").textContent = P1YD_MAX.toFixed(2);
    $("remote-speed-max").textContent = REMOTE_SPEED_MAX.toFixed(1);
  } catch (e) {
    setTimeout(loadLimits, 1000);
  }
}
loadLimits();

let gamepadIndex = null;
window.addEventListener("gamepadconnected", (e) => { gamepadIndex = e.gamepad.index; $("gamepad").textContent = `gamepad: ${e.gamepad.id}`; });
window.addEventListener("gamepaddisconnected", () => { gamepadIndex = null; $("gamepad").textContent = "no gamepad"; });
function readGamepad() {
  if (gamepadIndex === null || !navigator.getGamepads) return null;
  const gp = navigator.getGamepads()[gamepadIndex];
  if (!gp) return null;
  const dz = (v) => (Math.abs(v) < 0.12 ? 0 : v);
  const g = { throttle: -dz(gp.axes[1] || 0), steer: -dz(gp.axes[0] || 0), lean: -dz(gp.axes[2] || 0) * LEAN_MAX };
  return g.throttle || g.steer || g.lean ? g : null;
}

function riderInputs(dt) {
  let throttle = 0, steer = 0, held = false;
  if (joystick.held) {
    throttle = joystick.y; steer = -joystick.x; held = true;
  } else if (keys.has("up") || keys.has("down") || keys.has("left") || keys.has("right")) {
    throttle = keys.has("up") ? 0.7 : keys.has("down") ? -0.8 : 0;
    steer = keys.has("left") ? 0.6 : keys.has("right") ? -0.6 : 0;
    held = true;
  } else {
    const g = readGamepad();
    if (g) { throttle = g.throttle; steer = g.steer; rider.lean = g.lean; $("lean").value = rider.lean; held = true; }
  }
  if (keys.has("leanL") || keys.has("leanR")) {  // a person leans at finite speed: 0.2 rad/s
    rider.lean += (keys.has("leanL") ? 0.2 : -0.2) * dt;
    rider.lean = Math.max(-LEAN_MAX, Math.min(LEAN_MAX, rider.lean));
    $("lean").value = rider.lean;
  }
  rider.throttle = Math.max(-1, Math.min(1, throttle));
  rider.steer = Math.max(-1, Math.min(1, steer));
  $("thr-val").textContent = rider.throttle.toFixed(2);
  $("steer-val").textContent = rider.steer.toFixed(2);
  $("lean-val").textContent = rider.lean.toFixed(3);
  return held || Math.abs(rider.lean) > 1e-4;
}

// ---- wireless controller emulator ----------------------------------------------------------
const remote = { p1yd: 0, throttle: 0, steer: 0 };
const remotePad = makePad($("pad"), { round: false, onChange: (p) => {
  remote.p1yd = p.x * P1YD_MAX; remote.throttle = Math.max(0, p.y);
  $("p1yd-val").textContent = remote.p1yd.toFixed(3); $("rthr-val").textContent = remote.throttle.toFixed(2);
} });
$("rsteer").addEventListener("input", () => { remote.steer = parseFloat($("rsteer").value); $("rsteer-val").textContent = remote.steer.toFixed(2); });
$("pad-zero").onclick = () => { remotePad.set(0, 0, false); $("rsteer").value = 0; remote.steer = 0; $("rsteer-val").textContent = "0.00"; };

// ---- the 20 Hz command stream (sent by a Web Worker, see sender.js) ------------------------
const sender = new Worker("sender.js");
sender.postMessage({ token: token(), driver: DRIVER });
sender.onmessage = (e) => { if (e.data.controls) { pollControls(); return; }
  const er = e.data.error; if (er && er.status === 401) askForToken();
  if (er && er.status === 409 && String(er.detail).startsWith(WATCHING)) { pollControls(); return; }
  if (er) showError(er.status ? `${describe(er.status)}: ${er.detail}` : `Network error on ${er.path}: ${er.detail}. Is the server running?`); };
// A stream stops with its neutral command, which the sender makes sure arrives.
function stopRider() {
  sender.postMessage({ kind: "rider", stop: true, final: { path: "/api/rider", body: { lean_rad: 0, throttle: 0, steer: 0 } } });
  ui.riderWasActive = false;
}
function stopRemote() {
  sender.postMessage({ kind: "remote", stop: true, final: { path: "/api/remote", body: { enabled: false } } });
  ui.remoteWasEnabled = false;
}
let lastTick = performance.now();
setInterval(() => {
  const now = performance.now(), dt = (now - lastTick) / 1000;
  lastTick = now;
  const active = riderInputs(dt);
  if (ui.riderPresent && ui.online && active) {
    sender.postMessage({ kind: "rider", stream: { path: "/api/rider", body: { lean_rad: rider.lean, throttle: rider.throttle, steer: rider.steer } } });
    ui.riderWasActive = true;
  } else if (ui.riderWasActive) {
    stopRider();
  }
  const enabled = $("remote-enabled").checked;
  if (!ui.riderPresent && ui.online && enabled) {
    sender.postMessage({ kind: "remote", stream: { path: "/api/remote", body: { p1yd_m: remote.p1yd, throttle: remote.throttle, steer: remote.steer, enabled: true } } });
    ui.remoteWasEnabled = true;
  } else if (ui.remoteWasEnabled) {
    stopRemote();
  }
}, 1000 / STREAM_HZ);

// ---- sim controls --------------------------------------------------------------------------
$("reset").onclick = () => post("/api/sim/reset", {});
$("fallen-reset").onclick = () => post("/api/sim/reset", {});
$("pause").onclick = () => post(ui.paused ? "/api/sim/resume" : "/api/sim/pause", {});
const pushForce = () => parseFloat($("push-force").value);
$("push-left").onclick = () => post("/api/sim/push", { force_n: [0, pushForce(), 0], duration_s: 0.1 });
$("push-right").onclick = () => post("/api/sim/push", { force_n: [0, -pushForce(), 0], duration_s: 0.1 });
$("with-rider").onclick = () => post("/api/sim/reset", { rider: true });
$("riderless").onclick = () => post("/api/sim/reset", { rider: false });
$("support").onclick = () => post("/api/sim/support", { enabled: !ui.support });
let recording = false;
$("record").onclick = async () => { await post(recording ? "/api/record/stop" : "/api/record/start", {}); recordStatus(); };
async function recordStatus() {
  try {
    const r = await fetch("/api/record", { headers: authHeaders() });
    if (!r.ok) return;
    const st = await r.json();
    recording = st.recording;
    $("record").textContent = recording ? "Stop recording" : "Record";
    $("record").classList.toggle("active", recording);
    if (st.file) {
      const name = st.file.split("/").pop(), kib = (st.bytes / 1024).toFixed(0);
      $("record-status").textContent = `${recording ? "recording" : "saved"} ${name} · ${kib} KiB · ${st.messages} messages`;
    }
  } catch (_) { /* the health badge says why */ }
}
setInterval(recordStatus, 1000);

// ---- gains (live tuning: POST /api/gains, checked for stability by the twin) ----------------
const GAIN_FIELDS = { "g-l1": ["locomotion_poles", 0], "g-l2": ["locomotion_poles", 1], "g-kdob": ["k_dob"],
  "g-kvef": ["k_vef"], "g-pole": ["standstill_pole"], "g-margin": ["envelope_margin"] };
let gainsShown = null;
function showGains(g) {
  if (!g) return;
  const key = JSON.stringify(g);
  $("gains-now").textContent = `in effect: λ ${g.locomotion_poles.map((x) => x.toFixed(2)).join(", ")} · K_DOB ${g.k_dob.toFixed(2)} · K_VEF ${g.k_vef.toFixed(2)} · pole ${g.standstill_pole.toFixed(2)} · margin ${g.envelope_margin.toFixed(2)}`;
  if (gainsShown === null) {  // fill the form once; afterwards it is the user's
    for (const [id, [name, i]] of Object.entries(GAIN_FIELDS)) $(id).value = i === undefined ? g[name] : g[name][i];
  }
  gainsShown = key;
}
$("gains-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  const v = (id) => parseFloat($(id).value);
  await post("/api/gains", { locomotion_poles: [v("g-l1"), v("g-l2")], k_dob: v("g-kdob"), k_vef: v("g-kvef"),
    standstill_pole: v("g-pole"), envelope_margin: v("g-margin") });
});
// Defaults: the form refills from the state once the 1 s ramp is over.
$("gains-reset").onclick = async () => { if (await post("/api/gains/reset", {})) setTimeout(() => { gainsShown = null; }, 1200); };

// ---- the controls' lease (GET /api/controls; server/lease.py) ------------------------------
async function pollControls() {
  try {
    const r = await fetch("/api/controls", { headers: authHeaders() });
    if (!r.ok) return;
    const c = await r.json();
    ui.controls = c;
    const watching = c.holder === "other" && !c.shared;
    $("watching-banner").hidden = !watching;
    $("take-over").disabled = !c.can_take_over;
    $("watching-why").textContent = c.can_take_over ? `It has been idle for ${c.idle_s.toFixed(0)} s: you may take over.`
      : `You may take over once it has been idle for ${c.take_over_after_s} s.`;
    $("controls").textContent = c.shared ? "shared controls" : { you: "you drive", other: "watching", none: "controls free" }[c.holder];
    $("controls").classList.toggle("on", c.holder === "you");
    $("let-go").hidden = c.holder !== "you";
  } catch (_) { /* the health badge says why */ }
}
setInterval(pollControls, 500);
$("take-over").onclick = async () => { if (await post("/api/controls/take", {})) pollControls(); };
// Let go: the streams stop with their neutral commands first, then the sender lets go (sender.js).
$("let-go").onclick = () => {
  if (ui.riderWasActive) stopRider();
  $("remote-enabled").checked = false;  // letting go of the remote too, or its stream takes the controls back
  if (ui.remoteWasEnabled) stopRemote();
  sender.postMessage({ letGo: true });
};
// Closing the tab lets go at once (keepalive: the request outlives the page).
window.addEventListener("pagehide", () => {
  if (ui.controls && ui.controls.holder === "you") {
    fetch("/api/controls/release", { method: "POST", keepalive: true, headers: { "content-type": "application/json", ...authHeaders() }, body: "{}" });
  }
});

// ---- courses (GET /api/courses, POST /api/course, GET /api/course) --------------------------
// The twin scores the lap from the truth (twin/courses/score.py); this page shows it, keeps a
// best time per course in this browser, and compares a finished lap with the model riders.
const course = { docs: {}, shownFinish: null };
const BEST_KEY = (name) => `koraidon-best-${name}`;
async function loadCourses() {
  try {
    const r = await fetch("/api/courses", { headers: authHeaders() });
    if (!r.ok) { setTimeout(loadCourses, 1000); return; }
    for (const c of (await r.json()).courses) course.docs[c.name] = c;
    showCourseAbout();
  } catch (_) { setTimeout(loadCourses, 1000); }
}
loadCourses();
function modelFigure(name) {
  const fig = (course.docs[name] || {}).model_rider || {};
  const ctl = ui.latest ? ui.latest.controller : "protected";
  return fig[ctl] || null;
}
function showCourseAbout() {
  const name = $("course-pick").value, doc = course.docs[name];
  $("course-about").textContent = doc ? doc.description
    : "Pick a course and press Start: the robot goes back to the start line and the lap timer runs. The course is drawn in the 3D view.";
  const best = name ? localStorage.getItem(BEST_KEY(name)) : null;
  $("lap-best").textContent = best ? `${parseFloat(best).toFixed(1)} s` : "–";
  const m = name ? modelFigure(name) : null;
  $("lap-model").textContent = m && m.median_lap_s !== null ? `${m.median_lap_s.toFixed(1)} s median (${m.completed}/${m.riders} finish)` : "–";
}
$("course-pick").addEventListener("change", showCourseAbout);
$("course-start").onclick = async () => {
  const name = $("course-pick").value;
  if (!name) { showError("Pick a course first (the list left of Start)."); $("course-pick").focus(); return; }
  if (await post("/api/course/start", { name })) {
    course.shownFinish = null;
    $("lap-summary").hidden = true;
    $("joystick").focus();  // the arrow keys drive from here
  }
};
$("course-stop").onclick = () => post("/api/course/stop", {});
function showLap(st) {
  if (!st || !st.course) {
    for (const id of ["lap-time", "lap-gates", "lap-cones", "lap-off"]) $(id).textContent = "–";
    return;
  }
  const t = st.finished ? st.lap_time_s : st.lap_t_s;
  $("lap-time").textContent = `${t.toFixed(1)} s${st.finished ? " (finished)" : st.abandoned ? " (over time)" : ""}`;
  $("lap-gates").textContent = `${st.gates_passed}/${st.gates_total}${st.gates_missed ? ` · ${st.gates_missed} missed` : ""}`;
  $("lap-cones").textContent = `${st.cones_touched}`;
  $("lap-off").textContent = `${st.off_course_s.toFixed(1)} s`;
  const key = `${st.course}@${st.lap_time_s}`;
  if (st.finished && course.shownFinish !== key) {
    course.shownFinish = key;
    const title = (course.docs[st.course] || {}).title || st.course;
    const prev = parseFloat(localStorage.getItem(BEST_KEY(st.course)));
    const best = st.completed && (isNaN(prev) || st.lap_time_s < prev);
    if (best) localStorage.setItem(BEST_KEY(st.course), String(st.lap_time_s));
    const m = modelFigure(st.course);
    const parts = [`${title}: ${st.completed ? "finished" : "over the line, not clean"} in ${st.lap_time_s.toFixed(1)} s`,
      `${st.gates_passed}/${st.gates_total} gates`, `${st.cones_touched} cone${st.cones_touched === 1 ? "" : "s"} touched`];
    if (st.off_course_s > 0) parts.push(`${st.off_course_s.toFixed(1)} s off course`);
    if (st.stopped_in_box !== null) parts.push(st.stopped_in_box ? `stopped in the box (${st.stop_error_m.toFixed(2)} m from its centre)` : "stopped outside the box");
    parts.push(m && m.median_lap_s !== null ? `model riders' median ${m.median_lap_s.toFixed(1)} s` : "no model-rider figure");
    if (best) parts.push("a new best here");
    $("lap-summary").textContent = parts.join(" · ");
    $("lap-summary").classList.toggle("missed", !st.completed);
    $("lap-summary").hidden = false;
    showCourseAbout();
  }
}
async function pollCourse() {
  try {
    const r = await fetch("/api/course", { headers: authHeaders() });
    if (r.ok) showLap(await r.json());
  } catch (_) { /* the health badge says why */ }
}
setInterval(pollCourse, 200);

// ---- plots ---------------------------------------------------------------------------------
const buf = { t: [], roll: [], dr: [], vox: [], tau: [], stance: [] };
function plot(id, title, series, yRange) {
  const el = $(id);
  const opts = {
    title, width: el.clientWidth - 8, height: 150, legend: { show: false },
    scales: { x: { time: false }, y: yRange ? { range: yRange } : {} },
    axes: [{ label: "t [s]", size: 30 }, { size: 50 }],
    series: [{}].concat(series),
  };
  return new uPlot(opts, [[], ...series.map(() => [])], el);
}
const plots = {
  roll: plot("plot-roll", "φ_b [rad] (dashed: the outriggers)", [
    { label: "φ_b", stroke: "#2d6cdf", width: 2 },
    { label: "outrigger +", stroke: "#c0392b", dash: [5, 5] }, { label: "outrigger −", stroke: "#c0392b", dash: [5, 5] }], [-0.1, 0.1]),
  dr: plot("plot-dr", "δ_r [rad]", [{ label: "δ_r", stroke: "#8e44ad", width: 2 }], [-1.7, 1.7]),
  vox: plot("plot-vox", "V_ox [m/s] (dashed: v_th, trot below, gallop above)", [
    { label: "V_ox", stroke: "#16a085", width: 2 }, { label: "v_th", stroke: "#777", dash: [4, 4] }], [-0.2, 2.4]),
  tau: plot("plot-tau", "τ_drive [N m]", [{ label: "τ_drive", stroke: "#d35400", width: 1.2 }]),
};
window.addEventListener("resize", () => { for (const [k, p] of Object.entries(plots)) p.setSize({ width: $(`plot-${k}`).clientWidth - 8, height: 150 }); });
function record(s, b = buf) {
  b.t.push(s.t); b.roll.push(s.roll_rad); b.dr.push(s.delta_r_rad); b.vox.push(s.v_ox_mps); b.tau.push(s.tau_drive_nm);
  ui.limbs = Object.keys(s.limbs);  // the state's limb names and order: no copy here
  b.stance.push(ui.limbs.map((j) => s.limbs[j].stance));
  if (b !== buf) return;  // a history window is drawn as it came
  // After a reset time runs back: start the window over.
  if (buf.t.length > 1 && buf.t[buf.t.length - 1] < buf.t[buf.t.length - 2]) for (const k in buf) buf[k].splice(0, buf[k].length - 1);
  while (buf.t.length && buf.t[0] < s.t - PLOT_SECONDS) for (const k in buf) buf[k].shift();
}
function redraw() {
  const b = ui.frozen ? frozen.buf : buf;  // scrubbing: the window the timeline points at
  const n = b.t.length;
  if (!n) return;
  plots.roll.setData([b.t, b.roll, Array(n).fill(OUTRIGGER_RAD), Array(n).fill(OUTRIGGER_RAD === null ? null : -OUTRIGGER_RAD)]);
  plots.dr.setData([b.t, b.dr]);
  plots.vox.setData([b.t, b.vox, Array(n).fill(V_TH)]);
  plots.tau.setData([b.t, b.tau]);
  drawFootfall(b);
}
setInterval(redraw, 100);
function drawFootfall(buf) {
  const c = $("footfall"), ctx = c.getContext("2d");
  c.width = c.clientWidth;
  const w = c.width, h = c.height, left = 34, n = buf.t.length;
  ctx.clearRect(0, 0, w, h);
  ctx.font = "12px sans-serif"; ctx.fillStyle = "#333";
  ctx.fillText("footfalls (stance), last 10 s", left, 12);
  const t1 = buf.t[n - 1], t0 = t1 - 10;
  const colours = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"];
  (ui.limbs || []).forEach((j, k) => {
    const y = 20 + k * 22;
    ctx.fillStyle = "#333"; ctx.fillText(j, 6, y + 13);
    ctx.fillStyle = colours[k];
    for (let i = 1; i < n; i++) {
      if (buf.t[i] < t0 || !buf.stance[i][k]) continue;
      const x0 = left + (buf.t[i - 1] - t0) / 10 * (w - left - 6), x1 = left + (buf.t[i] - t0) / 10 * (w - left - 6);
      ctx.fillRect(x0, y, Math.max(1, x1 - x0 + 0.5), 16);
    }
  });
}

// ---- state stream and status ---------------------------------------------------------------
function fmt(v, d, unit) { return `${v >= 0 ? "+" : ""}${v.toFixed(d)} ${unit}`; }
function showState(s) {
  ui.latest = s; ui.lastMessage = performance.now();
  ui.paused = !!s.paused; ui.support = !!s.support;
  ui.riderPresent = s.rider.present;
  record(s);
  if (!ui.frozen) renderStatus(s);
}
function renderStatus(s) {
  $("mode").textContent = s.replay ? `${s.mode} (replay)` : s.mode; $("gait").textContent = s.gait;
  $("mode").classList.toggle("alarm", s.mode === "fallen");
  $("controller").textContent = s.law === "front_rear" ? `${s.controller} · front_rear` : s.controller;
  $("fallen-banner").hidden = s.mode !== "fallen";
  if (s.mode === "fallen") $("fallen-why").textContent = `It rolled past its outriggers (φb ${fmt(s.roll_rad, 2, "rad")}).`;
  const env = s.envelope;
  const limiting = !!(env && env.limiting && s.mode !== "fallen");
  $("envelope-note").hidden = !limiting;
  if (limiting) {
    const names = {steer: "steering", lean: "lean response", p1yd: "P1yd", speed: "speed", rear_steer: "rear steer (at its clamp: the drive takes over)"};
    const what = env.limited.map((k) => names[k] || k).join(" and ");
    // At standstill the only limit is on P1yd: the static roll budget, or the spin a held lean drives.
    $("envelope-text").textContent = s.mode === "standstill"
      ? `${what} limited at standstill (roll bound ±${env.roll_budget_rad.toFixed(3)} rad; a lean held here spins the robot, yaw ${fmt(s.yaw_rate_rps, 2, "rad/s")})`
      : `${what} limited at this speed by the governor (roll bound ±${env.roll_budget_rad.toFixed(3)} rad for any lean, speed ≤ ${fmt(env.speed_limit_mps, 1, "m/s")})`;
  }
  // A start asked for at standstill, or while a stop is still under way, waits for the robot to be still and upright (control/mode.py).
  const wait = s.start_wait;
  $("start-wait-note").hidden = !wait;
  if (wait) {
    $("start-wait-text").textContent = {
      spin: `start waits: the robot is still turning (yaw ${fmt(s.yaw_rate_rps, 2, "rad/s")}); it goes once the turn has slowed`,
      lean: `start waits: not yet upright (P1y ${fmt(s.p1y_m, 3, "m")}); sit upright and it goes`,
      feet: "start waits: the legs are still coming up from the support posture",
    }[wait] || `start waits (${wait})`;
  }
  $("s-vox").textContent = fmt(s.v_ox_mps, 2, "m/s");
  $("s-dr").textContent = fmt(s.delta_r_rad, 2, "rad");
  $("s-roll").textContent = fmt(s.roll_rad, 4, "rad");
  $("s-tau").textContent = fmt(s.tau_drive_nm, 1, "N m");
  $("s-p1y").textContent = fmt(s.p1y_m, 3, "m");
  $("s-out").textContent = `${s.outrigger_events}${s.outrigger_contact ? " (touching)" : ""}`;
  OUTRIGGER_RAD = s.outrigger_limit_rad;
  showGains(s.gains);
  const bar = $("margin-bar"), frac = Math.min(1, Math.abs(s.roll_rad) / OUTRIGGER_RAD);
  bar.style.width = `${(100 * frac).toFixed(1)}%`;
  bar.className = s.outrigger_contact ? "contact" : frac > 0.6 ? "warn" : "";
  $("pause").textContent = ui.paused ? "Resume" : "Pause";
  $("pause").classList.toggle("active", ui.paused);
  $("support").classList.toggle("active", ui.support);
  $("with-rider").classList.toggle("active", ui.riderPresent);
  $("riderless").classList.toggle("active", !ui.riderPresent);
  $("rider-panel").classList.toggle("inactive", !ui.riderPresent);
  $("remote-panel").classList.toggle("inactive", ui.riderPresent || !$("remote-enabled").checked);
  $("remote-note").textContent = ui.riderPresent ? "A rider is on the robot: switch to “riderless” below to use the wireless controller." : "Riderless: tick “enabled”, then drag the pad.";
}

// ---- the timeline: the API server's last 10 minutes (GET /api/history) ----------------------
// Dragging it freezes the live display at that moment (plots, status, footfalls) and moves the 3D
// view there too (POST /api/view/seek: the robot then, its trail up to then); "Live" returns both.
const frozen = { buf: { t: [], roll: [], dr: [], vox: [], tau: [], stance: [] }, seq: 0, viewT: null, viewBusy: false };
async function seekView() {  // at most one request in flight; the latest drag wins
  if (frozen.viewBusy || frozen.viewT === null) return;
  const t = frozen.viewT;
  frozen.viewT = null;
  frozen.viewBusy = true;
  try { await post("/api/view/seek", { t }); } finally { frozen.viewBusy = false; seekView(); }
}
async function historySpan() {
  try {
    const r = await fetch("/api/history/span", { headers: authHeaders() });
    if (!r.ok) return;
    const sp = await r.json(), tl = $("timeline");
    tl.min = sp.t_from.toFixed(2); tl.max = sp.t_to.toFixed(2);
    if (!ui.frozen) { tl.value = tl.max; $("timeline-t").textContent = `live · ${((sp.t_to - sp.t_from) / 60).toFixed(1)} min held`; }
  } catch (_) { /* the health badge says why */ }
}
setInterval(historySpan, 1000);
async function scrubTo(t) {
  ui.frozen = true;
  $("live").hidden = false;
  $("timeline-t").textContent = `t = ${t.toFixed(2)} s (frozen)`;
  $("replay-seek").hidden = !(ui.latest && ui.latest.replay);
  frozen.viewT = t;
  seekView();
  const seq = ++frozen.seq, t0 = Math.max(parseFloat($("timeline").min), t - PLOT_SECONDS);
  const r = await fetch(`/api/history?t_from=${t0}&t_to=${t}&rate_hz=20`, { headers: authHeaders() });
  if (!r.ok || seq !== frozen.seq) return;  // a newer drag won
  const win = await r.json();
  const b = { t: [], roll: [], dr: [], vox: [], tau: [], stance: [] };
  for (const st of win.states) record(st, b);
  frozen.buf = b;
  if (win.states.length) renderStatus(win.states[win.states.length - 1]);
  const dl = $("download-window");
  dl.href = `/api/history.mcap?t_from=${t0}&t_to=${t}`; dl.hidden = false;
}
$("timeline").addEventListener("input", () => scrubTo(parseFloat($("timeline").value)));
$("live").onclick = () => {
  ui.frozen = false; $("live").hidden = true; $("download-window").hidden = true; $("replay-seek").hidden = true;
  frozen.viewT = null;
  (async () => {  // after a seek still in flight, or the view would stay in the past
    while (frozen.viewBusy) await new Promise((ok) => setTimeout(ok, 20));
    post("/api/view/live", {});
  })();
  if (ui.latest) renderStatus(ui.latest);
  historySpan();
};
// A recording played by twin-replay: play on from the moment the timeline points at.
$("replay-seek").onclick = async () => {
  const t = parseFloat($("timeline").value);
  if (await post("/api/replay/seek", { t })) $("live").click();
};
let ws = null;
function connect() {
  const proto = location.protocol === "https:" ? "wss" : "ws";
  // The token rides in a subprotocol (a WebSocket cannot carry an Authorization header), hex-encoded.
  const t = token();
  const hex = t ? Array.from(new TextEncoder().encode(t), (b) => b.toString(16).padStart(2, "0")).join("") : "";
  ws = new WebSocket(`${proto}://${location.host}/ws/state?rate_hz=30`, t ? ["koraidon", `koraidon.token.${hex}`] : []);
  ws.onmessage = (e) => { const m = JSON.parse(e.data); if (m.error) showError(`WebSocket: ${m.error}`); else showState(m); };
  ws.onclose = (e) => {
    if (e.code === 1008 && /token/.test(e.reason)) askForToken(`WebSocket refused: ${e.reason}`);
    else if (e.code === 1008) showError(`WebSocket refused: ${e.reason}`);
    setTimeout(connect, 1000);
  };
}
connect();
$("token-form").addEventListener("submit", (e) => {
  e.preventDefault();
  sessionStorage.setItem(TOKEN_KEY, $("token-input").value);
  $("token-input").value = "";
  $("token-form").hidden = true;
  sender.postMessage({ token: token() });
  if (ws) ws.close();  // reconnects with the token
  health();
});

// The view is embedded only from an http(s) loopback URL: never a foreign page in ours.
function loopbackHttp(url) {
  if (!url) return null;
  try {
    const u = new URL(url);
    const loop = ["127.0.0.1", "localhost", "[::1]"].includes(u.hostname);
    return (u.protocol === "http:" || u.protocol === "https:") && loop && !u.username && !u.password ? u.toString() : null;
  } catch (_) { return null; }
}

// Give the embedded view another site name for the same loopback address, so that the browser
// renders it in a process of its own and its WebGL cannot stall this page's main thread.
function crossSite(url) {
  const u = new URL(url);
  if (u.hostname === location.hostname && u.hostname === "127.0.0.1") u.hostname = "localhost";
  else if (u.hostname === location.hostname && u.hostname === "localhost") u.hostname = "127.0.0.1";
  return u.toString();
}

// Stale: no state over the WebSocket for more than STALE_S (a hung twin, a dead link).
const STALE_S = 1.0;
setInterval(() => {
  const age = ui.lastMessage ? (performance.now() - ui.lastMessage) / 1000 : null;
  const stale = age !== null && age > STALE_S;
  $("stale-banner").hidden = !stale;
  if (stale) $("stale-age").textContent = `the last state is ${age.toFixed(1)} s old`;
}, 200);

async function health() {
  try {
    const r = await fetch("/api/health", { headers: authHeaders() });
    if (r.status === 401) { askForToken(); ui.online = false; $("online").textContent = "token needed"; $("online").className = "badge off"; return; }
    const h = await r.json();
    ui.online = h.twin === "online";
    const badge = $("online");
    badge.textContent = ui.online ? "twin online" : "twin offline";
    badge.className = `badge ${ui.online ? "on" : "off"}`;
    $("age").textContent = h.state_age_s == null ? "no state yet" : `state age ${(h.state_age_s * 1000).toFixed(0)} ms`;
    const vurl = loopbackHttp(h.viewer_url);  // the server checks it too (server/app.py)
    if (vurl && vurl !== ui.viewerUrl) {
      ui.viewerUrl = vurl;
      $("viewer-link").href = vurl; $("viewer-link").hidden = false;
      if (EMBED_VIEW) {
        $("viewer").src = crossSite(vurl); $("viewer").hidden = false; $("viewer-down").hidden = true;
      } else {
        $("viewer-why").textContent = "Not embedded on this page (?view=0): open it in its own tab.";
      }
    } else if (!vurl) {
      $("viewer-why").textContent = "The viewer process is not running (or still starting); the dashboard works without it.";
      if (ui.viewerUrl !== null) { ui.viewerUrl = null; $("viewer").hidden = true; $("viewer-down").hidden = false; $("viewer-link").hidden = true; }
    }
  } catch (e) {
    ui.online = false;
    $("online").textContent = "server unreachable"; $("online").className = "badge off";
  }
}
setInterval(health, 1000);
health();
