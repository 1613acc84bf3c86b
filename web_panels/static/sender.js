// The 20 Hz command sender, in a Web Worker: its timer keeps time even when the page's main thread
// is busy (software WebGL of the embedded 3D view on a machine without a GPU), so a held control
// is not mistaken for a dead page by the twin's 0.5 s watchdog. The page posts what to send.
"use strict";
const HZ = 20;
let current = { rider: null, remote: null };   // {path, body} or null
let once = [];                                // one-shot commands (the neutral command on release)
const inflight = { rider: false, remote: false, controls: false };
let token = null;                             // the page hands it over (sessionStorage is not here)
let driver = null;                            // this tab's driver id (server/lease.py)

async function post(kind, path, body) {
  if (inflight[kind]) return;
  inflight[kind] = true;
  try {
    const headers = { "content-type": "application/json" };
    if (token) headers.authorization = `Bearer ${token}`;
    if (driver) headers["x-koraidon-driver"] = driver;
    const r = await fetch(path, { method: "POST", headers, body: JSON.stringify(body) });
    if (!r.ok) {
      let detail = r.statusText;
      try { detail = (await r.json()).detail; } catch (_) { /* not JSON */ }
      postMessage({ error: { status: r.status, path, detail } });
    } else if (kind === "controls") {
      postMessage({ controls: true });  // the page shows who drives now
    }
  } catch (e) {
    postMessage({ error: { status: 0, path, detail: e.message } });
  } finally {
    inflight[kind] = false;
  }
}

onmessage = (e) => {
  const m = e.data;
  if ("token" in m) token = m.token;
  if ("driver" in m) driver = m.driver;
  if (m.stream) current[m.kind] = m.stream;          // keep sending this
  if (m.stop) { current[m.kind] = null; if (m.final) once.push([m.kind, m.final]); }
  // Let go: after the neutral commands queued before it, or one arriving late takes the controls again.
  if (m.letGo) once.push(["controls", { path: "/api/controls/release", body: {} }]);
};

setInterval(() => {
  // A one-shot waits while its kind has a request in flight: post() would drop it, and the
  // neutral command on release is the one that must arrive (a slow POST under load lost it).
  once = once.filter(([kind, final], i) => {
    if (inflight[kind]) return true;
    if (kind === "controls" && (inflight.rider || inflight.remote || i > 0)) return true;  // the last word
    post(kind, final.path, final.body);
    return false;
  });
  for (const kind of ["rider", "remote"]) if (current[kind]) post(kind, current[kind].path, current[kind].body);
}, 1000 / HZ);
