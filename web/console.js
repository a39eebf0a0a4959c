// The Meridian operator console: a Foxglove WebSocket protocol (foxglove.websocket.v1) client of
// meridian-web, JSON channels. Shows the servo, the sky, errors and AGC, alarms and the station; sends
// the operator's commands on the station's command topics and shows each one's acknowledgement.
"use strict";

const DEG = 180 / Math.PI;
const TAI_MINUS_UTC_MS = 37000;  // TAI - UTC since 2017-01-01 (the station's tai_ns is TAI)
const WINDOW_S = 120;            // the strip charts' span

const READS = ["meridian/servo/status", "meridian/autotrack/error", "meridian/autotrack/state",
  "meridian/system/state", "meridian/monitor/alarm", "meridian/monitor/readiness", "meridian/predict/table",
  "meridian/pointing/state", "meridian/servo/ack", "meridian/pointing/ack", "meridian/predict/ack",
  "meridian/autotrack/ack", "meridian/monitor/ack", "meridian/augment/estimate"];
const WRITES = ["meridian/servo/mode", "meridian/pointing/request", "meridian/autotrack/request",
  "meridian/monitor/request"];
const ACK_OF = {"meridian/servo/mode": "meridian/servo/ack", "meridian/pointing/request": "meridian/pointing/ack",
  "meridian/autotrack/request": "meridian/autotrack/ack", "meridian/monitor/request": "meridian/monitor/ack"};

const $ = (id) => document.getElementById(id);
const short = (s) => String(s ?? "").replace(/^[A-Z]+_/, "");
const utc = (tai_ns) => tai_ns ? new Date(tai_ns / 1e6 - TAI_MINUS_UTC_MS) : null;
const hms = (tai_ns) => { const d = utc(tai_ns); return d ? d.toISOString().slice(11, 19) : "—"; };
const fmt = (v, digits) => Number.isFinite(v) ? v.toFixed(digits) : "—";

const state = {
  ws: null, channels: new Map(), byTopic: new Map(), subs: new Map(), clientChannels: new Map(),
  canPublish: false, retry: 1, station: null, alarms: new Map(), services: new Map(),
  pass: [], target: null, pending: [], early: [], log: [], servo: null, estimate: null, pointing: null,
  series: {t: [], e1: [], e2: [], te: [], agc: []}, dirty: false,
};

// --- connection ---------------------------------------------------------------------------------------

function connect() {
  const url = (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/";
  const ws = new WebSocket(url, ["foxglove.websocket.v1"]);
  ws.binaryType = "arraybuffer";
  state.ws = ws;
  ws.onopen = () => { state.retry = 1; setLink(true, "connected"); };
  ws.onclose = () => {
    state.channels.clear(); state.byTopic.clear(); state.subs.clear(); state.clientChannels.clear();
    const wait = state.retry;
    state.retry = Math.min(state.retry * 2, 10);
    setLink(false, `connection lost — reconnecting in ${wait} s`);
    setTimeout(connect, wait * 1000);
  };
  ws.onmessage = (ev) => typeof ev.data === "string" ? onText(JSON.parse(ev.data)) : onBinary(ev.data);
}

function setLink(up, text) {
  const el = $("link");
  el.className = "link " + (up ? "up" : "down");
  el.textContent = text;
  document.body.dataset.link = up ? "up" : "down";
  for (const b of document.querySelectorAll("button")) b.disabled = !up || !state.canPublish && up;
}

function onText(m) {
  if (m.op === "serverInfo") {
    if (state.session !== undefined && state.session !== m.sessionId) {
      // Another console process: what it knows replaces what the last one said (its state topics come
      // again at once).
      state.alarms.clear(); alarmRows.clear(); state.services.clear();
      renderAlarms(); renderServices();
    }
    state.session = m.sessionId;
    state.canPublish = (m.capabilities || []).includes("clientPublish");
    $("station-name").textContent = [m.metadata?.station, m.metadata?.antenna].filter(Boolean).join(" / ");
    setLink(true, state.canPublish ? "connected" : "connected (read only)");
  } else if (m.op === "advertise") {
    for (const c of m.channels) { state.channels.set(c.id, c); state.byTopic.set(c.topic, c); }
    const subscriptions = [];
    for (const topic of READS) {
      const c = state.byTopic.get(topic);
      if (!c || [...state.subs.values()].includes(topic)) continue;
      const id = state.subs.size + 1;
      state.subs.set(id, topic);
      subscriptions.push({id, channelId: c.id});
    }
    if (subscriptions.length) send({op: "subscribe", subscriptions});
    if (state.canPublish) {
      const channels = WRITES.filter((t) => state.byTopic.has(t)).map((topic, k) => {
        state.clientChannels.set(topic, k + 1);
        return {id: k + 1, topic, encoding: "json", schemaName: state.byTopic.get(topic).schemaName};
      });
      send({op: "advertise", channels});
    }
  } else if (m.op === "status") {
    onStatus(m);
  }
}

function onBinary(buf) {
  const v = new DataView(buf);
  if (v.getUint8(0) !== 1) return;
  const topic = state.subs.get(v.getUint32(1, true));
  if (!topic) return;
  const msg = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 13)));
  (HANDLERS[topic] || (() => {}))(msg, topic);
}

function send(obj) { if (state.ws?.readyState === 1) state.ws.send(JSON.stringify(obj)); }

// --- what arrives ---------------------------------------------------------------------------------------

const HANDLERS = {
  "meridian/servo/status": (s) => {
    state.servo = s;
    const mode = $("mode");
    mode.textContent = short(s.mode);
    mode.className = "mode " + s.mode;
    $("cause").textContent = s.reason || short(s.cause);
    $("clock").textContent = hms(s.tai_ns) + " UTC";
    s.axis.forEach((a, i) => {
      const row = $("axis" + (i + 1));
      row.querySelector(".angle").textContent = fmt(a.angle_rad * DEG, 4);
      row.querySelector(".command").textContent = fmt(a.command_rad * DEG, 4);
      row.querySelector(".rate").textContent = fmt(a.rate_command_rad_s * DEG, 3);
      row.querySelector(".error").textContent = fmt(a.error_rad * DEG * 1000, 2);
      row.querySelector(".drive").textContent = fmt(a.drive_ma, 2);
    });
    // Brakes, saturation and limits under the table, per axis by its name ("x brake · y brake").
    $("axis-flags").textContent = s.axis.map((a, i) => {
      const f = [a.brake_engaged && "brake", a.saturated && "saturated", a.limited && "limited"].filter(Boolean);
      return f.length ? $("axis" + (i + 1) + "-name").textContent + " " + f.join(", ") : "";
    }).filter(Boolean).join(" · ");
    const t = s.tai_ns / 1e9 - TAI_MINUS_UTC_MS / 1000;
    const ser = state.series;
    if (ser.t.length && t < ser.t[ser.t.length - 1]) for (const k in ser) ser[k].length = 0;  // time went back
    ser.t.push(t);
    ser.e1.push(s.axis[0].error_rad * DEG * 1000);
    ser.e2.push(s.axis[1].error_rad * DEG * 1000);
    ser.te.push(state.lastTrack ?? null);
    ser.agc.push(state.lastAgc ?? null);
    while (ser.t.length && ser.t[0] < t - WINDOW_S) for (const k in ser) ser[k].shift();
    state.dirty = true;
  },
  "meridian/autotrack/error": (e) => {
    const te = e.valid ? Math.hypot(e.sky_error_rad[0], e.sky_error_rad[1]) * 1000 : null;
    state.lastTrack = te;
    state.lastAgc = e.agc_v;
    $("track-error").textContent = te === null ? "no valid error (" + (e.reason || short(e.cause)) + ")" : fmt(te, 3) + " mrad";
    $("agc").textContent = fmt(e.agc_v, 2) + " V";
    $("lock").textContent = e.lock ? "locked" : "no lock";
  },
  "meridian/autotrack/state": (a) => { if (a.text) $("lock").title = a.text; },
  "meridian/predict/table": (p) => {
    state.pass = (p.rows || []).map((r) => ({t: r.tai_ns, az: r.az_rad, el: r.el_rad}));
    $("target").textContent = p.target || "—";
    state.dirty = true;
  },
  "meridian/augment/estimate": (e) => { state.estimate = e; renderEstimate(); },
  "meridian/pointing/state": (p) => {
    state.pointing = p;
    renderEstimate();
    $("plan").textContent = p.target ? `${short(p.strategy)}, culmination ${fmt(p.culmination_el_rad * DEG, 1)}° at ${hms(p.culmination_tai_ns)}` : "none";
  },
  "meridian/system/state": (s) => { state.services.set(s.service, s); renderServices(); },
  "meridian/monitor/alarm": (a) => { state.alarms.set(a.code, a); renderAlarms(); },
  "meridian/monitor/readiness": (r) => {
    const el = $("readiness");
    el.textContent = short(r.verdict).replace("_", " ");
    el.className = "verdict " + r.verdict;
    $("readiness-text").textContent = r.reason || "";
  },
};
for (const t of Object.values(ACK_OF)) HANDLERS[t] = (ack) => onAck(ack);

// The predict-error estimator (augment.method ESTIMATOR or beside another method): its model of what the
// predicts get wrong, and the one step an operator takes with it, the time bias into the pointing service.
function renderEstimate() {
  const e = state.estimate;
  if (!e) return;
  const mrad = (v) => fmt(v * 1000, 3);
  $("estimate-phase").textContent = `(${e.target || "no plan"}; ${e.in_use ? "its correction is sent" : "watching, not sent"}; ${e.updating ? "updating" : "held: no valid track error"})`;
  $("est-tb").textContent = fmt(e.time_bias_s * 1000, 2);
  $("est-tb-s").textContent = fmt(e.time_bias_sigma_s * 1000, 2);
  for (const i of [0, 1]) {
    $("est-m" + (i + 1)).textContent = mrad(e.misalignment_rad[i]);
    $("est-m" + (i + 1) + "-s").textContent = mrad(e.misalignment_sigma_rad[i]);
    $("est-r" + (i + 1)).textContent = mrad(e.residual_rad[i]);
    $("est-r" + (i + 1) + "-s").textContent = mrad(e.residual_sigma_rad[i]);
  }
  $("est-inn").textContent = `${mrad(e.innovation_rms_rad[0])}, ${mrad(e.innovation_rms_rad[1])}`;
  $("est-samples").textContent = e.samples;
  $("est-refused").textContent = e.refused;
  $("est-refits").textContent = e.refits;
  $("est-since").textContent = hms(e.since_tai_ns);
  const inUse = state.pointing?.time_bias_s;
  const b = $("apply-tbias");
  b.disabled = !(e.samples > 0 && Number.isFinite(e.time_bias_s) && Number.isFinite(inUse));
  b.title = Number.isFinite(inUse) ? `in use ${fmt(inUse * 1000, 2)} ms; would become ${fmt((inUse + e.time_bias_s) * 1000, 2)} ms` : "no pointing state heard";
}

function renderServices() {
  const rows = [...state.services.values()].sort((a, b) => a.service.localeCompare(b.service));
  $("service-rows").replaceChildren(...rows.map((s) => tr([s.service, short(s.state), s.host, s.reason], "state-" + s.state, 1)));
}

// Rows are kept by code and updated in place: a row's buttons stay where the operator's pointer is while
// the monitor republishes its records.
const alarmRows = new Map();
function renderAlarms() {
  const order = {SEVERITY_CRITICAL: 0, SEVERITY_SERIOUS: 1, SEVERITY_WARNING: 2, SEVERITY_INFO: 3};
  const list = [...state.alarms.values()].filter((a) => a.phase !== "ALARM_NORMAL")
      .sort((a, b) => (b.active - a.active) || order[a.highest] - order[b.highest] || a.code.localeCompare(b.code));
  const active = list.filter((a) => a.active).length;
  $("alarm-count").textContent = list.length ? `(${active} active, ${list.length} shown)` : "";
  const body = $("alarm-rows");
  if (!list.length) {
    alarmRows.clear();
    body.replaceChildren(tr(["no alarms"], "none", -1, 9));
    return;
  }
  body.querySelector("tr.none")?.remove();
  const shown = new Set(list.map((a) => a.code));
  for (const [code, row] of alarmRows) if (!shown.has(code)) { row.remove(); alarmRows.delete(code); }
  list.forEach((a, k) => {
    let row = alarmRows.get(a.code);
    if (!row) {
      row = tr(["", "", "", "", "", "", "", ""]);
      row.dataset.code = a.code;
      const cell = document.createElement("td");
      cell.append(button("Acknowledge", () => monitor("MONITOR_ACK", a.code), "ack"),
          button("Mute…", () => row.dataset.muted === "1" ? monitor("MONITOR_UNMUTE", a.code) : mute(a.code), "mute"));
      row.append(cell);
      alarmRows.set(a.code, row);
    }
    const muted = a.muted_until_tai_ns > (state.servo?.tai_ns ?? 0) ? `until ${hms(a.muted_until_tai_ns)} by ${a.muted_by}` : "";
    const cells = [short(a.highest), a.code, a.component, short(a.phase) + (a.active ? "" : ", cleared"), a.text,
      hms(a.raised_tai_ns), a.acknowledged_by ? `${a.acknowledged_by} ${hms(a.acknowledged_tai_ns)}` : "", muted];
    cells.forEach((c, i) => { if (row.children[i].textContent !== c) row.children[i].textContent = c; });
    row.className = short(a.highest) + (a.active ? "" : " cleared");
    row.dataset.muted = muted ? "1" : "0";
    row.querySelector("button.ack").hidden = !!a.acknowledged_by;
    row.querySelector("button.mute").textContent = muted ? "Unmute" : "Mute…";
    if (body.children[k] !== row) body.insertBefore(row, body.children[k] || null);
  });
}

function tr(cells, cls, stateCol = -1, span = 0) {
  const row = document.createElement("tr");
  if (cls) row.className = cls;
  cells.forEach((c, i) => {
    const td = document.createElement("td");
    td.textContent = c ?? "";
    if (span) td.colSpan = span;
    if (i === stateCol) td.className = cls;
    row.append(td);
  });
  return row;
}

function button(text, onclick, cls) {
  const b = document.createElement("button");
  b.textContent = text;
  b.className = cls;
  b.disabled = !state.canPublish;
  b.onclick = onclick;
  return b;
}

// --- commands -----------------------------------------------------------------------------------------

function user() {
  const u = $("user").value.trim();
  if (!u) { alert("Enter your name as operator first: every command is recorded with it."); $("user").focus(); }
  return u;
}

function command(topic, body, what) {
  const u = user();
  if (!u) return;
  if (!confirm(`${what}\n\nSend it to the station as ${u}?`)) return;
  const id = state.clientChannels.get(topic);
  if (!id || state.ws?.readyState !== 1) { addLog(what, "refused", "not connected"); return; }
  const bytes = new TextEncoder().encode(JSON.stringify(body));
  const frame = new Uint8Array(5 + bytes.length);
  frame[0] = 1;
  new DataView(frame.buffer).setUint32(1, id, true);
  frame.set(bytes, 5);
  const entry = addLog(what + " — " + u, "pending", "sent, waiting for the station");
  entry.topic = topic;
  state.pending.push(entry);
  state.ws.send(frame);
}

function onStatus(m) {
  const sent = /^sent (\S+) seq (\d+)$/.exec(m.message);
  if (sent) {
    const e = state.pending.find((p) => p.topic === sent[1] && p.seq === undefined);
    if (!e) return;
    e.seq = Number(sent[2]);
    // The station may answer before the console's "sent" reaches the page (the ack comes from another
    // thread of the console): the answers kept for it are taken now, in their order.
    const early = state.early.filter((a) => a.command_seq === e.seq && a.command_topic === e.topic);
    state.early = state.early.filter((a) => !early.includes(a));
    for (const a of early) onAck(a);
    return;
  }
  if (m.level >= 2) {
    const e = state.pending.find((p) => p.seq === undefined && m.message.startsWith(p.topic));
    if (e) { setLog(e, "refused", m.message); state.pending.splice(state.pending.indexOf(e), 1); }
    else addLog("console", "refused", m.message);
  }
}

function onAck(ack) {
  const e = state.pending.find((p) => p.seq === ack.command_seq && p.topic === ack.command_topic);
  if (!e) {
    // Perhaps an answer to a command whose "sent" is still on its way: kept a while (the newest 32).
    if (state.pending.some((p) => p.seq === undefined && p.topic === ack.command_topic)) {
      state.early.push(ack);
      if (state.early.length > 32) state.early.shift();
    }
    return;
  }
  setLog(e, ack.status, short(ack.status) + (ack.reason ? ": " + ack.reason : ""));
  if (ack.status !== "ACK_ACCEPTED") state.pending.splice(state.pending.indexOf(e), 1);
}

function addLog(what, status, text) {
  const li = document.createElement("li");
  const entry = {li, what};
  $("log").prepend(li);
  while ($("log").children.length > 30) $("log").lastChild.remove();
  setLog(entry, status, text);
  return entry;
}

function setLog(e, status, text) {
  e.li.className = "ack-" + status;
  e.li.textContent = `${new Date().toISOString().slice(11, 19)} ${e.what}: ${text}`;
  e.li.dataset.status = status;
}

const num = (id) => { const v = parseFloat($(id).value); return Number.isFinite(v) ? v : NaN; };

function mode(m, value = [0, 0], what = "Mode " + short(m)) {
  command("meridian/servo/mode", {mode: m, value, source: $("user").value.trim()}, what);
}

function monitor(kind, code, extra = {}) {
  command("meridian/monitor/request", {kind, code, user: $("user").value.trim(), ...extra},
      `${short(kind).toLowerCase()} ${code || ""}`.trim());
}

function mute(code) {
  const s = parseFloat(prompt(`Mute ${code} for how many seconds?`, "3600"));
  if (!Number.isFinite(s) || s <= 0) return;
  const why = (prompt(`Why is ${code} muted?`) || "").trim();
  if (!why) { alert("A mute needs a reason."); return; }
  monitor("MONITOR_MUTE", code, {duration_s: s, why});
}

function pair(a, b, scale, what) {
  const v = [num(a) * scale, num(b) * scale];
  if (!v.every(Number.isFinite)) { alert(`${what}: enter both values as numbers.`); return null; }
  return v;
}

function wire() {
  for (const b of document.querySelectorAll("button[data-mode]")) b.onclick = () => mode(b.dataset.mode);
  $("fault-reset").onclick = () => command("meridian/servo/mode", {mode: "MODE_STANDBY", fault_reset: true,
    source: $("user").value.trim()}, "Reset fault");
  $("go-position").onclick = () => { const v = pair("pos1", "pos2", 1 / DEG, "Position");
    if (v) mode("MODE_MANUAL_POSITION", v, `Go to ${$("pos1").value}°, ${$("pos2").value}°`); };
  $("go-rate").onclick = () => { const v = pair("rate1", "rate2", 1 / DEG, "Rate");
    if (v) mode("MODE_MANUAL_RATE", v, `Run at ${$("rate1").value}, ${$("rate2").value} °/s`); };
  $("go-follow").onclick = () => command("meridian/pointing/request", {action: "POINTING_FOLLOW", target: $("follow").value.trim()},
      "Follow " + ($("follow").value.trim() || "the predict service's target"));
  $("go-release").onclick = () => command("meridian/pointing/request", {action: "POINTING_RELEASE"}, "Release the plan");
  $("go-offset").onclick = () => { const v = pair("off1", "off2", 1 / DEG / 1000, "Offsets");
    if (v) command("meridian/pointing/request", {action: "POINTING_POSITION_BIAS", value: v},
        `Position offsets ${$("off1").value}, ${$("off2").value} mdeg`); };
  $("go-tbias").onclick = () => { const s = num("tbias");
    if (Number.isFinite(s)) command("meridian/pointing/request", {action: "POINTING_TIME_BIAS", value: [s, 0]}, `Time bias ${s} s`);
    else alert("Time bias: enter seconds as a number."); };
  $("apply-tbias").onclick = () => {
    const e = state.estimate, inUse = state.pointing?.time_bias_s;
    if (!e || !Number.isFinite(inUse)) return;
    const s = inUse + e.time_bias_s;
    command("meridian/pointing/request", {action: "POINTING_TIME_BIAS", value: [s, 0]},
        `Time bias ${fmt(s * 1000, 2)} ms (in use ${fmt(inUse * 1000, 2)} + estimated ${fmt(e.time_bias_s * 1000, 2)} ± ${fmt(e.time_bias_sigma_s * 1000, 2)})`);
  };
  $("go-acquire").onclick = () => command("meridian/autotrack/request", {action: "ACQUIRE_START", then_mode: $("acq-then").value},
      "Acquire, then " + short($("acq-then").value));
  $("stop-acquire").onclick = () => command("meridian/autotrack/request", {action: "ACQUIRE_STOP"}, "Stop the acquisition");
  $("go-readiness").onclick = () => monitor("MONITOR_READINESS", "");
  $("user").value = localStorage.getItem("meridian.user") || "";
  $("user").onchange = () => localStorage.setItem("meridian.user", $("user").value.trim());
}

// --- the sky --------------------------------------------------------------------------------------------

function azelOfAxes(a1, a2) {
  if (state.station?.mount !== "XY") return [a1, a2];
  const n = Math.sin(a2), e = Math.cos(a2) * Math.sin(a1), u = Math.cos(a2) * Math.cos(a1);  // x = atan2(e, u)
  return [Math.atan2(e, n), Math.atan2(u, Math.hypot(e, n))];
}

function drawSky() {
  const c = $("sky"), g = c.getContext("2d"), w = c.width, r = w / 2 - 22, cx = w / 2, cy = w / 2;
  const xy = (az, el) => { const rr = r * (1 - Math.max(el, 0) / (Math.PI / 2)); return [cx + rr * Math.sin(az), cy - rr * Math.cos(az)]; };
  g.clearRect(0, 0, w, w);
  g.strokeStyle = "#c8cdd5"; g.fillStyle = "#5b6472"; g.font = "12px system-ui, sans-serif"; g.lineWidth = 1;
  for (const el of [0, 30, 60]) { g.beginPath(); g.arc(cx, cy, r * (1 - el / 90), 0, 2 * Math.PI); g.stroke(); g.fillText(el + "°", cx + 3, cy - r * (1 - el / 90) + 12); }
  for (let az = 0; az < 360; az += 45) { const [x, y] = xy(az / DEG, 0); g.beginPath(); g.moveTo(cx, cy); g.lineTo(x, y); g.stroke(); }
  for (const [t, az] of [["N", 0], ["E", 90], ["S", 180], ["W", 270]]) { const [x, y] = xy(az / DEG, -0.12); g.fillText(t, x - 4, y + 4); }
  // Each axis limit as a curve on the sky: where the mount cannot go (keyholes) lies beyond it.
  const axes = state.station?.axes || [];
  g.strokeStyle = "#b42318"; g.setLineDash([5, 4]); g.lineWidth = 1.5;
  axes.forEach((ax, i) => {
    for (const lim of [ax.min_deg, ax.max_deg]) {
      if (!Number.isFinite(lim) || (state.station.mount !== "XY" && i === 0)) continue;  // azimuth limits are no sky region
      g.beginPath();
      let pen = false;
      for (let k = 0; k <= 180; k++) {
        const other = -Math.PI / 2 + k * Math.PI / 180;
        const [az, el] = azelOfAxes(i === 0 ? lim / DEG : other, i === 1 ? lim / DEG : other);
        if (el < 0) { pen = false; continue; }
        const [x, y] = xy(az, el);
        pen ? g.lineTo(x, y) : g.moveTo(x, y); pen = true;
      }
      g.stroke();
    }
  });
  g.setLineDash([]);
  // The pass, the target now, the antenna.
  const now = state.servo?.tai_ns ?? 0;
  g.strokeStyle = "#9fb3d9"; g.lineWidth = 3; g.beginPath();
  let pen = false, target = null;
  for (const p of state.pass) {
    if (p.el < 0) { pen = false; continue; }
    const [x, y] = xy(p.az, p.el);
    pen ? g.lineTo(x, y) : g.moveTo(x, y); pen = true;
    if (p.t <= now) target = p;
  }
  g.stroke();
  const dot = (az, el, color, size) => { const [x, y] = xy(az, el); g.fillStyle = color; g.beginPath(); g.arc(x, y, size, 0, 2 * Math.PI); g.fill(); };
  if (target && target.el >= 0) dot(target.az, target.el, "#d97706", 6);
  if (state.servo) { const [az, el] = azelOfAxes(state.servo.axis[0].angle_rad, state.servo.axis[1].angle_rad); dot(az, el, "#1f4fa8", 5); }
}

// --- strip charts ---------------------------------------------------------------------------------------

let errorsPlot, agcPlot;
// A legend shows the values under the cursor; with the cursor elsewhere it shows each series' newest value
// (and the time "now"), not uPlot's "--": an operator glancing at the page reads the figures at once.
function newest(values) {
  for (let i = values.length - 1; i >= 0; i--) if (values[i] != null) return values[i];
  return null;
}
// Under the pointer (idx set) a gap in a series shows as "—", never another sample's value.
const legendValue = (digits) => (u, v, si, idx) => {
  const x = idx == null ? newest(u.data[si]) : v;
  return x == null ? (idx == null ? "none yet" : "—") : x.toFixed(digits);
};
const legendTime = (u, v, si, idx) => {
  const t = idx == null ? newest(u.data[0]) : v;
  if (t == null) return "—";
  const hms = new Date(t * 1000).toISOString().substring(11, 19);
  return idx == null ? hms + " (now)" : hms;
};
// The time axis in UTC like the rest of the page (uPlot's default is the browser's local time, in two
// rows whose dates overlap the next tick's), one row, ticks far enough apart for HH:MM:SS.
const utcTicks = (u, splits) => splits.map((v) => v == null ? "" : new Date(v * 1000).toISOString().substring(11, 19));
function makeCharts() {
  const width = Math.max(400, $("charts-card").clientWidth - 30);
  const axes = (label) => [{space: 90, values: utcTicks}, {label, size: 60}];
  const time = {label: "UTC", value: legendTime};
  errorsPlot = new uPlot({width, height: 180, scales: {x: {time: true}}, axes: axes("mdeg / mrad"),
    series: [time, {label: "servo error 1 (mdeg)", stroke: "#1f4fa8", value: legendValue(2)},
      {label: "servo error 2 (mdeg)", stroke: "#7c3aed", value: legendValue(2)},
      {label: "tracking error (mrad)", stroke: "#d97706", spanGaps: false, value: legendValue(3)}]},
    [[], [], [], []], $("chart-errors"));
  agcPlot = new uPlot({width, height: 120, scales: {x: {time: true}}, axes: axes("V"),
    series: [time, {label: "AGC (V)", stroke: "#1f7a3a", value: legendValue(3)}]}, [[], []], $("chart-agc"));
}

// New data, and the cursor off the chart: the legend is set again to the newest values.
function setChart(plot, data) {
  plot.setData(data);
  if (plot.cursor.idx == null) plot.setLegend({idx: null});
}

function frame() {
  if (state.dirty) {
    state.dirty = false;
    const s = state.series;
    if (errorsPlot) setChart(errorsPlot, [s.t, s.e1, s.e2, s.te]);
    if (agcPlot) setChart(agcPlot, [s.t, s.agc]);
    drawSky();
  }
  setTimeout(() => requestAnimationFrame(frame), 200);
}

async function start() {
  wire();
  setLink(false, "connecting…");
  try { state.station = await (await fetch("station.json")).json(); } catch (e) { state.station = null; }
  if (state.station) {
    state.station.axes?.forEach((a, i) => { $("axis" + (i + 1) + "-name").textContent = a.name || "axis " + (i + 1); });
  }
  makeCharts();
  drawSky();
  connect();
  frame();
}
start();
